"""The API reference builds from the docstrings without a warning, and mypy passes (make lint)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from pumptrack.sources import REPO


@pytest.mark.slow  # a whole Sphinx build
def test_api_reference_builds_without_warnings(tmp_path: Path) -> None:
    """``make api``'s build (every warning an error) into a scratch folder, pages complete."""
    run = subprocess.run(
        [
            sys.executable,
            "-m",
            "sphinx",
            "-W",
            "--keep-going",
            "-q",
            "-b",
            "html",
            str(REPO / "docs" / "api"),
            str(tmp_path),
        ],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert run.returncode == 0, run.stderr
    ocp_page = (tmp_path / "ocp.html").read_text(encoding="utf-8")
    for documented in ("pumptrack.ocp.OcpSettings", "pumptrack.ocp.solve", "initial_state"):
        assert documented in ocp_page, documented
    assert "pumptrack.dynamics.s_ddot" in (tmp_path / "model.html").read_text(encoding="utf-8")


def test_mypy_is_clean() -> None:
    """mypy over the package with the configuration in pyproject.toml reports no error."""
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary"],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert run.returncode == 0, run.stdout + run.stderr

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
    pages = {name: (tmp_path / f"{name}.html").read_text(encoding="utf-8")
             for name in ("problem", "strategies", "model")}  # fmt: skip
    for page, documented in (
        ("problem", "pumptrack.problem.OcpSettings"),
        ("problem", "initial_state"),
        ("strategies", "pumptrack.ocp.solve"),
        ("model", "pumptrack.dynamics.s_ddot"),
    ):
        assert documented in pages[page], documented


def test_every_module_has_its_api_page() -> None:
    """Each module of the package is on a page of the API reference (one per layer)."""
    documented = {
        line.split("::", 1)[1].strip()
        for page in (REPO / "docs" / "api").glob("*.rst")
        for line in page.read_text(encoding="utf-8").splitlines()
        if line.startswith(".. automodule::")
    }
    package = REPO / "pumptrack"
    modules = {
        ".".join(("pumptrack", *p.relative_to(package).with_suffix("").parts)).removesuffix(
            ".__init__"
        )
        for p in package.rglob("*.py")
        if p.parent != package / "generated"  # emitted code, loaded by path, not modules
    }
    skipped = {"pumptrack.__main__", "pumptrack.data"}  # the entry point; a data folder
    assert sorted(modules - documented - skipped) == []


def test_mypy_is_clean() -> None:
    """mypy over the package with the configuration in pyproject.toml reports no error."""
    run = subprocess.run(
        [sys.executable, "-m", "mypy", "--no-error-summary"],
        capture_output=True,
        text=True,
        cwd=REPO,
    )
    assert run.returncode == 0, run.stdout + run.stderr

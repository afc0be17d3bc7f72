"""Every script in examples/ runs and prints its result (they are the user's first steps)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pumptrack.sources import REPO

SCRIPTS = sorted((REPO / "examples").glob("*.py"))


def test_there_are_examples() -> None:
    assert {p.stem for p in SCRIPTS} >= {
        "change_the_rider", "your_own_bounds", "in_your_casadi_problem", "a_track_of_your_own",
    }  # fmt: skip


@pytest.mark.slow  # each script is a new process that solves (a user's track: derived, built)
@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_runs(script, tmp_path) -> None:
    env_cache = {"PUMPTRACK_CACHE_DIR": str(tmp_path / "cache")} if "track" in script.stem else {}
    proc = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, cwd=tmp_path,
        env={**os.environ, **env_cache}, timeout=300,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "Solve_Succeeded" in proc.stdout or "iterations" in proc.stdout


def test_the_readmes_python_runs(tmp_path) -> None:
    """The README's Python API block runs as printed, and its solves succeed."""
    text = (REPO / "README.md").read_text(encoding="utf-8")
    (block,) = text.split("```python\n")[1:2]
    source = block.split("```", 1)[0]
    script = tmp_path / "readme.py"
    script.write_text(source + "\nassert result.success and lap.success and acc.shape == (1000,)\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr

"""Every script in examples/ runs and prints its result (they are the user's first steps)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from pumptrack import tracks
from pumptrack.sources import REPO
from pumptrack.tracks.__main__ import show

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


TRACK_FILES = sorted((REPO / "examples" / "tracks").glob("*.toml"))


@pytest.mark.slow  # each a SymPy derivation of its jet on first use
@pytest.mark.parametrize("path", TRACK_FILES, ids=lambda p: p.stem)
def test_the_realistic_track_files_are_what_they_say(path) -> None:
    """examples/tracks/: each loads, and its height range and length are its comments' numbers
    (the track files of the rider guide's ideal-against-realistic table)."""
    track = tracks.load(path)
    said = show(str(path))
    assert track.spec.name == path.stem and "model: realistic" in said
    numbers = {
        "small-loop": "path length over one lap: 31.2",
        "big-loop": "path length over one lap: 62.4",
        "rhythm-straight": "height: -0.000 to 0.350 m", "downhill-rollers": "length = 18",
        "double": "height: -0.000 to 0.600 m",
    }  # fmt: skip
    assert numbers[path.stem] in said

"""The package's command line: python -m pumptrack, the pumptrack console command, --version."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import pumptrack
from pumptrack.sources import REPO


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, cwd=REPO, timeout=120)


def test_version_everywhere() -> None:
    for cmd in ([sys.executable, "-m", "pumptrack", "--version"],
                [sys.executable, "-m", "pumptrack.solve", "--version"]):  # fmt: skip
        out = _run(*cmd)
        assert out.returncode == 0 and out.stdout.strip() == f"pumptrack {pumptrack.__version__}"


@pytest.mark.slow  # two new processes
def test_console_command_dispatches_to_the_modules() -> None:
    script = Path(sys.executable).parent / "pumptrack"
    assert script.is_file(), "pip install -e . installs the pumptrack command"
    listed = _run(str(script), "tracks", "list")
    assert listed.returncode == 0 and listed.stdout.split()[0] == "oval"
    same = _run(sys.executable, "-m", "pumptrack.tracks", "list")
    assert listed.stdout == same.stdout


@pytest.mark.slow  # two new processes
def test_unknown_command_is_one_line_and_exit_2() -> None:
    out = _run(sys.executable, "-m", "pumptrack", "fly")
    assert out.returncode == 2 and out.stderr == (
        "error: unknown command 'fly' (commands: solve, simulate, tracks, sweep, view, compare)\n"
    )
    assert _run(sys.executable, "-m", "pumptrack").returncode == 2

"""Where a result came from: versions, the commit, the command and the track's spec hash.

Recorded in summary.json as ``provenance`` so that a run can be traced and repeated.
"""

from __future__ import annotations

import datetime as dt
import platform
import re
import subprocess
import sys
from functools import cache
from importlib.metadata import version
from pathlib import Path

import casadi
import numpy

from pumptrack import __version__
from pumptrack.sources import REPO, in_checkout


@cache
def git_commit() -> str | None:
    """The checkout's commit (with ``-dirty`` when it has changes), or None outside one (an
    installed package) or without git."""
    if not in_checkout():
        return None
    try:
        out = subprocess.run(
            ["git", "-C", str(REPO), "describe", "--always", "--dirty", "--abbrev=40"],
            capture_output=True, text=True, timeout=10, check=True,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


@cache
def ipopt_version() -> str | None:
    """IPOPT's version, read from the versioned library file CasADi ships (None if absent)."""
    for path in sorted(Path(casadi.__file__).parent.glob("libipopt*")):
        match = re.search(r"\.(\d+\.\d+\.\d+)$", path.name) or re.search(
            r"-(\d+\.\d+\.\d+)\.", path.name
        )
        if match:
            return match.group(1)
    return None


def record(track_hash: str, argv: list[str] | None = None, module: str = "pumptrack.solve") -> dict:
    """summary.json's ``provenance`` entry (``module``: the command that ran)."""
    command = ["python", "-m", module, *(sys.argv[1:] if argv is None else argv)]
    return {
        "pumptrack": __version__,
        "git_commit": git_commit(),
        "python": platform.python_version(),
        "casadi": casadi.CasadiMeta.version(),
        "ipopt": ipopt_version(),
        "sympy": version("sympy"),  # not imported: a solve does not need SymPy
        "numpy": numpy.__version__,
        "command": command,
        "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
        "track_hash": track_hash,
    }

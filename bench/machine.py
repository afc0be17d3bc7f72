"""Where the benchmark ran: CPU, cores, versions, compiler and the sources' commit."""

from __future__ import annotations

import contextlib
import os
import platform
import subprocess
from datetime import UTC, datetime
from pathlib import Path

import casadi as ca
import numpy as np

from bench.paths import REPO
from pumptrack import native


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or the platform's guess)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def source_version() -> str:
    """The repository's commit, "-dirty" when the working tree has changes (or "unknown")."""
    git = ["git", "describe", "--always", "--dirty"]
    with contextlib.suppress(OSError):
        proc = subprocess.run(git, cwd=REPO, capture_output=True, text=True)
        if proc.returncode == 0:
            return proc.stdout.strip()
    return "unknown"


def machine() -> dict:
    """Where the benchmark ran, and on which sources."""
    cc = subprocess.run([*native.compiler(), "--version"], capture_output=True, text=True)
    return {
        "commit": source_version(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": len(os.sched_getaffinity(0)),
        "python": platform.python_version(),
        "casadi": ca.CasadiMeta.version(),
        "numpy": np.__version__,
        "compiler": (cc.stdout.splitlines() or ["unknown"])[0],
        "platform": platform.platform(),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }

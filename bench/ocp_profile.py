"""Where a native OCP solve spends its time: IPOPT's own timing statistics and Linux perf."""

from __future__ import annotations

import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from bench.paths import REPO
from bench.plan import Plan
from pumptrack.guess import Guess
from pumptrack.nlp import build_nlp
from pumptrack.ocp import solve
from pumptrack.problem import OcpSettings


def c_stdout(fn: Callable[[], object]) -> str:
    """What fn writes to file descriptor 1 (IPOPT prints from C, past sys.stdout)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile() as f:
        os.dup2(f.fileno(), 1)
        try:
            fn()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        f.seek(0)
        return f.read().decode(errors="replace")


IPOPT_TIMING = re.compile(r"^\s*(\w[\w ]*?)\.{2,}:.*wall:\s*([\d.]+)\)", re.MULTILINE)


def ipopt_timing(
    settings: OcpSettings, guess: Guess, repeats: int
) -> dict[str, float]:
    """IPOPT's own timing statistics [s, wall] of native solves, median per entry."""
    extra = {"ipopt": {"print_level": 3, "print_timing_statistics": "yes"}}
    nlp = build_nlp(settings, "native", solver_options=extra)
    runs: dict[str, list[float]] = {}
    for _ in range(repeats):
        text = c_stdout(lambda: solve(settings, guess=guess, nlp=nlp))
        for name, wall in IPOPT_TIMING.findall(text):
            runs.setdefault(name, []).append(float(wall))
    return {name: statistics.median(values) for name, values in runs.items()}


PERF_LINE = re.compile(r"^\s*([\d.]+)%\s+(\S+)", re.MULTILINE)
PROFILE_SNIPPET = """from pumptrack.guess import Guess
from pumptrack.initial_guesses import passive_guess
from pumptrack.nlp import build_nlp
from pumptrack.ocp import solve
from pumptrack.problem import OcpSettings
s = OcpSettings(T={T!r}, h={h!r}); g = passive_guess(s); nlp = build_nlp(s, "native")
for _ in range({solves}):
    solve(s, guess=g, nlp=nlp)
"""


def perf_profile(plan: Plan, folder: Path, solves: int = 40) -> dict:
    """Shares [%] of CPU samples per library over repeated native solves (Linux perf)."""
    if plan.quick:
        return {"skipped": "--quick"}
    if shutil.which("perf") is None:
        return {"skipped": "perf is not installed"}
    data = folder / "perf.data"
    code = PROFILE_SNIPPET.format(T=plan.settings.T, h=plan.settings.h, solves=solves)
    record = ["perf", "record", "-q", "-o", str(data), sys.executable, "-c", code]
    if subprocess.run(record, cwd=REPO, capture_output=True).returncode != 0:
        return {"skipped": "perf record failed (perf_event_paranoid?)"}
    report = ["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "dso", "-q"]
    text = subprocess.run(report, capture_output=True, text=True).stdout
    shares = {lib: float(pct) for pct, lib in PERF_LINE.findall(text)[:8]}
    return {"solves": solves, "percent_by_library": shares}

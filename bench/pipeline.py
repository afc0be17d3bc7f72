"""Benchmark 4: wall times of derive, the cffi build and the solve, from subprocesses."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.paths import REPO
from bench.plan import Plan
from bench.timing import Run, alternate, stat


def run_child(
    args: list[str], cache: Path | None = None, extra_env: dict[str, str] | None = None
) -> tuple[float, str]:
    """Wall time [s] and stdout of ``python args...`` from the repository root."""
    env = dict(os.environ, **(extra_env or {}))
    if cache is not None:
        env["PUMPTRACK_CACHE_DIR"] = str(cache)
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *args], cwd=REPO, env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"python {' '.join(args)} failed:\n{proc.stdout}{proc.stderr}")
    return wall, proc.stdout


BUILD_SNIPPET = "from pumptrack import native; print(native.ensure_built()[1])"


def pipeline_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 4 from subprocesses: derive, the cffi build, the solve cold and warm."""

    def fresh() -> Path:
        return Path(tempfile.mkdtemp(dir=folder))

    warm = fresh()
    run_child(["-c", BUILD_SNIPPET], warm)
    solve_cmd = ["-m", "pumptrack.solve", "--quiet", "--no-figures", *plan.solve_args]

    def build() -> dict[str, float]:
        wall, out = run_child(["-c", BUILD_SNIPPET], fresh())
        return {"wall_s": wall, "compile_s": float(out.split()[-1])}

    runs: dict[str, Run] = {
        "cffi_build": build,
        "solve_cold": lambda: {
            "wall_s": run_child([*solve_cmd, "--out", str(fresh())], fresh())[0]
        },
        "solve_warm": lambda: {"wall_s": run_child([*solve_cmd, "--out", str(fresh())], warm)[0]},
        "import": lambda: {"wall_s": run_child(["-c", "import pumptrack.solve"], warm)[0]},
    }
    if plan.derive:
        runs["derive"] = lambda: {"wall_s": run_child(["-m", "derive", "--out", str(fresh())])[0]}
    samples = alternate(runs, plan.repeats)
    out: dict = {k: {key: stat(v) for key, v in s.items()} for k, s in samples.items()}
    out.setdefault("derive", {"skipped": "--quick"})
    out["solve_args"] = list(plan.solve_args)
    return out

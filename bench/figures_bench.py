"""Benchmark 7: the default command end to end with all its figures, against --no-figures.

Both are ``python -m pumptrack.solve --quiet`` in a new process with a warm cache, alternated
in this run; the ratio is with / without; besides the wall time, the CPU time of the process
and its workers. The default draws the figures in as many worker processes as cores are idle;
the full run adds them drawn in the process alone (``PUMPTRACK_JOBS=1``) and in two workers
(``PUMPTRACK_JOBS=2``), the size of ride.html and, when the system's Chromium and
playwright are there, its load time in headless Chromium (to the first frame drawn), and the
time and size of the MP4 and GIF (``python -m pumptrack.view --mp4 --gif``, once).
"""

from __future__ import annotations

import resource
import shutil
import tempfile
import time
from pathlib import Path

from bench.pipeline import BUILD_SNIPPET, run_child
from bench.plan import Plan
from bench.timing import Run, alternate, stat


def _children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes and their own children.

    On a shared machine the wall time also counts other users' load; the CPU time does not.
    """
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _viewer_load(html: Path, repeats: int) -> dict:
    """Load time of ride.html in headless Chromium, or why it was not measured."""
    from pumptrack.view import browser

    if shutil.which(browser.CHROMIUM) is None:
        return {"skipped": f"no Chromium at {browser.CHROMIUM}"}
    try:
        visits = [browser.visit(html, play_seconds=0.2) for _ in range(repeats)]
    except ImportError:
        return {"skipped": "playwright is not installed"}
    return {
        "load_s": stat([v.load_seconds for v in visits]),
        "errors": sorted({e for v in visits for e in v.errors}),
    }


def _animations(folder: Path, cache: Path) -> dict:
    """Wall time of writing ride.mp4 and ride.gif once, and their sizes."""
    start = time.perf_counter()
    run_child(["-m", "pumptrack.view", str(folder), "--mp4", "--gif", "--quiet"], cache)
    wall = time.perf_counter() - start
    return {
        "wall_s": wall,
        **{f"{fmt}_bytes": (folder / f"ride.{fmt}").stat().st_size for fmt in ("mp4", "gif")},
    }


def figures_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 6 from subprocesses with a warm cache (library built, plotly packed)."""
    warm = Path(tempfile.mkdtemp(dir=folder))
    run_child(["-c", BUILD_SNIPPET], warm)
    solve = ["-m", "pumptrack.solve", "--quiet", *plan.solve_args]
    first = Path(tempfile.mkdtemp(dir=folder))
    run_child([*solve, "--out", str(first)], warm)  # packs plotly.js into the cache

    def timed(*extra: str, env: dict[str, str] | None = None) -> Run:
        def sample() -> dict[str, float]:
            out = tempfile.mkdtemp(dir=folder)
            before = _children_cpu()
            wall = run_child([*solve, *extra, "--out", out], warm, env)[0]
            return {"wall_s": wall, "cpu_s": _children_cpu() - before}

        return sample

    runs: dict[str, Run] = {"figures": timed(), "no_figures": timed("--no-figures")}
    if not plan.quick:
        runs["figures_serial"] = timed(env={"PUMPTRACK_JOBS": "1"})
        runs["figures_parallel"] = timed(env={"PUMPTRACK_JOBS": "2"})
    samples = alternate(runs, plan.repeats)
    out: dict = {k: {key: stat(v) for key, v in s.items()} for k, s in samples.items()}
    out["ratio"] = out["figures"]["wall_s"]["median"] / out["no_figures"]["wall_s"]["median"]
    out["figures_written"] = sorted(p.name for p in first.glob("*.png"))
    out["ride_html_bytes"] = (first / "ride.html").stat().st_size
    out["solve_args"] = list(plan.solve_args)
    if plan.quick:
        out["viewer"] = out["animation"] = {"skipped": "--quick"}
    else:
        out["viewer"] = _viewer_load(first / "ride.html", plan.repeats)
        out["animation"] = _animations(first, warm)
    return out

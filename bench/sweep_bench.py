"""Benchmark 7: parameter sweeps on Dask (issue 13). Throughput with 1 and 2 local worker
processes, the per-point overhead against solving the same points in this process, and what warm
starts along a grid axis save.

The points are a grid of the benchmark's OCP (the paper's; T = 0.2 s with --quick) over rider
mass and the upper link bound. Each contender solves all of them: ``in_process`` calls the
workers' own function (:func:`pumptrack.sweep.task.solve_point`: solve, passive comparison,
summary) in a loop here; ``workers_1`` and ``workers_2`` run the whole sweep (submission, the
workers, storing each point durably, results.parquet) into a fresh folder on a local cluster of
that many processes, started (and warmed up by one untimed sweep) before the timing; ``warm_*``
run it on the one-worker cluster with ``--warm-start`` along one axis, against ``workers_1``'s
cold starts of the same points.

The machine is shared, so besides wall times the benchmark records what load does not change
much: CPU time per point (the client's and the workers', against this process's) and the points
in flight (the points' wall times on the workers over the sweep's: 2 when two workers are never
idle), with the machine's load average; and ``ceiling``, what two processes can gain here at
all: the throughput of two copies of a pure CPU loop run at once against one copy alone (2 on
two free cores, 1 when the machine gives us one core's worth).
"""

from __future__ import annotations

import logging
import os
import statistics
import subprocess
import sys
import time
from functools import partial
from pathlib import Path

from distributed import Client, LocalCluster

from bench.plan import Plan
from bench.timing import Run, alternate, stat
from pumptrack.sweep.points import resolve
from pumptrack.sweep.run import run
from pumptrack.sweep.spec import read
from pumptrack.sweep.store import Store
from pumptrack.sweep.task import solve_point

#: grid of the full run (rider mass [kg], upper link bound [m]); --quick takes 2 x 2 of it
M_R = (60.0, 68.0, 76.0, 84.0, 92.0, 100.0)
L_MAX = (0.55, 0.6)
#: the pure CPU loop of the ``ceiling`` contender (about 0.3 s)
SPIN = "x = 0\nfor i in range(5_000_000):\n    x += i\n"
#: the axes whose warm starts are measured, by the name the results use
WARM_AXES = {"m_r": "m_r", "l_max": "l_bounds[1]"}


def _sweep_file(folder: Path, plan: Plan) -> Path:
    m_r, l_max = (M_R[:2], L_MAX) if plan.quick else (M_R, L_MAX)
    path = folder / "bench.sweep.toml"
    path.write_text(
        f"[base]\nT = {plan.settings.T}\n[grid]\nm_r = {list(m_r)}\n"
        f'"l_bounds[1]" = {list(l_max)}\n',
        encoding="utf-8",
    )
    return path


def ceiling() -> dict[str, float]:
    """How much faster two CPU-bound processes get through twice the work than one does once."""

    def spin(copies: int) -> float:
        start = time.perf_counter()
        procs = [subprocess.Popen([sys.executable, "-c", SPIN]) for _ in range(copies)]
        for proc in procs:
            proc.wait()
        return time.perf_counter() - start

    one, two = spin(1), spin(2)
    return {"one_s": one, "two_s": two, "ceiling": 2 * one / two}


def sweep_bench(plan: Plan, tmp: Path) -> dict:
    """Points per second with 1 and 2 workers, per-point overhead, warm-start savings."""
    folder = tmp / "sweep"
    folder.mkdir()
    sweep = read(_sweep_file(folder, plan))
    points = resolve(sweep)
    counter = iter(range(10**6))
    clusters = {
        n: LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                        silence_logs=logging.CRITICAL)  # fmt: skip
        for n in (1, 2)
    }
    clients = {n: Client(c) for n, c in clusters.items()}
    try:

        def sweep_run(n: int, warm_axis: str | None = None) -> dict[str, float]:
            store = Store(folder / f"run-{next(counter)}", sweep, points)
            store.open()
            start, cpu = time.perf_counter(), time.process_time()
            outcome = run(store, clients[n], warm_axis=warm_axis, quiet=True)
            seconds, cpu = time.perf_counter() - start, time.process_time() - cpu
            rows = list(store.stored().values())
            if outcome.done != len(points):
                raise RuntimeError(f"the benchmark's sweep failed: {outcome.statuses}")
            worker_cpu = sum(r["point_cpu_seconds"] for r in rows)
            return {
                "per_point_s": seconds / len(points),
                "points_per_s": len(points) / seconds,
                "cpu_per_point_s": (cpu + worker_cpu) / len(points),
                "client_cpu_per_point_s": cpu / len(points),
                "in_flight": sum(r["point_seconds"] for r in rows) / seconds,
                "iterations": statistics.mean(r["ipopt_iterations"] for r in rows),
                "solve_s": sum(r["solve_seconds"] for r in rows),
            }

        def in_process() -> dict[str, float]:
            start, cpu = time.perf_counter(), time.process_time()
            for p in points:
                solve_point(p.id, p.opts)
            return {
                "per_point_s": (time.perf_counter() - start) / len(points),
                "cpu_per_point_s": (time.process_time() - cpu) / len(points),
            }

        for n in clients:
            sweep_run(n)  # warm-up: imports, the native library, the tracks on every worker
        contenders: dict[str, Run] = {
            "in_process": in_process,
            "ceiling": ceiling,
            "workers_1": partial(sweep_run, 1),
            "workers_2": partial(sweep_run, 2),
            **{f"warm_{k}": partial(sweep_run, 1, axis) for k, axis in WARM_AXES.items()},
        }
        load_start = os.getloadavg()[0]
        samples = alternate(contenders, plan.repeats)
    finally:
        for n in sorted(clients, reverse=True):  # reverse order: each restores the log level
            clients[n].close()
            clusters[n].close()
    result: dict = {
        "points": len(points),
        #: the machine is shared: its load (1-minute average) when the contenders ran
        "load_average": {"start": load_start, "end": os.getloadavg()[0]},
        "T": plan.settings.T,
        "grid": {a.name: list(a.values) for a in sweep.grid},
        "contenders": {
            name: {key: stat(values) for key, values in s.items()} for name, s in samples.items()
        },
    }
    c = result["contenders"]
    result["speedup_2_workers"] = (
        c["workers_2"]["points_per_s"]["median"] / c["workers_1"]["points_per_s"]["median"]
    )
    result["overhead"] = (
        c["workers_1"]["per_point_s"]["median"] / c["in_process"]["per_point_s"]["median"] - 1
    )
    #: the same in CPU time (the client's and the worker's against this process's): what the
    #: sweep costs whatever else the machine runs
    result["cpu_overhead"] = (
        c["workers_1"]["cpu_per_point_s"]["median"] / c["in_process"]["cpu_per_point_s"]["median"]
        - 1
    )
    return result

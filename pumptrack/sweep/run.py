"""Running a sweep on Dask: the points still missing from the output folder, each stored as it
finishes.

Dask does the scheduling and the resilience: every point is one task (``Client.submit``, one
thread per worker process), ``retries`` re-runs a task that raised, the scheduler re-runs the
tasks of a worker that died (and gives up on a point that killed ``allowed-failures`` workers:
that point is recorded as an error), and ``as_completed`` hands back each point as it finishes,
in whatever order. This module only stores what comes back and, with a warm-start axis, submits
a point once the neighbour it starts from is back.
"""

from __future__ import annotations

import logging
import os
import signal
import time
import uuid
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

from distributed import Client, Future, LocalCluster, WorkerPlugin, as_completed

from pumptrack.sweep import warm
from pumptrack.sweep.native_once import NativeOnce
from pumptrack.sweep.points import Point
from pumptrack.sweep.progress import Progress
from pumptrack.sweep.spec import SweepError
from pumptrack.sweep.store import Store
from pumptrack.sweep.task import solve_point

#: times Dask re-runs a point whose task raised before the error is recorded
RETRIES = 1
#: how long to wait for the first worker of a running cluster [s]
WORKER_TIMEOUT = 60.0
#: longest error message kept in a row
ERROR_CHARS = 300


@dataclass
class Outcome:
    """What one run did."""

    points: int  #: points of the sweep
    stored_before: int  #: already in the output folder at the start
    submitted: int = 0
    done: int = 0  #: stored, IPOPT succeeded
    failed: int = 0  #: stored, IPOPT failed or the point raised
    lost: int = 0  #: cancelled with the cluster (not stored: a restart runs them)
    retried: int = 0  #: stored failed points run again (--retry-failed)
    #: ids of the points running when the run was interrupted (not stored: a restart runs them)
    interrupted_points: list[str] = field(default_factory=list)
    statuses: Counter = field(default_factory=Counter)
    iterations: dict[str, list[int]] = field(default_factory=lambda: {"cold": [], "warm": []})
    seconds: float = 0.0
    interrupted: bool = False

    def summary(self, out: Path) -> str:
        """The lines printed at the end of a run."""
        ran = self.done + self.failed
        rate = ran / self.seconds if self.seconds > 0 else 0.0
        lines = [
            f"sweep: {self.points} points: {self.done} solved and {self.failed} failed in this "
            f"run, {self.stored_before} stored before; {self.seconds:.1f} s "
            f"({rate:.2f} points/s)",
        ]
        if self.statuses:
            lines.append("status: " + ", ".join(f"{k} {v}" for k, v in self.statuses.most_common()))
        for kind, its in self.iterations.items():
            if its:
                lines.append(f"IPOPT iterations, {kind} starts: {len(its)} points, "
                             f"mean {sum(its) / len(its):.1f}")  # fmt: skip
        if self.retried:
            lines.append(f"retried {self.retried} stored points that had failed")
        if self.interrupted_points:
            lines.append(f"interrupted: {len(self.interrupted_points)} points were running "
                         "(recorded in sweep.json as interrupted, not stored)")  # fmt: skip
        missing = self.points - self.stored_before - ran + self.retried
        if missing:
            lines.append(f"{missing} points not run: run the same command again to run them")
        lines.append(f"wrote results.parquet and sweep.json to {out}/")
        return "\n".join(lines)

    def as_dict(self) -> dict[str, Any]:
        """For sweep.json's record of the run."""
        return {
            "stored_before": self.stored_before,
            "submitted": self.submitted,
            "done": self.done,
            "failed": self.failed,
            "lost": self.lost,
            "statuses": dict(self.statuses),
            "seconds": round(self.seconds, 3),
            "interrupted": self.interrupted,
            "retried": self.retried,
            "interrupted_points": self.interrupted_points,
        }


class IgnoreInterrupt(WorkerPlugin):
    """The local cluster's workers ignore Ctrl-C: it reaches every process of the terminal's
    group, and the client alone handles it (storing what finished, closing the cluster)."""

    name = "pumptrack-ignore-interrupt"

    def setup(self, worker: Any) -> None:
        """Runs in the worker's process (and in one the nanny restarts)."""
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def connect(scheduler: str | None, workers: int | None) -> tuple[Client, LocalCluster | None]:
    """A client of the running cluster at ``scheduler`` (waiting for ``workers`` of its workers,
    default 1), or of a new local cluster of ``workers`` processes (default: one per core)."""
    if scheduler is None:
        cluster = LocalCluster(
            n_workers=workers or os.cpu_count() or 1,
            threads_per_worker=1,
            processes=True,
            dashboard_address=":0",  # a free port: another cluster may hold Dask's default
            silence_logs=logging.CRITICAL,
        )
        client = Client(cluster)
        client.register_plugin(IgnoreInterrupt(), name=IgnoreInterrupt.name)
        return client, cluster
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError) as exc:
        raise SweepError(f"cannot connect to the Dask scheduler at {scheduler}: {exc}") from exc
    try:
        client.wait_for_workers(workers or 1, timeout=WORKER_TIMEOUT)
    except TimeoutError as exc:
        client.close()
        raise SweepError(
            f"the scheduler at {scheduler} has fewer than {workers or 1} workers after "
            f"{WORKER_TIMEOUT:g} s (start them with: dask worker {scheduler})"
        ) from exc
    return client, None


def reason(row: dict[str, Any]) -> str | None:
    """Why a stored point failed, in one line (None for a solved one): the solver's status
    with its iterations and constraint violation, or the error the point raised."""
    if row.get("success"):
        return None
    status = str(row.get("status"))
    if status.startswith("error:"):
        return status
    its, viol = row.get("ipopt_iterations"), row.get("max_path_violation")
    where = f" after {its} iterations" if its is not None else ""
    gap = f", constraint violation {viol:.1e}" if isinstance(viol, float) else ""
    return f"{row.get('solver', 'the solver')} stopped: {status}{where}{gap}"


def _error(exc: BaseException) -> str:
    """A task's exception as one short line."""
    text = " ".join(str(exc).split())
    return f"error: {type(exc).__name__}: {text}"[:ERROR_CHARS]


def _track_keys(points: list[Point]) -> list[dict[str, Any]]:
    """One options dict per distinct track (with its parameters) of the sweep."""
    seen: dict[str, dict[str, Any]] = {}
    for p in points:
        key = repr((p.opts.get("track"), sorted((p.opts.get("param") or {}).items())))
        seen.setdefault(key, {k: p.opts[k] for k in ("track", "param") if k in p.opts})
    return list(seen.values())


def run(
    store: Store,
    client: Client | None,
    keep_trajectories: bool = False,
    warm_axis: str | None = None,
    stream: TextIO | None = None,
    quiet: bool = False,
    retry_failed: bool = False,
) -> Outcome:
    """Run the points missing from the (opened) store on ``client``'s cluster (None: there are
    none), and with ``retry_failed`` the stored ones that failed, each stored as it finishes;
    results.parquet and sweep.json are written at the end, also on KeyboardInterrupt (which
    passes through)."""
    nworkers = sum(client.nthreads().values()) if client is not None else 0
    address = client.scheduler.address if client is not None else None
    store.begin({"scheduler": address, "threads": nworkers, "warm_start": warm_axis,
                 "keep_trajectories": keep_trajectories, "retry_failed": retry_failed})  # fmt: skip
    points = store.points
    stored = store.stored()
    if retry_failed:
        stored = {k: row for k, row in stored.items() if row.get("success")}
    outcome = Outcome(points=len(points), stored_before=len(store.stored()))
    outcome.retried = outcome.stored_before - len(stored)
    progress = Progress(len(points), len(stored), stream, quiet)
    try:
        todo = [p for p in points if p.id not in stored]
        if todo:
            if client is None:
                raise SweepError(f"{len(todo)} points to run and no cluster")
            client.register_plugin(NativeOnce(_track_keys(todo)), name=NativeOnce.name)
            _run(client, store, todo, progress, outcome, keep_trajectories, warm_axis, nworkers)
    except KeyboardInterrupt:
        outcome.interrupted = True
        raise
    finally:
        progress.close()
        outcome.seconds = time.perf_counter() - progress.start
        store.finish(outcome.as_dict())
    return outcome


def _run(
    client: Client,
    store: Store,
    todo: list[Point],
    progress: Progress,
    outcome: Outcome,
    keep_trajectories: bool,
    warm_axis: str | None,
    nworkers: int,
) -> None:
    plan = warm.chains(store.sweep, todo, warm_axis, nworkers)
    token = uuid.uuid4().hex[:8]
    pending: dict[str, Point] = {}

    def submit(point: Point, neighbour: Future | None = None) -> Future:
        future = client.submit(
            solve_point, point.id, point.opts, keep_trajectories, point.id in plan.after,
            neighbour, key=f"pumptrack-point-{point.id}-{token}", retries=RETRIES, pure=False,
        )  # fmt: skip
        pending[str(future.key)] = point
        outcome.submitted += 1
        return future

    completed = as_completed([submit(p) for p in plan.heads])
    try:
        _collect(completed, pending, store, progress, outcome, plan, submit)
    except KeyboardInterrupt:
        outcome.interrupted_points = sorted(p.id for p in pending.values())
        raise


def _collect(
    completed: as_completed, pending: dict[str, Point], store: Store, progress: Progress,
    outcome: Outcome, plan: warm.Chains, submit: Callable[..., Future],
) -> None:  # fmt: skip
    """Store each point as it comes back; submit the point that starts from it."""
    for future in completed:
        point = pending.pop(str(future.key))
        solved = future.status == "finished"
        if future.cancelled():
            outcome.lost += 1
            continue
        if solved:
            result = future.result()
            row = {"success": result["row"]["ipopt_success"], **result["row"]}
            kind = "warm" if row["warm_from"] else "cold"
            outcome.iterations[kind].append(row["ipopt_iterations"])
        else:
            row = {"status": _error(future.exception()), "success": False}
        row["reason"] = reason(row)
        store.put(point, row, result["trajectory"] if solved else None)
        ok = bool(row["success"])
        outcome.statuses[row["status"] if solved else "error"] += 1
        outcome.done += ok
        outcome.failed += not ok
        progress.update(failed=not ok)
        successor = plan.after.get(point.id)
        if successor is not None:
            completed.add(submit(successor, future if ok else None))  # a failed one: cold

"""The sweep on real Dask clusters: a local cluster of two worker processes started by the
command, and a running cluster (``dask scheduler`` and two ``dask worker`` on 127.0.0.1) used
through ``--scheduler``.

Each run is killed midway (the client, and on the running cluster also a worker) and started
again with the same --out: the folder must end with exactly the full set of points, one row each,
the second run having run only the missing ones. Every solved row must equal a direct
``ocp.solve`` of the same settings (to 1e-9; a warm-started one, which reaches the optimum from
elsewhere, to IPOPT's tolerance), and the point made to fail (a Dask worker preload raises in
its solve, and slows every point by DELAY so that the kill lands midway) must be recorded as an
error while the others are solved.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import dask
import distributed  # noqa: F401  (its config defaults, before dask.config.set adds to them)
import pyarrow.parquet as pq
import pytest

from pumptrack import ocp
from pumptrack.sweep import spec
from pumptrack.sweep.__main__ import main
from pumptrack.sweep.points import resolve, settings_of
from tests.conftest import needs_native

FAILING_M_R = 77.0
DELAY = 0.15  #: [s] added to every point's solve by the preload
#: A Dask worker preload (test harness): every solve sleeps DELAY, the one with m_r = FAILING_M_R
#: raises.
FAULT_PRELOAD = f"""
import time
from pumptrack.sweep import task

_solve = task.solve_problem


def _faulty(settings, *args, **kwargs):
    time.sleep({DELAY})
    if settings.params.m_r == {FAILING_M_R}:
        raise RuntimeError("injected failure")
    return _solve(settings, *args, **kwargs)


def dask_setup(worker):
    task.solve_problem = _faulty
"""
SWEEP = f"""
[base]
T = 1.0

[grid]
m_r = [60.0, 70.0, {FAILING_M_R}, 85.0, 95.0]
"l_bounds[1]" = [0.5, 0.59559]
"""
N_POINTS = 10


@pytest.fixture
def sweep_file(tmp_path: Path) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(SWEEP)
    (tmp_path / "fault.py").write_text(FAULT_PRELOAD)
    return path


def _command(sweep_file: Path, out: Path, *extra: str) -> list[str]:
    return [sys.executable, "-m", "pumptrack.sweep", str(sweep_file), "--out", str(out), *extra]


def _stored(out: Path) -> int:
    return len(_stored_ids(out))


def _stored_ids(out: Path) -> set[str]:
    folder = out / "points"
    return {p.stem for p in folder.glob("*.json")} if folder.is_dir() else set()


def _wait_for(condition, timeout: float = 120.0) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            raise AssertionError("timed out")
        time.sleep(0.02)


def _check_folder(sweep_file: Path, out: Path, before: set[str], second: str) -> None:
    """Exactly the full set, one row per point, the second run ran only the missing ones (those
    not ``before`` it), every solved row equals a direct solve, the injected failure is
    recorded."""
    points = resolve(spec.read(sweep_file))
    killed_at = len(before)
    failing = {p.id for p in points if p.varied["m_r"] == FAILING_M_R}
    failed_now = len(failing - before)
    solved_now = N_POINTS - killed_at - failed_now
    assert f"{solved_now} solved and {failed_now} failed in this run" in second
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["id"] for r in rows] == [p.id for p in points]  # each once, in the design's order
    runs = json.loads((out / "sweep.json").read_text())["runs"]
    assert len(runs) == 2 and runs[0].get("killed") and runs[1]["end"] is not None
    assert runs[1]["stored_before"] == killed_at and runs[1]["submitted"] == N_POINTS - killed_at
    assert 0 < killed_at < N_POINTS
    before_along_m_r = {(p.grid_index[0] + 1, p.grid_index[1]): p.id for p in points}
    for point, row in zip(points, rows, strict=True):
        if point.varied["m_r"] == FAILING_M_R:
            assert row["status"] == "error: RuntimeError: injected failure" and not row["success"]
            continue
        assert row["success"] and row["status"] == "Solve_Succeeded", row["status"]
        settings = settings_of(point.opts)
        direct = ocp.solve(settings)
        if row["warm_from"] is None:  # the same solve as the direct one
            for key, value in (("objective", direct.objective), ("s_T", direct.x[-1, 0])):
                assert math.isclose(row[key], value, rel_tol=1e-9), (key, row[key], value)
            assert row["ipopt_iterations"] == direct.iterations
        else:  # the same optimum reached from elsewhere: equal to IPOPT's tolerance
            assert row["warm_from"] == before_along_m_r[point.grid_index]
            assert math.isclose(row["objective"], direct.objective, rel_tol=settings.tol)
        assert row["settings.params.m_r"] == point.varied["m_r"]
        assert row["settings.l_bounds[1]"] == point.varied["l_bounds[1]"]


@needs_native
def test_local_cluster_killed_and_resumed(sweep_file: Path, tmp_path: Path, capsys) -> None:
    """The first run warm-starts along m_r (the failing point's successor then starts cold)."""
    out = tmp_path / "out"
    preload = [str(tmp_path / "fault.py")]
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps(preload)}
    first = subprocess.Popen(_command(sweep_file, out, "--workers", "2", "--warm-start", "m_r"),
                             env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    try:
        _wait_for(lambda: _stored(out) >= 4 or first.poll() is not None)
    finally:
        first.kill()  # the client, and with it its local cluster
        first.communicate()
    before = _stored_ids(out)
    with dask.config.set({"distributed.worker.preload": preload}):  # the same run, in-process
        status = main([str(sweep_file), "--out", str(out), "--workers", "2"])
    assert status == 1  # a point failed (recorded)
    _check_folder(sweep_file, out, before, capsys.readouterr().out)
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert any(r["warm_from"] for r in rows if r["id"] in before)  # 4 stored in 2 chains


@pytest.fixture
def running_cluster(tmp_path: Path) -> Iterator[str]:
    """``dask scheduler`` and two ``dask worker`` processes on 127.0.0.1; the address."""
    dask = str(Path(sys.executable).with_name("dask"))
    info = tmp_path / "scheduler.json"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(info)], **quiet)]
    try:
        _wait_for(info.is_file, 60)
        _wait_for(lambda: "address" in info.read_text(), 60)
        address = json.loads(info.read_text())["address"]
        for name in ("w1", "w2"):
            procs.append(subprocess.Popen(
                [dask, "worker", address, "--nthreads", "1", "--name", name, "--no-dashboard",
                 "--host", "127.0.0.1", "--preload", str(tmp_path / "fault.py")], **quiet))
        yield address
    finally:
        for proc in procs:  # the scheduler and the nannies; their worker processes follow them
            proc.kill()
            proc.wait()


@pytest.mark.slow  # a scheduler and two workers as processes; the local cluster's test is quick
@needs_native
def test_running_cluster_worker_and_client_killed(
    sweep_file: Path, tmp_path: Path, running_cluster: str, capsys
) -> None:
    from distributed import Client

    out = tmp_path / "out"
    command = _command(sweep_file, out, "--scheduler", running_cluster, "--workers", "2")
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        _wait_for(lambda: _stored(out) >= 1 or first.poll() is not None)
        with Client(running_cluster, timeout="10s") as client:
            pids = client.run(os.getpid)
        os.kill(min(pids.values()), signal.SIGKILL)  # one worker dies; its nanny restarts it
        _wait_for(lambda: _stored(out) >= 3 or first.poll() is not None)
    finally:
        first.kill()
        first.communicate()
    before = _stored_ids(out)
    assert main(command[3:]) == 1
    _check_folder(sweep_file, out, before, capsys.readouterr().out)
    workers = {r["worker"] for r in pq.read_table(out / "results.parquet").to_pylist()}
    assert len(workers - {None}) >= 2  # the points ran on the cluster's workers


@pytest.mark.slow  # a local cluster started by the command, then stopped with SIGTERM
@needs_native
def test_sigterm_stores_what_finished_and_records_the_running_points(
    sweep_file: Path, tmp_path: Path
) -> None:
    """SIGTERM ends a sweep as Ctrl-C does: exit 130, results.parquet of what finished, and
    sweep.json's run lists the points still running as interrupted (none of them stored)."""
    out = tmp_path / "out"
    preload = [str(tmp_path / "fault.py")]
    env = {**os.environ, "DASK_DISTRIBUTED__WORKER__PRELOAD": json.dumps(preload)}
    run = subprocess.Popen(_command(sweep_file, out, "--workers", "2", "--quiet"), env=env,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE)  # fmt: skip
    try:
        _wait_for(lambda: _stored(out) >= 2 or run.poll() is not None)
        run.send_signal(signal.SIGTERM)
        _, err = run.communicate(timeout=120)
    finally:
        run.kill()
    assert run.returncode == 130, err.decode()
    record = json.loads((out / "sweep.json").read_text())
    last = record["runs"][-1]
    stored = _stored_ids(out)
    assert last["interrupted"] and last["end"] is not None
    assert last["interrupted_points"] and not set(last["interrupted_points"]) & stored
    assert len(pq.read_table(out / "results.parquet")) == len(stored) < N_POINTS

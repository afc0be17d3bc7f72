"""Stopping a solve early: --time-limit, Ctrl-C (SIGINT) and SIGTERM write what the solver has,
with the status, and exit 1 (time limit) or 130 (interrupted); nothing stays stopped after."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from pumptrack import ocp, solve, stop
from pumptrack.sources import REPO


def test_a_time_limit_stops_the_solver_and_writes_its_iterate(tmp_path: Path, capsys) -> None:
    out = tmp_path / "limited"
    argv = ["--quiet", "--no-figures", "--time-limit", "1e-3", "--out", str(out)]
    assert solve.main(argv) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ipopt_status"] == stop.TIME_LIMIT and not summary["ipopt_success"]
    assert summary["ipopt_iterations"] == 0  # set-up took longer: stopped at the first iterate
    assert "did not succeed (time limit)" in capsys.readouterr().err
    # outside the command, nothing is stopped: the paper's problem solves as always
    assert ocp.solve(T=0.5).success


def test_a_bad_time_limit_is_one_line(tmp_path: Path, capsys) -> None:
    assert solve.main(["--quiet", "--time-limit", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--time-limit must be positive" in err


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_solve_within_an_iteration(tmp_path: Path, sig: int) -> None:
    """The realistic rollers' minimum time (about 1,100 iterations) signalled at iteration 20:
    the process writes the iterate with the status 'interrupted' and exits 130."""
    out = tmp_path / "signalled"
    cmd = [sys.executable, "-m", "pumptrack.solve", "--track", "rollers", "--objective",
           "min-time", "--no-figures", "--out", str(out)]  # fmt: skip
    with subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                          text=True) as proc:  # fmt: skip
        assert proc.stdout is not None
        for line in proc.stdout:
            if line.startswith("iter   20"):
                break
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    assert proc.returncode == stop.EXIT_INTERRUPTED, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ipopt_status"] == stop.INTERRUPTED
    assert 20 <= summary["ipopt_iterations"] < 100  # stopped, not run to its end
    assert "interrupted" in err and "Traceback" not in err


@pytest.mark.slow  # the ground-only optimum first (about 10 s), then the sequence loops
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_jump_search_and_its_worker(tmp_path: Path, sig: int) -> None:
    """solve --jumps on the realistic rollers signalled at iteration 20 of the grazing start,
    while the passive start's loop runs in its worker (pumptrack.parallel.Beside): the signal
    reaches both (SIGTERM passed on to the worker), both loops end interrupted, not run to
    their ends (about 1,700 iterations in all), and the process exits 130."""
    out = tmp_path / "jumps"
    cmd = [sys.executable, "-m", "pumptrack.solve", "--track", "rollers", "--objective",
           "min-time", "--jumps", "--no-figures", "--out", str(out)]  # fmt: skip
    env = {**os.environ, "PUMPTRACK_JOBS": "2"}  # the worker, however busy the machine is
    with subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE, text=True) as proc:  # fmt: skip
        assert proc.stdout is not None
        grazing = False
        for line in proc.stdout:
            grazing = grazing or line.startswith("pumptrack: sequence from the grazing start")
            if grazing and line.startswith("iter   20"):
                break
        proc.send_signal(sig)
        said, err = proc.communicate(timeout=120)
    assert proc.returncode == stop.EXIT_INTERRUPTED, err
    assert "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    loops = {c["start"]: c["rounds"] for c in summary["sequences"]}
    assert loops["grazing"][-1]["status"] == stop.INTERRUPTED
    assert loops["passive"][-1]["status"] == stop.INTERRUPTED
    assert sum(r["iterations"] for rounds in loops.values() for r in rounds) < 600
    assert "ground pulling: none (interrupted)" in said

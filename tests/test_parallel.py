"""pumptrack.parallel.Beside: one job in a forked worker beside this process's own work."""

from __future__ import annotations

import os
import sys
import time

import pytest

from pumptrack import parallel, stop

pytestmark = pytest.mark.skipif(sys.platform != "linux", reason="workers are forked on Linux")


def _where(here: bool) -> tuple[int, bool]:
    return os.getpid(), here


def test_the_job_runs_in_a_worker_when_a_core_is_free(monkeypatch) -> None:
    monkeypatch.setenv("PUMPTRACK_JOBS", "2")
    pid, here = parallel.Beside(_where).result()
    assert pid != os.getpid() and not here


def test_the_job_runs_here_on_one_core(monkeypatch) -> None:
    monkeypatch.setenv("PUMPTRACK_JOBS", "1")
    assert parallel.Beside(_where).result() == (os.getpid(), True)


def test_the_workers_exception_is_raised_here(monkeypatch) -> None:
    monkeypatch.setenv("PUMPTRACK_JOBS", "2")

    def fails(here: bool) -> None:
        raise ValueError(f"no answer (here: {here})")

    with pytest.raises(ValueError, match=r"no answer \(here: False\)"):
        parallel.Beside(fails).result()


def test_a_stop_asked_here_reaches_the_workers_solve(monkeypatch) -> None:
    """The worker keeps pumptrack.stop's handler: the SIGINT result() sends once stop() is
    true sets the worker's own request, as Ctrl-C would, and its job ends with that reason."""
    monkeypatch.setenv("PUMPTRACK_JOBS", "2")

    def waits(here: bool) -> str | None:
        end = time.perf_counter() + 30.0
        while stop.REQUEST.reason is None and time.perf_counter() < end:
            time.sleep(0.01)
        return stop.REQUEST.reason

    with stop.stoppable():
        side = parallel.Beside(waits)
        assert side.result(lambda: True) == stop.INTERRUPTED
        assert stop.REQUEST.reason is None  # this process was not asked to stop

"""Independent jobs on the idle cores, in worker processes forked from this one.

Forked workers start in milliseconds with everything this process has imported and computed
(matplotlib, the solution), so short jobs such as drawing one figure each are worth sending
to them; nothing is pickled but the job's index and its result. Workers only pay where cores
are idle: on a busy machine they add their start-up and their own caches to the CPU time and
save no wall time, so the number of workers is the number of cores other processes leave
free now (at least 1: the jobs run here, one after another). "Now" is the kernel's count of
runnable tasks (``/proc/loadavg``), not the load average, which lags by a minute: after a
busy minute it would keep the workers away from cores that are idle again. The jobs run here
too where fork is unavailable (Windows, macOS's default). ``PUMPTRACK_JOBS=N`` sets the
number of workers.

:class:`Beside` runs one job in a forked worker while this process goes on with its own (two
solves on two cores): the worker keeps this process's signal handlers, so that Ctrl-C stops
its solve as it stops this one, and a stop this process alone is asked for (SIGTERM, a time
limit) is passed on to it as SIGINT.
"""

from __future__ import annotations

import gc
import multiprocessing
import os
import signal
import sys
from collections.abc import Callable
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Generic, TypeVar

T = TypeVar("T")
_JOB: Callable | None = None  #: the function the forked workers run (inherited, not pickled)


def usable_cores() -> int:
    """Cores this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def busy_cores() -> float:
    """Cores other processes use now: the runnable tasks but this one (Linux), else the
    one-minute load average."""
    try:
        runnable = Path("/proc/loadavg").read_text().split()[3].split("/")[0]
        return max(int(runnable) - 1, 0)
    except (OSError, IndexError, ValueError):  # not Linux
        try:
            return os.getloadavg()[0]
        except OSError:  # no load average here
            return 0.0


def workers() -> int:
    """Worker processes worth starting now: ``PUMPTRACK_JOBS``, else the cores left idle."""
    if os.environ.get("PUMPTRACK_JOBS"):
        return max(1, int(os.environ["PUMPTRACK_JOBS"]))
    cores = usable_cores()
    return max(1, min(cores, int(cores - busy_cores() + 0.5)))


def _call(index: int):
    assert _JOB is not None
    return _JOB(index)


def _worker_signals() -> None:
    """A worker's signals as a pool expects, whatever handlers the parent had when it forked:
    SIGTERM ends it (Pool.terminate sends it; a parent's stop handler, pumptrack.stop, would
    keep the worker alive and the pool waiting), SIGINT is the parent's to handle."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def run(job: Callable[[int], T], count: int, processes: int | None = None) -> list[T]:
    """``[job(0), ..., job(count - 1)]`` in ``processes`` workers (default :func:`workers`),
    which take the jobs in order."""
    global _JOB
    n = min(workers() if processes is None else processes, count)
    if n <= 1 or sys.platform != "linux":
        return [job(i) for i in range(count)]
    _JOB = job
    gc.freeze()  # the workers' collections then skip (and copy) none of this process's objects
    try:
        with multiprocessing.get_context("fork").Pool(n, initializer=_worker_signals) as pool:
            return pool.map(_call, range(count), chunksize=1)
    finally:
        gc.unfreeze()
        _JOB = None


def _send(job: Callable[[bool], T], pipe: Connection) -> None:
    """A Beside worker: the job's result, or the exception it raised, through the pipe."""
    try:
        pipe.send((True, job(False)))
    except BaseException as exc:  # noqa: BLE001 - the parent raises it again
        pipe.send((False, exc))
    finally:
        pipe.close()


class Beside(Generic[T]):
    """``job(here)`` in a forked worker from now on when a second core is idle (module
    docstring), else when :meth:`result` asks for it, here; ``here`` tells the job which (in
    this process it may print as it goes, in a worker its lines would cut into this one's)."""

    #: how often [s] :meth:`result` looks for the worker's answer and for a stop to pass on
    POLL = 0.1

    def __init__(self, job: Callable[[bool], T]) -> None:
        self.job = job
        self.process: multiprocessing.process.BaseProcess | None = None
        if workers() < 2 or sys.platform != "linux":
            return
        context = multiprocessing.get_context("fork")
        self.pipe, sending = context.Pipe(duplex=False)
        gc.freeze()  # as run(): the worker copies none of this process's objects to collect
        try:
            self.process = context.Process(target=_send, args=(job, sending), daemon=True)
            self.process.start()
        finally:
            gc.unfreeze()
        sending.close()

    def result(self, stop: Callable[[], bool] = lambda: False) -> T:
        """The job's result (its exception raised here); while waiting, SIGINT to the worker
        once ``stop()`` is true."""
        if self.process is None:
            return self.job(True)
        told = False
        while not self.pipe.poll(self.POLL):
            if stop() and not told and self.process.pid is not None:
                os.kill(self.process.pid, signal.SIGINT)
                told = True
        try:
            ok, value = self.pipe.recv()
        except EOFError:  # killed before it answered
            self.process.join()
            code = self.process.exitcode
            raise RuntimeError(f"a worker ended with no answer (exit {code})") from None
        self.process.join()
        if not ok:
            raise value
        return value

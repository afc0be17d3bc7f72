"""A running solve asked to stop early: Ctrl-C (SIGINT), SIGTERM or a time limit.

IPOPT calls the iteration callback (:class:`pumptrack.nlp.Progress`) once per iteration; the
callback reads :data:`REQUEST` and stops the solver within an iteration (IPOPT's
``User_Requested_Stop``, reported as :data:`INTERRUPTED` or :data:`TIME_LIMIT`), and any
later solve of the same run stops at its first iterate, so a continuation or a jump search
ends too. The command then writes what it has with that status. A second Ctrl-C while
stopping raises KeyboardInterrupt as usual. fatrop has no iteration callback here: its solve
runs to its end, and the next one stops.
"""

from __future__ import annotations

import signal
import threading
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

INTERRUPTED, TIME_LIMIT = "interrupted", "time limit"
#: The solver's status when its iteration callback asked it to stop.
USER_STOP = "User_Requested_Stop"
#: The exit status of a command stopped by a signal (128 + SIGINT, as a shell reports it).
EXIT_INTERRUPTED = 130


@dataclass
class Request:
    """Why the run should stop (None: it should not), and when its time is up."""

    reason: str | None = None
    deadline: float | None = None  #: time.perf_counter() at which the time limit is reached

    def now(self) -> str | None:
        """The reason to stop now, the time limit checked."""
        late = self.deadline is not None and time.perf_counter() >= self.deadline
        if self.reason is None and late:
            self.reason = TIME_LIMIT
        return self.reason


#: The process's request: signals are the process's, so there is one.
REQUEST = Request()


def status(solver_status: str) -> str:
    """The solver's status, with a stop the callback asked for named by its reason."""
    if solver_status == USER_STOP and REQUEST.reason is not None:
        return REQUEST.reason
    return solver_status


@contextmanager
def stoppable(time_limit: float | None = None) -> Iterator[Request]:
    """Within: SIGINT and SIGTERM ask the running solve to stop instead of ending the process,
    and the solve stops after ``time_limit`` seconds [s] from now (None: no limit). The request
    is cleared on entry and on exit: read its reason within."""
    REQUEST.reason = None
    REQUEST.deadline = None if time_limit is None else time.perf_counter() + time_limit

    def handler(signum: int, frame: object) -> None:
        if REQUEST.reason == INTERRUPTED and signum == signal.SIGINT:
            raise KeyboardInterrupt
        REQUEST.reason = INTERRUPTED

    signals = (signal.SIGINT, signal.SIGTERM)
    main = threading.current_thread() is threading.main_thread()  # handlers: main thread only
    previous = {s: signal.signal(s, handler) for s in signals} if main else {}
    try:
        yield REQUEST
    finally:
        for s, old in previous.items():
            signal.signal(s, old)
        REQUEST.reason = REQUEST.deadline = None

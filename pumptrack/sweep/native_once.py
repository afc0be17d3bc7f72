"""The native library on every worker, compiled once per machine before the first point.

:mod:`pumptrack.native` publishes a build atomically (a private temporary folder renamed into
place), so processes building at once never load a half-written library; but each of them would
still run the compiler. :class:`NativeOnce` is a Dask worker plugin: as each worker starts (also
one that joins or is restarted later) it takes an exclusive lock on a file in the library cache,
then loads the library and every track of the sweep (a user's track file derives its jet and
builds its library variant on first use). The first worker on a machine builds while the others
wait on the lock; they then find the cache filled and only load it. The lock is released by the
system if its holder dies.
"""

from __future__ import annotations

import fcntl
from collections.abc import Iterable
from typing import Any

from distributed import WorkerPlugin

from pumptrack import native

LOCK_NAME = "build.lock"


def prepare(track_opts: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Load (building under the machine's lock if needed) the library and the tracks' variants.

    Returns whether this process compiled anything (for the tests)."""
    # lazy: the OCP's modules are not needed to take the lock
    from pumptrack.sweep.points import track_of

    root = native.cache_root()
    root.mkdir(parents=True, exist_ok=True)
    with (root / LOCK_NAME).open("a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            base = native.library()
            built = base is not None and base.build_seconds is not None
            for opts in track_opts:
                lib = track_of(opts).library()
                built = built or (lib is not None and lib is not base and
                                  lib.build_seconds is not None)  # fmt: skip
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)
    return {"native": base is not None, "built": built}


class NativeOnce(WorkerPlugin):
    """Prepares each worker for the sweep's tracks (see the module docstring)."""

    name = "pumptrack-native"

    def __init__(self, track_opts: list[dict[str, Any]]) -> None:
        self.track_opts = track_opts

    def setup(self, worker: Any) -> None:
        """Runs in the worker's process as it starts."""
        prepare(self.track_opts)

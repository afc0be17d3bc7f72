"""Where the repository is, found from this package's own location (bench/ is not installed)."""

from __future__ import annotations

from pathlib import Path

#: the repository's root, the folder holding bench/ (the benchmarks' child processes run there,
#: and ``git describe`` reads it)
REPO = Path(__file__).resolve().parents[1]
#: bench/ itself: the default output folder of ``python -m bench``, and where floor.c is
BENCH = REPO / "bench"

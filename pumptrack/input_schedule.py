"""The rider's input u(t) = l'' [m/s^2] of a roll-out: zero, or read from a CSV file.

A file has a header with columns ``t`` [s] and ``u`` [m/s^2] (others are ignored, so a
``trajectory.csv`` of ``pumptrack.solve`` or ``pumptrack.simulate`` can be replayed); rows with
an empty ``u`` are skipped; of rows at the same time (an event's two rows) the last one counts.
The input is held from its row on (zero-order hold, as the solver's
piecewise-constant u), the first value from t = 0 and the last one to the end of the run.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np


class InputFileError(ValueError):
    """A u file is refused: one line naming the file and the problem."""


@dataclass(frozen=True)
class InputSchedule:
    """u(t) piecewise constant: ``values[k]`` on ``[times[k], times[k + 1])``."""

    times: np.ndarray  #: switching times [s], increasing, times[0] <= 0 for a file
    values: np.ndarray  #: u [m/s^2]
    source: str = "u = 0"

    @classmethod
    def zero(cls) -> InputSchedule:
        """The passive ride."""
        return cls(np.array([0.0]), np.array([0.0]))

    def at(self, t: float) -> float:
        """u held at time t (the value of the last switch at or before t)."""
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        return float(self.values[max(k, 0)])

    def next_switch(self, t: float) -> float:
        """The first switching time after t, or inf."""
        k = int(np.searchsorted(self.times, t, side="right"))
        return float(self.times[k]) if k < self.times.size else math.inf


def read(path: Path) -> InputSchedule:
    """The schedule of a CSV file (module docstring); InputFileError if it is malformed."""
    try:
        with open(path, newline="", encoding="utf-8") as handle:
            rows = list(csv.reader(handle))
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"--u {path}: cannot read it ({exc})") from exc
    if not rows:
        raise InputFileError(f"--u {path}: the file is empty")
    header = [name.strip() for name in rows[0]]
    if "t" not in header or "u" not in header:
        raise InputFileError(f"--u {path}: needs a header with columns t and u, got {header}")
    it, iu = header.index("t"), header.index("u")
    times: list[float] = []
    values: list[float] = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) <= max(it, iu) or not row[iu].strip():
            continue
        try:
            t, u = float(row[it]), float(row[iu])
        except ValueError as exc:
            raise InputFileError(f"--u {path}: line {line}: not a number ({exc})") from exc
        if not (math.isfinite(t) and math.isfinite(u)):
            raise InputFileError(f"--u {path}: line {line}: t and u must be finite")
        if times and t < times[-1]:
            raise InputFileError(f"--u {path}: line {line}: t = {t} s goes back in time")
        if times and t == times[-1]:  # an event's two rows: the later one holds from t on
            values[-1] = u
            continue
        times.append(t)
        values.append(u)
    if not times:
        raise InputFileError(f"--u {path}: no rows with a value of u")
    if times[0] > 0.0:
        raise InputFileError(f"--u {path}: the first row is at t = {times[0]} s; it must be <= 0")
    return InputSchedule(np.array(times), np.array(values), str(path))

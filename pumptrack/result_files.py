"""The files every run writes, smooth or hybrid alike: trajectory.csv (named columns with their
units, numbers written to round-trip with ``repr``, a missing value, NaN: the input on the last
row, N in flight, as an empty cell) and summary.json (NaN and inf refused, so that it stays valid
JSON). summary.json's ``trajectory_columns`` is :func:`units` of the same columns, so the header
and the units never disagree.

Whatever the track's coordinate (an angle, a length), every run's files give the distance along
the line in metres beside it (:mod:`pumptrack.tracks.arclength`): trajectory.csv's ``dist_m``
(:func:`distance_column`, from s = 0, laps accumulating) and summary.json's metre forms
(:func:`in_metres`).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pumptrack.tracks import Track
from pumptrack.tracks.arclength import arc_length

#: trajectory.csv's distance along the line, beside the coordinate.
DISTANCE = "dist_m"
DISTANCE_UNIT = "m (along the line from s = 0)"


@dataclass(frozen=True)
class Column:
    """One column: its header, its unit, and a value per row (numbers, or text such as a
    phase name)."""

    name: str
    unit: str
    values: np.ndarray


def _cell(value: object) -> str:
    if isinstance(value, str | np.str_):
        return str(value)
    number = float(value)  # type: ignore[arg-type]
    return "" if np.isnan(number) else repr(number)


def coordinate_unit(track: Track) -> str:
    """The unit of the track's coordinate, from its [units] (``-`` when it has none)."""
    return track.spec.units.get(track.coordinate, "-").split(":")[0].strip()


def distance_column(track: Track, s: np.ndarray) -> Column:
    """trajectory.csv's ``dist_m``: the distance along the line from s = 0 to each s [m]."""
    s = np.asarray(s, dtype=float)
    return Column(DISTANCE, DISTANCE_UNIT, arc_length(track, s).metres(s))


def in_metres(track: Track, s0: float, s_end: float, end: str, target: float | None) -> dict:
    """summary.json's metre forms of a run from s0 to s_end: ``<end>_m`` (the distance along
    the line from s = 0 to s_end), ``distance_m`` (ridden: from s0 to s_end), ``target_m``
    (None without a target) and ``lap_m`` (one lap, closed tracks; else None) [m]."""
    points = [s0, s_end] if target is None else [s0, s_end, target]
    arc = arc_length(track, points)
    m = arc.metres(points)
    return {
        f"{end}_m": float(m[1]),
        "distance_m": float(m[1] - m[0]),
        "target_m": None if target is None else float(m[2]),
        "lap_m": arc.lap_m if track.closed else None,
    }


def units(columns: list[Column]) -> dict[str, str]:
    """Each column's unit, by name, in order."""
    return {c.name: c.unit for c in columns}


def write_summary(path: Path, summary: dict) -> None:
    """summary.json, indented, with NaN/inf refused."""
    path.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def write_trajectory(path: Path, columns: list[Column]) -> None:
    """The columns as a CSV file with a header row."""
    rows = {len(c.values) for c in columns}
    if len(rows) != 1:
        raise ValueError(f"columns of different lengths: {sorted(rows)}")
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow([c.name for c in columns])
        for k in range(rows.pop()):
            writer.writerow([_cell(c.values[k]) for c in columns])

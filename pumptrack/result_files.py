"""The files every run writes, smooth or hybrid alike: trajectory.csv (named columns with their
units, numbers written to round-trip with ``repr``, a missing value, NaN: the input on the last
row, N in flight, as an empty cell) and summary.json (NaN and inf refused, so that it stays valid
JSON). summary.json's ``trajectory_columns`` is :func:`units` of the same columns, so the header
and the units never disagree.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np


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

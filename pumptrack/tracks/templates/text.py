"""The text of a generated track file: numbers written the same way every time, the
[defaults] a template gives (horizon, step, a start speed in m/s as s'), and the CSV of a
sampled track."""

from __future__ import annotations

import math
from pathlib import Path

from pumptrack.arrays import FloatArray

#: Integration step of the generated files' [defaults] [s].
STEP_S = 0.01


def number(x: float) -> str:
    """A float as TOML, to 9 significant digits (the same text for the same value)."""
    return repr(float(f"{x:.9g}"))


def command(kind: str, values: dict[str, object]) -> str:
    """The command line that writes this file again."""
    args = " ".join(f"--{k.replace('_', '-')} {v}" for k, v in values.items() if v is not None)
    return f"python -m pumptrack.tracks new {kind} {args}"


def defaults(horizon: float, speed: float, line_speed: float) -> list[str]:
    """The [defaults] table: the horizon, the step and x0 with the start speed [m/s] as s'
    (s' = speed / ``|c'(0)|``, ``line_speed`` being ``|c'(0)|``)."""
    return [
        "[defaults]",
        f"T = {number(horizon)}  # s: the horizon of a solve",
        f"h = {number(STEP_S)}  # s: the integration step",
        f"# x0 = (s, s', l, l'): start at s = 0 at {number(speed)} m/s along the line "
        f"(s' = {number(speed)} / |c'(0)| = {number(speed)} / {number(line_speed)}),",
        "# the link at the middle of the rider's range, not moving",
        f'x0 = [0.0, {number(speed / line_speed)}, "l_mid", 0.0]',
    ]


def write_samples(path: Path, columns: dict[str, FloatArray]) -> None:
    """A samples CSV, 9 decimals, columns in the given order."""
    names = list(columns)
    rows = zip(*(columns[n] for n in names), strict=True)
    lines = [",".join(names)] + [",".join(f"{v:.9f}" for v in row) for row in rows]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")


def horizon(length: float, speed: float) -> float:
    """One lap or the length at the start speed [s], rounded up to 0.1 s."""
    return math.ceil(length / speed * 10) / 10

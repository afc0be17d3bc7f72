"""``tracks new rollers``: a straight of rollers, each its own height and length, on a grade.

A closed form in x, the horizontal distance along the straight: ``z = A(x) / 2 (1 - cos
phi(x)) + grade x``. The phase phi rises by 2 pi over each roller, linearly in x between its
troughs; the breaks in its slope at the troughs are rounded by softplus terms
``w log(1 + exp((x - b) / w))``, and the amplitude A steps from roller to roller by ``tanh`` at
the troughs, so z is smooth (C-infinity) and each crest sits in the middle of its roller at
its height to within ``exp(-D / (2 w))`` (w = the smoothing width, at most a thirtieth of the
shortest roller). Roller i spans ``b_(i-1)`` to ``b_i = b_(i-1) + D_i`` after a flat lead.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from pumptrack.tracks.templates import text
from pumptrack.tracks.templates.checks import TemplateError, within

NAME = "rollers"
HELP = "a straight of rollers, heights and lengths each its own (a closed form, open track)"
#: The smoothing width at the troughs: the shortest roller over this, at most 0.1 m.
SMOOTHING_PARTS = 30
#: exp((x - b) / w) enters the jet's surface normal cubed, which must stay finite (< e^709)
#: over the straight: its length / w at most this (709 / 3 rounded down; at 500 a 26.6 m
#: straight of rollers 2.63 m and longer was written but did not load, its normal inf).
MAX_LENGTH_PER_WIDTH = 230
MAX_ROLLERS = 30
#: The steepest roller face allowed [degrees] (as the stadium's).
MAX_ROLLER_SLOPE_DEG = 40.0


def _numbers(name: str, value: str) -> list[float]:
    try:
        return [float(v) for v in value.split(",")]
    except ValueError as exc:
        raise TemplateError(f"--{name} {value}: expected numbers separated by commas") from exc


def arguments(p: argparse.ArgumentParser) -> None:
    """Heights and lengths, one each or one per roller."""
    p.add_argument(
        "--heights",
        default="0.35",
        help="roller heights [m], one or one per roller, e.g. 0.3,0.35,0.4",
    )
    p.add_argument(
        "--spacings",
        default="3.5",
        help="roller lengths trough to trough [m] (the crest spacing where "
        "neighbours are alike), one or one per roller",
    )
    p.add_argument("--count", type=int, help="rollers (default: as many as listed, else 5)")
    p.add_argument(
        "--lead",
        type=float,
        default=2.0,
        help="flat run before the first roller and after the last [m]",
    )
    p.add_argument(
        "--grade",
        type=float,
        default=0.0,
        help="grade [%%]: rise per 100 m along the straight, negative downhill",
    )
    p.add_argument("--speed", type=float, default=5.5, help="start speed [m/s]")  # fmt: skip


def _rollers(a: argparse.Namespace) -> tuple[list[float], list[float]]:
    """Heights and lengths per roller, checked."""
    heights, lengths = _numbers("heights", a.heights), _numbers("spacings", a.spacings)
    count = a.count if a.count is not None else max(len(heights), len(lengths), 1)
    if a.count is None and len(heights) == len(lengths) == 1:
        count = 5
    within("count", count, 1, MAX_ROLLERS, "rollers")
    for name, values in (("heights", heights), ("spacings", lengths)):
        if len(values) not in (1, count):
            raise TemplateError(f"--{name}: {len(values)} values for {count} rollers")
    heights = heights * count if len(heights) == 1 else heights
    lengths = lengths * count if len(lengths) == 1 else lengths
    for h, d in zip(heights, lengths, strict=True):
        within("heights", h, 0.05, 1.5, "m")
        within("spacings", d, 1.5, 15.0, "m")
        slope = math.degrees(math.atan(math.pi * h / d))
        if slope > MAX_ROLLER_SLOPE_DEG:
            raise TemplateError(
                f"--heights {h:g} on --spacings {d:g}: faces of {slope:.0f} degrees "
                f"(at most {MAX_ROLLER_SLOPE_DEG:g})"
            )
    return heights, lengths


def write(a: argparse.Namespace, out: Path) -> list[Path]:
    """The track file; the paths written."""
    heights, lengths = _rollers(a)
    within("lead", a.lead, 0.0, 50.0, "m")
    within("grade", a.grade, -20.0, 20.0, "%")
    within("speed", a.speed, 1.0, 15.0, "m/s")
    width = min(0.1, min(lengths) / SMOOTHING_PARTS)
    length = 2 * a.lead + sum(lengths)
    if length > MAX_LENGTH_PER_WIDTH * width:
        raise TemplateError(
            f"--count {len(lengths)}: a {length:g} m straight; at most "
            f"{MAX_LENGTH_PER_WIDTH * width:g} m with rollers of {min(lengths):g} m"
        )
    n, count, grade = text.number, len(lengths), a.grade / 100
    slopes = [f"2*pi/D{i + 1}" for i in range(count)]  # the phase's slope on each roller
    steps = [slopes[0]] + [f"({slopes[i]} - {slopes[i - 1]})" for i in range(1, count)]
    steps.append(f"(-{slopes[-1]})")
    phase = " + ".join(f"{k}*log(1 + exp((x - b{i})/w))" for i, k in enumerate(steps))
    amp = " + ".join(
        ["H1"] + [f"(H{i + 1} - H{i})*(1 + tanh((x - b{i})/w))/2" for i in range(1, count)]
    )
    crests, at = [], a.lead
    for d in lengths:
        crests.append(at + d / 2)
        at += d
    values = {"heights": a.heights, "spacings": a.spacings, "count": a.count,
              "lead": a.lead, "grade": a.grade, "speed": a.speed}  # fmt: skip
    lines = [
        "# A straight of rollers, the rider above the bike. Written by",
        f"#   {text.command(NAME, values)}",
        "# Roller i: Hi high (crest above its troughs), Di long from trough to trough, its crest",
        "# in its middle: crests at x = " + ", ".join(n(c) for c in crests) + " m.",
        "# 'python -m pumptrack.tracks show' measures them along the line.",
        f'name = "{out.stem}"',
        f'description = "{count} rollers {min(heights):g}-{max(heights):g} m high on a '
        f'{length:g} m straight, grade {a.grade:g} %"',
        'coordinate = "x"',
        "closed = false",
        'length = "2*lead + ' + " + ".join(f"D{i + 1}" for i in range(count)) + '"',
        'centreline = ["x", "0", "amp/2*(1 - cos(phi)) + grade*x"]',
        'rider = "vertical"  # the rider above the bike: a straight',
        "",
        "[parameters]",
        f"lead = {n(a.lead)}",
        *(f"H{i + 1} = {n(h)}" for i, h in enumerate(heights)),
        *(f"D{i + 1} = {n(d)}" for i, d in enumerate(lengths)),
        f"grade = {n(grade)}",
        f"w = {n(width)}",
        "",
        "[units]",
        'x = "m: horizontal distance along the straight"',
        'lead = "m: flat run before the first roller and after the last"',
        *(f'H{i + 1} = "m: height of roller {i + 1}, crest above its troughs"'
          for i in range(count)),
        *(f'D{i + 1} = "m: length of roller {i + 1}, trough to trough"' for i in range(count)),
        'grade = "1: rise per metre along x (negative: downhill)"',
        'w = "m: smoothing width at the troughs (well under the roller lengths)"',
        "",
        "[definitions]",
        'b0 = "lead"',
        *(f'b{i + 1} = "b{i} + D{i + 1}"' for i in range(count)),
        f'phi = "w*({phase})"',
        f'amp = "{amp}"',
        "",
        *text.defaults(text.horizon(length, a.speed), a.speed, math.hypot(1.0, grade)),
    ]  # fmt: skip
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [out]

"""``tracks new loop``: N banked berms, each turning 360/N degrees, joined by straights with
rollers (N = 3: a triangle of berms, 4: a square); ``tracks new stadium`` is its N = 2.

The plan view is a curvature profile in arc length (:mod:`.plan`): a straight, a transition
where the curvature rises as a raised cosine from 0 to 1 / R, the arc at 1 / R, the transition
down, then the next straight and berm; the N pieces are the same, so the loop closes by
symmetry. The bank follows the curvature (0 on the straights, the asked bank on the
arc). Each straight carries its rollers centred on it, each ``H / 2 (1 - cos(2 pi u / d))`` in
the distance u along the line, from trough to trough, so they end level with the straight
before the berm. The line is written as samples every :data:`ROW_M` metres of line with
s = the distance along the line, fitted by a Fourier series (:data:`RESOLUTION_M`):
a sampled track rides with the shared precompiled kernel, no per-track compile; the curvature
has a continuous rate, so the fit reproduces radius, bank, heights and lap to well under 1 %.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from pumptrack.arrays import FloatArray
from pumptrack.tracks.spec import MAX_HARMONICS
from pumptrack.tracks.templates import plan, text
from pumptrack.tracks.templates.checks import TemplateError, positive, within

NAME = "loop"
HELP = "N banked berms (each turning 360/N degrees) joined by straights with rollers"
#: A club stadium's lap [m] (two berms), and the straights of a loop of more berms [m] when
#: neither the lap nor the straight is given.
STADIUM_LAP_M, STRAIGHT_M = 45.0, 9.5
#: The number of berms in the file's words.
WORDS = {2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}
#: The berms a loop may have (each must turn at least the 45 degrees a berm is measured by).
BERMS = (2, 6)
#: Distance along the line between the samples written [m].
ROW_M = 0.1
#: The shortest wavelength the Fourier fit resolves [m] (one harmonic per this much lap, at
#: most MAX_HARMONICS): a radius, bank and roller height come out to ~0.1 % (tests), and a
#: longer fit costs every load of the track.
RESOLUTION_M = 0.4
#: The berm's arc must be at least this long [m] (the measured radius is its curvature
#: averaged over half a metre; a transition alone is no arc).
MIN_ARC_M = 1.0
#: The steepest roller face allowed [degrees].
MAX_ROLLER_SLOPE_DEG = 40.0


def arguments(p: argparse.ArgumentParser, berms: int | None = 3) -> None:
    """The builder's numbers, with a club track's defaults; ``--berms`` unless the template
    fixes it (None: the stadium's two)."""
    if berms is not None:
        turns = f"berms, {BERMS[0]} to {BERMS[1]}, each turning 360/N degrees"
        p.add_argument("--berms", type=int, default=berms, help=turns)
    size = p.add_mutually_exclusive_group()
    lap = (f"lap length along the line [m] (default: {STADIUM_LAP_M:g} for two berms, else "
           f"straights of {STRAIGHT_M:g} m)")  # fmt: skip
    size.add_argument("--lap", type=float, help=lap)
    size.add_argument("--straight", type=float, help="each straight along the line [m]")
    p.add_argument("--radius", type=float, default=3.5, help="berm radius, plan view [m]")
    p.add_argument("--bank", type=float, default=45.0, help="berm bank [degrees], 0-70")
    p.add_argument("--transition", type=float, default=2.0,
                   help="berm entry and exit transition, each [m]")  # fmt: skip
    p.add_argument("--rollers", type=int, default=3, help="rollers per straight")
    p.add_argument("--roller-height", type=float, default=0.35, help="roller height [m]")
    p.add_argument("--roller-spacing", type=float, default=3.0,
                   help="crest to crest along the line [m]")  # fmt: skip
    p.add_argument("--speed", type=float, default=5.5, help="start speed [m/s]")


def _straight(a: argparse.Namespace) -> float:
    """Each straight along the line [m], checked against the berms and the rollers."""
    within("berms", a.berms, *BERMS, "")
    within("radius", a.radius, 2.0, 30.0, "m")
    within("bank", a.bank, 0.0, 70.0, "degrees")
    arc = plan.arc_length(a.radius, positive("transition", a.transition, "m"), _turn(a))
    if arc < MIN_ARC_M:
        raise TemplateError(
            f"--transition {a.transition:g}: leaves a {arc:.2f} m arc at radius {a.radius:g} m "
            f"(at least {MIN_ARC_M:g} m; the transitions turn half their length over R)"
        )
    within("rollers", a.rollers, 0, 20, "per straight")
    if a.rollers:
        within("roller-height", a.roller_height, 0.05, 1.5, "m")
        within("roller-spacing", a.roller_spacing, 1.5, 15.0, "m")
        slope = math.degrees(math.asin(min(1.0, math.pi * a.roller_height / a.roller_spacing)))
        if slope > MAX_ROLLER_SLOPE_DEG:
            raise TemplateError(
                f"--roller-height {a.roller_height:g} at --roller-spacing {a.roller_spacing:g}: "
                f"faces of {slope:.0f} degrees (at most {MAX_ROLLER_SLOPE_DEG:g})"
            )
    within("speed", a.speed, 1.0, 15.0, "m/s")
    if a.straight is not None or (a.lap is None and a.berms != 2):
        straight = positive("straight", STRAIGHT_M if a.straight is None else a.straight, "m")
    else:
        lap = positive("lap", STADIUM_LAP_M if a.lap is None else a.lap, "m")
        straight = lap / a.berms - _berm_m(a)
        if straight <= 0:
            raise TemplateError(
                f"--lap {lap:g}: the {a.berms} berms alone are {a.berms * _berm_m(a):.1f} m"
            )
    rollers_m = a.rollers * a.roller_spacing
    if rollers_m > straight:
        raise TemplateError(
            f"--rollers {a.rollers} at --roller-spacing {a.roller_spacing:g} need {rollers_m:g} m "
            f"of straight, the straight is {straight:.2f} m"
        )
    return straight


def _turn(a: argparse.Namespace) -> float:
    """Each berm's turn [rad]."""
    return 2 * math.pi / a.berms


def _berm_m(a: argparse.Namespace) -> float:
    """One berm along the line: its arc and two transitions [m] (the berm is level)."""
    return _turn(a) * a.radius + a.transition


def _rollers(a: argparse.Namespace, straight: float, m: FloatArray) -> tuple[FloatArray, ...]:
    """Height z and dz/dm of the rollers at the distances m along the line."""
    z, dz = np.zeros_like(m), np.zeros_like(m)
    d, n = a.roller_spacing, a.rollers
    for start in (straight + _berm_m(a)) * np.arange(a.berms):
        u = m - start - (straight - n * d) / 2
        on = (u >= 0) & (u <= n * d)
        z[on] = a.roller_height / 2 * (1 - np.cos(2 * np.pi * u[on] / d))
        dz[on] = a.roller_height * np.pi / d * np.sin(2 * np.pi * u[on] / d)
    return z, dz


def write(a: argparse.Namespace, out: Path) -> list[Path]:
    """The track file and its samples beside it; the paths written."""
    straight = _straight(a)
    lap = a.berms * (straight + _berm_m(a))
    rows = math.ceil(lap / ROW_M)
    m = np.linspace(0.0, lap, rows + 1)
    z, _ = _rollers(a, straight, m)
    p = plan.running(lambda q: np.sqrt(1 - _rollers(a, straight, q)[1] ** 2), m)
    straight_plan = p[-1] / a.berms - _berm_m(a)  # the berms are level: plan = line there
    berm = plan.berm(a.radius, a.transition, _turn(a))
    pieces = [plan.straight(straight_plan), *berm] * a.berms
    x, y, kappa = plan.layout(pieces, p)
    bank = math.radians(a.bank) * a.radius * kappa
    csv = out.with_suffix(".csv")
    columns = {"s": m, "x": x, "y": y, "z": z, "bank": bank}
    text.write_samples(csv, {k: v[:-1] for k, v in columns.items()})
    harmonics = min(MAX_HARMONICS, math.ceil(lap / RESOLUTION_M), (rows - 1) // 2)
    values = {"berms": a.berms if a.kind == NAME else None,
              "lap": None if a.straight is not None else lap, "straight": a.straight,
              "radius": a.radius, "bank": a.bank, "transition": a.transition,
              "rollers": a.rollers, "roller_height": a.roller_height,
              "roller_spacing": a.roller_spacing, "speed": a.speed}  # fmt: skip
    n = text.number
    lines = [
        f"# A pump-track loop: {WORDS[a.berms]} banked {360 / a.berms:g}-degree berms "
        "(counter-clockwise) joined by",
        "# straights with rollers. Written by",
        f"#   {text.command(a.kind, values)}",
        "# The builder's numbers ('python -m pumptrack.tracks show' measures them on the track):",
        f"#   lap            {n(lap):>8} m: one lap along the line, from the start of straight 1",
        f"#   straight       {n(straight):>8} m: each straight along the line, exit to entry",
        f"#   radius         {n(a.radius):>8} m: plan-view radius of each berm's arc",
        f"#   bank           {n(a.bank):>8} degrees: the surface's tilt across the line on the arc",
        f"#   transition     {n(a.transition):>8} m: each berm's entry and exit, where the turn "
        "and the bank build up",
        f"#   rollers        {a.rollers:>8}: per straight, centred on it",
        f"#   roller height  {n(a.roller_height):>8} m: crest above the troughs",
        f"#   roller spacing {n(a.roller_spacing):>8} m: crest to crest along the line",
        f"# The line is sampled every {n(lap / rows)} m in {csv.name} (s = the distance along "
        "the line)",
        f"# and fitted with {harmonics} harmonics; bank [rad] follows the curvature.",
        f'name = "{out.stem}"',
        f'description = "{a.kind.capitalize()}: {WORDS[a.berms]} {a.radius:g} m berms banked '
        f'{a.bank:g} deg, {a.rollers} x {a.roller_height:g} m rollers a straight, '
        f'{lap:.4g} m a lap"',
        'coordinate = "s"',
        "closed = true",
        f"lap = {n(lap)}",
        f'samples = "{csv.name}"',
        f"harmonics = {harmonics}",
        'rider = "normal"  # the rider along the surface normal: a banked loop',
        "",
        "[units]",
        's = "m: distance along the line from the start of straight 1"',
        "",
        *text.defaults(text.horizon(lap, a.speed), a.speed, 1.0),
    ]
    out.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return [out, csv]

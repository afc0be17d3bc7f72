"""The paper's scenario (Golembiewski et al., Section III): its reference numbers and checks.

The paper's track and OCP settings are the built-in track ``paper`` and its [defaults]
(pumptrack/tracks/builtin/paper.toml). What is the paper's alone lives here: the numbers it
reports, its speed gain between t = 0 and 2.89 s, the curve's entry, apex and exit used to align
the measured ride, and the rows of the side-by-side tables. Everything here applies only when
the track is the built-in paper track (:func:`applies`).
"""

from __future__ import annotations

import math

from pumptrack.arrays import FloatArray
from pumptrack.tracks import Track
from pumptrack.trajectory import values_at

TRACK = "paper"
#: Where the paper compares the speed gain [s] (Section III-C).
T_COMPARE = 2.89
#: The paper's reported figures, for side-by-side tables.
REFERENCE = {
    "phi_T": 2 * math.pi,
    "speed_0": 9.43,
    "delta_v": 1.49,
    "passive_l_max_time": 6.13,
    "passive_best": "l_max",  # "simulating with ... l_max results in the fastest motion"
    "delta_t": 1.13,
    "lap_time_reduction_percent": 18.43,
}
#: The paper's lap-time claim (Section III-C), read as a lap: optimal pumping covers ~ 2 pi in
#: T = 5 s where the passive l_max run needs 6.13 s, so 1.13 s or 18.43 % per lap. A minimum-time
#: lap (objective min-time, one lap) answers it directly.
LAP_CLAIM = {"optimal_lap": 5.0, "passive_l_max_lap": 6.13, "delta_t": 1.13, "percent": 18.43}
#: The curve's entry (where the measured record's t = 0 is placed on the optimum), apex, exit.
PHASES = (
    (math.pi / 4, r"entry, $\varphi = \pi/4$"),
    (math.pi / 2, r"apex, $\varphi = \pi/2$"),
    (3 * math.pi / 4, r"exit, $\varphi = 3\pi/4$"),
)
ALIGNMENT = (
    "time is shifted only, not scaled: the measurement's t = 0 (the start of its record) is "
    "placed where the optimum first passes phi = pi/4, half way in phi between the middle of "
    "the straight (phi = 0) and the first apex (phi = pi/2)"
)


def applies(track: Track) -> bool:
    """True for the built-in paper track (whatever its parameter values)."""
    return track.spec.source == f"builtin:{TRACK}"


def speed_at(t: FloatArray, speed: FloatArray, when: float) -> float:
    """Speed at time ``when``, linearly interpolated on the grid."""
    if not t[0] <= when <= t[-1]:
        raise ValueError(f"t = {when} s lies outside the solution's [{t[0]}, {t[-1]}] s")
    return float(values_at(when, t, speed))


def summary(t: FloatArray, speed: FloatArray, one_lap: bool = False) -> dict:
    """summary.json's "paper" entry: the reference numbers and the speed gain to 2.89 s; for a
    minimum-time lap (``one_lap``) the paper's lap-time claim too."""
    speed_2_89 = speed_at(t, speed, T_COMPARE) if t[-1] >= T_COMPARE else None
    return {
        "reference": REFERENCE,
        "speed_2_89": speed_2_89,
        "delta_v": None if speed_2_89 is None else speed_2_89 - float(speed[0]),
        "lap_claim": LAP_CLAIM if one_lap else None,
    }


def _fmt(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def lap_rows(summary: dict) -> list[tuple[str, str, str]]:
    """The rows (quantity, paper, ours) of a minimum-time lap beside the paper's lap claim."""
    claim = summary["paper"]["lap_claim"]
    rows = [("optimal lap time [s]", f"~{claim['optimal_lap']:.2f}", _fmt(summary["T"]))]
    for label, run in summary["passive"].items():
        paper_value = f"{claim['passive_l_max_lap']:.2f}" if label == "l_max" else "-"
        rows.append((f"passive {label} lap [s]", paper_value, _fmt(run["time_to_target"])))
    return rows + [
        ("Delta t vs best passive [s]", f"{claim['delta_t']:.2f}", _fmt(summary["delta_t"])),
        (
            "lap-time reduction [%]",
            f"{claim['percent']:.2f}",
            _fmt(summary["lap_time_reduction_percent"], 2),
        ),
    ]


def table_rows(summary: dict) -> list[tuple[str, str, str]]:
    """The terminal table's rows (quantity, paper, ours) for the paper's track."""
    if summary["paper"].get("lap_claim"):
        return lap_rows(summary)
    ref, ours = summary["paper"]["reference"], summary["paper"]
    rows = [
        ("phi(T) [rad]", f"~{ref['phi_T']:.3f}", _fmt(summary["s_T"])),
        ("speed at t = 0 [m/s]", f"{ref['speed_0']:.2f}", _fmt(summary["speed_0"])),
        (f"Delta v, t = 0 -> {T_COMPARE} s [m/s]", f"{ref['delta_v']:.2f}", _fmt(ours["delta_v"])),
    ]
    for label, run in summary["passive"].items():
        paper_value = f"{ref['passive_l_max_time']:.2f}" if label == "l_max" else "-"
        rows.append((f"passive {label} to phi(T) [s]", paper_value, _fmt(run["time_to_target"])))
    rows += [
        ("Delta t vs best passive [s]", f"{ref['delta_t']:.2f}", _fmt(summary["delta_t"])),
        (
            "lap-time reduction [%]",
            f"{ref['lap_time_reduction_percent']:.2f}",
            _fmt(summary["lap_time_reduction_percent"], 2),
        ),
    ]
    return rows

"""What a run on a free line adds to its files: the line in trajectory.csv, summary.json's
``line``.

trajectory.csv gets the line (the surface coordinate w and its derivatives in s, v = w''' held
over each interval), the bike's position on it and ``line_dist_m``, the distance ridden along
the chosen line (the trapezoid of the bike's speed). The file's own columns and summary.json's
metre forms (``dist_m``, ``distance_m``, ``s_T_m``) and the guide's places stay along the file's
path at the same s, so that runs on one track compare; summary.json's ``line`` says so.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pumptrack import layout, result_files
from pumptrack.arrays import FloatArray
from pumptrack.derived import Derived
from pumptrack.nlp import OcpResult
from pumptrack.result_files import Column
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.surface_line import SurfaceLine

#: The note summary.json's ``line`` carries on a free line.
METRES_NOTE = (
    "dist_m, distance_m, s_T_m and the guide's places are along the track file's path at the "
    "same s; line_dist_m and line.distance_m along the chosen line"
)


#: The generic form of the line's columns: w, its three derivatives in s (named by the track's
#: coordinates in the file, e.g. dw_dphi), the bike's position and the distance along the line.
LINE_COLUMNS = ("w", "dw_ds", "d2w_ds2", "d3w_ds3", "x_m", "y_m", "z_m", "line_dist_m")


def _names(line: SurfaceLine) -> list[tuple[str, str]]:
    """(name, unit) of the line's columns."""
    w, s = line.coordinate, line.track.coordinate
    s_unit = result_files.coordinate_unit(line.track)
    return [
        (w, line.unit),
        (f"d{w}_d{s}", f"{w}/{s_unit}"),
        (f"d2{w}_d{s}2", f"{w}/{s_unit}^2"),
        (f"d3{w}_d{s}3", f"{w}/{s_unit}^3 (empty on the last row)"),
        ("x_m", "m (the bike)"),
        ("y_m", "m (the bike)"),
        ("z_m", "m (the bike)"),
        ("line_dist_m", "m (along the chosen line from the start)"),
    ]


def column_units(line: SurfaceLine) -> dict[str, str]:
    """The line's trajectory.csv columns and their units, in order."""
    return dict(_names(line))


def ridden(optimum: Derived) -> FloatArray:
    """The distance along the ridden line from the start [m]: the trapezoid of the speed."""
    speed, t = optimum.kin.speed, optimum.t
    return np.concatenate([[0.0], np.cumsum((speed[1:] + speed[:-1]) / 2 * np.diff(t))])


def columns(result: OcpResult, optimum: Derived, line: SurfaceLine) -> list[Column]:
    """The line's trajectory.csv columns of a run on a free line."""
    assert result.line_input is not None, "a run on a free line has its input v"
    w = result.x[:, layout.LINE_W : layout.LINE_W + 3]
    values = [*w.T, np.append(result.line_input, np.nan), *optimum.kin.bike.T, ridden(optimum)]
    return [Column(n, unit, v) for (n, unit), v in zip(_names(line), values, strict=True)]


def summary(result: OcpResult, optimum: Derived, line: SurfaceLine) -> dict[str, Any]:
    """summary.json's ``line`` of a run on a free line."""
    w = result.x[:, layout.LINE_W]
    s = result.x[:, 0]
    path_m = arc_length(line.track, [s[0], s[-1]]).metres(np.array([s[0], s[-1]]))
    on_path = line.path(s)[:, 0]
    return {
        "mode": "free",
        "coordinate": line.coordinate,
        "strip": list(line.strip),
        "jerk_bound": line.jerk,
        "w_min": float(w.min()),
        "w_max": float(w.max()),
        "w_start": float(w[0]),
        "w_end": float(w[-1]),
        "largest_offset_from_path": float(np.max(np.abs(w - on_path))),
        "distance_m": float(ridden(optimum)[-1]),
        "path_distance_m": float(path_m[1] - path_m[0]),
        "note": METRES_NOTE,
    }

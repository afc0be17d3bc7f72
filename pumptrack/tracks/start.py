"""A run's start state on a track, from x0 entries and a start speed in m/s: the one path by which
the command line, a config file and a track's [defaults] say where and how fast a run starts.

x0's entries are numbers or expressions (text) in the track's parameters and the link-length
names :data:`L_NAMES` (``l_mid`` = the middle of the l bounds in use). A start speed v0 [m/s]
along the line replaces x0's s' by ``v0 / |c'(s0)|``
(:func:`pumptrack.tracks.arclength.line_speed`), whatever the track's coordinate (an angle, a
length). Which x0 and v0 apply:

- x0 given (the command line, a config file, a scenario): it, with s' from a given v0;
- else the track's ``[defaults] x0``, with s' from the given v0, else from ``[defaults] v0``;
- else :data:`DEFAULT_X0`, at the given v0, else ``[defaults] v0``, else :data:`FALLBACK_SPEED`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from pumptrack import layout
from pumptrack.tracks.arclength import line_speed
from pumptrack.tracks.expressions import evaluate
from pumptrack.tracks.spec import TrackError, start_speed
from pumptrack.tracks.track import Track

#: The start's speed along the line when neither x0 nor v0 says it [m/s].
FALLBACK_SPEED = 5.0
#: The start when neither the run nor the track gives x0: at s = 0, l in the middle of its
#: bounds, at rest (its s' is set from the speed).
DEFAULT_X0: tuple[Any, ...] = (0.0, 0.0, "l_mid", 0.0)
#: The start states: on the ground, in the air.
STATES = (layout.STATE, layout.FLIGHT_STATE)
#: Where s' is in a start state (on the ground and in the air alike).
DS = layout.STATE.index("ds")


def l_names(l_bounds: Sequence[float]) -> dict[str, float]:
    """The link-length names an x0 entry may use [m]: the l bounds and their middle."""
    lo, hi = float(l_bounds[0]), float(l_bounds[1])
    return {"l_min": lo, "l_mid": (lo + hi) / 2, "l_max": hi}


#: The names of :func:`l_names`.
L_NAMES = tuple(l_names((0.0, 0.0)))


def entries(track: Track, x0: Sequence[Any], l_bounds: Sequence[float], where: str) -> list[float]:
    """x0's entries as numbers: numbers as they are, text evaluated in the track's parameters
    and :data:`L_NAMES`; TrackError names a bad entry."""
    names = {**track.parameters, **l_names(l_bounds)}
    out = []
    for value in x0:
        if isinstance(value, str):
            value = evaluate(value, names, where)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise TrackError(f"{where}: {value!r} is not a number")
        if not math.isfinite(value):
            raise TrackError(f"{where}: entries must be finite, got {value!r}")
        out.append(float(value))
    return out


def initial_state(
    track: Track,
    l_bounds: Sequence[float],
    x0: Sequence[Any] | None = None,
    v0: float | None = None,
    sizes: tuple[int, ...] = (layout.N_STATE,),
) -> tuple[float, ...]:
    """The start state (see the module's docstring for which x0 and v0 apply); ``sizes``: the
    numbers of entries x0 may have (simulate: on the ground or in the air). TrackError if an
    entry or the speed is bad."""
    where = "x0"
    if v0 is not None:
        v0 = start_speed(v0, "v0")
    if x0 is None:
        defaults = track.defaults_raw()
        if v0 is None and "v0" in defaults:
            v0 = float(defaults["v0"])  # checked when the file was read
        if "x0" in defaults:
            x0, where, sizes = defaults["x0"], track.spec.where("defaults.x0"), (layout.N_STATE,)
        else:
            x0, v0 = DEFAULT_X0, FALLBACK_SPEED if v0 is None else v0
    if not (isinstance(x0, (list, tuple, np.ndarray)) and len(x0) in sizes):
        states = " or ".join(f"{len(s)} numbers ({', '.join(s)})"
                             for s in STATES if len(s) in sizes)  # fmt: skip
        raise TrackError(f"{where}: must be {states}, got {x0!r}")
    state = entries(track, x0, l_bounds, where)
    if v0 is not None:
        state[DS] = v0 / float(line_speed(track, state[0]))
    return tuple(state)


def speed_along_line(track: Track, state: Sequence[float]) -> float:
    """The speed along the line of a start state [m/s]: ``|c'(s)| s'``."""
    return float(line_speed(track, np.asarray(state[0])) * state[DS])

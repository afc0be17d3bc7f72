"""Distance along a track's line in metres, from its coordinate s: the one home of s <-> m.

A track's coordinate may be an angle (the paper's phi, a loop's plan-view s) or a length; riders
and coaches measure along the line in metres. The distance from s = 0 is the integral of the
line's speed ``|c'(s)|``, taken by composite Simpson's rule on a fine grid over one lap (closed
tracks, then repeated lap after lap) or over the length (open tracks, with the grid stretched
to cover any s a run reaches beyond it), and interpolated between grid points by cubic Hermite
polynomials whose slopes are the line's speed (so both ways are accurate to ~1e-10 m).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import CubicHermiteSpline

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.tracks.track import Track

#: Simpson panels over one lap or the length; the distance is exact to ~1e-12 relative on the
#: built-in tracks (the tests compare against a grid four times finer).
PANELS = 4096


def line_speed(track: Track, s: ArrayLike) -> FloatArray:
    """``|c'(s)|``: metres of line per unit of the coordinate at the points s."""
    s = np.asarray(s, dtype=float)
    jet = track.jet(s.reshape(-1), 1)
    tangent = jet[:, [layout.jet_c(1, i) for i in range(3)]]
    return np.linalg.norm(tangent, axis=1).reshape(s.shape)


@dataclass(frozen=True)
class ArcLength:
    """The distance along the line at grid points of s, and its interpolation both ways."""

    s: FloatArray  #: increasing grid of the coordinate
    m: FloatArray  #: distance from s = 0 at each grid point [m]
    speed: FloatArray  #: ``|c'(s)|`` at each grid point [m per unit s]
    closed: bool
    period: float  #: one lap in s (closed tracks), else 0
    _to_m: CubicHermiteSpline = field(init=False, repr=False, compare=False)
    _to_s: CubicHermiteSpline = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_to_m", CubicHermiteSpline(self.s, self.m, self.speed))
        object.__setattr__(self, "_to_s", CubicHermiteSpline(self.m, self.s, 1 / self.speed))

    @property
    def lap_m(self) -> float:
        """One lap [m] (closed tracks)."""
        return float(self.m[-1] - self.m[0]) if self.closed else float("nan")

    def metres(self, s: ArrayLike) -> FloatArray:
        """The distance from s = 0 to the points s [m] (negative before it); laps accumulate."""
        s = np.asarray(s, dtype=float)
        if not self.closed:
            if s.size and (s.min() < self.s[0] or s.max() > self.s[-1]):
                raise ValueError(f"s beyond the arc-length grid {self.s[0]:g}..{self.s[-1]:g}")
            return np.asarray(self._to_m(s))
        laps = np.floor(s / self.period)
        return laps * self.lap_m + self._to_m(s - laps * self.period)

    def coordinate(self, m: ArrayLike) -> FloatArray:
        """The coordinate s at the distances m [m] from s = 0: the inverse of :meth:`metres`."""
        m = np.asarray(m, dtype=float)
        if not self.closed:
            if m.size and (m.min() < self.m[0] or m.max() > self.m[-1]):
                raise ValueError(f"distance beyond the grid {self.m[0]:g}..{self.m[-1]:g} m")
            return np.asarray(self._to_s(m))
        laps = np.floor(m / self.lap_m)
        return laps * self.period + self._to_s(m - laps * self.lap_m)


def _simpson(track: Track, lo: float, hi: float) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Grid points lo..hi (PANELS + 1), the distance from lo and the line's speed at each, by
    Simpson's rule on the panels (the midpoints are the extra evaluations)."""
    s = np.linspace(lo, hi, PANELS + 1)
    mid = (s[:-1] + s[1:]) / 2
    speed = line_speed(track, np.concatenate([s, mid]))
    ends, mids = speed[: PANELS + 1], speed[PANELS + 1 :]
    step = np.diff(s)
    panel = step / 6 * (ends[:-1] + 4 * mids + ends[1:])
    return s, np.concatenate([[0.0], np.cumsum(panel)]), ends


def arc_length(track: Track, reach: ArrayLike = ()) -> ArcLength:
    """The arc length of the track; on an open track the grid covers 0..length and every s in
    ``reach`` (a run may roll past the length or start before 0)."""
    if track.closed:
        s, m, speed = _simpson(track, 0.0, track.extent)
        return ArcLength(s, m, speed, True, track.extent)
    extra = np.asarray(reach, dtype=float).reshape(-1)
    lo = min(0.0, float(extra.min())) if extra.size else 0.0
    hi = max(track.extent, float(extra.max())) if extra.size else track.extent
    s, m, speed = _simpson(track, lo, hi)
    return ArcLength(s, m - CubicHermiteSpline(s, m, speed)(0.0), speed, False, 0.0)

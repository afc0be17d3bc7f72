"""A free line on a track: the line w(s) across the surface, its jet, the file's path.

A ``surface`` track puts the bike on ``g(s, w(s))`` with the file's path ``w(s)``; a free line
(``--line free``) lets the rider choose ``w(s)`` within the file's ``line_strip``. A
``centreline`` + ``bank`` track is the banked ribbon ``g = c(s) + w a(s)``, ``a`` across it
(:func:`pumptrack.tracks.symbolic.across`), the file's line ``w = 0`` and the strip
``[-width/2, width/2]`` of its ``width`` [m]. The line stays
a curve on the surface, a function of s: its derivatives in s, ``w' = dw/ds`` and
``w'' = d^2w/ds^2``, are states that ride along with s (:mod:`pumptrack.line_model`), and the
mechanics see the line only through its jet, as they see any path. Along the line the jet's
derivatives in s are total ones,

    d/ds e(s, w, w', w'') = e_s + e_w w' + e_w' w'' + e_w'' w''',

so ``c'' = g_ss + 2 g_sw w' + g_ww w'^2 + g_w w''`` needs the line to its second derivative: the
jet to order 2 (the dynamics and the contact forces) is a function of (s, w, w', w''). The rider
direction and the surface normal are those of the surface at (s, w) (the file's rider
expressions with the path's definition read as w). CasADi differentiates the result: the
free line has no native kernels.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.tracks import ribbon
from pumptrack.tracks.expressions import FUNCTION_NAMES, evaluate
from pumptrack.tracks.spec import TrackError
from pumptrack.tracks.track import Track

#: The jet order a free line provides: what the dynamics and the contact forces read.
LINE_JET_ORDER = 2
#: The file's path's derivatives the guess reads: w, w', w'' and w'''.
PATH_ORDER = 3
#: w's name on a centreline track: the offset across its banked ribbon [m], left positive.
OFFSET_NAME = "offset"


@dataclass(frozen=True)
class SurfaceLine:
    """A surface track's free line: the strip, the jerk bound and the geometry off the path."""

    track: Track
    strip: tuple[float, float]  #: [w_min, w_max] in the surface coordinate
    jerk: float  #: the bound on ``|d^3 w / ds^3|``
    #: (s, w) -> (g, unit rider direction, unit surface normal), 9 x 1, SX
    geometry: ca.Function
    #: s -> (n, PATH_ORDER + 1): the file's path w(s) and its derivatives in s
    path: Callable[[FloatArray], FloatArray]
    #: (s, w, w', w'') -> the jet where the track gives it by the product rule (a banked
    #: ribbon, :mod:`pumptrack.tracks.ribbon`); None: CasADi's total derivatives of geometry
    ribbon_jet: ca.Function | None = None

    @property
    def key(self) -> tuple[str, tuple[tuple[str, float], ...]]:
        """What makes this line this one: the track's data and parameter values."""
        return line_key(self.track)

    @property
    def coordinate(self) -> str:
        """The name of w: a surface's coordinate (the paper's w), a centreline's "offset"."""
        spec = self.track.spec
        return spec.surface_coordinate if spec.geometry == "surface" else OFFSET_NAME

    @property
    def unit(self) -> str:
        """The unit of w: as in the track file (a surface), m (a centreline's offset)."""
        return "m" if self.coordinate == OFFSET_NAME else f"the track file's {self.coordinate}"

    def jet(self, s: ca.SX, w: ca.SX, dw: ca.SX, ddw: ca.SX) -> list:
        """The jet (layout.N_JET entries) of the line at s, to order LINE_JET_ORDER with the
        surface normal, as SX of any expressions s, w, w', w'' (e.g. an RK4 stage's); the
        entries of higher orders are zeros, which no kernel of order LINE_JET_ORDER reads
        (tested)."""
        out = self._jet_function(ca.vertcat(s, w, dw, ddw))
        return [out[i] for i in range(layout.N_JET)]

    @cached_property
    def _jet_function(self) -> ca.Function:
        """(s, w, w', w'') -> the jet: the total derivatives of the module docstring, taken on
        symbols (CasADi differentiates with respect to symbols only); a ribbon's own."""
        if self.ribbon_jet is not None:
            return self.ribbon_jet
        s, w, dw, ddw = (ca.SX.sym(n) for n in ("s", "w", "dw", "ddw"))
        point = self.geometry(s, w)
        parts = [point[0:3], point[3:6], point[6:9]]

        def along(e: ca.SX) -> ca.SX:
            return ca.jacobian(e, s) + ca.jacobian(e, w) * dw + ca.jacobian(e, dw) * ddw

        jet = [ca.SX(0)] * layout.N_JET
        starts = (layout.jet_c(0, 0), layout.jet_n(0, 0), layout.jet_nu(0, 0))
        for part, start in zip(parts, starts, strict=True):
            for k in range(LINE_JET_ORDER + 1):
                for i in range(3):
                    jet[start + 3 * k + i] = part[i]
                if k < LINE_JET_ORDER:
                    part = along(part)
        inputs = [ca.vertcat(s, w, dw, ddw)]
        return ca.Function("line_jet", inputs, [ca.vertcat(*jet)], ["point"], ["jet"])

    def surface_at(self, s: FloatArray, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The surface g(s, w) and its unit normal at points s, w (n,), on NumPy: (n, 3) each."""
        s, w = (np.asarray(a, float).reshape(-1) for a in (s, w))
        out = np.asarray(self.geometry.map(s.shape[0])(s[None, :], w[None, :]), float).T
        return out[:, 0:3], out[:, 6:9]

    def jet_at(self, points: FloatArray) -> FloatArray:
        """The jet at points (n, 4) of (s, w, w', w''), on NumPy: shape (n, layout.N_JET)."""
        points = np.asarray(points, float).reshape(-1, 4)
        out = self._jet_function.map(points.shape[0])(points.T)
        return np.asarray(out, float).T.reshape(points.shape[0], layout.N_JET)


def _sx(off, exprs, s: ca.SX, w: ca.SX, q: list[float]) -> ca.SX:
    """SymPy expressions of (s, w, parameters) as SX, their common parts shared (lambdify's
    CSE: without it each repeated sub-expression is a node of its own)."""
    import sympy as sp  # lazy: as in _build

    ns = [_casadi_namespace(), "math"]
    return ca.vertcat(*sp.lambdify((off.s, off.w, off.params), list(exprs), ns, cse=True)(s, w, q))


def _geometry(off, q: list[float], s_grid: FloatArray, w_grid: FloatArray) -> ca.Function:
    """(s, w) -> (g, unit rider direction, unit surface normal): the normal g_s x g_w, signed
    up where the file's path (w_grid at s_grid) is first not level, as a surface track's
    (:func:`pumptrack.tracks.symbolic.upward_sign`)."""
    from pumptrack.tracks import symbolic  # lazy: it imports SymPy

    s, w = ca.SX.sym("s"), ca.SX.sym("w")
    g = _sx(off, off.g, s, w, q)
    normal = ca.cross(ca.jacobian(g, s), ca.jacobian(g, w))
    z = ca.Function("normal_z", [s, w], [normal[2]]).map(s_grid.size)
    up = symbolic.upward_sign(np.asarray(z(s_grid[None, :], w_grid[None, :])).ravel(),
                              off.flip_normal)  # fmt: skip
    normal = up * normal / ca.norm_2(normal)
    if off.rider is None:
        rider = normal
    else:
        rider = _sx(off, off.rider, s, w, q)
        rider = rider if off.rider_unit else rider / ca.norm_2(rider)
    return ca.Function("line_geometry", [s, w], [ca.vertcat(g, rider, normal)], ["s", "w"], ["g"])


def _casadi_namespace() -> dict:
    """The track expressions' functions as CasADi's, for sympy.lambdify."""
    return {name: getattr(ca, name) for name in FUNCTION_NAMES}


#: The free lines built so far, by track (file data and parameter values): a build derives
#: with SymPy, and the transcription asks for the line several times.
_LINES: dict[tuple[str, tuple[tuple[str, float], ...]], SurfaceLine] = {}


def line_key(track: Track) -> tuple[str, tuple[tuple[str, float], ...]]:
    """A track's free line's key: its file's data and its parameter values."""
    return track.spec.digest, track.values


def free_line(track: Track) -> SurfaceLine:
    """The free line of a surface track with a ``line_strip`` (built once per track); TrackError
    (one line) when the track has none or its strip or jerk bound is not a finite range."""
    key = line_key(track)
    if key not in _LINES:
        _LINES[key] = _build(track)
    return _LINES[key]


def _build(track: Track) -> SurfaceLine:
    """The free line of :func:`free_line`, derived."""
    import sympy as sp  # lazy: SymPy (0.3 s) only where a line is free

    from pumptrack.tracks import symbolic  # lazy: it imports SymPy

    spec = track.spec
    if spec.line_strip is None or spec.line_jerk is None:
        raise TrackError(
            f"{spec.source}: a free line needs 'line_strip' (a surface) or 'width' (a "
            "centreline) and 'line_jerk' in the track file (the strip across and the bound on "
            "d^3w/ds^3)"
        )
    values = track.parameters
    key = "line_strip" if spec.geometry == "surface" else "width"
    lo, hi = (evaluate(t, values, spec.where(key)) for t in spec.line_strip)
    jerk = evaluate(spec.line_jerk, values, spec.where("line_jerk"))
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise TrackError(
            f"{spec.where(key)}: must be [w_min, w_max] with w_min < w_max, got [{lo:g}, {hi:g}]"
            if key == "line_strip"
            else f"{spec.where(key)}: must be positive and finite [m], got {hi - lo:g}"
        )
    if not (np.isfinite(jerk) and jerk > 0):
        raise TrackError(f"{spec.where('line_jerk')}: must be positive and finite, got {jerk:g}")
    off = symbolic.off_path(spec, values)
    q = [values[p.name] for p in off.params]
    on_path = sp.sympify(symbolic.path_expression(spec))
    derivatives = [on_path]
    for _ in range(PATH_ORDER):
        derivatives.append(derivatives[-1].diff(off.s))
    path_fn = sp.lambdify((off.s, off.params), derivatives, "numpy")

    def path(at: FloatArray) -> FloatArray:
        at = np.asarray(at, float).reshape(-1)
        cols = path_fn(at, q)
        return np.stack([np.broadcast_to(np.asarray(c, float), at.shape) for c in cols], 1)

    inside = path(np.linspace(0.0, track.extent, 257))[:, 0]
    if np.any(inside < lo - 1e-12) or np.any(inside > hi + 1e-12):
        spans = f"[{inside.min():g}, {inside.max():g}]"
        raise TrackError(
            f"{spec.where(key)}: the file's own path leaves the strip [{lo:g}, {hi:g}] "
            f"(it spans {spans})"
        )
    if spec.geometry == "centreline" and spec.rider == "normal":
        return SurfaceLine(track, (lo, hi), jerk, ribbon.geometry(track), path,
                           ribbon.line_jet(track))  # fmt: skip
    s_grid = np.linspace(0.0, track.extent, symbolic.SIGN_POINTS)
    geometry = _geometry(off, q, s_grid, path(s_grid)[:, 0])
    return SurfaceLine(track, (lo, hi), jerk, geometry, path)

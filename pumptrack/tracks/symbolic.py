"""A closed-form track as SymPy: the centreline c(s) and the raw rider part.

The rider part is what the generated kernel differentiates: the unit direction itself when it is
one (the paper's tube normal, "vertical"), a vector to normalise (a surface normal, rider
expressions), or the bank angle of a banked normal; the composition into the unit n happens in
the generic jet operations (:mod:`pumptrack.tracks.compose`), so that no per-track derivation
differentiates a normalisation. The parameters stay symbols (the generated code takes their
values at run time); definitions are substituted. Before anything is derived,
:func:`check_geometry` evaluates c, the tangent and the rider direction on a grid over the track
and refuses a degenerate one (zero tangent, zero rider direction, a vertical tangent under a
banked normal, NaN) with one line naming the key and the place.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import sympy as sp

from pumptrack.arrays import BoolArray, FloatArray
from pumptrack.tracks import compose
from pumptrack.tracks.expressions import parse
from pumptrack.tracks.spec import TrackError, TrackSpec

#: Points of the degeneracy check over one lap (or the open track's length).
CHECK_POINTS = 2001
#: A tangent or rider direction shorter than this (relative to the track's size) is degenerate.
DEGENERATE = 1e-9


def coordinate_symbol(name: str) -> sp.Symbol:
    """The SymPy symbol of a path coordinate."""
    return sp.Symbol(name, real=True)


def parameter_symbol(name: str) -> sp.Symbol:
    """The SymPy symbol of a track parameter."""
    return sp.Symbol(name, real=True)


@dataclass(frozen=True)
class SymbolicTrack:
    """c(s) and the rider part in the coordinate and parameter symbols."""

    spec: TrackSpec
    s: sp.Symbol
    params: tuple[sp.Symbol, ...]  #: in the order of spec.parameters
    c: sp.Matrix
    rider: sp.Matrix  #: n (unit), v (to normalise) or the 1-vector (bank,), per ``composition``
    composition: str  #: one of layout.RIDER_COMPOSITIONS
    extent: sp.Expr  #: lap or length, in the parameters
    #: the surface normal part (same forms as ``rider``) and how it becomes the unit nu
    normal: sp.Matrix
    normal_composition: str

    def _unit(self, part: sp.Matrix, composition: str) -> sp.Matrix:
        if composition == "unit":
            return part
        if composition == "normalise":
            return part / sp.sqrt(part.dot(part))
        return _banked_normal(self.c, self.s, part[0])

    @property
    def n(self) -> sp.Matrix:
        """The unit rider direction as one SymPy expression (for checks; large when banked)."""
        return self._unit(self.rider, self.composition)

    @property
    def nu(self) -> sp.Matrix:
        """The unit surface normal as one SymPy expression (for checks; large when banked)."""
        return self._unit(self.normal, self.normal_composition)


def _names(
    spec: TrackSpec, free_line: bool = False
) -> tuple[dict[str, sp.Expr], sp.Symbol, tuple[sp.Symbol, ...]]:
    """Coordinate, parameters and (parsed, in order) definitions by name; with ``free_line``,
    the definition that ``path`` names is the surface coordinate itself (the line is free)."""
    s = coordinate_symbol(spec.coordinate)
    params = tuple(parameter_symbol(p) for p in spec.parameters)
    names: dict[str, sp.Expr] = {spec.coordinate: s, **{p.name: p for p in params}}
    if spec.geometry == "surface":
        names[spec.surface_coordinate] = coordinate_symbol(spec.surface_coordinate)
    for key, text in spec.definitions.items():
        if free_line and key == spec.path:
            names[key] = coordinate_symbol(spec.surface_coordinate)
            continue
        names[key] = parse(text, names, spec.where(f"definitions.{key}"))
    return names, s, params


def _vector(texts: tuple[str, str, str], names: dict, spec: TrackSpec, key: str) -> sp.Matrix:
    return sp.Matrix([parse(t, names, spec.where(f"{key}[{i}]")) for i, t in enumerate(texts)])


def _is_unit(v: sp.Matrix) -> bool:
    """True when |v|^2 simplifies to 1 (e.g. the paper's tube normal): no normalisation needed."""
    norm2 = sp.expand(v.dot(v))
    return sp.count_ops(norm2) < 200 and sp.trigsimp(norm2) == 1


def _banked_normal(c: sp.Matrix, s: sp.Symbol, bank: sp.Expr) -> sp.Matrix:
    """z-up made perpendicular to the tangent, rotated about it by bank (positive: to the left)."""
    tangent = c.diff(s)
    t = tangent / sp.sqrt(tangent.dot(tangent))
    up = sp.Matrix([0, 0, 1]) - t[2] * t
    n0 = up / sp.sqrt(1 - t[2] ** 2)
    left = n0.cross(t)
    return sp.cos(bank) * n0 + sp.sin(bank) * left


def _raw(spec: TrackSpec, values: dict[str, float]) -> SymbolicTrack:
    """The track with its rider and normal parts (not yet known to be unit).

    The surface normal is ``dg/ds x dg/dw`` on the path for a surface (signed to point up where
    first not level, or flipped by ``flip_normal``), the banked normal for a centreline.
    """
    names, s, params = _names(spec)
    extent_key = "lap" if spec.closed else "length"
    extent = parse(spec.extent, {p.name: p for p in params}, spec.where(extent_key))
    if spec.geometry == "surface":
        assert spec.surface is not None and spec.path is not None
        w = coordinate_symbol(spec.surface_coordinate)
        g = _vector(spec.surface, names, spec, "surface")
        along = parse(spec.path, names, spec.where("path"))
        c = g.xreplace({w: along})
        normal = g.diff(s).cross(g.diff(w)).xreplace({w: along})
        normal = normal * _upward_sign(spec, normal, s, params, extent, values)
        normal_composition = "normalise"
    else:
        assert spec.centreline is not None
        c = _vector(spec.centreline, names, spec, "centreline")
        normal = sp.Matrix([parse(spec.bank, names, spec.where("bank"))])
        normal_composition = "banked"
    if spec.rider == "vertical":
        rider, composition = sp.Matrix([0, 0, 1]), "unit"
    elif spec.rider == "normal":
        rider, composition = normal, normal_composition
    else:
        rider = _vector(spec.rider, names, spec, "rider")  # type: ignore[arg-type]
        composition = "normalise"
    return SymbolicTrack(spec, s, params, c, rider, composition, extent, normal, normal_composition)


@dataclass(frozen=True)
class OffPath:
    """A track off its path: the surface g(s, w) and the rider part at (s, w), each in the
    coordinate, the surface coordinate (a centreline's offset) and the parameters; the surface
    normal is g_s x g_w, which :mod:`pumptrack.tracks.surface_line` forms with CasADi (SymPy's
    derivative of a banked ribbon's normal is too large to differentiate twice more)."""

    s: sp.Symbol
    w: sp.Symbol
    params: tuple[sp.Symbol, ...]
    g: sp.Matrix
    #: the rider direction (unit when ``rider_unit``, else to normalise); None: the normal
    rider: sp.Matrix | None
    rider_unit: bool
    flip_normal: bool  #: the file's flip_normal: the normal points down where first not level


#: The offset across a centreline's banked ribbon, as a symbol [m].
OFFSET = sp.Dummy("offset", real=True)


def path_expression(spec: TrackSpec) -> sp.Expr:
    """A surface track's path w(s), its definitions substituted; a centreline's is w = 0 (the
    offset across its banked ribbon)."""
    if spec.path is None:
        return sp.S.Zero
    return parse(spec.path, _names(spec)[0], spec.where("path"))


def across(c: sp.Matrix, s: sp.Symbol, bank: sp.Expr) -> sp.Matrix:
    """The unit direction across a centreline's banked ribbon: the left of the upright normal
    turned by the bank, perpendicular to the tangent and to the banked normal."""
    tangent = c.diff(s)
    t = tangent / sp.sqrt(tangent.dot(tangent))
    up = sp.Matrix([0, 0, 1]) - t[2] * t
    n0 = up / sp.sqrt(1 - t[2] ** 2)
    return sp.cos(bank) * n0.cross(t) - sp.sin(bank) * n0


def off_path(spec: TrackSpec, values: dict[str, float]) -> OffPath:
    """The track's geometry at any (s, w) of its surface (:class:`OffPath`): a surface's
    g(s, w); a centreline's banked ribbon g = c(s) + w a(s) (:func:`across`), w in metres.

    Rider expressions that use the path must name it through the definition ``path`` names
    (the paper's ``theta``): on a free line that name is the surface coordinate.
    """
    if spec.geometry == "samples":
        raise TrackError(f"{spec.source}: a free line needs a closed-form surface or centreline")
    if (
        isinstance(spec.rider, tuple)
        and spec.path is not None
        and spec.path not in spec.definitions
    ):
        raise TrackError(
            f"{spec.where('path')}: with rider expressions a free line needs the path named by "
            'a definition (path = "theta", [definitions] theta = ...)'
        )
    names, s, params = _names(spec, free_line=True)
    # a centreline has no surface coordinate of its own: a symbol no name of the file can be
    w = coordinate_symbol(spec.surface_coordinate) if spec.geometry == "surface" else OFFSET
    if spec.geometry == "surface":
        assert spec.surface is not None
        g = _vector(spec.surface, names, spec, "surface")
    else:
        assert spec.centreline is not None
        c = _vector(spec.centreline, names, spec, "centreline")
        g = c + w * across(c, s, parse(spec.bank, names, spec.where("bank")))
    if spec.rider == "vertical":
        rider, unit = sp.Matrix([0, 0, 1]), True
    elif spec.rider == "normal":
        rider, unit = None, False
    else:
        rider = _vector(spec.rider, names, spec, "rider")  # type: ignore[arg-type]
        unit = _is_unit(rider)
    return OffPath(s, w, params, g, rider, unit, spec.flip_normal)


def _numeric(expr: sp.Matrix, s: sp.Symbol, params: tuple, values: list[float], grid) -> FloatArray:
    """Values of a 3-vector expression on the grid, shape (len(grid), 3)."""
    fn = sp.lambdify((s, params), list(expr), "numpy")
    with np.errstate(all="ignore"):
        cols = fn(grid, values)
    return np.stack([np.broadcast_to(np.asarray(c, dtype=float), grid.shape) for c in cols], 1)


def _first_bad(ok: BoolArray, grid: FloatArray, spec: TrackSpec) -> str | None:
    """Where ``ok`` first fails, as "s = value"; None if it never does."""
    if np.all(ok):
        return None
    return f"{spec.coordinate} = {grid[np.argmin(ok)]:.6g}"


def check_geometry(track: SymbolicTrack, values: dict[str, float]) -> None:
    """Refuse a track that is degenerate anywhere on its lap or length (module docstring)."""
    spec, s = track.spec, track.s
    vals = [values[p.name] for p in track.params]
    extent = float(track.extent.xreplace(dict(zip(track.params, vals, strict=True))))
    key = "lap" if spec.closed else "length"
    if not (np.isfinite(extent) and extent > 0):
        raise TrackError(f"{spec.where(key)}: must be positive and finite, got {extent!r}")
    grid = np.linspace(0.0, extent, CHECK_POINTS)
    geometry_key = spec.geometry
    c = _numeric(track.c, s, track.params, vals, grid)
    tangent = _numeric(track.c.diff(s), s, track.params, vals, grid)

    def direction(part: sp.Matrix, composition: str) -> FloatArray:
        if composition != "banked":
            return _numeric(part, s, track.params, vals, grid)
        bank = _numeric(sp.Matrix([part[0], 0, 0]), s, track.params, vals, grid)[:, 0]
        with np.errstate(all="ignore"):
            return compose.banked_normal(tangent, bank)

    def refuse_non_finite(values: FloatArray, key: str, what: str) -> None:
        finite = np.isfinite(values)
        if not np.all(finite):
            row, col = np.argwhere(~finite)[0]
            where = f"{key}[{col}]" if key in (geometry_key, "rider") else key
            raise TrackError(f"{spec.where(where)}: {what} at {spec.coordinate} = {grid[row]:.6g}")

    refuse_non_finite(c, geometry_key, "is not finite (NaN or inf)")
    refuse_non_finite(tangent, geometry_key, "has a non-finite derivative")
    size = max(1.0, float(np.max(np.abs(c))))
    speed = np.linalg.norm(tangent, axis=1)
    bad = _first_bad(speed > DEGENERATE * size, grid, spec)
    if bad:
        raise TrackError(f"{spec.where(geometry_key)}: the tangent dc/ds is zero at {bad}")
    if "banked" in (track.composition, track.normal_composition):
        vertical = np.abs(tangent[:, 2]) / speed
        bad = _first_bad(vertical < 1 - 1e-9, grid, spec)
        if bad:
            raise TrackError(f"{spec.where('centreline')}: the tangent is vertical at {bad}")
    rider = direction(track.rider, track.composition)
    normal = direction(track.normal, track.normal_composition)
    normal_key = "bank" if track.normal_composition == "banked" else "surface"
    rider_key = "bank" if track.composition == "banked" else "rider"
    refuse_non_finite(rider, rider_key, "the rider direction is not finite")
    refuse_non_finite(normal, normal_key, "the surface normal is not finite")
    bad = _first_bad(np.linalg.norm(rider, axis=1) > DEGENERATE, grid, spec)
    if bad:
        raise TrackError(f"{spec.where('rider')}: the rider direction is zero at {bad}")
    bad = _first_bad(np.linalg.norm(normal, axis=1) > DEGENERATE, grid, spec)
    if bad:
        raise TrackError(f"{spec.where(normal_key)}: the surface normal is zero at {bad}")


def _upward_sign(spec: TrackSpec, normal: sp.Matrix, s, params, extent, values) -> int:
    """+1 or -1: the surface normal's sign that points up (n_z > 0) where first not level."""
    vals = [values[p.name] for p in params]
    end = float(extent.xreplace(dict(zip(params, vals, strict=True))))
    grid = np.linspace(0.0, end, SIGN_POINTS)
    with np.errstate(all="ignore"):
        z = _numeric(normal, s, params, vals, grid)[:, 2]
    return upward_sign(z, spec.flip_normal)


#: Points over a lap (or length) where the surface normal's sign is chosen.
SIGN_POINTS = 64


def upward_sign(z: FloatArray, flip: bool) -> int:
    """+1 or -1 for normals whose z components along the path are ``z`` (SIGN_POINTS of them):
    the sign that points up where first not level, reversed by ``flip``."""
    nonzero = np.flatnonzero(np.abs(z) > 1e-6)
    sign = 1 if nonzero.size == 0 or z[nonzero[0]] > 0 else -1
    return -sign if flip else sign


def _prepared(spec: TrackSpec, values: dict[str, float]) -> SymbolicTrack:
    track = _raw(spec, values)
    check_geometry(track, values)
    return track


def build(spec: TrackSpec) -> SymbolicTrack:
    """Parse and check (with the file's parameter values) a closed-form track; mark unit riders."""
    if spec.geometry == "samples":
        raise TrackError(f"{spec.source}: a sampled track has no closed form")
    track = _prepared(spec, spec.parameters)
    if track.composition == "normalise" and _is_unit(track.rider):
        track = replace(track, composition="unit")
    if track.normal_composition == "normalise" and _is_unit(track.normal):
        track = replace(track, normal_composition="unit")
    return track


def check(spec: TrackSpec, values: dict[str, float]) -> None:
    """Parse and check a closed-form track with these parameter values (no derivation)."""
    _prepared(spec, values)

"""The measured geometry of a track in a builder's terms: rollers, troughs, berms, lap, slopes.

Everything is measured on the track's jet along the line (distances in metres from
:mod:`pumptrack.tracks.arclength`), never read from its parameters, so any track file gets the
same answer a builder would get with a tape, a level and an inclinometer:

- **Crests and troughs** are the local maxima and minima of the height z along the line that
  stand out by at least :data:`MIN_PROMINENCE_M` (scipy's topographic prominence, within
  :data:`PROMINENCE_WINDOW_M`), so survey noise and the lowest point of a flat run are not
  rollers or troughs; each is placed where z' = 0 exactly. A roller's height is its crest
  above the mean of the lowest points either side (to the next crest; towards the end of an
  open track only if a trough lies there, as a run-out is none). A line that climbs a berm's
  wall (the paper's torus) has its crest there: it is listed as a roller, its height the climb.
- **A berm** is a stretch whose plan-view curvature exceeds ``1 /`` :data:`BERM_MAX_RADIUS_M`
  and that turns by at least :data:`BERM_MIN_TURN_DEG`. The curvature is the heading change
  over :data:`CURVATURE_WINDOW_M` of plan-view line, divided by that length: a ripple shorter
  than the window (a fitted survey's ringing) averages out, a real arc keeps its 1 / R. Its
  entry and exit are where that curvature crosses :data:`ENTRY_FRACTION` of its peak; its
  radius is 1 / peak (the tightest), its apex radius the curvature's at the apex; its
  turn is the heading change from entry to exit (+ = left). The apex is
  the point of half that heading change: the middle of the turn, as a rider sees it, even when
  the tightest point is elsewhere (it coincides with the tightest point on a symmetric berm).
- **Bank** is the tilt of the surface normal about the line's tangent at the apex, in degrees,
  positive when the surface leans into the turn (on a level line it is the normal's tilt from
  vertical; rollers on the berm do not add to it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.signal import find_peaks

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.tracks.arclength import ArcLength, arc_length
from pumptrack.tracks.track import Track

KINDS = ("crest", "trough", "berm entry", "apex", "berm exit")
#: A crest or trough must stand out by this much [m]: more than survey noise, less than a roller.
MIN_PROMINENCE_M = 0.03
#: ... within this length of line centred on it [m]: a dip in a long flat run is no trough,
#: a roller is shorter than this.
PROMINENCE_WINDOW_M = 10.0
#: A berm turns tighter than this radius [m] (a pump-track berm is 2-10 m; a sweeping bend
#: of a straight is not one).
BERM_MAX_RADIUS_M = 15.0
#: ... and turns by at least this much [degrees].
BERM_MIN_TURN_DEG = 45.0
#: The plan-view curvature is averaged over this length of line [m].
CURVATURE_WINDOW_M = 0.5
#: Entry and exit: where the curvature crosses this fraction of its peak in the berm.
ENTRY_FRACTION = 0.1
#: Spacing of the measuring grid along the line [m].
STEP_M = 0.02


@dataclass(frozen=True)
class Feature:
    """One place on the track a rider or a builder names."""

    kind: str  #: one of KINDS
    s: float  #: track coordinate
    m: float  #: distance along the line from s = 0 [m]
    label: str  #: short human label, e.g. "crest 3", "berm 1 apex"


@dataclass(frozen=True)
class Roller:
    """A crest and its height above the mean of the troughs either side [m]."""

    crest: Feature
    height_m: float


@dataclass(frozen=True)
class Berm:
    """A turn: entry, apex and exit, its tightest radius [m], bank at the apex and turn [deg]."""

    entry: Feature
    apex: Feature
    exit: Feature
    radius_m: float
    bank_deg: float  #: positive: the surface leans into the turn
    turn_deg: float  #: signed, + = left
    apex_radius_m: float = math.nan  #: the radius at the apex (radius_m is the tightest)


@dataclass(frozen=True)
class Geometry:
    """The measured geometry of one lap (closed) or the length (open)."""

    closed: bool
    length_m: float  #: lap or length along the line
    height_range_m: tuple[float, float]
    steepest_slope_deg: float
    rollers: tuple[Roller, ...]
    troughs: tuple[Feature, ...]
    berms: tuple[Berm, ...]

    def features(self) -> list[Feature]:
        """Every feature, sorted by the distance along the line."""
        out = [r.crest for r in self.rollers] + list(self.troughs)
        out += [f for b in self.berms for f in (b.entry, b.apex, b.exit)]
        return sorted(out, key=lambda f: f.m)

    def spacings_m(self) -> list[float]:
        """Crest-to-crest distances along the line between consecutive crests with no berm
        apex between them (on a lap, across the start too)."""
        crests = [r.crest.m for r in self.rollers]
        apexes = [b.apex.m for b in self.berms]
        pairs = list(zip(crests, crests[1:], strict=False))
        if self.closed and len(crests) > 1:
            pairs.append((crests[-1], crests[0] + self.length_m))
        out = []
        for a, b in pairs:
            if not any(a < x < b or a < x + self.length_m < b for x in apexes):
                out.append(b - a)
        return out


@dataclass(frozen=True)
class _Grid:
    """The track sampled every STEP_M along the line."""

    arc: ArcLength
    s: FloatArray
    m: FloatArray
    jet: FloatArray

    def column(self, k: int, i: int) -> FloatArray:
        return self.jet[:, layout.jet_c(k, i)]


def _grid(track: Track) -> _Grid:
    arc = arc_length(track)
    length = float(arc.m[-1] - arc.m[0])
    n = max(int(math.ceil(length / STEP_M)), 16)
    m = np.linspace(0.0, length, n, endpoint=not track.closed)
    s = arc.coordinate(m)
    return _Grid(arc, s, m, track.jet(s, 2))


def measure(track: Track) -> Geometry:
    """The geometry of a track, measured on its jet along the line."""
    g = _grid(track)
    z = g.column(0, 2)
    horizontal = np.hypot(g.column(1, 0), g.column(1, 1))
    slope = np.degrees(np.arctan2(np.abs(g.column(1, 2)), horizontal))
    crests = _extrema(track, g, z, "crest")
    troughs = _extrema(track, g, -z, "trough")
    low = min([float(z.min()), *(_height(track, f.s) for f in troughs)])
    high = max([float(z.max()), *(_height(track, f.s) for f in crests)])
    return Geometry(
        track.closed,
        float(g.arc.lap_m if track.closed else g.arc.m[-1]),
        (low, high),
        float(slope.max()),
        tuple(_rollers(track, g, crests, troughs)) if crests else (),
        tuple(troughs),
        tuple(_berms(track, g)),
    )


def _feature(g: _Grid, kind: str, s: float, label: str) -> Feature:
    return Feature(kind, float(s), float(g.arc.metres(s)), label)


def _extrema(track: Track, g: _Grid, z: FloatArray, kind: str) -> list[Feature]:
    """Prominent maxima of z (pass -z for minima), each refined to where z' = 0."""
    n = z.shape[0]
    window = round(PROMINENCE_WINDOW_M / (g.m[1] - g.m[0]))
    if track.closed:  # three laps, so prominence sees around the start; keep the middle one
        peaks, _ = find_peaks(np.tile(z, 3), prominence=MIN_PROMINENCE_M, wlen=window)
        peaks = peaks[(peaks >= n) & (peaks < 2 * n)] - n
    else:
        peaks, _ = find_peaks(z, prominence=MIN_PROMINENCE_M, wlen=window)
    sign = 1.0 if kind == "crest" else -1.0
    out = sorted(_refine(track, g, int(p), sign) for p in peaks)
    return [_feature(g, kind, s, f"{kind} {i + 1}") for i, s in enumerate(out)]


def _refine(track: Track, g: _Grid, i: int, sign: float) -> float:
    """The coordinate of the maximum of sign z next to grid point i, where z' = 0 (the grid
    point itself at the end of an open track)."""
    n = g.s.shape[0]

    def at(j: int) -> float:
        if track.closed:
            return float(g.s[j % n] + track.extent * (j // n))
        return float(g.s[min(max(j, 0), n - 1)])

    def dz(s: float) -> float:
        return sign * float(track.jet(np.array([s]), 1)[0, layout.jet_c(1, 2)])

    lo, hi = at(i - 1), at(i + 1)
    s = brentq(dz, lo, hi, xtol=1e-12) if dz(lo) > 0 > dz(hi) else float(g.s[i])
    return _wrap(track, s, track.extent)


def _height(track: Track, s: float) -> float:
    return float(track.jet(np.array([s]), 0)[0, layout.jet_c(0, 2)])


def _rollers(track: Track, g: _Grid, crests: list[Feature], troughs: list[Feature]) -> list[Roller]:
    """Each crest with its height above the mean of the lowest points to the neighbouring
    crests; on an open track, the side towards an end counts only if a trough lies there (a
    run-out downhill is no trough)."""
    z = g.column(0, 2)
    n = z.shape[0]
    step = g.m[1] - g.m[0]
    marks = [round(c.m / step) % n for c in crests]
    if track.closed:
        edges: list[int | None] = [marks[-1] - n, *marks, marks[0] + n]
    else:
        before = [round(t.m / step) for t in troughs if t.m < crests[0].m]
        after = [round(t.m / step) for t in troughs if t.m > crests[-1].m]
        edges = [before[0] if before else None, *marks, after[-1] if after else None]

    def lowest(a: int | None, b: int | None) -> list[float]:
        if a is None or b is None:
            return []
        span = np.arange(a, b + 1) % n
        return [_height(track, _refine(track, g, int(span[np.argmin(z[span])]), -1.0))]

    out = []
    for k, c in enumerate(crests):
        sides = lowest(edges[k], edges[k + 1]) + lowest(edges[k + 1], edges[k + 2])
        base = float(np.mean(sides)) if sides else float(z.min())
        out.append(Roller(c, _height(track, c.s) - base))
    return out


def _heading(track: Track, g: _Grid) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Grid distances m, plan-view heading [rad] and plan-view distance [m], over three laps
    (closed) or the length (open), so a window or a walk never runs off the end of a lap."""
    dx, dy = g.column(1, 0), g.column(1, 1)
    theta = np.unwrap(np.arctan2(dy, dx))
    speed = np.linalg.norm(g.jet[:, [layout.jet_c(1, i) for i in range(3)]], axis=1)
    rate = np.hypot(dx, dy) / speed  # plan-view metres per metre of line
    step = g.m[1] - g.m[0]
    plan = np.concatenate([[0.0], np.cumsum((rate[:-1] + rate[1:]) / 2 * step)])
    if not track.closed:
        return g.m, theta, plan
    turn = float(np.unwrap(np.append(theta, math.atan2(dy[0], dx[0])))[-1] - theta[0])
    plan_lap = plan[-1] + (rate[-1] + rate[0]) / 2 * step
    lap = g.arc.lap_m
    return (
        np.concatenate([g.m - lap, g.m, g.m + lap]),
        np.concatenate([theta - turn, theta, theta + turn]),
        np.concatenate([plan - plan_lap, plan, plan + plan_lap]),
    )


def _crossing(m: FloatArray, f: FloatArray, i: int, j: int, level: float) -> float:
    """The distance where f, linear between grid points i and j, equals level."""
    w = (level - f[i]) / (f[j] - f[i]) if f[j] != f[i] else 0.0
    return float(m[i] + w * (m[j] - m[i]))


def _curvature(m: FloatArray, theta: FloatArray, plan: FloatArray) -> FloatArray:
    """Plan-view curvature [1/m]: the heading change over CURVATURE_WINDOW_M of line divided by
    its plan-view length."""
    half = max(1, round(CURVATURE_WINDOW_M / 2 / (m[1] - m[0])))
    idx = np.arange(m.shape[0])
    a, b = np.clip(idx - half, 0, len(m) - 1), np.clip(idx + half, 0, len(m) - 1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.nan_to_num((theta[b] - theta[a]) / (plan[b] - plan[a]))


def _turns(kappa: FloatArray, first: int, n: int) -> dict[tuple[int, int], tuple[int, int, int]]:
    """(lo, hi) grid index span -> (peak, lo, hi) of each run of curvature tighter than a berm's
    starting in first..first + n, widened to where it falls below ENTRY_FRACTION of its peak
    (two runs that widen to the same span are one berm)."""
    tight = np.abs(kappa) >= 1 / BERM_MAX_RADIUS_M
    found: dict[tuple[int, int], tuple[int, int, int]] = {}
    for i in range(first, first + n):
        if not tight[i] or (i > 0 and tight[i - 1]):  # not a run's first point
            continue
        j = i
        while j + 1 < len(kappa) and tight[j + 1] and j + 1 < i + n:
            j += 1
        peak = i + int(np.argmax(np.abs(kappa[i : j + 1])))
        signed = kappa * math.copysign(1.0, kappa[peak])
        level = ENTRY_FRACTION * signed[peak]
        lo, hi = peak, peak
        while lo > 0 and signed[lo - 1] >= level and peak - lo < n:
            lo -= 1
        while hi + 1 < len(kappa) and signed[hi + 1] >= level and hi - peak < n:
            hi += 1
        key = ((lo - first) % n, (hi - first) % n)
        if key not in found or abs(kappa[peak]) > abs(kappa[found[key][0]]):
            found[key] = (peak, lo, hi)
    return found


def _berms(track: Track, g: _Grid) -> list[Berm]:
    m, theta, plan = _heading(track, g)
    kappa = _curvature(m, theta, plan)
    n = g.m.shape[0]
    first = n if track.closed else 0
    turns = []
    for peak, lo, hi in _turns(kappa, first, n).values():
        signed = kappa * math.copysign(1.0, kappa[peak])
        level = ENTRY_FRACTION * signed[peak]
        entry_m = _crossing(m, signed, lo - 1, lo, level) if lo > 0 else float(m[lo])
        exit_m = _crossing(m, signed, hi + 1, hi, level) if hi + 1 < len(m) else float(m[hi])
        heading = np.interp([entry_m, exit_m], m, theta)
        turn = float(heading[1] - heading[0])
        if abs(math.degrees(turn)) < BERM_MIN_TURN_DEG:
            continue
        sign = math.copysign(1.0, turn)  # the heading rises through the berm times sign
        middle = sign * (heading[0] + turn / 2)
        apex_m = float(np.interp(middle, sign * theta[lo : hi + 1], m[lo : hi + 1]))
        at_apex = abs(float(np.interp(apex_m, m, kappa)))
        turns.append((entry_m, apex_m, exit_m, abs(kappa[peak]), at_apex, turn))
    turns.sort(key=lambda t: _wrap(track, t[1], g.arc.lap_m))
    berms: list[Berm] = []
    for k, (entry_m, apex_m, exit_m, peak_kappa, apex_kappa, turn) in enumerate(turns):
        entry, apex, exit_ = (
            _feature(g, kind, _wrap(track, float(g.arc.coordinate(x)), track.extent),
                     f"berm {k + 1} {kind.split()[-1]}")
            for kind, x in (("berm entry", entry_m), ("apex", apex_m), ("berm exit", exit_m))
        )  # fmt: skip
        bank = _bank(track, apex.s) * math.copysign(1.0, turn)
        berms.append(
            Berm(entry, apex, exit_, 1 / peak_kappa, bank, math.degrees(turn), 1 / apex_kappa)
        )
    return berms


def _wrap(track: Track, x: float, period: float) -> float:
    """x into one lap [0, period) on a closed track (a hair below period counts as 0)."""
    if not track.closed:
        return x
    x %= period
    return 0.0 if period - x < 1e-9 * period else x


def _bank(track: Track, s: float) -> float:
    """The tilt of the surface normal about the tangent at s [degrees], + = to the left."""
    jet = track.jet(np.array([s]), 1 | layout.JET_WITH_NORMAL)[0]
    t = jet[[layout.jet_c(1, i) for i in range(3)]]
    t = t / np.linalg.norm(t)
    nu = jet[[layout.jet_nu(0, i) for i in range(3)]]
    up = np.array([0.0, 0.0, 1.0]) - t[2] * t
    n0 = up / np.linalg.norm(up)
    return math.degrees(math.atan2(float(nu @ np.cross(n0, t)), float(nu @ n0)))

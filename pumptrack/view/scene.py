"""What the viewer and the animation show of a run, computed once in SI units.

A :class:`Scene` holds the band of riding surface along the bike's line, the bike's and the
rider's positions, the ground's force on the bike as an arrow, and the readouts (t, s, speed,
l, N) at every grid point; ride.html and the MP4/GIF draw the same scene. Heights of flat
tracks (0.3 m rollers on a 40 m oval) would be invisible at true scale, so the scene proposes a
vertical exaggeration; the viewer can switch back to true scale.

The scene also carries the pumping guide's two readings of a run (:mod:`pumptrack.guide`):
the phase of the link at every grid point (compress, extend, hold) and the track's measured
features (:mod:`pumptrack.tracks.features`) at each place the run passes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from pumptrack import derived, guide, layout
from pumptrack.tracks import Track
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.features import measure
from pumptrack.tracks.surface_line import SurfaceLine
from pumptrack.trajectory import Trajectory, values_at

#: Half width of the drawn track surface either side of the bike's line [m].
RIBBON_HALF_WIDTH = 1.0
#: Points along the drawn surface band, and across it.
RIBBON_ALONG, RIBBON_ACROSS = 400, 5
#: The surface is drawn this far below the bike's line [m], so that the line stays visible.
RIBBON_DROP = 0.05
#: The longest force arrow as a fraction of the scene's horizontal size.
ARROW_FRACTION = 0.25
#: Heights are exaggerated until they span at least this fraction of the horizontal size.
MIN_HEIGHT_FRACTION = 0.2
#: Each later lap of a closed track's line is drawn this much higher [m], so that laps do not
#: hide each other where they overlap.
LAP_LIFT = 0.06
#: The arrow head: its length as a fraction of the arrow, and its half angle [rad].
HEAD_FRACTION, HEAD_ANGLE = 0.25, 0.45


@dataclass(frozen=True)
class Passed:
    """A track feature where the run passes it (on a closed track: once per lap it covers)."""

    kind: str  #: one of pumptrack.tracks.features.KINDS
    label: str  #: e.g. "crest 3"
    s: float  #: the track coordinate of the pass (laps accumulate, as the run's s)
    m: float  #: distance along the line from s = 0 over the laps [m]
    lap: int  #: the lap of the run it is passed on, from 1 (0 on an open track)
    point: tuple[float, float, float]  #: the bike's line c(s) there, lifted as the lap's line


@dataclass(frozen=True)
class Scene:
    """A run as drawn: positions [m], forces [N], readouts in SI units, at the grid points."""

    track: str  #: the track's name
    coordinate: str  #: the name of s (phi, x, s)
    unit: str  #: the unit of s
    t: np.ndarray  #: (n,) [s]
    s: np.ndarray  #: (n,) the track coordinate
    l: np.ndarray  #: (n,) link length [m]
    speed: np.ndarray  #: (n,) bike speed [m/s]
    normal: np.ndarray  #: (n,) normal force N [N] (lift-off where < 0)
    power: np.ndarray  #: (n,) the rider's link power P_link [W]
    push: np.ndarray  #: (n,) the rider's push along the link F_link [N] (< 0: pulling)
    bike: np.ndarray  #: (n, 3)
    line: np.ndarray  #: (n, 3): the bike's line as drawn (later laps lifted by LAP_LIFT)
    rider: np.ndarray  #: (n, 3)
    arrow: np.ndarray  #: (n, 3, 3): tip and the two ends of the head of the force arrow
    surface: np.ndarray  #: (3, RIBBON_ACROSS, RIBBON_ALONG): x, y, z of the surface band
    newton_per_metre: float  #: force per metre of arrow [N/m]
    z_exaggeration: float  #: proposed vertical scale of surface, bike and rider (1: true scale)
    bounds: np.ndarray  #: (3, 2): low and high x, y, z of everything drawn [m]
    #: where the rider's and the ground's limits bind and are broken (pumptrack.rideable.marks:
    #: name, label, grid indices ``binds`` and ``beyond``); empty: not judged
    limits: tuple[dict, ...] = ()
    #: the phase of the link at each grid point (:func:`pumptrack.guide.phases`)
    phase: tuple[str, ...] = ()
    #: the track's features where the run passes them, in the order of s
    features: tuple[Passed, ...] = ()
    #: on a free line, the track file's own path at the run's s (n, 3) beside the chosen line
    #: (later laps lifted as the line); None: the line is the file's path
    path: np.ndarray | None = None


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def centreline(track: Track, s: np.ndarray, backend: str = "native") -> np.ndarray:
    """The track's own line c(s) at the points s, (n, 3) [m]."""
    return track.jet(s, 1, backend)[:, [layout.jet_c(0, i) for i in range(3)]]


def ribbon(track: Track, s: np.ndarray, backend: str = "native") -> np.ndarray:
    """x, y, z (3, across, len(s)) of the surface band c + w (t x nu) - drop nu along s."""
    jet = track.jet(s, 1 | layout.JET_WITH_NORMAL, backend)
    c = jet[:, [layout.jet_c(0, i) for i in range(3)]]
    tangent = jet[:, [layout.jet_c(1, i) for i in range(3)]]
    nu = jet[:, layout.JET_NU : layout.JET_NU + 3]
    side = _unit(np.cross(tangent, nu))
    across = np.linspace(-RIBBON_HALF_WIDTH, RIBBON_HALF_WIDTH, RIBBON_ACROSS)
    band = (c - RIBBON_DROP * nu)[None] + across[:, None, None] * side[None]
    return np.moveaxis(band, -1, 0)


def strip(line: SurfaceLine, s: np.ndarray) -> np.ndarray:
    """x, y, z (3, across, len(s)) of a free line's strip: the surface g(s, w) over the file's
    line_strip in w, drawn RIBBON_DROP below along the normal as the band is."""
    w = np.linspace(*line.strip, RIBBON_ACROSS)
    ss, ww = np.meshgrid(s, w)
    g, nu = line.surface_at(ss.ravel(), ww.ravel())
    band = (g - RIBBON_DROP * nu).reshape(*ss.shape, 3)
    return np.moveaxis(band, -1, 0)


def surface_span(track: Track, s: np.ndarray) -> np.ndarray:
    """Where the band is drawn: one whole lap of a closed track, the run's span of an open one."""
    if track.closed:
        return np.linspace(float(s[0]), float(s[0]) + track.extent, RIBBON_ALONG)
    return np.linspace(float(s.min()), float(s.max()), RIBBON_ALONG)


def _laps(track: Track, s: np.ndarray, start: float) -> np.ndarray:
    """The whole laps from the run's start ``start`` to each s (0 on an open track)."""
    return np.floor((s - start) / track.extent) if track.closed else np.zeros_like(s)


def passes(track: Track, s: np.ndarray, backend: str = "native") -> tuple[Passed, ...]:
    """The track's features between the run's lowest and highest s: on a closed track each
    lap's copy the run covers, on an open track those within its span."""
    closed = track.closed
    arc = arc_length(track, reach=s)
    period, lap_m = (track.extent, arc.lap_m) if closed else (0.0, 0.0)
    lo, hi = (float(m) for m in arc.metres(np.array([s.min(), s.max()])))
    passed = guide.passes(measure(track).features(), arc, lo, hi)
    found = [(f, f.s + k * period, f.m + k * lap_m) for f, k in passed]
    if not found:
        return ()
    at = np.array([p[1] for p in found])
    lap = _laps(track, at, float(s[0]))
    c = centreline(track, at, backend)
    c[:, 2] += LAP_LIFT * lap
    return tuple(
        Passed(f.kind, f.label, float(where), float(m), int(k) + 1 if closed else 0,
               (float(p[0]), float(p[1]), float(p[2])))
        for (f, where, m), k, p in zip(found, lap, c, strict=True)
    )  # fmt: skip


def geometry_size(points: np.ndarray) -> tuple[float, float]:
    """Horizontal size (the larger of x and y) and height of points (n, 3) [m]."""
    size = points.max(axis=0) - points.min(axis=0)
    return float(size[:2].max()), max(float(size[2]), 1e-9)


def _arrows(bike: np.ndarray, force: np.ndarray, scale: float, along: np.ndarray) -> np.ndarray:
    """Tip and head ends of arrows from the bike along ``force * scale`` [m per N].

    The head lies in the plane of the force and the direction of travel, so it reads from the
    side the rider is seen from.
    """
    vector = force * scale
    tip = bike + vector
    back = -HEAD_FRACTION * vector
    length = np.linalg.norm(vector, axis=1, keepdims=True)
    across = np.cross(np.cross(vector, along), vector)
    norm = np.linalg.norm(across, axis=1, keepdims=True)
    across = np.divide(across, norm, out=np.zeros_like(across), where=norm > 0)
    spread = np.tan(HEAD_ANGLE) * HEAD_FRACTION * length * across
    return np.stack([tip, tip + back + spread, tip + back - spread], axis=1)


def build(
    traj: Trajectory,
    track: Track,
    optimum: derived.Derived,
    backend: str = "native",
    limits: Sequence[dict] = (),
    line: SurfaceLine | None = None,
) -> Scene:
    """The scene of a run on the ground, from its trajectory and its derived quantities
    (kinematics and contact): any run, solved or rolled out; ``limits``: where they bind
    (:func:`pumptrack.rideable.marks`); ``line``: the free line it rode (its strip drawn, and
    the file's path beside it)."""
    kin, contact = optimum.kin, optimum.contact
    sc = compose(track, traj.t, traj.x[:, 0], traj.x[:, layout.STATE_L],
                 traj.x[:, layout.STATE.index("dl")], kin.speed, contact.normal, kin.bike,
                 kin.rider, contact.force, contact.power_link, contact.force_link, backend,
                 limits)  # fmt: skip
    if line is None:
        return sc
    s = traj.x[:, 0]
    surface = strip(line, surface_span(track, s))
    own = centreline(track, s, backend)
    lift = LAP_LIFT * _laps(track, s, float(s[0]))[:, None] * np.array([0.0, 0.0, 1.0])
    everything = np.concatenate([sc.bounds.T, surface.reshape(3, -1).T, own])
    bounds = np.stack([everything.min(axis=0), everything.max(axis=0)], axis=1)
    return replace(sc, surface=surface, path=own + lift, bounds=bounds)


def compose(
    track: Track,
    t: np.ndarray,
    s: np.ndarray,
    l: np.ndarray,  # noqa: E741 - the link length, as everywhere
    rate: np.ndarray,
    speed: np.ndarray,
    normal: np.ndarray,
    bike: np.ndarray,
    rider: np.ndarray,
    force: np.ndarray,
    power: np.ndarray,
    push: np.ndarray,
    backend: str = "native",
    limits: Sequence[dict] = (),
) -> Scene:
    """The scene of any run on a uniform time grid t: coordinate, link, its rate l' [m/s]
    (whose sign is the phase), speed, N, bike and rider positions, the ground's force on the
    bike (n, 3), the link power and the push along the link at each point; ``limits``: where
    they bind (:func:`pumptrack.rideable.marks`)."""
    surface = ribbon(track, surface_span(track, s), backend)
    points = np.concatenate([surface.reshape(3, -1).T, bike, rider])
    horizontal, height = geometry_size(points)
    exaggeration = float(np.round(max(1.0, MIN_HEIGHT_FRACTION * horizontal / height), 1))
    # The longest arrow is ARROW_FRACTION of the scene as shown, heights exaggerated or not.
    magnitude = np.linalg.norm(force, axis=1)
    scale = ARROW_FRACTION * horizontal / exaggeration / max(float(magnitude.max()), 1e-9)
    along = np.gradient(bike, axis=0)
    arrow = _arrows(bike, force, scale, along)
    everything = np.concatenate([points, arrow.reshape(-1, 3)])
    bounds = np.stack([everything.min(axis=0), everything.max(axis=0)], axis=1)
    unit = track.spec.units.get(track.coordinate, "-").split(":")[0].strip()
    laps = _laps(track, s, float(s[0]))
    return Scene(
        track=track.name,
        coordinate=track.coordinate,
        unit=unit,
        t=t,
        s=s,
        l=l,
        speed=speed,
        normal=normal,
        power=power,
        push=push,
        bike=bike,
        line=bike + LAP_LIFT * laps[:, None] * np.array([0.0, 0.0, 1.0]),
        rider=rider,
        arrow=arrow,
        surface=surface,
        newton_per_metre=1.0 / scale,
        z_exaggeration=exaggeration,
        bounds=bounds,
        limits=tuple(limits),
        phase=guide.phases(rate),
        features=passes(track, s, backend),
    )


def at_times(sc: Scene, times: np.ndarray) -> dict[str, np.ndarray]:
    """The moving parts and readouts at arbitrary times (linear between grid points)."""

    names = ("s", "l", "speed", "normal", "bike", "rider", "arrow")
    return {"t": times, **{name: values_at(times, sc.t, getattr(sc, name)) for name in names}}

"""The pumping guide: what the rider does between the track's features, read off a run.

A coach reads pumping by its place on the track: compress up the face of a roller, extend down
its back, hold through the berm. This module ties a run (its states, the push along the link and
its power) to the track's measured features (:mod:`pumptrack.tracks.features`). The line is cut
at every crest, trough, berm entry, apex and exit the run passes (and at its start and end) into
stretches; for each stretch the guide gives what the rider does over it (the phases in order:
the link shortening is compress, lengthening is extend, each with its change of the link),
how hard (the largest push along the link, the link power of largest magnitude) and the speed
at either end. A stretch, not the feature itself, carries the phase: the rider turns from one
phase to the other at the features (the link is shortest on a crest), so the phase *at* a crest
says nothing. Closed tracks repeat their features lap after lap; each stretch says its lap.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, astuple, dataclass, fields
from pathlib import Path

import numpy as np

from pumptrack import layout, result_files
from pumptrack.arrays import FloatArray
from pumptrack.derived import Derived
from pumptrack.event_rollout import HybridRun
from pumptrack.hybrid_output import RunTable
from pumptrack.nlp import OcpResult
from pumptrack.tracks import Track
from pumptrack.tracks.arclength import ArcLength, arc_length
from pumptrack.tracks.features import Feature, measure

#: Below this link rate ``|l'|`` [m/s] the rider holds: 5 cm/s is under 1 cm of link over a
#: 0.2 s roller passage, less than a rider can place.
HOLD_RATE = 0.05
#: A phase that changes the link by less than this [m] is not worth a coach's words.
MIN_CHANGE_M = 0.01
#: Features closer than this along the line [m] are one place (a trough at a berm's apex).
SAME_PLACE_M = 0.3
PHASES = ("compress", "extend", "hold")
#: The places a run with flight adds (pumptrack.event_rollout's event kinds).
JUMP_KINDS = ("lift-off", "landing")
START, END = "start", "end"
_S, _L, _DL = (layout.STATE.index(name) for name in ("s", "l", "dl"))


@dataclass(frozen=True)
class Stretch:
    """What the rider does from one feature to the next (one row of guide.csv)."""

    lap: int  #: the lap the stretch starts on, from 1 (0 on an open track)
    start: str  #: the feature it starts at ("start" for the run's start), e.g. "crest 3"
    end: str  #: the feature it ends at ("end" for the run's end)
    kinds: str  #: "KIND -> KIND" of its ends, e.g. "crest -> trough"
    from_m: float  #: where it starts along the line from s = 0 over the laps [m]
    to_m: float  #: where it ends [m]
    t_from: float  #: when the run is there [s]
    t_to: float  #: [s]
    do: str  #: the phases in order with their link change, e.g. "extend +0.26 m"
    main: str  #: the phase that changes the link most (PHASES; hold if none does)
    l_from_m: float  #: the link at the start [m]
    l_to_m: float  #: and at the end [m]
    push_N: float  #: the largest push along the link over the stretch [N] (< 0: a pull)
    power_W: float  #: the link power of largest magnitude over it [W] (< 0: absorbed)
    speed_from_m_s: float  #: the bike's speed at the start [m/s]
    speed_to_m_s: float  #: and at the end [m/s]


#: guide.csv's unit of each Stretch field, in order.
UNITS = {"lap": "1", "start": "-", "end": "-", "kinds": "-", "from_m": "m", "to_m": "m",
         "t_from": "s", "t_to": "s", "do": "-", "main": "-", "l_from_m": "m", "l_to_m": "m",
         "push_N": "N", "power_W": "W", "speed_from_m_s": "m/s", "speed_to_m_s": "m/s"}  # fmt: skip


@dataclass(frozen=True)
class Guide:
    """The run along the line (for the figure) and its stretches."""

    m: FloatArray  #: the run's distance along the line at its grid points [m]
    phase: tuple[str, ...]  #: the phase at each grid point
    stretches: tuple[Stretch, ...]
    lap_m: float  #: one lap [m] (closed tracks), else NaN
    features: tuple[Feature, ...]  #: the track's features over one lap or the length
    jumps: tuple[Feature, ...] = ()  #: the run's lift-offs and landings (m over the laps)

    def as_dict(self) -> dict:
        """summary.json's ``guide``: the stretches, and per pair of feature kinds how often
        each phase is the main one."""
        return {
            "hold_rate_m_s": HOLD_RATE,
            "lap_m": None if np.isnan(self.lap_m) else self.lap_m,
            "habits": habits(self.stretches),
            "columns": UNITS,
            "stretches": [asdict(r) for r in self.stretches],
        }

    def write_csv(self, path: Path) -> None:
        """guide.csv: one row per stretch, the columns of :class:`Stretch`."""
        table = [astuple(r) for r in self.stretches]
        result_files.write_trajectory(path, [
            result_files.Column(f.name, UNITS[f.name],
                                np.array([str(row[k]) if f.type == "int" else row[k]
                                          for row in table]))
            for k, f in enumerate(fields(Stretch))
        ])  # fmt: skip


def phases(rate: FloatArray) -> tuple[str, ...]:
    """The phase at each link rate l' [m/s]: compress (shortening), extend or hold."""
    return tuple(
        "compress" if v < -HOLD_RATE else "extend" if v > HOLD_RATE else "hold" for v in rate
    )


def habits(stretches: tuple[Stretch, ...]) -> dict[str, dict[str, int]]:
    """How often each phase is the main one between each pair of feature kinds, run's ends
    left out."""
    counts: dict[str, Counter[str]] = {}
    for r in stretches:
        if not {START, END} & set(r.kinds.split(" -> ")):
            counts.setdefault(r.kinds, Counter())[r.main] += 1
    return {kinds: dict(sorted(c.items())) for kinds, c in counts.items()}


def passes(
    features: Sequence[Feature], arc: ArcLength, lo: float, hi: float
) -> list[tuple[Feature, int]]:
    """Each feature a run passes between lo and hi [m from s = 0] with the laps k it is on
    from s = 0 (its place: ``f.s + k lap`` in s, ``f.m + k lap_m`` in metres; k = 0 on an
    open track), in order along the line."""
    out = []
    for f in features:
        if arc.closed:
            first = int(np.ceil((lo - f.m) / arc.lap_m))
            out += [(f, k) for k in range(first, int(np.floor((hi - f.m) / arc.lap_m)) + 1)]
        elif lo <= f.m <= hi:
            out.append((f, 0))
    return sorted(out, key=lambda p: p[0].m + p[1] * (arc.lap_m if arc.closed else 0.0))


@dataclass(frozen=True)
class _Mark:
    """A place the stretches end at: one or more features at one distance, or a run's end."""

    label: str
    kind: str
    m: float


def _marks(passes: list[tuple[Feature, float]], lo: float, hi: float) -> list[_Mark]:
    """The run's start, the features it passes (those within SAME_PLACE_M of the one before
    joined to it, a jump's kind and place winning over the start's, a berm's kind over a
    roller's), and its end."""
    marks = [_Mark(START, START, lo)]
    for f, at in passes:
        last = marks[-1]
        if at - last.m >= SAME_PLACE_M:
            marks.append(_Mark(f.label, f.kind, at))
        else:
            kind = f.kind if last.kind in ("crest", "trough") else last.kind
            jump = f.kind in JUMP_KINDS  # a jump's place is the event's, exact
            marks[-1] = _Mark(f"{last.label} & {f.label}", f.kind if jump else kind,
                              at if jump else last.m)  # fmt: skip
    if hi - marks[-1].m < SAME_PLACE_M and len(marks) > 1:
        marks.pop()
    return [*marks, _Mark(END, END, hi)]


def _runs(m: FloatArray, l: FloatArray, phase: tuple[str, ...], a: int, b: int):
    """The phases over the grid points a..b in order, as (phase, link change): holds left out,
    changes under MIN_CHANGE_M left out, and the same phase either side of what was left out
    joined."""
    runs: list[tuple[str, float]] = []
    k = a
    while k < b:
        j = k
        while j + 1 < b and phase[j + 1] == phase[k]:
            j += 1
        if phase[k] != "hold":
            _join(runs, phase[k], float(l[min(j + 1, b)] - l[k]))
        k = j + 1
    out: list[tuple[str, float]] = []
    for p, c in runs:  # the small ones dropped, the ones they parted joined
        if abs(c) >= MIN_CHANGE_M:
            _join(out, p, c)
    return out


def _join(runs: list[tuple[str, float]], phase: str, change: float) -> None:
    """Append (phase, change) to the runs, added to the last one if it is the same phase."""
    if runs and runs[-1][0] == phase:
        runs[-1] = (phase, runs[-1][1] + change)
    else:
        runs.append((phase, change))


class _Along:
    """Values of the run interpolated at a distance along the line (the run moves forward)."""

    def __init__(self, m: FloatArray, t: FloatArray) -> None:
        self.reached = np.maximum.accumulate(m)
        self.t = t

    def at(self, values: FloatArray, where: float) -> float:
        """The value at the first time the run reaches ``where`` [m]."""
        k = min(max(int(np.searchsorted(self.reached, where)), 1), len(self.reached) - 1)
        gap = self.reached[k] - self.reached[k - 1]
        w = (where - self.reached[k - 1]) / gap if gap > 0 else 1.0
        return float(values[k - 1] + w * (values[k] - values[k - 1]))

    def index(self, where: float) -> int:
        """The grid point nearest to where the run reaches ``where`` [m]."""
        return int(round(self.at(np.arange(len(self.reached), dtype=float), where)))


def guide(
    track: Track, t: FloatArray, x: FloatArray, push: FloatArray, power: FloatArray,
    speed: FloatArray, events: Sequence[tuple[str, float]] = (),
) -> Guide:  # fmt: skip
    """The guide of a run: states x at times t, the push F_link [N], the link power [W] and
    the bike's speed [m/s] at the same grid points; ``events`` the run's lift-offs and
    landings as (kind, s), places of its own beside the track's."""
    arc = arc_length(track, reach=x[:, _S])
    m = arc.metres(x[:, _S])
    phase = phases(x[:, _DL])
    features = tuple(measure(track).features())
    along = _Along(m, t)
    lo, hi = float(m[0]), float(along.reached[-1])
    count: Counter[str] = Counter()
    jumps = []
    for kind, s in events:
        count[kind] += 1
        jumps.append(Feature(kind, s, float(arc.metres(s)), f"{kind} {count[kind]}"))
    lap_m = arc.lap_m if arc.closed else 0.0
    places = [(f, f.m + k * lap_m) for f, k in passes(features, arc, lo, hi)]
    places = [(f, at) for f, at in places + [(f, f.m) for f in jumps] if lo < at < hi]
    marks = _marks(sorted(places, key=lambda p: p[1]), lo, hi)
    stretches = []
    for start, end in zip(marks, marks[1:], strict=False):
        m0, m1 = start.m, end.m
        a, b = along.index(m0), along.index(m1)
        runs = _runs(m, x[:, _L], phase, a, b)
        span = power[a : b + 1]
        stretches.append(
            Stretch(
                lap=int(np.floor((m0 - m[0]) / arc.lap_m)) + 1 if arc.closed else 0,
                start=start.label,
                end=end.label,
                kinds=f"{start.kind} -> {end.kind}",
                from_m=m0,
                to_m=m1,
                t_from=along.at(t, m0),
                t_to=along.at(t, m1),
                do=", then ".join(f"{p} {c:+.2f} m" for p, c in runs) or "hold",
                main=max(runs, key=lambda r: abs(r[1]))[0] if runs else "hold",
                l_from_m=along.at(x[:, _L], m0),
                l_to_m=along.at(x[:, _L], m1),
                push_N=float(np.max(push[a : b + 1])),
                power_W=float(span[np.argmax(np.abs(span))]),
                speed_from_m_s=along.at(speed, m0),
                speed_to_m_s=along.at(speed, m1),
            )  # fmt: skip
        )
    return Guide(m, phase, tuple(stretches), arc.lap_m, features, tuple(jumps))


def of_run(result: OcpResult, optimum: Derived) -> Guide:
    """The guide of a solve's optimum, from its derived quantities."""
    c = optimum.contact
    return guide(result.settings.track, result.t, result.x, c.force_link, c.power_link,
                 optimum.kin.speed)  # fmt: skip


def of_hybrid(track: Track, run: HybridRun, tab: RunTable) -> Guide:
    """The guide of a run with flight (its lift-offs and landings among the places)."""
    x = run.x[:, list(layout.GROUND_IN_FLIGHT)]
    return guide(track, run.t, x, tab.force_link, tab.power_link, tab.speed,
                 [(e.kind, e.s) for e in run.events])  # fmt: skip

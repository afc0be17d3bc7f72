"""The event-driven roll-out: ground phases, flights, lift-offs and landings, u(t) given.

Between events the phase's dynamics are integrated with RK4 at step h (never across a switch of
u). After every step the event functions are evaluated on the native kernels: on the ground the
normal force N (lift-off where it would become negative), in flight the gap (landing where the
bike reaches the surface), and s against a target or the end of an open track. When one has
changed sign over a step, its time is found by Brent's method on the partial step
tau -> g(RK4 step of length tau from the step's start) to :data:`EVENT_TOLERANCE`; the earliest
event wins. So an event is located on the integrator's own trajectory to 1e-12 s, and its error
against the exact one is the integrator's (O(h^4); measured in the tests and the README).

At a landing the impact law (:mod:`derive.impact`) maps the flight state to the state after it:
with e = 0 the ground phase, with e > 0 a rebound; a rebound slower than :data:`REST_SPEED` is
taken as plastic (no Zeno cascade of ever shorter hops). If the ground would have to pull at
once (N < 0 just after landing), the bike lifts off again at the same instant. Where N only
touches 0 (grazing contact: the bike that has just lifted off would pass below the surface
within the step), the ground keeps the bike for the step: the lift-off is taken back.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from pumptrack import layout
from pumptrack.hybrid_model import HybridModel, embed, ground_part
from pumptrack.input_schedule import InputSchedule

GROUND, FLIGHT = "ground", "flight"
LIFT_OFF, LANDING = "lift-off", "landing"
#: Root-finding tolerance on an event's time [s].
EVENT_TOLERANCE = 1e-12
#: A rebound slower than this along the normal [m/s] is taken as plastic (e = 0).
REST_SPEED = 1e-6
#: Default RK4 step [s] of the hybrid roll-out.
H_DEFAULT = 1e-3
#: With a target and no end time: the longest a roll-out may take [s].
T_MAX = 60.0
#: A roll-out stops after this many events (a Zeno cascade or a chattering contact).
MAX_EVENTS = 10_000
#: Wall-clock seconds between progress lines of a long roll-out.
PROGRESS_EVERY = 2.0


class StartError(ValueError):
    """The initial state is not a state of the model (e.g. below the surface)."""


@dataclass(frozen=True)
class HybridSettings:
    """How to roll out: step, restitution, whether the bike may fly, when to stop."""

    h: float = H_DEFAULT  #: RK4 step [s]
    e: float = 0.0  #: coefficient of restitution at landing, 0 <= e <= 1
    jumps: bool = True  #: False: ground only (the paper's model), N < 0 merely recorded
    t_end: float | None = None  #: stop at this time [s]
    target: float | None = None  #: stop when s reaches this (the track's coordinate)
    t_max: float = T_MAX  #: with a target and no t_end: give up after this time [s]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.h) and self.h > 0):
            raise ValueError(f"step h must be positive and finite, got {self.h!r} s")
        if not (math.isfinite(self.e) and 0.0 <= self.e <= 1.0):
            raise ValueError(f"restitution e must lie in [0, 1], got {self.e!r}")
        if self.t_end is not None and not (math.isfinite(self.t_end) and self.t_end > 0):
            raise ValueError(f"t_end must be positive and finite, got {self.t_end!r} s")
        if self.target is not None and not math.isfinite(self.target):
            raise ValueError(f"target must be finite, got {self.target!r}")
        if not (math.isfinite(self.t_max) and self.t_max > 0):
            raise ValueError(f"t_max must be positive and finite, got {self.t_max!r} s")

    @property
    def stop_time(self) -> float:
        """The last time the roll-out may reach [s]."""
        return self.t_end if self.t_end is not None else self.t_max


@dataclass(frozen=True)
class Event:
    """A lift-off or a landing."""

    kind: str  #: "lift-off" or "landing"
    t: float  #: [s]
    s: float  #: where (track coordinate)
    energy_change: float  #: change of K + U [J]: 0 at lift-off, the impact's at landing
    impulse: float | None = None  #: the ground's normal impulse at landing [N s]
    normal_speed: float | None = None  #: the bike's normal velocity before landing [m/s]
    rebound: bool = False  #: the landing ends in flight again (e > 0)

    def as_dict(self) -> dict:
        """summary.json's entry."""
        out = {"kind": self.kind, "t": self.t, "s": self.s, "energy_change_J": self.energy_change}
        if self.kind == LANDING:
            out.update(normal_impulse_Ns=self.impulse, normal_speed_mps=self.normal_speed,
                       rebound=self.rebound)  # fmt: skip
        return out


@dataclass(frozen=True)
class Phase:
    """A stretch on the ground or in the air."""

    mode: str
    t0: float
    t1: float
    s0: float
    s1: float

    def as_dict(self) -> dict:
        """summary.json's entry."""
        return {"mode": self.mode, "t0": self.t0, "t1": self.t1, "s0": self.s0, "s1": self.s1}


@dataclass
class HybridRun:
    """A roll-out: rows (an event gives two rows at its time: before and after), phases, events."""

    t: np.ndarray  #: (n,) [s]
    x: np.ndarray  #: (n, 6) flight-layout states (gap = gap' = 0 on the ground)
    u: np.ndarray  #: (n,) input held from each row on [m/s^2]
    mode: np.ndarray  #: (n,) "ground" or "flight"
    phases: list[Phase]
    events: list[Event]
    time_to_target: float | None
    end: str  #: why it stopped: "t_end", "target", "end of track", "t_max", "too many events"
    pulls: list[tuple[float, float]] = field(default_factory=list)  #: ground only: N < 0 spans


@dataclass
class _Rows:
    t: list[float] = field(default_factory=list)
    x: list[np.ndarray] = field(default_factory=list)
    u: list[float] = field(default_factory=list)
    mode: list[str] = field(default_factory=list)
    segment: list[int] = field(default_factory=list)  #: phase number: one more after each event

    def add(self, t: float, xf: np.ndarray, u: float, mode: str, new_phase: bool = False) -> None:
        self.t.append(t)
        self.x.append(np.array(xf, dtype=float))
        self.u.append(u)
        self.mode.append(mode)
        self.segment.append((self.segment[-1] if self.segment else 0) + int(new_phase))

    def drop_last(self) -> None:
        """Forget the last row."""
        for column in (self.t, self.x, self.u, self.mode, self.segment):
            column.pop()


def start_state(x0) -> tuple[np.ndarray, str]:
    """The flight-layout state and phase of x0: (s, s', l, l') on the ground, or
    (s, s', gap, gap', l, l') (in flight when gap > 0 or gap' > 0)."""
    x0 = np.asarray(x0, dtype=float)
    if x0.shape not in ((layout.N_STATE,), (layout.N_FLIGHT,)):
        raise StartError(
            "x0 must be 4 numbers (s, s', l, l': on the ground) or 6 "
            f"(s, s', gap, gap', l, l'), got {x0.size}"
        )
    if not np.all(np.isfinite(x0)):
        raise StartError("x0 must be finite")
    if x0.shape == (layout.N_STATE,):
        return embed(x0), GROUND
    gap, dgap = x0[layout.FLIGHT_GAP], x0[layout.FLIGHT_DGAP]
    if gap < 0:
        raise StartError(f"the start is below the surface: gap = {gap} m < 0")
    return x0.copy(), (GROUND if gap == 0 and dgap == 0 else FLIGHT)


def _root(phi: Callable[[float], float], dt: float) -> float:
    """The first tau in (0, dt] with phi(tau) <= 0 < phi(a) for some a in (0, tau), on the event
    side. phi(0) may be 0 (a rebound that starts on the surface): then a is searched towards 0."""
    if phi(dt) == 0.0:
        return dt
    a = 0.0
    if phi(0.0) <= 0.0:
        a = dt / 2
        while phi(a) <= 0.0 and a > EVENT_TOLERANCE:
            a /= 2
    tau = brentq(phi, a, dt, xtol=EVENT_TOLERANCE, rtol=4 * np.finfo(float).eps)
    while phi(tau) > 0.0 and tau < dt:  # step onto the side where the event has happened
        tau = min(tau + EVENT_TOLERANCE, dt)
    return tau


class _Rollout:
    """One roll-out's state machine (see the module docstring)."""

    def __init__(self, model: HybridModel, schedule: InputSchedule, settings: HybridSettings,
                 say: Callable[[str], None]) -> None:  # fmt: skip
        self.model, self.schedule, self.settings, self.say = model, schedule, settings, say
        track = model.track
        self.s_end = None if track.closed else track.extent
        self.rows = _Rows()
        self.events: list[Event] = []
        self.pulls: list[tuple[float, float]] = []
        self.pull_start: float | None = None
        self.time_to_target: float | None = None
        self.held_at: float | None = None  #: when the ground last kept a touching bike

    def step(self, mode: str, xf: np.ndarray, u: float, dt: float) -> np.ndarray:
        if mode == FLIGHT:
            return self.model.flight_step(xf, u, dt)
        return embed(self.model.ground_step(ground_part(xf), u, dt))

    def conditions(self, mode: str, u: float) -> dict[str, Callable[[np.ndarray], float]]:
        """Event functions g(x_f): an event when g falls from > 0 to <= 0."""
        g: dict[str, Callable[[np.ndarray], float]] = {}
        if self.settings.target is not None:
            g["target"] = lambda x: self.settings.target - x[0]
        if self.s_end is not None:
            g["end of track"] = lambda x: self.s_end - x[0]
        if mode == FLIGHT:
            g[LANDING] = lambda x: x[layout.FLIGHT_GAP]
        elif self.settings.jumps:
            g[LIFT_OFF] = lambda x: self.model.normal_force(ground_part(x), u)
        else:
            sign = -1.0 if self.pull_start is not None else 1.0
            g["pull"] = lambda x: sign * self.model.normal_force(ground_part(x), u)
        return g

    def run(self, xf: np.ndarray, mode: str) -> HybridRun:
        t, stop = 0.0, self.settings.stop_time
        self.rows.add(t, xf, self.schedule.at(t), mode)
        end = "t_end" if self.settings.t_end is not None else "t_max"
        shown = time.perf_counter()
        while t < stop and len(self.events) < MAX_EVENTS:
            if time.perf_counter() - shown > PROGRESS_EVERY:
                shown = time.perf_counter()
                self.say(f"  ... t = {t:.3f} s of at most {stop:g} s, {mode}, s = {xf[0]:.4f}")
            u = self.schedule.at(t)
            mode, xf = self.at_once(mode, t, xf, u)
            dt, t_next = self.step_length(t)
            g = self.conditions(mode, u)
            nxt = self.step(mode, xf, u, dt)
            rising = mode == FLIGHT and xf[layout.FLIGHT_DGAP] > 0.0  # a rebound leaves gap = 0
            hit = {
                k: f
                for k, f in g.items()
                if f(nxt) <= 0.0 and (f(xf) > 0.0 or (k == LANDING and rising))
            }
            if mode == FLIGHT and LANDING not in hit and nxt[layout.FLIGHT_GAP] < 0.0:
                if xf[layout.FLIGHT_GAP] == 0.0 and xf[layout.FLIGHT_DGAP] == 0.0:
                    mode, xf = self.touch(t, xf, u)
                    continue
                raise RuntimeError(f"the bike passed below the surface at t = {t} s unnoticed")
            if not hit:
                t, xf = t_next, nxt
                self.rows.add(t, xf, self.schedule.at(t), mode)
                continue
            taus = {k: self.event_time(f, mode, xf, u, dt) for k, f in hit.items()}
            kind = min(taus, key=lambda k: taus[k])
            t, xf = t + taus[kind], self.step(mode, xf, u, taus[kind])
            self.rows.add(t, xf, u, mode)
            if kind in ("target", "end of track"):
                if kind == "target":
                    self.time_to_target = t
                end = kind
                break
            mode, xf = self.handle(kind, t, xf, u)
        if len(self.events) >= MAX_EVENTS:
            end = "too many events"
        if self.pull_start is not None:
            self.pulls.append((self.pull_start, t))
        return self.finish(end)

    def step_length(self, t: float) -> tuple[float, float]:
        """(dt, t + dt): h, or the rest up to the next switch of u or the stop time when that is
        less than h away (or barely more: no step of a rounding error's length follows)."""
        boundary = min(self.schedule.next_switch(t), self.settings.stop_time)
        if boundary - t < self.settings.h * (1 + 1e-9):
            return boundary - t, boundary
        return self.settings.h, t + self.settings.h

    def event_time(self, g: Callable[[np.ndarray], float], mode: str, xf: np.ndarray, u: float,
                   dt: float) -> float:  # fmt: skip
        """When g falls to 0 within the step of length dt from xf (root finding on the step)."""
        return _root(lambda tau: g(self.step(mode, xf, u, tau)), dt)

    def at_once(self, mode: str, t: float, xf: np.ndarray, u: float) -> tuple[str, np.ndarray]:
        """Events due at the start of a step: at t = 0, or when u has just switched."""
        if mode == FLIGHT:
            if xf[layout.FLIGHT_GAP] <= 0.0 and xf[layout.FLIGHT_DGAP] < 0.0:
                return self.handle(LANDING, t, xf, u)
            return mode, xf
        pulling = self.model.normal_force(ground_part(xf), u) < 0.0
        if pulling and self.settings.jumps and self.held_at != t:
            return self.handle(LIFT_OFF, t, xf, u)
        if not self.settings.jumps and pulling != (self.pull_start is not None):
            return self.handle("pull", t, xf, u)
        return mode, xf

    def touch(self, t: float, xf: np.ndarray, u: float) -> tuple[str, np.ndarray]:
        """A bike that has just lifted off (gap = gap' = 0) would pass below the surface within
        the step: N only touched 0 (or dipped below it by rounding) and the ground keeps the
        bike. The lift-off at t is taken back (its event and its flight row) and the bike
        stays on the ground at least for the next step."""
        if self.events and self.events[-1].kind == LIFT_OFF and self.events[-1].t == t:
            self.events.pop()
            self.rows.drop_last()
        self.held_at = t
        return GROUND, xf

    def lift_off(self, t: float, xf: np.ndarray, u: float) -> str:
        self.events.append(Event(LIFT_OFF, t, float(xf[0]), 0.0))
        self.say(f"  lift-off at t = {t:.9f} s, {self.model.track.coordinate} = {xf[0]:.6f}")
        return FLIGHT

    def handle(self, kind: str, t: float, xf: np.ndarray, u: float) -> tuple[str, np.ndarray]:
        """The event at t: the phase and state after it (a row is added for a changed state)."""
        if kind == "pull":
            if self.pull_start is None:
                self.pull_start = t
            else:
                self.pulls.append((self.pull_start, t))
                self.pull_start = None
            return GROUND, xf
        if kind == LIFT_OFF:
            mode = self.lift_off(t, xf, u)
            self.rows.add(t, xf, u, mode, new_phase=True)
            return mode, xf
        xf = xf.copy()
        xf[layout.FLIGHT_GAP] = 0.0
        hit = self.model.impact(xf, u, self.settings.e)
        if 0.0 < self.settings.e and hit.after[layout.FLIGHT_DGAP] < REST_SPEED:
            hit = self.model.impact(xf, u, 0.0)
        rebound = bool(hit.after[layout.FLIGHT_DGAP] >= REST_SPEED)
        self.events.append(Event(LANDING, t, float(xf[0]), hit.kinetic_change, hit.impulse,
                                 hit.normal_speed, rebound))  # fmt: skip
        self.say(
            f"  landing  at t = {t:.9f} s, {self.model.track.coordinate} = {xf[0]:.6f}, "
            f"energy change {hit.kinetic_change:.3f} J"
        )
        after = hit.after
        if rebound:
            self.rows.add(t, after, u, FLIGHT, new_phase=True)
            return FLIGHT, after
        after[layout.FLIGHT_DGAP] = 0.0
        self.rows.add(t, after, u, GROUND, new_phase=True)
        if self.model.normal_force(ground_part(after), u) < 0:
            mode = self.lift_off(t, after, u)
            self.rows.add(t, after, u, mode, new_phase=True)
            return mode, after
        return GROUND, after

    def finish(self, end: str) -> HybridRun:
        rows = self.rows
        t, mode = np.array(rows.t), np.array(rows.mode)
        x = np.array(rows.x)
        segment = np.array(rows.segment)
        phases = []
        for k in range(int(segment[-1]) + 1):
            rows_k = np.nonzero(segment == k)[0]
            first, last = int(rows_k[0]), int(rows_k[-1])
            phases.append(Phase(str(mode[first]), float(t[first]), float(t[last]),
                                float(x[first, 0]), float(x[last, 0])))  # fmt: skip
        return HybridRun(t, x, np.array(rows.u), mode, phases, self.events, self.time_to_target,
                         end, self.pulls)  # fmt: skip


def simulate(
    model: HybridModel,
    x0,
    schedule: InputSchedule | None = None,
    settings: HybridSettings | None = None,
    say: Callable[[str], None] | None = None,
) -> HybridRun:
    """Roll out from x0 (see :func:`start_state`) with u(t) from ``schedule`` (default 0)."""
    xf, mode = start_state(x0)
    settings = settings or HybridSettings()
    if mode == FLIGHT and not settings.jumps:
        raise StartError("a start in the air (gap > 0 or gap' > 0) needs jumps")
    rollout = _Rollout(model, schedule or InputSchedule.zero(), settings, say or (lambda _: None))
    return rollout.run(xf, mode)

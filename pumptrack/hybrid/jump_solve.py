"""Minimum time with jumps: the phase sequence updated until the optimum and its replay agree.

1. A passive event-driven run (u = 0) gives the first sequence and the initial guess (its
   states on each phase's grid): the ride with lift-offs (ground, flight, ground, ...), and the
   ride held on the ground (one ground phase: the optimum that never flies, N >= 0 throughout).
2. The multi-phase NLP over that sequence is solved (:mod:`pumptrack.hybrid.ocp`).
3. The optimal u is replayed through the event-driven simulator with its step no shorter than
   the optimum's, so that it takes exactly the optimum's RK4 steps (it never steps across a
   switch of u) and locates lift-off and landing by root finding on them.
4. When the replay's sequence differs (a flight the optimum shrank to nothing is not flown, an
   extra lift-off where N dips below 0), the replay's sequence and states are the next round's
   plan and guess; when it agrees, the sequence is consistent and the optimum stands.
5. The shortest consistent optimum over the starting runs is the answer: a flight is flown
   only where it beats staying on the ground.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pumptrack import layout
from pumptrack.hybrid.inputs import InputSchedule
from pumptrack.hybrid.model import HybridModel, embed, ground_part
from pumptrack.hybrid.ocp import JumpResult, PhasePlan, PhaseValues, build, solve
from pumptrack.hybrid.ocp_functions import PhaseFunctions, phase_functions
from pumptrack.hybrid.simulator import (
    FLIGHT,
    GROUND,
    LANDING,
    LIFT_OFF,
    Event,
    HybridRun,
    HybridSettings,
    Phase,
    simulate,
)
from pumptrack.ocp import OcpSettings

#: Most rounds of sequence updates.
MAX_ROUNDS = 5
#: A phase of a run shorter than this [s] does not count (a lift-off at the landing instant).
MIN_PHASE = 1e-9
#: A flight whose gap stays below this [m] (a micrometre) is grazing contact, not a flight: a
#: replay at a finer step than the optimum's sees N dip below 0 by rounding-sized amounts
#: where the optimum rides at N = 0 (measured: 1.1e-9 m at half the step).
MIN_GAP = 1e-6


@dataclass(frozen=True)
class Round:
    """One solve of the sequence loop."""

    modes: tuple[str, ...]
    intervals: tuple[int, ...]
    T: float
    status: str
    iterations: int
    solve_seconds: float
    build_seconds: float
    replay_modes: tuple[str, ...]
    replay_time: float | None

    def as_dict(self) -> dict:
        return {"modes": list(self.modes), "intervals": list(self.intervals), "T": self.T,
                "status": self.status, "iterations": self.iterations,
                "solve_seconds": self.solve_seconds, "build_seconds": self.build_seconds,
                "replay_modes": list(self.replay_modes),
                "replay_time_to_target": self.replay_time}  # fmt: skip


@dataclass
class JumpSolution:
    """The optimum, its replay, the passive run and the rounds that led there."""

    result: JumpResult
    run: HybridRun  #: the optimum as a hybrid run (rows, phases, events)
    replay: HybridRun  #: the optimal u through the event-driven simulator
    passive: HybridRun
    rounds: list[Round] = field(default_factory=list)
    consistent: bool = False  #: the replay flies the optimum's phase sequence
    start: str = "passive"  #: the run the sequence loop started from
    #: every starting sequence's outcome (this one among them)
    candidates: list[JumpSolution] = field(default_factory=list)


def _height(run: HybridRun, phase: Phase) -> float:
    """The highest gap of a flight phase [m]."""
    rows = (run.mode == FLIGHT) & (run.t >= phase.t0) & (run.t <= phase.t1)
    return float(np.max(run.x[rows, layout.FLIGHT_GAP], initial=0.0))


def phases_of(run: HybridRun) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """A run's phase modes with their start and end times: instants dropped, flights that never
    rise above MIN_GAP counted as ground (N touched 0 where the ground held the bike on its
    own), neighbours of the same mode merged."""
    modes: list[str] = []
    t0: list[float] = []
    t1: list[float] = []
    for p in run.phases:
        if p.t1 - p.t0 <= MIN_PHASE:
            continue
        if p.mode == FLIGHT and _height(run, p) <= MIN_GAP:
            p = Phase(GROUND, p.t0, p.t1, p.s0, p.s1)  # grazing: the bike never left
        if modes and modes[-1] == p.mode:
            t1[-1] = p.t1
            continue
        modes.append(p.mode)
        t0.append(p.t0)
        t1.append(p.t1)
    return tuple(modes), np.array(t0), np.array(t1)


def guess_from_run(run: HybridRun, plan: PhasePlan) -> list[PhaseValues]:
    """The run's states and inputs on each phase's grid (the run's phases must be the plan's)."""
    modes, t0, t1 = phases_of(run)
    if modes != plan.modes:
        raise ValueError(f"the run's phases {modes} are not the plan's {plan.modes}")
    out = []
    for mode, a, b, n in zip(modes, t0, t1, plan.intervals, strict=True):
        rows = np.nonzero((run.mode == mode) & (run.t >= a) & (run.t <= b))[0]
        grid = np.linspace(a, b, n + 1)
        x = np.stack([np.interp(grid, run.t[rows], run.x[rows, i])
                      for i in range(run.x.shape[1])], axis=1)  # fmt: skip
        if mode == GROUND:
            x = np.array([ground_part(row) for row in x])
        held = np.searchsorted(run.t[rows], grid[:-1] + 1e-12, side="right") - 1
        out.append(PhaseValues(mode, x, run.u[rows][np.maximum(held, 0)], float(b - a)))
    return out


def schedule_of(result: JumpResult) -> InputSchedule:
    """The optimum's u(t): piecewise constant on every phase's grid."""
    times, values = [], []
    for ph, start in zip(result.phases, result.starts(), strict=True):
        n = ph.u.shape[0]
        times.append(start + ph.T * np.arange(n) / n)
        values.append(ph.u)
    return InputSchedule(np.concatenate(times), np.concatenate(values), "the optimum")


def replay(model: HybridModel, result: JumpResult, settings: OcpSettings,
           h: float | None = None) -> HybridRun:  # fmt: skip
    """The optimal u through the event-driven simulator, to the target (step h; default: the
    longest of the optimum's steps, so the simulator takes exactly its steps)."""
    step = h or max(ph.T / ph.u.shape[0] for ph in result.phases)
    hs = HybridSettings(h=step, e=0.0, jumps=True, target=settings.target,
                        t_max=2 * result.T + 1.0)  # fmt: skip
    return simulate(model, settings.initial_state, schedule_of(result), hs)


def as_run(model: HybridModel, result: JumpResult) -> HybridRun:
    """The optimum as a hybrid run: each phase's nodes (an event's two rows at its time), the
    phases and the events with the energy each landing changed."""
    t, x, u, mode, phases, events = [], [], [], [], [], []
    for k, (ph, start) in enumerate(zip(result.phases, result.starts(), strict=True)):
        n = ph.u.shape[0]
        grid = start + ph.T * np.arange(n + 1) / n
        xf = np.array([embed(row) for row in ph.x]) if ph.mode == GROUND else ph.x
        t.append(grid)
        x.append(xf)
        u.append(np.append(ph.u, ph.u[-1]))
        mode += [ph.mode] * (n + 1)
        phases.append(Phase(ph.mode, float(grid[0]), float(grid[-1]), float(xf[0, 0]),
                            float(xf[-1, 0])))  # fmt: skip
        if k == len(result.phases) - 1:
            break
        if ph.mode == GROUND:
            events.append(Event(LIFT_OFF, float(grid[-1]), float(xf[-1, 0]), 0.0))
        else:
            hit = model.impact(xf[-1], float(ph.u[-1]), 0.0)
            events.append(Event(LANDING, float(grid[-1]), float(xf[-1, 0]), hit.kinetic_change,
                                hit.impulse, hit.normal_speed))  # fmt: skip
    return HybridRun(np.concatenate(t), np.concatenate(x), np.concatenate(u), np.array(mode),
                     phases, events, result.T, "target")  # fmt: skip


def _iterate(settings: OcpSettings, model: HybridModel, fns: PhaseFunctions, source: HybridRun,
             say: Callable[[str], None], progress: Callable[[str], None] | None,
             max_rounds: int) -> tuple[JumpResult, HybridRun, list[Round], bool]:  # fmt: skip
    """The sequence loop from one starting run: (last result, its replay, rounds, consistent)."""
    rounds: list[Round] = []
    for k in range(max_rounds):
        modes, t0, t1 = phases_of(source)
        plan = PhasePlan.spread(modes, t1 - t0, settings.N)
        say(f"pumptrack:   round {k + 1}: {' -> '.join(modes)}, intervals {plan.intervals}")
        nlp = build(settings, plan, fns, progress)
        result = solve(nlp, guess_from_run(source, plan))
        again = replay(model, result, settings)
        replay_modes = phases_of(again)[0]
        rounds.append(Round(modes, plan.intervals, result.T, result.status, result.iterations,
                            result.solve_seconds, nlp.build_seconds, replay_modes,
                            again.time_to_target))  # fmt: skip
        say(f"pumptrack:   {result.status} in {result.iterations} iterations, "
            f"{result.solve_seconds:.2f} s: T = {result.T:.6f} s; replay: "
            f"{' -> '.join(replay_modes)}")  # fmt: skip
        if not result.success:
            break
        if replay_modes == modes:
            return result, again, rounds, True
        source = again
    return result, again, rounds, False


def starts(model: HybridModel, settings: OcpSettings) -> dict[str, HybridRun]:
    """The runs the sequence loop starts from: the passive ride (lift-offs where N falls
    through 0) and the passive ride held on the ground (no flight: the ground-only sequence)."""
    out = {}
    for name, jumps in (("passive", True), ("ground only", False)):
        hs = HybridSettings(e=0.0, jumps=jumps, target=settings.target)
        run = simulate(model, settings.initial_state, settings=hs)
        if run.time_to_target is None:
            raise ValueError(
                f"the passive ride ({name}) does not reach the target "
                f"{settings.track.coordinate} = {settings.target:g} ({run.end}): no phase "
                "sequence to start from"
            )
        out[name] = run
    return out


def solve_with_jumps(
    settings: OcpSettings,
    backend: str = "native",
    say: Callable[[str], None] | None = None,
    progress: Callable[[str], None] | None = None,
    max_rounds: int = MAX_ROUNDS,
) -> JumpSolution:
    """Minimum time to settings.target with flight phases allowed (module docstring): the
    best consistent optimum over the starting sequences."""
    say = say or (lambda _: None)
    model = HybridModel(settings.track, settings.params, backend)
    fns = phase_functions(settings.params, settings.track, model.backend)
    runs = starts(model, settings)
    best: JumpSolution | None = None
    candidates = []
    for name, source in runs.items():
        say(f"pumptrack: sequence from the {name} ride")
        result, again, rounds, consistent = _iterate(settings, model, fns, source, say,
                                                     progress, max_rounds)  # fmt: skip
        found = JumpSolution(result, as_run(model, result), again, runs["passive"], rounds,
                             consistent, name)  # fmt: skip
        candidates.append(found)
        usable = result.success and consistent
        if usable and (best is None or result.T < best.result.T):
            best = found
    chosen = best or candidates[0]
    chosen.candidates = candidates
    return chosen

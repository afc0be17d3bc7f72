"""Minimum time with jumps: the phase sequence updated until the optimum and its replay agree.

1. A start gives the first sequence and the initial guess (:mod:`pumptrack.jump_starts`):
   the passive ride with its lift-offs (ground, flight, ground, ...), the ground-only optimum
   (one ground phase: the optimum that never flies) and that optimum with its N = 0 arcs as
   flights at gap = 0. The passive start's loop runs beside the others, on the other core
   when one is idle (:class:`pumptrack.parallel.Beside`); its lines follow theirs.
2. The multi-phase NLP over that sequence is solved (:mod:`pumptrack.multiphase`).
3. The optimal u is replayed through the event-driven simulator with its step no shorter than
   the optimum's, so that it takes exactly the optimum's RK4 steps (it never steps across a
   switch of u) and locates lift-off and landing by root finding on them.
4. When the replay's sequence differs (a flight the optimum shrank to nothing is not flown, an
   extra lift-off where N dips below 0), the replay's sequence and states are the next round's
   plan and guess (the intervals spread over its phases' durations); the same when the
   sequence agrees but the phases' durations moved so far that their intervals no longer match
   them; otherwise the sequence is consistent and the optimum stands.
5. The shortest consistent optimum over the starts is the answer: a flight is flown only where
   it beats staying on the ground.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pumptrack import parallel, path_constraints, stop
from pumptrack.dynamics import Backend
from pumptrack.event_rollout import (
    GROUND,
    LANDING,
    LIFT_OFF,
    Event,
    HybridRun,
    HybridSettings,
    Phase,
    simulate,
)
from pumptrack.hybrid_model import HybridModel, embed
from pumptrack.input_schedule import InputSchedule
from pumptrack.jump_starts import Start, from_run, held_down, phases_of, starts
from pumptrack.multiphase import JumpResult, PhasePlan, build, solve
from pumptrack.nlp import OcpResult
from pumptrack.phase_functions import PhaseFunctions, phase_functions
from pumptrack.problem import OcpSettings

#: Most rounds of sequence updates.
MAX_ROUNDS = 5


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
    start: str = "passive"  #: the start the sequence loop began from
    #: every starting sequence's outcome (this one among them)
    candidates: list[JumpSolution] = field(default_factory=list)
    #: pumptrack.ocp's ground-only optimum with N >= 0 the starts were taken from
    held: OcpResult | None = None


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


def _balanced(plan: PhasePlan, spread: PhasePlan) -> bool:
    """True when every phase has its share of the intervals (within 10 % or 2): a start whose
    phases' durations changed much (a flight that shrank) is solved again with the intervals
    spread over the new durations, so that sequences are compared on like grids."""
    return all(abs(a - b) <= max(2, 0.1 * b)
               for a, b in zip(plan.intervals, spread.intervals, strict=True))  # fmt: skip


#: A sequence loop's outcome: its last result, that result's replay, its rounds, consistent.
Loop = tuple[JumpResult, HybridRun, list[Round], bool]


def _iterate(settings: OcpSettings, model: HybridModel, fns: PhaseFunctions, start: Start,
             say: Callable[[str], None], progress: Callable[[str], None] | None,
             max_rounds: int) -> Loop:  # fmt: skip
    """The sequence loop from one start: (last result, its replay, rounds, consistent)."""
    rounds: list[Round] = []
    plan, guess, options = start.plan, start.guess, start.options
    for k in range(max_rounds):
        say(f"pumptrack:   round {k + 1}: {' -> '.join(plan.modes)}, intervals {plan.intervals}")
        nlp = build(settings, plan, fns, progress, options)
        result = solve(nlp, guess)
        again = replay(model, result, settings)
        replay_modes = phases_of(again)[0]
        rounds.append(Round(plan.modes, plan.intervals, result.T, result.status,
                            result.iterations, result.solve_seconds, nlp.build_seconds,
                            replay_modes, again.time_to_target))  # fmt: skip
        say(f"pumptrack:   {result.status} in {result.iterations} iterations, "
            f"{result.solve_seconds:.2f} s: T = {result.T:.6f} s; replay: "
            f"{' -> '.join(replay_modes)}")  # fmt: skip
        if not result.success:
            break
        nxt = from_run(start.name, again, settings)
        if replay_modes == plan.modes and _balanced(plan, nxt.plan):
            return result, again, rounds, True
        plan, guess, options = nxt.plan, nxt.guess, None
    return result, again, rounds, False


def solve_with_jumps(
    settings: OcpSettings,
    backend: Backend = "native",
    say: Callable[[str], None] | None = None,
    progress: Callable[[str], None] | None = None,
    max_rounds: int = MAX_ROUNDS,
) -> JumpSolution:
    """Minimum time to settings.target with flight phases allowed (module docstring): the
    best consistent optimum over the starts (:mod:`pumptrack.jump_starts`)."""
    say = say or (lambda _: None)
    model = HybridModel(settings.track, settings.params, backend)
    quantities = path_constraints.flight_quantities(settings.limits)
    fns = phase_functions(settings.params, settings.track, model.backend, quantities)
    held = held_down(settings, model.backend)
    todo = starts(model, settings, held)
    passive = todo[0].run
    assert passive is not None

    def loop(start: Start, here: bool) -> tuple[list[str], Loop]:
        """The sequence loop from a start, printing as it goes (here) or keeping its lines."""
        lines: list[str] = []
        tell = say if here else lines.append
        tell(f"pumptrack: sequence from the {start.name} start")
        return lines, _iterate(settings, model, fns, start, tell, progress if here else None,
                               max_rounds)  # fmt: skip

    # the passive start beside the others, on the other core when one is idle
    side = parallel.Beside(lambda here: loop(todo[0], here))
    loops = {s.name: loop(s, True)[1] for s in todo[1:]}
    lines, loops[todo[0].name] = side.result(lambda: stop.REQUEST.now() is not None)
    for line in lines:
        say(line)
    best: JumpSolution | None = None
    candidates = []
    for start in todo:
        result, again, rounds, consistent = loops[start.name]
        found = JumpSolution(result, as_run(model, result), again, passive, rounds,
                             consistent, start.name)  # fmt: skip
        candidates.append(found)
        usable = result.success and consistent
        if usable and (best is None or result.T < best.result.T):
            best = found
    chosen = best or candidates[0]
    chosen.candidates, chosen.held = candidates, held
    return chosen

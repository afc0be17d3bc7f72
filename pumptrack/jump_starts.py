"""Where the sequence loop of a minimum-time problem with jumps starts: plan and guess.

- ``passive``: the passive event-driven ride (u = 0, lift-offs where N falls through 0): its
  phases (ground, flight, ground, ...) and its states;
- ``ground only``: one ground phase (the optimum then never flies: the N >= 0 problem in the
  multi-phase code), started from pumptrack.ocp's ground-only optimum with N >= 0 (solved once,
  :func:`held_down`) with :data:`NEAR_OPTIONS`, so that the multi-phase code only confirms it
  (or, when that optimum is not found, from the passive ride held on the ground);
- ``grazing``: the same ground-only optimum, its arcs where N = 0 (the ground only just holds
  the bike) made flight phases with gap = 0: a feasible point of the multi-phase NLP with the
  ground-only time, from which the solver looks for a flight that beats it. IPOPT starts it
  with :data:`NEAR_OPTIONS` so that it stays near that point (from the default ones it wanders
  off to the long flights of the passive sequence).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pumptrack import dynamics, layout, nlp, ocp
from pumptrack.event_rollout import (
    FLIGHT,
    GROUND,
    HybridRun,
    HybridSettings,
    Phase,
    simulate,
)
from pumptrack.hybrid_model import HybridModel, embed, ground_part
from pumptrack.multiphase import PhasePlan, PhaseValues
from pumptrack.nlp import OcpResult
from pumptrack.problem import OcpSettings

#: A phase of a run shorter than this [s] does not count (a lift-off at the landing instant).
MIN_PHASE = 1e-9
#: A flight whose gap stays below this [m] (a micrometre) is grazing contact, not a flight: a
#: replay at a finer step than the optimum's sees N dip below 0 by rounding-sized amounts
#: where the optimum rides at N = 0 (measured: 1.1e-9 m at half the step).
MIN_GAP = 1e-6
#: An arc of the ground-only optimum with N below this at its nodes [N] is grazing.
GRAZING_N = 1e-3
#: IPOPT options of a start at an optimum (grazing, ground only): stay near the point given, and
#: give up after 500 iterations (measured: 305 on the benchmark at N = 500; at N = 120 IPOPT
#: wanders off and declares the problem infeasible after 1348).
NEAR_OPTIONS = {"mu_init": 1e-6, "bound_push": 1e-9, "bound_frac": 1e-9,
                   "slack_bound_push": 1e-9, "slack_bound_frac": 1e-9,
                   "max_iter": 500}  # fmt: skip


@dataclass(frozen=True)
class Start:
    """The first round of a sequence loop: its plan, its guess, IPOPT options, the run whose
    phases the plan has (None when the plan is not a run's phases)."""

    name: str
    plan: PhasePlan
    guess: list[PhaseValues]
    options: dict | None = None
    run: HybridRun | None = None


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


def passive_run(model: HybridModel, settings: OcpSettings, jumps: bool) -> HybridRun:
    """The passive ride to the target, with lift-offs or held on the ground."""
    hs = HybridSettings(e=0.0, jumps=jumps, target=settings.target)
    run = simulate(model, settings.initial_state, settings=hs)
    if run.time_to_target is None:
        raise ValueError(
            f"the passive ride ({'with' if jumps else 'without'} jumps) does not reach the "
            f"target {settings.track.coordinate} = {settings.target:g} ({run.end}): no phase "
            "sequence to start from"
        )
    return run


def from_run(name: str, run: HybridRun, settings: OcpSettings) -> Start:
    """A start from a run's phases (intervals spread over them) and states."""
    modes, t0, t1 = phases_of(run)
    plan = PhasePlan.spread(modes, t1 - t0, settings.N)
    return Start(name, plan, guess_from_run(run, plan), None, run)


def held_down(settings: OcpSettings, backend: str) -> OcpResult:
    """pumptrack.ocp's ground-only optimum with N >= 0 (what ``--no-lift-off`` solves), with
    the multi-phase NLP's IPOPT options (nlp.JUMP_SEARCH says why)."""
    ground = settings.with_(solver="ipopt", min_normal_force=0.0)
    built = nlp.build_nlp(ground, backend, solver_options={"ipopt": nlp.JUMP_SEARCH})
    return ocp.solve(ground, backend, nlp=built)


def _phase(mode: str, held: OcpResult, a: int, b: int) -> PhaseValues:
    """Nodes a..b of the ground-only optimum as one phase's guess."""
    x = held.x[a : b + 1] if mode == GROUND else np.array([embed(r) for r in held.x[a : b + 1]])
    return PhaseValues(mode, x, held.u[a:b], float(held.t[b] - held.t[a]))


def ground_only(held: OcpResult) -> Start:
    """The ground-only start at the ground-only optimum (module docstring)."""
    n = held.u.size
    return Start("ground only", PhasePlan((GROUND,), (n,)), [_phase(GROUND, held, 0, n)],
                 NEAR_OPTIONS)  # fmt: skip


def grazing(held: OcpResult) -> Start | None:
    """The grazing start (module docstring); None when the ground-only optimum has no N = 0
    arc."""
    normal = dynamics.contact(held.x[:-1], held.u, held.settings.params, held.backend,
                              held.settings.track).normal  # fmt: skip
    low = np.append(normal < GRAZING_N, False)
    edges = np.flatnonzero(np.diff(low.astype(int)))  # arc k: nodes edges[2k] + 1 .. edges[2k+1]
    cuts = [0, *(int(e) + 1 for e in edges), held.u.size]
    if len(cuts) < 4 or low[0]:
        return None
    modes, intervals, guess = [], [], []
    for k, (a, b) in enumerate(zip(cuts[:-1], cuts[1:], strict=False)):
        if b <= a:
            continue
        mode = GROUND if k % 2 == 0 else FLIGHT
        modes.append(mode)
        intervals.append(b - a)
        guess.append(_phase(mode, held, a, b))
    return Start("grazing", PhasePlan(tuple(modes), tuple(intervals)), guess, NEAR_OPTIONS)


def starts(model: HybridModel, settings: OcpSettings, held: OcpResult) -> list[Start]:
    """Every start (module docstring) for the settings, from ``held`` (:func:`held_down`)."""
    out = [from_run("passive", passive_run(model, settings, True), settings)]
    if not held.success:
        return [*out, from_run("ground only", passive_run(model, settings, False), settings)]
    touching = grazing(held)
    return [*out, ground_only(held), *([touching] if touching is not None else [])]

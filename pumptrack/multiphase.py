"""Minimum time with jumps: a multi-phase multiple-shooting NLP over a given phase sequence, each
phase a block of the single-phase transcription (:mod:`pumptrack.shooting`: its states, inputs
and T, its defect and path rows).

::

    min  sum_k T_k + w_u sum_k h_k sum_j u_kj^2        h_k = T_k / N_k, T_k free
    ground phase k:  x_{j+1} = F_ground(x_j, u_j; h_k),  N >= 0 at the four RK4 stages
    flight phase k:  x_{j+1} = F_flight(x_j, u_j; h_k),  gap >= 0 at the four RK4 stages
    both: the settings' limits at the four RK4 stages (in flight the rider's: link power,
        push and pull along the link; the grip and N need the ground), and with CP and W' the
        rider's W' balance as a state (pumptrack.fatigue), full at the start, >= 0, carried
        through lift-off and landing
    lift-off (ground k -> flight k+1):  x^f_0 = (x^g_N with gap = gap' = 0),
        N(x^g_N, u^g_last) >= 0 >= N(x^g_N, u^f_0)
    landing (flight k -> ground k+1):  gap(x^f_N) = 0, gap'(x^f_N) <= 0,
        x^g_0 = landing map (plastic impact) of (x^f_N, u^f_last)
    x(0) = x0 on the ground, s at the end of the last phase = target, l and u within bounds.

The lift-off rows say that the ground lets go when it would have to pull: N has fallen to 0 at
the end of the ground phase (u continuous), or it jumps through 0 when u switches there (the
rider unweights the bike: N is affine in u); the flight then starts with gap'' >= 0, as
``gap'' = -N / ((m_b + m_r) nu_z)`` at a ground state. The sequence (modes and intervals) is
given; :mod:`pumptrack.jump_search` takes it from the passive run and updates it.
The solver is IPOPT (exact Hessian): fatrop's stage structure wants one state size.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from pumptrack import layout, path_constraints, stop
from pumptrack.arrays import FloatArray, IntArray
from pumptrack.event_rollout import FLIGHT, GROUND
from pumptrack.limits import PathLimits
from pumptrack.nlp import JUMP_SEARCH, Progress, balance_rows, call_solver, nlpsol_options
from pumptrack.phase_functions import PhaseFunctions
from pumptrack.problem import MIN_STEP, OcpSettings
from pumptrack.shooting import DEFECT, END, PATH, Stages, stages

#: The kinds of constraint rows: the transcription's continuity defects and path limits
#: (pumptrack.shooting: PATH here are the settings' limits but the ground's floor on N), then
#: the phases' own.
GROUND_N, FLIGHT_GAP, JUNCTION, LIFT_OFF_N = range(END + 1, END + 5)
#: Fewest shooting intervals of a phase.
MIN_PHASE_INTERVALS = 8
GROUND_IN_FLIGHT = list(layout.GROUND_IN_FLIGHT)


def state_size(mode: str) -> int:
    """States of a phase: (s, s', l, l') on the ground, (s, s', gap, gap', l, l') in flight."""
    return layout.N_STATE if mode == GROUND else layout.N_FLIGHT


@dataclass(frozen=True)
class PhasePlan:
    """A phase sequence: the modes (ground, flight, ...) and the intervals of each."""

    modes: tuple[str, ...]
    intervals: tuple[int, ...]

    def __post_init__(self) -> None:
        if not self.modes or self.modes[0] != GROUND:
            raise ValueError("a phase plan starts on the ground")
        if any(a == b for a, b in zip(self.modes, self.modes[1:], strict=False)):
            raise ValueError(f"phases must alternate (plastic landings), got {self.modes}")

    @classmethod
    def spread(cls, modes: tuple[str, ...], durations: FloatArray, total: int) -> PhasePlan:
        """``total`` intervals shared in proportion to the phases' durations (at least
        MIN_PHASE_INTERVALS each)."""
        d = np.asarray(durations, float)
        n = np.maximum(MIN_PHASE_INTERVALS, np.round(total * d / d.sum()).astype(int))
        return cls(tuple(modes), tuple(int(v) for v in n))


@dataclass(frozen=True)
class PhaseValues:
    """One phase of a solution or guess: states (N+1, 4 or 6), inputs (N,), duration T [s] and,
    with the rider's W' balance a state, the fraction of W' left at the nodes (N+1,)."""

    mode: str
    x: FloatArray
    u: FloatArray
    T: float
    b: FloatArray | None = None


@dataclass(frozen=True)
class _Phase:
    """A phase of the NLP: its mode and its block of the decision vector, a single-phase
    transcription's (pumptrack.shooting, IPOPT's order: x_0 .. x_n, u, T)."""

    mode: str
    st: Stages

    @property
    def T(self) -> ca.MX:
        """The phase's duration [s]."""
        assert self.st.p is not None
        return self.st.p[0]


@dataclass(frozen=True)
class JumpNlp:
    """A built multi-phase NLP and how to pack and read its decision vector."""

    solver: ca.Function
    lbw: FloatArray
    ubw: FloatArray
    lbg: FloatArray
    ubg: FloatArray
    row_kinds: IntArray
    plan: PhasePlan
    settings: OcpSettings
    build_seconds: float
    callback: Progress | None = None

    def unpack(self, w: FloatArray) -> list[PhaseValues]:
        """The phases of a decision vector."""
        out, k = [], 0
        w = np.asarray(w, float).ravel()
        n_b = balances(self.settings)
        for mode, n in zip(self.plan.modes, self.plan.intervals, strict=True):
            nx = state_size(mode)
            x = w[k : k + nx * (n + 1)].reshape(n + 1, nx)
            k += nx * (n + 1)
            u, T = w[k : k + n], float(w[k + n])
            k += n + 1
            b = w[k : k + n_b * (n + 1)] if n_b else None
            k += n_b * (n + 1)
            out.append(PhaseValues(mode, x, u, T, b))
        return out


def balances(settings: OcpSettings) -> int:
    """Balance states per node beside the model's: 1 with the rider's W' balance, else 0."""
    return 1 if settings.limits.fatigue else 0


def pack(phases: list[PhaseValues]) -> FloatArray:
    """The decision vector of phases: per phase its states node by node, its inputs, its T and
    its W' balance (if it has one: the single-phase order, pumptrack.shooting)."""
    parts: list[FloatArray] = []
    for ph in phases:
        parts += [np.asarray(ph.x, float).ravel(), np.asarray(ph.u, float), np.array([ph.T])]
        if ph.b is not None:
            parts.append(np.asarray(ph.b, float).ravel())
    return np.concatenate(parts)


def ground_limits(limits: PathLimits) -> PathLimits:
    """The limits of a ground phase: the settings', with the floor on N at least 0 (the ground
    only pushes: where it would have to pull, the bike flies)."""
    return replace(limits, min_normal_force=max(0.0, limits.min_normal_force or 0.0))


def flight_limits(limits: PathLimits) -> PathLimits:
    """The limits of a flight phase: the rider's (link power, push and pull along the link);
    the ground's floor on N and the grip have no ground to act on."""
    return replace(limits, min_normal_force=None, grip=None)


def _phase_rows(
    settings: OcpSettings, fns: PhaseFunctions, ph: _Phase
) -> tuple[ca.MX, FloatArray, FloatArray, IntArray]:
    """A phase's defect and path rows (g, its bounds, each row's kind) from the single-phase
    transcription's rows (:meth:`pumptrack.shooting.Stages.constraints`): on the ground the
    settings' limits at every RK4 stage (N >= max(0, N_min) first, then the grip and the
    rider's limits), in flight the gap >= 0 and the rider's limits (:func:`flight_limits`)."""
    X, U = ph.st.X, ph.st.U
    n = U.shape[1]
    H = ca.repmat(ph.T / n, 1, n)
    path: list[tuple[ca.MX, float, float, int]]
    if ph.mode == GROUND:
        x_next = fns.ground_step.map(n)(X[:, :n], U, H)
        q = path_constraints.stage_quantities(fns.ground_path, X, U, H)
        rows = path_constraints.limit_rows(ground_limits(settings.limits), q)
        path = [(e, lo, hi, GROUND_N if k == 0 else PATH) for k, (e, lo, hi) in enumerate(rows)]
    else:
        x_next, gaps, *values = fns.flight.map(n)(X[:, :n], U, H)
        q = dict(zip(fns.flight_quantities, values, strict=True))
        path = [(gaps, 0.0, np.inf, FLIGHT_GAP)]
        path += [(e, lo, hi, PATH) for e, lo, hi in path_constraints.limit_rows(
            flight_limits(settings.limits), q)]  # fmt: skip
    path += balance_rows(settings, ph.st, q, H)  # the W' balance on the phase's link power
    return ph.st.constraints(x_next, path)


def _junction_rows(
    fns: PhaseFunctions, a: _Phase, b: _Phase
) -> list[tuple[ca.MX, float, float, int]]:
    """The rows joining phase a to phase b: lift-off or landing (module docstring)."""
    end, u_end, u_next = a.st.X[:, -1], a.st.U[0, -1], b.st.U[0, 0]
    carried = []  # the W' balance goes on through lift-off and landing
    if a.st.B is not None and a.st.B.shape[0]:
        assert b.st.B is not None
        carried = [(b.st.B[:, 0] - a.st.B[:, -1], 0.0, 0.0, JUNCTION)]
    if a.mode == GROUND:
        return [
            (b.st.X[GROUND_IN_FLIGHT, 0] - end, 0.0, 0.0, JUNCTION),
            (fns.normal_force(end, u_end), 0.0, np.inf, LIFT_OFF_N),
            (fns.normal_force(end, u_next), -np.inf, 0.0, LIFT_OFF_N),
            *carried,
        ]
    return [(b.st.X[:, 0] - fns.landing(end, u_end), 0.0, 0.0, JUNCTION), *carried]


def _bounds(settings: OcpSettings, plan: PhasePlan) -> tuple[FloatArray, FloatArray]:
    """lbw, ubw: l and u bounds, x0, gap >= 0 in flight (0 at lift-off and at landing,
    gap' <= 0 at landing), the target at the end, h_k >= MIN_STEP."""
    lo, hi = [], []
    last = len(plan.modes) - 1
    for k, (mode, n) in enumerate(zip(plan.modes, plan.intervals, strict=True)):
        nx = state_size(mode)
        il = layout.STATE_L if mode == GROUND else layout.FLIGHT_STATE.index("l")
        xl, xu = np.full((n + 1, nx), -np.inf), np.full((n + 1, nx), np.inf)
        xl[:, il], xu[:, il] = settings.l_bounds
        if k == 0:
            xl[0] = xu[0] = settings.initial_state
        if mode == FLIGHT:
            xl[:, layout.FLIGHT_GAP] = 0.0
            xu[0, [layout.FLIGHT_GAP, layout.FLIGHT_DGAP]] = 0.0  # lift-off from the ground
            if k < last:
                xu[-1, layout.FLIGHT_GAP] = 0.0  # landing: on the surface, coming down
                xu[-1, layout.FLIGHT_DGAP] = 0.0
        if k == last:
            xl[-1, 0] = xu[-1, 0] = settings.target
        t_min = MIN_STEP * n
        bl = bu = None
        if balances(settings):  # W' >= 0, full at the start
            bl, bu = np.zeros(n + 1), np.full(n + 1, np.inf)
            if k == 0:
                bl[0] = bu[0] = 1.0
        lo.append(PhaseValues(mode, xl, np.full(n, settings.u_bounds[0]), t_min, bl))
        hi.append(PhaseValues(mode, xu, np.full(n, settings.u_bounds[1]), np.inf, bu))
    return pack(lo), pack(hi)


def build(
    settings: OcpSettings,
    plan: PhasePlan,
    fns: PhaseFunctions,
    progress: Callable[[str], None] | None = None,
    options: dict | None = None,
) -> JumpNlp:
    """The multi-phase NLP of min-time ``settings`` over the phase sequence ``plan``;
    ``options``: IPOPT options merged into the settings' ones."""
    start = time.perf_counter()
    # each phase a single-phase block (x_0 .. x_n, u, T[, b_0 .. b_n]), one after the other
    n_b = balances(settings)
    phases = [
        _Phase(mode, stages(n, 1, False, nx=state_size(mode), name=str(k), n_b=n_b))
        for k, (mode, n) in enumerate(zip(plan.modes, plan.intervals, strict=True))
    ]
    w = ca.vertcat(*(ph.st.w for ph in phases))
    parts = [_phase_rows(settings, fns, ph) for ph in phases]
    joins = [r for a, b in zip(phases, phases[1:], strict=False) for r in _junction_rows(fns, a, b)]
    g = ca.vertcat(*(p[0] for p in parts), *(r[0] for r in joins))
    def column(i: int) -> FloatArray:
        return np.concatenate(
            [*(p[i] for p in parts), *(np.full(r[0].shape[0], r[i]) for r in joins)]
        ).astype(float)

    lbg, ubg, kinds = column(1), column(2), column(3).astype(int)
    cost = ca.MX(0)
    for ph in phases:
        cost += ph.T + settings.u_weight * ph.T / ph.st.n * ca.sumsqr(ph.st.U)
    # IPOPT's defaults, also with limits (nlp.JUMP_SEARCH says why)
    ipopt = {**JUMP_SEARCH, **(options or {})}
    opts = nlpsol_options(settings.with_(solver="ipopt"), False, False, {"ipopt": ipopt})
    callback = Progress(w.shape[0], lbg, ubg, progress)  # lines if progress, and stops
    opts["iteration_callback"] = callback
    solver = ca.nlpsol("pumptrack_jumps", "ipopt", {"x": w, "f": cost, "g": g}, opts)
    lbw, ubw = _bounds(settings, plan)
    return JumpNlp(solver, lbw, ubw, lbg, ubg, kinds, plan, settings,
                   time.perf_counter() - start, callback)  # fmt: skip


@dataclass(frozen=True)
class JumpResult:
    """A solve over one phase sequence."""

    phases: list[PhaseValues]
    plan: PhasePlan
    objective: float
    status: str
    success: bool
    iterations: int
    solve_seconds: float
    build_seconds: float
    max_defect: float  #: largest continuity or junction defect
    min_normal_force: float  #: smallest N at the ground phases' RK4 stages [N]
    min_gap: float  #: smallest gap at the flight phases' RK4 stages [m] (inf: no flight)
    #: largest violation of the settings' other limits (grip, the rider's) at the stages
    max_path_violation: float
    lift_off_normal: list[tuple[float, float]]  #: per lift-off: N with the last ground u, next u
    #: the least W' left at a node [J] (None: the balance is not a state)
    min_balance: float | None = None

    @property
    def T(self) -> float:
        """The time to the target [s]."""
        return float(sum(ph.T for ph in self.phases))

    def starts(self) -> FloatArray:
        """Each phase's start time [s]."""
        return np.concatenate([[0.0], np.cumsum([ph.T for ph in self.phases])[:-1]])


def solve(nlp: JumpNlp, guess: list[PhaseValues]) -> JumpResult:
    """Solve from ``guess`` (clipped into the bounds; a W' balance it lacks starts full)."""
    if balances(nlp.settings):
        guess = [ph if ph.b is not None else replace(ph, b=np.ones(ph.x.shape[0]))
                 for ph in guess]  # fmt: skip
    w0 = np.clip(pack(guess), nlp.lbw, nlp.ubw)
    bounds = (nlp.lbw, nlp.ubw, nlp.lbg, nlp.ubg)
    sol, stats, seconds = call_solver(nlp.solver, nlp.callback, w0, bounds)
    g = np.asarray(sol["g"]).ravel()
    kinds = nlp.row_kinds
    equal = (kinds == DEFECT) | (kinds == JUNCTION)
    lift = g[kinds == LIFT_OFF_N].reshape(-1, 2)
    phases = nlp.unpack(np.asarray(sol["x"]))
    return JumpResult(
        phases=phases,
        plan=nlp.plan,
        objective=float(sol["f"]),
        status=stop.status(str(stats["return_status"])),
        success=bool(stats["success"]),
        iterations=int(stats["iter_count"]),
        solve_seconds=seconds,
        build_seconds=nlp.build_seconds,
        max_defect=float(np.max(np.abs(g[equal]), initial=0.0)),
        min_normal_force=float(np.min(g[kinds == GROUND_N], initial=np.inf)),
        min_gap=float(np.min(g[kinds == FLIGHT_GAP], initial=np.inf)),
        max_path_violation=float(
            np.max(np.maximum(nlp.lbg - g, g - nlp.ubg)[kinds == PATH], initial=0.0)
        ),
        lift_off_normal=[(float(a), float(b)) for a, b in lift],
        min_balance=_min_balance(nlp.settings, phases),
    )


def _min_balance(settings: OcpSettings, phases: list[PhaseValues]) -> float | None:
    """The least W' left at a node of the phases [J], or None without a W' state."""
    if not balances(settings) or settings.limits.w_prime is None:
        return None
    return float(min(np.min(ph.b) for ph in phases if ph.b is not None)) * settings.limits.w_prime

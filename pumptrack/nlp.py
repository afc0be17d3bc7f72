"""The transcription: the settings' optimal control problem (:mod:`pumptrack.problem`) as one
multiple-shooting NLP, its solver, and the result of a solve.

::

    distance (the paper's):  min  int_0^T q^T x + u^2 dt
    min-time, laps:          min  T + w_u int_0^T u^2 dt   s.t.  s(T) = s_target, T free
    both s.t.  x' = f(x, u),  x(0) = x0,  l_min <= l <= l_max,  u_min <= u <= u_max
               [contact and power limits, pumptrack.path_constraints]

with x = (s, s', l, l') in the track's coordinate.

Discretisation: N intervals (distance: N = T / h; free time: N given, h = T / N), u piecewise
constant, one RK4 step per interval (the paper's integrator), and the continuity defects
x_{k+1} - F(x_k, u_k) = 0 as equality constraints; the objectives' costs are in
:mod:`pumptrack.objectives`, the variable order of each solver in :mod:`pumptrack.shooting`.
With ``backend="native"`` every evaluation of the dynamics and its first and second derivatives
(in the step too, for free time) in the solver's loop is the native library's code. The solver
is IPOPT (MUMPS) or fatrop (a Riccati recursion over the stages).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca
import numpy as np

from pumptrack import (
    derived,
    fatigue,
    layout,
    objectives,
    path_constraints,
    periodic,
    shooting,
    stop,
)
from pumptrack.arrays import FloatArray, IntArray
from pumptrack.casadi_model import ModelFunctions, model_functions, path_step
from pumptrack.guess import Guess
from pumptrack.line_model import line_functions, line_path_step, on_path
from pumptrack.problem import FAST_START, OcpSettings
from pumptrack.tracks.surface_line import SurfaceLine, free_line
from pumptrack.trajectory import Trajectory

#: IPOPT options for a restart from a converged primal-dual point: start near the central path
#: (tiny barrier parameter) and keep the point where it is. From the paper's optimum and its
#: multipliers IPOPT then takes 1 iteration instead of 25.
WARM_START_OPTIONS = {
    "warm_start_init_point": "yes",
    "mu_init": 1e-9,
    "warm_start_bound_push": 1e-12,
    "warm_start_bound_frac": 1e-12,
    "warm_start_slack_bound_push": 1e-12,
    "warm_start_slack_bound_frac": 1e-12,
    "warm_start_mult_bound_push": 1e-12,
}
#: IPOPT's barrier update with path limits (the realistic model's N >= 0, grip, the rider's
#: force, power and W'): adaptive instead of monotone. Measured, realistic min-time (IPOPT
#: iterations monotone -> adaptive, T equal to 2e-8 s unless said): rollers 116 -> 64 (9.0 ->
#: 5.7 s), oval 161 -> 129, small-loop 235 -> 183 (T 4.8 us longer), big-loop 529 -> 300 (74 ->
#: 44 s), double 133 -> 79, rhythm-straight 82 -> 80, downhill-rollers 86 -> 83. The ideal
#: problems (the paper's) keep IPOPT's default, and so do the distance objective (the README's
#: club stadium, realistic, took 431 iterations with the adaptive update against 262; the
#: oval's 84 against 98) and the jump search (JUMP_SEARCH).
LIMITS_OPTIONS = {"mu_strategy": "adaptive"}
#: MUMPS's fill-reducing ordering for IPOPT's KKT systems: QAMD (6) instead of MUMPS's own
#: choice (7). The OCP's KKT matrix is banded along the horizon, where an approximate minimum
#: degree order fills in less than the nested dissection the automatic choice takes. Measured
#: (IPOPT seconds, default -> QAMD, one run each unless said; iterations and T or J equal unless
#: said): realistic min-time on the rollers 4.78-4.95 -> 3.39 s (64 iterations), on the oval
#: 15.5 -> 12.3 s (129 -> 134 iterations, T equal to 1e-9 s); the oval's realistic distance
#: 9.23 -> 8.45 s (best of 3); the paper's problem 0.164 -> 0.133 s (best of 3; not taken,
#: below). AMD (0) came out alike, AMF (2) took the rollers 723 iterations. Not for a periodic
#: lap, whose x_N = x_0 closes the band into a ring: with QAMD the oval's lap at 300 W took
#: 3.2 s an iteration (143 iterations of its last solve in 458 s, against 52 s for the whole).
#: Nor for the ideal problems: the paper's J moved in its 16th digit (-1610.7110852216767
#: against its documented -1610.7110852216758), so, as LIMITS_OPTIONS, only with path limits.
ORDERING = {"mumps_pivot_order": 6}
#: IPOPT's defaults that the jump search's NLPs keep with limits (its multi-phase NLP and the
#: ground-only optimum its starts are taken from): the monotone barrier update (with the
#: adaptive one the roller benchmark's grip-limited flight found a T 14 us faster than the
#: unlimited optimum, and with W' 100 J the search chose not to fly) and MUMPS's own ordering
#: (with ORDERING's QAMD, CP 300 W and W' 100 J at N = 150, the grazing start ran out of its
#: 500 iterations at T = 1.164708 s, where it finds 1.096832 s with two flights).
JUMP_SEARCH = {"mu_strategy": "monotone", "mumps_pivot_order": 7}
#: fatrop relaxes every bound by ``1e-8 max(1, |b|)`` (as IPOPT's bound_relax_factor, which fatrop
#: does not expose), of the variables and of the inequality constraints: its bounds are tightened
#: by that much so that its optimum keeps the bounds as given (IPOPT: honor_original_bounds).
FATROP_BOUND_RELAX = 1e-8
#: CasADi's per-function timing statistics of an nlpsol.
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


class Progress(ca.Callback):
    """IPOPT iteration callback: one line per iteration (unless ``report`` is None), the
    objective, the largest defect of the equality rows (continuity, junctions: ``|g - b|``) and
    the largest violation of the inequality rows (limits: how far g is outside [lbg, ubg], 0
    inside); and the solver stopped when the run is asked to (:mod:`pumptrack.stop`)."""

    def __init__(
        self, nx: int, lbg: FloatArray, ubg: FloatArray, report: Callable[[str], None] | None
    ) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.report = nx, lbg.size, report
        self.lbg, self.ubg = np.asarray(lbg, float), np.asarray(ubg, float)
        self.equal = self.lbg == self.ubg
        self.restart()
        self.construct("progress", {})

    def restart(self) -> None:
        """Count iterations and time from here (called before each solve)."""
        self.iteration = 0
        self.start = time.perf_counter()

    def get_n_in(self) -> int:
        return ca.nlpsol_n_out()

    def get_n_out(self) -> int:
        return 1

    def get_name_in(self, i: int) -> str:
        return ca.nlpsol_out(i)

    def get_name_out(self, i: int) -> str:
        return "ret"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        name = ca.nlpsol_out(i)
        sizes = {"f": 1, "x": self.nx, "lam_x": self.nx, "g": self.ng, "lam_g": self.ng}
        return ca.Sparsity.dense(sizes[name], 1) if name in sizes else ca.Sparsity(0, 0)

    def eval(self, arg):  # noqa: D102 - CasADi callback protocol
        f = float(arg[ca.nlpsol_out().index("f")])
        if self.report is not None:
            g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
            outside = np.maximum(self.lbg - g, g - self.ubg)
            defect = float(np.max(outside[self.equal], initial=0.0))
            violation = float(np.max(outside[~self.equal], initial=0.0))
            elapsed = time.perf_counter() - self.start
            self.report(
                f"iter {self.iteration:4d}  objective {f:14.6f}  defect {defect:9.2e}  "
                f"violation {violation:9.2e}  {elapsed:6.2f} s"
            )
        self.iteration += 1
        return [1 if stop.REQUEST.now() else 0]  # non-zero: IPOPT stops (pumptrack.stop)


@dataclass(frozen=True)
class Nlp:
    """A built solver and what is needed to call it and read its solution."""

    solver: ca.Function
    lbw: FloatArray
    ubw: FloatArray
    lbg: FloatArray  #: bounds of g = (continuity defects, path constraints, end constraints)
    ubg: FloatArray
    settings: OcpSettings
    backend: str
    build_seconds: float
    stages: shooting.Stages  #: where states, inputs and T lie in the decision vector
    #: what each row of g is: shooting.DEFECT, PATH or END (continuity, path constraint, end)
    row_kinds: IntArray
    #: the progress callback; held here because CasADi keeps only a weak reference to it
    callback: Progress | None = None

    def pack(self, guess: Guess) -> FloatArray:
        """Decision vector w of a guess, with what its objective adds (on a free line, a guess
        of the ground's states rides the file's path)."""
        objective = objective_of(self.settings)
        guess = objective.complete(guess, self.backend)
        line = line_of(self.settings)
        if line is not None:
            guess = extend_guess(line, guess)
        p = objective.stage_parameters(guess)
        b = balance_guess(self.settings, guess, self.backend)
        return self.stages.pack(guess.x, guess.u, p, guess.aux, b)

    def solver_bounds(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """lbx, ubx, lbg, ubg as the solver gets them (fatrop's tightened, :func:`_tightened`);
        the Nlp's own are the problem's."""
        if self.settings.solver != "fatrop":
            return self.lbw, self.ubw, self.lbg, self.ubg
        return (*_tightened(self.lbw, self.ubw), *_tightened(self.lbg, self.ubg))

    def unpack(self, w: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """States (N+1, 4), inputs (N,) and the horizon T [s] of a decision vector (a free
        line: (N+1, 7) and (N, 2))."""
        x, u, p = self.stages.unpack(w)
        return x, u, float(p[0]) if p.size else self.settings.T


def _adaptive(settings: OcpSettings) -> bool:
    """Whether IPOPT takes LIMITS_OPTIONS: path limits, and not the distance objective."""
    return settings.limits.active and settings.objective != "distance"


def _ordered(settings: OcpSettings) -> bool:
    """Whether IPOPT takes ORDERING: path limits, and not a periodic lap."""
    return settings.limits.active and settings.objective != "periodic"


def nlpsol_options(
    settings: OcpSettings, expand: bool, warm_start: bool, extra: dict | None
) -> dict:
    """nlpsol options of the chosen solver; ``extra`` merged in (its solver entries too)."""
    name = settings.solver
    opts: dict = {"expand": bool(expand), "print_time": False}
    if name == "ipopt":
        opts["ipopt"] = {
            "print_level": 0,
            "sb": "yes",
            "tol": settings.tol,
            "constr_viol_tol": settings.constr_viol_tol,
            "max_iter": settings.max_iter,
            "hessian_approximation": settings.hessian,
            # IPOPT relaxes bounds by 1e-8 internally; report a point inside the real ones.
            "honor_original_bounds": "yes",
            **(ORDERING if _ordered(settings) else {}),
            **(LIMITS_OPTIONS if _adaptive(settings) and not warm_start else {}),
            **(WARM_START_OPTIONS if warm_start else {}),
        }
    else:
        opts["fatrop"] = {
            "print_level": 0,
            "tol": settings.tol,
            "constr_viol_tol": settings.constr_viol_tol,
            "max_iter": settings.max_iter,
        }
        if settings.fast_start:
            opts["fatrop"]["mu_init"] = FAST_START["mu_init"]
        opts["structure_detection"] = "auto"
    for key, value in (extra or {}).items():
        opts[key] = {**opts[key], **value} if key == name else value
    return opts


def line_of(settings: OcpSettings) -> SurfaceLine | None:
    """The free line of the settings, or None on the file's path."""
    return free_line(settings.track) if settings.line == "free" else None


def extend_guess(line: SurfaceLine, guess: Guess) -> Guess:
    """A guess on a free line, inputs (N, 2): from the ground's states the file's path, v its
    third derivative at each interval's start; from a line's states with the rider's input
    only (a result's ``u``), v the change of w'' over each interval's s. Within the bound."""
    if guess.u.ndim == 2:
        return guess
    x = guess.x
    if x.shape[1] == layout.N_LINE_STATE:
        ds = np.diff(x[:, 0])
        ddw = np.diff(x[:, layout.LINE_W + 2])
        v = np.divide(ddw, ds, out=np.zeros_like(ds), where=np.abs(ds) > 1e-12)
    else:
        v = line.path(x[:-1, 0])[:, 3]
        x = on_path(line, x)
    v = np.clip(v, -line.jerk, line.jerk)
    return replace(guess, x=x, u=np.column_stack([guess.u, v]))


def _model(settings: OcpSettings, backend: str) -> tuple[ModelFunctions, Callable[[bool], Any]]:
    """The model's functions and, by free time, its path step: the ground's or a free line's."""
    params, h, line = settings.params, settings.h, line_of(settings)
    if line is None:
        return model_functions(params, h, backend, settings.track), lambda free: path_step(
            params, h, backend, settings.track, free=free
        )
    return line_functions(params, h, line, backend), lambda free: line_path_step(
        params, h, line, free, backend
    )


def _bounds(settings: OcpSettings, objective: objectives.Objective, st: shooting.Stages):
    """Bounds of the decision vector: l and u bounds, the fixed start, the parameters'; on a
    free line the strip, the line's jerk and s' >= 0 (the line is a curve w(s) only while the
    bike rolls forward), its start the file's path's w and w' (the same point and velocity as
    the fixed line's start)."""
    n, nx = settings.N, st.X.shape[0]
    lbx, ubx = np.full((n + 1, nx), -np.inf), np.full((n + 1, nx), np.inf)
    lbx[:, layout.STATE_L], ubx[:, layout.STATE_L] = settings.l_bounds
    fixed = np.zeros(nx, bool)
    fixed[: layout.N_STATE] = objective.fixed_start()
    start = np.zeros(nx)
    start[: layout.N_STATE] = settings.initial_state
    lbx[0, fixed] = ubx[0, fixed] = start[fixed]
    lbu, ubu = (
        np.full((n, st.U.shape[0]), settings.u_bounds[0]),
        np.full((n, st.U.shape[0]), settings.u_bounds[1]),
    )
    line = line_of(settings)
    if line is not None:  # the start's point and velocity those of the file's path
        lbx[:, layout.LINE_W], ubx[:, layout.LINE_W] = line.strip
        entry = line.path(np.array([settings.initial_state[0]]))[0, :2]
        w = slice(layout.LINE_W, layout.LINE_W + 2)
        lbx[0, w] = ubx[0, w] = entry
        ds = layout.STATE.index("ds")
        lbx[1:, ds] = np.maximum(lbx[1:, ds], 0.0)
        lbu[:, 1], ubu[:, 1] = -line.jerk, line.jerk
    lbp, ubp = objective.parameter_bounds()
    lba, uba = (np.tile(b, (n, 1)) for b in objective.auxiliary_bounds())
    lbb = ubb = None
    if settings.limits.fatigue:  # the fraction of W' left: >= 0, full at the start (a periodic
        # lap: any start within W'; the recovery never fills it beyond, so no other upper bound)
        lbb, ubb = np.zeros((n + 1, 1)), np.full((n + 1, 1), np.inf)
        lbb[0] = ubb[0] = 1.0
        if settings.objective == "periodic":
            lbb[0] = 0.0
    lbw = st.pack(lbx, lbu.reshape(st.index_u.shape), lbp, lba, lbb)
    ubw = st.pack(ubx, ubu.reshape(st.index_u.shape), ubp, uba, ubb)
    return lbw, ubw


def balance_rows(
    settings: OcpSettings, st: shooting.Stages, q: dict[str, ca.MX], steps: ca.MX | None
) -> list[tuple[ca.MX, float, float, int]]:
    """The W' balance's gap rows ``B_{k+1} - step(W' B_k, P_link at the stages) / W'`` (1 x N,
    kind DEFECT), the state B the fraction of W' left (scaled to 1, as the other rows)."""
    limits = settings.limits
    if not limits.fatigue or st.B is None:
        return []
    assert limits.critical_power is not None and limits.w_prime is not None
    n = st.n
    stage_power = [q["P_link"][j, :] for j in range(q["P_link"].shape[0])]
    h = settings.h if steps is None else steps
    w_prime = limits.w_prime
    nxt = fatigue.smooth_step(w_prime * st.B[:, :n], stage_power, h, limits.critical_power, w_prime)
    return [(st.B[:, 1:] - nxt / w_prime, 0.0, 0.0, shooting.DEFECT)]


def balance_end(settings: OcpSettings, st: shooting.Stages) -> ca.MX | None:
    """A periodic lap's W' balance is periodic, ``W_N - W_0 = 0``: the lap can be ridden lap
    after lap; None for the other objectives (W_0 = W', full)."""
    if st.B is None or not settings.limits.fatigue or settings.objective != "periodic":
        return None
    return st.B[:, st.n] - st.B[:, 0]


def balance_guess(settings: OcpSettings, guess: Guess, backend: str) -> FloatArray | None:
    """The W' balance of a guess's ride as the fraction of W' left (N+1, 1), its exact RK4
    (pumptrack.fatigue), or None when the settings have none."""
    limits = settings.limits
    if not limits.fatigue:
        return None
    assert limits.critical_power is not None and limits.w_prime is not None
    T = guess.T if guess.T is not None else settings.T
    h = T / settings.N
    t = h * np.arange(settings.N + 1, dtype=np.float64)
    x, u = guess.x[:, : layout.N_STATE], guess.u if guess.u.ndim == 1 else guess.u[:, 0]
    # on a free line, as on the file's path: a guess of the balance only
    d = derived.evaluate(t, x, u, h, settings.params, settings.track, backend)
    w = fatigue.balance(d.stage_contact.power_link, h, limits.critical_power, limits.w_prime)
    return np.clip(w / limits.w_prime, 0.0, 1.0)[:, None]


def _tightened(lower: FloatArray, upper: FloatArray) -> tuple[FloatArray, FloatArray]:
    """fatrop's bounds: every finite bound of a range that is not a point moved inwards by
    FATROP_BOUND_RELAX max(1, |b|), the relaxation fatrop applies."""
    free = lower < upper  # fixed variables and equality constraints stay as they are
    out = []
    for bound, sign in ((lower, 1.0), (upper, -1.0)):
        b = bound.copy()
        tighten = free & np.isfinite(b)
        b[tighten] += sign * FATROP_BOUND_RELAX * np.maximum(1.0, np.abs(b[tighten]))
        out.append(b)
    return out[0], out[1]


def build_nlp(
    settings: OcpSettings | None = None,
    backend: str = "native",
    progress: Callable[[str], None] | None = None,
    expand: bool = False,
    solver_options: dict | None = None,
    warm_start: bool = False,
    **overrides: Any,
) -> Nlp:
    """Build the multiple-shooting NLP of the settings' objective and its solver.

    Any OcpSettings field can be given as a keyword (``build_nlp(T=3.0, q=(-50, -50, 0, 0))``);
    it overrides ``settings`` (default: the paper's).

    ``expand`` (SX expansion of the MX graph) defaults to False: on the Python backend the
    expanded graph takes ~5 s to build for a faster solve, and external functions (the native
    backend) cannot be expanded at all. ``solver_options`` are merged into the nlpsol options
    (e.g. CasADi's ``jit``), "ipopt" or "fatrop" entries included. fatrop reports no
    per-iteration ``progress`` through CasADi.
    """
    settings = settings or OcpSettings()
    if overrides:
        settings = settings.with_(**overrides)
    start = time.perf_counter()
    model, path_of = _model(settings, backend)
    objective = objective_of(settings)
    n = settings.N
    n_b = 1 if settings.limits.fatigue else 0
    nx, nu = model.ode.size1_in(0), model.ode.size1_in(1)
    stagewise = settings.solver == "fatrop"
    st = shooting.stages(n, objective.n_p, stagewise, objective.n_a, nx=nx, n_b=n_b, nu=nu)
    steps = objective.steps(st)
    if steps is None:
        x_next = model.horizon(n)(st.X[:, :n], st.U)
    else:
        x_next = model.horizon_dt(n)(st.X[:, :n], st.U, steps)
    quantities = None
    if settings.limits.active or objective.needs_path:
        path = path_of(steps is not None)
        quantities = path_constraints.stage_quantities(path, st.X, st.U, steps)
    limits: list[tuple[Any, ...]] = [*path_constraints.limit_rows(settings.limits, quantities)]
    if quantities is not None:
        limits += objective.path_rows(st, quantities)
        limits += balance_rows(settings, st, quantities, steps)
    g_main, lbg_main, ubg_main, kinds = st.constraints(x_next, limits, objective.carried(st))
    g, lbg, ubg, kind = [g_main], [lbg_main], [ubg_main], [kinds]
    end = objective.end(st)
    lap_balance = balance_end(settings, st)
    if lap_balance is not None:
        zero = np.zeros(1)
        end = (lap_balance, zero, zero) if end is None else (
            ca.vertcat(end[0], lap_balance), np.r_[end[1], zero], np.r_[end[2], zero])  # fmt: skip
    if end is not None:
        g.append(end[0])
        lbg.append(end[1])
        ubg.append(end[2])
        kind.append(np.full(end[1].shape[0], shooting.END))
    g_all = ca.vertcat(*g)
    lbg_all, ubg_all = np.concatenate(lbg), np.concatenate(ubg)
    lbw, ubw = _bounds(settings, objective, st)
    opts = nlpsol_options(settings, expand, warm_start, solver_options)
    if settings.solver == "fatrop":
        opts["equality"] = [bool(v) for v in lbg_all == ubg_all]
    callback = None
    if settings.solver == "ipopt":  # also without progress lines: it can stop the solver
        callback = Progress(st.w.shape[0], lbg_all, ubg_all, progress)
        opts["iteration_callback"] = callback
    nlp = {"x": st.w, "f": objective.cost(st), "g": g_all}
    solver = ca.nlpsol("pumptrack_ocp", settings.solver, nlp, opts)
    return Nlp(
        solver=solver,
        lbw=lbw,
        ubw=ubw,
        lbg=lbg_all,
        ubg=ubg_all,
        settings=settings,
        backend=model.backend,
        build_seconds=time.perf_counter() - start,
        stages=st,
        row_kinds=np.concatenate(kind),
        callback=callback,
    )


@dataclass(frozen=True)
class OcpResult:
    """The solution (or the last iterate of a failed solve) and the solver's account of it."""

    t: FloatArray  #: (N+1,) [s]
    x: FloatArray  #: (N+1, 4) states
    u: FloatArray  #: (N,) inputs [m/s^2]
    objective: float
    status: str  #: the solver's return status, e.g. "Solve_Succeeded"
    success: bool
    iterations: int
    solve_seconds: float  #: wall time of the solver call
    build_seconds: float  #: wall time of building the NLP and solver
    backend: str
    max_defect: float  #: largest continuity defect ``|x_{k+1} - F(x_k, u_k)|``
    #: largest violation of a path constraint (0 when none is on or all hold)
    max_path_violation: float
    #: wall time [s] per NLP function (CasADi's t_wall_*) and the solver's name: the rest
    timings: dict[str, float]
    settings: OcpSettings
    lam_x: FloatArray | None = None  #: the solver's bound multipliers at the solution
    lam_g: FloatArray | None = None  #: the solver's constraint multipliers at the solution
    aux: FloatArray | None = None  #: the objective's auxiliary controls (N, n_a), if any
    #: the rider's W' balance at the grid points [J] (N+1,), if a state of the NLP
    balance: FloatArray | None = None
    #: why this is IPOPT's solve although the default solver was fatrop (its status), or None
    fallback_from: str | None = None
    #: a free line's input v = d^3 w / ds^3 per interval (N,), or None on the file's path
    line_input: FloatArray | None = None

    @property
    def inputs(self) -> FloatArray:
        """The inputs as the NLP packs them: u (N,), or (u, v) (N, 2) on a free line."""
        return self.u if self.line_input is None else np.column_stack([self.u, self.line_input])

    @property
    def T(self) -> float:
        """The horizon [s]: the settings' for distance, the optimum's for free time."""
        return float(self.t[-1]) if self.settings.free_time else self.settings.T

    @property
    def h(self) -> float:
        """The RK4 step [s]: the settings' for distance, T / N for free time."""
        return self.T / self.settings.N if self.settings.free_time else self.settings.h

    def trajectory(self) -> Trajectory:
        """The solution as a trajectory (states on the grid, inputs held over each step)."""
        return Trajectory(t=self.t, x=self.x, u=self.u)


def _timings(stats: dict, solve_seconds: float, solver: str) -> dict[str, float]:
    """Time in each NLP function, and the remainder: the solver itself (linear algebra, logic)."""
    spent = {k: float(stats.get(f"t_wall_{k}", 0.0)) for k in NLP_FUNCTIONS}
    callback = float(stats.get("t_wall_callback_fun", 0.0))
    spent[solver] = max(0.0, solve_seconds - sum(spent.values()) - callback)
    return spent


def _status(stats: dict, solver: str) -> str:
    """IPOPT's return status; fatrop's success as IPOPT's name, else its return flag."""
    if solver == "ipopt" or stats["success"]:
        return "Solve_Succeeded" if solver != "ipopt" else stop.status(str(stats["return_status"]))
    flag = stats.get("fatrop", {}).get("return_flag")
    return f"{stats.get('unified_return_status', 'failed')} (fatrop return flag {flag})"


def objective_of(settings: OcpSettings) -> objectives.Objective:
    """The transcription of the settings' objective."""
    if settings.objective == "periodic":
        return periodic.Periodic(settings)
    return objectives.FreeTime(settings) if settings.free_time else objectives.Objective(settings)


def solve(
    settings: OcpSettings,
    backend: str,
    guess: Guess,
    progress: Callable[[str], None] | None = None,
    nlp: Nlp | None = None,
) -> OcpResult:
    """One solve of the settings' NLP (built unless ``nlp`` is given) from ``guess``: no default
    guess, no fallback (those are :func:`pumptrack.ocp.solve`'s)."""
    if nlp is not None and settings != nlp.settings:
        raise ValueError("solve: settings differ from the prebuilt nlp's settings")
    return solve_from(nlp or build_nlp(settings, backend, progress), guess)


def call_solver(
    solver: ca.Function,
    callback: Progress | None,
    w0: FloatArray,
    bounds: tuple[FloatArray, FloatArray, FloatArray, FloatArray],
    duals: dict | None = None,
) -> tuple[dict, dict, float]:
    """One call of an nlpsol from w0 within (lbx, ubx, lbg, ubg), the progress restarted: its
    solution, its statistics and the wall time [s] (any NLP of the transcription)."""
    if callback is not None:
        callback.restart()
    lbx, ubx, lbg, ubg = bounds
    start = time.perf_counter()
    sol = solver(x0=w0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **(duals or {}))
    return sol, solver.stats(), time.perf_counter() - start


def solve_from(nlp: Nlp, guess: Guess) -> OcpResult:
    """One call of the NLP's solver from the guess."""
    settings = nlp.settings
    lbx, ubx, lbg, ubg = nlp.solver_bounds()
    w0 = np.clip(nlp.pack(guess), lbx, ubx)
    duals = {}
    if guess.lam_x is not None and guess.lam_g is not None:
        sizes = (guess.lam_x.size, guess.lam_g.size)
        if sizes != (nlp.lbw.size, nlp.lbg.size):
            raise ValueError(
                f"the guess's multipliers ({sizes[0]} bounds, {sizes[1]} constraints) are of "
                f"another NLP than this one ({nlp.lbw.size}, {nlp.lbg.size}): give the guess "
                "without them"
            )
        duals = {"lam_x0": guess.lam_x, "lam_g0": guess.lam_g}
    sol, stats, seconds = call_solver(nlp.solver, nlp.callback, w0, (lbx, ubx, lbg, ubg), duals)
    x, u, T = nlp.unpack(np.asarray(sol["x"]))
    u, line_input = (u, None) if u.ndim == 1 else (u[:, 0], u[:, 1])
    aux = nlp.stages.unpack_stages(np.asarray(sol["x"]))[1] if nlp.stages.n_a else None
    balances = nlp.stages.unpack_balances(np.asarray(sol["x"]))
    g = np.asarray(sol["g"]).ravel()
    h = T / settings.N if settings.free_time else settings.h
    defects, path = nlp.row_kinds == shooting.DEFECT, nlp.row_kinds == shooting.PATH
    return OcpResult(
        t=h * np.arange(settings.N + 1, dtype=np.float64),
        x=x,
        u=u,
        objective=float(sol["f"]),
        status=_status(stats, settings.solver),
        success=bool(stats["success"]),
        iterations=int(stats["iter_count"]),
        solve_seconds=seconds,
        build_seconds=nlp.build_seconds,
        backend=nlp.backend,
        max_defect=float(np.max(np.abs(g[defects]), initial=0.0)),
        max_path_violation=float(np.max(np.maximum(nlp.lbg - g, g - nlp.ubg)[path], initial=0.0)),
        timings=_timings(stats, seconds, settings.solver),
        settings=settings,
        lam_x=np.asarray(sol["lam_x"]).ravel(),
        lam_g=np.asarray(sol["lam_g"]).ravel(),
        aux=aux,
        balance=None if balances is None else balances[:, 0] * (settings.limits.w_prime or 0.0),
        line_input=line_input,
    )

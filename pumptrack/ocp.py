"""The paper's optimal control problem (Section III) on any track, as a multiple-shooting NLP,
and the free-time problems (minimum lap time, K laps) on the same dynamics.

::

    distance (the paper's):  min  int_0^T q^T x + u^2 dt
    min-time, laps:          min  T + w_u int_0^T u^2 dt   s.t.  s(T) = s_target, T free
    both s.t.  x' = f(x, u),  x(0) = x0,  l_min <= l <= l_max,  u_min <= u <= u_max
               [contact and power limits, pumptrack.path_constraints]

with x = (s, s', l, l') in the track's coordinate. Settings not given come from the track's
[defaults] (the paper's track: the paper's Section III), then from :data:`FALLBACK`.

Discretisation: N intervals (distance: N = T / h; free time: N given, h = T / N), u piecewise
constant, one RK4 step per interval (the paper's integrator), and the continuity defects
x_{k+1} - F(x_k, u_k) = 0 as equality constraints; the objectives' costs are in
:mod:`pumptrack.objectives`, the variable order of each solver in :mod:`pumptrack.shooting`.
With ``backend="native"`` every evaluation of the dynamics and its first and second derivatives
(in the step too, for free time) in the solver's loop is the native library's code. The solver
is IPOPT (MUMPS) or fatrop (a Riccati recursion over the stages).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field, fields, replace
from typing import Any

import casadi as ca
import numpy as np

from pumptrack import layout, objectives, path_constraints, periodic, shooting
from pumptrack.arrays import FloatArray, IntArray
from pumptrack.casadi_model import model_functions, path_step
from pumptrack.objectives import Guess
from pumptrack.params import Params
from pumptrack.path_constraints import PathLimits
from pumptrack.simulate import Trajectory
from pumptrack.tracks import Track, TrackError, default

HESSIAN_MODES = ("exact", "limited-memory")
OBJECTIVES = objectives.KINDS
SOLVERS = ("ipopt", "fatrop")
#: The solver each objective uses unless told: the faster where both reach the same optimum
#: (measured: README, "Solvers"). distance keeps IPOPT: fatrop's is the same optimum to 4e-11
#: but not to the last digit of the paper's documented -1610.7110852216758.
DEFAULT_SOLVER = {"distance": "ipopt", "min-time": "fatrop", "laps": "fatrop", "periodic": "ipopt"}
#: fatrop relaxes every bound by ``1e-8 max(1, |b|)`` (as IPOPT's bound_relax_factor, which fatrop
#: does not expose), of the variables and of the inequality constraints: its bounds are tightened
#: by that much so that its optimum keeps the bounds as given (IPOPT: honor_original_bounds).
FATROP_BOUND_RELAX = 1e-8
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
#: CasADi's per-function timing statistics of an nlpsol.
NLP_FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


#: Settings for a track whose file has no [defaults] for them: the paper's OCP, and a start at
#: FALLBACK_SPEED along the track with l in the middle of its bounds.
FALLBACK: dict[str, Any] = {
    "T": 5.0,
    "h": 0.01,
    "q": (-65.0, -65.0, 0.0, 0.0),
    "l_bounds": (0.278028432325324, 0.595589962783839),
    "u_bounds": (-8.66483516272901, 30.1478116762068),
}
FALLBACK_SPEED = 5.0  #: [m/s]
#: The settings a track's [defaults] (then FALLBACK) supply when not given (x0 too, resolved
#: against the l bounds in use).
TRACK_DEFAULTED = ("T", "h", "l_bounds", "u_bounds", "q")
#: The default of each TRACK_DEFAULTED field: None, replaced in __post_init__ by the track's value.
#: Typed Any so that each field has the type of its resolved value.
TRACK_DEFAULT: Any = None
#: Settings resolved from the others when not given (so ``with_`` resolves them again); their
#: default, like TRACK_DEFAULT, is None typed as the resolved value.
DERIVED = ("target", "solver", "tol")
DERIVED_DEFAULT: Any = None
#: The solver's tolerance unless told (fatrop on min-time without a floor on N: FAST_START).
#: A free-time optimum's T is only as exact as the last barrier parameter times the number of
#: active bounds (hundreds of u bounds at a bang-bang optimum), and the solvers stop once that
#: parameter is below the tolerance: at 1e-8 IPOPT and fatrop agreed on the rollers' minimum
#: time to 3.5e-7 only; at 1e-10 fatrop's minimum times on the rollers, the oval and the
#: paper's lap were 4.5e-9 s above IPOPT's at 1e-12.
TOL = {"distance": 1e-8, "min-time": 1e-10, "laps": 1e-10, "periodic": 1e-10}
#: fatrop on min-time without a floor on N: its first barrier parameter (its default: 0.1) and
#: the tolerance that goes with it (IPOPT starts at 0.1, as fatrop's default, and keeps TOL).
#: Against a cost T of a few seconds, 0.1 times the barrier of 2N bounds on l and u first pulls
#: l and u to the middle of their bounds: on the oval T rose from 6.06 to 7.2 s in 45
#: iterations, and the iteration count went anywhere from 130 to 684 (median 284) over eight
#: guesses whose T0 moved by 1e-9 relative. From 1e-2 it was 95 for all of them (the paper's
#: lap 41 -> 39, the rollers 42 -> 51). From 1e-2 the last barrier parameter above 1e-10 is
#: 7.6e-11, and the rollers stopped 3.7e-8 s long: at 1e-11 the three are 4.2e-10 to 6.9e-10 s
#: above IPOPT's at 1e-12. With N >= 0 the default start is the faster (oval 221 -> 320,
#: rollers 275 -> 351 iterations from 1e-2, medians of three guesses) and fatrop does not reach
#: 1e-11 on the oval; on two laps of the paper's track 1e-2 ends 2.2e-7 s above the optimum,
#: 0.1 3.4e-8 s: those keep fatrop's default and TOL. (The jumps' solves are IPOPT's: at 1e-11
#: their grazing start no longer found the 7.5 mm hop, T = 1.091659 s.)
FAST_START = {"mu_init": 1e-2, "tol": 1e-11}
#: Most shooting intervals an OCP may have: measured, N = 10^4 takes about 260 MB (some 11 kB per
#: interval with the passive comparison), so 2 x 10^5 stays within a few GB.
MAX_INTERVALS = 200_000


@dataclass(frozen=True)
class OcpSettings:
    """Every setting of the OCP, SI units; None (or omitted): the track's default (then FALLBACK).

    The fields are typed as resolved: after construction none of them is None but x0 (whose
    resolved value is :attr:`initial_state`), target (distance), laps (but for "laps") and the
    limits that are off.
    """

    T: float = TRACK_DEFAULT  #: horizon [s] (distance; free-time objectives find T)
    h: float = TRACK_DEFAULT  #: RK4 step = shooting interval [s] (distance; free time: T / N)
    l_bounds: tuple[float, float] = TRACK_DEFAULT  #: [m]
    u_bounds: tuple[float, float] = TRACK_DEFAULT  #: [m/s^2]
    q: tuple[float, float, float, float] = TRACK_DEFAULT  #: linear state weights (distance)
    #: initial state (s, s', l [m], l' [m/s]) in the track's coordinate
    x0: tuple[float, float, float, float] | None = None
    params: Params = field(default_factory=Params)
    track: Track = field(default_factory=default)
    hessian: str = "exact"  #: "exact" or "limited-memory"
    max_iter: int = 3000
    #: the solver's overall tolerance; None: TOL of the objective (FAST_START's, fast_start)
    tol: float = DERIVED_DEFAULT
    constr_viol_tol: float = 1e-10  #: the solver's tolerance on the continuity defects
    #: path constraints at every RK4 stage (None: off): N >= min_normal_force [N],
    #: sqrt(S^2 + T^2) <= grip N, P_link <= max_power [W]
    min_normal_force: float | None = None
    grip: float | None = None
    max_power: float | None = None
    objective: str = "distance"  #: one of OBJECTIVES
    #: free time: the s(T) to reach, in the track's coordinate; None: one lap from the start
    #: on a closed track (K laps for "laps"), the end of an open one
    target: float | None = None
    laps: int | None = None  #: "laps": K
    u_weight: float = 0.0  #: free time: w_u of the cost T + w_u int u^2 dt [s^4/m^2]
    #: shooting intervals of a free-time problem (--N); None: DEFAULT_N (laps: DEFAULT_N per
    #: lap); distance has T / h (the property N is the number in use)
    intervals: int | None = None
    solver: str = DERIVED_DEFAULT  #: "ipopt" or "fatrop"; None: DEFAULT_SOLVER of the objective
    #: periodic, one of the two: the fastest steady lap with mean positive link power <= power
    #: [W], or the least positive link work that holds a steady lap of lap_time [s]
    power: float | None = None
    lap_time: float | None = None

    def __post_init__(self) -> None:
        defaults = {**FALLBACK, **self.track.defaults_raw()}
        given = frozenset(n for n in (*TRACK_DEFAULTED, *DERIVED) if getattr(self, n) is not None)
        object.__setattr__(self, "_given", given)
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        for name in TRACK_DEFAULTED:
            if getattr(self, name) is None:
                object.__setattr__(self, name, defaults[name])
        for name in ("T", "h"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be positive and finite, got {value!r} s")
            object.__setattr__(self, name, float(value))
        self._check_intervals()
        for name, unit in (("l_bounds", "m"), ("u_bounds", "m/s^2")):
            lo, hi = _pair(getattr(self, name), name)
            if not lo < hi:
                raise ValueError(f"{name} are inverted or empty: [{lo}, {hi}] {unit}")
            if name == "l_bounds" and lo <= 0:
                raise ValueError(
                    f"l_bounds: l is a distance, the lower bound must be > 0 m, got {lo}"
                )
            object.__setattr__(self, name, (lo, hi))
        q = tuple(float(v) for v in self.q)
        if len(q) != layout.N_STATE or not all(math.isfinite(v) for v in q):
            raise ValueError(f"q must be 4 finite weights, got {self.q!r}")
        object.__setattr__(self, "q", q)
        # x0 stays as given (None: the track's default, resolved against these l bounds), so
        # that with_(l_bounds=...) moves a default l0 with the bounds.
        object.__setattr__(self, "_initial_state", self._initial(defaults.get("x0")))
        lo, hi = self.l_bounds
        l0 = self.initial_state[layout.STATE_L]
        if not lo <= l0 <= hi:
            raise ValueError(f"x0 has l = {l0} m outside the l bounds [{lo}, {hi}] m")
        if self.hessian not in HESSIAN_MODES:
            raise ValueError(f"hessian must be one of {HESSIAN_MODES}, got {self.hessian!r}")
        if not (isinstance(self.max_iter, int) and self.max_iter > 0):
            raise ValueError(f"max_iter must be a positive integer, got {self.max_iter!r}")
        implied = self.objective == "periodic" and self.min_normal_force is None
        if implied:  # the bike stays on the ground; with_() drops it with the objective
            object.__setattr__(self, "min_normal_force", 0.0)
        object.__setattr__(self, "_implied", frozenset({"min_normal_force"} if implied else ()))
        limits = self.limits  # validates them
        for name in ("min_normal_force", "grip", "max_power"):
            object.__setattr__(self, name, getattr(limits, name))
        self._check_objective()
        self._check_solver()
        tol = self.tol
        if tol is None:  # after the solver: fatrop's fast start has its own
            tol = FAST_START["tol"] if self.fast_start else TOL[self.objective]
        if not (isinstance(tol, (int, float)) and math.isfinite(tol) and tol > 0):
            raise ValueError(f"tol must be positive, got {tol!r}")
        object.__setattr__(self, "tol", float(tol))

    @property
    def limits(self) -> PathLimits:
        """The path constraints of these settings."""
        return PathLimits(self.min_normal_force, self.grip, self.max_power)

    def _check_intervals(self) -> None:
        """N: T / h for distance, given or DEFAULT_N (per lap) for free time; at most
        MAX_INTERVALS."""
        n: float
        if self.free_time:
            k = self.laps
            per_lap = k if isinstance(k, int) and not isinstance(k, bool) and k > 0 else 1
            given = self.intervals
            n = objectives.DEFAULT_N * per_lap if given is None else given
            if isinstance(given, bool) or not isinstance(n, int) or n < 1:
                raise ValueError(f"N must be a positive whole number, got {n!r}")
        else:
            if self.intervals is not None:
                raise ValueError(
                    "N applies to the free-time objectives (min-time, laps); distance has N = T / h"
                )
            ratio = self.T / self.h
            if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio):
                raise ValueError(f"T = {self.T} s is not a whole multiple of h = {self.h} s")
            n = ratio
        if n > MAX_INTERVALS:
            raise ValueError(
                f"{'N' if self.free_time else 'T / h'} = {n:.4g} shooting intervals, at most "
                f"{MAX_INTERVALS} (about 11 kB of memory each): "
                + ("lower N" if self.free_time else "shorten T or lengthen h")
            )
        object.__setattr__(self, "_N", round(n))

    def _check_objective(self) -> None:
        """The free-time settings: only there, and a target ahead of the start."""
        kind, track = self.objective, self.track
        if kind == "periodic":
            periodic.check(self)
        else:
            for name in ("power", "lap_time"):
                if getattr(self, name) is not None:
                    raise ValueError(f"{name} applies to the objective periodic, not {kind}")
        if not self.free_time:
            for name in ("target", "laps"):
                if getattr(self, name) is not None:
                    raise ValueError(f"{name} applies to the free-time objectives, not {kind}")
            if self.u_weight != 0.0:
                raise ValueError("u_weight applies to the free-time objectives (distance: q)")
            return
        if "T" in self._given or "h" in self._given:  # type: ignore[attr-defined]
            raise ValueError(
                f"T and h apply to the distance objective: {kind} finds T, its step is T / N "
                "(set N)"
            )
        if kind == "laps":
            if not track.closed:
                raise ValueError(f"laps needs a closed track; '{track.name}' is open")
            if isinstance(self.laps, bool) or not isinstance(self.laps, int) or self.laps < 1:
                raise ValueError(f"objective laps needs laps = K >= 1 laps, got {self.laps!r}")
            if self.target is not None:
                raise ValueError("laps sets the target (K laps from the start): give no target")
        elif self.laps is not None:
            raise ValueError(f"laps applies to the objective laps, not {kind}")
        if not (math.isfinite(self.u_weight) and self.u_weight >= 0):
            raise ValueError(f"u_weight must be >= 0 and finite, got {self.u_weight!r} s^4/m^2")
        target = objectives.default_target(self) if self.target is None else self.target
        if not (isinstance(target, (int, float)) and math.isfinite(target)):
            raise ValueError(f"target must be a finite number, got {target!r}")
        s0 = self.initial_state[0]
        if target <= s0:
            raise ValueError(
                f"target {track.coordinate} = {target:g} is not ahead of the start "
                f"{track.coordinate} = {s0:g}"
            )
        if not track.closed and target > track.extent * (1 + 1e-12):
            raise ValueError(
                f"target {track.coordinate} = {target:g} lies beyond the end of the open track "
                f"'{track.name}' ({track.coordinate} = {track.extent:g})"
            )
        object.__setattr__(self, "target", float(target))

    def _check_solver(self) -> None:
        solver = DEFAULT_SOLVER[self.objective] if self.solver is None else self.solver
        if self.solver is None and self.grip is not None:
            solver = "ipopt"  # fatrop's steps blow up on the grip limit (README, Solvers)
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if solver == "fatrop" and self.hessian != "exact":
            raise ValueError("fatrop needs the exact Hessian (hessian = exact)")
        object.__setattr__(self, "solver", solver)

    def _initial(self, default: Any) -> tuple[float, float, float, float]:
        """x0 as given, else the track's default (``l_mid`` = the l bounds' midpoint), else a
        start at FALLBACK_SPEED with l in the middle of its bounds."""
        if self.x0 is not None:
            x0 = tuple(float(v) for v in self.x0)
            if len(x0) != layout.N_STATE or not all(math.isfinite(v) for v in x0):
                raise ValueError(f"x0 must be 4 finite numbers, got {self.x0!r}")
            return x0  # type: ignore[return-value]
        if default is not None:
            try:
                return self.track.resolve_x0(default, self.l_bounds)  # type: ignore[return-value]
            except TrackError as exc:
                raise ValueError(str(exc)) from exc
        tangent = self.track.jet(np.zeros(1), 1)[0, [layout.jet_c(1, i) for i in range(3)]]
        ds0 = FALLBACK_SPEED / float(np.linalg.norm(tangent))
        return (0.0, ds0, sum(self.l_bounds) / 2, 0.0)

    def with_(self, **changes: Any) -> OcpSettings:
        """These settings with some changed; the ones that came from the track's defaults or
        from the other settings are resolved again (so ``with_(track=oval)`` takes the oval's
        T, h, bounds and q, and ``with_(objective="min-time")`` its default target)."""
        kept = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if (f.name not in (*TRACK_DEFAULTED, *DERIVED) or f.name in self._given)  # type: ignore[attr-defined]
            and f.name not in self._implied  # type: ignore[attr-defined]
        }
        return OcpSettings(**{**kept, **changes})

    def given(self, name: str) -> bool:
        """Whether a setting the track or the other settings resolve (TRACK_DEFAULTED, DERIVED)
        was given rather than resolved."""
        return name in self._given  # type: ignore[attr-defined]

    @property
    def N(self) -> int:
        """Number of shooting intervals: T / h (distance), or ``intervals`` (free time)."""
        return self._N  # type: ignore[attr-defined]

    @property
    def fast_start(self) -> bool:
        """True for fatrop on min-time without a floor on N, whose default barrier start and
        tolerance are FAST_START's."""
        return (
            self.objective == "min-time"
            and self.solver == "fatrop"
            and self.limits.normal_floor is None
        )

    @property
    def free_time(self) -> bool:
        """True when T is a variable (min-time, laps, periodic)."""
        return self.objective in objectives.FREE_TIME

    @property
    def initial_state(self) -> tuple[float, float, float, float]:
        """x0, resolved: as given, else the track's default, else a FALLBACK_SPEED start."""
        return self._initial_state  # type: ignore[attr-defined]

    def as_dict(self) -> dict:
        """All settings, JSON-ready; the track as its summary (name, hash, parameters)."""
        d = {
            f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("params", "track")
        }
        d["x0"] = list(self.initial_state)
        d["params"] = self.params.as_dict()
        d["track"] = self.track.as_dict()
        d["N"] = self.N
        return d


def _pair(value, name: str) -> tuple[float, float]:
    pair = tuple(float(v) for v in value)
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ValueError(f"{name} must be two finite numbers (lower, upper), got {value!r}")
    return pair


class Progress(ca.Callback):
    """IPOPT iteration callback: one line per iteration (objective, largest defect)."""

    def __init__(self, nx: int, ng: int, report: Callable[[str], None]) -> None:
        ca.Callback.__init__(self)
        self.nx, self.ng, self.report = nx, ng, report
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
        g = np.asarray(arg[ca.nlpsol_out().index("g")]).ravel()
        defect = float(np.max(np.abs(g))) if g.size else 0.0
        elapsed = time.perf_counter() - self.start
        self.report(
            f"iter {self.iteration:4d}  objective {f:14.6f}  max defect {defect:9.2e}  "
            f"{elapsed:6.2f} s"
        )
        self.iteration += 1
        return [0]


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
        """Decision vector w of a guess, with what its objective adds."""
        objective = objectives.for_settings(self.settings)
        guess = objective.complete(guess, self.backend)
        p = objective.stage_parameters(guess)
        return self.stages.pack(guess.x, guess.u, p, guess.aux)

    def solver_bounds(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """lbx, ubx, lbg, ubg as the solver gets them (fatrop's tightened, :func:`_tightened`);
        the Nlp's own are the problem's."""
        if self.settings.solver != "fatrop":
            return self.lbw, self.ubw, self.lbg, self.ubg
        return (*_tightened(self.lbw, self.ubw), *_tightened(self.lbg, self.ubg))

    def unpack(self, w: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """States (N+1, 4), inputs (N,) and the horizon T [s] of a decision vector."""
        x, u, p = self.stages.unpack(w)
        return x, u, float(p[0]) if p.size else self.settings.T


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


def _bounds(settings: OcpSettings, objective: objectives.Objective, st: shooting.Stages):
    """Bounds of the decision vector: l and u bounds, the fixed start, the parameters'."""
    n = settings.N
    lbx = np.full((n + 1, layout.N_STATE), -np.inf)
    ubx = np.full((n + 1, layout.N_STATE), np.inf)
    lbx[:, layout.STATE_L], ubx[:, layout.STATE_L] = settings.l_bounds
    fixed = np.array(objective.fixed_start())
    lbx[0, fixed] = ubx[0, fixed] = np.array(settings.initial_state)[fixed]
    lbp, ubp = objective.parameter_bounds()
    lba, uba = (np.tile(b, (n, 1)) for b in objective.auxiliary_bounds())
    lbw = st.pack(lbx, np.full(n, settings.u_bounds[0]), lbp, lba)
    ubw = st.pack(ubx, np.full(n, settings.u_bounds[1]), ubp, uba)
    return lbw, ubw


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
    model = model_functions(settings.params, settings.h, backend, settings.track)
    objective = objectives.for_settings(settings)
    n = settings.N
    st = shooting.stages(n, objective.n_p, settings.solver == "fatrop", objective.n_a)
    steps = objective.steps(st)
    if steps is None:
        x_next = model.horizon(n)(st.X[:, :n], st.U)
    else:
        x_next = model.horizon_dt(n)(st.X[:, :n], st.U, steps)
    quantities = None
    if settings.limits.active or objective.needs_path:
        free = steps is not None
        path = path_step(settings.params, settings.h, backend, settings.track, free=free)
        quantities = path_constraints.stage_quantities(path, st.X, st.U, steps)
    limits = path_constraints.limit_rows(settings.limits, quantities)
    if quantities is not None:
        limits += objective.path_rows(st, quantities)
    g_main, lbg_main, ubg_main, kinds = st.constraints(x_next, limits, objective.carried(st))
    g, lbg, ubg, kind = [g_main], [lbg_main], [ubg_main], [kinds]
    end = objective.end(st)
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
    if progress is not None and settings.solver == "ipopt":
        callback = Progress(st.w.shape[0], g_all.shape[0], progress)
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
    #: why this is IPOPT's solve although the default solver was fatrop (its status), or None
    fallback_from: str | None = None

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


def passive_guess(settings: OcpSettings) -> tuple[FloatArray, FloatArray]:
    """The paper-style initial guess of the distance problem: the u = 0 roll-out from x0."""
    g = objectives.Objective(settings).guess("native")
    return g.x, g.u


def initial_guess(settings: OcpSettings, backend: str = "native") -> Guess:
    """The objective's initial guess (:mod:`pumptrack.objectives`: which one and why)."""
    return objectives.for_settings(settings).guess(backend)


def _status(stats: dict, solver: str) -> str:
    """IPOPT's return status; fatrop's success as IPOPT's name, else its return flag."""
    if solver == "ipopt" or stats["success"]:
        return "Solve_Succeeded" if solver != "ipopt" else str(stats["return_status"])
    flag = stats.get("fatrop", {}).get("return_flag")
    return f"{stats.get('unified_return_status', 'failed')} (fatrop return flag {flag})"


def solve(
    settings: OcpSettings | None = None,
    backend: str = "native",
    guess: Guess | tuple[FloatArray, FloatArray] | None = None,
    progress: Callable[[str], None] | None = None,
    nlp: Nlp | None = None,
    **overrides: Any,
) -> OcpResult:
    """Solve the OCP from ``guess`` (default: the objective's, :func:`initial_guess`).

    A :class:`Guess` with multipliers warm-starts IPOPT's duals too (build the NLP with
    ``warm_start=True`` for that to pay).

    Any OcpSettings field can be given as a keyword, as for :func:`build_nlp`
    (``solve(T=3.0, track=tracks.load("oval"))``). With a prebuilt ``nlp``, its settings are
    the ones solved (``settings`` must then be None or the same, and no keywords given).
    """
    if nlp is not None and (overrides or (settings is not None and settings != nlp.settings)):
        raise ValueError("solve: settings differ from the prebuilt nlp's settings")
    nlp = nlp or build_nlp(settings, backend, progress, **overrides)
    settings = nlp.settings
    if guess is None:
        guess = initial_guess(settings, nlp.backend)
    elif not isinstance(guess, Guess):
        guess = Guess(*guess)
    result = _solve_from(nlp, guess)
    if result.success or settings.solver != "fatrop" or settings.given("solver"):
        return result
    # fatrop is the default where it is faster, but it stops on some problems IPOPT solves
    # (e.g. two laps of the oval: return flag 4 after 46 iterations; IPOPT: 754 iterations)
    if progress:
        progress(f"pumptrack: fatrop stopped ({result.status}); IPOPT from the same guess ...")
    again = solve(settings.with_(solver="ipopt"), nlp.backend, guess, progress)
    return replace(again, fallback_from=f"fatrop: {result.status}, {result.iterations} iterations")


def _solve_from(nlp: Nlp, guess: Guess) -> OcpResult:
    """One call of the NLP's solver from the guess."""
    settings = nlp.settings
    lbx, ubx, lbg, ubg = nlp.solver_bounds()
    w0 = np.clip(nlp.pack(guess), lbx, ubx)
    duals = {}
    if guess.lam_x is not None and guess.lam_g is not None:
        duals = {"lam_x0": guess.lam_x, "lam_g0": guess.lam_g}
    if nlp.callback is not None:
        nlp.callback.restart()
    start = time.perf_counter()
    sol = nlp.solver(x0=w0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, **duals)
    seconds = time.perf_counter() - start
    stats = nlp.solver.stats()
    x, u, T = nlp.unpack(np.asarray(sol["x"]))
    aux = nlp.stages.unpack_stages(np.asarray(sol["x"]))[1] if nlp.stages.n_a else None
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
    )

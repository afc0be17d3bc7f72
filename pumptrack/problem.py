"""The problem a user poses, as data: every setting of the optimal control problem (objective,
horizon, bounds, limits, solver choice) with its defaults resolved from the track and validated,
without building anything (no CasADi here).

Settings not given come from the track's [defaults] (the paper's track: the paper's Section III),
then from :data:`FALLBACK`. The transcription (:mod:`pumptrack.nlp`) reads these settings only.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field, fields
from typing import Any

from pumptrack import layout
from pumptrack.limits import PathLimits
from pumptrack.params import Params
from pumptrack.riders import Rider
from pumptrack.tracks import Track, TrackError, default, start

#: The objectives (:mod:`pumptrack.objectives` transcribes each).
KINDS = ("distance", "min-time", "laps", "periodic")
#: The settings that are path limits (pumptrack.limits.PathLimits' fields, in its order).
LIMIT_FIELDS = tuple(f.name for f in fields(PathLimits))
#: The objectives whose horizon T is a variable.
FREE_TIME = ("min-time", "laps", "periodic")
#: Shooting intervals of a free-time problem unless --N says otherwise (laps: this many per lap).
DEFAULT_N = 500
#: The shortest step a free-time problem may take [s] (a lower bound on T / N, keeping T > 0).
MIN_STEP = 1e-4
HESSIAN_MODES = ("exact", "limited-memory")
OBJECTIVES = KINDS
SOLVERS = ("ipopt", "fatrop")
#: The line the bike rides: the track file's path, or one chosen across a surface track's
#: ``line_strip`` (:mod:`pumptrack.line_model`).
LINES = ("fixed", "free")
#: The objectives a free line takes so far (a periodic lap would need the line periodic too).
FREE_LINE_OBJECTIVES = ("distance", "min-time", "laps")
#: The solver each objective uses unless told: the faster where both reach the same optimum
#: (measured: README, "Solvers"). distance keeps IPOPT: fatrop's is the same optimum to 4e-11
#: but not to the last digit of the paper's documented -1610.7110852216758.
DEFAULT_SOLVER = {"distance": "ipopt", "min-time": "fatrop", "laps": "fatrop", "periodic": "ipopt"}
#: periodic's two modes: a mean power budget, or a lap time.
PERIODIC_MODES = ("power", "lap_time")
#: Settings for a track whose file has no [defaults] for them: the paper's OCP (the start's:
#: pumptrack.tracks.start).
FALLBACK: dict[str, Any] = {
    "T": 5.0,
    "h": 0.01,
    "q": (-65.0, -65.0, 0.0, 0.0),
    "l_bounds": (0.278028432325324, 0.595589962783839),
    "u_bounds": (-8.66483516272901, 30.1478116762068),
}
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
#: Settings of how the solver works, not of the problem it solves (the fingerprint omits them).
NOT_THE_PROBLEM = ("hessian", "max_iter", "tol", "constr_viol_tol")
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
    #: initial state (s, s', l [m], l' [m/s]) in the track's coordinate; entries may be text,
    #: expressions in the track's parameters and l_min, l_mid, l_max (pumptrack.tracks.start)
    x0: tuple[float | str, float | str, float | str, float | str] | None = None
    #: the start speed along the line [m/s]: replaces x0's s' by v0 / ``|c'(s0)|``
    v0: float | None = None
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
    #: the rider's force-velocity limit F_link <= F0 (1 - l' / v0) [N, m/s] and pull [N]
    push_force: float | None = None
    push_speed: float | None = None
    pull_force: float | None = None
    critical_power: float | None = None
    w_prime: float | None = None
    #: the rider the run is for (:mod:`pumptrack.riders`): what its results are judged against
    #: (summary.json's rideable); None: the ideal model's, judged against riders.MEASURED
    rider: Rider | None = None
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
    line: str = "fixed"  #: one of LINES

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
        object.__setattr__(self, "_initial_state", self._initial())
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
        for name in LIMIT_FIELDS:
            object.__setattr__(self, name, getattr(limits, name))
        self._check_objective()
        self._check_line()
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
        return PathLimits(**{name: getattr(self, name) for name in LIMIT_FIELDS})

    def _check_intervals(self) -> None:
        """N: T / h for distance, given or DEFAULT_N (per lap) for free time; at most
        MAX_INTERVALS."""
        n: float
        if self.free_time:
            k = self.laps
            per_lap = k if isinstance(k, int) and not isinstance(k, bool) and k > 0 else 1
            given = self.intervals
            n = DEFAULT_N * per_lap if given is None else given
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
            check_periodic(self)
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
        target = default_target(self) if self.target is None else self.target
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

    def _check_line(self) -> None:
        """A free line: a surface track with a strip, an objective that takes one, IPOPT."""
        if self.line not in LINES:
            raise ValueError(f"line must be one of {LINES}, got {self.line!r}")
        if self.line == "fixed":
            return
        spec = self.track.spec
        if spec.line_strip is None:
            raise ValueError(
                "--line free needs a surface track with a line_strip or a centreline track "
                f"with a width; '{self.track.name}' "
                + ("is sampled" if spec.geometry == "samples" else "has none")
            )
        if self.objective not in FREE_LINE_OBJECTIVES:
            raise ValueError(f"--line free takes the objectives {', '.join(FREE_LINE_OBJECTIVES)}, "
                             f"not {self.objective}")  # fmt: skip
        if self.solver == "fatrop":
            raise ValueError("--line free is solved by IPOPT: give --solver ipopt or none")

    def _check_solver(self) -> None:
        solver = DEFAULT_SOLVER[self.objective] if self.solver is None else self.solver
        if self.line == "free":
            solver = "ipopt"
        if self.solver is None and (self.grip is not None or self.w_prime is not None):
            # fatrop solves these too, in more iterations for no less time (measured, realistic
            # min-time: rollers 217 against IPOPT's 116 iterations with its monotone barrier,
            # 7.8 against 7.4 s, and 64 with its adaptive one, nlp.LIMITS_OPTIONS; oval 271
            # against 161 and 129; the same T to 2e-10 s)
            solver = "ipopt"
        if solver == "fatrop" and self.w_prime is not None and self.objective == "periodic":
            # W_N = W_0 couples the last stage to the first (the entry state is carried along
            # the stages for fatrop, pumptrack.periodic; the balance's start is not)
            raise ValueError(
                "a periodic lap's W' balance is not in fatrop's stage order: --solver ipopt, "
                "or no W'"
            )
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        if solver == "fatrop" and self.hessian != "exact":
            raise ValueError("fatrop needs the exact Hessian (hessian = exact)")
        object.__setattr__(self, "solver", solver)

    def _initial(self) -> tuple[float, float, float, float]:
        """x0 as given, else the track's default, at v0 if given (:mod:`pumptrack.tracks.start`:
        ``l_mid`` and the others are the l bounds')."""
        try:
            state = start.initial_state(self.track, self.l_bounds, self.x0, self.v0)
        except TrackError as exc:
            raise ValueError(str(exc)) from exc
        return state  # type: ignore[return-value]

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
        return self.objective in FREE_TIME

    @property
    def initial_state(self) -> tuple[float, float, float, float]:
        """x0, resolved: as given, else the track's default, else a FALLBACK_SPEED start."""
        return self._initial_state  # type: ignore[attr-defined]

    def as_dict(self) -> dict:
        """All settings, JSON-ready; the track as its summary (name, hash, parameters); x0 as
        resolved (v0 in it) and ``v0_m_s``, the start's speed along the line [m/s]."""
        d = {
            f.name: getattr(self, f.name)
            for f in fields(self)
            if f.name not in ("params", "track", "rider")
        }
        d["x0"] = list(self.initial_state)  # v0 is in it: v0_m_s records the speed
        d["v0_m_s"] = start.speed_along_line(self.track, self.initial_state)
        del d["v0"]
        d["params"] = self.params.as_dict()
        d["rider"] = None if self.rider is None else self.rider.as_dict()
        d["track"] = self.track.as_dict()
        d["N"] = self.N
        return d

    def fingerprint(self) -> str:
        """A hash of everything that makes the problem this one (not of how hard the solver
        tries: NOT_THE_PROBLEM): two settings with one fingerprint have the same NLP, so one's
        solution and multipliers are the other's warm start."""
        d = {k: v for k, v in self.as_dict().items() if k not in NOT_THE_PROBLEM}
        text = json.dumps(d, sort_keys=True, allow_nan=False, default=list)
        return hashlib.sha256(text.encode("utf-8")).hexdigest()


def _pair(value, name: str) -> tuple[float, float]:
    pair = tuple(float(v) for v in value)
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
        raise ValueError(f"{name} must be two finite numbers (lower, upper), got {value!r}")
    return pair


def check_periodic(settings: OcpSettings) -> None:
    """The periodic settings: a closed track, losses, one mode with a positive value."""
    track = settings.track
    if not track.closed:
        raise ValueError(f"periodic needs a closed track (a lap to repeat); '{track.name}' is open")
    if not settings.params.has_losses:
        raise ValueError(
            "periodic needs losses: without them a steady lap takes no work and any speed holds "
            "(ill-posed); give --losses asphalt|dirt or --c-rr / --cda"
        )
    given = [m for m in PERIODIC_MODES if getattr(settings, m) is not None]
    if len(given) != 1:
        raise ValueError(
            "periodic needs exactly one of power (--power P [W]: the fastest lap at that mean "
            "positive link power) and lap_time (--lap-time T [s]: the least work for that lap)"
        )
    value = getattr(settings, given[0])
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{given[0]} must be a number, got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{given[0]} must be positive and finite, got {value!r}")
    lap_end = settings.initial_state[0] + track.extent
    if settings.target is not None and abs(settings.target - lap_end) > 1e-12 * abs(lap_end):
        raise ValueError("periodic rides one lap from the start: give no target")
    if settings.u_weight != 0.0 and settings.lap_time is not None:
        raise ValueError("u_weight applies to periodic's power mode (the lap-time mode's cost "
                         "is the rider's work)")  # fmt: skip


def periodic_mode(settings: OcpSettings) -> str:
    """The mode: "power" or "lap_time"."""
    return "power" if settings.power is not None else "lap_time"


def default_target(settings: OcpSettings) -> float:
    """One lap from the start on a closed track (K laps for ``laps``), the end on an open one."""
    track, s0 = settings.track, settings.initial_state[0]
    if settings.objective == "laps":
        return s0 + (settings.laps or 1) * track.extent
    return s0 + track.extent if track.closed else track.extent

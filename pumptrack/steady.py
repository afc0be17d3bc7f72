"""Solving the periodic problem (:mod:`pumptrack.periodic`): continuation in the loss scale, and
the answer when no steady lap exists.

The loss scale ``k`` multiplies c_rr and CdA. At k = 0 the passive lap with l held at l_0 (u = 0,
l' = 0) is periodic and takes no work: for the lap-time mode it is the optimum, found by Brent on
the entry speed so that N steps of T / N end one lap on. From there k grows (FIRST_STEP, then
GROWTH times the last step after a success, half of it after a failure), each solve starting
from the last solution. Measured on the oval's 8 s lap (README, Periodic): from the lossless lap
straight to the full asphalt losses IPOPT reports the problem infeasible; by continuation it
solves.

The power mode first finds the lap-time lap at T_est, the lap time whose loss power at its mean
speed, times EFFICIENCY, is the budget (lengthened until its lossless lap stays on the ground),
then lap-time laps towards the budget (continuation in the lap time, :func:`towards_power`),
and solves the power problem from the closest.

When the full losses cannot be reached, the largest scale k* that still holds a steady lap is
bracketed: that is the answer, and the lap at k* is the run's result. A lap exists at k* (it is
solved); at k_fail < k* + 2 MIN_SCALE_STEP the solver found none from the lap at k* (IPOPT's
infeasibility verdict or STEP_MAX_ITER iterations without convergence: evidence, not proof).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from pumptrack import derived, layout, nlp
from pumptrack.arrays import FloatArray
from pumptrack.guess import Guess, NoGuessError
from pumptrack.integrator import STAGE_WEIGHTS
from pumptrack.nlp import OcpResult
from pumptrack.params import Params
from pumptrack.problem import OcpSettings, periodic_mode
from pumptrack.rollout import simulate
from pumptrack.tracks import Track
from pumptrack.trajectory import resample

#: Where progress lines go (None: nowhere).
Say = Callable[[str], None] | None
FIRST_STEP = 1 / 32  #: the first loss-scale step from the lossless lap (the hardest: see below)
GROWTH = 2.0  #: the next step after a success, as a multiple of the last
MIN_SCALE_STEP = 1 / 64  #: the bracket of the largest loss scale that holds a lap
#: Iterations a continuation step may take before it counts as failed (a step that converges
#: takes 30-300 on the built-in tracks; an infeasible one ends in IPOPT's restoration).
STEP_MAX_ITER = 300
#: Mean positive link power over the loss power at the mean speed, on the oval's 8 s lap with
#: asphalt losses (102.6 W against 89 W): what the power mode's first lap time assumes.
EFFICIENCY = 1.15
#: The power mode's first lap time keeps its lossless lap this far on the ground (a fraction of
#: the weight): from the oval's 6.13 s lap, whose lossless lap leaves the ground (N down to
#: -780 N), the continuation stalled at 0.87 of the asphalt losses; from 7.66 s (-71 N) and
#: 8.4 s it reached them.
GROUND_MARGIN = 0.05
#: The power mode's lap times tried, as factors on its first, while the continuation stalls
#: below the full losses (a longer lap stays on the ground more easily, a shorter one gains more
#: by pumping: the oval's 6.13 s lap stalled at 0.87, its 7.66 s lap reached 1; the paper's
#: track holds 0.48 of the asphalt losses at 7.6 s, 0.80 at 5.5 s); the largest scale over them
#: is the answer.
RETIMES = (1.0, 1.25, 1 / 1.25)
#: Intervals of the continuation (and of the largest loss scale's search) when the settings
#: have more: the settings' N then refines its lap.
COARSE_N = 100
#: The power mode's lap-time steps towards the budget: at most LAP_TIME_STEPS, each changing
#: T by at most MAX_RETIME, until the lap's mean power is within POWER_MATCH of the budget.
LAP_TIME_STEPS = 6
MAX_RETIME = 1.25
POWER_MATCH = 0.05
#: IPOPT's start on the refined lap: a small barrier parameter and bound push keep the
#: interpolated coarse optimum where it is (the defaults, mu 0.1 and a push of 1e-2, move it into
#: the interior first). Measured on the settings' N = 500 from the N = 100 lap, realistic, 300 W
#: (IPOPT iterations, time, T): the oval 1315 it, 351 s, 6.068414016 s -> 151 it, 28 s,
#: 6.068413235 s; the small-loop example 156 it, 25 s, 5.414656 s -> 145 it, 31 s, 5.404716 s.
#: mu_init 1e-6 took the oval 381 iterations, 1e-3 did not converge in 600.
REFINE_START = {
    "ipopt": {"mu_init": 1e-4, **{k: 1e-6 for k in (
        "bound_push", "bound_frac", "slack_bound_push", "slack_bound_frac")}},
}  # fmt: skip
#: Points of the centreline's arc-length quadrature (periodic trapezoid: spectral).
ARC_POINTS = 4096


def scaled(settings: OcpSettings, scale: float) -> OcpSettings:
    """The settings with c_rr and CdA multiplied by ``scale`` (> 0: periodic needs losses)."""
    p = settings.params
    params = Params(**{**p.as_dict(), "c_rr": p.c_rr * scale, "CdA": p.CdA * scale})
    return settings.with_(params=params)


def lap_length(track: Track) -> float:
    """The centreline's length over one lap [m]."""
    s = np.linspace(0.0, track.extent, ARC_POINTS, endpoint=False)
    jet = track.jet(s, 1)
    tangent = jet[:, [layout.jet_c(1, i) for i in range(3)]]
    return float(np.mean(np.linalg.norm(tangent, axis=1)) * track.extent)


def lossless(params: Params) -> Params:
    """The parameters without rolling resistance and air drag."""
    return Params(**{**params.as_dict(), "c_rr": 0.0, "CdA": 0.0})


def lossless_lap(settings: OcpSettings, T: float, backend: str) -> Guess:
    """The passive lap of N steps of T / N without losses, l held at x0's l: periodic, no work."""
    s = settings
    n, params = s.N, lossless(s.params)
    s0, _, l0, _ = s.initial_state
    assert s.target is not None

    def roll(ds0: float) -> FloatArray:
        return simulate((s0, ds0, l0, 0.0), np.zeros(n), T / n, params, backend, s.track).x

    target = s.target

    def miss(ds0: float) -> float:
        try:
            return float(roll(ds0)[-1, 0]) - target
        except FloatingPointError:
            return np.inf

    from scipy.optimize import brentq  # 0.4 s to import: only the periodic problems need it

    guess = s.track.extent / T
    lo, hi = guess / 2, guess * 2
    for _ in range(20):
        if miss(lo) < 0 < miss(hi):
            ds0 = brentq(miss, lo, hi, xtol=1e-13)
            return Guess(roll(ds0), np.zeros(n), T=T)
        lo, hi = lo / 2, hi * 2
    raise NoGuessError(f"periodic: no passive lap takes T = {T:g} s (the guess's start)")


@dataclass
class Continuation:
    """The loss-scale continuation of one problem: where it got and how."""

    settings: OcpSettings  #: the problem at the full losses
    backend: str
    guess: Guess  #: the solution at ``scale`` (at 0: the lossless lap)
    scale: float = 0.0  #: the largest scale solved
    failed: float | None = None  #: the last scale tried above ``scale`` that failed
    step: float = FIRST_STEP
    #: per solve: loss scale, lap time, N, status, iterations, solve time
    log: list[dict] = field(default_factory=list)
    result: OcpResult | None = None  #: the solution at ``scale`` (None at 0)
    say: Say = None
    include_full: bool = False  #: whether advance solves the full problem itself

    def attempt(self, scale: float) -> bool:
        """Solve at ``scale`` from the current guess; on success move there."""
        settings = scaled(self.settings, scale)
        if scale < 1.0:
            settings = settings.with_(max_iter=min(STEP_MAX_ITER, settings.max_iter))
        result = nlp.solve(settings, self.backend, self.guess)
        self.record(scale, result)
        if result.success:
            self.scale, self.result = scale, result
            self.guess = guess_of(result)
            if self.failed is not None and self.failed <= scale:
                self.failed = None  # failed from further away: solved from closer
        else:
            self.failed = scale
        return result.success

    def record(self, scale: float, result: OcpResult) -> None:
        """Log a solve (and say it)."""
        entry = {
            "loss_scale": scale,
            "lap_time_s": result.settings.lap_time,
            "N": result.settings.N,
            "status": result.status,
            "iterations": result.iterations,
            "solve_seconds": result.solve_seconds,
        }
        self.log.append(entry)
        if self.say is not None:
            self.say(
                f"pumptrack: loss scale {scale:.4g}, N = {result.settings.N}: {result.status} in "
                f"{result.iterations} iterations, {result.solve_seconds:.2f} s"
            )

    def advance(self) -> None:
        """Grow the scale towards 1 (the full losses themselves only with ``include_full``)
        until it gets there or the step falls below MIN_SCALE_STEP: after a failure the step
        halves, after a success it grows by GROWTH."""
        while self.scale < 1.0 and self.step >= MIN_SCALE_STEP:
            nxt = min(1.0, self.scale + self.step)
            if nxt >= 1.0 and not self.include_full:
                return
            if self.attempt(nxt):
                self.step *= GROWTH
            else:
                self.step = (nxt - self.scale) / 2


def guess_of(result: OcpResult) -> Guess:
    """A solution as the guess of the next problem (its slacks included)."""
    return Guess(result.x, result.u, T=result.T, aux=result.aux)


def estimated_lap_time(settings: OcpSettings) -> float:
    """T_est of the power mode: EFFICIENCY (c_rr m g v + rho CdA v^3 / 2) = P at v = L / T."""
    p, P = settings.params, settings.power
    assert P is not None
    m = p.m_b + p.m_r

    def excess(v: float) -> float:
        return EFFICIENCY * (p.c_rr * m * p.g_grav * v + 0.5 * p.rho * p.CdA * v**3) - P

    from scipy.optimize import brentq  # as in lossless_lap

    v = brentq(excess, 1e-6, 1e3)
    return lap_length(settings.track) / v


def lowest_normal(settings: OcpSettings, guess: Guess, backend: str) -> float:
    """The smallest N of a lossless lap at its grid points and RK4 stages [N]."""
    s, T = settings, guess.T
    assert T is not None
    t = T / s.N * np.arange(s.N + 1, dtype=np.float64)
    d = derived.evaluate(t, guess.x, guess.u, T / s.N, lossless(s.params), s.track, backend)
    return float(min(d.contact.normal.min(), d.stage_contact.normal.min()))


def on_the_ground(
    settings: OcpSettings, guess: Guess, backend: str, margin: float = 0.0
) -> bool:
    """Whether a lossless lap keeps N >= margin m g at its grid points and RK4 stages."""
    weight = (settings.params.m_b + settings.params.m_r) * settings.params.g_grav
    return lowest_normal(settings, guess, backend) >= margin * weight


#: Finer grids, as multiples of N, on which a no-lap answer checks whether its lossless lap
#: leaves the ground only between the coarse grid's RK4 stages (the oval's 8 s lap: N min
#: -47 N at N = 60, h = 0.133 s; +26 N at N = 80, +55 N at N = 200).
FINER = (2, 4)


def no_lap_reason(settings: OcpSettings, backend: str) -> str:
    """Why the continuation found no lap even at its first loss scale: the lossless passive
    lap leaves the ground (at any grid, or only on this coarse one), or else the bounds."""
    T, n = settings.lap_time, settings.N
    assert T is not None
    low = lowest_normal(settings, lossless_lap(settings, T, backend), backend)
    if low >= 0:
        return "the lap may be out of reach of the l and u bounds or of the rider's limits"
    for factor in FINER:
        fine = settings.with_(intervals=factor * n)
        fine_low = lowest_normal(fine, lossless_lap(fine, T, backend), backend)
        if fine_low >= 0:
            return (
                f"on N = {n} intervals (h = {T / n:.3g} s) the lossless passive lap's RK4 "
                f"stages leave the ground (N down to {low:.0f} N), on {factor * n} they do not "
                f"(N >= {fine_low:.0f} N): the grid is too coarse for this lap, try --N "
                f"{factor * n} or more"
            )
    return (
        f"at {T:.4g} s even the lossless passive lap leaves the ground (N down to {low:.0f} N): "
        "try a longer lap time or --power"
    )


def lap_time_problem(settings: OcpSettings, backend: str) -> OcpSettings:
    """The lap-time problem the continuation solves: itself, or the power mode's at T_est,
    lengthened by 10 % at a time (up to 40 times) until its lossless lap keeps N >=
    GROUND_MARGIN m g."""
    if settings.lap_time is not None:
        return settings
    T = estimated_lap_time(settings)
    sub = settings.with_(power=None, lap_time=T, u_weight=0.0)
    for _ in range(40):
        if on_the_ground(sub, lossless_lap(sub, T, backend), backend, GROUND_MARGIN):
            break
        T *= 1.1
        sub = sub.with_(lap_time=T)
    return sub


def retimed(guess: Guess, T: float) -> Guess:
    """A lap of the same path in s ridden in T: s', l' scaled by T_0 / T, u by its square."""
    assert guess.T is not None
    r = guess.T / T
    x = np.array(guess.x, float)
    x[:, 1] *= r
    x[:, 3] *= r
    return Guess(x, np.asarray(guess.u) * r**2, T=T)


def towards_power(c: Continuation, power: float) -> None:
    """From the continuation's lap at the full losses, lap-time laps towards the one whose mean
    positive power is the budget (within POWER_MATCH; the lap time scaled by (P / budget)^(1/2)
    first, then by the secant in log P over log T, by at most MAX_RETIME a step): the power
    mode's guess. Stops at the first lap time that does not solve."""
    assert c.result is not None and c.settings.lap_time is not None
    T, P = c.settings.lap_time, c.result.objective
    exponent = -2.0  # P ~ T^-2 (rolling ~ v, air ~ v^3)
    for _ in range(LAP_TIME_STEPS):
        if abs(P - power) <= POWER_MATCH * power:
            return
        ratio = float(np.clip((power / P) ** (1 / exponent), 1 / MAX_RETIME, MAX_RETIME))
        sub = c.settings.with_(lap_time=T * ratio)
        capped = sub.with_(max_iter=min(STEP_MAX_ITER, sub.max_iter))
        result = nlp.solve(capped, c.backend, retimed(c.guess, T * ratio))
        c.record(1.0, result)
        if not result.success:
            return
        if result.objective != P:
            exponent = float(np.log(result.objective / P) / np.log(ratio)) or exponent
        c.settings, c.result, c.guess = sub, result, guess_of(result)
        T, P = T * ratio, result.objective


def start(settings: OcpSettings, backend: str, say: Say = None) -> Continuation:
    """The continuation of the settings' lap-time problem, up to just below the full losses (the
    lap-time mode: the full problem is the caller's solve) or at them (the power mode, which
    tries the RETIMES of its lap time while it stalls: the best is returned)."""
    sub = lap_time_problem(settings, backend)
    assert sub.lap_time is not None
    tried = [1.0] if settings.power is None else RETIMES
    log: list[dict] = []
    best: Continuation | None = None
    for factor in tried:
        at = sub.with_(lap_time=sub.lap_time * factor)
        assert at.lap_time is not None
        c = Continuation(at, backend, lossless_lap(at, at.lap_time, backend), say=say, log=log)
        c.include_full = settings.power is not None
        c.advance()
        if best is None or c.scale > best.scale:
            best = c
        if c.scale >= 1.0:
            break
    assert best is not None
    return best


def initial_guess(settings: OcpSettings, backend: str) -> Guess:
    """The periodic problem's guess: the continuation's last lap."""
    return start(settings, backend).guess


@dataclass(frozen=True)
class Outcome:
    """A periodic solve: the lap found (at the full losses, or at the largest scale that holds
    one) and what summary.json says about it."""

    result: OcpResult
    exists: bool  #: a steady lap at the full losses
    continuation: Continuation
    info: dict


def solve(settings: OcpSettings, backend: str = "native", say: Say = None) -> Outcome:
    """The continuation on COARSE_N intervals, then the settings' N from its lap interpolated
    (README, Periodic: 7.4 s against 25.7 s for the continuation on N = 500 itself)."""
    if settings.N <= COARSE_N:
        return _solve(settings, backend, say)
    coarse = _solve(settings.with_(intervals=COARSE_N), backend, say)
    scale = 1.0 if coarse.exists else coarse.continuation.scale
    # no lap at the full losses: the answer's problem (the power mode's: at its lap time)
    fine = settings if coarse.exists else scaled(coarse.continuation.settings, scale)
    fine = fine.with_(intervals=settings.N)
    options = REFINE_START if fine.solver == "ipopt" else None
    result = nlp.solve_from(nlp.build_nlp(fine, backend, solver_options=options),
                            refined(coarse.result, settings.N))  # fmt: skip
    c = coarse.continuation
    c.record(scale, result)
    return Outcome(result, coarse.exists, c, describe(settings, result, coarse.exists, c))


def refined(result: OcpResult, n: int) -> Guess:
    """A solution interpolated onto n intervals of the same T (states linearly, the input held);
    the slacks are filled in from the new grid (Periodic.complete)."""
    on_grid = resample(result.trajectory(), result.T / n * np.arange(n + 1))
    return Guess(on_grid.x, on_grid.u, T=result.T)


def _solve(settings: OcpSettings, backend: str, say: Say) -> Outcome:
    """Continuation, the full problem, and the largest loss scale if that fails."""
    c = start(settings, backend, say)
    stalled = c.step < MIN_SCALE_STEP  # the continuation's bracket is the answer already
    if settings.power is not None and c.scale >= 1.0:
        towards_power(c, settings.power)
    if not stalled and (settings.lap_time is not None or c.scale >= 1.0):
        result = nlp.solve(settings, backend, c.guess)
        c.record(1.0, result)
        if result.success or settings.power is not None:  # the power mode's: a solver failure
            return Outcome(result, result.success, c, describe(settings, result, True, c))
        c.failed = 1.0
    c.include_full = True
    if not stalled:
        c.step = (1.0 - c.scale) / 2
        c.advance()
    if c.result is None:
        why = no_lap_reason(c.settings, backend)
        raise NoGuessError(
            f"periodic: no steady lap found even at {c.failed:.3g} of the losses; {why}"
        )
    return Outcome(c.result, False, c, describe(settings, c.result, False, c))


def describe(settings: OcpSettings, result: OcpResult, exists: bool, c: Continuation) -> dict:
    """summary.json's ``periodic`` entry."""
    x, track = result.x, settings.track
    shift = np.zeros(layout.N_STATE)
    shift[0] = track.extent
    assert result.aux is not None
    power = float(np.sum(result.aux @ np.asarray(STAGE_WEIGHTS)) / result.settings.N)
    info: dict = {
        "mode": periodic_mode(settings),
        "power_W": settings.power,
        "lap_time_s": settings.lap_time,
        "exists": exists,
        "loss_scale": 1.0 if exists else c.scale,
        "lap_length_m": lap_length(track),
        #: the slacks' quadrature W+ / T (the NLP's; mean_power_W is derived's replay of it)
        "mean_power_slack_W": power,
        #: None without a budget in the lap's problem (lap-time mode, or no lap: the answer's
        #: lap is a lap-time lap)
        "power_budget_active": (
            None
            if settings.power is None or not exists
            else bool(power >= settings.power * (1 - 1e-6))
        ),
        "entry_state": x[0].tolist(),
        "periodicity_error": float(np.max(np.abs(x[-1] - x[0] - shift))),
        "continuation": c.log,
        "iterations_total": int(sum(e["iterations"] for e in c.log)),
        "solve_seconds_total": float(sum(e["solve_seconds"] for e in c.log)),
    }
    if not exists:
        info["max_loss_scale"] = c.scale
        info["max_loss_scale_bracket"] = [c.scale, c.failed]
        info["max_loss_scale_at_lap_time_s"] = c.settings.lap_time
    return info

"""What each objective puts into the multiple-shooting NLP: cost, steps, end constraints, guess.

- ``distance`` (the paper's): fixed T = N h, ``J = h sum_k [q^T (x_k + x_{k+1}) / 2 + u_k^2]``
  (trapezoidal in the states, exact in u).
- ``min-time``: T free, ``h = T / N``, reach ``s_N = s_target``, ``J = T + w_u h sum_k u_k^2``
  (``w_u int u^2 dt``, exact for piecewise-constant u).
- ``laps``: ``min-time`` to K laps of a closed track.
- ``periodic``: a steady lap, the state at T the state at 0 shifted by one lap
  (:mod:`pumptrack.periodic`, a subclass of :class:`FreeTime` with power slacks as auxiliary
  controls and, for fatrop, the entry state and the positive work carried along the stages).

A free-time objective's only stage parameter is T (``n_p = 1``); :mod:`pumptrack.shooting`
carries it from stage to stage for fatrop or keeps one T for IPOPT.

The initial guess of a free-time problem is the passive roll-out (u = 0) from x0 over N steps of
T0 / N, T0 chosen so that it ends on the target: a point that satisfies every constraint (zero
defects, the bounds, the end) from which the interior-point method only has to improve T. Only
when the passive bike never gets there is it the continuation from the distance optimum over the
settings' T, cut where it reaches the target (measured: README, "Lap time").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from pumptrack import layout, passive
from pumptrack.arrays import FloatArray
from pumptrack.simulate import simulate

if TYPE_CHECKING:
    from pumptrack.ocp import OcpSettings
    from pumptrack.shooting import Stages

KINDS = ("distance", "min-time", "laps", "periodic")
FREE_TIME = ("min-time", "laps", "periodic")
#: Shooting intervals of a free-time problem unless --N says otherwise (laps: this many per lap).
DEFAULT_N = 500
#: The shortest step a free-time problem may take [s] (a lower bound on T / N, keeping T > 0).
MIN_STEP = 1e-4
#: How long the passive guess may roll before it counts as never reaching the target [s], and
#: how much of it is rolled out at a time.
PASSIVE_GUESS_HORIZON = 120.0
PASSIVE_GUESS_CHUNK = 5.0
#: Tolerance of T0, the passive N-step roll-out's time to the target [s].
ROOT_TOL = 1e-12


@dataclass(frozen=True)
class Guess:
    """An initial point: states (N+1, 4), inputs (N,), the solver's multipliers (optional) and,
    for free time, the horizon T [s]."""

    x: FloatArray
    u: FloatArray
    lam_x: FloatArray | None = None  #: bound multipliers of the decision vector
    lam_g: FloatArray | None = None  #: multipliers of the constraints
    T: float | None = None  #: the guess's horizon (free time)
    aux: FloatArray | None = None  #: the objective's auxiliary controls (N, n_a), if it has any


class NoGuessError(ValueError):
    """No initial guess reaches a free-time problem's target (reported in one line)."""


def default_target(settings: OcpSettings) -> float:
    """One lap from the start on a closed track (K laps for ``laps``), the end on an open one."""
    track, s0 = settings.track, settings.initial_state[0]
    if settings.objective == "laps":
        return s0 + (settings.laps or 1) * track.extent
    return s0 + track.extent if track.closed else track.extent


@dataclass(frozen=True)
class Objective:
    """The distance objective; the base of the others."""

    settings: OcpSettings
    n_p = 0  #: stage parameters (carried from stage to stage in fatrop's order)
    n_a = 0  #: auxiliary controls per interval (shooting.Stages.A)
    needs_path = False  #: True: its rows read the path quantities even without limits

    def carried(self, st: Stages) -> ca.MX | None:
        """What each stage parameter passes to the next stage (fatrop; n_p x N), None: itself."""
        return None

    def path_rows(self, st: Stages, q: dict[str, ca.MX]) -> list[tuple[ca.MX, float, float]]:
        """The objective's own rows on each interval (path_constraints.limit_rows' form)."""
        return []

    def auxiliary_bounds(self) -> tuple[FloatArray, FloatArray]:
        """Bounds of the auxiliary controls (n_a each)."""
        return np.zeros(0), np.zeros(0)

    def stage_parameters(self, guess: Guess) -> FloatArray:
        """The stage parameters of a guess, (n_p,) or per stage (N+1, n_p)."""
        T = guess.T if guess.T is not None else self.settings.T
        return np.array([T] if self.n_p else [], float)

    def complete(self, guess: Guess, backend: str) -> Guess:
        """A guess with whatever the objective adds to the states and inputs filled in."""
        return guess

    def steps(self, st: Stages) -> ca.MX | None:
        """The steps (1 x N) of a free-time problem; None: the fixed h."""
        return None

    def cost(self, st: Stages) -> ca.MX:
        """The paper's J: trapezoidal in the states, exact in u."""
        s = self.settings
        n = st.n
        q = ca.DM(s.q)
        X, U = st.X, st.U
        return s.h * (ca.sum2(ca.mtimes(q.T, (X[:, :n] + X[:, 1:]) / 2)) + ca.sumsqr(U))

    def end(self, st: Stages) -> tuple[ca.MX, FloatArray, FloatArray] | None:
        """Constraints on the last stage (lower <= g <= upper), or None."""
        return None

    def parameter_bounds(self) -> tuple[FloatArray, FloatArray]:
        """Bounds of the stage parameters."""
        return np.zeros(0), np.zeros(0)

    def fixed_start(self) -> tuple[bool, ...]:
        """Which entries of x_0 are fixed to x0 (all of them: the paper's start)."""
        return (True,) * layout.N_STATE

    def guess(self, backend: str) -> Guess:
        """The paper's initial guess: the u = 0 roll-out from x0 over N steps of h."""
        s = self.settings
        u = np.zeros(s.N)
        traj = simulate(s.initial_state, u, s.h, s.params, backend, s.track)
        return Guess(traj.x, u)


@dataclass(frozen=True)
class FreeTime(Objective):
    """min-time (and laps): T free, reach the target, minimise T + w_u int u^2 dt."""

    n_p = 1  # T

    def steps(self, st: Stages) -> ca.MX:
        """h = T / N on every interval (T from each stage's copy for fatrop)."""
        return st.P[0, : st.n] / st.n

    def cost(self, st: Stages) -> ca.MX:
        """T + w_u h sum_k u_k^2."""
        h = self.steps(st)
        return st.P[0, 0] + self.settings.u_weight * ca.sum2(h * st.U**2)

    def end(self, st: Stages) -> tuple[ca.MX, FloatArray, FloatArray]:
        target = np.array([self.settings.target])
        return st.X[0, st.n], target, target

    def parameter_bounds(self) -> tuple[FloatArray, FloatArray]:
        return np.array([MIN_STEP * self.settings.N]), np.array([np.inf])

    def guess(self, backend: str) -> Guess:
        """The passive roll-out ending on the target; else continuation from distance."""
        s = self.settings
        T0 = passive_time(s, backend)
        if T0 is not None:
            u = np.zeros(s.N)
            traj = simulate(s.initial_state, u, T0 / s.N, s.params, backend, s.track)
            return Guess(traj.x, u, T=T0)
        return continuation_guess(s, backend)


def _target(s: OcpSettings) -> float:
    """A free-time problem's target (OcpSettings resolves it for them)."""
    assert s.target is not None, "free-time settings have their target resolved"
    return s.target


def passive_time(settings: OcpSettings, backend: str) -> float | None:
    """T0 such that N RK4 steps of T0 / N with u = 0 from x0 end on the target; None if the
    passive bike does not get there within PASSIVE_GUESS_HORIZON."""
    s, target = settings, _target(settings)
    T = _passive_arrival(s, backend)
    if T is None:
        return None

    def miss(T: float) -> float:
        end = simulate(s.initial_state, np.zeros(s.N), T / s.N, s.params, backend, s.track)
        return float(end.x[-1, 0]) - target

    from scipy.optimize import brentq  # 0.4 s to import: only free-time problems need it

    # s_N grows with T (the bike moves forward until it arrives): bracket, then Brent
    lo, hi = T, T
    while miss(lo) > 0:
        lo /= 1.25
    while miss(hi) < 0:
        hi *= 1.25
        if hi > 2 * PASSIVE_GUESS_HORIZON:  # the coarser N-step roll-out never gets there
            return None
    return float(brentq(miss, lo, hi, xtol=ROOT_TOL, rtol=4 * np.finfo(float).eps))


def _passive_arrival(s: OcpSettings, backend: str) -> float | None:
    """When the u = 0 roll-out from x0 (steps of the settings' h) reaches the target, rolled
    out PASSIVE_GUESS_CHUNK at a time up to PASSIVE_GUESS_HORIZON; None if it does not."""
    n = int(np.ceil(PASSIVE_GUESS_CHUNK / s.h))
    start, t0 = np.asarray(s.initial_state, float), 0.0
    while t0 < PASSIVE_GUESS_HORIZON:
        roll = simulate(start, np.zeros(n), s.h, s.params, backend, s.track)
        arrival = passive.time_to_reach(roll, _target(s))
        if arrival is not None:
            return t0 + arrival
        start, t0 = roll.x[-1], t0 + float(roll.t[-1])
    return None


def continuation_guess(settings: OcpSettings, backend: str) -> Guess:
    """The distance optimum over the settings' T, up to where it reaches the target, on the
    free-time grid; NoGuessError when it does not get there either."""
    from pumptrack.ocp import solve  # ocp builds on this module

    s = settings
    distance = s.with_(
        objective="distance", target=None, laps=None, intervals=None, u_weight=0.0, solver="ipopt"
    )
    result = solve(distance, backend=backend)
    target = _target(s)
    t_end = passive.time_to_reach(result.trajectory(), target) if result.success else None
    if t_end is None:
        reached = float(np.max(result.x[:, 0]))
        raise NoGuessError(
            f"{s.objective}: no initial guess reaches the target {s.track.coordinate} = "
            f"{target:.6g}: the passive bike does not get there within "
            f"{PASSIVE_GUESS_HORIZON:g} s, nor does the distance optimum over T = {s.T:g} s "
            f"(it reaches {reached:.6g}); the target may be out of reach from x0 = "
            f"{list(s.initial_state)}"
        )
    grid = np.linspace(0.0, t_end, s.N + 1)
    x = np.stack([np.interp(grid, result.t, result.x[:, i]) for i in range(4)], axis=1)
    u = np.interp(grid[:-1], result.t[:-1], result.u)
    return Guess(x, u, T=t_end)


def for_settings(settings: OcpSettings) -> Objective:
    """The objective of the settings."""
    if settings.objective == "periodic":
        from pumptrack.periodic import Periodic  # periodic builds on this module

        return Periodic(settings)
    return FreeTime(settings) if settings.objective in FREE_TIME else Objective(settings)

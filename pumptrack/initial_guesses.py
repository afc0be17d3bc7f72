"""Where a solve starts: each objective's initial guess, found by rolling out or by solving
cheaper problems (so above the transcription).

- distance: the paper's, the u = 0 roll-out from x0 over N steps of h;
- free time: the passive roll-out (u = 0) from x0 over N steps of T0 / N, T0 chosen so that it
  ends on the target: a point that satisfies every constraint (zero defects, the bounds, the
  end) from which the interior-point method only has to improve T. When the passive bike
  never gets there, a rider pumping by the coach's rule (:mod:`pumptrack.pumped_rollout`) up
  to the target; when that rider does not get there either, the continuation from the
  distance optimum over the settings' T, cut where it reaches the target;
- periodic: the continuation in the loss scale (:mod:`pumptrack.steady`).
"""

from __future__ import annotations

import numpy as np

from pumptrack import nlp, steady
from pumptrack.guess import Guess, NoGuessError
from pumptrack.problem import OcpSettings
from pumptrack.pumped_rollout import pumped
from pumptrack.rollout import simulate
from pumptrack.trajectory import Trajectory, resample, time_to_reach

#: How long the passive guess may roll before it counts as never reaching the target [s], and
#: how much of it is rolled out at a time.
PASSIVE_GUESS_HORIZON = 120.0
PASSIVE_GUESS_CHUNK = 5.0
#: Tolerance of T0, the passive N-step roll-out's time to the target [s].
ROOT_TOL = 1e-12


def initial_guess(settings: OcpSettings, backend: str = "native") -> Guess:
    """The initial guess of the settings' objective (the module's docstring: which and why)."""
    if settings.objective == "periodic":
        return steady.initial_guess(settings, backend)
    if settings.free_time:
        return free_time_guess(settings, backend)
    return passive_guess(settings, backend)


def passive_guess(settings: OcpSettings, backend: str = "native") -> Guess:
    """The paper's initial guess: the u = 0 roll-out from x0 over N steps of h."""
    s = settings
    u = np.zeros(s.N)
    traj = simulate(s.initial_state, u, s.h, s.params, backend, s.track)
    return Guess(traj.x, u)


def free_time_guess(settings: OcpSettings, backend: str) -> Guess:
    """The passive roll-out ending on the target; else the continuation from distance."""
    s = settings
    T0 = passive_time(s, backend)
    if T0 is not None:
        u = np.zeros(s.N)
        traj = simulate(s.initial_state, u, T0 / s.N, s.params, backend, s.track)
        return Guess(traj.x, u, T=T0)
    ride = pumped(s.initial_state, _target(s), s.h, PASSIVE_GUESS_HORIZON, s.params, s.track,
                  s.l_bounds, s.u_bounds, backend)  # fmt: skip
    if ride is not None:
        return _up_to_target(ride, s)
    return continuation_guess(s, backend)


def _up_to_target(ride: Trajectory, s: OcpSettings) -> Guess:
    """A ride that reaches the target as a free-time guess: on the N-interval grid up to the
    time it gets there, which is the guess's T."""
    t_end = time_to_reach(ride, _target(s))
    assert t_end is not None, "the ride reaches the target"
    on_grid = resample(ride, np.linspace(0.0, t_end, s.N + 1))
    return Guess(on_grid.x, on_grid.u, T=t_end)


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
        arrival = time_to_reach(roll, _target(s))
        if arrival is not None:
            return t0 + arrival
        start, t0 = roll.x[-1], t0 + float(roll.t[-1])
    return None


def continuation_guess(settings: OcpSettings, backend: str) -> Guess:
    """The distance optimum over the settings' T, up to where it reaches the target, on the
    free-time grid; NoGuessError when it does not get there either."""
    s = settings
    distance = s.with_(
        objective="distance", target=None, laps=None, intervals=None, u_weight=0.0, solver="ipopt"
    )
    result = nlp.solve(distance, backend, passive_guess(distance, backend))
    target = _target(s)
    t_end = time_to_reach(result.trajectory(), target) if result.success else None
    if t_end is None:
        reached = float(np.max(result.x[:, 0]))
        raise NoGuessError(
            f"{s.objective}: no initial guess reaches the target {s.track.coordinate} = "
            f"{target:.6g}: the passive bike does not get there within "
            f"{PASSIVE_GUESS_HORIZON:g} s, nor does a rider pumping by the coach's rule, nor the "
            f"distance optimum over T = {s.T:g} s "
            f"(it reaches {reached:.6g}); the target may be out of reach from x0 = "
            f"{list(s.initial_state)}"
        )
    return _up_to_target(result.trajectory(), s)

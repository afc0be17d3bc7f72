"""A roll-out of a rider who pumps by the coach's rule, to reach a target the passive bike
cannot: an initial guess for free-time problems (:mod:`pumptrack.initial_guesses`).

The rule, applied while the bike moves forward: extend (towards the top of the link's range)
where the ground pushes harder than the weight, compress (towards the bottom) where it pushes
less. Extending against a large normal force and compressing under a small one does net
positive work on the bike, as on a swing; it is the guide's "extend in the troughs and
through the berm, compress over the crests". While the bike rolls back the link is held
(only l' damped): pumping then would add the energy to the backward swing, and on rollers it
carries the bike over the crest behind it. The link follows the phase's end of the range by
a PD law within the input bounds.

Measured on the rollers from 2 m/s (a 0.4 m roller ahead, 2 J/kg of kinetic energy against
3.9 J/kg to climb it): the passive bike and the distance optimum over 3 s stop short of the
first crest; this rider rocks in the first trough and reaches the end (18.85 m) in 27.7 s of
roll-out (0.5 s to compute), from which the realistic min-time solve converges to 20.05 s
(291 IPOPT iterations).
"""

from __future__ import annotations

import numpy as np

from pumptrack import dynamics
from pumptrack.params import Params
from pumptrack.rollout import simulate
from pumptrack.tracks import Track
from pumptrack.trajectory import Trajectory

#: The PD law l'' = KP (l_end - l) - KD l' [1/s^2, 1/s]: about critically damped (natural
#: frequency 6.3 rad/s), a compression or an extension over the range in about half a second,
#: the rhythm of rollers ridden at 3 to 6 m/s.
KP, KD = 40.0, 12.0


def pumped(
    x0: tuple[float, float, float, float],
    target: float,
    h: float,
    horizon: float,
    params: Params,
    track: Track,
    l_bounds: tuple[float, float],
    u_bounds: tuple[float, float],
    backend: str = "native",
) -> Trajectory | None:
    """The pumping rider's roll-out from x0 in steps of h [s] until s reaches ``target``
    (the last step the one that gets there), or None if it does not within ``horizon`` [s]."""
    weight = (params.m_b + params.m_r) * params.g_grav
    x = np.asarray(x0, dtype=float)
    states, inputs = [x], []
    for _ in range(int(np.ceil(horizon / h))):
        if x[1] > 0.0:
            normal = float(dynamics.contact(x, 0.0, params, backend, track).normal)
            end = l_bounds[1] if normal > weight else l_bounds[0]
            u = KP * (end - x[2]) - KD * x[3]
        else:
            u = -KD * x[3]
        u = float(np.clip(u, *u_bounds))
        x = simulate(x, [u], h, params, backend, track).x[-1]
        states.append(x)
        inputs.append(u)
        if x[0] >= target:
            t = h * np.arange(len(states), dtype=np.float64)
            return Trajectory(t=t, x=np.array(states), u=np.array(inputs))
    return None

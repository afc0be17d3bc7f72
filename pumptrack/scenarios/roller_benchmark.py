"""The roller benchmark of Golembiewski & Faulwasser 2024 (arXiv 2412.15810), with jumps.

The follow-up rides rollers ``h(x) = 0.2 - 0.2 cos 2x`` m (the built-in track ``rollers`` with
its default A = 0.2 m, k = 2 /m) with a bike of 15 kg, a rider of 75 kg and g = 9.81 m/s^2 from
``x0 = (0, 22/3.6 m/s, 0.4368 m, 0)`` to the target x = 2 pi, the rider vertical, inelastic
landings. Its link bounds are the paper's measured ones to five digits; its input is the force
between bike and rider, bounded by the paper's l'' bounds times the reduced mass
``m_b m_r / (m_b + m_r)`` (their code, OptCon/PumpTrackOC, ``pump_sim_nosnoc.m``): in flight
that force gives exactly ``l'' = F (m_b + m_r) / (m_b m_r)``, so the bounds are the same bounds
on u = l'' [m/s^2] as here.
"""

from __future__ import annotations

import math

import numpy as np

from pumptrack import layout
from pumptrack.options import SIMULATE, SOLVE
from pumptrack.params import Params
from pumptrack.scenario import Scenario
from pumptrack.tracks import Track

NAME = "roller-benchmark"
SOURCE = (
    "Golembiewski & Faulwasser 2024, Tutorial Problems for Nonsmooth Dynamics and Optimal "
    "Control, arXiv 2412.15810 (code: github.com/OptCon/PumpTrackOC)"
)
TRACK = "rollers"
PARAMS = Params(m_b=15.0, m_r=75.0, g_grav=9.81)
X0 = (0.0, 22 / 3.6, 0.4368, 0.0)
TARGET = 2 * math.pi
RESTITUTION = 0.0
#: The follow-up's bounds: l [m] and u = l'' [m/s^2] (its force bounds over the reduced mass).
L_BOUNDS = (0.27803, 0.59559)
U_BOUNDS = (-8.66, 30.15)


def reduced_mass(params: Params = PARAMS) -> float:
    """m_b m_r / (m_b + m_r) [kg]: the follow-up's input force is this times l''."""
    return params.m_b * params.m_r / (params.m_b + params.m_r)


def profile(x: np.ndarray) -> np.ndarray:
    """The follow-up's rollers h(x) = 0.2 - 0.2 cos 2x [m]."""
    return 0.2 - 0.2 * np.cos(2 * np.asarray(x))


def matches(track: Track, points: int = 1001) -> bool:
    """True when the track's line is (x, 0, h(x)) with the rider vertical, to rounding."""
    x = np.linspace(0.0, min(track.extent, TARGET + 1.0), points)
    jet = track.jet(x, 1, "python")
    line = np.column_stack([x, np.zeros_like(x), profile(x)])
    vertical = np.tile([0.0, 0.0, 1.0], (points, 1))
    rider = jet[:, layout.jet_n(0, 0) : layout.jet_n(0, 0) + 3]
    return bool(np.allclose(jet[:, :3], line, atol=1e-14) and np.allclose(rider, vertical))


def settings() -> dict:
    """What the scenario sets, for the command line's defaults and summary.json."""
    return {
        "name": NAME,
        "source": SOURCE,
        "track": TRACK,
        "params": PARAMS.as_dict(),
        "x0": list(X0),
        "target": TARGET,
        "e": RESTITUTION,
        "l_bounds": list(L_BOUNDS),
        "u_bounds": list(U_BOUNDS),
        "force_bounds_N": [b * reduced_mass() for b in U_BOUNDS],
    }


def solve_options() -> dict:
    """The scenario as ``pumptrack.solve`` options (defaults the command line overrides)."""
    return {
        "track": TRACK,
        "m_b": PARAMS.m_b,
        "m_r": PARAMS.m_r,
        "g_grav": PARAMS.g_grav,
        "x0": list(X0),
        "l_bounds": list(L_BOUNDS),
        "u_bounds": list(U_BOUNDS),
        "target": TARGET,
        "objective": "min-time",
        "ideal": True,  # the follow-up's model: the ground may pull, no losses, no human limits
    }


class RollerBenchmark(Scenario):
    """The follow-up's problem as ``--scenario roller-benchmark``."""

    name = NAME

    def options(self, command: str) -> dict:
        """solve's: the problem (track, masses, g, x0, bounds, target, min-time); simulate's:
        the track, masses, g, x0, target and restitution."""
        if command == SOLVE:
            return solve_options()
        if command == SIMULATE:
            masses = {k: getattr(PARAMS, k) for k in ("m_b", "m_r", "g_grav")}
            return {"track": TRACK, **masses, "x0": list(X0), "target": TARGET, "e": RESTITUTION}
        return {}

    def record(self) -> dict:
        return settings()

"""The OCP's contact and power constraints, enforced at every RK4 stage of every interval.

- no lift-off: ``N >= N_min`` (the ground only pushes);
- grip: ``sqrt(T^2 + S^2 + eps^2) - eps <= mu N`` with ``N >= 0`` and eps = GRIP_SMOOTHING
  (the friction cone, smooth where the friction is zero, and exceeded by less than eps
  newtons where the ground carries almost nothing);
- rider power: ``P_link <= P_max``;
- the rider's force-velocity profile: ``F_link + (F0 / v0) l' <= F0`` (the push along the link
  ``F_link = F_r . n`` at most ``F0 (1 - l' / v0)``) and ``F_link >= -pull`` (the arms).

They hold at the four stage points of each RK4 step, not only at the grid points: an optimiser
exploits sampling (a bang-bang input can meet a limit at the nodes and break it in between),
and the stages are where the integrator itself evaluates the dynamics. The stage states are
``w_1 = x_k``, ``w_2 = x_k + h/2 k_1``, ``w_3 = x_k + h/2 k_2``, ``w_4 = x_k + h k_3`` with
``k_i = f(w_i, u_k)``; one native call per interval gives the quantities at all four with exact
derivatives (:func:`pumptrack.casadi_model.path_step`).
"""

from __future__ import annotations

import math

import casadi as ca

from pumptrack import layout
from pumptrack.integrator import STAGE_OFFSETS
from pumptrack.limits import PathLimits
from pumptrack.phase_functions import FLIGHT_QUANTITIES

N_STAGES = len(STAGE_OFFSETS)
#: The grip row's smoothing eps [N]: sqrt(T^2 + S^2) <= mu N + eps. The squared cone
#: T^2 + S^2 <= mu^2 N^2 has a zero gradient where N = T = S = 0, which is where the ground
#: only pushing binds over every crest (and T = S = 0 on a straight): the constraint
#: qualification fails and IPOPT crawls. Measured (IPOPT iterations, squared -> eps = 0.03 N):
#: the rollers' realistic min-time 1182 -> 116; the oval's min-time at grip 0.8, N >= 0 and
#: asphalt 952 -> 126; the small-loop example's realistic min-time 280 -> 235. Smaller eps
#: curves the row sharply at zero friction: 1e-3 N stalled on the small loop (600 iterations,
#: defect 0.16); 1 N converged but moved the oval's T by 1.6 ms (0.03 N: 47 us).
GRIP_SMOOTHING = 0.03


def flight_quantities(limits: PathLimits) -> tuple[str, ...]:
    """The flight quantities (phase_functions.FLIGHT_QUANTITIES) the limits read in flight
    (none: a limit that is off costs nothing)."""
    wanted = {
        "P_link": limits.max_power is not None or limits.fatigue,  # the W' balance reads it
        "F_link": limits.push_force is not None or limits.pull_force is not None,
        "v_link": limits.push_force is not None,
    }
    return tuple(name for name in FLIGHT_QUANTITIES if wanted[name])


def stage_quantities(
    path_step: ca.Function, X: ca.MX, U: ca.MX, steps: ca.MX | None = None
) -> dict[str, ca.MX]:
    """The path quantities (layout.PATH_QUANTITIES) at the four RK4 stages of every interval,
    each 4 x N (row: stage, column k: interval k), from one mapped native call.

    ``path_step``: (x, u) -> the path quantities at the four stages (casadi_model.path_step), or
    (x, u, dt) -> them with ``steps`` the 1 x N steps of a free-time problem.
    """
    n = U.shape[1]
    mapped = path_step.map(n)
    Q = mapped(X[:, :n], U) if steps is None else mapped(X[:, :n], U, steps)
    n_q = len(layout.PATH_QUANTITIES)
    return {
        name: Q[[n_q * stage + i for stage in range(N_STAGES)], :]
        for i, name in enumerate(layout.PATH_QUANTITIES)
    }


def limit_rows(
    limits: PathLimits, row: dict[str, ca.MX] | None
) -> list[tuple[ca.MX, float, float]]:
    """The active limits as (expression, lower, upper) from the :func:`stage_quantities`: each
    expression 4 x N, the four stages of every interval (column k: interval k), the same bounds
    throughout (an objective's own rows read the quantities too)."""
    if not limits.active or row is None:
        return []
    parts: list[tuple[ca.MX, float, float]] = []
    if limits.normal_floor is not None:
        parts.append((row["N"], limits.normal_floor, math.inf))
    if limits.grip is not None:
        eps = GRIP_SMOOTHING
        friction = ca.sqrt(row["T"] ** 2 + row["S"] ** 2 + eps**2) - eps
        parts.append((friction - limits.grip * row["N"], -math.inf, 0.0))
    if limits.max_power is not None:
        parts.append((row["P_link"], -math.inf, limits.max_power))
    if limits.push_force is not None and limits.push_speed is not None:
        slope = limits.push_force / limits.push_speed
        parts.append((row["F_link"] + slope * row["v_link"], -math.inf, limits.push_force))
    if limits.pull_force is not None:
        parts.append((row["F_link"], -limits.pull_force, math.inf))
    return parts

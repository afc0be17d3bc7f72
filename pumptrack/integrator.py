"""The classical fourth-order Runge-Kutta step, written once for NumPy arrays and CasADi SX, and
its tableau, the one home of the stages for Python, CasADi and C (the native step reads
:data:`STAGE_OFFSETS` and :data:`STAGE_WEIGHTS` from generated/pumptrack_layout.h)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Protocol, Self, TypeVar

#: The step's tableau: stage offsets (fractions of h; each stage's state is x + offset h k_prev)
#: and output weights. Stage quadratures (pumptrack.derived) and stage constraints
#: (pumptrack.path_constraints) read them from here.
STAGE_OFFSETS = (0.0, 0.5, 0.5, 1.0)
STAGE_WEIGHTS = (1 / 6, 1 / 3, 1 / 3, 1 / 6)


class Vector(Protocol):
    """What a state must support: a NumPy array or a CasADi SX/MX column."""

    def __add__(self, other: Self, /) -> Self: ...
    def __rmul__(self, other: float, /) -> Self: ...


V = TypeVar("V", bound=Vector)
U = TypeVar("U")


def stages(f: Callable[[V, U], V], x: V, u: U, h: float | Any) -> tuple[list[V], list[V]]:
    """The step's stage states ``w_j = x + c_j h k_{j-1}`` (w_1 = x) and slopes
    ``k_j = f(w_j, u)``: where the stage quadratures and the stage constraints are evaluated
    (the next state is ``x + h sum_j b_j k_j``)."""
    states: list[V] = []
    slopes: list[V] = []
    for offset in STAGE_OFFSETS:
        w = x if not slopes else x + offset * h * slopes[-1]
        states.append(w)
        slopes.append(f(w, u))
    return states, slopes


def rk4_step(f: Callable[[V, U], V], x: V, u: U, h: float | Any) -> V:
    """x(t + h) of x' = f(x, u) with u held constant over the step (the paper's integrator);
    h a number, or a CasADi symbol for a step of free size."""
    k1 = f(x, u)
    k2 = f(x + h / 2 * k1, u)
    k3 = f(x + h / 2 * k2, u)
    k4 = f(x + h * k3, u)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)

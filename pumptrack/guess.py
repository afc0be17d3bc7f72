"""An initial point of the OCP: what a solve starts from (a roll-out, a warm start, another
problem's solution), independent of how the NLP packs it."""

from __future__ import annotations

from dataclasses import dataclass

from pumptrack.arrays import FloatArray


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

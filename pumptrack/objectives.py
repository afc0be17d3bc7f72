"""What each objective puts into the multiple-shooting NLP: cost, steps, end constraints.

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

Each objective's initial guess is a strategy above the transcription
(:mod:`pumptrack.initial_guesses`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.guess import Guess
from pumptrack.problem import MIN_STEP, OcpSettings
from pumptrack.shooting import Stages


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
        X, U = st.X, st.u_rider
        q = ca.DM([*s.q, *[0.0] * (X.shape[0] - len(s.q))])  # a free line's states weigh nothing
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
        return st.P[0, 0] + self.settings.u_weight * ca.sum2(h * st.u_rider**2)

    def end(self, st: Stages) -> tuple[ca.MX, FloatArray, FloatArray]:
        target = np.array([self.settings.target])
        return st.X[0, st.n], target, target

    def parameter_bounds(self) -> tuple[FloatArray, FloatArray]:
        return np.array([MIN_STEP * self.settings.N]), np.array([np.inf])

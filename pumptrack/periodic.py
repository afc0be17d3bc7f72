"""The periodic objective: a steady lap, the state at T the state at 0 shifted by one lap.

::

    --power P:     min T                      s.t.  W+ / T <= P
    --lap-time T:  min W+ / T  (T fixed)
    both s.t.  x_N = x_0 + (lap, 0, 0, 0),  s_0 fixed, s'_0 l_0 l'_0 free,  N >= 0 at every
               RK4 stage,  the dynamics with losses, the l and u bounds

``W+`` is the positive link work, an exact quadrature over the integrator's stages: the
non-smooth ``max(P_link, 0)`` is replaced by slacks ``sigma_kj >= P_link(w_kj)``,
``sigma_kj >= 0`` at the four RK4 stages of every interval (auxiliary controls of the NLP;
``pt_path_dt`` gives P_link there with exact derivatives), and
``W+ = sum_k h sum_j b_j sigma_kj`` with the RK4 weights b, so ``W+ / T = sum b.sigma / N``
(linear in the slacks). At the optimum each slack is ``max(P_link, 0)``: the cost (or, in the
power mode, the binding budget) pushes it down. For fatrop, whose Riccati recursion couples
consecutive stages only, the entry state (s'_0, l_0, l'_0) and the running mean positive power
ride along the stages as parameters (copied at stage 0, summed up after), IPOPT reads x_0 and
the sum directly.

Lossless periodic problems are refused (no work is needed to keep speed: ill-posed), and so are
open tracks. The guess is a continuation in the loss scale (a factor on c_rr and CdA,
:mod:`pumptrack.steady`): at scale 0 the passive lap with l held at l_0 is periodic and needs no
work, an exact optimum.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pumptrack import derived, layout
from pumptrack.arrays import FloatArray
from pumptrack.guess import Guess
from pumptrack.integrator import STAGE_WEIGHTS
from pumptrack.objectives import FreeTime
from pumptrack.problem import MIN_STEP
from pumptrack.shooting import Stages

N_STAGES = len(STAGE_WEIGHTS)
#: fatrop's stage parameters: T, the entry state's s', l, l' (copied on from stage 0), and the
#: mean positive link power summed up to the stage.
P_T, P_ENTRY, P_WORK = 0, slice(1, layout.N_STATE), layout.N_STATE


def _weights() -> ca.DM:
    return ca.DM(STAGE_WEIGHTS)


@dataclass(frozen=True)
class Periodic(FreeTime):
    """A steady lap: the module docstring's problem."""

    n_a = N_STAGES  # the power slacks sigma at the four RK4 stages
    needs_path = True

    @property
    def n_p(self) -> int:  # type: ignore[override]
        """T; for fatrop also the carried entry state and mean positive power."""
        return layout.N_STATE + 1 if self.settings.solver == "fatrop" else 1

    def mean_power(self, st: Stages) -> ca.MX:
        """W+ / T = sum_k sum_j b_j sigma_kj / N [W]."""
        return ca.sum2(ca.mtimes(_weights().T, st.A)) / st.n

    def cost(self, st: Stages) -> ca.MX:
        """The lap-time mode: the mean positive power; the power mode: T + w_u int u^2 dt."""
        if self.settings.lap_time is not None:
            return self.mean_power(st)
        return super().cost(st)

    def carried(self, st: Stages) -> ca.MX | None:
        """fatrop: T itself, x_0's (s', l, l') copied on at stage 0, the power summed up."""
        if not st.stagewise:
            return None
        n, P = st.n, st.P
        entry = ca.horzcat(st.X[1:, 0], P[P_ENTRY, 1:n])
        work = P[P_WORK, :n] + ca.mtimes(_weights().T, st.A) / n
        return ca.vertcat(P[P_T, :n], entry, work)

    def path_rows(self, st: Stages, q: dict[str, ca.MX]) -> list[tuple[ca.MX, float, float]]:
        """sigma - P_link >= 0 at every stage (sigma >= 0 is a bound)."""
        return [(st.A - q["P_link"], 0.0, math.inf)]

    def end(self, st: Stages) -> tuple[ca.MX, FloatArray, FloatArray]:
        """x_N = x_0 + (lap, 0, 0, 0) (s_N on the target, s_0 being fixed); the power budget."""
        n, s = st.n, self.settings
        assert s.target is not None
        if st.stagewise:
            rows = [st.X[0, n] - s.target, st.X[1:, n] - st.P[P_ENTRY, n]]
            power = st.P[P_WORK, n]
        else:
            rows = [st.X[0, n] - s.target, st.X[1:, n] - st.X[1:, 0]]
            power = self.mean_power(st)
        lo, hi = np.zeros(layout.N_STATE), np.zeros(layout.N_STATE)
        if s.power is not None:
            rows.append(power)
            lo, hi = np.append(lo, -np.inf), np.append(hi, s.power)
        return ca.vertcat(*rows), lo, hi

    def parameter_bounds(self) -> tuple[FloatArray, FloatArray]:
        """T: fixed to the lap time, or at least N MIN_STEP; fatrop's carried parameters start
        at 0 (stage 0's copy is not used: the gap to stage 1 copies x_0)."""
        s = self.settings
        T = (s.lap_time, s.lap_time) if s.lap_time is not None else (MIN_STEP * s.N, np.inf)
        if self.n_p == 1:
            return np.array([T[0]]), np.array([T[1]])
        lo = np.full((s.N + 1, self.n_p), -np.inf)
        hi = np.full((s.N + 1, self.n_p), np.inf)
        lo[:, P_T], hi[:, P_T] = T
        lo[0, 1:] = hi[0, 1:] = 0.0
        return lo, hi

    def fixed_start(self) -> tuple[bool, ...]:
        """Only s_0 is fixed: the entry speed, l and l' are the lap's."""
        return (True,) + (False,) * (layout.N_STATE - 1)

    def auxiliary_bounds(self) -> tuple[FloatArray, FloatArray]:
        return np.zeros(N_STAGES), np.full(N_STAGES, np.inf)

    def stage_parameters(self, guess: Guess) -> FloatArray:
        """T (the guess's, else the lap time); for fatrop per stage with the carried values."""
        T = guess.T if guess.T is not None else self.settings.lap_time
        if self.n_p == 1:
            return np.array([T], float)
        assert guess.aux is not None
        n = self.settings.N
        p = np.zeros((n + 1, self.n_p))
        p[:, P_T] = T
        p[1:, P_ENTRY] = guess.x[0, 1:]
        p[1:, P_WORK] = np.cumsum(guess.aux @ np.asarray(STAGE_WEIGHTS)) / n
        return p

    def complete(self, guess: Guess, backend: str) -> Guess:
        """The slacks of a guess without them: max(P_link, 0) at its stages."""
        if guess.aux is not None:
            return guess
        s = self.settings
        T = guess.T if guess.T is not None else s.lap_time
        assert T is not None, "a guess of the power mode carries its T"
        h = T / s.N
        t = h * np.arange(s.N + 1, dtype=np.float64)
        d = derived.evaluate(t, guess.x, guess.u, h, s.params, s.track, backend)
        sigma = np.maximum(d.stage_contact.power_link, 0.0)
        return Guess(guess.x, guess.u, guess.lam_x, guess.lam_g, T, sigma)

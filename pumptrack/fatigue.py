"""The rider's W' balance: how long a rider can work above critical power, and recover below it.

The critical-power model: a rider sustains the critical power CP; above it a finite work
capacity W' is spent, below it W' recovers. The balance W follows Skiba's differential form
(Skiba, Fulford, Clarke, Skiba, Int. J. Sports Physiol. Perform. 10(7):881-886, 2015)::

    dW/dt = -(P - CP)                 P > CP   (spent)
    dW/dt = (W' - W)(CP - P) / W'     P <= CP  (recovered in proportion to what is spent)

with P the link power. It is integrated as a fifth state by the model's own RK4 step, each
stage at that stage's link power (:func:`balance`, exact), and in the NLP with the switch
smoothed by SMOOTHING watts on the safe side: spending rounded up, recovery rounded down, so a
balance the NLP holds >= 0 holds with the exact rate too (:func:`smooth_step`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from pumptrack.arrays import FloatArray
from pumptrack.integrator import STAGE_WEIGHTS, stages

#: The width of the smoothed switch at P = CP [W] (its error is at most SMOOTHING / 2 per
#: second: under 2 J on a 3 s ride, against a W' of kilojoules).
SMOOTHING = 1.0


def rate(
    power: FloatArray | float, w: FloatArray | float, critical_power: float, w_prime: float
) -> FloatArray:
    """dW/dt [W], exact (NumPy): the module docstring's two branches."""
    p = np.asarray(power, float)
    recovered = (w_prime - w) * (critical_power - p) / w_prime
    return np.where(p > critical_power, critical_power - p, recovered)


def balance(
    stage_power: FloatArray,
    h: float,
    critical_power: float,
    w_prime: float,
    start: float | None = None,
) -> FloatArray:
    """The balance at the grid points [J], ``start`` at t = 0 (None: full, W'), from the link
    power at the RK4 stages of every interval (N, 4): RK4 with stage j's rate at stage j's
    power."""
    weights = np.asarray(STAGE_WEIGHTS)
    out = np.empty(stage_power.shape[0] + 1)
    out[0] = w = w_prime if start is None else start
    for k, powers in enumerate(np.asarray(stage_power, float)):
        # the stages are evaluated in order, each at its own link power
        _, slopes = stages(
            lambda b, at_stage: rate(next(at_stage), b, critical_power, w_prime),
            np.array(w), iter(powers), h,
        )  # fmt: skip
        w = w + h * float(weights @ np.asarray(slopes, float))
        out[k + 1] = w
    return out


def _above(x: Any) -> Any:
    """max(x, 0) rounded up by at most SMOOTHING / 2: (x + sqrt(x^2 + eps^2)) / 2 (NumPy or
    CasADi)."""
    return (x + (x * x + SMOOTHING**2) ** 0.5) / 2


def smooth_rate(power: Any, w: Any, critical_power: float, w_prime: float) -> Any:
    """dW/dt [W] with the switch smoothed on the safe side (NumPy or CasADi, elementwise):
    ``-above(P - CP) + (W' - W) / W' (above(CP - P) - eps / 2)``, spending no less and
    recovering no more than the exact rate while 0 <= W <= W'."""
    spent = _above(power - critical_power)
    recovered = _above(critical_power - power) - SMOOTHING / 2
    return -spent + (w_prime - w) / w_prime * recovered


def smooth_step(w: Any, stage_power: list[Any], h: Any, critical_power: float,
                w_prime: float) -> Any:  # fmt: skip
    """The balance one RK4 step on (NumPy or CasADi, elementwise over intervals): ``w`` at the
    intervals' starts, ``stage_power`` the link power at each of the four stages."""
    at_stage = iter(stage_power)
    _, slopes = stages(
        lambda b, _: smooth_rate(next(at_stage), b, critical_power, w_prime), w, None, h
    )
    return w + h * sum(b * k for b, k in zip(STAGE_WEIGHTS, slopes, strict=True))

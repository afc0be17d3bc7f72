"""A run as data: states on a time grid with the inputs held over each step, and what is read
off one (crossings, laps, values at a time, resampling onto another grid).

The model holds u over each step (piecewise constant, the OCP's and RK4's input), so a
trajectory is resampled with u held, never interpolated; states are interpolated linearly.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from pumptrack.arrays import FloatArray

#: A lap counts as completed when the run gets within this fraction of a lap of its end.
LAP_TOL = 1e-9


@dataclass(frozen=True)
class Trajectory:
    """States at t[0..N] and the inputs held over each step t[k] .. t[k+1]."""

    t: FloatArray  #: times [s], shape (N + 1,)
    x: FloatArray  #: states (s, s', l, l'), shape (N + 1, 4)
    u: FloatArray  #: inputs l'' [m/s^2], shape (N,)


def states_at(t: ArrayLike, times: FloatArray, x: FloatArray) -> FloatArray:
    """States (or any columns ``x`` sampled at ``times``) at the times ``t``, linearly
    interpolated; shape (len(t), columns), or (columns,) for a scalar t."""
    x2 = x.reshape(len(times), -1)
    tq = np.asarray(t, dtype=float)
    out = np.stack([np.interp(tq, times, x2[:, i]) for i in range(x2.shape[1])], axis=-1)
    return out


def held_inputs(t: ArrayLike, times: FloatArray, u: FloatArray) -> FloatArray:
    """The inputs in force at the times ``t``: u[k] over [times[k], times[k+1]) (the last one
    from the last step on)."""
    k = np.searchsorted(times, np.asarray(t, dtype=float), side="right") - 1
    return u[np.clip(k, 0, u.size - 1)]


def resample(traj: Trajectory, grid: FloatArray) -> Trajectory:
    """The trajectory on another time grid: states interpolated, u held (each new step takes the
    input in force at its start)."""
    return Trajectory(
        t=grid, x=states_at(grid, traj.t, traj.x), u=held_inputs(grid[:-1], traj.t, traj.u)
    )


def time_to_reach(traj: Trajectory, target: float) -> float | None:
    """First time s(t) >= target, linearly interpolated between steps; None if never."""
    s = traj.x[:, 0]
    above = np.nonzero(s >= target)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(traj.t[0])
    frac = (target - s[k - 1]) / (s[k] - s[k - 1])
    return float(traj.t[k - 1] + frac * (traj.t[k] - traj.t[k - 1]))


def lap_times(traj: Trajectory, lap: float, laps: int | None = None) -> list[float]:
    """The durations of the laps of length ``lap`` (in s) a trajectory completes from its start
    (at most ``laps``); the crossings interpolated as :func:`time_to_reach` does."""
    s0, s_end, ends = float(traj.x[0, 0]), float(traj.x[-1, 0]), [float(traj.t[0])]
    done = (s_end - s0) / lap + LAP_TOL  # a free-time optimum ends on its last lap to rounding
    count = int(np.floor(done)) if laps is None else laps
    for k in range(1, count + 1):
        end = time_to_reach(traj, min(s0 + k * lap, s_end) if k <= done else s0 + k * lap)
        if end is None:
            break
        ends.append(end)
    return [b - a for a, b in zip(ends[:-1], ends[1:], strict=True)]

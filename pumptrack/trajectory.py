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


def values_at(t: ArrayLike, times: FloatArray, values: FloatArray) -> FloatArray:
    """Values sampled at ``times`` (states, or any trailing shape) at the times ``t``, linearly
    interpolated: shape ``t.shape + values.shape[1:]``."""
    tq = np.asarray(t, dtype=float)
    flat = values.reshape(len(times), -1)
    cols = [np.interp(tq, times, flat[:, i]) for i in range(flat.shape[1])]
    return np.stack(cols, axis=-1).reshape(tq.shape + values.shape[1:])


def held_inputs(t: ArrayLike, times: FloatArray, u: FloatArray) -> FloatArray:
    """The inputs in force at the times ``t``: u[k] over [times[k], times[k+1]) (the last one
    from the last step on)."""
    k = np.searchsorted(times, np.asarray(t, dtype=float), side="right") - 1
    return u[np.clip(k, 0, u.size - 1)]


def resample(traj: Trajectory, grid: ArrayLike) -> Trajectory:
    """The trajectory on another time grid: states interpolated, u held (each new step takes the
    input in force at its start)."""
    grid = np.asarray(grid, dtype=np.float64)
    return Trajectory(
        t=grid, x=values_at(grid, traj.t, traj.x), u=held_inputs(grid[:-1], traj.t, traj.u)
    )


def crossing(times: FloatArray, values: FloatArray, target: float) -> float | None:
    """First time the sampled values reach ``target`` (>=), linearly interpolated between
    samples; None if never."""
    above = np.nonzero(values >= target)[0]
    if above.size == 0:
        return None
    k = int(above[0])
    if k == 0:
        return float(times[0])
    frac = (target - values[k - 1]) / (values[k] - values[k - 1])
    return float(times[k - 1] + frac * (times[k] - times[k - 1]))


def time_to_reach(traj: Trajectory, target: float) -> float | None:
    """First time s(t) >= target, linearly interpolated between steps; None if never."""
    return crossing(traj.t, traj.x[:, 0], target)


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

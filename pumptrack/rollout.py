"""Fixed-step RK4 roll-out of the full state for a given input sequence (the smooth model: the
bike held on the line; the event-driven roll-out with flight is :mod:`pumptrack.event_rollout`).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from pumptrack import dynamics
from pumptrack.arrays import FloatArray
from pumptrack.integrator import rk4_step
from pumptrack.params import Params
from pumptrack.tracks import Track
from pumptrack.trajectory import Trajectory

#: The paper's step size [s].
H_PAPER = 0.01


def _check(x0: FloatArray, u: FloatArray, h: float) -> None:
    if x0.shape != (dynamics.N_STATE,):
        raise ValueError(f"x0 must have shape (4,) (s, ds, l, dl), got {x0.shape}")
    if u.ndim != 1:
        raise ValueError(f"u must be a 1-D sequence of inputs, got shape {u.shape}")
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"step size h must be positive and finite, got {h!r} s")
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(u))):
        raise ValueError("x0 and u must be finite")


def simulate(
    x0: ArrayLike,
    u: ArrayLike,
    h: float = H_PAPER,
    params: Params | None = None,
    backend: str = "native",
    track: Track | None = None,
) -> Trajectory:
    """RK4 roll-out: ``len(u)`` steps of size ``h`` [s] from ``x0`` on a track (default: paper)."""
    x0 = np.asarray(x0, dtype=float)
    u = np.asarray(u, dtype=float)
    _check(x0, u, h)
    track = dynamics.default_track(track)
    p = np.ascontiguousarray((params or Params()).as_array())
    n = u.shape[0]
    traj = np.empty((n + 1, dynamics.N_STATE))
    geometry = (
        track.native_geometry() if dynamics.resolve_backend(backend, track) == "native" else None
    )
    if geometry is not None:
        lib, gid = geometry
        u_c = np.ascontiguousarray(u)
        ffi = lib.ffi
        lib.lib.pt_simulate(
            n,
            h,
            ffi.from_buffer("double[]", np.ascontiguousarray(x0)),
            ffi.from_buffer("double[]", u_c),
            gid,
            ffi.from_buffer("double[]", p),
            ffi.from_buffer("double[]", traj, require_writable=True),
        )
    else:

        def f(x: FloatArray, uk: float) -> FloatArray:
            z = np.append(x, uk)[None, :]
            return dynamics.evaluate("rhs", z, p, "python", track)[0]

        traj[0] = x0
        for k in range(n):
            traj[k + 1] = rk4_step(f, traj[k], u[k], h)
    if not np.all(np.isfinite(traj)):
        raise FloatingPointError("the simulation diverged (non-finite states)")
    return Trajectory(t=h * np.arange(n + 1), x=traj, u=u.copy())


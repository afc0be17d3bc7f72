"""The model's dynamics on arrays: s'', x' = f(x, u), its Jacobian and Hessian, kinematics.

Every function takes states ``x`` of shape ``(..., 4)`` = (s, s', l [m], l' [m/s]) in the
track's coordinate s, inputs ``u`` of shape ``(...)`` (l'' [m/s^2]) and a track (default: the
paper's), and evaluates either the native library (``backend="native"``, the default) or the
generated Python kernels on NumPy (``backend="python"``). Without a working native library the
native backend falls back to Python (said once on stderr).

On a free line (``track`` a :class:`~pumptrack.tracks.surface_line.SurfaceLine`) the states are
``(..., 7)`` with the line's (layout.LINE_STATE) and the inputs ``(..., 2)``, (u, v): the same
kernels on the line's jet, in Python; ``rhs`` gives all seven rows (pumptrack.line_model).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from pumptrack import layout, native
from pumptrack.arrays import FloatArray
from pumptrack.params import Params
from pumptrack.sources import generated_module
from pumptrack.tracks import Track, default
from pumptrack.tracks.surface_line import SurfaceLine

Backend = Literal["native", "python"]
BACKENDS: tuple[str, ...] = ("native", "python")
N_STATE, N_Z = layout.N_STATE, layout.N_Z


def default_track(track: Track | None) -> Track:
    """The track to use: the given one, or the paper's."""
    return track if track is not None else default()


def resolve_backend(backend: str, track: Track | None = None) -> Backend:
    """The backend that will actually run: "native" only when the library is available."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    lib = native.library() if track is None else track.library()
    if backend == "native" and lib is None:
        return "python"
    return backend  # type: ignore[return-value]


def _as_points(x: ArrayLike, u: ArrayLike | None) -> tuple[FloatArray, tuple[int, ...]]:
    """Validate x (..., 4) and u (...), return z (n, 5) and the batch shape."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != N_STATE:
        raise ValueError(f"x must have shape (..., 4) (s, ds, l, dl), got {x.shape}")
    batch = x.shape[:-1]
    u_arr = np.zeros(batch) if u is None else np.asarray(u, dtype=float)
    if u_arr.shape != batch and u_arr.ndim != 0:
        raise ValueError(f"u must have shape {batch} to match x {x.shape}, got {u_arr.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x contains non-finite values (nan or inf)")
    if not np.all(np.isfinite(u_arr)):
        raise ValueError("u contains non-finite values (nan or inf)")
    z = np.empty((*batch, N_Z))
    z[..., :N_STATE] = x
    z[..., N_STATE] = u_arr
    return np.ascontiguousarray(z.reshape(-1, N_Z)), batch


def evaluate(
    kernel: str, z: FloatArray, p: FloatArray, backend: Backend, track: Track | None = None
) -> FloatArray:
    """Kernel outputs at points z (n, 5) on a track with parameters p: shape (n, n_out).

    The dynamics kernels (rhs, rhs_jac, sdd_hess) are their lossy twins when p has losses.
    """
    track = default_track(track)
    kernel = layout.dynamics_kernel(kernel, p)
    module = generated_module()
    k = module.KERNELS.index(kernel)
    geometry = track.native_geometry() if backend == "native" else None
    if geometry is None:
        return _python_kernel(
            kernel, z, track.jet(z[:, 0], layout.KERNEL_JET_ORDER[kernel], "python"), p
        )
    lib, gid = geometry
    out = np.empty((z.shape[0], module.N_OUT[kernel]))
    ffi = lib.ffi
    status = lib.lib.pt_batch(
        k,
        z.shape[0],
        ffi.from_buffer("double[]", z),
        gid,
        ffi.from_buffer("double[]", p),
        ffi.from_buffer("double[]", out, require_writable=True),
    )
    if status != 0:
        raise RuntimeError(f"native kernel {kernel} (#{k}) or geometry {gid} is unknown")
    return out


def _line_points(
    x: ArrayLike, u: ArrayLike | None
) -> tuple[FloatArray, FloatArray, FloatArray, tuple[int, ...]]:
    """A free line's x (..., 7) and u (..., 2): z (n, 5), the line's points (n, 4) of
    (s, w, w', w'') and v (n,), and the batch shape."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != layout.N_LINE_STATE:
        raise ValueError(f"x on a free line must have shape (..., 7), got {x.shape}")
    batch = x.shape[:-1]
    u_arr = np.zeros((*batch, 2)) if u is None else np.asarray(u, dtype=float)
    if u_arr.shape != (*batch, layout.N_LINE_INPUT):
        raise ValueError(
            f"u on a free line must have shape {(*batch, 2)} (u, v), got {u_arr.shape}"
        )
    z, _ = _as_points(x[..., : layout.N_STATE], u_arr[..., 0])
    w = layout.LINE_W
    points = np.concatenate([x[..., :1], x[..., w : w + 3]], axis=-1).reshape(-1, 4)
    return z, points, u_arr[..., 1].reshape(-1), batch


def _python_kernel(kernel: str, z: FloatArray, jet: FloatArray, p: FloatArray) -> FloatArray:
    """A generated Python kernel at points z (n, 5) with their jets (n, N_JET): (n, n_out)."""
    cols = generated_module().__dict__[kernel](z.T, jet.T, p, np)
    return np.stack([np.broadcast_to(c, z.shape[:1]) for c in cols], axis=1)


def _run(
    kernel: str,
    x: ArrayLike,
    u: ArrayLike | None,
    params: Params | None,
    backend: str,
    track: Track | SurfaceLine | None,
) -> tuple[FloatArray, tuple[int, ...]]:
    p = np.ascontiguousarray((params or Params()).as_array())
    if isinstance(track, SurfaceLine):
        z, points, _, batch = _line_points(x, u)
        return _python_kernel(layout.dynamics_kernel(kernel, p), z, track.jet_at(points), p), batch
    z, batch = _as_points(x, u)
    track = default_track(track)
    return evaluate(kernel, z, p, resolve_backend(backend, track), track), batch


def _block(out: FloatArray, kernel: str, block: str) -> FloatArray:
    offset, length = layout.KERNEL_OUTPUTS[kernel][block]
    return out[:, offset : offset + length]


def s_ddot(
    x: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | None = None,
) -> FloatArray:
    """s'' [1/s^2 in the track's coordinate], shape (...)."""
    out, batch = _run("rhs", x, u, params, backend, track)
    return _block(out, "rhs", "f")[:, layout.ROW_ACC].reshape(batch)


def rhs(
    x: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | SurfaceLine | None = None,
) -> FloatArray:
    """x' = (s', s'', l', u), shape (..., 4); on a free line (..., 7), the line's rows
    (w' s', w'' s', v s') after those."""
    out, batch = _run("rhs", x, u, params, backend, track)
    ground = _block(out, "rhs", "f")
    if not isinstance(track, SurfaceLine):
        return ground.reshape(*batch, N_STATE)
    _, points, v, _ = _line_points(x, u)
    line = np.column_stack(layout.line_rows(points[:, 2], points[:, 3], v, ground[:, 0]))
    return np.hstack([ground, line]).reshape(*batch, layout.N_LINE_STATE)


def jacobian(
    x: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | None = None,
) -> FloatArray:
    """df/d(x, u), shape (..., 4, 5)."""
    out, batch = _run("rhs_jac", x, u, params, backend, track)
    return _block(out, "rhs_jac", "df_dz").reshape(*batch, N_STATE, N_Z)


def hessian(
    x: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | None = None,
) -> FloatArray:
    """d2 s'' / d(x, u)^2, symmetric, shape (..., 5, 5)."""
    out, batch = _run("sdd_hess", x, u, params, backend, track)
    packed = _block(out, "sdd_hess", "hess_tril")
    full = np.empty((out.shape[0], N_Z, N_Z))
    for n, (i, j) in enumerate(layout.TRIL):
        full[:, i, j] = full[:, j, i] = packed[:, n]
    return full.reshape(*batch, N_Z, N_Z)


@dataclass(frozen=True)
class Kinematics:
    """Positions [m], bike speed [m/s] and energies [J] of states."""

    bike: FloatArray  #: x^b, shape (..., 3)
    rider: FloatArray  #: x^r, shape (..., 3)
    speed: FloatArray  #: ``|dx^b/dt|``, shape (...)
    kinetic: FloatArray  #: K, shape (...)
    potential: FloatArray  #: U, shape (...)


def kinematics(
    x: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | SurfaceLine | None = None,
) -> Kinematics:
    """Where bike and rider are, how fast the bike goes and the energies, for states x."""
    out, batch = _run("kinematics", x, None, params, backend, track)
    b = {name: _block(out, "kinematics", name) for name in layout.KERNEL_OUTPUTS["kinematics"]}
    return Kinematics(
        bike=b["bike"].reshape(*batch, 3),
        rider=b["rider"].reshape(*batch, 3),
        speed=b["speed"].reshape(batch),
        kinetic=b["kinetic"].reshape(batch),
        potential=b["potential"].reshape(batch),
    )


@dataclass(frozen=True)
class Contact:
    """The ground's force on the bike and the rider's powers at states and inputs (SI units).

    ``normal`` = G . nu (lift-off where < 0), ``along`` = G . t, ``lateral`` = G . (nu x t),
    ``grip`` = sqrt(S^2 + T^2) / N (the friction coefficient the line needs),
    ``power_link`` = (F_r . n) l' (changes K + U), ``power_internal`` = F_r . (v_r - v_b), and
    ``power_ground`` = G . v_b (= power_link - power_internal on the lossless model: n(s) is
    imposed, so the ground pushes along the path), and the powers lost to rolling resistance
    and to air drag (``power_rolling``, ``power_air``; zero without losses); ``force_link`` =
    F_r . n, the rider's push along the link (P_link = force_link l'). Along any run
    d(K + U)/dt = power_link - power_rolling - power_air.
    """

    normal: FloatArray
    along: FloatArray
    lateral: FloatArray
    grip: FloatArray
    power_link: FloatArray
    power_internal: FloatArray
    force: FloatArray  #: G, shape (..., 3)
    power_ground: FloatArray
    power_rolling: FloatArray
    power_air: FloatArray
    force_link: FloatArray  #: F_link = F_r . n: the rider's push along the link [N] (> 0: away)
    rate_link: FloatArray  #: l': the link's rate [m/s] (the force-velocity profile's v)


def contact(
    x: ArrayLike,
    u: ArrayLike,
    params: Params | None = None,
    backend: str = "native",
    track: Track | SurfaceLine | None = None,
) -> Contact:
    """Contact forces and powers at states x (..., 4) with inputs u (...)."""
    out, batch = _run("contact", x, u, params, backend, track)
    b = {name: _block(out, "contact", name) for name in layout.KERNEL_OUTPUTS["contact"]}
    return Contact(
        normal=b["N"].reshape(batch),
        along=b["T"].reshape(batch),
        lateral=b["S"].reshape(batch),
        grip=b["grip"].reshape(batch),
        power_link=b["P_link"].reshape(batch),
        power_internal=b["P_int"].reshape(batch),
        force=b["G"].reshape(*batch, 3),
        power_ground=b["P_ground"].reshape(batch),
        power_rolling=b["P_rolling"].reshape(batch),
        power_air=b["P_air"].reshape(batch),
        force_link=b["F_link"].reshape(batch),
        rate_link=b["v_link"].reshape(batch),
    )

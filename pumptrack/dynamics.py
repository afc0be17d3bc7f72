"""The model's dynamics on arrays: phi'', x' = f(x, u), its Jacobian and Hessian, kinematics.

Every function takes states ``x`` of shape ``(..., 4)`` = (phi [rad], phi' [rad/s], l [m],
l' [m/s]) and inputs ``u`` of shape ``(...)`` (l'' [m/s^2]), and evaluates either the native
library (``backend="native"``, the default) or the generated Python kernels on NumPy
(``backend="python"``). Without a working native library the native backend falls back to
Python (said once on stderr).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pumptrack import native
from pumptrack.params import Params
from pumptrack.sources import generated_module

Backend = Literal["native", "python"]
BACKENDS: tuple[str, ...] = ("native", "python")
N_STATE, N_Z = 4, 5
#: Packed lower-triangle order of the generated Hessian: (0,0), (1,0), (1,1), (2,0), ...
TRIL = tuple((i, j) for i in range(N_Z) for j in range(i + 1))


def resolve_backend(backend: str) -> Backend:
    """The backend that will actually run: "native" only when the library is available."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if backend == "native" and native.library() is None:
        return "python"
    return backend  # type: ignore[return-value]


def _as_points(x: np.ndarray, u: np.ndarray | float | None) -> tuple[np.ndarray, tuple[int, ...]]:
    """Validate x (..., 4) and u (...), return z (n, 5) and the batch shape."""
    x = np.asarray(x, dtype=float)
    if x.ndim == 0 or x.shape[-1] != N_STATE:
        raise ValueError(f"x must have shape (..., 4) (phi, dphi, l, dl), got {x.shape}")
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


def evaluate(kernel: str, z: np.ndarray, p: np.ndarray, backend: Backend) -> np.ndarray:
    """Kernel outputs at points z (n, 5) with parameters p (6,): shape (n, n_out)."""
    module = generated_module()
    k = module.KERNELS.index(kernel)
    n_out = module.N_OUT[kernel]
    lib = native.library() if backend == "native" else None
    if lib is None:
        cols = module.__dict__[kernel](z.T, p, np)
        return np.stack([np.broadcast_to(c, z.shape[:1]) for c in cols], axis=1)
    out = np.empty((z.shape[0], n_out))
    ffi = lib.ffi
    status = lib.lib.pt_batch(
        k,
        z.shape[0],
        ffi.from_buffer("double[]", z),
        ffi.from_buffer("double[]", p),
        ffi.from_buffer("double[]", out, require_writable=True),
    )
    if status != 0:
        raise RuntimeError(f"native kernel {kernel} (#{k}) is unknown to the library")
    return out


def _run(kernel: str, x, u, params: Params | None, backend: str) -> tuple[np.ndarray, tuple]:
    z, batch = _as_points(x, u)
    p = np.ascontiguousarray((params or Params()).as_array())
    return evaluate(kernel, z, p, resolve_backend(backend)), batch


def phi_ddot(x, u, params: Params | None = None, backend: str = "native") -> np.ndarray:
    """phi'' [rad/s^2], shape (...)."""
    out, batch = _run("rhs", x, u, params, backend)
    return out[:, 1].reshape(batch)


def rhs(x, u, params: Params | None = None, backend: str = "native") -> np.ndarray:
    """x' = (phi', phi'', l', u), shape (..., 4)."""
    out, batch = _run("rhs", x, u, params, backend)
    return out.reshape(*batch, N_STATE)


def jacobian(x, u, params: Params | None = None, backend: str = "native") -> np.ndarray:
    """df/d(x, u), shape (..., 4, 5)."""
    out, batch = _run("rhs_jac", x, u, params, backend)
    return out[:, N_STATE:].reshape(*batch, N_STATE, N_Z)


def hessian(x, u, params: Params | None = None, backend: str = "native") -> np.ndarray:
    """d2 phi'' / d(x, u)^2, symmetric, shape (..., 5, 5)."""
    out, batch = _run("phidd_hess", x, u, params, backend)
    packed = out[:, 1 + N_Z :]
    full = np.empty((out.shape[0], N_Z, N_Z))
    for n, (i, j) in enumerate(TRIL):
        full[:, i, j] = full[:, j, i] = packed[:, n]
    return full.reshape(*batch, N_Z, N_Z)


@dataclass(frozen=True)
class Kinematics:
    """Positions [m], bike speed [m/s] and energies [J] of states."""

    bike: np.ndarray  #: x^b, shape (..., 3)
    rider: np.ndarray  #: x^r, shape (..., 3)
    speed: np.ndarray  #: |dx^b/dt|, shape (...)
    kinetic: np.ndarray  #: K, shape (...)
    potential: np.ndarray  #: U, shape (...)


def kinematics(x, params: Params | None = None, backend: str = "native") -> Kinematics:
    """Where bike and rider are, how fast the bike goes and the energies, for states x."""
    out, batch = _run("kinematics", x, None, params, backend)
    return Kinematics(
        bike=out[:, 0:3].reshape(*batch, 3),
        rider=out[:, 3:6].reshape(*batch, 3),
        speed=out[:, 6].reshape(batch),
        kinetic=out[:, 7].reshape(batch),
        potential=out[:, 8].reshape(batch),
    )

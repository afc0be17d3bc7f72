"""The hybrid model on one track: ground and flight steps, event functions, the landing impact.

Everything is evaluated by the generated kernels: natively (the ground RK4 step ``pt_rk4_step``
on the mechanics kernels, ``pt_flight_step`` and ``pt_hybrid_batch`` on the hybrid ones) or,
without the native library, by the generated Python on NumPy. States: the ground state
``x = (s, s', l, l')`` and the flight state ``x_f = (s, s', gap, gap', l, l')``
(:mod:`pumptrack.layout`); a ground state is a flight state with ``gap = gap' = 0``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from types import ModuleType

import numpy as np

from pumptrack import dynamics, layout
from pumptrack.integrator import rk4_step
from pumptrack.params import Params
from pumptrack.sources import GENERATED, load_module
from pumptrack.tracks import Track

#: Largest y component (in magnitude) of the line, the rider direction or the surface normal
#: (and their first derivatives) relative to the track's size for a planar (x-z) track.
PLANAR_TOLERANCE = 1e-12
PLANAR_POINTS = 2001


@cache
def hybrid_module() -> ModuleType:
    """The generated hybrid kernels (``name(z, jet, p, r, ns) -> list``)."""
    return load_module(GENERATED / "pumptrack_hybrid.py", "pumptrack_hybrid")


def embed(x: np.ndarray) -> np.ndarray:
    """The flight state of a ground state (gap = gap' = 0)."""
    xf = np.zeros(layout.N_FLIGHT)
    xf[list(layout.GROUND_IN_FLIGHT)] = x
    return xf


def ground_part(xf: np.ndarray) -> np.ndarray:
    """(s, s', l, l') of a flight state."""
    return np.asarray(xf, dtype=float)[list(layout.GROUND_IN_FLIGHT)]


def flight_unsupported(track: Track) -> str | None:
    """Why flight is not modelled on the track, or None: the line, the rider direction and the
    surface normal must lie in the x-z plane, and the line must run forward in x (c'_x > 0, so
    that every bike position in the air has a point of the line below it)."""
    s = np.linspace(0.0, track.extent, PLANAR_POINTS)
    jet = track.jet(s, 1 | layout.JET_WITH_NORMAL, "python")
    size = max(1.0, float(np.max(np.abs(jet[:, :3]))))
    checks = (
        ("the line", [layout.jet_c(k, 1) for k in (0, 1)]),
        ("the rider direction", [layout.jet_n(k, 1) for k in (0, 1)]),
        ("the surface normal", [layout.jet_nu(0, 1)]),
    )
    for what, columns in checks:
        off = np.max(np.abs(jet[:, columns]), axis=1)
        if np.any(off > PLANAR_TOLERANCE * size):
            at = s[int(np.argmax(off))]
            return f"{what} leaves the x-z plane at {track.coordinate} = {at:.6g}"
    forward = jet[:, layout.jet_c(1, 0)]
    if np.any(forward <= PLANAR_TOLERANCE * size):
        at = s[int(np.argmin(forward))]
        return f"the line does not run forward in x at {track.coordinate} = {at:.6g}"
    return None


@dataclass(frozen=True)
class ImpactResult:
    """A landing: the flight state after it and what it cost."""

    after: np.ndarray  #: flight state after the impact (gap = 0)
    impulse: float  #: the ground's normal impulse [N s]
    kinetic_change: float  #: K+ - K- [J]
    normal_speed: float  #: the bike's velocity along the surface normal before [m/s]


@dataclass
class HybridModel:
    """Evaluators of one track with one set of parameters on one backend."""

    track: Track
    params: Params = field(default_factory=Params)
    backend: dynamics.Backend = "native"

    def __post_init__(self) -> None:
        if self.backend not in dynamics.BACKENDS:
            raise ValueError(f"backend must be one of {dynamics.BACKENDS}, got {self.backend!r}")
        self.p = np.ascontiguousarray(self.params.as_array())
        self._geometry = self.track.native_geometry() if self.backend == "native" else None
        self.backend = "native" if self._geometry is not None else "python"
        self._module = hybrid_module()

    def hybrid(self, kernel: str, z: np.ndarray, e: float = 0.0) -> np.ndarray:
        """Outputs of a hybrid kernel at points z_f (n, 7): shape (n, n_out)."""
        z = np.ascontiguousarray(np.atleast_2d(np.asarray(z, dtype=float)))
        r = np.array([e], dtype=float)
        if self._geometry is None:
            order = layout.HYBRID_KERNEL_JET_ORDER[kernel]
            jet = self.track.jet(z[:, 0], order, "python")
            cols = getattr(self._module, kernel)(z.T, jet.T, self.p, r, np)
            return np.stack([np.broadcast_to(c, z.shape[:1]) for c in cols], axis=1)
        lib, gid = self._geometry
        ffi = lib.ffi
        out = np.empty((z.shape[0], self._module.N_OUT[kernel]))
        status = lib.lib.pt_hybrid_batch(
            self._module.KERNELS.index(kernel), z.shape[0], ffi.from_buffer("double[]", z), gid,
            ffi.from_buffer("double[]", self.p), ffi.from_buffer("double[]", r),
            ffi.from_buffer("double[]", out, require_writable=True),
        )  # fmt: skip
        if status != 0:
            raise RuntimeError(f"native hybrid kernel {kernel} or geometry {gid} is unknown")
        return out

    def block(self, kernel: str, out: np.ndarray, name: str) -> np.ndarray:
        """One output block of a hybrid kernel's outputs (n, n_out): shape (n, length)."""
        offset, length = layout.HYBRID_KERNEL_OUTPUTS[kernel][name]
        return out[:, offset : offset + length]

    def ground_step(self, x: np.ndarray, u: float, h: float) -> np.ndarray:
        """One RK4 step of the ground dynamics (the paper's model)."""
        x = np.ascontiguousarray(x, dtype=float)
        if self._geometry is None:

            def f(y: np.ndarray, uk: float) -> np.ndarray:
                z = np.append(y, uk)[None, :]
                return dynamics.evaluate("rhs", z, self.p, "python", self.track)[0]

            return rk4_step(f, x, u, h)
        lib, gid = self._geometry
        ffi = lib.ffi
        out = np.empty(layout.N_STATE)
        lib.lib.pt_rk4_step(
            0, ffi.from_buffer("double[]", x), float(u), gid, ffi.from_buffer("double[]", self.p),
            float(h), ffi.from_buffer("double[]", out, require_writable=True), ffi.NULL, ffi.NULL,
        )  # fmt: skip
        return out

    def flight_step(self, xf: np.ndarray, u: float, h: float) -> np.ndarray:
        """One RK4 step of the flight dynamics."""
        xf = np.ascontiguousarray(xf, dtype=float)
        if self._geometry is None:

            def f(y: np.ndarray, uk: float) -> np.ndarray:
                out = self.hybrid("flight_rhs", np.append(y, uk))
                return self.block("flight_rhs", out, "f")[0]

            return rk4_step(f, xf, u, h)
        lib, gid = self._geometry
        ffi = lib.ffi
        out = np.empty(layout.N_FLIGHT)
        status = lib.lib.pt_flight_step(
            ffi.from_buffer("double[]", xf), float(u), gid, ffi.from_buffer("double[]", self.p),
            float(h), ffi.from_buffer("double[]", out, require_writable=True),
        )  # fmt: skip
        if status != 0:
            raise RuntimeError(f"geometry {gid} is unknown to the native library")
        return out

    def events(self, xf: np.ndarray, u: float) -> np.ndarray:
        """(gap, gap', v_b . nu) at a flight state."""
        return self.hybrid("events", np.append(xf, u))[0]

    def normal_force(self, x: np.ndarray, u: float) -> float:
        """The ground's normal force N [N] at a ground state (lift-off where < 0): the contact
        kernel's, with the model's losses."""
        z = np.append(np.asarray(x, dtype=float), u)[None, :]
        out = dynamics.evaluate("contact", z, self.p, self.backend, self.track)
        return float(out[0, layout.KERNEL_OUTPUTS["contact"]["N"][0]])

    def impact(self, xf: np.ndarray, u: float, e: float) -> ImpactResult:
        """The landing impact at a flight state with restitution e."""
        z = np.append(xf, u)
        out = self.hybrid("impact", z, e)
        after = np.array(xf, dtype=float)
        after[1] = self.block("impact", out, "ds_plus")[0, 0]
        after[layout.FLIGHT_GAP] = 0.0
        after[layout.FLIGHT_DGAP] = self.block("impact", out, "dgap_plus")[0, 0]
        v_normal = self.events(xf, u)[2]
        return ImpactResult(
            after=after,
            impulse=float(self.block("impact", out, "impulse")[0, 0]),
            kinetic_change=float(self.block("impact", out, "dK")[0, 0]),
            normal_speed=float(v_normal),
        )

    def kinematics(self, xf: np.ndarray, u: np.ndarray) -> dict[str, np.ndarray]:
        """flight_kinematics at states (n, 6) with inputs (n,): blocks by name."""
        z = np.column_stack([np.atleast_2d(xf), np.atleast_1d(u)])
        out = self.hybrid("flight_kinematics", z)
        return {
            name: self.block("flight_kinematics", out, name)
            for name in layout.HYBRID_KERNEL_OUTPUTS["flight_kinematics"]
        }

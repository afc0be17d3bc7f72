"""A track ready to ride: its jet evaluator (closed-form or Fourier), parameter values, defaults.

The mechanics only ever see a track's jet. A closed-form track's jet is generated code (the
built-in tracks' is committed in generated/; a user's is generated on first use and cached, see
:mod:`pumptrack.tracks.build`); a sampled track's is the Fourier series of its fit, evaluated
from run-time coefficients with no compile. Natively, a track is a geometry id registered with
the library (``pt_geometry_add``); in Python, a function of a math namespace.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pumptrack import layout, native
from pumptrack.arrays import FloatArray
from pumptrack.tracks import compose, fourier
from pumptrack.tracks.spec import TrackError, TrackSpec

FOURIER_SYMBOL = "pt_jet_fourier"


@dataclass(frozen=True)
class Track:
    """One track with its parameter values (immutable; compared by spec, values and data)."""

    spec: TrackSpec
    values: tuple[tuple[str, float], ...]  #: parameter values in the spec's order
    kind: str  #: "closed-form" or "sampled"
    data: tuple[float, ...]  #: what the jet evaluator reads: parameter values or Fourier data
    jet_symbol: str  #: the C jet evaluator's name
    python_jet: Callable[[int, Any, Any], list] = field(compare=False, repr=False)
    extra: native.Extra | None = None  #: the module holding a user track's jet
    extent: float = 0.0  #: lap (closed) or length (open) in s

    @property
    def name(self) -> str:
        """The track's name."""
        return self.spec.name

    @property
    def coordinate(self) -> str:
        """The name of s (e.g. phi)."""
        return self.spec.coordinate

    @property
    def parameters(self) -> dict[str, float]:
        """Parameter values in use."""
        return dict(self.values)

    @property
    def closed(self) -> bool:
        """True for a loop."""
        return self.spec.closed

    def jet_ns(self, order: int, s: Any, ns: Any) -> list:
        """The jet (layout.N_JET entries) at s, on NumPy arrays or CasADi SX (``ns``)."""
        return self.python_jet(order, s, ns)

    def jet(
        self, s: FloatArray, order: int = layout.JET_ORDER, backend: str = "native"
    ) -> FloatArray:
        """The jet at the points s, shape (n, layout.N_JET); or layout.JET_WITH_NORMAL into
        ``order`` for the surface normal too."""
        s = np.ascontiguousarray(np.asarray(s, dtype=float).reshape(-1))
        geometry = self.native_geometry() if backend == "native" else None
        if geometry is None:
            cols = self.jet_ns(order, s, np)
            return np.stack([np.broadcast_to(np.asarray(c, float), s.shape) for c in cols], 1)
        lib, gid = geometry
        out = np.zeros((s.shape[0], layout.N_JET))
        ffi = lib.ffi
        status = lib.lib.pt_jets(
            gid, order, s.shape[0], ffi.from_buffer("double[]", s),
            ffi.from_buffer("double[]", out, require_writable=True),
        )  # fmt: skip
        if status != 0:
            raise RuntimeError(f"geometry {gid} is unknown to the native library")
        return out

    def library(self) -> native.NativeLibrary | None:
        """The native library that rides this track (with its jet's module, for a user's
        closed-form track), or None for the Python fallback."""
        if self.extra is not None and native.library(self.extra) is None:
            return None
        return native.library()

    def native_geometry(self) -> tuple[native.NativeLibrary, int] | None:
        """(library, geometry id) of this track, registering it on first use; None: fallback."""
        lib = self.library()
        if lib is None:
            return None
        holder = lib if self.extra is None else native.library(self.extra)
        assert holder is not None, "library() checked the jet's module"
        return lib, _register(lib, holder, self.jet_symbol, self.data)

    def defaults_raw(self) -> dict[str, Any]:
        """The track's [defaults] as written (x0 and v0 resolved by
        :func:`pumptrack.tracks.start.initial_state`)."""
        return dict(self.spec.defaults)

    def as_dict(self) -> dict[str, Any]:
        """What summary.json records of the track."""
        return {
            "name": self.name,
            "source": self.spec.source,
            "spec_hash": self.spec.digest,
            "kind": self.kind,
            "coordinate": self.coordinate,
            "closed": self.closed,
            "lap" if self.closed else "length": self.extent,
            "parameters": self.parameters,
            "units": self.spec.units,
        }


#: Points per lap (or length) of the check of a track's jet with its parameter values.
CHECK_POINTS = 2001


def check_jet(track: Track) -> None:
    """Refuse a track whose jet, with these parameter values, is degenerate somewhere on the lap
    or length: not finite (e.g. a zero rider vector normalised) or a zero tangent dc/ds."""
    s = np.linspace(0.0, track.extent, CHECK_POINTS)
    with np.errstate(all="ignore"):
        jet = track.jet(s, 1 | layout.JET_WITH_NORMAL, "python")
    centre, tangent = jet[:, :3], jet[:, 3:6]
    n = jet[:, layout.N_JET_C : layout.JET_NU]
    finite = np.all(np.isfinite(centre), axis=1) & np.all(np.isfinite(tangent), axis=1)
    size = max(1.0, float(np.max(np.abs(centre[finite]), initial=0.0)))
    speed = np.linalg.norm(tangent, axis=1)
    for bad, what in (
        (~finite, "the centreline or its tangent is not finite"),
        (~np.all(np.isfinite(n), axis=1), "the rider direction is not finite or zero"),
        (~np.all(np.isfinite(jet[:, layout.JET_NU :]), axis=1), "the surface normal is not finite"),
        (speed < 1e-9 * size, "the tangent dc/ds is zero"),
    ):
        if np.any(bad):
            at = s[int(np.argmax(bad))]
            raise TrackError(f"{track.spec.source}: {what} at {track.coordinate} = {at:.6g}")


_REGISTER_LOCK = threading.Lock()
_REGISTERED: dict[tuple[str, str, tuple[float, ...]], int] = {}


def _register(
    lib: native.NativeLibrary, holder: native.NativeLibrary, symbol: str, data: tuple[float, ...]
) -> int:
    """Geometry id of (evaluator, data) in this library, added on first use; the evaluator is
    ``symbol`` of ``holder`` (the library itself, or a user track's jet module)."""
    key = (str(lib.path), symbol, data)
    with _REGISTER_LOCK:
        if key not in _REGISTERED:
            address = holder.ffi.cast("uintptr_t", holder.ffi.addressof(holder.lib, symbol))
            fn = lib.ffi.cast("pt_jet_fn", int(address))
            buf = np.ascontiguousarray(data, dtype=float)
            gid = lib.lib.pt_geometry_add(fn, buf.shape[0], lib.ffi.from_buffer("double[]", buf))
            if gid < 0:
                raise RuntimeError("the native geometry registry is full")
            _REGISTERED[key] = gid
        return _REGISTERED[key]


def fourier_jet(data: tuple[float, ...]) -> Callable[[int, Any, Any], list]:
    """The Python jet of a sampled track."""
    arr = np.asarray(data, dtype=float)
    return lambda order, s, ns: fourier.jet(order, s, arr, ns)


def closed_form_jet(
    module: Any, ident: str, q: tuple[float, ...]
) -> Callable[[int, Any, Any], list]:
    """The Python jet of a closed-form track from its generated module."""
    names = [f"jet_{ident}_o{k}" for k in range(1, layout.JET_ORDER + 1)]
    kernels = [getattr(module, n) for n in names]
    index = [module.OUT_INDEX[n] for n in names]
    normal_kernel = getattr(module, f"jet_{ident}_nu")
    normal_index = module.OUT_INDEX[f"jet_{ident}_nu"]

    def jet(order: int, s: Any, ns: Any) -> list:
        k = min(max(order & (layout.JET_WITH_NORMAL - 1), 1), layout.JET_ORDER) - 1
        raw: list = [0.0] * layout.N_RAW
        for i, value in zip(index[k], kernels[k]([s], list(q), ns), strict=True):
            raw[i] = value
        with_normal = bool(order & layout.JET_WITH_NORMAL)
        if with_normal:
            for i, value in zip(normal_index, normal_kernel([s], list(q), ns), strict=True):
                raw[i] = value
        normal = module.NORMAL_COMPOSITION if with_normal else None
        return compose.compose(module.COMPOSITION, normal, raw, ns)

    return jet

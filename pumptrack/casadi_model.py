"""The model as CasADi Functions: native external code, or SX from the generated Python kernels.

``model_functions(params, h, backend, track)`` returns ``ode(x, u) -> x'``,
``step(x, u, dt) -> x_next`` (one RK4 step of size dt, differentiable in dt too, for free-time
problems; ``step(x, u)`` is the step of size h), ``horizon(n)``:
``(X[4 x n], U[1 x n]) -> Y[4 x n]``, the step h of every column, as a multiple-shooting NLP
needs it, and ``horizon_dt(n)``: ``(X, U, H[1 x n]) -> Y``, the step H[k] on column k (h = T/N
with T free). With ``backend="native"`` they call the library's CasADi external functions
``pt_ode``, ``pt_rk4``, ``pt_rk4_dt``, ``pt_rk4_horizon`` and ``pt_rk4_horizon_dt`` (with
``jac_``, ``adj1_`` and ``jac_adj1_`` variants, so first and second derivatives, those in the
step included, are native too) on the track's registered geometry; with ``backend="python"``
they are SX expressions of the generated kernels and the track's jet, differentiated by CasADi,
and the horizons are the steps mapped. All can be used in any CasADi problem.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from pumptrack import dynamics, layout, native
from pumptrack.integrator import rk4_step, stages
from pumptrack.params import Params
from pumptrack.sources import generated_module
from pumptrack.tracks import Track


class Step(ca.Function):
    """(x[4], u, dt) -> x(t + dt)[4], differentiable in dt; ``step(x, u)`` is the step of size
    h (the fixed-step function, whose derivatives skip dt). dt also defaults to h in a call by
    name."""

    def __init__(self, free: ca.Function, fixed: ca.Function) -> None:
        super().__init__(free)
        self.fixed = fixed

    def __call__(self, *args, **kwargs):
        if len(args) == 2 and not kwargs:
            return self.fixed(*args)
        return super().__call__(*args, **kwargs)


@dataclass(frozen=True)
class ModelFunctions:
    """CasADi functions of the model with the parameters (and the default step h) fixed."""

    ode: ca.Function  #: (x[4], u) -> x'[4]
    step: Step  #: (x[4], u[, dt = h]) -> x(t + dt)[4]
    horizon: Callable[[int], ca.Function]  #: n -> ((X[4 x n], U[1 x n]) -> Y[4 x n])
    #: n -> ((X[4 x n], U[1 x n], H[1 x n]) -> Y[4 x n]), step H[k] on column k
    horizon_dt: Callable[[int], ca.Function]
    backend: str  #: "native" or "python"
    h: float  #: default step of ``step`` and the step of ``horizon`` [s]


def _step(name: str, x, u, dt, x_next, h: float) -> ca.Function:
    """(x, u, dt) -> x_next of symbols x, u, dt (SX or MX), dt defaulting to h by name."""
    return ca.Function(
        name, [x, u, dt], [x_next], ["x", "u", "dt"], ["x_next"], {"default_in": [0.0, 0.0, h]}
    )


def sx_rhs(params: Params, track: Track) -> ca.Function:
    """x' = f(x, u) as an SX Function built from the generated Python kernels."""
    x, u = ca.SX.sym("x", layout.N_STATE), ca.SX.sym("u")
    z = [x[i] for i in range(layout.N_STATE)] + [u]
    p = params.as_array()
    kernel = layout.dynamics_kernel("rhs", p)
    jet = track.jet_ns(layout.KERNEL_JET_ORDER[kernel], x[0], ca)
    out = getattr(generated_module(), kernel)(z, jet, list(p), ca)
    return ca.Function("ode", [x, u], [ca.vertcat(*out)], ["x", "u"], ["xdot"])


def functions_of(
    ode: ca.Function, h: float, backend: str = "python", sym: Any = ca.SX
) -> ModelFunctions:
    """The step and the horizons (mapped steps) of an ODE ``(x, u) -> x'`` of any sizes, in
    symbols of ``sym`` (SX, or MX where the ODE calls external code)."""
    x, u = sym.sym("x", ode.size1_in(0)), sym.sym("u", ode.size1_in(1))
    dt = sym.sym("dt")
    fixed = ca.Function(
        "step", [x, u], [rk4_step(lambda xx, uu: ode(xx, uu), x, u, h)], ["x", "u"], ["x_next"]
    )
    free = _step("step", x, u, dt, rk4_step(lambda xx, uu: ode(xx, uu), x, u, dt), h)
    return ModelFunctions(
        ode=ode,
        step=Step(free, fixed),
        horizon=fixed.map,
        horizon_dt=free.map,
        backend=backend,
        h=h,
    )


def stage_path_step(
    ode: ca.Function, quantities_at: Callable[[Any, Any], list], h: float, free: bool,
    sym: Any = ca.SX,
) -> ca.Function:  # fmt: skip
    """(x, u[, dt]) -> Q[4 n_q] of an ODE: ``quantities_at(w, u)``, layout.PATH_QUANTITIES at a
    stage state w, on the four RK4 stages, stage-major (symbols of ``sym``, as
    :func:`functions_of`)."""
    x, u = sym.sym("x", ode.size1_in(0)), sym.sym("u", ode.size1_in(1))
    dt = sym.sym("dt")
    quantities = []
    for w in stages(ode, x, u, dt if free else h)[0]:
        quantities += quantities_at(w, u)
    inputs, names = ([x, u, dt], ["x", "u", "dt"]) if free else ([x, u], ["x", "u"])
    return ca.Function("path_step", inputs, [ca.vertcat(*quantities)], names, ["Q"])


def external(name: str, lib: native.NativeLibrary | None) -> ca.Function:
    """A CasADi external function of a native library (raises when it is unavailable)."""
    if lib is None:
        raise native.NativeUnavailable("the native library is not available")
    return ca.external(name, str(lib.path))


#: pt_set_horizon chooses the sparsity the next horizon external reads: one at a time.
_HORIZON_LOCK = threading.Lock()
#: Per (library, horizon length, external), the external and every derivative level, loaded
#: while the patterns were the ones for that length. CasADi caches derivative functions only
#: weakly: holding them here keeps it from reloading one later, when pt_set_horizon may have
#: chosen another length.
_HORIZON_EXTERNALS: dict[tuple[str, int, str], tuple[ca.Function, ...]] = {}


def _horizon_external(lib: native.NativeLibrary, n: int, name: str) -> ca.Function:
    """The external ``name`` (pt_rk4_horizon or pt_rk4_horizon_dt) for n intervals."""
    key = (str(lib.path), n, name)
    with _HORIZON_LOCK:
        if key not in _HORIZON_EXTERNALS:
            if lib.lib.pt_set_horizon(n) != 0:
                raise MemoryError(f"cannot allocate the sparsity patterns of a horizon of {n}")
            ext = ca.external(name, str(lib.path))
            adj = ext.reverse(1)
            _HORIZON_EXTERNALS[key] = (ext, ext.jacobian(), adj, adj.jacobian())
    return _HORIZON_EXTERNALS[key][0]


def constants(params: Params, h: float, geometry: int, n: int | None = None) -> ca.DM:
    """The externals' constant input c (pumptrack.layout): p, h, geometry id[, N]."""
    c = np.zeros(layout.N_C_STEP if n is None else layout.N_C_HORIZON)
    c[: layout.N_PARAMS] = params.as_array()
    c[layout.C_H], c[layout.C_GEOMETRY] = h, geometry
    if n is not None:
        c[layout.C_N] = n
    return ca.DM(c)


def native_horizon(
    params: Params, h: float, n: int, track: Track, free: bool = False
) -> ca.Function:
    """(X[4 x n], U[1 x n]) -> Y[4 x n] in one native call, with native derivatives; with
    ``free``, (X, U, H[1 x n]) -> Y, the step H[k] on interval k (h is then unused)."""
    if not (isinstance(n, int) and n > 0):
        raise ValueError(f"horizon length must be a positive integer, got {n!r}")
    geometry = track.native_geometry()
    if geometry is None:
        raise native.NativeUnavailable("the native library is not available")
    lib, gid = geometry
    ext = _horizon_external(lib, n, "pt_rk4_horizon_dt" if free else "pt_rk4_horizon")
    X, U, H = ca.MX.sym("X", layout.N_STATE, n), ca.MX.sym("U", 1, n), ca.MX.sym("H", 1, n)
    c = constants(params, h, gid, n)
    if free:
        return ca.Function("horizon_dt", [X, U, H], [ext(X, U, H, c)], ["X", "U", "H"], ["Y"])
    return ca.Function("horizon", [X, U], [ext(X, U, c)], ["X", "U"], ["Y"])


def _native_functions(params: Params, h: float, track: Track) -> ModelFunctions:
    geometry = track.native_geometry()
    assert geometry is not None
    lib, gid = geometry
    ode_ext, rk4_ext = external("pt_ode", lib), external("pt_rk4", lib)
    rk4_dt_ext = external("pt_rk4_dt", lib)
    x, u, dt = ca.MX.sym("x", layout.N_STATE), ca.MX.sym("u"), ca.MX.sym("dt")
    c = constants(params, h, gid)
    ode = ca.Function("ode", [x, u], [ode_ext(x, u, c)], ["x", "u"], ["xdot"])
    fixed = ca.Function("step", [x, u], [rk4_ext(x, u, c)], ["x", "u"], ["x_next"])
    free = _step("step", x, u, dt, rk4_dt_ext(x, u, dt, c), h)
    return ModelFunctions(
        ode=ode,
        step=Step(free, fixed),
        horizon=lambda n: native_horizon(params, h, n, track),
        horizon_dt=lambda n: native_horizon(params, h, n, track, free=True),
        backend="native",
        h=h,
    )


def path_step(
    params: Params,
    h: float,
    backend: str = "native",
    track: Track | None = None,
    free: bool = False,
) -> ca.Function:
    """(x[4], u) -> Q[4 n_q]: the contact quantities the OCP constrains (layout.PATH_QUANTITIES,
    n_q of them) at the four stages of the RK4 step of size h, stage-major; with ``free``,
    (x, u, dt) -> Q on a step of size dt (free-time problems).

    Native: the library's ``pt_path`` (``pt_path_dt``) external, exact first and second
    derivatives through the stages (generated ``contact_hess`` kernel and forward mode over the
    step, in dt too); Python: SX of the generated kernels.
    """
    track = dynamics.default_track(track)
    names = ["x", "u", "dt"] if free else ["x", "u"]
    if dynamics.resolve_backend(backend, track) == "native":
        geometry = track.native_geometry()
        assert geometry is not None
        lib, gid = geometry
        xm, um, dtm = ca.MX.sym("x", layout.N_STATE), ca.MX.sym("u"), ca.MX.sym("dt")
        c = constants(params, h, gid)
        if free:
            out = external("pt_path_dt", lib)(xm, um, dtm, c)
            return ca.Function("path_step", [xm, um, dtm], [out], names, ["Q"])
        out = external("pt_path", lib)(xm, um, c)
        return ca.Function("path_step", [xm, um], [out], names, ["Q"])
    p = list(params.as_array())

    def quantities_at(w: ca.SX, u: ca.SX) -> list:
        z = [w[i] for i in range(layout.N_STATE)] + [u]
        jet = track.jet_ns(layout.KERNEL_JET_ORDER["contact"], w[0], ca)
        return path_quantities(generated_module().contact(z, jet, p, ca))

    return stage_path_step(sx_rhs(params, track), quantities_at, h, free)


def path_quantities(contact: list) -> list:
    """The contact kernel's outputs the OCP's path constraints read (layout.PATH_QUANTITIES)."""
    blocks = layout.KERNEL_OUTPUTS["contact"]
    return [contact[blocks[name][0]] for name in layout.PATH_QUANTITIES]


def model_functions(
    params: Params | None = None,
    h: float = 0.01,
    backend: str = "native",
    track: Track | None = None,
) -> ModelFunctions:
    """The ODE and its RK4 step as CasADi Functions on the chosen backend and track."""
    params = params or Params()
    track = dynamics.default_track(track)
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"step size h must be positive and finite, got {h!r} s")
    if dynamics.resolve_backend(backend, track) == "native":
        return _native_functions(params, h, track)
    return functions_of(sx_rhs(params, track), h)

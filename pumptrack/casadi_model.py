"""The model as CasADi Functions: native external code, or SX from the generated Python kernels.

``model_functions(params, h, backend)`` returns ``ode(x, u) -> x'``, ``step(x, u) -> x_next``
(one RK4 step of size h) and ``horizon(n)``: ``(X[4 x n], U[1 x n]) -> Y[4 x n]``, the step of
every column, as a multiple-shooting NLP needs it. With ``backend="native"`` they call the
library's CasADi external functions ``pt_ode``, ``pt_rk4`` and ``pt_rk4_horizon`` (with
``jac_``, ``adj1_`` and ``jac_adj1_`` variants, so first and second derivatives are native too);
with ``backend="python"`` they are SX expressions of the generated kernels, differentiated by
CasADi, and ``horizon(n)`` is ``step.map(n)``. All can be used in any CasADi problem.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pumptrack import dynamics, native
from pumptrack.integrator import rk4_step
from pumptrack.params import Params
from pumptrack.sources import generated_module


@dataclass(frozen=True)
class ModelFunctions:
    """CasADi functions of the model with the parameters and step fixed."""

    ode: ca.Function  #: (x[4], u) -> x'[4]
    step: ca.Function  #: (x[4], u) -> x(t + h)[4]
    horizon: Callable[[int], ca.Function]  #: n -> ((X[4 x n], U[1 x n]) -> Y[4 x n])
    backend: str  #: "native" or "python"
    h: float  #: step of ``step`` [s]


def sx_rhs(params: Params) -> ca.Function:
    """x' = f(x, u) as an SX Function built from the generated Python kernel."""
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    z = [x[0], x[1], x[2], x[3], u]
    out = generated_module().rhs(z, list(params.as_array()), ca)
    return ca.Function("ode", [x, u], [ca.vertcat(*out)], ["x", "u"], ["xdot"])


def _python_functions(params: Params, h: float) -> ModelFunctions:
    ode = sx_rhs(params)
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    step = ca.Function(
        "step", [x, u], [rk4_step(lambda xx, uu: ode(xx, uu), x, u, h)], ["x", "u"], ["x_next"]
    )
    return ModelFunctions(ode=ode, step=step, horizon=step.map, backend="python", h=h)


def external(name: str) -> ca.Function:
    """A CasADi external function of the native library (raises when it is unavailable)."""
    lib = native.library()
    if lib is None:
        raise native.NativeUnavailable("the native library is not available")
    return ca.external(name, str(lib.path))


#: pt_set_horizon chooses the sparsity the next pt_rk4_horizon external reads: one at a time.
_HORIZON_LOCK = threading.Lock()
#: Per horizon length, the external and every derivative level, loaded while the patterns were
#: the ones for that length. CasADi caches derivative functions only weakly: holding them here
#: keeps it from reloading one later, when pt_set_horizon may have chosen another length.
_HORIZON_EXTERNALS: dict[int, tuple[ca.Function, ...]] = {}


def _horizon_external(n: int) -> ca.Function:
    lib = native.library()
    if lib is None:
        raise native.NativeUnavailable("the native library is not available")
    with _HORIZON_LOCK:
        if n not in _HORIZON_EXTERNALS:
            if lib.lib.pt_set_horizon(n) != 0:
                raise MemoryError(f"cannot allocate the sparsity patterns of a horizon of {n}")
            ext = ca.external("pt_rk4_horizon", str(lib.path))
            adj = ext.reverse(1)
            _HORIZON_EXTERNALS[n] = (ext, ext.jacobian(), adj, adj.jacobian())
    return _HORIZON_EXTERNALS[n][0]


def native_horizon(params: Params, h: float, n: int) -> ca.Function:
    """(X[4 x n], U[1 x n]) -> Y[4 x n] in one native call, with native derivatives."""
    if not (isinstance(n, int) and n > 0):
        raise ValueError(f"horizon length must be a positive integer, got {n!r}")
    ext = _horizon_external(n)
    X, U = ca.MX.sym("X", 4, n), ca.MX.sym("U", 1, n)
    c = ca.DM(np.concatenate([params.as_array(), [h, n]]))
    return ca.Function("horizon", [X, U], [ext(X, U, c)], ["X", "U"], ["Y"])


def _native_functions(params: Params, h: float) -> ModelFunctions:
    p = params.as_array()
    ode_ext, rk4_ext = external("pt_ode"), external("pt_rk4")
    x, u = ca.MX.sym("x", 4), ca.MX.sym("u")
    ode = ca.Function("ode", [x, u], [ode_ext(x, u, ca.DM(p))], ["x", "u"], ["xdot"])
    c = ca.DM(np.append(p, h))
    step = ca.Function("step", [x, u], [rk4_ext(x, u, c)], ["x", "u"], ["x_next"])
    return ModelFunctions(
        ode=ode,
        step=step,
        horizon=lambda n: native_horizon(params, h, n),
        backend="native",
        h=h,
    )


def model_functions(
    params: Params | None = None, h: float = 0.01, backend: str = "native"
) -> ModelFunctions:
    """The ODE and its RK4 step as CasADi Functions on the chosen backend."""
    params = params or Params()
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"step size h must be positive and finite, got {h!r} s")
    if dynamics.resolve_backend(backend) == "native":
        return _native_functions(params, h)
    return _python_functions(params, h)

"""The model as CasADi Functions: native external code, or SX from the generated Python kernels.

``model_functions(params, h, backend)`` returns ``ode(x, u) -> x'`` and ``step(x, u) -> x_next``
(one RK4 step of size h). With ``backend="native"`` both call the library's CasADi external
functions ``pt_ode`` / ``pt_rk4`` (with ``jac_`` and ``jac_jac_`` variants, so first and second
derivatives are native too); with ``backend="python"`` they are SX expressions of the generated
kernels, differentiated by CasADi. Either pair can be used in any CasADi problem.
"""

from __future__ import annotations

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
    return ModelFunctions(ode=ode, step=step, backend="python", h=h)


def external(name: str) -> ca.Function:
    """A CasADi external function of the native library (raises when it is unavailable)."""
    lib = native.library()
    if lib is None:
        raise native.NativeUnavailable("the native library is not available")
    return ca.external(name, str(lib.path))


def _native_functions(params: Params, h: float) -> ModelFunctions:
    p = params.as_array()
    ode_ext, rk4_ext = external("pt_ode"), external("pt_rk4")
    x, u = ca.MX.sym("x", 4), ca.MX.sym("u")
    ode = ca.Function("ode", [x, u], [ode_ext(x, u, ca.DM(p))], ["x", "u"], ["xdot"])
    c = ca.DM(np.append(p, h))
    step = ca.Function("step", [x, u], [rk4_ext(x, u, c)], ["x", "u"], ["x_next"])
    return ModelFunctions(ode=ode, step=step, backend="native", h=h)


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

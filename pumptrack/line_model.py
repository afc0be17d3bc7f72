"""The model on a free line: the ground's dynamics with the line's states riding along.

State ``(s, s', l, l', w, w', w'')`` (pumptrack.layout: LINE_STATE after the ground's) and inputs
``(u, v)``, ``u = l''`` and ``v = w'''``, the line's third derivative in s. The line's states
are derivatives in s carried along in time,

    d/dt w = w' s',   d/dt w' = w'' s',   d/dt w'' = v s',

so that on a ride with s' > 0 the line is a curve on the surface, w(s), and not a position
prescribed in time: the ground's force across it does no work (the energy with u = 0 is
conserved, tested). The first four rows are the generated ``rhs`` kernel on the line's jet
(:class:`pumptrack.tracks.surface_line.SurfaceLine`), so every limit and loss of the fixed line
reads the chosen line through the same ``contact`` kernel (:mod:`pumptrack.line_native`).
``backend="native"``: those point functions compiled (CasADi's C, once per track), the RK4
step CasADi's around them; ``"python"``: SX throughout, differentiated by CasADi.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from pumptrack import layout, native
from pumptrack.arrays import FloatArray
from pumptrack.casadi_model import ModelFunctions, functions_of, stage_path_step
from pumptrack.line_native import externals, ground_point, jet_at, point_functions
from pumptrack.params import Params
from pumptrack.sources import generated_module
from pumptrack.tracks.surface_line import SurfaceLine

Point = Callable[[ca.MX, ca.MX], ca.MX]


def _bound(ode: ca.Function, p: FloatArray, sym: Any) -> ca.Function:
    """(x[7], u[2]) -> x'[7]: the point ODE (x, u, p) with these parameters, in ``sym``."""
    x, u = sym.sym("x", layout.N_LINE_STATE), sym.sym("u", layout.N_LINE_INPUT)
    return ca.Function("ode", [x, u], [ode(x, u, p)], ["x", "u"], ["xdot"])


def _points(params: Params, line: SurfaceLine, backend: str) -> tuple[ca.Function, Point, Any, str]:
    """The ODE as a Function of (x, u), the path quantities at a point, the symbol type and
    the backend that runs (native falls back to python, said on stderr)."""
    p = params.as_array()
    lossy = layout.lossy(p)
    if backend == "native" and not native.forced_python():
        try:
            ode, contact = externals(line, lossy)
        except native.NativeUnavailable as exc:
            print(f"pumptrack: the free line runs on CasADi's SX: {exc}", file=sys.stderr)
        else:
            return _bound(ode, p, ca.MX), lambda w, v: contact(w, v, p), ca.MX, "native"
    ode, contact = point_functions(line, lossy)
    return _bound(ode, p, ca.SX), lambda w, v: contact(w, v, p), ca.SX, "python"


def line_rhs(params: Params, line: SurfaceLine) -> ca.Function:
    """(x[7], u[2]) -> x'[7] on a free line (module docstring), SX."""
    return _points(params, line, "python")[0]


def line_functions(
    params: Params, h: float, line: SurfaceLine, backend: str = "native"
) -> ModelFunctions:
    """The ODE, its RK4 step and the horizons on a free line."""
    fn, _, sym, ran = _points(params, line, backend)
    return functions_of(fn, h, ran, sym)


def line_path_step(
    params: Params, h: float, line: SurfaceLine, free: bool = False, backend: str = "native"
) -> ca.Function:
    """The path quantities on the four RK4 stages, as casadi_model.path_step, on the line."""
    fn, contact, sym, _ = _points(params, line, backend)
    return stage_path_step(fn, lambda w, v: ca.vertsplit(contact(w, v)), h, free, sym)


def line_energy(params: Params, line: SurfaceLine) -> ca.Function:
    """(x[7]) -> (kinetic, potential) [J] on the line, from the generated kinematics kernel."""
    x = ca.SX.sym("x", layout.N_LINE_STATE)
    blocks = layout.KERNEL_OUTPUTS["kinematics"]
    out = generated_module().kinematics(
        ground_point(x), jet_at(line, x), list(params.as_array()), ca
    )
    energies = [out[blocks[k][0]] for k in ("kinetic", "potential")]
    return ca.Function("line_energy", [x], energies, ["x"], ["kinetic", "potential"])


def on_path(line: SurfaceLine, x: FloatArray) -> FloatArray:
    """Ground states (n, 4) extended by the file's own path at their s: (n, 7)."""
    x = np.atleast_2d(np.asarray(x, float))
    path = line.path(x[:, 0])[:, : len(layout.LINE_STATE)]
    return np.hstack([x[:, : layout.N_STATE], path])

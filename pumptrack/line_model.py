"""The model on a free line: the ground's dynamics with the line's states riding along.

State ``(s, s', l, l', w, w', w'')`` (pumptrack.layout: LINE_STATE after the ground's) and inputs
``(u, v)``, ``u = l''`` and ``v = w'''``, the line's third derivative in s. The line's states
are derivatives in s carried along in time,

    d/dt w = w' s',   d/dt w' = w'' s',   d/dt w'' = v s',

so that on a ride with s' > 0 the line is a curve on the surface, w(s), and not a position
prescribed in time: the ground's force across it does no work (the energy with u = 0 is
conserved, tested). The first four rows are the generated ``rhs`` kernel on the line's jet
(:class:`pumptrack.tracks.surface_line.SurfaceLine`), so every limit and loss of the fixed line
reads the chosen line through the same ``contact`` kernel. SX throughout, differentiated by
CasADi (no native kernels for a free line).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.casadi_model import ModelFunctions, sx_functions, sx_path_step
from pumptrack.params import Params
from pumptrack.sources import generated_module
from pumptrack.tracks.surface_line import SurfaceLine


def _ground(x: ca.SX, u: ca.SX) -> list:
    """The ground model's point z = (s, s', l, l', u) of a free line's state and inputs."""
    return [x[i] for i in range(layout.N_STATE)] + [u[0]]


def _jet(line: SurfaceLine, x: ca.SX) -> list:
    w = layout.LINE_W
    return line.jet(x[0], x[w], x[w + 1], x[w + 2])


def line_rhs(params: Params, line: SurfaceLine) -> ca.Function:
    """(x[7], u[2]) -> x'[7] on a free line (module docstring)."""
    x = ca.SX.sym("x", layout.N_LINE_STATE)
    u = ca.SX.sym("u", layout.N_LINE_INPUT)
    p = params.as_array()
    kernel = getattr(generated_module(), layout.dynamics_kernel("rhs", p))
    ground = kernel(_ground(x, u), _jet(line, x), list(p), ca)
    w, ds = layout.LINE_W, x[1]
    carried = [x[w + 1] * ds, x[w + 2] * ds, u[1] * ds]
    return ca.Function("ode", [x, u], [ca.vertcat(*ground, *carried)], ["x", "u"], ["xdot"])


def line_functions(params: Params, h: float, line: SurfaceLine) -> ModelFunctions:
    """The ODE, its RK4 step and the horizons on a free line (SX, backend "python")."""
    return sx_functions(line_rhs(params, line), h)


def line_path_step(params: Params, h: float, line: SurfaceLine, free: bool = False) -> ca.Function:
    """The contact quantities on the four RK4 stages, as casadi_model.path_step, on the line."""
    p = list(params.as_array())

    def contact(w: ca.SX, u: ca.SX) -> list:
        return generated_module().contact(_ground(w, u), _jet(line, w), p, ca)

    return sx_path_step(line_rhs(params, line), contact, h, free)


def line_energy(params: Params, line: SurfaceLine) -> ca.Function:
    """(x[7]) -> (kinetic, potential) [J] on the line, from the generated kinematics kernel."""
    x = ca.SX.sym("x", layout.N_LINE_STATE)
    blocks = layout.KERNEL_OUTPUTS["kinematics"]
    z = _ground(x, ca.SX.zeros(layout.N_LINE_INPUT))
    out = generated_module().kinematics(z, _jet(line, x), list(params.as_array()), ca)
    energies = [out[blocks[k][0]] for k in ("kinetic", "potential")]
    return ca.Function("line_energy", [x], energies, ["x"], ["kinetic", "potential"])


def on_path(line: SurfaceLine, x: FloatArray) -> FloatArray:
    """Ground states (n, 4) extended by the file's own path at their s: (n, 7)."""
    x = np.atleast_2d(np.asarray(x, float))
    path = line.path(x[:, 0])[:, : len(layout.LINE_STATE)]
    return np.hstack([x[:, : layout.N_STATE], path])

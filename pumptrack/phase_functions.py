"""The hybrid model's pieces of a multi-phase OCP as CasADi Functions, with exact derivatives.

- ground steps: the native RK4 external of the paper's model (:mod:`pumptrack.casadi_model`,
  free step ``pt_rk4_dt``) and the normal force N at its four RK4 stages
  (``pt_path_dt``): native first and second derivatives, the step's included;
- flight steps: RK4 over CasADi SX of the generated flight kernel (``flight_rhs`` in
  ``generated/pumptrack_hybrid.py``, on the track's SX jet), with the gap at the four stages;
  CasADi's AD differentiates them exactly (a test compares the AD Jacobian of flight_rhs with
  the emitted flight_rhs_jac);
- the landing map: the generated ``impact`` kernel over SX (the state after a plastic landing).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from pumptrack import layout
from pumptrack.casadi_model import model_functions, path_step
from pumptrack.hybrid_model import hybrid_module
from pumptrack.integrator import STAGE_WEIGHTS, stages
from pumptrack.params import Params
from pumptrack.tracks import Track

NF = layout.N_FLIGHT
#: Where N lies in the path quantities of a stage (pumptrack.layout.PATH_QUANTITIES).
PATH_N = layout.PATH_QUANTITIES.index("N")


def _sx_kernel(name: str, z: ca.SX, track: Track, params: Params, e: float) -> list:
    """A hybrid kernel's outputs as SX at the symbolic point z_f (7)."""
    jet = track.jet_ns(layout.HYBRID_KERNEL_JET_ORDER[name], z[0], ca)
    zs = [z[i] for i in range(layout.N_FLIGHT_Z)]
    return getattr(hybrid_module(), name)(zs, jet, list(params.as_array()), [e], ca)


#: The path quantities a flight phase has (layout.PATH_QUANTITIES but the ground's N, T, S):
#: the link power and the push along the link from the flight kernel, the link's rate l'.
FLIGHT_QUANTITIES: tuple[str, ...] = ("P_link", "F_link", "v_link")


def flight_step(params: Params, track: Track, quantities: tuple[str, ...] = ()) -> ca.Function:
    """(x_f[6], u, dt) -> (x_f(t + dt)[6], gap at the four RK4 stages[4], then each of
    ``quantities`` (of FLIGHT_QUANTITIES) there[4]): one RK4 step of the flight dynamics of free
    size dt (the integrator's tableau, pumptrack.integrator)."""
    x, u, dt = ca.SX.sym("x", NF), ca.SX.sym("u"), ca.SX.sym("dt")
    offset = layout.HYBRID_KERNEL_OUTPUTS["flight_rhs"]["f"][0]
    blocks = layout.HYBRID_KERNEL_OUTPUTS["flight_kinematics"]

    def f(w: ca.SX) -> ca.SX:
        return ca.vertcat(*_sx_kernel("flight_rhs", ca.vertcat(w, u), track, params, 0.0))[
            offset : offset + NF
        ]

    def quantity(name: str, w: ca.SX) -> ca.SX:
        if name == "v_link":
            return w[layout.FLIGHT_STATE.index("dl")]
        return _sx_kernel("flight_kinematics", ca.vertcat(w, u), track, params, 0.0)[
            blocks[name][0]
        ]

    points, slopes = stages(lambda w, _: f(w), x, u, dt)
    x_next = x + dt * sum((wt * k for wt, k in zip(STAGE_WEIGHTS, slopes, strict=True)), ca.SX(0))
    gaps = [w[layout.FLIGHT_GAP] for w in points]
    outputs = [x_next, ca.vertcat(*gaps)]
    outputs += [ca.vertcat(*(quantity(name, w) for w in points)) for name in quantities]
    names = ["x_next", "gap", *quantities]
    return ca.Function("flight_step", [x, u, dt], outputs, ["x", "u", "dt"], names)


def landing(params: Params, track: Track) -> ca.Function:
    """(x_f[6] on the surface, u) -> the ground state (s, s'+, l, l') after a plastic landing
    (e = 0: the bike's normal velocity relative to the ground removed, derive/impact.py)."""
    x, u = ca.SX.sym("x", NF), ca.SX.sym("u")
    out = _sx_kernel("impact", ca.vertcat(x, u), track, params, 0.0)
    ds_plus = out[layout.HYBRID_KERNEL_OUTPUTS["impact"]["ds_plus"][0]]
    s, l, dl = (x[layout.FLIGHT_STATE.index(n)] for n in ("s", "l", "dl"))
    after = ca.vertcat(s, ds_plus, l, dl)
    return ca.Function("landing", [x, u], [after], ["x", "u"], ["x_plus"])


@dataclass(frozen=True)
class PhaseFunctions:
    """Everything a multi-phase OCP evaluates on one track with one set of parameters."""

    #: (x[4], u, dt) -> x(t + dt): the paper's model, one RK4 step of free size (mapped per
    #: phase: the native horizon externals hold one horizon length at a time)
    ground_step: ca.Function
    ground_path: ca.Function  #: (x[4], u, dt) -> the path quantities at the 4 stages
    flight: ca.Function  #: flight_step
    #: the quantities flight_step gives after the gap (of FLIGHT_QUANTITIES), in order
    flight_quantities: tuple[str, ...]
    landing: ca.Function  #: landing
    backend: str

    def normal_force(self, x: ca.MX, u: ca.MX) -> ca.MX:
        """N at the ground state x with input u (the first stage's, which is x itself)."""
        return self.ground_path(x, u, 1.0)[PATH_N]


def phase_functions(
    params: Params, track: Track, backend: str = "native", quantities: tuple[str, ...] = ()
) -> PhaseFunctions:
    """The ground (native, or SX on the Python backend), flight (with ``quantities``, of
    FLIGHT_QUANTITIES, at its stages) and landing functions."""
    ground = model_functions(params, 0.01, backend, track)
    path = path_step(params, 0.01, ground.backend, track, free=True)
    flight = flight_step(params, track, quantities)
    return PhaseFunctions(ground.step, path, flight, quantities, landing(params, track),
                          ground.backend)  # fmt: skip

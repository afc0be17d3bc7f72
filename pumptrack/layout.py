"""The one home of every array layout shared by SymPy, the generated code, C and Python.

``make derive`` emits these facts into ``generated/pumptrack_layout.h`` for the C sources; the
Python code imports them from here. Nothing else spells out an index.

- State ``x = (s, s', l, l')`` and the differentiated point ``z = (x, u)`` with ``u = l''``; a
  free line's state ``(x, w, w', w'')`` and inputs ``(u, v)``, ``v = w'''`` (derivatives in s).
- Physical parameters ``p = (m_b, m_r, g_grav, c_rr, CdA, rho)``: the model's, whatever the
  track; the last three are the losses (rolling resistance, air drag), zero-loss by default.
- The geometric jet of a track at ``s``: the centreline ``c`` and the rider direction ``n`` with
  their derivatives in ``s`` up to :data:`JET_ORDER`, ``c^(k)_i`` at ``3 k + i`` and ``n^(k)_i`` at
  ``N_JET_C + 3 k + i``; then the unit surface normal ``nu`` at the bike (towards the rider's
  side) to :data:`NU_ORDER`, ``nu^(k)_i`` at ``2 N_JET_C + 3 k + i``, for the contact forces.
- The constant input of the CasADi externals: ``p``, the step ``h``, the geometry id (see
  ``csrc/geometry.c``) and, for the horizon external, the number of intervals ``N``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import numpy as np
    from numpy.typing import NDArray

STATE: tuple[str, ...] = ("s", "ds", "l", "dl")
Z: tuple[str, ...] = (*STATE, "u")
N_STATE = len(STATE)
STATE_L = STATE.index("l")
N_Z = len(Z)
#: Index of s'' in x' = (s', s'', l', u): the one nonlinear row of the dynamics.
ROW_ACC = 1
#: Which entry of z the other (linear) rows of x' copy: s' = z[1], l' = z[3], l'' = z[4].
RHS_COPIES: tuple[int, ...] = (1, -1, 3, 4)

#: A free line's states after the ground's x: the line w(s) across the surface and its first
#: two derivatives in s (pumptrack.line_model); its input after u: v = d^3 w / ds^3.
LINE_STATE: tuple[str, ...] = ("w", "dw", "ddw")
LINE_INPUT = "v"
N_LINE_STATE = N_STATE + len(LINE_STATE)
LINE_W = N_STATE  #: where w lies in a free line's state
N_LINE_INPUT = 2

PARAM_NAMES: tuple[str, ...] = ("m_b", "m_r", "g_grav", "c_rr", "CdA", "rho")
N_PARAMS = len(PARAM_NAMES)
P_C_RR, P_CDA, P_RHO = (PARAM_NAMES.index(n) for n in ("c_rr", "CdA", "rho"))

#: Highest derivative of c and n in a jet: s'' needs 2, its Jacobian 3, its Hessian 4.
JET_ORDER = 4
N_JET_C = 3 * (JET_ORDER + 1)
#: Highest derivative of the surface normal nu in a jet: the normal force needs nu, an exact
#: Hessian of it nu''.
NU_ORDER = 2
JET_NU = 2 * N_JET_C
N_JET = JET_NU + 3 * (NU_ORDER + 1)
#: The raw jet a closed-form track's generated kernel returns before composition
#: (pumptrack/tracks/compose.py, csrc/compose.c): c^(k) for k <= JET_ORDER + 1 (a banked normal
#: needs one derivative more of c), then the rider part: n^(k) or v^(k) (3 each) or bank^(k),
#: then the surface-normal part in the same forms, each part of 3 (JET_ORDER + 1) entries.
N_RAW_C = 3 * (JET_ORDER + 2)
RAW_AUX = N_RAW_C
RAW_NU = RAW_AUX + 3 * (JET_ORDER + 1)
N_RAW = RAW_NU + 3 * (JET_ORDER + 1)
#: How a track's raw rider or normal part becomes a unit vector: given, normalised, or banked.
RIDER_COMPOSITIONS: tuple[str, ...] = ("unit", "normalise", "banked")
#: A flag or'ed into a jet order: also fill the surface normal nu (only the contact forces need
#: it, so the dynamics do not pay for it).
JET_WITH_NORMAL = 16
#: Jet order each kernel needs (the derivative order of s'' it returns, plus 2).
KERNEL_JET_ORDER = {
    "rhs": 2,
    "rhs_jac": 3,
    "sdd_hess": 4,
    "kinematics": 1,
    "contact": 2 | JET_WITH_NORMAL,
}
#: The dynamics kernels with rolling and air losses, by their lossless twin: same outputs, used
#: when the parameters have losses (:func:`lossy`). Rolling resistance needs the normal force.
LOSSY_KERNELS: dict[str, str] = {
    "rhs": "rhs_lossy",
    "rhs_jac": "rhs_jac_lossy",
    "sdd_hess": "sdd_hess_lossy",
}
KERNEL_JET_ORDER |= {v: KERNEL_JET_ORDER[k] | JET_WITH_NORMAL for k, v in LOSSY_KERNELS.items()}
#: The contact quantities the OCP's path constraints read, with exact derivatives in z
#: (kernel contact_hess: per quantity its value, gradient and packed Hessian, PATH_BLOCK each).
PATH_QUANTITIES: tuple[str, ...] = ("N", "T", "S", "P_link", "F_link", "v_link")
KERNEL_JET_ORDER["contact_jac"] = 3 | JET_WITH_NORMAL
KERNEL_JET_ORDER["contact_hess"] = 4 | JET_WITH_NORMAL


def line_rows(dw: Any, ddw: Any, v: Any, ds: Any) -> tuple[Any, Any, Any]:
    """A free line's rows of x' (NumPy or CasADi): w' s', w'' s' and v s', its derivatives in
    s carried along with s (pumptrack.line_model)."""
    return dw * ds, ddw * ds, v * ds


def lossy(p: Sequence[float] | NDArray[np.float64]) -> bool:
    """True when a parameter vector has rolling resistance or air drag (the rule C applies too)."""
    return p[P_C_RR] != 0 or p[P_CDA] * p[P_RHO] != 0


def dynamics_kernel(name: str, p: Sequence[float] | NDArray[np.float64]) -> str:
    """The kernel to evaluate for ``name`` with parameters p: its lossy twin when p has losses."""
    return LOSSY_KERNELS.get(name, name) if lossy(p) else name


def jet_c(k: int, i: int) -> int:
    """Index of component i of the k-th derivative of the centreline c in a jet."""
    return 3 * k + i


def jet_n(k: int, i: int) -> int:
    """Index of component i of the k-th derivative of the rider direction n in a jet."""
    return N_JET_C + 3 * k + i


def jet_nu(k: int, i: int) -> int:
    """Index of component i of the k-th derivative of the surface normal nu in a jet."""
    return JET_NU + 3 * k + i


#: Packed lower triangle of a symmetric N_Z x N_Z matrix, row by row: (0,0), (1,0), (1,1), ...
TRIL: tuple[tuple[int, int], ...] = tuple((i, j) for i in range(N_Z) for j in range(i + 1))

#: Output layout of each generic mechanics kernel: name -> (offset, length) per block.
KERNEL_OUTPUTS: dict[str, dict[str, tuple[int, int]]] = {
    "rhs": {"f": (0, N_STATE)},
    "rhs_jac": {"f": (0, N_STATE), "df_dz": (N_STATE, N_STATE * N_Z)},
    "sdd_hess": {"sdd": (0, 1), "grad": (1, N_Z), "hess_tril": (1 + N_Z, len(TRIL))},
    "kinematics": {
        "bike": (0, 3),
        "rider": (3, 3),
        "speed": (6, 1),
        "kinetic": (7, 1),
        "potential": (8, 1),
    },
    #: the ground's force on the bike G, and G decomposed at the bike: N = G.nu (normal),
    #: T = G.t (along the path), S = G.(nu x t) (lateral); grip = sqrt(S^2 + T^2) / N; the
    #: rider's powers P_link = (F_r . n) l' and P_int = F_r . (v_r - v_b); G . v_b; the powers
    #: lost to rolling resistance and to air drag (>= 0 when moving forward on the ground);
    #: the rider's push along the link F_link = F_r . n (> 0: the rider pushes the bike away)
    #: and the link's rate v_link = l' (the rider's force-velocity limit reads both).
    "contact": {
        "N": (0, 1),
        "T": (1, 1),
        "S": (2, 1),
        "grip": (3, 1),
        "P_link": (4, 1),
        "P_int": (5, 1),
        "G": (6, 3),
        "P_ground": (9, 1),
        "P_rolling": (10, 1),
        "P_air": (11, 1),
        "F_link": (12, 1),
        "v_link": (13, 1),
    },
}
KERNEL_OUTPUTS |= {v: KERNEL_OUTPUTS[k] for k, v in LOSSY_KERNELS.items()}
#: Entries per path quantity in contact_jac (value, gradient) and contact_hess (and Hessian).
PATH_BLOCK_JAC = 1 + N_Z
PATH_BLOCK = 1 + N_Z + len(TRIL)
for _name, _width in (("contact_jac", PATH_BLOCK_JAC), ("contact_hess", PATH_BLOCK)):
    KERNEL_OUTPUTS[_name] = {q: (_width * i, _width) for i, q in enumerate(PATH_QUANTITIES)}

#: Constant input of the CasADi externals: the parameters, then these.
C_H = N_PARAMS  #: RK4 step [s]
C_GEOMETRY = N_PARAMS + 1  #: geometry id registered with pt_geometry_add
C_N = N_PARAMS + 2  #: number of intervals (horizon external only)
N_C_STEP = N_PARAMS + 2
N_C_HORIZON = N_PARAMS + 3


def n_out(kernel: str) -> int:
    """Number of outputs of a mechanics kernel."""
    return sum(length for _, length in KERNEL_OUTPUTS[kernel].values())


def c_header_defines() -> list[tuple[str, int]]:
    """The #defines of generated/pumptrack_layout.h, in a fixed order."""
    defines = [
        ("PT_NX", N_STATE),
        ("PT_NZ", N_Z),
        ("PT_NP", N_PARAMS),
        ("PT_ROW_ACC", ROW_ACC),
        ("PT_JET_ORDER", JET_ORDER),
        ("PT_N_JET", N_JET),
        ("PT_N_JET_C", N_JET_C),
        ("PT_N_TRIL", len(TRIL)),
        ("PT_N_RAW_C", N_RAW_C),
        ("PT_RAW_AUX", RAW_AUX),
        ("PT_RAW_NU", RAW_NU),
        ("PT_N_RAW", N_RAW),
        ("PT_NU_ORDER", NU_ORDER),
        ("PT_JET_NU", JET_NU),
        ("PT_JET_WITH_NORMAL", JET_WITH_NORMAL),
        ("PT_C_H", C_H),
        ("PT_C_GEOMETRY", C_GEOMETRY),
        ("PT_C_N", C_N),
        ("PT_N_C_STEP", N_C_STEP),
        ("PT_N_C_HORIZON", N_C_HORIZON),
        ("PT_P_C_RR", P_C_RR),
        ("PT_P_CDA", P_CDA),
        ("PT_P_RHO", P_RHO),
        ("PT_N_PATH", len(PATH_QUANTITIES)),
        ("PT_PATH_BLOCK_JAC", PATH_BLOCK_JAC),
        ("PT_PATH_BLOCK", PATH_BLOCK),
    ]
    return defines + kernel_defines(KERNEL_OUTPUTS, KERNEL_JET_ORDER)


def kernel_defines(
    outputs: dict[str, dict[str, tuple[int, int]]], jet_orders: dict[str, int]
) -> list[tuple[str, int]]:
    """Each kernel's PT_JET_ORDER_<kernel> and its blocks' PT_OFF_<kernel>_<block>."""
    defines = []
    for kernel, blocks in outputs.items():
        defines.append((f"PT_JET_ORDER_{kernel}", jet_orders[kernel]))
        for block, (offset, _) in blocks.items():
            defines.append((f"PT_OFF_{kernel}_{block}", offset))
    return defines


# --- Hybrid dynamics (ground and flight phases, landing impacts): pumptrack/hybrid ---------------
#: Flight state: s is the point of the line vertically below the bike, gap the bike's height
#: above it (0 on the surface), so x^b = c(s) + gap e_z; l and l' as on the ground.
FLIGHT_STATE: tuple[str, ...] = ("s", "ds", "gap", "dgap", "l", "dl")
FLIGHT_Z: tuple[str, ...] = (*FLIGHT_STATE, "u")
N_FLIGHT = len(FLIGHT_STATE)
N_FLIGHT_Z = len(FLIGHT_Z)
FLIGHT_GAP = FLIGHT_STATE.index("gap")
FLIGHT_DGAP = FLIGHT_STATE.index("dgap")
#: Where the ground state (s, s', l, l') sits in the flight state (a ground state is a flight
#: state with gap = gap' = 0).
GROUND_IN_FLIGHT: tuple[int, ...] = tuple(FLIGHT_STATE.index(name) for name in STATE)
#: Which entry of z_f each row of x_f' = (s', s'', gap', gap'', l', u) copies; -1: computed.
FLIGHT_RHS_COPIES: tuple[int, ...] = (1, -1, 3, -1, 5, 6)
#: The hybrid kernels' extra input r: the impact's coefficient of restitution.
IMPACT_PARAMS: tuple[str, ...] = ("e",)
N_IMPACT_PARAMS = len(IMPACT_PARAMS)

#: Output layout of each hybrid kernel (all take z_f, the jet, p and r): name -> blocks.
HYBRID_KERNEL_OUTPUTS: dict[str, dict[str, tuple[int, int]]] = {
    "flight_rhs": {"f": (0, N_FLIGHT)},
    "flight_rhs_jac": {"f": (0, N_FLIGHT), "df_dz": (N_FLIGHT, N_FLIGHT * N_FLIGHT_Z)},
    #: positions and velocities of bike and rider, K, U, the power of the rider's force pair
    #: F_r . (v_r - v_b) and the power lost to the air: d(K + U)/dt = P_int - P_air in flight;
    #: the link power (F_r . n) l' and the rider's push along the link F_link = F_r . n, as on
    #: the ground.
    "flight_kinematics": {
        "bike": (0, 3),
        "rider": (3, 3),
        "v_bike": (6, 3),
        "v_rider": (9, 3),
        "kinetic": (12, 1),
        "potential": (13, 1),
        "P_int": (14, 1),
        "P_air": (15, 1),
        "P_link": (16, 1),
        "F_link": (17, 1),
    },
    #: gap [m], its rate and the bike's velocity along the surface normal nu (lift-off's event
    #: function is the contact kernel's N).
    "events": {"gap": (0, 1), "dgap": (1, 1), "v_normal": (2, 1)},
    #: the landing impact: s' and gap' after it, the ground's normal impulse [N s], the
    #: change of K [J] and the rider's impulse on itself m_r (v_r+ - v_r-) [N s] (3).
    "impact": {
        "ds_plus": (0, 1),
        "dgap_plus": (1, 1),
        "impulse": (2, 1),
        "dK": (3, 1),
        "rider_impulse": (4, 3),
    },
    #: s'+ and gap'+, then their gradients in x_f (2 x 6 row-major).
    "impact_jac": {"plus": (0, 2), "d_plus_dx": (2, 2 * N_FLIGHT)},
}
HYBRID_KERNEL_JET_ORDER = {
    "flight_rhs": 2,
    "flight_rhs_jac": 3,
    "flight_kinematics": 2,
    "events": 1 | JET_WITH_NORMAL,
    "impact": 1 | JET_WITH_NORMAL,
    "impact_jac": 2 | JET_WITH_NORMAL,
}


def n_out_hybrid(kernel: str) -> int:
    """Number of outputs of a hybrid kernel."""
    return sum(length for _, length in HYBRID_KERNEL_OUTPUTS[kernel].values())


def hybrid_header_defines() -> list[tuple[str, int]]:
    """The #defines of generated/pumptrack_hybrid.h, in a fixed order."""
    defines = [("PT_NXF", N_FLIGHT), ("PT_NZF", N_FLIGHT_Z), ("PT_NR", N_IMPACT_PARAMS),
               ("PT_FLIGHT_GAP", FLIGHT_GAP), ("PT_FLIGHT_DGAP", FLIGHT_DGAP)]  # fmt: skip
    return defines + kernel_defines(HYBRID_KERNEL_OUTPUTS, HYBRID_KERNEL_JET_ORDER)

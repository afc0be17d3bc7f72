"""The hybrid kernels emitted to C and Python: flight dynamics, event functions, landing impact.

Lift-off's event function is the normal force N of the ground model's contact kernel (with its
losses); the landing's is the gap, with the bike's normal velocity for the impact.

All take ``z_f = (s, s', gap, gap', l, l', u)``, the track's jet at ``s`` (the point of the line
below the bike), ``p = (m_b, m_r, g_grav)`` and ``r = (e,)``; output layouts are
:data:`pumptrack.layout.HYBRID_KERNEL_OUTPUTS`. They are emitted like the mechanics kernels (one
CSE per kernel, C and namespace Python), so an OCP gets them natively or as CasADi SX with exact
derivatives of any order.
"""

from __future__ import annotations

import sympy as sp

from derive.flight import FLIGHT_Z, d_flight, flight, normal_velocity
from derive.impact import IMPACT_PARAMS, impact
from derive.mechanics import PARAMS, jet_symbols
from pumptrack import layout
from pumptrack.codegen.emit import Kernel

HYBRID_ARGS = (("z", FLIGHT_Z), ("jet", jet_symbols()), ("p", PARAMS), ("r", IMPACT_PARAMS))


def _check_layout(name: str, outputs: list[sp.Expr]) -> tuple[sp.Expr, ...]:
    if len(outputs) != layout.n_out_hybrid(name):
        raise AssertionError(
            f"{name}: {len(outputs)} outputs, the layout has {layout.n_out_hybrid(name)}"
        )
    return tuple(outputs)


def hybrid_kernels() -> list[Kernel]:
    """flight_rhs, flight_rhs_jac, flight_kinematics, events, impact, impact_jac, in order."""
    fl = flight()
    computed = {1: fl.s_ddot, 3: fl.gap_ddot}
    f = [computed[row] if c < 0 else FLIGHT_Z[c] for row, c in enumerate(layout.FLIGHT_RHS_COPIES)]
    jac = [d_flight(fi, j) for fi in f for j in range(layout.N_FLIGHT_Z)]
    kin = [*fl.x_bike, *fl.x_rider, *fl.v_bike, *fl.v_rider, fl.kinetic, fl.potential,
           fl.rider_power, fl.air_power, fl.link_power, fl.link_force]  # fmt: skip
    events = [FLIGHT_Z[layout.FLIGHT_GAP], FLIGHT_Z[layout.FLIGHT_DGAP],
              normal_velocity(FLIGHT_Z[1], FLIGHT_Z[layout.FLIGHT_DGAP])]  # fmt: skip
    im = impact()
    plus = [im.ds_plus, im.dgap_plus]
    plus_jac = [d_flight(x, j) for x in plus for j in range(layout.N_FLIGHT)]
    specs = (
        ("flight_rhs", "x_f' = (s', s'', gap', gap'', l', u) in flight.", f),
        ("flight_rhs_jac", "flight f, then df/dz_f (6x7 row-major).", f + jac),
        (
            "flight_kinematics",
            "x_b, x_r, v_b, v_r (3 each); K, U [J]; P_int = F_r.(v_r - v_b), P_air, "
            "P_link = (F_r.n) l' [W]; F_link = F_r.n [N].",
            kin,
        ),
        ("events", "gap [m], gap' [m/s], v_b.nu [m/s] (landing: gap = 0, v_b.nu < 0).", events),
        (
            "impact",
            "landing: s'+, gap'+, normal impulse [N s], dK [J], rider impulse [N s] (3).",
            [*plus, im.impulse, im.kinetic_change, *im.rider_impulse],
        ),
        ("impact_jac", "s'+, gap'+; d(s'+, gap'+)/dx_f (2x6 row-major).", plus + plus_jac),
    )
    return [
        Kernel(name, doc, HYBRID_ARGS, _check_layout(name, outputs)) for name, doc, outputs in specs
    ]

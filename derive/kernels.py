"""The kernels emitted to C and Python: named lists of output expressions of (z, p).

Every kernel takes ``z = (phi, phi', l, l', u)`` and ``p = (m_b, m_r, g_grav, R, r, lam)`` and
returns a flat list of outputs; the layouts are documented per kernel and mirrored in
``pumptrack.dynamics``.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.model import PARAMS, EquationsOfMotion, dl, dphi, l, phi, u

Z = (phi, dphi, l, dl, u)
N_Z = len(Z)
N_STATE = 4
#: Packed lower triangle of a symmetric 5x5 matrix, row by row: (0,0), (1,0), (1,1), (2,0), ...
TRIL = tuple((i, j) for i in range(N_Z) for j in range(i + 1))


@dataclass(frozen=True)
class Kernel:
    """One emitted function: ``name(z, p) -> outputs``."""

    name: str
    doc: str
    outputs: tuple[sp.Expr, ...]


def rhs_exprs(eom: EquationsOfMotion) -> list[sp.Expr]:
    """x' = f(x, u) for x = (phi, phi', l, l')."""
    return [dphi, eom.phi_ddot, dl, u]


def build_kernels(eom: EquationsOfMotion) -> list[Kernel]:
    """The kernels in emission order (the order is part of the generated files)."""
    f = rhs_exprs(eom)
    jac = [fi.diff(zj) for fi in f for zj in Z]
    acc = eom.phi_ddot
    grad = [acc.diff(zj) for zj in Z]
    hess = [grad[j].diff(Z[i]) for i, j in TRIL]
    speed = eom.bike_speed()
    return [
        Kernel("rhs", "x' = f(x, u): out[0:4] = (phi', phi'', l', u).", tuple(f)),
        Kernel(
            "rhs_jac",
            "out[0:4] = f; out[4:24] = df/dz, 4x5 row-major, z = (phi, phi', l, l', u).",
            tuple(f + jac),
        ),
        Kernel(
            "phidd_hess",
            "out[0] = phi''; out[1:6] = d phi''/dz; out[6:21] = d2 phi''/dz2, packed lower "
            "triangle row by row ((0,0), (1,0), (1,1), (2,0), ...).",
            tuple([acc, *grad, *hess]),
        ),
        Kernel(
            "kinematics",
            "out[0:3] = bike position x^b [m]; out[3:6] = rider position x^r [m]; "
            "out[6] = bike speed |dx^b/dt| [m/s]; out[7] = kinetic energy K [J]; "
            "out[8] = potential energy U [J]. Does not depend on u.",
            tuple([*eom.x_bike, *eom.x_rider, speed, eom.kinetic, eom.potential]),
        ),
    ]


def free_symbols_ok(kernel: Kernel) -> bool:
    """True when a kernel depends on nothing but z and p (guards the emitted signatures)."""
    allowed = set(Z) | set(PARAMS)
    return all(e.free_symbols <= allowed for e in kernel.outputs)

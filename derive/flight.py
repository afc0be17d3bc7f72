"""Flight: bike and rider off the ground, derived once for a generic planar track in jet symbols.

The track's line c(s) and rider direction n(s) lie in the x-z plane (a planar track). In flight
the bike is at ``x_b = c(s) + gap e_z``: ``s`` is the point of the line vertically below the bike
and ``gap`` its height above it, 0 on the surface (the follow-up's q1, q2 on its rollers). The
rider is at ``x_r = x_b + l n(s)`` and prescribes ``u = l''`` as on the ground.

Gravity and the air act from outside (the air's drag ``F_air`` on the rider, as on the ground:
:func:`derive.losses.air_drag`, zero with CdA = 0), and bike and rider push on each other with
equal and opposite forces, so the centre of mass flies ballistically (without drag):

    m_b a_b + m_r a_r = (m_b + m_r) g_vec + F_air,   g_vec = (0, 0, -g),
    a_b = c'' s'^2 + c' s'' + gap'' e_z,
    a_r = a_b + (l n)'',  (l n)'' = u n + 2 l' n' s' + l (n'' s'^2 + n' s'').

Its x and z components give s'' and gap'' (a triangular 2 x 2 system: e_z has no x part).

The rider direction in flight: a *vertical* rider (n = e_z) stays vertical with no effort: the
force pair is then along the link, and the system is exactly two free point masses joined by a
link of prescribed length (horizontal velocity constant, gap'' = -g - m_r u / (m_b + m_r)).
A rider *along the normal* keeps the surface normal of the point below the bike, n(s): the
direction is continuous at lift-off and at landing, so the ground phase resumes without a jump of
the rider's position. Turning the link takes a force pair across it: it does work
(``P_int = F_r . (v_r - v_b)`` beyond the link power) and changes the angular momentum about the
centre of mass, which still flies ballistically. The torque-free alternative (the link keeps its
lift-off spin, angular momentum conserved) would land the rider off the direction the ground
phase requires, a jump of the rider's position that no impulse can make.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from derive.losses import air_drag
from derive.mechanics import C_JET, N_JET, NU_JET, d_ds, dl, ds, g_grav, l, m_b, m_r, s, u

gap, dgap = sp.symbols("gap dgap", real=True)
FLIGHT_STATE = (s, ds, gap, dgap, l, dl)
FLIGHT_Z = (*FLIGHT_STATE, u)
E_Z = sp.Matrix([0, 0, 1])
TOTAL = m_b + m_r


@dataclass(frozen=True)
class Flight:
    """Flight accelerations, positions, velocities and energies in jet symbols and z_f."""

    s_ddot: sp.Expr
    gap_ddot: sp.Expr
    x_bike: sp.Matrix
    x_rider: sp.Matrix
    v_bike: sp.Matrix
    v_rider: sp.Matrix
    kinetic: sp.Expr
    potential: sp.Expr
    rider_force: sp.Matrix  #: F_r, the bike's force on the rider [N]
    air_force: sp.Matrix  #: F_air, the air's on the rider [N]

    @property
    def rider_power(self) -> sp.Expr:
        """P_int = F_r . (v_r - v_b): the power of the force pair on K + U."""
        return self.rider_force.dot(self.v_rider - self.v_bike)

    @property
    def link_force(self) -> sp.Expr:
        """F_link = F_r . n: the rider's push along the link (> 0: pushing the bike away), as on
        the ground; the rider's force-velocity limit reads it."""
        return self.rider_force.dot(N_JET[0])

    @property
    def link_power(self) -> sp.Expr:
        """P_link = F_link l': the rider's push along the link times its rate, as on the
        ground (the rest of P_int turns the link)."""
        return self.link_force * dl

    @property
    def air_power(self) -> sp.Expr:
        """P_air = -F_air . v_r >= 0, lost to the air: d(K + U)/dt = P_int - P_air in flight."""
        return -self.air_force.dot(self.v_rider)


def velocities(ds_: sp.Expr, dgap_: sp.Expr) -> tuple[sp.Matrix, sp.Matrix]:
    """v_b and v_r at the configuration (s, gap, l, l') for the rates s' = ds_, gap' = dgap_."""
    v_bike = C_JET[1] * ds_ + E_Z * dgap_
    return v_bike, v_bike + dl * N_JET[0] + l * N_JET[1] * ds_


def kinetic_energy(ds_: sp.Expr, dgap_: sp.Expr) -> sp.Expr:
    """K = (m_b |v_b|^2 + m_r |v_r|^2) / 2 for the rates s' = ds_, gap' = dgap_."""
    v_bike, v_rider = velocities(ds_, dgap_)
    return (m_b * v_bike.dot(v_bike) + m_r * v_rider.dot(v_rider)) / 2


def flight() -> Flight:
    """The flight dynamics (module docstring)."""
    c0, c1, c2 = C_JET[:3]
    n0, n1, n2 = N_JET[:3]
    v_bike, v_rider = velocities(ds, dgap)
    f_air = air_drag(v_rider)
    # TOTAL a_b + m_r (l n)'' + TOTAL g e_z - F_air = A (s'', gap'') + b = 0, components x, z.
    a11 = TOTAL * c1[0] + m_r * l * n1[0]
    a21 = TOTAL * c1[2] + m_r * l * n1[2]
    rest = TOTAL * c2 * ds**2 + m_r * (u * n0 + 2 * dl * n1 * ds + l * n2 * ds**2) - f_air
    s_ddot = -rest[0] / a11
    gap_ddot = -(rest[2] + TOTAL * g_grav + a21 * s_ddot) / TOTAL
    a_bike = c2 * ds**2 + c1 * s_ddot + E_Z * gap_ddot
    a_rider = a_bike + u * n0 + 2 * dl * n1 * ds + l * (n2 * ds**2 + n1 * s_ddot)
    x_bike = c0 + gap * E_Z
    return Flight(
        s_ddot=s_ddot,
        gap_ddot=gap_ddot,
        x_bike=x_bike,
        x_rider=x_bike + l * n0,
        v_bike=v_bike,
        v_rider=v_rider,
        kinetic=kinetic_energy(ds, dgap),
        potential=g_grav * (m_b * x_bike[2] + m_r * (x_bike[2] + l * n0[2])),
        rider_force=m_r * (a_rider + g_grav * E_Z) - f_air,
        air_force=f_air,
    )


def d_flight(expr: sp.Expr, index: int) -> sp.Expr:
    """d expr / d z_f[index]; d/ds is the total derivative through the jet."""
    return d_ds(expr) if index == 0 else expr.diff(FLIGHT_Z[index])


def normal_velocity(ds_: sp.Expr, dgap_: sp.Expr) -> sp.Expr:
    """The bike's velocity along the surface normal nu at the point below it."""
    return velocities(ds_, dgap_)[0].dot(NU_JET[0])

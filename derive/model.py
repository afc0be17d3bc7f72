"""Euler-Lagrange derivation of the two-mass bike-rider model on a surface (paper, Section II).

The surface ``g(phi, theta)``, the path ``theta(phi)`` and the direction in which the rider sits
above the bike are inputs (:class:`ModelSpec`); the paper's elliptic torus, the path
``theta = pi/2 cos^2(phi)`` and the paper's rider offset are the defaults. The physical parameters
stay SymPy symbols throughout, so the generated code takes them at run time.

The link length ``l`` is a prescribed coordinate driven by the input ``u = l''``: only the
Euler-Lagrange equation in ``phi`` is formed, ``0 = M phi'' + F phi'^2 + Q phi' + P``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sp

# Generalised coordinates, their rates and the input u = l''.
phi, dphi, l, dl, u = sp.symbols("phi dphi l dl u", real=True)
# Physical parameters, in the order of pumptrack.params.PARAM_NAMES.
m_b, m_r, g_grav, R, r, lam = sp.symbols("m_b m_r g_grav R r lam", positive=True)

STATE = (phi, dphi, l, dl)
PARAMS = (m_b, m_r, g_grav, R, r, lam)

Vector = sp.Matrix


def torus_surface(phi_: sp.Expr, theta: sp.Expr) -> Vector:
    """The paper's elliptic torus g(phi, theta), eq. (1)."""
    return sp.Matrix(
        [
            (R + r * sp.cos(theta)) * sp.cos(phi_),
            (lam * R + r * sp.cos(theta)) * sp.sin(phi_),
            r * (1 - sp.sin(theta)),
        ]
    )


def paper_path(phi_: sp.Expr) -> sp.Expr:
    """The paper's path theta(phi) = pi/2 cos^2(phi), eq. (2)."""
    return sp.pi / 2 * sp.cos(phi_) ** 2


def tube_normal(phi_: sp.Expr, theta: sp.Expr) -> Vector:
    """Unit direction from bike to rider as printed in the paper for x^r.

    It is the inward normal of the circular tube cross-section, (-cos theta cos phi,
    -cos theta sin phi, sin theta); on the stretched torus it is not exactly the surface normal,
    and it is what the paper's x^r and Appendix A use.
    """
    return sp.Matrix([-sp.cos(theta) * sp.cos(phi_), -sp.cos(theta) * sp.sin(phi_), sp.sin(theta)])


@dataclass(frozen=True)
class ModelSpec:
    """What the derivation is given: surface, path on it and rider offset direction."""

    surface: Callable[[sp.Expr, sp.Expr], Vector] = torus_surface
    path: Callable[[sp.Expr], sp.Expr] = paper_path
    offset: Callable[[sp.Expr, sp.Expr], Vector] = tube_normal
    name: str = "paper: elliptic torus, theta = pi/2 cos^2(phi), tube normal"


@dataclass(frozen=True)
class EquationsOfMotion:
    """Result of the derivation: positions, energies and the terms of the EOM."""

    x_bike: Vector
    x_rider: Vector
    kinetic: sp.Expr
    potential: sp.Expr
    M: sp.Expr
    F: sp.Expr
    Q: sp.Expr
    P: sp.Expr
    spec: ModelSpec = field(default_factory=ModelSpec)

    @property
    def phi_ddot(self) -> sp.Expr:
        """The explicit dynamics phi'' = -(F phi'^2 + Q phi' + P) / M."""
        return -(self.F * dphi**2 + self.Q * dphi + self.P) / self.M

    def bike_speed(self) -> sp.Expr:
        """|d x^b / dt| = |d x^b / d phi| |phi'| (the bike only moves through phi)."""
        tangent = self.x_bike.diff(phi)
        return sp.sqrt(tangent.dot(tangent)) * sp.Abs(dphi)


def _velocity(position: Vector) -> Vector:
    """Time derivative of a position that depends on (phi, l): chain rule with phi', l'."""
    return position.diff(phi) * dphi + position.diff(l) * dl


def derive(spec: ModelSpec | None = None) -> EquationsOfMotion:
    """Form K, U and L and apply Euler-Lagrange in phi; return M, F, Q, P.

    d/dt dL/dphi' expands by the chain rule over (phi, l, phi', l'), with l'' = u, so that
    EL = M phi'' + E(phi, phi', l, l', u) and E is a quadratic polynomial in phi' whose
    coefficients are F, Q and P.
    """
    spec = spec or ModelSpec()
    theta = spec.path(phi)
    x_bike = spec.surface(phi, theta)
    x_rider = x_bike + l * spec.offset(phi, theta)
    v_bike, v_rider = _velocity(x_bike), _velocity(x_rider)
    kinetic = (m_b * v_bike.dot(v_bike) + m_r * v_rider.dot(v_rider)) / 2
    potential = g_grav * (m_b * x_bike[2] + m_r * x_rider[2])
    lagrangian = kinetic - potential

    p_phi = lagrangian.diff(dphi)
    mass = p_phi.diff(dphi)
    rest = p_phi.diff(phi) * dphi + p_phi.diff(l) * dl + p_phi.diff(dl) * u - lagrangian.diff(phi)
    # rest is quadratic in dphi: read off its coefficients by differentiation.
    f_term = rest.diff(dphi, 2) / 2
    q_term = rest.diff(dphi).subs(dphi, 0)
    p_term = rest.subs(dphi, 0)
    return EquationsOfMotion(
        x_bike=x_bike,
        x_rider=x_rider,
        kinetic=kinetic,
        potential=potential,
        M=mass,
        F=f_term,
        Q=q_term,
        P=p_term,
        spec=spec,
    )

"""The Euler-Lagrange derivation: Appendix A agreement and physics that a wrong term would break."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from derive import check_appendix
from derive.model import PARAMS, STATE, EquationsOfMotion, dl, dphi, l, phi, u
from pumptrack import Params


def test_derived_terms_equal_appendix_a(eom: EquationsOfMotion) -> None:
    verdicts = check_appendix.compare(eom, n_points=1000)
    for v in verdicts:
        assert v.symbolic_zero, f"{v.name} differs symbolically"
        for label, rel in v.max_rel_diff.items():
            assert rel < 1e-12, f"{v.name} differs by {rel:.2e} for {label}"


def test_canonical_form_detects_a_wrong_term(eom: EquationsOfMotion) -> None:
    """The symbolic check is not vacuous: a 1 % change of one product is not zero."""
    wrong = eom.F * sp.Rational(101, 100)
    assert check_appendix.trig_canonical(wrong - eom.F) != 0
    assert check_appendix.trig_canonical(sp.sin(phi) ** 2 + sp.cos(phi) ** 2 - 1) == 0


def _lambdified(eom: EquationsOfMotion):
    args = (*STATE, u, *PARAMS)
    acc = sp.lambdify(args, eom.phi_ddot, "numpy")
    energy = sp.lambdify((*STATE, *PARAMS), eom.kinetic + eom.potential, "numpy")
    return acc, energy


def _energy_drift(eom: EquationsOfMotion, h: float, t_end: float, p: tuple[float, ...]) -> float:
    """Largest relative change of K + U along an RK4 run with u = 0 and l' = 0."""
    acc, energy = _lambdified(eom)
    x = np.array([0.0, np.pi / 3, 0.45, 0.0])

    def f(x: np.ndarray) -> np.ndarray:
        return np.array([x[1], acc(*x, 0.0, *p), x[3], 0.0])

    e0 = energy(*x, *p)
    drift = 0.0
    for _ in range(round(t_end / h)):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        drift = max(drift, abs(energy(*x, *p) - e0) / abs(e0))
    return drift


@pytest.mark.parametrize("p", [Params(), Params(m_b=9, m_r=55, R=4, r=1.5, lam=1)])
def test_energy_is_conserved_with_fourth_order_drift(eom: EquationsOfMotion, p: Params) -> None:
    values = tuple(p.as_array())
    coarse = _energy_drift(eom, 0.02, 5.0, values)
    fine = _energy_drift(eom, 0.01, 5.0, values)
    assert fine < 1e-6
    # RK4: halving h divides the drift by about 2^4 = 16.
    assert 10.0 < coarse / fine < 24.0


def test_mass_term_is_positive_over_the_domain(eom: EquationsOfMotion) -> None:
    mass = sp.lambdify((phi, l, *PARAMS), eom.M, "numpy")
    grid_phi, grid_l = np.meshgrid(np.linspace(0, 2 * np.pi, 721), np.linspace(0.0, 0.9, 91))
    for values in check_appendix.PARAMETER_SETS.values():
        assert np.min(mass(grid_phi, grid_l, *values)) > 0.0


def test_mass_term_has_no_rate_or_input_dependence(eom: EquationsOfMotion) -> None:
    assert not eom.M.free_symbols & {dphi, dl, u}
    assert not eom.F.free_symbols & {dphi, dl, u}
    assert not eom.Q.free_symbols & {dphi, u}


def test_initial_bike_speed_matches_paper(eom: EquationsOfMotion) -> None:
    speed = sp.lambdify((*STATE, *PARAMS), eom.bike_speed(), "numpy")
    value = speed(0.0, np.pi / 3, 0.45, 0.0, *Params().as_array())
    # |dx^b/dphi| = lambda R at phi = 0, so the speed is 3 pi = 9.4248 m/s (paper: 9.43 m/s).
    assert value == pytest.approx(9.42477796, abs=1e-8)

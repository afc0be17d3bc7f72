"""The Euler-Lagrange derivation: the generic mechanics against Appendix A and a direct derivation
on concrete tracks, and physics that a wrong term would break."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from derive import check_appendix, lagrange
from derive.mechanics import (
    PARAMS,
    Mechanics,
    Z,
    dl,
    ds,
    jet_symbols,
    mechanics,
    on_path,
    s,
    u,
)
from pumptrack import Params, dynamics, layout, tracks
from pumptrack.tracks import symbolic

TERMS = ("M", "F", "Q", "P")


@pytest.fixture(scope="module")
def paper_terms() -> dict[str, sp.Expr]:
    """M, F, Q, P of the generic mechanics on the SymPy paper track."""
    return check_appendix.paper_terms()


def test_derived_terms_equal_appendix_a(paper_terms: dict[str, sp.Expr]) -> None:
    verdicts = check_appendix.compare(paper_terms, n_points=1000)
    assert [v.name for v in verdicts] == list(TERMS)
    for v in verdicts:
        assert v.symbolic_zero, f"{v.name} differs symbolically"
        assert set(v.max_rel_diff) == set(check_appendix.PARAMETER_SETS)
        for label, rel in v.max_rel_diff.items():
            assert rel < 1e-12, f"{v.name} differs by {rel:.2e} for {label}"


def test_canonical_form_detects_a_wrong_term(paper_terms: dict[str, sp.Expr]) -> None:
    """The symbolic check is not vacuous: a 1 % change of one product is not zero."""
    phi = check_appendix.phi
    wrong = paper_terms["F"] * sp.Rational(101, 100)
    assert check_appendix.trig_canonical(wrong - paper_terms["F"]) != 0
    assert check_appendix.trig_canonical(sp.sin(phi) ** 2 + sp.cos(phi) ** 2 - 1) == 0


@pytest.mark.slow  # Euler-Lagrange on the torus, then trig canonical forms
def test_generic_mechanics_equal_direct_lagrange_on_the_paper_track(
    paper_terms: dict[str, sp.Expr],
) -> None:
    """Euler-Lagrange on the torus's own K and U (derive.lagrange) gives the same M, F, Q, P."""
    track = symbolic.build(tracks.spec_of("paper"))
    direct = lagrange.terms(track.c, track.n, track.s)
    for name in TERMS:
        assert check_appendix.trig_canonical(direct[name] - paper_terms[name]) == 0, name
    assert check_appendix.trig_canonical(direct["P"] - paper_terms["Q"]) != 0


def test_generic_mechanics_equal_direct_lagrange_on_the_rollers(mech: Mechanics) -> None:
    track = symbolic.build(tracks.spec_of("rollers"))
    assert track.composition == "unit"
    direct = lagrange.terms(track.c, track.n, track.s)
    for name in TERMS:
        generic = on_path(getattr(mech, name), track.c, track.n, track.s)
        assert generic.free_symbols <= {track.s, ds, dl, u, *PARAMS, *track.params}
        assert sp.simplify(sp.expand(direct[name] - generic)) == 0, name
    wrong = on_path(mech.F, track.c, track.n, track.s) * 2
    assert sp.simplify(sp.expand(direct["F"] - wrong)) != 0


def test_general_form_equals_direct_lagrange_for_a_non_unit_direction() -> None:
    """mechanics(unit_direction=False) is right for any n; the unit forms are not, there."""
    x, amp, k = sp.symbols("x amp k", positive=True)
    c = sp.Matrix([x, 0, amp * (1 - sp.cos(k * x))])
    n = sp.Matrix([sp.sin(k * x) / 3, 0, 1 + x / 5])  # |n| != 1 and n . n' != 0
    direct = lagrange.terms(c, n, x)
    general, unit = mechanics(unit_direction=False), mechanics()
    for name in TERMS:
        diff = direct[name] - on_path(getattr(general, name), c, n, x)
        assert sp.simplify(sp.expand(diff)) == 0, name
    unit_p = on_path(unit.P, c, n, x)
    assert sp.simplify(sp.expand(direct["P"] - unit_p)) != 0


def test_unit_forms_equal_the_general_forms_on_the_paper_jet() -> None:
    """With a unit n (the paper's jet), mechanics() = mechanics(unit_direction=False)."""
    unit, general = mechanics(), mechanics(unit_direction=False)
    names = (*TERMS, "kinetic", "potential", "s_ddot")
    args = (Z, jet_symbols(), PARAMS)
    f_unit = sp.lambdify(args, [getattr(unit, n) for n in names], "numpy")
    f_general = sp.lambdify(args, [getattr(general, n) for n in names], "numpy")
    rng = np.random.default_rng(4)
    z = rng.uniform([0, -3, 0.2, -2, -10], [2 * np.pi, 3, 0.7, 2, 30], (2000, 5))
    p = Params().as_array()
    jet = tracks.load("paper").jet(z[:, 0], layout.JET_ORDER)
    n = z.shape[0]

    def cols(fn, j: np.ndarray) -> np.ndarray:
        return np.stack([np.broadcast_to(c, (n,)) for c in fn(z.T, j.T, p)], axis=1)

    a, b = cols(f_unit, jet), cols(f_general, jet)
    scale = np.max(np.abs(b), axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(a - b) / scale) < 1e-13
    # Not vacuous: n + a for a constant a is no longer unit (nor n . n' = 0), and then P, K and
    # s'' of the two forms differ.
    shifted = jet.copy()
    shifted[:, [layout.jet_n(0, i) for i in range(3)]] += [0.3, -0.2, 0.5]
    a, b = cols(f_unit, shifted), cols(f_general, shifted)
    rel = np.max(np.abs(a - b), axis=0) / np.max(np.abs(b), axis=0)
    for name in ("P", "kinetic", "s_ddot"):
        assert rel[names.index(name)] > 1e-2, name


def test_mass_term_has_no_rate_or_input_dependence(mech: Mechanics) -> None:
    assert not mech.M.free_symbols & {s, ds, dl, u}
    assert not mech.F.free_symbols & {s, ds, dl, u}
    assert not mech.Q.free_symbols & {s, ds, u}
    # With a unit n the l'^2 term of P, (B_l - C_s / 2) l'^2, is identically zero; the input
    # enters P through B u. In the general form l'^2 does enter P.
    assert not mech.P.free_symbols & {s, ds, dl} and u in mech.P.free_symbols
    general = mechanics(unit_direction=False)
    assert {dl, u} <= general.P.free_symbols and not general.M.free_symbols & {s, ds, dl, u}


# --- energy ---------------------------------------------------------------------------------

#: Track (parameters), physical parameters and x0 of the energy runs, every built-in track. The
#: rollers and ovals start slower than their [defaults]: at those speeds h = 0.02 is not yet in
#: RK4's asymptotic range (coarse/fine drift 26 and 28 instead of about 16; the order is 4 there
#: too, the ratio tends to 16 at smaller h).
ENERGY_CASES = {
    "paper, Table I": ("paper", None, Params(), (0.0, np.pi / 3, 0.45, 0.0)),
    "paper, light rider": (
        "paper",
        {"R": 4.0, "r": 1.5, "lam": 1.5},
        Params(m_b=9, m_r=55, g_grav=9.81),
        (0.0, np.pi / 3, 0.45, 0.0),
    ),
    "rollers": ("rollers", None, Params(), (0.0, 4.0, 0.45, 0.0)),
    "oval": ("oval", None, Params(), (0.0, 1.0, 0.45, 0.0)),
    "oval-survey": ("oval-survey", None, Params(), (0.0, 5.0, 0.45, 0.0)),
}

_ENERGY_FNS: list = []


def _energy_functions():
    """s''(z, jet, p) and K + U (z, jet, p) straight from the SymPy mechanics."""
    if not _ENERGY_FNS:
        mech = mechanics()
        args = (Z, jet_symbols(), PARAMS)
        _ENERGY_FNS.append(sp.lambdify(args, mech.s_ddot, "numpy"))
        _ENERGY_FNS.append(sp.lambdify(args, mech.kinetic + mech.potential, "numpy"))
    return _ENERGY_FNS


def _energy_drift(case: str, h: float, t_end: float = 5.0) -> float:
    """Largest relative change of K + U along an RK4 run with u = 0 and l' = 0."""
    name, values, params, x0 = ENERGY_CASES[case]
    track = tracks.load(name, values)
    acc, energy = _energy_functions()
    p = params.as_array()

    def at(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return np.append(x, 0.0), track.jet(x[:1], layout.KERNEL_JET_ORDER["rhs"])[0]

    def f(x: np.ndarray) -> np.ndarray:
        return np.array([x[1], acc(*at(x), p), x[3], 0.0])

    x = np.array(x0)
    e0 = energy(*at(x), p)
    drift = 0.0
    for _ in range(round(t_end / h)):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        drift = max(drift, abs(energy(*at(x), p) - e0) / abs(e0))
    assert x[0] > x0[0] + 1.0  # the bike did travel
    return drift


def test_energy_cases_cover_every_builtin_track() -> None:
    assert {name for name, *_ in ENERGY_CASES.values()} == set(tracks.builtin_names())


@pytest.mark.parametrize(
    "case",
    [c if c != "oval-survey" else pytest.param(c, marks=pytest.mark.slow) for c in ENERGY_CASES],
)
def test_energy_is_conserved_with_fourth_order_drift(case: str) -> None:
    coarse = _energy_drift(case, 0.02)
    fine = _energy_drift(case, 0.01)
    assert fine < 1e-6
    # RK4: halving h divides the drift by about 2^4 = 16.
    assert 10.0 < coarse / fine < 24.0


@pytest.mark.slow  # SymPy's K + U lambdified, on every track
def test_energy_of_the_generated_kinematics_matches_sympy() -> None:
    """K + U from the kinematics kernel = K + U of the SymPy mechanics, on each track."""
    _, energy = _energy_functions()
    rng = np.random.default_rng(8)
    for name in tracks.builtin_names():
        track = tracks.load(name)
        x = rng.uniform([0, -3, 0.2, -2], [track.extent, 3, 0.7, 2], (500, 4))
        kin = dynamics.kinematics(x, track=track)
        jet = track.jet(x[:, 0], layout.KERNEL_JET_ORDER["kinematics"])
        z = np.column_stack([x, np.zeros(len(x))])
        want = energy(z.T, jet.T, Params().as_array())
        np.testing.assert_allclose(kin.kinetic + kin.potential, want, rtol=1e-12, atol=1e-9)


# --- mass, speed ----------------------------------------------------------------------------


def test_mass_term_is_positive_over_the_domain(paper_terms: dict[str, sp.Expr]) -> None:
    phi, l_sym = check_appendix.phi, check_appendix.gm.l
    mass = sp.lambdify((phi, l_sym, *check_appendix.PARAMS), paper_terms["M"], "numpy")
    grid_phi, grid_l = np.meshgrid(np.linspace(0, 2 * np.pi, 721), np.linspace(0.0, 0.9, 91))
    for values in check_appendix.PARAMETER_SETS.values():
        assert np.min(mass(grid_phi, grid_l, *values)) > 0.0


@pytest.mark.slow  # SymPy's M lambdified, on 65,000 points of every track
def test_mass_term_is_positive_on_every_track(mech: Mechanics) -> None:
    mass = sp.lambdify((Z, jet_symbols(), PARAMS), mech.M, "numpy")
    for name in tracks.builtin_names():
        track = tracks.load(name)
        grid_s, grid_l = np.meshgrid(np.linspace(0, track.extent, 721), np.linspace(0, 0.9, 91))
        z = np.zeros((grid_s.size, 5))
        z[:, 0], z[:, 2] = grid_s.ravel(), grid_l.ravel()
        jet = track.jet(z[:, 0], 1)
        assert np.min(mass(z.T, jet.T, Params().as_array())) > 0.0, name


def test_initial_bike_speed_matches_paper(mech: Mechanics) -> None:
    track = symbolic.build(tracks.spec_of("paper"))
    speed_expr = on_path(mech.bike_speed, track.c, track.n, track.s)
    speed = sp.lambdify((track.s, ds, track.params), speed_expr, "numpy")
    x0 = (0.0, np.pi / 3, 0.45, 0.0)
    value = speed(x0[0], x0[1], (3.0, 1.0, 3.0))
    # |dx^b/dphi| = lambda R at phi = 0, so the speed is 3 pi = 9.4248 m/s (paper: 9.43 m/s).
    assert value == pytest.approx(9.42477796, abs=1e-8)
    assert dynamics.kinematics(np.array(x0)).speed == pytest.approx(9.42477796, abs=1e-8)
    other = dynamics.kinematics(np.array(x0), track=tracks.load("paper", {"R": 4.0, "lam": 1.5}))
    assert other.speed == pytest.approx(6 * np.pi / 3, abs=1e-8)  # lambda R = 6

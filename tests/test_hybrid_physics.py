"""The hybrid model's physics: flight, lift-off, landing impact, energy and momentum.

Checked by invariants and independent derivations: a Lagrangian derivation of the flight of a
vertical rider, the ballistic centre of mass, the lift-off condition against the ground model's
normal force, energy conservation with u = 0 (and e = 1), momentum balance at impacts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.integrate import simpson

from pumptrack import dynamics, layout, tracks
from pumptrack.event_rollout import FLIGHT, GROUND, LANDING, HybridSettings, simulate
from pumptrack.hybrid_model import HybridModel, embed
from pumptrack.input_schedule import InputSchedule
from pumptrack.scenarios import roller_benchmark as bench
from pumptrack.sources import BUILTIN_TRACKS

P = bench.PARAMS
TOTAL = P.m_b + P.m_r
RNG_SEED = 12


#: The normal_rider cases: the Python backend's flight steps, and the track's jet derived (into
#: an empty cache: 10 s) on first use.
NORMAL_RIDER = pytest.param("normal_rider", marks=pytest.mark.slow)


@pytest.fixture(scope="module")
def rollers() -> HybridModel:
    return HybridModel(tracks.load("rollers"), P, "native")


@pytest.fixture(scope="module")
def normal_rider(tmp_path_factory) -> HybridModel:
    """The rollers with the rider along the surface normal (a planar track; Python backend)."""
    text = (BUILTIN_TRACKS / "rollers.toml").read_text()
    text = text.replace('name = "rollers"', 'name = "rollers-normal"')
    text = text.replace('rider = "vertical"', 'rider = "normal"')
    path = Path(tmp_path_factory.mktemp("tracks")) / "rollers-normal.toml"
    path.write_text(text)
    return HybridModel(tracks.load(str(path)), P, "python")


def _flight_points(rng: np.random.Generator, n: int, gap: float | None = None) -> np.ndarray:
    """Random z_f = (s, s', gap, gap', l, l', u)."""
    z = np.column_stack([
        rng.uniform(0.0, 6.0, n), rng.uniform(2.0, 9.0, n),
        rng.uniform(0.0, 0.5, n) if gap is None else np.full(n, gap), rng.uniform(-3, 3, n),
        rng.uniform(0.28, 0.6, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-8, 30, n),
    ])  # fmt: skip
    return z


def _lagrangian_flight():
    """Accelerations (x'', gap'') of a vertical rider in flight over h(x) = A - A cos(k x), by
    Euler-Lagrange in (x, gap) with l(t) prescribed: an independent derivation."""
    x, gap, l, dx, dgap, dl, u = sp.symbols("x gap l dx dgap dl u", real=True)
    ddx, ddgap = sp.symbols("ddx ddgap", real=True)
    a, k = 0.2, 2.0
    h = a - a * sp.cos(k * x)
    zb_dot = h.diff(x) * dx + dgap
    kinetic = (P.m_b * (dx**2 + zb_dot**2) + P.m_r * (dx**2 + (zb_dot + dl) ** 2)) / 2
    potential = P.g_grav * (P.m_b * (h + gap) + P.m_r * (h + gap + l))
    lagrangian = kinetic - potential
    rates = {x: dx, gap: dgap, l: dl, dx: ddx, dgap: ddgap, dl: u}

    def d_dt(expr):
        return sum(expr.diff(v) * r for v, r in rates.items())

    eqs = [d_dt(lagrangian.diff(v)) - lagrangian.diff(q) for q, v in ((x, dx), (gap, dgap))]
    sol = sp.solve(eqs, [ddx, ddgap], dict=True)[0]
    return sp.lambdify((x, dx, gap, dgap, l, dl, u), [sol[ddx], sol[ddgap]], "numpy")


def test_flight_equals_a_lagrangian_derivation_for_a_vertical_rider(rollers: HybridModel) -> None:
    z = _flight_points(np.random.default_rng(RNG_SEED), 200)
    f = rollers.block("flight_rhs", rollers.hybrid("flight_rhs", z), "f")
    ddx, ddgap = _lagrangian_flight()(*z.T)
    np.testing.assert_allclose(f[:, 1], np.broadcast_to(ddx, (200,)), atol=1e-12)
    np.testing.assert_allclose(f[:, 3], ddgap, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(f[:, [0, 2, 4, 5]], z[:, [1, 3, 5, 6]])


@pytest.mark.parametrize("which", ["rollers", NORMAL_RIDER])
def test_centre_of_mass_flies_ballistically_and_energy_follows_the_riders_work(
    which: str, request
) -> None:
    """Over 0.3 s of flight with u = 12 m/s^2: Delta(m_b v_b + m_r v_r) = -M g T e_z, and
    Delta(K + U) is the work of the rider's force pair (P_int)."""
    model: HybridModel = request.getfixturevalue(which)
    h, steps, u = 5e-4, 600, 12.0
    x = np.array([1.0, 6.0, 0.6, 2.0, 0.35, 0.5])
    states = [x]
    for _ in range(steps):
        states.append(model.flight_step(states[-1], u, h))
    states = np.array(states)
    kin = model.kinematics(states, np.full(steps + 1, u))
    momentum = P.m_b * kin["v_bike"] + P.m_r * kin["v_rider"]
    expected = momentum[0] + np.array([0.0, 0.0, -TOTAL * P.g_grav * h * steps])
    np.testing.assert_allclose(momentum[-1], expected, rtol=0, atol=1e-9 * TOTAL * 9.81 * 0.3)
    energy = kin["kinetic"][:, 0] + kin["potential"][:, 0]
    work = simpson(kin["P_int"][:, 0], dx=h)
    assert abs(energy[-1] - energy[0] - work) < 1e-8 * abs(work)
    assert abs(work) > 10.0  # the rider does work here: the balance is not trivially 0 = 0


@pytest.mark.parametrize("which", ["rollers", NORMAL_RIDER])
def test_flight_link_force_is_the_riders_momentum_rate_along_the_link(which: str, request) -> None:
    """F_link (the flight kernel's, which the force-velocity limit reads in flight) against
    Newton for the rider alone, by central differences of its velocity along flights with
    u = 12 and -6 m/s^2: F_r = m_r (dv_r/dt + g e_z), F_link = F_r . (x_r - x_b) / l; and
    P_link = F_link l'. For a vertical rider, two free masses joined by the link:
    F_link = m_r m_b / (m_b + m_r) u."""
    model: HybridModel = request.getfixturevalue(which)
    h, steps = 1e-4, 2000
    for u in (12.0, -6.0):
        states = [np.array([1.0, 6.0, 0.6, 2.0, 0.35, 0.5])]
        for _ in range(steps):
            states.append(model.flight_step(states[-1], u, h))
        states = np.array(states)
        kin = model.kinematics(states, np.full(steps + 1, u))
        l = states[:, layout.FLIGHT_STATE.index("l")]
        n = (kin["rider"] - kin["bike"]) / l[:, None]
        a_rider = (kin["v_rider"][2:] - kin["v_rider"][:-2]) / (2 * h)
        force = P.m_r * (a_rider + np.array([0.0, 0.0, P.g_grav]))
        newton = np.einsum("ij,ij->i", force, n[1:-1])
        np.testing.assert_allclose(kin["F_link"][1:-1, 0], newton, rtol=0, atol=1e-4)
        dl = states[:, layout.FLIGHT_STATE.index("dl")]
        np.testing.assert_allclose(kin["P_link"][:, 0], kin["F_link"][:, 0] * dl, rtol=1e-12)
        if which == "rollers":
            pair = P.m_r * P.m_b / TOTAL * u
            np.testing.assert_allclose(kin["F_link"][:, 0], pair, rtol=1e-12)


@pytest.mark.parametrize("which", ["rollers", NORMAL_RIDER])
def test_lift_off_is_where_the_free_flight_would_rise(which: str, request) -> None:
    """At a ground state the flight's gap'' = -N / ((m_b + m_r) nu_z): the ground lets go exactly
    where N crosses zero, and the gap starts to grow there."""
    model: HybridModel = request.getfixturevalue(which)
    z = _flight_points(np.random.default_rng(RNG_SEED + 1), 200, gap=0.0)
    z[:, layout.FLIGHT_DGAP] = 0.0
    x, u = z[:, list(layout.GROUND_IN_FLIGHT)], z[:, -1]
    contact = dynamics.contact(x, u, P, backend=model.backend, track=model.track)
    normal = contact.normal
    assert normal[0] == model.normal_force(x[0], u[0])
    f = model.block("flight_rhs", model.hybrid("flight_rhs", z), "f")
    jet = model.track.jet(z[:, 0], 1 | layout.JET_WITH_NORMAL, "python")
    nu_z = jet[:, layout.jet_nu(0, 2)]
    np.testing.assert_allclose(f[:, 3], -normal / (TOTAL * nu_z), rtol=1e-10, atol=1e-10)
    assert np.any(normal < 0) and np.any(normal > 0)
    # Ground minus flight is the ground's force G on the bike (the contact kernel's):
    # (M c' + m_r l n') (s''_flight - s''_ground) + M e_z gap''_flight = -G.
    sdd = dynamics.s_ddot(x, u, P, backend=model.backend, track=model.track)
    c1 = jet[:, [layout.jet_c(1, i) for i in range(3)]]
    n1 = jet[:, [layout.jet_n(1, i) for i in range(3)]]
    lhs = (TOTAL * c1 + P.m_r * z[:, [4]] * n1) * (f[:, [1]] - sdd[:, None])
    lhs[:, 2] += TOTAL * f[:, 3]
    np.testing.assert_allclose(lhs, -contact.force, rtol=1e-10, atol=1e-9)
    if which == "rollers":  # a vertical rider: the ground pushes along nu only (T = 0)
        np.testing.assert_allclose(contact.along, 0.0, atol=1e-9)
    else:
        assert np.max(np.abs(contact.along)) > 10.0


def _energy(model: HybridModel, run) -> np.ndarray:
    kin = model.kinematics(run.x, run.u)
    return kin["kinetic"][:, 0] + kin["potential"][:, 0]


def test_energy_is_conserved_on_the_ground_and_in_flight_with_u0_and_e1(
    rollers: HybridModel,
) -> None:
    run = simulate(rollers, bench.X0, settings=HybridSettings(e=1.0, t_end=3.0))
    energy = _energy(rollers, run)
    assert {GROUND, FLIGHT} <= set(run.mode)
    assert sum(e.kind == LANDING for e in run.events) >= 2
    assert np.max(np.abs(energy - energy[0])) / energy[0] < 1e-8


def test_energy_is_constant_per_phase_and_drops_at_landing_by_the_impact_law(
    rollers: HybridModel,
) -> None:
    """e = 0: K + U constant within each phase (u = 0), and at the landing it drops by
    (m_b + m_r) v_n^2 / 2 (the rigid vertical rider loses its whole normal velocity)."""
    run = simulate(rollers, bench.X0, settings=HybridSettings(target=bench.TARGET))
    energy = _energy(rollers, run)
    segments = np.cumsum(np.r_[0, (run.mode[1:] != run.mode[:-1])])
    for k in np.unique(segments):
        e_k = energy[segments == k]
        assert np.max(np.abs(e_k - e_k[0])) / energy[0] < 1e-8
    landing = next(e for e in run.events if e.kind == LANDING)
    k = int(np.nonzero((run.t == landing.t) & (run.mode == GROUND))[0][0])
    assert run.mode[k - 1] == FLIGHT and run.t[k - 1] == landing.t
    assert energy[k] - energy[k - 1] == pytest.approx(landing.energy_change, rel=1e-9)
    assert landing.energy_change == pytest.approx(-TOTAL * landing.normal_speed**2 / 2, rel=1e-9)
    assert landing.energy_change < -100.0


@pytest.mark.parametrize("which", ["rollers", NORMAL_RIDER])
@pytest.mark.parametrize("e", [0.0, 0.4, 1.0])
def test_impact_balances_momentum(which: str, e: float, request) -> None:
    """m_b v_b + m_r v_r jumps by the ground's impulse P nu, the rider's own impulse is m_r dv_r,
    the bike's normal velocity is reversed times e, l and l' are held, dK is K+ - K-."""
    model: HybridModel = request.getfixturevalue(which)
    rng = np.random.default_rng(RNG_SEED + 2)
    for z in _flight_points(rng, 20, gap=0.0):
        z[layout.FLIGHT_DGAP] = -abs(z[layout.FLIGHT_DGAP]) - 0.5
        xf, u = z[:-1], z[-1]
        hit = model.impact(xf, u, e)
        out = model.hybrid("impact", z, e)[0]
        before, after = model.kinematics(xf, u), model.kinematics(hit.after, u)
        jump = (P.m_b * (after["v_bike"] - before["v_bike"])
                + P.m_r * (after["v_rider"] - before["v_rider"]))[0]  # fmt: skip
        nu = model.track.jet(xf[:1], 1 | layout.JET_WITH_NORMAL, "python")[0, layout.JET_NU :][:3]
        np.testing.assert_allclose(jump, hit.impulse * nu, atol=1e-10 * abs(hit.impulse))
        assert hit.impulse > 0  # the ground pushes
        rider = P.m_r * (after["v_rider"] - before["v_rider"])[0]
        np.testing.assert_allclose(out[4:7], rider, atol=1e-10 * np.max(np.abs(rider)))
        v_after = after["v_bike"][0] @ nu
        assert v_after == pytest.approx(-e * hit.normal_speed, abs=1e-12)
        assert hit.after[4:] == pytest.approx(xf[4:], abs=0) and hit.after[0] == xf[0]
        dk = after["kinetic"][0, 0] - before["kinetic"][0, 0]
        assert hit.kinetic_change == pytest.approx(dk, rel=1e-10, abs=1e-9)


def test_inelastic_landing_of_a_vertical_rider_without_link_rate_loses_the_normal_energy(
    rollers: HybridModel,
) -> None:
    """l' = 0: bike and rider move as one rigid body at the impact: dK = -(1 - e^2) M v_n^2/2."""
    z = _flight_points(np.random.default_rng(RNG_SEED + 3), 30, gap=0.0)
    z[:, layout.FLIGHT_DGAP] = -np.abs(z[:, layout.FLIGHT_DGAP]) - 0.1
    z[:, 5] = 0.0
    for e in (0.0, 0.5):
        for row in z:
            hit = rollers.impact(row[:-1], row[-1], e)
            assert hit.kinetic_change == pytest.approx(
                -(1 - e**2) * TOTAL * hit.normal_speed**2 / 2, rel=1e-10
            )


def test_a_ground_state_embeds_as_a_flight_state_on_the_surface() -> None:
    x = np.array([1.0, 2.0, 0.4, 0.1])
    xf = embed(x)
    assert xf[layout.FLIGHT_GAP] == 0 and xf[layout.FLIGHT_DGAP] == 0
    assert list(xf[list(layout.GROUND_IN_FLIGHT)]) == list(x)


def test_with_rolling_and_air_losses_lift_off_and_the_energy_account_hold() -> None:
    """Air drag acts on the rider in flight as on the ground, rolling resistance only on the
    ground: lift-off is still where the flight's gap'' = -N / (M nu_z) crosses 0, and
    Delta(K + U) = rider's work - rolling and air losses - landings' losses over a ride."""
    from pumptrack import hybrid_output
    from pumptrack.loss_presets import preset
    from pumptrack.params import Params

    lossy = Params(**(P.as_dict() | preset("dirt")))
    model = HybridModel(tracks.load("rollers"), lossy, "native")
    z = _flight_points(np.random.default_rng(RNG_SEED + 4), 50, gap=0.0)
    z[:, layout.FLIGHT_DGAP] = 0.0
    x, u = z[:, list(layout.GROUND_IN_FLIGHT)], z[:, -1]
    normal = dynamics.contact(x, u, lossy, track=model.track).normal
    f = model.block("flight_rhs", model.hybrid("flight_rhs", z), "f")
    nu_z = model.track.jet(z[:, 0], 1 | layout.JET_WITH_NORMAL, "python")[:, layout.jet_nu(0, 2)]
    np.testing.assert_allclose(f[:, 3], -normal / (TOTAL * nu_z), rtol=1e-10, atol=1e-10)
    schedule = InputSchedule(np.array([0.0, 0.1, 0.3]), np.array([8.0, -4.0, 0.0]))
    run = simulate(model, bench.X0, schedule, HybridSettings(target=bench.TARGET))
    assert any(e.kind == LANDING for e in run.events)
    tab = hybrid_output.table(model, run)
    energy = hybrid_output.summarize(model, run, tab, HybridSettings(), {})["energy"]
    assert energy["rolling_and_air_J"] > 20.0 and abs(energy["rider_work_J"]) > 20.0
    assert abs(energy["balance_residual_J"]) < 1e-5 * energy["rolling_and_air_J"]

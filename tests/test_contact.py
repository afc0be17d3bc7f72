"""Contact forces and the rider's power: invariants on every built-in track."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from pumptrack import derived, dynamics, layout, ocp, report_text, solve, tracks
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.rideable import judge
from pumptrack.rollout import simulate
from pumptrack.tracks.arclength import line_speed

TRACKS = ("paper", "rollers", "oval", "oval-survey")
#: TRACKS, the survey's cases slow (its Fourier fit, on each load, takes seconds on a busy machine)
TRACKS_QUICK = [
    n if n != "oval-survey" else pytest.param(n, marks=pytest.mark.slow) for n in TRACKS
]


def _points(track: tracks.Track, n: int = 400, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    x = rng.uniform([0, -2, 0.3, -1], [track.extent, 2, 0.6, 1], (n, 4))
    return x, rng.uniform(-8, 30, n)


def test_a_flat_straight_carries_exactly_the_weight() -> None:
    flat = tracks.load("rollers", {"A": 0.0})
    params = Params()
    x = np.array([[1.0, 6.0, 0.45, 0.0], [5.0, -3.0, 0.3, 0.0]])
    for backend in ("native", "python"):
        c = dynamics.contact(x, np.zeros(2), params, backend, flat)
        weight = (params.m_b + params.m_r) * params.g_grav
        np.testing.assert_allclose(c.normal, weight, rtol=1e-14)
        np.testing.assert_allclose([c.along, c.lateral, c.power_link], 0.0, atol=1e-12)
    # a rider pushing down (u > 0 extends l upward on a vertical link) loads the ground more
    pushing = dynamics.contact(x, np.full(2, 10.0), params, "native", flat)
    np.testing.assert_allclose(pushing.normal, weight + params.m_r * 10.0, rtol=1e-14)


@pytest.mark.parametrize("name", TRACKS_QUICK)
def test_ground_power_is_link_minus_internal_power(name: str) -> None:
    """P_int - P_link = -G . v_b: n(s) is imposed, so the ground pushes along the path."""
    track = tracks.load(name)
    x, u = _points(track)
    c = dynamics.contact(x, u, track=track)
    scale = np.max(np.abs(c.power_internal))
    np.testing.assert_allclose(c.power_internal - c.power_link, -c.power_ground, atol=1e-11 * scale)
    python = dynamics.contact(x, u, backend="python", track=track)
    for a, b in ((c.normal, python.normal), (c.grip, python.grip), (c.force, python.force)):
        assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(b))


@pytest.mark.parametrize("name", TRACKS_QUICK)
def test_link_power_is_the_rate_of_change_of_energy(name: str) -> None:
    """d(K + U)/dt along the flow (central differences) equals P_link at random states."""
    track = tracks.load(name)
    x, u = _points(track, 200)
    f = dynamics.rhs(x, u, track=track)
    eps = 1e-6

    def energy(states: np.ndarray) -> np.ndarray:
        kin = dynamics.kinematics(states, track=track)
        return kin.kinetic + kin.potential

    rate = (energy(x + eps * f) - energy(x - eps * f)) / (2 * eps)
    power = dynamics.contact(x, u, track=track).power_link
    scale = np.max(np.abs(power))
    assert scale > 10.0  # the links do work at these states
    np.testing.assert_allclose(power, rate, atol=1e-6 * scale)


@pytest.mark.parametrize("name", ["paper", "oval"])
def test_ground_force_balances_the_momentum_change(name: str) -> None:
    """G + (m_b + m_r) g = m_b a_b + m_r a_r, accelerations from second differences of the
    simulated positions (an independent route to the chain-rule accelerations)."""
    track = tracks.load(name)
    params = Params()
    h = 1e-3
    x0 = np.array(OcpSettings(track=track).initial_state)
    u = 8.0 * np.sin(np.arange(400) * h * 9.0)
    traj = simulate(x0, u, h, params, track=track)
    kin = dynamics.kinematics(traj.x, params, track=track)
    a_b = (kin.bike[2:] - 2 * kin.bike[1:-1] + kin.bike[:-2]) / h**2
    a_r = (kin.rider[2:] - 2 * kin.rider[1:-1] + kin.rider[:-2]) / h**2
    g = np.array([0.0, 0.0, -params.g_grav])
    momentum = params.m_b * (a_b - g) + params.m_r * (a_r - g)
    # the second difference at step k spans the inputs u[k-1] and u[k]: G with their mean
    # (measured: 2.1e-6 on the paper, 1.2e-5 on the oval; with u[k] alone 1.8e-3, 1.2e-3)
    G = dynamics.contact(traj.x[1:-1], (u[:-1] + u[1:]) / 2, params, track=track).force
    scale = np.max(np.abs(G))
    assert np.max(np.abs(momentum - G)) < 5e-5 * scale


def test_the_paper_optimum_closes_its_energy_balance() -> None:
    """Delta(K + U) = W_link over the optimum to 1e-6 relative (RK4-stage quadrature)."""
    result = ocp.solve(OcpSettings())
    s = result.settings
    d = derived.evaluate(result.t, result.x, result.u, s.h, s.params, s.track)
    change = d.energy[-1] - d.energy[0]
    assert abs(change) > 1e3
    assert abs(change - d.work_link[-1]) < 1e-6 * abs(change)
    # the nodes alone (trapezoid of P at the grid points) do not close it as well
    trapezoid = float(np.trapezoid(d.contact.power_link, result.t))
    assert abs(change - trapezoid) > 10 * abs(change - d.work_link[-1])


@pytest.fixture(scope="module")
def paper_out(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("contact")
    assert solve.main(["--quiet", "--no-figures", "--out", str(out)]) == 0
    return out


def test_outputs_carry_contact_and_power(paper_out: Path) -> None:
    with (paper_out / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0][-6:] == ["N", "T", "S", "grip", "P_link", "P_int"]
    summary = json.loads((paper_out / "summary.json").read_text())
    contact, rider = summary["contact"], summary["rider"]
    assert set(contact) == {
        "normal_force_min_N", "normal_force_min_t", "normal_force_max_N", "grip_max",
        "grip_max_t", "grip_max_dist_m", "lift_off",
    }  # fmt: skip
    assert set(rider) == {
        "work_link_J", "work_internal_J", "power_link_max_W", "power_internal_max_W",
        "work_by_lap_J",
    }  # fmt: skip
    normal = np.array([float(r[-6]) for r in rows[1:]])
    assert contact["normal_force_min_N"] <= normal.min() and not contact["lift_off"]
    assert len(rider["work_by_lap_J"]) == int(summary["laps"])
    for run in summary["passive"].values():  # u = 0, l' = 0: the rider does no work
        assert run["rider"]["work_link_J"] == 0.0 and run["rider"]["power_link_max_W"] == 0.0
        assert run["contact"]["normal_force_min_N"] > 0


def test_lift_off_is_reported_on_fast_rollers(tmp_path: Path) -> None:
    """Over 0.4 m rollers at 9 m/s the ground would have to pull: N < 0 is flagged."""
    track = tracks.load("rollers")
    traj = simulate([0.0, 9.0, 0.45, 0.0], np.zeros(200), 0.01, track=track)
    d = derived.evaluate(traj.t, traj.x, traj.u, 0.01, Params(), track)
    report = derived.summary(d, traj.x[:, 0], track)
    assert report["contact"]["lift_off"] and report["contact"]["normal_force_min_N"] < 0
    assert layout.KERNEL_JET_ORDER["contact"] & layout.JET_WITH_NORMAL


def test_grip_is_reported_only_where_the_ground_carries_a_share_of_the_weight() -> None:
    """A coast of the oval that leaves the ground: as N -> 0 the ratio |(S, T)| / N grows
    without bound; the summary's peak, its time and place, and the report's sentence are
    taken only where N >= GRIP_MIN_LOAD of the weight."""
    track = tracks.load("oval")
    traj = simulate([0.0, 1.5, 0.45, 0.0], np.zeros(300), 0.01, track=track)
    params = Params()
    d = derived.evaluate(traj.t, traj.x, traj.u, 0.01, params, track)
    weight = (params.m_b + params.m_r) * params.g_grav
    normal = np.concatenate([d.contact.normal, d.stage_contact.normal.ravel()])
    grip = np.concatenate([d.contact.grip, d.stage_contact.grip.ravel()])
    times = np.concatenate([d.t, d.stage_t.ravel()])
    carried = normal >= derived.GRIP_MIN_LOAD * weight
    contact = derived.summary(d, traj.x[:, 0], track)["contact"]
    assert contact["lift_off"] and np.max(grip[normal > 0]) > 10 * contact["grip_max"]
    k = int(np.argmax(np.where(carried, grip, -np.inf)))
    assert contact["grip_max"] == grip[k] and contact["grip_max_t"] == times[k]
    s = np.concatenate([traj.x[:, 0], d.stage_s.ravel()])[k]
    fine = np.linspace(0.0, s, 20001)
    along = float(np.trapezoid(line_speed(track, fine), fine))
    assert contact["grip_max_dist_m"] == pytest.approx(along, rel=1e-6)
    sentence = report_text.grip_sentence(contact)
    assert f"mu = {contact['grip_max']:.2f} (at t = {times[k]:.2f} s, {along:.1f} m" in sentence
    assert f"under {derived.GRIP_MIN_LOAD:.0%} of the weight" in sentence
    none = {**contact, "grip_max": None, "grip_max_t": None, "grip_max_dist_m": None}
    assert "never carries" in report_text.grip_sentence(none)
    verdict = judge(d, OcpSettings(track=track), traj.x, traj.u)  # against asphalt's mu
    assert verdict["grip"]["max"] == contact["grip_max"] and not verdict["grip"]["ok"]
    (why,) = [w for w in verdict["reasons"] if "friction" in w]
    short = verdict["grip"]["excess_max_N"]
    assert f"needs {short:.0f} N more friction than grip" in why and short > 0

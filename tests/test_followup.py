"""Our hybrid model against the follow-up's published equations (pumptrack.scenarios.
followup_model): they agree in flight and differ on the ground and at landing; these tests
decide which is right, by energy conservation with u = 0 and momentum balance at the impact."""

from __future__ import annotations

import numpy as np
import pytest

from pumptrack import dynamics, tracks
from pumptrack.hybrid_model import HybridModel
from pumptrack.scenarios import followup_model as fm
from pumptrack.scenarios import roller_benchmark as bench

P = bench.PARAMS
TOTAL = P.m_b + P.m_r


@pytest.fixture(scope="module")
def model() -> HybridModel:
    return HybridModel(tracks.load("rollers"), P, "native")


def _states(n: int, seed: int = 3) -> np.ndarray:
    """Random (x, x', gap, gap', l, l') and u."""
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(0, 6, n), rng.uniform(2, 8, n), rng.uniform(0, 0.4, n), rng.uniform(-3, 3, n),
        rng.uniform(0.28, 0.6, n), rng.uniform(-1, 1, n), rng.uniform(-8, 30, n),
    ])  # fmt: skip


def test_the_rollers_are_the_follow_ups() -> None:
    assert bench.matches(tracks.load("rollers"))
    assert not bench.matches(tracks.load("rollers", {"A": 0.25}))


def test_flight_agrees_with_the_follow_up(model: HybridModel) -> None:
    z = _states(100)
    ours = model.block("flight_rhs", model.hybrid("flight_rhs", z), "f")[:, [1, 3, 5]]
    theirs = np.array([fm.free_acceleration(row[:6], row[6]) for row in z])
    np.testing.assert_allclose(ours, theirs, rtol=1e-12, atol=1e-11)


def _energy_rate(f, state: np.ndarray, u: float = 0.0, step: float = 1e-5) -> float:
    """d(K + U)/dt along the vector field f (central difference along the flow)."""
    rate = np.array([state[1], f(state)[0], state[3], f(state)[1], state[5], u])
    return (fm.energy(state + step * rate) - fm.energy(state - step * rate)) / (2 * step)


def test_on_the_ground_ours_conserves_energy_and_the_follow_ups_does_not(
    model: HybridModel,
) -> None:
    """u = 0, l' = 0 on the surface: a frictionless ground does no work, so d(K + U)/dt = 0.
    The follow-up's sliding mode has x'' larger by the factor 1 + h'^2 and makes energy."""
    track = model.track
    worst_ours, worst_theirs = 0.0, 0.0
    for row in _states(40, seed=4):
        state = np.array([row[0], row[1], 0.0, 0.0, row[4], 0.0])
        x4 = state[[0, 1, 4, 5]]
        sdd = dynamics.s_ddot(x4, 0.0, P, track=track).item()
        theirs = fm.sliding_acceleration(state, 0.0)
        h1, _ = fm.slopes(state[0])
        assert theirs[0] == pytest.approx(sdd * (1 + h1**2), rel=1e-10, abs=1e-12)
        scale = TOTAL * state[1] ** 3  # J/s for this speed
        ours_rate = _energy_rate(lambda s, a=sdd: (a, 0.0), state)
        theirs_rate = _energy_rate(lambda s: fm.sliding_acceleration(s, 0.0), state)
        worst_ours = max(worst_ours, abs(ours_rate) / scale)
        worst_theirs = max(worst_theirs, abs(theirs_rate) / scale)
    assert worst_ours < 1e-8
    assert worst_theirs > 1e-2


def test_at_landing_ours_conserves_the_momentum_along_the_surface(model: HybridModel) -> None:
    """A frictionless impact acts along the normal: m_b v_b + m_r v_r keeps its component along
    the surface. The follow-up's jump x'+ = x'- + h' gap'- changes it by M h'^3 gap'- / |c'|."""
    for row in _states(30, seed=5):
        state = np.array([row[0], row[1], 0.0, -abs(row[3]) - 0.5, row[4], row[5]])
        h1, _ = fm.slopes(state[0])
        tangent = np.array([1.0, 0.0, h1]) / np.hypot(1.0, h1)

        def momentum(x):
            kin = model.kinematics(x, 0.0)
            return (P.m_b * kin["v_bike"] + P.m_r * kin["v_rider"])[0]

        ours = model.impact(state, 0.0, 0.0).after
        theirs = fm.impact(state)
        before = momentum(state) @ tangent
        assert momentum(ours) @ tangent == pytest.approx(before, rel=1e-12, abs=1e-9)
        assert abs(ours[3]) < 1e-12 and theirs[3] == 0.0
        change = TOTAL * h1**3 * state[3] / np.hypot(1.0, h1)  # theirs: nonzero where h' != 0
        assert momentum(theirs) @ tangent - before == pytest.approx(change, rel=1e-9, abs=1e-9)


def test_the_follow_ups_ride_differs_from_ours_by_its_ground_phase() -> None:
    """Its passive ride: same kind of event sequence (one flight to 2 pi), energy not kept on
    the ground (drift of per cent), and so another time to the target."""
    ride = fm.ride()
    assert len(ride.lift_off) == 1 and len(ride.landing) == 1
    assert ride.energy_drift_ground > 1e-3
    assert ride.time_to_target is not None and ride.time_to_target > 1.0

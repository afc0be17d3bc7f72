"""The pumping rider's roll-out: the guess where the passive bike does not reach the target."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pumptrack import dynamics, solve
from pumptrack.initial_guesses import initial_guess, passive_time
from pumptrack.pumped_rollout import KD, pumped
from pumptrack.rollout import simulate
from tests.conftest import needs_native

pytestmark = needs_native


def _slow_start() -> solve.OcpSettings:
    """The rollers from 2 m/s: 2 J/kg of kinetic energy against 3.9 J/kg to climb the first
    0.4 m roller."""
    return solve.settings_from({"track": "rollers", "objective": "min-time", "v0": 2.0})


def _ride(s: solve.OcpSettings):
    return pumped(s.initial_state, s.target, s.h, 120.0, s.params, s.track, s.l_bounds,
                  s.u_bounds)  # fmt: skip


def test_the_pumping_rider_gets_over_the_roller_the_passive_bike_cannot_climb() -> None:
    s = _slow_start()
    assert passive_time(s, "native") is None
    ride = _ride(s)
    assert ride is not None and ride.x[-1, 0] >= s.target > ride.x[-2, 0]
    # a roll-out of its own inputs: the states are RK4 steps of them
    again = simulate(s.initial_state, ride.u, s.h, s.params, "native", s.track)
    assert np.max(np.abs(again.x - ride.x)) < 1e-9
    assert np.all(ride.u >= s.u_bounds[0]) and np.all(ride.u <= s.u_bounds[1])
    # it rocks in the first trough without going over the crest behind it (x = -pi / k)
    assert ride.x[:, 0].min() > -math.pi / dict(s.track.values)["k"]
    backwards = ride.x[:-1, 1] <= 0.0
    assert backwards.any()  # it did roll back
    np.testing.assert_allclose(ride.u[backwards], np.clip(-KD * ride.x[:-1, 3][backwards],
                                                          *s.u_bounds))  # fmt: skip
    # the link's work is what carried it: pushing where the ground pushes harder than the
    # weight, yielding where it pushes less
    c = dynamics.contact(ride.x[:-1], ride.u, s.params, "native", s.track)
    assert np.sum(c.power_link) * s.h > 0.0


def test_the_guess_ends_on_the_target_at_its_horizon() -> None:
    s = _slow_start()
    guess = initial_guess(s, "native")
    assert guess.T is not None and guess.x.shape == (s.N + 1, 4) and guess.u.shape == (s.N,)
    assert guess.x[0] == pytest.approx(np.array(s.initial_state))
    assert guess.x[-1, 0] == pytest.approx(s.target, abs=1e-2)
    ride = _ride(s)
    assert ride is not None and guess.T == pytest.approx(ride.t[-1], abs=s.h)


@pytest.mark.slow
def test_a_realistic_min_time_from_a_crawl_is_answered_and_rideable(tmp_path) -> None:
    """Before the pumping guess: 'no initial guess reaches the target' (the distance optimum
    over 3 s stops at 0.74 m)."""
    out = tmp_path / "crawl"
    argv = ["--quiet", "--no-figures", "--track", "rollers", "--objective", "min-time",
            "--v0", "2", "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ipopt_success"] and summary["rideable"]["verdict"] == "yes"
    ride = _ride(_slow_start())
    assert ride is not None and summary["T"] < ride.t[-1]  # the optimum improves on the guess
    assert summary["s_T"] == pytest.approx(summary["target"])

"""The periodic objective (a steady lap): periodicity, the power budget, the positive-work
quadrature against an independent replay, the energy balance, the refusals, both backends."""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest

from pumptrack import derived, dynamics, nlp, ocp, solve, steady, steady_summary, tracks
from pumptrack.guess import Guess
from pumptrack.integrator import STAGE_WEIGHTS, rk4_step
from pumptrack.loss_presets import PRESETS
from pumptrack.nlp import OcpResult, build_nlp
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from tests.test_objectives import _defects

ASPHALT = Params(**PRESETS["asphalt"])
N = 60  #: coarse enough for the suite, fine enough for a lap of the oval's rollers
POWER = 150.0  #: [W]
LAP_TIME = 8.0  #: [s]


def _settings(**kwargs) -> OcpSettings:
    return OcpSettings(track=tracks.load("oval"), objective="periodic", params=ASPHALT,
                       intervals=N, **kwargs)  # fmt: skip


@pytest.fixture(scope="module")
def steady_lap() -> steady.Outcome:
    """The least work for an 8 s lap of the oval with asphalt losses."""
    return steady.solve(_settings(lap_time=LAP_TIME))


@pytest.fixture(scope="module")
def fastest() -> steady.Outcome:
    """The fastest steady lap of the oval at a mean positive link power of 150 W."""
    return steady.solve(_settings(power=POWER))


def _periodicity(result: OcpResult) -> float:
    shift = np.array([result.settings.track.extent, 0.0, 0.0, 0.0])
    return float(np.max(np.abs(result.x[-1] - result.x[0] - shift)))


def _evaluate(result: OcpResult) -> derived.Derived:
    s = result.settings
    return derived.evaluate(result.t, result.x, result.u, result.h, s.params, s.track)


@pytest.mark.slow  # the steady_lap and fastest fixtures: two steady laps
@pytest.mark.parametrize("which", ["steady_lap", "fastest"])
def test_the_steady_lap_is_periodic_on_the_ground_within_its_bounds(which, request) -> None:
    outcome: steady.Outcome = request.getfixturevalue(which)
    result, s = outcome.result, outcome.result.settings
    assert outcome.exists and result.success
    assert s.params == ASPHALT  # solved at the full losses, not a scaled continuation step
    assert _periodicity(result) <= 1e-8 and outcome.info["periodicity_error"] <= 1e-8
    assert result.max_defect <= 1e-8 and _defects(result) <= 1e-8
    assert result.x[0, 0] == s.initial_state[0]  # s_0 fixed, the entry speed free
    assert result.x[0, 1] != s.initial_state[1]
    d = _evaluate(result)
    assert min(d.contact.normal.min(), d.stage_contact.normal.min()) >= -1e-6  # N >= 0
    lo, hi = s.l_bounds
    assert np.all(result.x[:, 2] >= lo) and np.all(result.x[:, 2] <= hi)
    assert np.all(result.u >= s.u_bounds[0]) and np.all(result.u <= s.u_bounds[1])


@pytest.mark.slow  # the steady_lap fixture: a steady lap in a given time
def test_the_lap_time_mode_holds_its_lap_time_with_the_least_work(steady_lap) -> None:
    result = steady_lap.result
    assert result.T == LAP_TIME
    d = _evaluate(result)
    assert result.objective == pytest.approx(derived.mean_positive_power(d))
    assert d.work_link_positive[-1] >= d.work_link[-1] > 0  # the rider does net work


@pytest.mark.slow  # the fastest fixture: a steady lap at a power budget
def test_the_power_budget_is_met_and_active(fastest) -> None:
    result = fastest.result
    mean = derived.mean_positive_power(_evaluate(result))
    assert mean <= POWER + 1e-6 and mean >= POWER - 1e-6
    assert fastest.info["power_budget_active"] is True
    assert result.objective == pytest.approx(result.T, rel=1e-12)


@pytest.mark.slow  # the fastest fixture: a steady lap at a power budget
def test_more_power_holds_a_faster_lap(fastest, steady_lap) -> None:
    """8 s needs about 100 W: 150 W holds a shorter lap."""
    assert steady_lap.result.objective < POWER
    assert fastest.result.T < LAP_TIME


@pytest.mark.slow  # the steady_lap and fastest fixtures: two steady laps
@pytest.mark.parametrize("which", ["steady_lap", "fastest"])
def test_positive_work_is_the_stage_quadrature_of_an_independent_replay(which, request) -> None:
    """W+ from the slacks is exactly what RK4 gives for the augmented state W' = max(P_link, 0)
    at the NLP's step: a replay of (x, W) with the integrator's rk4_step on numpy kernels
    (another code path than the NLP's native pt_path_dt) reproduces x_{k+1} and W+ / T; finer
    replays (2, 8 substeps per interval) converge, the stage quadrature being their first
    member."""
    outcome: steady.Outcome = request.getfixturevalue(which)
    result = outcome.result
    s = result.settings
    sigma = result.aux
    assert sigma is not None and sigma.shape == (N, 4)
    d = _evaluate(result)
    stage_power = d.stage_contact.power_link  # sigma = max(P, 0) to the barrier's gap:
    gap = 1e-8 * np.max(np.abs(stage_power))
    np.testing.assert_allclose(sigma, np.maximum(stage_power, 0.0), rtol=0, atol=gap)
    slack_mean = float(np.sum(sigma @ np.asarray(STAGE_WEIGHTS)) / N)
    assert slack_mean == pytest.approx(outcome.info["mean_power_slack_W"], rel=1e-14)

    def augmented(z: np.ndarray, u: np.ndarray) -> np.ndarray:
        x = z[:, :4]
        power = dynamics.contact(x, u, s.params, "native", s.track).power_link
        rate = dynamics.rhs(x, u, s.params, "native", s.track)
        return np.concatenate([rate, np.maximum(power, 0.0)[:, None]], axis=1)

    def replay(substeps: int) -> tuple[np.ndarray, float]:
        z = np.concatenate([result.x[:-1], np.zeros((N, 1))], axis=1)  # every interval at once
        for _ in range(substeps):
            z = rk4_step(augmented, z, result.u, result.h / substeps)
        return z[:, :4], float(np.sum(z[:, 4]) / result.T)

    x_next, mean_1 = replay(1)
    np.testing.assert_allclose(x_next, result.x[1:], atol=1e-8)  # the NLP's own step
    assert mean_1 == pytest.approx(slack_mean, rel=1e-8)
    assert mean_1 == pytest.approx(derived.mean_positive_power(d), rel=1e-8)
    mean_2, mean_8 = replay(2)[1], replay(8)[1]
    assert abs(mean_8 - mean_2) < abs(mean_2 - mean_1)


@pytest.mark.slow  # the steady_lap fixture: a steady lap in a given time
def test_coasting_from_the_entry_speed_loses_the_lap(steady_lap) -> None:
    """The passive comparison: u = 0 from the steady lap's entry state with the losses."""
    result = steady_lap.result
    runs = ocp_passive(result)
    info = steady_summary.summary(result.settings, result, steady_lap, runs)
    assert info["entry_speed_m_s"] > 0
    for run in info["coasting"].values():
        assert run["laps_in_T"] < 1.0
        assert run["speed_at_T_m_s"] < info["entry_speed_m_s"]


def ocp_passive(result: OcpResult):
    from pumptrack import passive

    runs = passive.runs_for(result)
    assert all(np.allclose(r.trajectory.x[0, :2], result.x[0, :2]) for r in runs)
    return runs


@pytest.mark.slow  # the steady_lap fixture: a steady lap in a given time
def test_native_and_python_backends_agree(steady_lap) -> None:
    """The python backend's problem (CasADi SX of the generated kernels, its own derivatives),
    restarted from the native optimum and its multipliers, is at its optimum there too: the
    KKT conditions of one are those of the other."""
    native = steady_lap.result
    guess = Guess(native.x, native.u, native.lam_x, native.lam_g, T=native.T, aux=native.aux)
    built = build_nlp(native.settings, "python", warm_start=True)
    python = ocp.solve(guess=guess, nlp=built)
    assert python.backend == "python" and python.success and python.iterations <= 5
    assert python.objective == pytest.approx(native.objective, rel=1e-9)
    assert np.max(np.abs(python.x - native.x)) < 1e-7


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"params": Params(), "lap_time": 8.0}, "periodic needs losses"),
        ({"track": tracks.load("rollers"), "lap_time": 8.0}, "needs a closed track"),
        ({}, "exactly one of power"),
        ({"power": 100.0, "lap_time": 8.0}, "exactly one of power"),
        ({"power": -1.0}, "power must be positive"),
        ({"lap_time": 8.0, "target": 3.0}, "give no target"),
    ],
)
def test_periodic_settings_are_validated(kwargs: dict, message: str) -> None:
    base = {"track": tracks.load("oval"), "params": ASPHALT, "objective": "periodic"}
    with pytest.raises(ValueError, match=message):
        OcpSettings(**{**base, **kwargs})


def test_power_and_lap_time_apply_to_periodic_only() -> None:
    with pytest.raises(ValueError, match="power applies to the objective periodic"):
        OcpSettings(objective="min-time", power=100.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--track", "oval", "--ideal", "--lap-time", "8"], "periodic needs losses"),
        (["--track", "rollers", "--losses", "asphalt", "--power", "100"], "closed track"),
    ],
)
def test_command_line_refusals_are_one_line(tmp_path, args, message, capsys) -> None:
    assert solve.main(["--quiet", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


@pytest.mark.slow  # a steady lap through the command line
def test_command_line_writes_the_steady_lap(tmp_path, capsys) -> None:
    out = tmp_path / "steady"
    args = ["--quiet", "--no-figures", "--track", "oval", "--ideal", "--losses", "asphalt",
            "--lap-time", "8", "--N", str(N), "--out", str(out)]  # fmt: skip
    assert solve.main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    p = summary["periodic"]
    assert summary["objective_kind"] == "periodic" and summary["T"] == LAP_TIME
    assert summary["lap_times"] == [pytest.approx(LAP_TIME)]
    assert summary["mean_speed"] > 0 and summary["mean_power_W"] > 0
    assert p["mode"] == "lap_time" and p["lap_time_s"] == LAP_TIME and p["exists"]
    assert p["entry_speed_m_s"] == pytest.approx(summary["speed_0"])
    assert p["periodicity_error"] <= 1e-8 and set(p["coasting"]) == {"l_min", "l_mid", "l_max"}
    assert "entry speed [m/s]" in capsys.readouterr().out


def test_the_largest_loss_scale_is_bracketed(monkeypatch) -> None:
    """The continuation's search on a problem that holds a lap up to a loss scale of 0.3: the
    solver replaced by that rule (a real infeasible search costs a minute: README, Periodic),
    the answer is bracketed to 2 MIN_SCALE_STEP around it, with every solve logged."""
    limit, tried = 0.3, []
    settings = _settings(lap_time=LAP_TIME)
    lossless = steady.lossless_lap(settings, LAP_TIME, "native")

    def fake_solve(s: OcpSettings, backend: str, guess: Guess):
        scale = s.params.c_rr / ASPHALT.c_rr
        tried.append(scale)
        ok = scale <= limit
        return SimpleNamespace(
            success=ok, status="Solve_Succeeded" if ok else "Infeasible_Problem_Detected",
            iterations=1, solve_seconds=0.0, settings=s, x=lossless.x, u=lossless.u,
            T=LAP_TIME, aux=np.zeros((N, 4)),
        )  # fmt: skip

    monkeypatch.setattr(nlp, "solve", fake_solve)
    outcome = steady.solve(settings)
    lo, hi = outcome.info["max_loss_scale_bracket"]
    assert not outcome.exists and outcome.info["max_loss_scale"] == lo
    assert limit - 2 * steady.MIN_SCALE_STEP < lo <= limit < hi < lo + 2 * steady.MIN_SCALE_STEP
    assert 1.0 not in tried  # stalled below it: the bracket is the answer, no full solve
    assert len(outcome.info["continuation"]) == len(tried)
    assert "the largest loss scale that holds one is" in steady_summary.answer(outcome.info)


def test_the_implied_ground_floor_goes_with_the_objective() -> None:
    """Periodic implies N >= 0; switching the objective away drops it, a given floor stays."""
    lap = _settings(lap_time=LAP_TIME)
    assert lap.min_normal_force == 0.0
    assert lap.with_(objective="min-time", lap_time=None).min_normal_force is None
    assert lap.with_(lap_time=7.0).min_normal_force == 0.0
    floor = _settings(lap_time=LAP_TIME, min_normal_force=100.0)
    assert floor.with_(objective="min-time", lap_time=None).min_normal_force == 100.0


def test_no_lap_says_why_from_the_lossless_lap() -> None:
    """The reason a no-lap answer gives: a grid too coarse for the lap (its RK4 stages leave
    the ground where a finer grid's do not: the oval's 8 s lap at N = 60), a lap time whose
    lossless lap leaves the ground on any grid (6 s), or neither (the bounds)."""
    coarse = steady.no_lap_reason(_settings(lap_time=LAP_TIME), "native")
    assert "the grid is too coarse" in coarse and "--N 120 or more" in coarse
    short = steady.no_lap_reason(_settings(lap_time=6.0), "native")
    assert "at 6 s even the lossless passive lap leaves the ground" in short
    held = steady.no_lap_reason(_settings(lap_time=LAP_TIME).with_(intervals=200), "native")
    assert "out of reach of the l and u bounds" in held

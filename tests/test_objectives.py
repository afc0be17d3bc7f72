"""The free-time objectives (min-time, laps): verified optima, the passive comparison, both
solvers and both backends, the settings and the command line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from pumptrack import derived, nlp, ocp, passive, solve, tracks, trajectory
from pumptrack.casadi_model import model_functions
from pumptrack.evaluation import evaluate_solution
from pumptrack.initial_guesses import initial_guess, passive_time
from pumptrack.nlp import OcpResult, nlpsol_options
from pumptrack.problem import DEFAULT_N, DEFAULT_SOLVER, FAST_START, TOL, OcpSettings
from pumptrack.rollout import simulate
from tests.conftest import needs_native

LAP = 2 * math.pi  #: one lap of the paper's track in phi


@pytest.fixture(scope="module")
def lap() -> OcpResult:
    """The paper's minimum-time lap, default solver, N = 500."""
    return ocp.solve(OcpSettings(objective="min-time"))


@pytest.fixture(scope="module")
def two_laps() -> OcpResult:
    return ocp.solve(OcpSettings(objective="laps", laps=2, intervals=400))


def _defects(result: OcpResult) -> float:
    """Largest |x_{k+1} - F(x_k, u_k, h)| recomputed with the free-step horizon."""
    s, n = result.settings, result.settings.N
    model = model_functions(s.params, s.h, "native", s.track)
    steps = np.full((1, n), result.h)
    predicted = np.array(model.horizon_dt(n)(result.x[:-1].T, result.u[None, :], steps)).T
    return float(np.max(np.abs(result.x[1:] - predicted)))


@pytest.mark.parametrize("which", ["lap", "two_laps"])
def test_free_time_optimum_satisfies_its_constraints(which: str, request) -> None:
    result: OcpResult = request.getfixturevalue(which)
    s = result.settings
    assert result.success and result.status == "Solve_Succeeded"
    assert result.max_defect <= 1e-8 and _defects(result) <= 1e-8
    assert result.x[-1, 0] == pytest.approx(s.target, abs=1e-9)  # the target is reached
    assert s.target == pytest.approx((s.laps or 1) * LAP)
    np.testing.assert_array_equal(result.x[0], s.initial_state)
    lo, hi = s.l_bounds
    assert np.all(result.x[:, 2] >= lo) and np.all(result.x[:, 2] <= hi)
    assert np.all(result.u >= s.u_bounds[0]) and np.all(result.u <= s.u_bounds[1])
    assert result.objective == pytest.approx(result.T, rel=1e-12)  # J = T (w_u = 0)
    np.testing.assert_allclose(np.diff(result.t), result.h, rtol=1e-12)


@pytest.mark.parametrize("which", ["lap", "two_laps"])
def test_free_time_optimum_replays_through_simulate(which: str, request) -> None:
    result: OcpResult = request.getfixturevalue(which)
    s = result.settings
    replay = simulate(s.initial_state, result.u, result.h, s.params, track=s.track)
    assert np.max(np.abs(replay.x - result.x)) <= 1e-8


@pytest.mark.parametrize("which", ["lap", "two_laps"])
def test_free_time_optimum_beats_every_passive_run(which: str, request) -> None:
    """Every u = 0 run needs longer to the same target, lap by lap too."""
    result: OcpResult = request.getfixturevalue(which)
    runs = passive.runs_for(result)
    assert [r.label for r in runs] == ["l_min", "l_mid", "l_max"]
    laps = result.settings.laps or 1
    ours = trajectory.lap_times(result.trajectory(), LAP)
    assert len(ours) == laps and sum(ours) == pytest.approx(result.T, rel=1e-12)
    for run in runs:
        assert run.time_to_target is not None and run.time_to_target > result.T
        theirs = trajectory.lap_times(run.trajectory, LAP, laps)
        assert len(theirs) == laps and sum(theirs) == pytest.approx(run.time_to_target)
    # and the optimum pumps: it uses both l bounds
    lo, hi = result.settings.l_bounds
    assert np.isclose(result.x[:, 2].min(), lo, atol=1e-6)
    assert np.isclose(result.x[:, 2].max(), hi, atol=1e-6)


def test_the_two_laps_are_the_passive_guess_lap_times_made_faster(two_laps: OcpResult) -> None:
    """The second lap starts faster than the first (the pumping carries over)."""
    first, second = trajectory.lap_times(two_laps.trajectory(), LAP)
    assert second < first < 4.3


@needs_native
def test_both_solvers_reach_the_same_minimum_time(lap: OcpResult) -> None:
    other = "ipopt" if lap.settings.solver == "fatrop" else "fatrop"
    again = ocp.solve(lap.settings.with_(solver=other, tol=lap.settings.tol))  # like for like
    assert again.success and again.settings.solver == other
    assert again.objective == pytest.approx(lap.objective, rel=1e-8)
    # the same ride: s and s' agree everywhere (measured 1.0e-9, 4.6e-7); l' at the finish and
    # u over the last intervals are free to within the tolerance (they hardly change T)
    assert np.max(np.abs(again.x[:, 0] - lap.x[:, 0])) < 1e-8
    assert np.max(np.abs(again.x[:, 1] - lap.x[:, 1])) < 5e-6


@pytest.mark.slow  # a min-time solve on the Python backend
def test_native_and_python_backends_agree() -> None:
    settings = OcpSettings(objective="min-time", intervals=100, solver="ipopt")
    native, python = (ocp.solve(settings, backend=b) for b in ("native", "python"))
    assert python.backend == "python" and python.success and native.success
    assert native.objective == pytest.approx(python.objective, rel=1e-8)
    assert np.max(np.abs(native.x - python.x)) < 1e-5


def test_the_u_weight_trades_time_for_effort() -> None:
    base = OcpSettings(objective="min-time", intervals=100)
    fast = ocp.solve(base)
    calm = ocp.solve(base.with_(u_weight=1e-3))
    assert fast.success and calm.success
    effort = calm.h * np.sum(calm.u**2)
    assert calm.objective == pytest.approx(calm.T + 1e-3 * effort, rel=1e-10)
    assert calm.T > fast.T and effort < fast.h * np.sum(fast.u**2)


def test_the_passive_guess_is_feasible_and_ends_on_the_target() -> None:
    """The guess: u = 0 from x0 over N steps of T0 / N, T0 such that s_N is the target."""
    settings = OcpSettings(objective="min-time", track=tracks.load("rollers"), intervals=200)
    guess = initial_guess(settings)
    assert np.all(guess.u == 0) and guess.T > 0
    assert guess.x[-1, 0] == pytest.approx(settings.target, abs=1e-9)
    assert settings.target == pytest.approx(settings.track.extent)  # open: the track's end
    replay = simulate(settings.initial_state, guess.u, guess.T / 200, track=settings.track)
    np.testing.assert_allclose(replay.x, guess.x, rtol=0, atol=1e-12)


def test_a_slow_start_falls_back_to_the_distance_optimum() -> None:
    """On the rollers at 2.8 m/s the passive bike rocks in the first trough and never passes the
    first roller; pumping does, so the guess is the distance optimum cut at the target."""
    settings = OcpSettings(
        objective="min-time", track=tracks.load("rollers"), x0=(0, 2.8, 0.437, 0), target=4.0,
        intervals=150,
    )  # fmt: skip
    assert passive_time(settings, "native") is None
    result = ocp.solve(settings)
    assert result.success and result.x[-1, 0] == pytest.approx(4.0, abs=1e-9)
    runs = passive.runs_for(result)
    assert all(r.time_to_target is None for r in runs)
    times = [r.time_to_target for r in runs]
    assert passive.lap_time_reduction_percent(times, result.T) is None
    assert "no passive run reaches" in passive.reduction_note(times, 4 * result.T, "x")


def test_mean_power_is_the_positive_link_work_over_time(lap: OcpResult) -> None:
    runs = passive.runs_for(lap)
    evaluation = evaluate_solution(lap, runs)
    mean = derived.mean_positive_power(evaluation.optimum)
    work = evaluation.optimum.work_link[-1]
    assert mean * lap.T >= work > 0  # the rider also takes energy back (P_link < 0)
    for run in runs:  # u = 0 and l' = 0: the link does no work
        assert derived.mean_positive_power(evaluation.passive[run.label]) == 0.0


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"objective": "periodic"}, "periodic needs losses"),
        ({"objective": "sprint"}, "objective must be one of"),
        ({"objective": "min-time", "T": 4.0}, "T and h apply to the distance objective"),
        ({"intervals": 300}, "N applies to the free-time objectives"),
        ({"target": 3.0}, "target applies to the free-time objectives"),
        ({"objective": "min-time", "target": -1.0}, "is not ahead of the start"),
        ({"objective": "min-time", "laps": 2}, "laps applies to the objective laps"),
        ({"objective": "laps"}, "laps needs laps = K >= 1"),
        ({"objective": "laps", "laps": 0}, "laps needs laps = K >= 1"),
        ({"objective": "min-time", "u_weight": -1.0}, "u_weight must be >= 0"),
        ({"objective": "min-time", "intervals": 0}, "N must be a positive whole number"),
        ({"objective": "min-time", "intervals": 300_000}, "at most 200000"),
        ({"solver": "snopt"}, "solver must be one of"),
        ({"solver": "fatrop", "hessian": "limited-memory"}, "fatrop needs the exact Hessian"),
    ],
)
def test_objective_settings_are_validated(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        OcpSettings(**kwargs)


def test_laps_and_targets_beyond_an_open_track_are_refused() -> None:
    rollers = tracks.load("rollers")
    with pytest.raises(ValueError, match="laps needs a closed track"):
        OcpSettings(objective="laps", laps=2, track=rollers)
    with pytest.raises(ValueError, match="beyond the end of the open track"):
        OcpSettings(objective="min-time", target=30.0, track=rollers)


def test_default_n_and_solver_follow_the_objective() -> None:
    assert OcpSettings(objective="min-time").N == DEFAULT_N
    assert OcpSettings(objective="laps", laps=3).N == 3 * DEFAULT_N
    assert OcpSettings().N == 500 and OcpSettings().solver == "ipopt"
    s = OcpSettings(objective="min-time")
    assert s.solver == DEFAULT_SOLVER["min-time"] and s.tol == FAST_START["tol"]
    held = s.with_(min_normal_force=0.0)  # a floor on N: fatrop's default start, TOL
    assert s.fast_start and not held.fast_start and held.tol == TOL["min-time"]
    opts = [nlpsol_options(x, False, False, None)["fatrop"] for x in (s, held)]
    assert opts[0]["mu_init"] == FAST_START["mu_init"] and "mu_init" not in opts[1]
    assert OcpSettings(objective="min-time", tol=1e-9).tol == 1e-9  # a tolerance given stays
    ipopt = s.with_(solver="ipopt")  # IPOPT starts at its own 0.1: TOL (the jumps' solves too)
    assert not ipopt.fast_start and ipopt.tol == TOL["min-time"]
    assert "mu_init" not in nlpsol_options(ipopt, False, False, None)["ipopt"]
    back = s.with_(objective="distance")  # derived settings are derived again
    assert back.N == 500 and back.target is None and back.solver == "ipopt"
    assert back.tol == TOL["distance"]


def test_command_line_min_time_writes_the_lap(tmp_path, capsys) -> None:
    out = tmp_path / "lap"
    args = ["--quiet", "--no-figures", "--objective", "min-time", "--N", "100", "--out", str(out)]
    assert solve.main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["objective_kind"] == "min-time" and summary["settings"]["N"] == 100
    assert summary["lap_times"] == [pytest.approx(summary["T"])]
    assert summary["s_T"] == pytest.approx(LAP) and summary["laps"] == pytest.approx(1.0)
    assert summary["mean_power_W"] > 0 and summary["mean_speed"] > summary["speed_0"]
    for run in summary["passive"].values():
        assert run["reached"] and run["time_to_target"] > summary["T"]
    best = summary["passive_best_time"]
    assert summary["lap_time_reduction_percent"] == pytest.approx(
        100 * (best - summary["T"]) / best
    )
    assert summary["paper"]["lap_claim"]["percent"] == 18.43
    assert "lap-time reduction [%]" in capsys.readouterr().out


def test_command_line_laps_implies_the_objective(tmp_path) -> None:
    out = tmp_path / "laps"
    args = ["--quiet", "--no-figures", "--laps", "2", "--N", "300", "--out", str(out)]
    assert solve.main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["objective_kind"] == "laps" and len(summary["lap_times"]) == 2
    assert sum(summary["lap_times"]) == pytest.approx(summary["T"])
    for run in summary["passive"].values():
        assert len(run["lap_times"]) == 2 and sum(run["lap_times"]) > summary["T"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--objective", "periodic"], "periodic needs losses"),
        (["--objective", "min-time", "--x0", "0", "0", "0.4", "0"], "no initial guess reaches"),
        (["--objective", "min-time", "--T", "3"], "T and h apply to the distance objective"),
        (["--laps", "2", "--track", "rollers"], "laps needs a closed track"),
        (["--solver", "knitro"], "invalid choice"),
    ],
)
def test_command_line_refusals_are_one_line(tmp_path, args, message, capsys) -> None:
    assert solve.main(["--quiet", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and "Traceback" not in err


def test_a_warm_start_from_a_distance_run_is_cut_at_the_target(tmp_path) -> None:
    """--warm-start of a distance run continues it: interpolated up to where it reaches the
    target, T the time it gets there."""
    out = tmp_path / "distance"
    assert solve.main(["--quiet", "--no-figures", "--out", str(out)]) == 0
    from pumptrack import results

    settings = OcpSettings(objective="min-time", intervals=100)
    guess, notice = results.warm_start(out, settings)
    assert "interpolated" in notice and guess.T is not None
    assert guess.x[-1, 0] == pytest.approx(settings.target, abs=1e-3)
    assert 4.0 < guess.T < 5.0  # the distance optimum passes 2 pi before T = 5 s


def test_a_power_limit_holds_at_every_stage_of_the_fastest_lap() -> None:
    """--max-power with min-time: P_link <= 1500 W at the grid points and the RK4 stages (the
    limit is active: the free lap peaks at 12 kW), a slower lap, the same on both solvers."""
    base = OcpSettings(objective="min-time", intervals=100)
    free = ocp.solve(base)
    limited = {s: ocp.solve(base.with_(max_power=1500.0, solver=s)) for s in ("fatrop", "ipopt")}
    for result in limited.values():
        assert result.success and result.max_defect <= 1e-8 and result.max_path_violation == 0.0
        d = evaluate_solution(result, [])
        peak = max(d.optimum.contact.power_link.max(), d.optimum.stage_contact.power_link.max())
        assert 1500.0 - 1e-5 <= peak <= 1500.0
        assert result.T > free.T + 0.1
    assert limited["fatrop"].T == pytest.approx(limited["ipopt"].T, rel=1e-8)


@pytest.mark.slow  # two solves with a path limit
def test_fatrop_keeps_the_path_limits_of_the_paper_problem() -> None:
    """fatrop with a path limit (its rows stage by stage) reaches IPOPT's optimum."""
    runs = {s: ocp.solve(OcpSettings(max_power=1500.0, solver=s)) for s in ("ipopt", "fatrop")}
    assert all(r.success for r in runs.values())
    assert runs["fatrop"].objective == pytest.approx(runs["ipopt"].objective, rel=1e-8)
    assert runs["fatrop"].max_path_violation == 0.0  # against the bounds as given
    # the grip limit makes fatrop's steps blow up: the default is IPOPT there
    assert OcpSettings(objective="min-time", grip=0.5).solver == "ipopt"


@pytest.mark.slow  # two min-time solves at N = 500
def test_a_default_fatrop_that_stops_hands_over_to_ipopt(monkeypatch) -> None:
    """fatrop is the default of min-time where it is faster; where it stops, IPOPT solves the
    same problem from the same guess, and the result says so. A chosen fatrop is kept."""
    original = nlpsol_options

    def stopping(settings, expand, warm_start, extra):
        opts = original(settings, expand, warm_start, extra)
        if settings.solver == "fatrop":
            opts["fatrop"]["max_iter"] = 2
        return opts

    monkeypatch.setattr(nlp, "nlpsol_options", stopping)
    result = ocp.solve(OcpSettings(objective="min-time"))
    assert result.success and result.settings.solver == "ipopt"
    assert result.fallback_from is not None and result.fallback_from.startswith("fatrop: ")
    assert result.T == pytest.approx(4.195440608, rel=1e-8)
    chosen = ocp.solve(OcpSettings(objective="min-time", solver="fatrop"))
    assert not chosen.success and chosen.fallback_from is None

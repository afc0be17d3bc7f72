"""The human rider on real ground: presets, the model's defaults, the rider's limits in the NLP
and the verdict of every result (pumptrack.riders, model_defaults, path_constraints, rideable)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from pumptrack import (
    compare,
    derived,
    model_defaults,
    ocp,
    passive,
    report_text,
    riders,
    shooting,
    solve,
    tracks,
)
from pumptrack.fatigue import balance as w_prime_balance
from pumptrack.fatigue import rate as w_prime_rate
from pumptrack.integrator import STAGE_OFFSETS
from pumptrack.nlp import OcpResult
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.rideable import judge
from pumptrack.tracks.__main__ import show
from tests import figure_checks


@pytest.mark.parametrize("name", riders.preset_names())
def test_every_preset_loads_with_a_source_for_every_value(name: str) -> None:
    r = riders.rider(name)
    assert r.critical_power < r.peak_power and r.pull_force < r.push_force
    assert 0 < r.l_bounds[0] < r.l_bounds[1] < r.height / 2
    assert r.u_bounds[0] < 0 < r.u_bounds[1]
    for key in ("mass", "l_bounds", "u_bounds", "push_force", "push_speed", "pull_force",
                "peak_power", "critical_power", "w_prime"):  # fmt: skip
        assert r.sources[key], key
    assert riders.Rider.from_dict(json.loads(json.dumps(r.as_dict()))) == r


def test_the_paper_preset_is_the_paper_rider_and_the_others_scale() -> None:
    paper, trained, elite = (riders.rider(n) for n in ("paper", "trained", "elite"))
    assert paper.l_bounds == OcpSettings().l_bounds and paper.u_bounds == OcpSettings().u_bounds
    assert paper.mass == 80.0
    # reach with height from the paper's 1.80 m; l'' with force per kg against the trained
    assert trained.l_bounds[1] == pytest.approx(paper.l_bounds[1] * 1.78 / 1.80, rel=1e-12)
    assert elite.u_bounds[1] == pytest.approx(paper.u_bounds[1] * 40 / 34, rel=1e-12)
    assert elite.peak_power == pytest.approx(20.0 * 75.0)


def test_a_heavier_rider_is_stronger_and_reaches_further() -> None:
    trained = riders.rider("trained")
    heavy = riders.for_mass(trained, 100.0)
    k = 100.0 / trained.mass
    assert heavy.peak_power == pytest.approx(trained.peak_power * k)
    assert heavy.w_prime == pytest.approx(trained.w_prime * k)
    assert heavy.l_bounds[1] == pytest.approx(trained.l_bounds[1] * k ** (1 / 3))
    assert heavy.push_speed == trained.push_speed and heavy.u_bounds == trained.u_bounds
    # a measured reach stays the measured rider's
    paper = riders.rider("paper")
    assert riders.for_mass(paper, 60.0).l_bounds == paper.l_bounds


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("mass = -70", "mass = -70 kg is outside"),
        ("mass = 7000", "mass = 7000 kg is outside"),
        ("CP_per_kg = 'high'", "CP_per_kg must be a finite number"),
        ("l_bounds = [0.6, 0.3]", "l_bounds must be two increasing"),
        ("P_peak_per_kg = 3.0\nCP_per_kg = 3.5", "critical power must lie below the peak"),
        ("strength = 3", "unknown key 'strength'"),
        ("base = 'pro'", "unknown base 'pro'"),
        ("mass = ", "not TOML"),
    ],
)
def test_a_bad_rider_file_is_one_line_naming_the_value(tmp_path, capsys, text, message) -> None:
    path = tmp_path / "me.toml"
    path.write_text(text + "\n")
    with pytest.raises(riders.RiderError, match=message.replace("[", r"\[")):
        riders.rider(file=path)
    status = solve.main(["--quiet", "--no-figures", "--track", "rollers", "--rider-file",
                         str(path), "--out", str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert message.split(" ")[0] in err


def test_a_rider_file_overrides_its_base_and_says_so(tmp_path) -> None:
    path = tmp_path / "anna.toml"
    path.write_text("base = 'elite'\nmass = 62.0\nheight = 1.66\nCP_per_kg = 4.0\n")
    anna = riders.rider(file=path)
    elite = riders.rider("elite")
    assert anna.mass == 62.0 and anna.critical_power == pytest.approx(4.0 * 62.0)
    assert anna.peak_power == pytest.approx(elite.peak_power / 75.0 * 62.0)
    assert anna.l_bounds[1] == pytest.approx(riders.rider("paper").l_bounds[1] * 1.66 / 1.80)
    assert anna.sources["critical_power"] == str(path)
    assert anna.sources["peak_power"] == "preset elite"


def test_the_model_is_realistic_except_on_the_paper_track() -> None:
    rollers, paper = tracks.load("rollers"), tracks.load("paper")
    real = model_defaults.resolve({}, rollers)
    trained = riders.rider("trained")
    assert real.name == "realistic" and real.surface == "asphalt" and real.rider == trained
    assert real.values["no_lift_off"] == 0.0 and real.values["grip"] == 0.8
    assert real.values["losses"] == "asphalt" and real.values["m_r"] == trained.mass
    assert real.values["max_power"] == trained.peak_power
    assert real.sources["grip"].startswith("surface asphalt")
    # a value given is the user's, and says so
    given = model_defaults.resolve({"max_power": 900.0, "c_rr": 0.01}, rollers)
    assert "max_power" not in given.values and given.sources["max_power"] == "given"
    assert "losses" not in given.values  # the surface's losses stand aside for the given ones
    assert model_defaults.resolve({}, paper).name == "ideal"
    assert model_defaults.resolve({"rider": "elite"}, paper).name == "realistic"
    assert model_defaults.resolve({"ideal": True}, rollers).values == {}
    with pytest.raises(ValueError, match="--ideal has no rider and no surface: drop --surface"):
        model_defaults.resolve({"ideal": True, "surface": "dirt"}, rollers)


def test_a_heavier_rider_option_rescales_the_preset() -> None:
    model = model_defaults.resolve({"m_r": 90.0}, tracks.load("rollers"))
    assert model.rider is not None and model.rider.mass == 90.0
    assert model.values["max_power"] == pytest.approx(15.0 * 90.0)
    assert "m_r" not in model.values  # given


# --- the W' balance --------------------------------------------------------------------------

CP, W_PRIME = 262.5, 15_000.0


def _stage_powers(power, h: float, n: int) -> np.ndarray:
    t = h * np.arange(n)
    return power(t[:, None] + h * np.asarray(STAGE_OFFSETS)[None, :])


def test_w_prime_spent_above_cp_is_the_work_above_cp() -> None:
    """Above CP the balance falls by the work done above CP (closed form)."""
    a, b, w = 300.0, 200.0, 2 * math.pi / 1.5
    h, n = 0.01, 300
    power = lambda t: CP + a + b * np.sin(w * t)  # noqa: E731 - never below CP
    balance = w_prime_balance(_stage_powers(power, h, n), h, CP, W_PRIME)
    t = h * np.arange(n + 1)
    exact = W_PRIME - a * t - b * (1 - np.cos(w * t)) / w
    np.testing.assert_allclose(balance, exact, rtol=0, atol=1e-6)


def test_w_prime_recovers_exponentially_below_cp() -> None:
    """Below CP at constant power the deficit decays as exp(-(CP - P) t / W') (closed form)."""
    h, n, p = 0.05, 400, 100.0
    spent = np.full((n, 4), p)
    start = 5_000.0
    balance = w_prime_balance(spent, h, CP, W_PRIME)  # from full: stays full
    np.testing.assert_allclose(balance, W_PRIME)
    # from a deficit: the recurrence's W_0 is W'; shift by spending first, then recover
    burst = int(round(start / (1000.0 - CP) / h))
    powers = np.vstack([np.full((burst, 4), 1000.0), spent])
    balance = w_prime_balance(powers, h, CP, W_PRIME)
    deficit = W_PRIME - balance[burst:]
    t = h * np.arange(n + 1)
    np.testing.assert_allclose(deficit, deficit[0] * np.exp(-(CP - p) * t / W_PRIME), rtol=1e-9)


@pytest.mark.parametrize("n", [200, 400])
def test_w_prime_balance_against_an_independent_integration(n: int) -> None:
    """Across CP and back (Skiba's switch) against SciPy's adaptive integration of the ODE."""
    T = 6.0
    h = T / n
    power = lambda t: 400.0 + 600.0 * np.sin(2 * np.pi * t / 3.0)  # noqa: E731
    balance = w_prime_balance(_stage_powers(power, h, n), h, CP, W_PRIME)
    ref = solve_ivp(
        lambda t, y: [float(w_prime_rate(power(t), y[0], CP, W_PRIME))],
        (0.0, T), [W_PRIME], t_eval=h * np.arange(n + 1), rtol=1e-12, atol=1e-9, max_step=h / 4,
    ).y[0]  # fmt: skip
    assert np.max(np.abs(balance - ref)) < 0.05  # J, of a 1.6 kJ swing: the kink at CP
    assert balance.min() < W_PRIME - 1_000.0  # the ride spends W' and recovers part of it


# --- the rider's limits in the NLP -----------------------------------------------------------


@pytest.fixture(scope="module")
def free() -> OcpResult:
    """The paper's optimum without limits."""
    return ocp.solve(OcpSettings())


@pytest.fixture(scope="module")
def free_rollers() -> OcpResult:
    """The rollers' distance optimum without limits: the ground and the arms pull."""
    return ocp.solve(OcpSettings(track=tracks.load("rollers")))


def _stages(result: OcpResult) -> derived.Derived:
    s = result.settings
    return derived.evaluate(result.t, result.x, result.u, s.h, s.params, s.track)


def _path_multipliers(result: OcpResult) -> np.ndarray:
    """The multipliers of the one limit's rows, (N, 4): interval by interval, stage by stage."""
    nlp = ocp.build_nlp(result.settings)
    assert result.lam_g is not None
    return result.lam_g[nlp.row_kinds == shooting.PATH].reshape(result.settings.N, 4)


@pytest.mark.parametrize("limit", ["push", "pull"])
def test_the_rider_force_limits_hold_at_every_stage_and_bind(
    free, free_rollers, limit: str
) -> None:
    free = free if limit == "push" else free_rollers  # the paper's rider never pulls
    fs = _stages(free).stage_contact
    if limit == "push":
        v0 = 3.2
        need = fs.force_link + fs.force_link.max() / v0 * fs.rate_link  # F0 the free ride needs
        F0 = 0.8 * float(need.max())
        settings = OcpSettings(push_force=F0, push_speed=v0)
    else:
        pull = 0.6 * float(-fs.force_link.min())
        settings = OcpSettings(track=free.settings.track, pull_force=pull)
    result = ocp.solve(settings)
    assert result.success and result.max_path_violation < 1e-8
    s = _stages(result).stage_contact
    if limit == "push":
        slack = F0 - (s.force_link + F0 / v0 * s.rate_link)  # >= 0 everywhere
        free_slack = F0 - (fs.force_link + F0 / v0 * fs.rate_link)
        scale = F0
    else:
        slack, free_slack, scale = s.force_link + pull, fs.force_link + pull, pull
    assert free_slack.min() < -0.1 * scale  # the free optimum breaks the limit
    assert slack.min() >= -1e-8 * scale  # the limited one holds it at every stage
    lam = np.abs(_path_multipliers(result))
    binding, loose = slack <= 1e-6 * scale, slack > 1e-2 * scale
    assert binding.any() and lam[binding].max() > 1e-3  # active where it binds
    assert lam[loose].max() < 1e-6 * lam.max()  # complementarity: no force where it is loose
    assert result.x[-1, 0] < free.x[-1, 0]  # and it costs distance


def test_an_ideal_ride_is_judged_as_a_rider_would_ride_it(free) -> None:
    verdict = judge(_stages(free), free.settings, free.x, free.u)
    assert verdict["verdict"] == "no" and verdict["judged_against"]["rider"] == "paper"
    assert not verdict["power"]["ok"] and verdict["power"]["peak_W"] > 5_000.0
    assert any("peak link power" in r for r in verdict["reasons"])
    assert verdict["reach"]["ok"]  # the paper's bounds are the paper rider's


@pytest.mark.slow  # 460 IPOPT iterations, about 20 s: the grip cone at N = 0 (issue 23)
def test_a_realistic_command_line_run_is_rideable_and_says_where_values_came_from(
    tmp_path: Path, capsys
) -> None:
    out = tmp_path / "real"
    argv = ["--track", "rollers", "--objective", "distance", "--T", "1.5",
            "--no-figures", "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    said = capsys.readouterr().out.strip().splitlines()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["model"]["name"] == "realistic" and summary["model"]["rider"] == "trained"
    assert summary["model"]["sources"]["max_power"].startswith("rider trained")
    assert summary["settings"]["max_power"] == pytest.approx(1125.0)
    assert summary["settings"]["min_normal_force"] == 0.0
    rideable = summary["rideable"]
    assert rideable["verdict"] == "yes", rideable["reasons"]
    assert rideable["power"]["peak_W"] <= 1125.0 * (1 + 1e-6)
    assert rideable["ground"]["min_N"] >= -1.0
    assert said[-2:] == ["rideable: yes", said[-1]] and said[-1].startswith("pumptrack: done")
    for run in summary["passive"].values():
        assert run["rideable"]["verdict"] in ("yes", "no")


def test_the_report_says_where_the_riders_limits_bind() -> None:
    paper = riders.rider("paper")
    result = ocp.solve(OcpSettings(rider=paper, max_power=paper.peak_power))
    assert result.success
    verdict = judge(_stages(result), result.settings, result.x, result.u)
    binds = verdict["power"]["binds"]
    assert verdict["power"]["ok"] and 0 < binds["share"] < 1
    assert 0 <= binds["t_first"] < binds["t_last"] <= result.T
    said = report_text.verdict_sentence({"rideable": verdict})
    assert said.startswith("Judged against the paper rider on asphalt")
    assert "the peak power at" in said


def test_tracks_show_says_which_model_a_solve_gets() -> None:
    rollers = show("rollers")
    assert "model: realistic" in rollers and "surface: asphalt (the default" in rollers
    assert "rider: trained" in rollers and "peak 1125 W" in rollers
    assert "l_bounds" not in rollers  # the reach is the rider's, not the track's
    assert "model: ideal (the track file's" in show("paper")


@pytest.mark.parametrize(
    ("line", "message"),
    [('surface = "ice"', "defaults.surface"), ('model = "sporty"', "defaults.model"),
     ("surface = 3", "defaults.surface")],  # fmt: skip
)
def test_a_track_files_model_and_surface_are_checked(tmp_path, capsys, line, message) -> None:
    text = (Path(__file__).parents[1] / "examples" / "a_track_of_your_own.toml").read_text()
    path = tmp_path / "mine.toml"
    path.write_text(text.replace("[defaults]", f"[defaults]\n{line}", 1))
    status = solve.main(["--quiet", "--no-figures", "--track", str(path), "--out",
                         str(tmp_path / "out")])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and message in err


# --- the W' balance as a state of the NLP ------------------------------------------------------


def test_the_w_prime_balance_is_a_state_that_binds(free) -> None:
    """A W' small enough to bind: the NLP's balance reaches 0 and the ride's exact balance
    (the judge's RK4, no smoothing) stays >= 0 beside it; a large W' changes nothing."""
    paper = riders.rider("paper")
    base = {"rider": paper, "max_power": paper.peak_power}
    capped = ocp.solve(OcpSettings(**base))  # the power limit alone
    roomy = ocp.solve(OcpSettings(**base, critical_power=300.0, w_prime=3000.0))
    tight = ocp.solve(OcpSettings(**base, critical_power=300.0, w_prime=250.0))
    for result, w_prime in ((roomy, 3000.0), (tight, 250.0)):
        assert result.success and result.max_defect < 1e-8 and result.balance is not None
        assert result.settings.solver == "ipopt"
        s = _stages(result).stage_contact
        exact = w_prime_balance(s.power_link, result.settings.h, 300.0, w_prime)
        assert result.balance[0] == w_prime
        # the smoothed switch (1 W wide) spends no less and recovers no more than the exact one
        assert np.all(result.balance <= exact + 1e-6) and np.max(exact - result.balance) < 1.0
    assert roomy.balance.min() > 2000.0  # never near empty: the same ride as without W'
    assert roomy.x[-1, 0] == pytest.approx(capped.x[-1, 0], rel=1e-7)
    assert tight.balance.min() == pytest.approx(0.0, abs=1e-6 * 250.0)  # it binds
    assert tight.x[-1, 0] < capped.x[-1, 0] - 0.01  # and costs distance
    verdict = judge(_stages(tight), tight.settings, tight.x, tight.u)
    assert verdict["w_prime"]["ok"]  # held by the NLP, so the exact balance holds too
    nlp = ocp.build_nlp(tight.settings)
    assert tight.lam_g is not None
    rows = nlp.row_kinds == shooting.DEFECT
    lam = tight.lam_g[rows][-tight.settings.N :]  # the balance's gap rows come last
    assert np.abs(lam).max() > 1e-6


def test_fatrop_holds_the_w_prime_balance_in_its_stage_order() -> None:
    """fatrop's stages carry the balance after the parameters (pumptrack.shooting): on the
    paper's problem with a W' that binds it reaches IPOPT's optimum; IPOPT stays the default."""
    paper = riders.rider("paper")
    base = {"rider": paper, "max_power": paper.peak_power, "critical_power": 300.0,
            "w_prime": 250.0}  # fmt: skip
    assert OcpSettings(**base).solver == "ipopt"
    by_ipopt = ocp.solve(OcpSettings(**base))
    by_fatrop = ocp.solve(OcpSettings(**base, solver="fatrop"))
    assert by_fatrop.success and by_fatrop.settings.solver == "fatrop"
    assert by_fatrop.fallback_from is None and by_fatrop.balance is not None
    assert by_fatrop.objective == pytest.approx(by_ipopt.objective, rel=1e-8)
    assert by_fatrop.x[-1, 0] == pytest.approx(by_ipopt.x[-1, 0], rel=1e-8)
    assert by_fatrop.balance.min() == pytest.approx(0.0, abs=1e-6 * 250.0)  # it binds there too
    assert by_fatrop.balance[0] == 250.0


def test_the_w_prime_balance_is_refused_where_it_is_not_posed() -> None:
    with pytest.raises(ValueError, match="needs both critical_power"):
        OcpSettings(w_prime=3000.0)
    oval = tracks.load("oval")
    with pytest.raises(ValueError, match="periodic lap's W' balance is not in fatrop's"):
        OcpSettings(track=oval, objective="periodic", power=300.0, params=Params(c_rr=0.01),
                    critical_power=300.0, w_prime=3000.0, solver="fatrop")  # fmt: skip


def test_compare_draws_two_runs_and_refuses_what_it_cannot(tmp_path, capsys) -> None:
    free, capped = tmp_path / "free", tmp_path / "capped"
    base = ["--quiet", "--no-figures", "--T", "2"]
    assert solve.main([*base, "--out", str(free)]) == 0
    assert solve.main([*base, "--max-power", "1500", "--out", str(capped)]) == 0
    out = tmp_path / "cmp" / "pumping.png"
    assert compare.main([str(free), str(capped), "--out", str(out)]) == 0
    assert out.stat().st_size > 20_000
    fig = figure_checks.render(compare.figure([free, capped]))
    assert figure_checks.misplaced_texts(fig) == ([], [])
    assert not figure_checks.axes_without_units(fig) and not figure_checks.legends_over_data(fig)
    assert fig.axes[-1].get_xlabel() == "phi [rad] (the track's coordinate)"
    other = tmp_path / "rollers"
    assert solve.main(["--quiet", "--no-figures", "--track", "rollers", "--ideal", "--out",
                       str(other)]) == 0  # fmt: skip
    capsys.readouterr()
    for argv, what in (([str(free), str(other)], "different tracks"),
                       ([str(tmp_path / "none")], "not a solve's results"),
                       ([str(free)], "must end in .png")):  # fmt: skip
        target = str(out) if "png" not in what else str(tmp_path / "x.pdf")
        assert compare.main([*argv, "--out", target]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and what in err


# --- the passive coast of the realistic model ---------------------------------------------------


def test_the_realistic_coast_flies_where_the_ground_would_pull(free) -> None:
    rollers = tracks.load("rollers")
    fast = ocp.solve(OcpSettings(track=rollers, T=1.5, min_normal_force=0.0))
    runs = passive.runs_for(fast)
    coasts = passive.flying_coasts(fast, runs)
    assert isinstance(coasts, list) and [c.label for c in coasts] == [r.label for r in runs]
    for run, coast in zip(runs, coasts, strict=True):
        pulls = _ground_pulls(run)
        assert pulls  # held on the ground, the coast needs the ground to pull ...
        assert coast.flights >= 1 and coast.landing_loss_J > 0  # ... so it flies, and lands
        # ... and the comparison reads the ride that can happen
        assert passive.compared(run, coast) == (coast.time_to_target, passive.FLYING_RIDE)
    # where the ground never pulls, both roll-outs are the same ride (to the interpolation of
    # the arrival between grid points of h = 0.01 s)
    slow = ocp.solve(OcpSettings(track=rollers, T=1.0, min_normal_force=0.0,
                                 x0=(0.0, 2.0, 0.43, 0.0)))  # fmt: skip
    runs = passive.runs_for(slow)
    coasts = passive.flying_coasts(slow, runs)
    assert isinstance(coasts, list)
    for run, coast in zip(runs, coasts, strict=True):
        assert not _ground_pulls(run) and coast.flights == 0
        assert run.time_to_target is not None and coast.time_to_target is not None
        assert coast.time_to_target == pytest.approx(run.time_to_target, abs=0.1 * 0.01)
        assert passive.compared(run, coast) == (run.time_to_target, passive.GROUND_RIDE)
    assert passive.flying_coasts(free, passive.runs_for(free)) == (
        "the model's ground may pull: the coast stays on the ground"
    )


def _ground_pulls(run: passive.PassiveRun) -> bool:
    """Does the ground-held coast need N < 0 before the target (grid points)?"""
    tr = run.trajectory
    s = OcpSettings(track=tracks.load("rollers"))
    d = derived.evaluate(tr.t, tr.x, tr.u, float(tr.t[1] - tr.t[0]), s.params, s.track)
    until = tr.t <= (run.time_to_target or tr.t[-1])
    return bool((d.contact.normal[until] < 0).any())


def test_ideal_reproduces_the_paper_model_on_the_rollers(tmp_path) -> None:
    """--ideal: the rollers' minimum time as before the realistic default (2.2992337395523035 s,
    51 iterations on this machine's IPOPT), with the ground pulling."""
    out = tmp_path / "ideal"
    argv = ["--track", "rollers", "--objective", "min-time", "--ideal", "--quiet", "--no-figures",
            "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["T"] == pytest.approx(2.2992337395523035, abs=1e-9)
    assert summary["model"] == {"name": "ideal", "surface": None, "rider": None, "sources": {}}
    assert summary["settings"]["min_normal_force"] is None and summary["settings"]["grip"] is None
    assert summary["settings"]["params"]["c_rr"] == 0.0 and summary["settings"]["rider"] is None
    assert summary["rideable"]["ground"]["min_N"] < -8000.0  # the ideal ground pulls 8.7 kN

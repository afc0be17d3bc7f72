"""The event-driven roll-out and its command line: events located and converging, references,
the ground-only model recovered, the files written, bad input refused."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import matplotlib as mpl
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from pumptrack import dynamics, input_schedule, ride_figures, tracks
from pumptrack import simulate as simulate_cli
from pumptrack.event_rollout import (
    LANDING,
    LIFT_OFF,
    HybridSettings,
    StartError,
    simulate,
    start_state,
)
from pumptrack.figure_kit import STYLE
from pumptrack.hybrid_model import HybridModel
from pumptrack.input_schedule import InputSchedule
from pumptrack.rollout import simulate as simulate_ground
from pumptrack.scenarios import roller_benchmark as bench
from pumptrack.sources import REPO
from tests import figure_checks

P = bench.PARAMS


@pytest.fixture(scope="module")
def rollers() -> HybridModel:
    return HybridModel(tracks.load("rollers"), P, "native")


def _event_times(model: HybridModel, h: float) -> tuple[float, float]:
    run = simulate(model, bench.X0, settings=HybridSettings(h=h, target=bench.TARGET))
    kinds = [e.kind for e in run.events]
    assert kinds == [LIFT_OFF, LANDING]
    return run.events[0].t, run.events[1].t


def test_event_times_converge_with_the_step(rollers: HybridModel) -> None:
    """RK4's h^4 until the root finder's 1e-12 s: at h = 1e-3 the events are fixed to 1e-9 s."""
    times = np.array([_event_times(rollers, h) for h in (8e-3, 4e-3, 2e-3, 1e-3, 5e-4)])
    diffs = np.abs(np.diff(times, axis=0))
    assert np.all(diffs[-1] < 1e-9)
    assert np.all(diffs[1] <= diffs[0] / 8 + 1e-11)  # fourth order, not first
    assert np.all(diffs[0] > 1e-9)  # the coarse steps do move the events: not a fixed answer


def test_events_agree_with_independent_references(rollers: HybridModel) -> None:
    """Lift-off against SciPy's DOP853 on the ground model with N = 0 as its event; landing
    against the closed-form parabola of the free flight (vertical rider, u = 0, l' = 0)."""
    lift, land = _event_times(rollers, 1e-3)
    track = rollers.track

    def rhs(_t, x):
        return dynamics.rhs(x, 0.0, P, track=track)

    def normal(_t, x):
        return dynamics.contact(x, 0.0, P, track=track).normal.item()

    normal.terminal, normal.direction = True, -1.0
    sol = solve_ivp(rhs, (0, 1), np.array(bench.X0), method="DOP853", rtol=1e-13, atol=1e-13,
                    events=normal)  # fmt: skip
    t_lift, x_lift = sol.t_events[0][0], sol.y_events[0][0]
    assert abs(lift - t_lift) < 1e-9
    x0, vx = x_lift[0], x_lift[1]
    z0, vz = bench.profile(x0), 0.4 * np.sin(2 * x0) * vx

    def gap(t):
        return z0 + vz * t - P.g_grav * t**2 / 2 - bench.profile(x0 + vx * t)

    t_land = t_lift + brentq(gap, 0.05, 1.0, xtol=1e-15)
    assert abs(land - t_land) < 1e-9


def test_ground_only_model_is_recovered_where_n_stays_positive(rollers: HybridModel) -> None:
    """Slow over the rollers with pumping: N > 0 throughout, so the hybrid roll-out with jumps
    is the ground model's fixed-step RK4 (pumptrack.simulate), step for step."""
    h, n = 0.01, 200
    u = 2.0 * np.sin(3.0 * h * np.arange(n))
    schedule = InputSchedule(h * np.arange(n), u, "test")
    x0 = (0.0, 3.0, 0.4368, 0.0)
    run = simulate(rollers, x0, schedule, HybridSettings(h=h, t_end=h * n))
    assert run.events == [] and [p.mode for p in run.phases] == ["ground"]
    normal = dynamics.contact(run.x[:, [0, 1, 4, 5]], run.u, P, track=rollers.track).normal
    assert np.min(normal) > 100.0
    reference = simulate_ground(x0, u, h=h, params=P, track=rollers.track)
    np.testing.assert_allclose(run.t, reference.t, atol=1e-12)
    np.testing.assert_allclose(run.x[:, [0, 1, 4, 5]], reference.x, rtol=1e-12, atol=1e-12)


def test_without_jumps_the_bike_is_held_and_the_pull_is_located(rollers: HybridModel) -> None:
    run = simulate(rollers, bench.X0, settings=HybridSettings(jumps=False, target=bench.TARGET))
    assert run.events == [] and len(run.pulls) >= 1
    lift, _ = _event_times(rollers, 1e-3)
    assert run.pulls[0][0] == pytest.approx(lift, abs=1e-9)  # same state until N = 0


def test_a_rebound_cascade_settles() -> None:
    """e = 0.5 bounces, ever shorter, then rides on (no Zeno loop); energy falls at each."""
    model = HybridModel(tracks.load("rollers"), P, "native")
    run = simulate(model, bench.X0, settings=HybridSettings(e=0.5, t_end=3.0))
    landings = [e for e in run.events if e.kind == LANDING]
    assert len(landings) > 5 and landings[0].rebound and not landings[-1].rebound
    assert all(e.energy_change <= 0 for e in landings)
    assert run.end == "t_end" and run.t[-1] == 3.0


def test_bad_settings_and_starts_are_refused() -> None:
    for bad in ({"e": 1.5}, {"e": -0.1}, {"h": 0.0}, {"t_end": -1.0}, {"e": float("nan")}):
        with pytest.raises(ValueError):
            HybridSettings(**bad)
    with pytest.raises(StartError, match="below the surface"):
        start_state([0.0, 6.0, -0.01, 0.0, 0.4, 0.0])
    with pytest.raises(StartError, match="4 numbers"):
        start_state([0.0, 6.0, 0.4])


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--track", "rollers", "--jumps", "--e", "1.5"], "restitution e must lie in [0, 1]"),
        (["--track", "rollers", "--jumps", "--e", "-0.2"], "restitution e must lie in [0, 1]"),
        (["--track", "rollers", "--jumps", "--x0", "0", "6", "-0.1", "0", "0.4", "0"],
         "below the surface"),
        (["--track", "rollers", "--x0", "0", "6", "0.1", "0", "0.4", "0"], "needs --jumps"),
        (["--track", "oval", "--jumps"], "leaves the x-z plane"),
        (["--track", "rollers", "--target", "-1"], "not ahead of the start"),
        (["--track", "rollers", "--h", "0"], "step h must be positive"),
        (["--track", "rollers", "--x0", "1", "2", "3"], "4 numbers"),
        (["--track", "rollers", "--t-end", "1", "--target", "2"], "not allowed with"),
        (["--track", "nowhere"], "unknown track"),
        (["--track", "rollers", "--param", "A"], "NAME=VALUE"),
    ],
)  # fmt: skip
def test_the_command_line_refuses_bad_input_in_one_line(args, message, tmp_path, capsys) -> None:
    out = tmp_path / "out"
    assert simulate_cli.main([*args, "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and message in err
    assert not (out / "summary.json").exists()


def test_a_malformed_input_file_is_refused(tmp_path, capsys) -> None:
    cases = (("t,v\n0,1\n", "columns t and u"), ("t,u\n0,1\n-1,2\n", "goes back in time"),
             ("t,u\n0.5,1\n", "must be <= 0"), ("t,u\n0,x\n", "not a number"))  # fmt: skip
    for text, message in cases:
        path = tmp_path / "u.csv"
        path.write_text(text)
        code = simulate_cli.main(
            ["--track", "rollers", "--u", str(path), "--out", str(tmp_path / "o")]
        )
        err = capsys.readouterr().err.strip()
        assert code == 2 and err.startswith("error: --u") and message in err


def test_an_events_two_rows_replay_with_the_later_value(tmp_path) -> None:
    """A trajectory.csv gives two rows at an event's time: the later one holds from then on."""
    path = tmp_path / "u.csv"
    path.write_text("t,u\n0,1\n0.5,2\n0.5,3\n1,4\n")
    schedule = input_schedule.read(path)
    assert [schedule.at(t) for t in (0.0, 0.49, 0.5, 0.9, 1.0)] == [1, 1, 3, 3, 4]


def test_the_command_writes_phases_events_and_the_time_to_target(tmp_path) -> None:
    out = tmp_path / "bench"
    proc = subprocess.run(
        [sys.executable, "-m", "pumptrack.simulate", "--scenario", "roller-benchmark", "--jumps",
         "--out", str(out), "--no-figures"],
        cwd=REPO, capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "lift-off" in proc.stdout and "time to x" in proc.stdout
    summary = json.loads((out / "summary.json").read_text())
    assert [p["mode"] for p in summary["phases"]] == ["ground", "flight", "ground"]
    keys = {"mode", "t0", "t1", "s0", "s1", "s0_m", "s1_m"}
    assert all(set(p) == keys for p in summary["phases"])
    kinds = [e["kind"] for e in summary["events"]]
    assert kinds == ["lift-off", "landing"]
    assert {"kind", "t", "s", "energy_change_J"} <= set(summary["events"][1])
    assert summary["events"][1]["energy_change_J"] < 0 == summary["events"][0]["energy_change_J"]
    assert summary["phases"][1]["t0"] == summary["events"][0]["t"]
    assert 1.0 < summary["time_to_target"] < 2.0 and summary["end"] == "target"
    masses = {k: summary["params"][k] for k in ("m_b", "m_r", "g_grav")}
    assert (
        masses
        == {"m_b": 15.0, "m_r": 75.0, "g_grav": 9.81}
        == {k: summary["scenario"]["params"][k] for k in masses}
    )
    assert summary["params"]["c_rr"] == summary["params"]["CdA"] == 0.0  # the follow-up's
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert rows[0].keys() >= {"t", "phase", "x", "gap", "N", "E"}
    flying = [r for r in rows if r["phase"] == "flight"]
    assert flying and all(r["N"] == "" for r in flying)
    assert float(flying[0]["t"]) == summary["events"][0]["t"]
    assert float(rows[-1]["x"]) == pytest.approx(bench.TARGET, abs=1e-12)


def test_an_input_file_is_replayed(rollers: HybridModel, tmp_path) -> None:
    """u from a file is held from each row on; the roll-out with it is the in-process one; the
    energy account (K + U, the rider's work, the landings' losses) closes."""
    path = tmp_path / "u.csv"
    path.write_text("t,u\n0,5\n0.05,-3\n0.1,0\n")
    out = tmp_path / "o"
    assert simulate_cli.main(["--scenario", "roller-benchmark", "--jumps", "--t-end", "0.3", "--u",
                     str(path), "--out", str(out), "--quiet", "--no-figures"]) == 0  # fmt: skip
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    t, u = np.array([float(r["t"]) for r in rows]), np.array([float(r["u"]) for r in rows])
    assert np.all(u[t < 0.05 - 1e-12] == 5) and np.all(u[(t >= 0.05) & (t < 0.1)] == -3)
    energy = json.loads((out / "summary.json").read_text())["energy"]
    assert abs(energy["rider_work_J"]) > 10.0  # the pumping does work, and the account closes:
    assert abs(energy["balance_residual_J"]) < 1e-4 * abs(energy["rider_work_J"])
    schedule = InputSchedule(np.array([0, 0.05, 0.1]), np.array([5.0, -3.0, 0.0]))
    run = simulate(rollers, bench.X0, schedule, HybridSettings(t_end=0.3))
    assert float(rows[-1]["x"]) == pytest.approx(run.x[-1, 0], abs=1e-12)


def test_jumps_need_a_line_that_runs_forward(tmp_path, capsys) -> None:
    path = tmp_path / "back.toml"
    text = ('name = "back"\ndescription = "rollers towards -x"\nclosed = false\nlength = "3"\n'
            'centreline = ["-s", "0", "0.1*sin(s)"]\nrider = "vertical"\n')  # fmt: skip
    path.write_text(text)
    assert simulate_cli.main(["--track", str(path), "--jumps", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "does not run forward in x" in err and err.count("\n") == 1


def test_the_ride_figure_marks_the_flight(tmp_path) -> None:
    """simulate's ride figure (pumptrack.ride_figures) is drawn in-process for a run with a
    flight: PNG and SVG, and the SVG names the lift-off and the landing."""
    out = tmp_path / "ride"
    code = simulate_cli.main(
        ["--scenario", "roller-benchmark", "--jumps", "--quiet", "--out", str(out)]
    )
    assert code == 0
    pngs = sorted(p.name for p in out.glob("*.png"))
    svgs = sorted(out.glob("*.svg"))
    assert pngs and svgs and all((out / n).stat().st_size > 10_000 for n in pngs)
    text = svgs[0].read_text(encoding="utf-8").lower()
    assert "lift-off" in text and "landing" in text  # absent from a ride without jumps


def test_the_ride_figures_name_their_units_and_keep_legends_off_the_data(
    tmp_path, monkeypatch
) -> None:
    """The ride figure of a run with a flight, and the figure that compares rides (solve with
    --jumps), pass the figure-layout checks: units on every axis, no legend over a line."""
    drawn = []
    draw = ride_figures.draw
    monkeypatch.setattr(ride_figures, "draw", lambda *a: drawn.append(a) or draw(*a))
    assert simulate_cli.main(["--scenario", "roller-benchmark", "--jumps", "--quiet", "--out",
                              str(tmp_path)]) == 0  # fmt: skip
    ((model, run, tab),) = drawn
    with mpl.rc_context(STYLE):
        for fig in (draw(model, run, tab), ride_figures.draw_rides(model, [("u = 0", run, tab)])):
            figure_checks.render(fig)
            assert figure_checks.misplaced_texts(fig)[0] == []
            assert not figure_checks.axes_without_units(fig)
            assert not figure_checks.legends_over_data(fig)

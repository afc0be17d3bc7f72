"""``python -m pumptrack.solve``: files, summary, configuration and bad input."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from pumptrack import results, solve
from pumptrack.sources import REPO

CONTACT = list(results.CONTACT_COLUMNS)

SUMMARY_KEYS = {
    "track", "coordinate", "s_T", "laps", "speed_0", "speed_T", "mean_speed", "objective",
    "ipopt_status", "ipopt_iterations", "solve_seconds", "backend", "passive",
    "lap_time_reduction_percent", "passive_time_to_lap", "settings", "contact", "rider", "losses",
    "max_path_violation", "objective_kind", "T", "lap_times", "mean_power_W", "solver",
    "model", "rideable", "passive_with_flight_note", "s_T_m", "distance_m", "target_m", "lap_m",
}  # fmt: skip


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("paper")
    assert solve.main(["--quiet", "--no-figures", "--out", str(out)]) == 0
    return out


def test_summary_has_the_documented_keys(paper_run: Path) -> None:
    summary = json.loads((paper_run / "summary.json").read_text())
    assert SUMMARY_KEYS <= set(summary)
    assert summary["ipopt_status"] == "Solve_Succeeded"
    assert set(summary["passive"]) == {"l_min", "l_mid", "l_max"}
    for run in summary["passive"].values():
        assert set(run) == {
            "l0", "time_to_target", "reached", "lap_times", "contact", "rider", "losses",
            "rideable", "with_flight", "compared_time", "compared_ride",
        }  # fmt: skip
        assert run["losses"] == {"rolling_J": 0.0, "air_J": 0.0}  # the paper's model: none
        # the ideal model's coast stays on the ground: the comparison reads the ground run
        assert run["compared_ride"] == "ground" and run["compared_time"] == run["time_to_target"]
        assert run["reached"] and len(run["lap_times"]) == 1  # our phi(T) is 1.16 laps
    # the paper's track declares the ideal model; its optimum is judged as a rider would ride it
    assert summary["model"]["name"] == "ideal" and summary["model"]["rider"] is None
    assert summary["rideable"]["judged_against"]["rider"] == "paper"
    assert summary["rideable"]["verdict"] == "no" and summary["rideable"]["reasons"]
    assert summary["passive_with_flight_note"].startswith("the model's ground may pull")
    paper = summary["paper"]
    assert paper["delta_v"] == pytest.approx(paper["speed_2_89"] - summary["speed_0"])
    assert summary["settings"]["T"] == 5.0 and summary["settings"]["N"] == 500
    assert summary["settings"]["params"]["m_r"] == 80.0
    track = summary["track"]
    assert track["name"] == "paper" and track["coordinate"] == "phi"
    assert track["parameters"] == {"R": 3.0, "r": 1.0, "lam": 3.0}
    assert len(track["spec_hash"]) == 64 and summary["settings"]["track"] == track
    assert summary["laps"] == pytest.approx(summary["s_T"] / (2 * math.pi))
    assert summary["objective_kind"] == "distance" and summary["T"] == 5.0
    assert summary["solver"] == "ipopt" and len(summary["lap_times"]) == 1
    assert summary["mean_power_W"] * 5.0 >= summary["rider"]["work_link_J"]


def test_trajectory_csv(paper_run: Path) -> None:
    with (paper_run / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == ["t", "phi", "dist_m", "dphi", "l", "dl", "u", "speed",
                       *results.CONTACT_COLUMNS]  # fmt: skip
    assert len(rows) == 502
    assert rows[-1][6] == "" and all(r[6] != "" for r in rows[1:-1])
    assert float(rows[1][7]) == pytest.approx(9.42477796, abs=1e-7)
    summary = json.loads((paper_run / "summary.json").read_text())
    assert float(rows[-1][1]) == summary["s_T"]


@pytest.mark.parametrize(
    ("track", "coordinate"), [("rollers", "x"), pytest.param("oval", "s", marks=pytest.mark.slow)]
)
def test_other_tracks_solve_with_their_own_columns(tmp_path: Path, track, coordinate) -> None:
    out = tmp_path / track
    assert solve.main(["--quiet", "--no-figures", "--track", track, "--out", str(out)]) == 0
    with (out / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
    assert header == ["t", coordinate, "dist_m", f"d{coordinate}", "l", "dl", "u", "speed",
                      *CONTACT]  # fmt: skip
    summary = json.loads((out / "summary.json").read_text())
    assert summary["track"]["name"] == track and "paper" not in summary
    assert summary["ipopt_status"] == "Solve_Succeeded"
    best = summary["passive_best_time"]
    assert best > summary["settings"]["T"]  # pumping beats every passive run


def test_param_overrides_reach_the_track(tmp_path: Path, paper_run: Path) -> None:
    out = tmp_path / "wide"
    args = ["--quiet", "--no-figures", "--param", "R=3.5", "--param", "lam=2", "--out", str(out)]
    assert solve.main(args) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["track"]["parameters"] == {"R": 3.5, "r": 1.0, "lam": 2.0}
    base = json.loads((paper_run / "summary.json").read_text())
    assert abs(summary["s_T"] - base["s_T"]) > 0.1


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--param", "Q=1"], "no parameter 'Q'"),
        (["--param", "R"], "expected NAME=VALUE"),
        (["--param", "R=big"], "is not a number"),
        (["--param", "r=nan"], "finite"),
        (["--track", "nowhere"], "unknown track"),
    ],
)
def test_bad_track_options_exit_2(tmp_path: Path, args: list[str], message: str, capsys) -> None:
    assert solve.main(["--quiet", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err and err.count("\n") == 1


def test_warm_start_from_another_solution_reaches_the_same_optimum(
    paper_run: Path, tmp_path: Path
) -> None:
    heavier = tmp_path / "heavier"
    assert solve.main(["--quiet", "--no-figures", "--m-r", "90", "--out", str(heavier)]) == 0
    code = solve.main([
        "--quiet", "--no-figures", "--out", str(tmp_path / "warm"),
        "--warm-start", str(heavier / "trajectory.csv"),
    ])  # fmt: skip
    assert code == 0
    cold = json.loads((paper_run / "summary.json").read_text())
    warm = json.loads((tmp_path / "warm" / "summary.json").read_text())
    other = json.loads((heavier / "summary.json").read_text())
    assert warm["objective"] == pytest.approx(cold["objective"], rel=1e-8)
    assert abs(other["objective"] - cold["objective"]) > 1.0  # the guess was not the answer


def test_warm_start_shorter_than_the_horizon(paper_run: Path, tmp_path: Path, capsys) -> None:
    args = ["--T", "6", "--warm-start", str(paper_run / "trajectory.csv"), "--out", str(tmp_path)]
    assert solve.main(args) == 2
    assert "ends at t = 5.0 s, before T = 6.0 s" in capsys.readouterr().err


def test_config_file_and_command_line(tmp_path: Path) -> None:
    config = tmp_path / "c.toml"
    config.write_text('T = 1.0\nh = 0.02\nm_r = 70.0\nl_bounds = [0.3, 0.6]\nbackend = "native"\n')
    code = solve.main(["--quiet", "--no-figures", "--config", str(config), "--out",
                       str(tmp_path / "o"), "--h", "0.01"])  # fmt: skip
    assert code == 0
    settings = json.loads((tmp_path / "o" / "summary.json").read_text())["settings"]
    assert settings["T"] == 1.0 and settings["h"] == 0.01 and settings["N"] == 100
    assert settings["params"]["m_r"] == 70.0 and settings["l_bounds"] == [0.3, 0.6]


def test_ipopt_failure_exits_nonzero_and_says_so(tmp_path: Path, capsys) -> None:
    code = solve.main(["--quiet", "--no-figures", "--max-iter", "3", "--out", str(tmp_path)])
    assert code == 1
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["ipopt_status"] == "Maximum_Iterations_Exceeded"
    assert summary["ipopt_success"] is False
    assert "IPOPT did not succeed (Maximum_Iterations_Exceeded)" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--l-bounds", "0.6", "0.3"], "l_bounds are inverted or empty"),
        (["--u-bounds", "5", "-5"], "u_bounds are inverted or empty"),
        (["--x0", "0", "1", "0.9", "0"], "outside the l bounds"),
        (["--T", "5.003"], "not a whole multiple of h"),
        (["--h", "0"], "h must be positive"),
        (["--T", "-5"], "T must be positive"),
        (["--m-r", "-80"], "parameter m_r must be positive"),
        (["--warm-start", "/nonexistent/trajectory.csv"], "warm start: cannot read"),
        (["--T", "abc"], "invalid float value"),
        (["--backend", "gpu"], "invalid choice"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args, message, tmp_path: Path, capsys) -> None:
    out = tmp_path / "out"
    assert solve.main([*args, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and message in err and "\n" not in err
    assert not out.exists()


def test_unknown_config_key(tmp_path: Path, capsys) -> None:
    config = tmp_path / "c.toml"
    config.write_text("T = 5.0\nhorizon = 3\n")
    assert solve.main(["--config", str(config), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "unknown key 'horizon'" in err and "l_bounds" in err  # the valid keys are listed


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('figures = "false"', "key 'figures' must be true or false, got the text 'false'"),
        ('quiet = "yes"', "key 'quiet' must be true or false"),
        ('backend = "Native"', "key 'backend' must be one of native, python"),
        ("out = 5", "key 'out' must be text"),
        ("l_bounds = 0.3", "key 'l_bounds' must be 2 numbers [m], got 0.3"),
        ('T = "3"', "key 'T' must be a number [s], got the text '3'"),
        ("max_iter = 2.5", "key 'max_iter' must be whole number"),
        ("[params]\nm_x = 3", "params.m_x is not one of m_b, m_r, g_grav"),
    ],
)
def test_config_values_are_checked_by_type(tmp_path, text, message, capsys) -> None:
    config = tmp_path / "c.toml"
    config.write_text(text + "\n")
    assert solve.main(["--config", str(config), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and str(config) in err and err.count("\n") == 1


def test_config_accepts_no_figures_and_a_params_table(tmp_path: Path) -> None:
    config = tmp_path / "c.toml"
    config.write_text("no_figures = true\nquiet = true\nT = 0.5\n[params]\nm_r = 70.0\n")
    out = tmp_path / "o"
    assert solve.main(["--config", str(config), "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["params"]["m_r"] == 70.0 and summary["settings"]["T"] == 0.5
    assert not (out / "states.png").exists()


def test_bad_warm_start_file(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    assert solve.main(["--warm-start", str(bad), "--out", str(tmp_path / "o")]) == 2
    assert "is not a trajectory.csv" in capsys.readouterr().err


def test_help_explains_units() -> None:
    proc = subprocess.run([sys.executable, "-m", "pumptrack.solve", "--help"], cwd=REPO,
                          capture_output=True, text=True, check=True)  # fmt: skip
    for text in ("[s]", "[m]", "[m/s^2]", "[kg]", "--warm-start", "--config", "--backend"):
        assert text in proc.stdout


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--T", "1e6"], "shooting intervals, at most 200000"),
        (["--l-bounds", "-1", "0.5"], "lower bound must be > 0 m"),
        (["--l-bounds", "0", "0.5"], "lower bound must be > 0 m"),
    ],
)
def test_impossible_horizons_and_bounds_exit_2(tmp_path, args, message, capsys) -> None:
    assert solve.main(["--quiet", "--out", str(tmp_path), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1


@pytest.mark.parametrize("x0", [["0", "0", "0.4", "0"], ["0", "-1", "0.4", "0"]])
def test_a_start_at_rest_or_backwards_is_reported_not_a_traceback(tmp_path, x0, capsys) -> None:
    """The bike at rest at the bottom, or rolling backwards: the files say what compares."""
    code = solve.main(["--quiet", "--no-figures", "--T", "1", "--out", str(tmp_path), "--x0", *x0])
    assert code == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    # the optimum gets no further than its start (measured s(T) = 0 and -1.09): every passive
    # run is "there" at t = 0, so there is no time reduction to state
    assert summary["s_T"] <= float(x0[0]) + 1e-9
    assert all(r["time_to_target"] == 0.0 for r in summary["passive"].values())
    assert summary["lap_time_reduction_percent"] is None
    assert "Traceback" not in capsys.readouterr().err


def test_summary_records_provenance(paper_run: Path) -> None:
    summary = json.loads((paper_run / "summary.json").read_text())
    p = summary["provenance"]
    assert set(p) == {
        "pumptrack", "git_commit", "python", "casadi", "ipopt", "sympy", "numpy", "command",
        "date", "track_hash",
    }  # fmt: skip
    assert p["command"][:3] == ["python", "-m", "pumptrack.solve"] and "--quiet" in p["command"]
    assert p["track_hash"] == summary["track"]["spec_hash"]
    assert p["ipopt"] and p["ipopt"].count(".") == 2
    assert p["git_commit"] is None or len(p["git_commit"]) >= 40


def test_summary_states_the_units_of_trajectory_columns(paper_run: Path) -> None:
    summary = json.loads((paper_run / "summary.json").read_text())
    with (paper_run / "trajectory.csv").open() as f:
        header = next(csv.reader(f))
    units = summary["trajectory_columns"]
    assert list(units) == header
    assert units["phi"] == "rad" and units["dphi"] == "rad/s" and units["N"] == "N"
    assert summary["speed_gain"] == pytest.approx(summary["speed_T"] - summary["speed_0"])


def test_restart_from_an_optimum_takes_at_most_3_iterations(paper_run: Path, tmp_path) -> None:
    """warm_start.json holds the point and IPOPT's multipliers: the restart converges at once."""
    out = tmp_path / "again"
    args = ["--quiet", "--no-figures", "--out", str(out), "--warm-start", str(paper_run)]
    assert solve.main(args) == 0
    cold = json.loads((paper_run / "summary.json").read_text())
    warm = json.loads((out / "summary.json").read_text())
    assert cold["ipopt_iterations"] == 25 and warm["ipopt_iterations"] <= 3
    assert warm["objective"] == pytest.approx(cold["objective"], rel=1e-9)


def test_warm_start_from_another_horizon_is_interpolated_with_a_notice(
    paper_run: Path, tmp_path: Path, capsys
) -> None:
    args = ["--quiet", "--no-figures", "--T", "4", "--out", str(tmp_path), "--warm-start",
            str(paper_run / "trajectory.csv")]  # fmt: skip
    assert solve.main(args) == 0
    err = capsys.readouterr().err
    assert "interpolated onto this grid (N = 400" in err and err.count("\n") == 1


def test_implausible_values_are_warned_about(tmp_path: Path, capsys) -> None:
    """Centimetres for metres (--l-bounds 28 59) still run, with a one-line warning."""
    args = ["--quiet", "--no-figures", "--T", "0.5", "--out", str(tmp_path),
            "--l-bounds", "28", "59", "--x0", "0", "1", "30", "0"]  # fmt: skip
    solve.main(args)
    err = capsys.readouterr().err
    assert "warning: l_bounds = (28.0, 59.0) m is outside 0.05..1.5 m" in err
    assert solve.main(["--quiet", "--no-figures", "--T", "0.5", "--out", str(tmp_path)]) == 0
    assert "warning" not in capsys.readouterr().err  # the paper's settings are plausible


def _warm_run(tmp_path: Path, name: str, *args: str) -> tuple[int, dict | None]:
    out = tmp_path / name
    status = solve.main(["--quiet", "--no-figures", "--out", str(out), *args])
    summary = out / "summary.json"
    return status, json.loads(summary.read_text()) if summary.is_file() else None


@pytest.mark.parametrize(
    ("first", "second"),
    [
        # other limits: the multipliers of the free run do not fit (they crashed CasADi)
        (("--T", "1"), ("--T", "1", "--max-power", "1500")),
        (("--T", "1"), ("--T", "1", "--no-lift-off", "--grip", "1.5")),
        # another objective: the distance optimum as a min-time guess up to its target
        (("--T", "1"), ("--objective", "min-time", "--target", "1.2", "--N", "80")),
        # another N of the same objective
        (
            ("--objective", "min-time", "--target", "1.2", "--N", "60"),
            ("--objective", "min-time", "--target", "1.2", "--N", "90"),
        ),
    ],
    ids=["max-power", "grip", "objective", "N"],
)
def test_warm_start_from_another_problem_is_interpolated_with_a_notice(
    tmp_path: Path, capsys, first: tuple[str, ...], second: tuple[str, ...]
) -> None:
    """A warm start from a run of another problem (limits, objective, N) is resampled onto the
    new grid with a notice, without the old multipliers, and solves to the cold optimum."""
    assert _warm_run(tmp_path, "first", *first)[0] == 0
    capsys.readouterr()
    status, warm = _warm_run(tmp_path, "warm", *second, "--warm-start", str(tmp_path / "first"))
    err = capsys.readouterr().err
    assert status == 0 and warm is not None
    assert "is from another problem" in err and "inputs held" in err
    _, cold = _warm_run(tmp_path, "cold", *second)
    assert cold is not None
    assert warm["objective"] == pytest.approx(cold["objective"], rel=1e-6)


def test_warm_start_of_the_same_problem_keeps_its_multipliers(tmp_path: Path, capsys) -> None:
    """Same settings but for how hard the solver tries (max_iter): the same fingerprint, so
    the exact point and multipliers, no notice."""
    assert _warm_run(tmp_path, "first", "--T", "1")[0] == 0
    capsys.readouterr()
    status, warm = _warm_run(
        tmp_path, "warm", "--T", "1", "--max-iter", "500", "--warm-start", str(tmp_path / "first")
    )
    assert status == 0 and warm is not None and warm["ipopt_iterations"] <= 3
    assert "another problem" not in capsys.readouterr().err

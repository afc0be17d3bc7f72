"""Speeds and positions in metres: ``--v0`` (and a track file's ``[defaults] v0``) against the
s' worked out by hand from the track's formula, ``l_min``/``l_mid``/``l_max`` in ``--x0``, and
the distance along the line (trajectory.csv's ``dist_m``, summary.json's metre forms) against
independent integrals of the line's speed."""

from __future__ import annotations

import csv
import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad

from pumptrack import simulate, solve, tracks
from pumptrack.cli_common import InputError
from pumptrack.problem import OcpSettings
from pumptrack.tracks.spec import TrackError, read
from pumptrack.tracks.start import FALLBACK_SPEED

OVAL_B = tracks.load("oval").parameters["b"]


def _start(*argv: str) -> tuple[float, ...]:
    return solve.settings_from(solve.options(list(argv))).initial_state


def _rows(path: Path) -> dict[str, np.ndarray]:
    with path.open(newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return {k: np.array([float(r[k] or "nan") for r in rows]) for k in ("t", "dist_m", "speed")}


def test_v0_is_the_x0_worked_out_from_the_line_speed_at_the_start() -> None:
    """The oval's centreline (a cos s, b (sin s + sin 3s / 9), H sin^6 s sin^2 ms) has
    ``|c'(0)| = 4 b / 3``; the paper's torus at phi = 0 (theta = pi/2, theta' = 0) has
    ``|c'(0)| = lam R`` = 9 m/rad: --v0 is the --x0 computed by hand from them."""
    by_hand = 6.0 / (4 * OVAL_B / 3)
    oval = _start("--track", "oval", "--v0", "6")
    assert oval[1] == pytest.approx(by_hand, rel=1e-12, abs=0)
    given = _start("--track", "oval", "--x0", "0", repr(by_hand), "l_mid", "0")
    assert oval == pytest.approx(given, rel=1e-12, abs=1e-15)
    paper = _start("--v0", "9")
    assert paper[1] == pytest.approx(1.0, rel=1e-12)
    assert paper[0] == 0.0 and paper[2:] == _start()[2:]  # the track's x0 but for s'


def test_v0_replaces_the_s_dot_of_a_given_x0() -> None:
    """With --x0 at s0 = 1: s' = v0 / |c'(1)|, the line speed by a central difference of the
    oval's centreline written out here."""
    a, b = 8.0, OVAL_B
    H, m = tracks.load("oval").parameters["H"], 8.0

    def c(s: float) -> np.ndarray:
        return np.array([a * math.cos(s), b * (math.sin(s) + math.sin(3 * s) / 9),
                         H * math.sin(s) ** 6 * math.sin(m * s) ** 2])  # fmt: skip

    step = 1e-5
    speed = float(np.linalg.norm(c(1 + step) - c(1 - step)) / (2 * step))
    start = _start("--track", "oval", "--x0", "1", "2", "l_mid", "0", "--v0", "5")
    assert start[0] == 1.0 and start[1] == pytest.approx(5.0 / speed, rel=1e-8)


def test_l_names_on_the_command_line_are_the_bounds() -> None:
    bounds = ("--l-bounds", "0.3", "0.5")
    for name, value in (("l_min", 0.3), ("l_mid", 0.4), ("l_max", 0.5), ("l_max - 0.05", 0.45)):
        assert _start(*bounds, "--x0", "0", "1", name, "0")[2] == pytest.approx(value, abs=1e-15)
    pi_3 = _start(*bounds, "--x0", "0", "pi/3", "l_min", "0")[1]
    assert pi_3 == pytest.approx(math.pi / 3, rel=1e-15)


def test_l_names_in_a_config_and_a_track_default(tmp_path: Path) -> None:
    config = tmp_path / "c.toml"
    config.write_text('l_bounds = [0.3, 0.5]\nx0 = [0.0, 1.0, "l_min", 0.0]\n')
    assert _start("--config", str(config))[2] == 0.3
    paper = tracks.load("paper")
    for name, value in (("l_min", 0.3), ("l_max", 0.5)):
        spec = dataclasses.replace(paper.spec, defaults={"x0": [0.0, "pi/3", name, 0.0]})
        track = dataclasses.replace(paper, spec=spec)
        assert OcpSettings(track=track, l_bounds=(0.3, 0.5)).initial_state[2] == value


def test_a_track_default_v0_sets_the_start_and_the_command_line_wins() -> None:
    paper = tracks.load("paper")
    with_v0 = dataclasses.replace(paper.spec, defaults={**paper.spec.defaults, "v0": 4.5})
    track = dataclasses.replace(paper, spec=with_v0)
    assert OcpSettings(track=track).initial_state[1] == pytest.approx(0.5, rel=1e-12)
    assert OcpSettings(track=track, x0=(0.0, 2.0, "l_mid", 0.0)).initial_state[1] == 2.0
    assert OcpSettings(track=track, v0=9.0).initial_state[1] == pytest.approx(1.0, rel=1e-12)
    bare = dataclasses.replace(paper, spec=dataclasses.replace(paper.spec, defaults={}))
    assert OcpSettings(track=bare).initial_state[1] == pytest.approx(FALLBACK_SPEED / 9, rel=1e-12)
    assert OcpSettings(track=bare).as_dict()["v0_m_s"] == pytest.approx(FALLBACK_SPEED, rel=1e-12)


@pytest.mark.parametrize("bad", ["-1", "0", "nan", "inf", "six"])
@pytest.mark.parametrize("command", [solve.main, simulate.main])
def test_a_bad_v0_is_one_line_and_exit_2(tmp_path: Path, capsys, command, bad: str) -> None:
    assert command(["--v0", bad, "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "v0" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", ['"6"', "-2.0", "true", "inf"])
def test_a_bad_v0_in_a_track_file_is_refused_when_read(tmp_path: Path, value: str) -> None:
    text = (tracks.BUILTIN_TRACKS / "rollers.toml").read_text(encoding="utf-8")
    path = tmp_path / "t.toml"
    path.write_text(text.replace("[defaults]", f"[defaults]\nv0 = {value}"), encoding="utf-8")
    with pytest.raises(TrackError, match=r"defaults.v0.*start speed"):
        read(path)


def test_an_unknown_name_in_x0_is_one_line() -> None:
    with pytest.raises(InputError, match="l_middle"):
        _start("--x0", "0", "1", "l_middle", "0")


@pytest.mark.slow
def test_paper_run_gives_metres_beside_phi(tmp_path: Path) -> None:
    """The paper's run: dist_m rises with phi, its increase is the integral of the bike's speed
    (trapezoidal rule), one lap is the README's 45.40 m and the summary says it in metres."""
    assert solve.main(["--quiet", "--no-figures", "--out", str(tmp_path)]) == 0
    summary = json.loads((tmp_path / "summary.json").read_text())
    with (tmp_path / "trajectory.csv").open(newline="") as f:
        header = next(csv.reader(f))
    assert header[1:4] == ["phi", "dist_m", "dphi"]
    assert summary["trajectory_columns"]["dist_m"].startswith("m ")
    rows = _rows(tmp_path / "trajectory.csv")
    dist = rows["dist_m"]
    assert np.all(np.diff(dist) > 0) and dist[0] == 0.0
    ridden = float(np.trapezoid(rows["speed"], rows["t"]))
    assert dist[-1] - dist[0] == pytest.approx(ridden, rel=1e-4)
    assert summary["lap_m"] == pytest.approx(45.40, abs=0.005)
    assert summary["distance_m"] == pytest.approx(dist[-1] - dist[0], rel=1e-12)
    assert summary["s_T_m"] == pytest.approx(dist[-1], rel=1e-12)
    assert summary["settings"]["v0_m_s"] == pytest.approx(summary["speed_0"], rel=1e-12)


@pytest.mark.slow
def test_rollers_simulate_dist_m_is_the_arc_length_in_flight_and_on_the_ground(
    tmp_path: Path,
) -> None:
    """A hybrid run on the rollers z = A (1 - cos k x): dist_m is the integral of
    sqrt(1 + (A k sin k x)^2) dx up to each x (scipy's quad), and --v0 is x' at x = 0."""
    out = tmp_path / "r"
    argv = ["--track", "rollers", "--jumps", "--v0", "7", "--t-end", "2", "--no-figures",
            "--quiet", "--out", str(out)]  # fmt: skip
    assert simulate.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["x0"][1] == 7.0 and summary["v0_m_s"] == 7.0  # z'(0) = 0: |c'(0)| = 1
    p = tracks.load("rollers").parameters
    with (out / "trajectory.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    x = np.array([float(r["x"]) for r in rows])
    dist = np.array([float(r["dist_m"]) for r in rows])
    assert np.all(np.diff(dist) >= 0) and {r["phase"] for r in rows} == {"ground", "flight"}

    def arc(v: float) -> float:
        return quad(lambda w: math.hypot(1, p["A"] * p["k"] * math.sin(p["k"] * w)), 0, v,
                    epsabs=1e-12)[0]  # fmt: skip

    for k in np.linspace(0, len(rows) - 1, 9).astype(int):
        assert dist[k] == pytest.approx(arc(x[k]), rel=1e-9, abs=1e-12)
    assert summary["distance_m"] == pytest.approx(arc(x[-1]), rel=1e-9)
    for e in summary["events"]:
        assert e["s_m"] == pytest.approx(arc(e["s"]), rel=1e-9)


@pytest.mark.slow
def test_survey_dist_m_is_its_coordinate(tmp_path: Path) -> None:
    """oval-survey's coordinate is the arc length of the surveyed line: dist_m ~ s."""
    out = tmp_path / "survey"
    argv = ["--track", "oval-survey", "--t-end", "3", "--no-figures", "--quiet", "--out", str(out)]
    assert simulate.main(argv) == 0
    with (out / "trajectory.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    s = np.array([float(r["s"]) for r in rows])
    dist = np.array([float(r["dist_m"]) for r in rows])
    assert np.all(np.diff(dist) > 0)
    np.testing.assert_allclose(dist, s, rtol=0, atol=0.01)

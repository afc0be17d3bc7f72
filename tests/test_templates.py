"""Track files from a builder's numbers (python -m pumptrack.tracks new): each template's file,
loaded and measured (pumptrack.tracks.features), has the berm radius, bank, roller heights and
lap or length it was asked for; bad numbers are refused in one line; the bytes repeat."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import pytest

from pumptrack import tracks
from pumptrack.tracks import start
from pumptrack.tracks.__main__ import main, show
from pumptrack.tracks.arclength import line_speed
from pumptrack.tracks.features import measure

ROOT = Path(__file__).resolve().parents[1]
#: The issue's bar: a template's numbers, measured on its track, to 1 %.
REL = 0.01


def _new(folder: Path, *args: str) -> Path:
    folder.mkdir(exist_ok=True)
    out = folder / "t.toml"
    assert main(["new", *args, "--out", str(out)]) == 0
    return out


@pytest.mark.slow  # the Fourier fit of a loop takes seconds with the default BLAS threads
@pytest.mark.parametrize(
    "args",
    [
        (),  # the club track: 45 m, two 3.5 m berms at 45 degrees, 3 x 0.35 m rollers
        ("--straight", "14", "--radius", "6", "--bank", "30", "--transition", "3",
         "--rollers", "4", "--roller-height", "0.5", "--roller-spacing", "3.5"),
    ],
)  # fmt: skip
def test_stadium_measures_as_asked(tmp_path, args):
    asked = dict(lap=45.0, radius=3.5, bank=45.0, transition=2.0, rollers=3, height=0.35,
                 spacing=3.0)  # fmt: skip
    flags = dict(zip(args[::2], args[1::2], strict=True))
    for key, flag in (("radius", "--radius"), ("bank", "--bank"), ("transition", "--transition"),
                      ("height", "--roller-height"), ("spacing", "--roller-spacing")):  # fmt: skip
        asked[key] = float(flags.get(flag, asked[key]))
    asked["rollers"] = int(flags.get("--rollers", asked["rollers"]))
    if "--straight" in flags:
        asked["lap"] = 2 * (float(flags["--straight"]) + math.pi * asked["radius"]
                            + asked["transition"])  # fmt: skip
    geometry = measure(tracks.load(str(_new(tmp_path, "stadium", *args))))
    assert geometry.closed
    assert geometry.length_m == pytest.approx(asked["lap"], rel=REL)
    assert len(geometry.berms) == 2
    for berm in geometry.berms:
        assert berm.radius_m == pytest.approx(asked["radius"], rel=REL)
        assert berm.bank_deg == pytest.approx(asked["bank"], rel=REL)
        assert berm.turn_deg == pytest.approx(180.0, rel=REL)
    assert len(geometry.rollers) == 2 * asked["rollers"]
    for roller in geometry.rollers:
        assert roller.height_m == pytest.approx(asked["height"], rel=REL)
    assert geometry.spacings_m() == pytest.approx(
        [asked["spacing"]] * (2 * asked["rollers"] - 2), rel=REL
    )


@pytest.mark.slow
def test_stadium_starts_at_its_speed_and_repeats_its_bytes(tmp_path):
    out = _new(tmp_path / "a", "stadium", "--speed", "6")
    track = tracks.load(str(out))
    x0 = start.initial_state(track, (0.3, 0.6))
    assert x0[1] * float(line_speed(track, 0.0)) == pytest.approx(6.0, rel=1e-3)
    said = show(str(out))  # the builder's numbers, measured
    assert said.count("radius 3.50 m tightest, 3.50 m at the apex; bank 45.0 degrees") == 2
    assert "at 6.00 m/s" in said and "path length over one lap: 45.000 m" in said
    _new(tmp_path / "b", "stadium", "--speed", "6")
    for name in ("t.toml", "t.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (("stadium", "--radius", "1"), "--radius 1: must be 2 to 30 m"),
        (("stadium", "--bank", "80"), "--bank 80: must be 0 to 70 degrees"),
        (("stadium", "--lap", "20"), "--lap 20: the 2 berms alone"),
        (("stadium", "--rollers", "5"), "--rollers 5 at --roller-spacing 3 need 15 m"),
        (("stadium", "--transition", "11"), "--transition 11: leaves a"),
        (("stadium", "--roller-height", "1.2"), "faces of"),
        (("stadium", "--radius", "x"), "invalid float value"),
        (("stadium", "--lap", "40", "--straight", "5"), "not allowed with argument"),
        (("rollers", "--heights", "0.3,0.4", "--spacings", "3,3,3"), "2 values for 3 rollers"),
        (("rollers", "--heights", "0.3,x"), "expected numbers separated by commas"),
        (("rollers", "--heights", "1.4", "--spacings", "3"), "faces of"),
        (("rollers", "--spacings", "1"), "--spacings 1: must be 1.5 to 15 m"),
        (("rollers", "--count", "0"), "--count 0: must be 1 to 30"),
        (("rollers", "--grade", "30"), "--grade 30: must be -20 to 20 %"),
        (("rollers", "--count", "30", "--spacings", "1.5"), "at most 11.5 m"),
    ],
)
def test_bad_numbers_are_refused_in_one_line(tmp_path, capsys, args, says):
    out = tmp_path / "bad.toml"
    assert main(["new", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and says in err
    assert not out.exists()


@pytest.mark.slow  # a closed-form track's first use derives and compiles its jet
def test_rollers_crests_and_heights_as_asked(tmp_path):
    out = _new(tmp_path, "rollers", "--heights", "0.3,0.35,0.4", "--spacings", "3,3.5,4",
               "--lead", "2")  # fmt: skip
    track = tracks.load(str(out))
    assert track.extent == pytest.approx(2 * 2 + 3 + 3.5 + 4, rel=1e-12)  # horizontal length
    geometry = measure(track)
    w = track.parameters["w"]  # the smoothing's reach from a trough: w exp(-D / (2 w))
    off = w * math.exp(-3 / (2 * w))
    assert [r.crest.s for r in geometry.rollers] == pytest.approx([3.5, 6.75, 10.5], abs=off)
    assert [r.height_m for r in geometry.rollers] == pytest.approx([0.3, 0.35, 0.4], rel=1e-6)
    assert geometry.length_m > track.extent  # along the line, over the rollers
    graded = tracks.load(str(out), params={"grade": -0.05})
    z = graded.jet([0.0, graded.extent], 1)[:, 2]
    assert z[1] - z[0] == pytest.approx(-0.05 * graded.extent, rel=1e-9)
    x0 = start.initial_state(graded, (0.3, 0.6))
    assert x0[1] * float(line_speed(track, 0.0)) == pytest.approx(5.5, rel=1e-9)


@pytest.mark.slow
def test_a_generated_stadium_rides_through_the_native_path(tmp_path):
    out = tmp_path / "club.toml"
    assert main(["new", "stadium", "--out", str(out)]) == 0
    run = subprocess.run(
        [sys.executable, "-m", "pumptrack.solve", "--track", str(out), "--objective", "distance",
         "--T", "2", "--out", str(tmp_path / "run"), "--no-figures", "--quiet"],
        cwd=ROOT, capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr[-2000:]
    assert (tmp_path / "run" / "trajectory.csv").exists()


@pytest.mark.slow  # two Fourier fits
@pytest.mark.parametrize("berms", [3, 4])
def test_a_loop_of_berms_measures_as_asked(tmp_path, berms):
    """N berms each turning 360/N degrees at the asked radius and bank, the lap N times a
    straight and a berm (arc and transitions), the rollers on every straight."""
    args = ("loop", "--berms", str(berms), "--straight", "8", "--radius", "4", "--bank", "35",
            "--rollers", "2", "--roller-height", "0.3", "--roller-spacing", "3")  # fmt: skip
    geometry = measure(tracks.load(str(_new(tmp_path, *args))))
    lap = berms * (8.0 + 2 * math.pi / berms * 4.0 + 2.0)
    assert geometry.length_m == pytest.approx(lap, rel=REL)
    assert [b.turn_deg for b in geometry.berms] == pytest.approx([360 / berms] * berms, rel=REL)
    for berm in geometry.berms:
        assert berm.radius_m == pytest.approx(4.0, rel=REL)
        assert berm.bank_deg == pytest.approx(35.0, rel=REL)
    assert [r.height_m for r in geometry.rollers] == pytest.approx([0.3] * 2 * berms, rel=REL)


def test_a_loop_refuses_berms_out_of_range(tmp_path, capsys):
    assert main(["new", "loop", "--berms", "7", "--out", str(tmp_path / "t.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "error: --berms 7: must be 2 to 6" and not (tmp_path / "t.toml").exists()

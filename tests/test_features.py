"""The measured geometry of a track (pumptrack.tracks.features) against closed forms and
invariants: the oval's berm radius and bank from its formula, crests of roller straights at the
analytic places and heights, a mirrored or re-started survey giving mirrored or shifted features.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import minimize_scalar

from pumptrack import tracks
from pumptrack.sources import BUILTIN_TRACKS
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.features import CURVATURE_WINDOW_M, measure

ROOT = Path(__file__).resolve().parents[1]


def _window_bias(radius: float) -> float:
    """Relative error bound of a curvature averaged over CURVATURE_WINDOW_M on a berm whose
    curvature varies on the scale of its radius: (w / R)^2 / 24, with a factor 4 of margin."""
    return 4 * (CURVATURE_WINDOW_M / radius) ** 2 / 24


def test_oval_berms_match_the_closed_form():
    track = tracks.load("oval")
    p = track.parameters
    a, b, beta = p["a"], p["b"], p["beta"]
    geometry = measure(track)
    assert len(geometry.berms) == 2
    apex_radius = 16 * b**2 / (9 * a)

    def radius(
        s: float,
    ) -> float:  # the plan-view radius of x = a cos s, y = b (sin s + sin 3s / 9)
        xp, xpp = -a * math.sin(s), -a * math.cos(s)
        yp, ypp = b * (math.cos(s) + math.cos(3 * s) / 3), -b * (math.sin(s) + math.sin(3 * s))
        return (xp**2 + yp**2) ** 1.5 / (xp * ypp - yp * xpp)

    tightest = minimize_scalar(radius, bounds=(0.0, 0.6), method="bounded").fun
    for berm, apex_s in zip(geometry.berms, (0.0, math.pi), strict=True):
        assert berm.apex.s == pytest.approx(apex_s, abs=1e-6)
        assert berm.apex_radius_m == pytest.approx(apex_radius, rel=_window_bias(apex_radius))
        assert berm.radius_m == pytest.approx(tightest, rel=_window_bias(tightest))
        assert berm.bank_deg == pytest.approx(math.degrees(beta), abs=1e-6)
        assert 170 < berm.turn_deg < 180  # counter-clockwise; the flattened straights turn a bit
        ahead = (
            (berm.apex.m - berm.entry.m) % geometry.length_m,
            (berm.exit.m - berm.apex.m) % geometry.length_m,
        )
        assert ahead[0] == pytest.approx(ahead[1], rel=1e-3)  # a symmetric berm


@pytest.mark.parametrize(
    ("name", "crest", "spacing", "height"),
    [
        ("rollers", lambda p, k: (2 * k + 1) * math.pi / p["k"], lambda p: 2 * math.pi / p["k"],
         lambda p: 2 * p["A"]),
        (str(ROOT / "examples/tracks/rhythm-straight.toml"), lambda p, k: (k + 0.5) * p["L"],
         lambda p: p["L"], lambda p: p["H"]),
    ],
)  # fmt: skip
def test_roller_crests_at_the_analytic_places(name, crest, spacing, height):
    track = tracks.load(name)
    p = track.parameters
    geometry = measure(track)
    assert not geometry.closed and not geometry.berms
    n = round(track.extent / spacing(p))
    assert len(geometry.rollers) == n and len(geometry.troughs) == n - 1
    for k, roller in enumerate(geometry.rollers):
        assert roller.crest.s == pytest.approx(crest(p, k), abs=1e-9)
        assert roller.height_m == pytest.approx(height(p), rel=1e-9)
    # the spacing along the line: the arc length between analytic crests, by quad
    dz = {"rollers": lambda x: p["A"] * p["k"] * math.sin(p["k"] * x)}.get(
        name, lambda x: p["H"] / 2 * 2 * math.pi / p["L"] * math.sin(2 * math.pi * x / p["L"])
    )
    along = quad(lambda x: math.hypot(1.0, dz(x)), crest(p, 0), crest(p, 1))[0]
    assert geometry.spacings_m() == pytest.approx([along] * (n - 1), rel=1e-9)
    assert geometry.height_range_m == pytest.approx((0.0, height(p)), abs=1e-9)


def _survey(tmp_path: Path, name: str, rows: list[dict[str, float]]) -> tracks.Track:
    """The built-in survey with its rows replaced (same lap, bank and harmonics)."""
    with (tmp_path / f"{name}.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["s", "x", "y", "z", "bank"])
        writer.writeheader()
        writer.writerows(rows)
    text = (BUILTIN_TRACKS / "oval-survey.toml").read_text()
    (tmp_path / f"{name}.toml").write_text(text.replace("oval-survey.csv", f"{name}.csv"))
    return tracks.load(str(tmp_path / f"{name}.toml"))


def test_a_mirrored_or_restarted_survey_gives_mirrored_or_shifted_features(tmp_path):
    with (BUILTIN_TRACKS / "oval-survey.csv").open() as f:
        rows = [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
    lap = tracks.load("oval-survey").extent
    base = measure(tracks.load("oval-survey"))
    mirrored = measure(_survey(tmp_path, "mirrored", [
        {**r, "y": -r["y"], "bank": -r["bank"]} for r in rows]))  # fmt: skip
    shift = 37  # rows: about 9.2 m
    s0 = rows[shift]["s"]
    restarted = measure(_survey(tmp_path, "restarted", [
        {**r, "s": (r["s"] - s0) % lap} for r in rows[shift:] + rows[:shift]]))  # fmt: skip
    for b, mb in zip(base.berms, mirrored.berms, strict=True):
        assert mb.turn_deg == pytest.approx(-b.turn_deg, abs=1e-6)
        assert mb.radius_m == pytest.approx(b.radius_m, rel=1e-9)
        assert mb.bank_deg == pytest.approx(b.bank_deg, abs=1e-6)
        assert mb.apex.m == pytest.approx(b.apex.m, abs=1e-6)
    metres = arc_length(tracks.load("oval-survey")).metres(s0)
    lap_m = base.length_m
    for kind in ("crest", "trough", "apex"):  # grid-free places: z' = 0, half the heading
        moved = sorted((f.m - metres) % lap_m for f in base.features() if f.kind == kind)
        got = [f.m for f in restarted.features() if f.kind == kind]
        assert np.allclose(np.minimum(moved, lap_m - np.array(moved)),
                           np.minimum(got, lap_m - np.array(got)), atol=1e-6)  # fmt: skip
    moved_heights = [
        r.height_m for r in sorted(base.rollers, key=lambda r: (r.crest.m - metres) % lap_m)
    ]
    assert [r.height_m for r in restarted.rollers] == pytest.approx(moved_heights, rel=1e-6)


def test_the_paper_torus_is_measured():
    geometry = measure(tracks.load("paper"))
    assert geometry.closed and len(geometry.berms) == 2
    for berm in geometry.berms:  # the line climbs the tube's wall, vertical at phi = pi/2
        assert berm.bank_deg == pytest.approx(90.0, abs=1e-6)
        assert 0 < berm.radius_m < 3.0
    assert [f.m for f in geometry.features()] == sorted(f.m for f in geometry.features())

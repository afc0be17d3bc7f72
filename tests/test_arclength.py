"""The distance along the line (pumptrack.tracks.arclength) against independent integrals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from pumptrack import tracks
from pumptrack.tracks.arclength import arc_length, line_speed


@pytest.mark.parametrize("name", ["paper", "rollers", "oval"])
def test_distance_matches_adaptive_quadrature(name: str) -> None:
    track = tracks.load(name)
    arc = arc_length(track)
    points = np.array([0.13, 0.5, 0.91]) * track.extent
    for s in points:
        exact, _ = quad(lambda v: float(line_speed(track, v)), 0.0, s, epsabs=1e-12, limit=400)
        assert float(arc.metres(s)) == pytest.approx(exact, rel=1e-9, abs=1e-9)


def test_survey_coordinate_is_its_arc_length() -> None:
    """oval-survey's s is the arc length of the surveyed line, so its lap in metres is its lap."""
    track = tracks.load("oval-survey")
    arc = arc_length(track)
    assert arc.lap_m == pytest.approx(track.extent, rel=2e-4)
    s = np.linspace(0.0, track.extent, 7)
    np.testing.assert_allclose(arc.metres(s), s, atol=0.01)


def test_laps_accumulate_and_the_inverse_returns_s() -> None:
    track = tracks.load("oval")
    arc = arc_length(track)
    s = np.array([-1.0, 0.3, 2.0, 7.5, 20.0])
    np.testing.assert_allclose(
        arc.metres(s + track.extent), arc.metres(s) + arc.lap_m, rtol=0, atol=1e-9
    )
    np.testing.assert_allclose(arc.coordinate(arc.metres(s)), s, rtol=0, atol=1e-9)
    assert arc.metres(0.0) == 0.0


def test_open_track_grid_reaches_past_the_length() -> None:
    track = tracks.load("rollers")
    arc = arc_length(track, reach=[-0.5, track.extent + 3.0])
    far = track.extent + 2.0
    exact, _ = quad(lambda v: float(line_speed(track, v)), 0.0, far, epsabs=1e-12, limit=400)
    assert float(arc.metres(far)) == pytest.approx(exact, rel=1e-9)
    assert float(arc.metres(-0.5)) < 0.0


def test_open_track_refuses_s_beyond_its_grid() -> None:
    arc = arc_length(tracks.load("rollers"))
    with pytest.raises(ValueError, match="beyond"):
        arc.metres(arc.s[-1] + 1.0)

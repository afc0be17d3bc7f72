"""``python -m pumptrack.tracks show`` describes the built-in tracks by their measured features:
the numbers it prints are the tracks' closed forms (the oval's apex radius 16 b^2 / (9 a) and
bank beta, the rollers' 2 A crests), and the start speed is s' times the line's speed."""

from __future__ import annotations

import math

from scipy.integrate import quad

from pumptrack import tracks
from pumptrack.tracks.__main__ import show


def test_show_gives_the_ovals_berms_and_start_speed_in_builders_terms() -> None:
    p = tracks.load("oval").parameters
    said = show("oval")
    apex = f"{16 * p['b'] ** 2 / (9 * p['a']):.2f} m at the apex"
    bank = f"bank {math.degrees(p['beta']):.1f} degrees at the apex"
    assert said.count(apex) == 2 and said.count(bank) == 2
    assert said.count("turn +") == 2 and "(left)" in said
    speed = 1.5 * 4 * p["b"] / 3  # x0's s' times |c'(0)| = 4 b / 3 (x' = 0, y' = b (1 + 1/3))
    assert f"at {speed:.2f} m/s (s' = 1.5)" in said
    assert f"horizon: T = 6 s ({speed * 6:.1f} m at the start speed)" in said


def test_show_gives_the_rollers_crests_heights_and_spacings() -> None:
    p = tracks.load("rollers").parameters
    a, k = p["A"], p["k"]
    said = show("rollers")
    assert "rollers: 6," in said and said.count(f": {2 * a:.3f} m\n") == 6
    along = quad(lambda x: math.hypot(1, a * k * math.sin(k * x)), math.pi / k, 3 * math.pi / k)
    assert "crest spacings: " + ", ".join([f"{along[0]:.2f}"] * 5) + " m" in said
    assert f"at {22 / 3.6:.2f} m/s" in said  # x' = 22/3.6 on a level start: |c'(0)| = 1
    assert "berm" not in said


def test_show_measures_the_paper_torus() -> None:
    said = show("paper")
    assert said.count("bank 90.0 degrees at the apex") == 2  # the tube's wall is vertical there
    assert "start: phi = 0" in said and "m/s" in said

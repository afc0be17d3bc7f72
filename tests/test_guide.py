"""The pumping guide (pumptrack.guide): stretches between the track's features, read off runs
whose pumping is known by construction, and written by a solve."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from pumptrack import guide, layout, solve, tracks
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.features import measure

A_L, L0 = 0.1, 0.45  # link amplitude and middle [m]


def _run(track: tracks.Track, sign: float, s_end: float, n: int = 2001):
    """A run at constant s' whose link follows the height: sign = -1 shortens it while the
    bike climbs (compress up each face, extend down each back), +1 the reverse."""
    s = np.linspace(0.0, s_end, n)
    t = np.linspace(0.0, 3.0, n)
    z = track.jet(s, 1)[:, layout.jet_c(0, 2)]
    dz = track.jet(s, 1)[:, layout.jet_c(1, 2)] * (s_end / 3.0)
    mid, half = (z.max() + z.min()) / 2, (z.max() - z.min()) / 2
    x = np.zeros((n, layout.N_STATE))
    x[:, layout.STATE.index("s")] = s
    x[:, layout.STATE.index("ds")] = s_end / 3.0
    x[:, layout.STATE_L] = L0 + sign * A_L * (z - mid) / half
    x[:, layout.STATE.index("dl")] = sign * A_L * dz / half
    push = 100.0 + np.arange(n, dtype=float)  # increasing: the largest is a stretch's last
    return guide.guide(track, t, x, push, -push, np.full(n, 5.0))


@pytest.mark.parametrize("sign, climb, descend", [(-1.0, "compress", "extend"),
                                                  (1.0, "extend", "compress")])  # fmt: skip
def test_the_phase_between_trough_and_crest_is_the_constructed_one(sign, climb, descend):
    track = tracks.load("rollers")
    g = _run(track, sign, track.extent)
    habits = g.as_dict()["habits"]
    assert habits["trough -> crest"] == {climb: 5}
    assert habits["crest -> trough"] == {descend: 5}
    inner = [r for r in g.stretches if guide.START not in r.kinds and guide.END not in r.kinds]
    for r in inner:  # trough to crest: the link's whole range, 2 A_L (the height's range)
        assert r.l_to_m - r.l_from_m == pytest.approx(
            sign * 2 * A_L * (1 if r.kinds == "trough -> crest" else -1), abs=2e-3
        )
        assert r.do == f"{r.main} {r.l_to_m - r.l_from_m:+.2f} m"


def test_stretches_tile_the_run_and_end_at_the_measured_features():
    track = tracks.load("rollers")
    g = _run(track, -1.0, track.extent * 0.9)
    rows = g.stretches
    assert rows[0].from_m == pytest.approx(0.0) and rows[0].start == guide.START
    assert rows[-1].end == guide.END
    assert rows[-1].to_m == pytest.approx(float(arc_length(track).metres(track.extent * 0.9)))
    for a, b in zip(rows, rows[1:], strict=False):
        assert a.to_m == b.from_m and a.end == b.start
    places = {f.label: f.m for f in measure(track).features()}
    for r in rows[1:]:
        assert r.from_m == pytest.approx(places[r.start])
    # the push is an increasing ramp in time: each stretch's largest is at its end, and the
    # power (its negative) of largest magnitude there too
    assert [r.push_N for r in rows] == sorted(r.push_N for r in rows)
    assert all(r.power_W == -r.push_N for r in rows)


def test_laps_repeat_the_features_of_a_closed_track():
    track = tracks.load("oval")
    g = _run(track, -1.0, 1.5 * track.extent, n=6001)
    lap_m = arc_length(track).lap_m
    second = [r for r in g.stretches if r.lap == 2]
    first = {r.start: r.from_m for r in g.stretches if r.lap == 1}
    assert second and {r.lap for r in g.stretches} == {1, 2}
    for r in second:
        if r.start in first:
            assert r.from_m == pytest.approx(first[r.start] + lap_m, abs=1e-9)


@pytest.mark.slow
def test_a_solve_writes_the_guide(tmp_path: Path):
    out = tmp_path / "rollers"
    assert solve.main(["--track", "rollers", "--quiet", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    with (out / "guide.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(summary["guide"]["stretches"]) > 5
    assert list(rows[0]) == list(summary["guide"]["columns"])
    report = (out / "report.md").read_text()
    assert "## The pumping guide" in report and "![guide](guide.png)" in report
    assert (out / "guide.png").stat().st_size > 10_000
    # the optimum on the rollers compresses up each face and extends down each back
    habits = summary["guide"]["habits"]
    assert max(habits["crest -> trough"], key=habits["crest -> trough"].get) == "extend"
    assert max(habits["trough -> crest"], key=habits["trough -> crest"].get) == "compress"


def test_the_papers_report_has_the_guide(solved: Path):
    """The paper's scenario writes its own report sections; the guide's is there too, with
    one table row per stretch of summary.json."""
    report = (solved / "report.md").read_text()
    summary = json.loads((solved / "summary.json").read_text())
    assert "## The pumping guide" in report
    section = report.split("## The pumping guide")[1].split("\n## ")[0]
    rows = [line for line in section.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) - sum(1 for line in rows if line.startswith("| from")) == len(
        summary["guide"]["stretches"]
    )


def test_a_phase_broken_by_a_hold_or_a_twitch_is_one():
    """compress, hold, compress reads as one compress; a 5 mm twitch inside an extend leaves
    one extend, of the extending steps' change."""
    l = np.array([0.50, 0.45, 0.40, 0.40, 0.40, 0.35, 0.36, 0.365, 0.37, 0.372, 0.45])
    m = np.arange(l.size, dtype=float)
    rate = np.diff(l, append=l[-1]) * 10  # per 0.1 s: the phase of each step
    runs = guide._runs(m, l, guide.phases(rate), 0, 5)
    assert runs == [("compress", pytest.approx(-0.15))]
    twitch = np.array([0.30, 0.35, 0.40, 0.395, 0.45, 0.50])  # each extend's own change
    assert guide._runs(m, twitch, guide.phases(np.diff(twitch, append=0.5) * 20), 0, 5) == [
        ("extend", pytest.approx(0.10 + 0.105))
    ]


def test_habits_leave_out_the_runs_ends_even_when_a_feature_is_at_the_start():
    """The oval's start is its trough 1 and berm 1's apex (s = 0): the first stretch starts at
    "start & trough 1 & berm 1 apex", and the habits still count only feature to feature."""
    track = tracks.load("oval")
    g = _run(track, -1.0, track.extent, n=6001)
    assert g.stretches[0].start.startswith("start & ")
    assert not any(guide.START in k or guide.END in k for k in g.as_dict()["habits"])

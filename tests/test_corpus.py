"""The track corpus (tests/data/corpus.py): the same seed writes the same bytes, its families
are there in their numbers with their numbers in the issue's ranges, and every file loads and
measures (pumptrack.tracks.features) as drawn; the corpus runner (bench/corpus_bench.py) tells
a solved run from a failed one without crashing."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from bench import corpus_bench
from bench.markdown import corpus_section
from bench.plan import plan_for
from pumptrack import tracks
from pumptrack.tracks.features import measure
from tests.data.corpus import (
    BANK_DEG,
    DOWNHILL_PERCENT,
    FAMILIES,
    HEIGHT_M,
    RADIUS_M,
    SEED,
    CorpusTrack,
    corpus,
    write_corpus,
)

#: The issue's bar: a drawn number, measured on its track, to 1 %.
REL = 0.01


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_the_same_seed_writes_the_same_bytes(tmp_path):
    a, b = write_corpus(tmp_path / "a"), write_corpus(tmp_path / "b")
    assert [t.name for t in a] == [t.name for t in b] and len(a) >= 30
    assert _files(tmp_path / "a") == _files(tmp_path / "b")
    loops = sum(t.closed for t in a)
    assert len(_files(tmp_path / "a")) == len(a) + loops  # a loop's samples CSV beside it
    other = corpus(tmp_path / "c", SEED + 1)
    assert [t.parameters for t in other] != [t.parameters for t in a]


def test_families_in_their_numbers_and_ranges(tmp_path):
    drawn = corpus(tmp_path)
    assert len({t.name for t in drawn}) == len(drawn)
    for family, f in FAMILIES.items():
        mine = [t for t in drawn if t.family == family]
        assert len(mine) == f.count >= 3, family
        assert all(t.template == f.template and t.closed == f.closed for t in mine)
    assert {t.berms for t in drawn if t.closed} == {2, 3, 4}
    for t in drawn:
        assert t.planar == (not t.closed)  # jumps on the open straights only
        assert all(HEIGHT_M[0] <= h <= HEIGHT_M[1] for h in t.heights_m), t.name
        p = t.parameters
        if t.closed:
            assert RADIUS_M[0] <= p["radius"] <= RADIUS_M[1], t.name
            assert BANK_DEG[0] <= p["bank"] <= BANK_DEG[1], t.name
            assert p["straight"] >= p["rollers"] * p["roller_spacing"], t.name
        else:
            grade = float(p["grade"])
            downhill = DOWNHILL_PERCENT[0] <= grade <= DOWNHILL_PERCENT[1]
            assert downhill if t.family == "downhill" else grade == 0.0, t.name
            assert (len(t.heights_m) == 2) == (t.family == "doubles"), t.name


def _lap(t: CorpusTrack) -> float:
    """A loop's lap from its numbers: N straights and N berms (arc and two half-transitions)."""
    p, n = t.parameters, t.berms
    return n * (float(p["straight"]) + 2 * math.pi / n * float(p["radius"])
                + float(p["transition"]))  # fmt: skip


def _heights(t: CorpusTrack) -> list[float]:
    """Each roller's crest above the mean of the lowest points either side, from the rollers
    template's closed form without its smoothing (an independent account of its file): on a
    grade the troughs slide downhill of the joints, so a roller stands a little over its H."""
    p = t.parameters
    h = np.array(t.heights_m)
    d = np.array([float(x) for x in str(p["spacings"]).split(",")])
    lead, grade = float(p["lead"]), float(p["grade"]) / 100
    joints = lead + np.concatenate([[0.0], np.cumsum(d)])
    x = np.linspace(0.0, 2 * lead + d.sum(), 400_001)
    k = np.clip(np.searchsorted(joints, x, side="right") - 1, 0, len(d) - 1)
    on = (x >= joints[0]) & (x <= joints[-1])
    z = np.where(on, h[k] / 2 * (1 - np.cos(2 * np.pi * (x - joints[k]) / d[k])), 0.0) + grade * x
    crests = [int(np.argmax(np.where((x > a) & (x < b), z, -np.inf)))
              for a, b in zip(joints, joints[1:], strict=False)]  # fmt: skip
    edges = [0, *crests, len(x) - 1]
    out = []
    for i, c in enumerate(crests):
        sides = []
        for a, b in ((edges[i], c), (c, edges[i + 2])):
            low = a + int(np.argmin(z[a : b + 1]))
            if a < low < b:  # a trough, not the end of the straight
                sides.append(z[low])
        out.append(float(z[c] - np.mean(sides)))
    return out


_TRACKS = corpus(Path("corpus"))


@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> dict[str, CorpusTrack]:
    return {t.name: t for t in write_corpus(tmp_path_factory.mktemp("corpus"))}


@pytest.mark.slow  # a loop's Fourier fit takes seconds; a straight derives and compiles its jet
@pytest.mark.parametrize("name", [t.name for t in _TRACKS])
def test_every_track_loads_and_measures_as_drawn(written, name):
    t = written[name]
    geometry = measure(tracks.load(str(t.path)))
    assert geometry.closed == t.closed
    if t.closed:
        p = t.parameters
        assert geometry.length_m == pytest.approx(_lap(t), rel=REL)
        assert [b.turn_deg for b in geometry.berms] == pytest.approx([360 / t.berms] * t.berms,
                                                                     rel=REL)  # fmt: skip
        for berm in geometry.berms:
            assert berm.radius_m == pytest.approx(p["radius"], rel=REL)
            assert berm.bank_deg == pytest.approx(p["bank"], rel=REL)
        heights = t.heights_m * t.berms
    else:
        assert not geometry.berms
        heights = _heights(t)
        if t.family != "downhill":
            assert heights == pytest.approx(t.heights_m, rel=1e-9)  # level: crest above joints
    assert [r.height_m for r in geometry.rollers] == pytest.approx(heights, rel=REL)


@pytest.mark.slow  # solves: two corpus loops' distance problems, realistic and ideal
def test_the_runner_tells_solved_from_failed(tmp_path):
    plan = plan_for(False, 1)
    short = ("--T", "0.3")  # the table's rows and verdicts, not the corpus' horizons
    r = {"corpus": corpus_bench.corpus_bench(plan, tmp_path / "a", 2, ("distance",), short)}
    rows = r["corpus"]["rows"]
    assert [(x["track"], x["objective"]) for x in rows] == [(t.name, "distance")
                                                            for t in _TRACKS[:2]]  # fmt: skip
    for x in rows:
        for model in ("realistic", "ideal"):
            run = x[model]
            assert run["verdict"] == "solved" and run["exit"] == 0, run
            assert run["iterations"] > 0 and run["solve_seconds"] > 0
        assert x["ratio"] == x["realistic"]["figure"] / x["ideal"]["figure"] > 0
    assert r["corpus"]["totals"]["all"]["realistic"]["solved_percent"] == 100
    assert not r["corpus"]["full"]
    text = "\n".join(corpus_section(r))
    assert text.count(f"| distance | {_TRACKS[0].name} | solved |") == 1 and "a subset" in text
    failed = corpus_bench.corpus_bench(plan, tmp_path / "b", 1, ("distance",),
                                       (*short, "--max-iter", "1"))  # fmt: skip
    run = failed["rows"][0]["realistic"]
    assert run["exit"] == 1 and run["verdict"] == "answer"
    assert run["solver_status"] == "Maximum_Iterations_Exceeded" in run["why"]
    assert failed["totals"]["distance"]["realistic"]["answer"] == 1

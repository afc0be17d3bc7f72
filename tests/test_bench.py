"""The benchmark's plumbing: it runs on tiny sizes and writes well-formed results, its floor
counts what a call executes, its track file is a user's file, and the full run's comparison with
the previous run formats. No wall-clock value is asserted."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
import tomllib
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest

from bench.dynamics_speed import operation_counts
from bench.floor import executed_parts, floor_macros, summed_ops
from bench.markdown import markdown
from bench.notes import notes
from bench.ocp_solves import versus_previous
from bench.plan import OTHER_TRACKS, plan_for
from bench.previous import PREVIOUS_RUN
from bench.targets import targets
from bench.tracks_bench import USER_TRACK_NAME, user_track_file
from pumptrack import figures, native, tracks
from pumptrack.scenarios.registry import for_track
from pumptrack.sources import BUILTIN_TRACKS
from pumptrack.tracks import spec_of

#: The figures a solve of the paper's problem draws (the generic ones and the paper's own).
PAPER_FIGURES = len(figures.figures_for(for_track(tracks.load("paper"))))

REPO = Path(__file__).resolve().parents[1]
SECTIONS = (
    "machine", "plan", "ocp", "dynamics", "floor", "pipeline", "tracks", "limits", "figures",
    "sweep", "objectives", "jumps", "hard", "targets", "notes",
)  # fmt: skip
OCP_CONTENDERS = ("native", "native_lbfgs", "sx_vm", "mx_vm", "jit-O1")
#: stats whose median must be strictly positive (the others may be 0, e.g. no Hessian calls)
POSITIVE = (
    "setup_s",
    "solve_s",
    "nlp_eval_s",
    "ipopt_s",
    "iterations",
    "ns_per_point",
    "total_s",
    "load_s",
)
#: the issue-9 targets the benchmark adds to issue 6's eight
TRACK_TARGETS = (
    "a new track's first run",
    "a cached track adds",
    "paper's native solve",
    "paper's OCP unchanged",
)


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The folder written by ``python -m bench --quick`` (minutes: the tests using it are slow)."""
    if native.library() is None:
        pytest.skip("needs the native library")
    folder = tmp_path_factory.mktemp("bench")
    subprocess.run(
        [sys.executable, "-m", "bench", "--quick", "--out", str(folder)],
        cwd=REPO,
        check=True,
        capture_output=True,
    )
    return folder


@pytest.fixture(scope="module")
def results(out: Path) -> dict:
    """The parsed results.json."""
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def stats(node: object, path: str = "") -> Iterator[tuple[str, dict]]:
    """Every {median, min, max, n} dict in the results, with where it is."""
    if isinstance(node, dict):
        if {"median", "min", "max", "n"} <= node.keys():
            yield path, node
            return
        for key, value in node.items():
            yield from stats(value, f"{path}/{key}")
    elif isinstance(node, list):
        for i, value in enumerate(node):
            yield from stats(value, f"{path}/{i}")


@pytest.mark.slow
def test_sections_and_contenders(results: dict) -> None:
    assert set(SECTIONS) <= results.keys()
    figures = results["figures"]
    assert {"figures", "no_figures"} <= figures.keys() and figures["ratio"] > 0
    assert len(figures["figures_written"]) == PAPER_FIGURES and figures["ride_html_bytes"] > 1e6
    assert set(OCP_CONTENDERS) <= results["ocp"]["contenders"].keys()
    assert {"native", "numpy", "casadi_map"} <= results["dynamics"]["contenders"].keys()
    assert {"rhs", "rhs_jac"} <= results["floor"].keys()
    assert {"cffi_build", "solve_cold", "solve_warm", "derive"} <= results["pipeline"].keys()
    assert {"first_use", "ocp"} <= results["tracks"].keys()
    assert results["machine"]["cpu"] and results["machine"]["cores"] >= 1
    assert results["plan"]["track"] == results["dynamics"]["track"] == "paper"


@pytest.mark.slow
def test_limits_cost_distance_and_time_is_compared(results: dict) -> None:
    """Benchmark 6: every case solves; a limit or a loss never improves the objective (a
    minimum), though s(T) alone may rise a little on a short horizon."""
    cases = results["limits"]
    assert {"free", "max_power", "no_lift_off", "grip", "losses", "all"} <= cases.keys()
    assert all(c["success"] for c in cases.values())
    assert cases["free"]["vs_free"] == 1.0
    for name, c in cases.items():
        assert c["objective"] >= cases["free"]["objective"] - 1e-9, name
        assert c["vs_free"] > 0


@pytest.mark.slow
def test_stats_are_finite_ordered_and_positive(results: dict) -> None:
    found = list(stats(results))
    assert len(found) > 50
    for path, s in found:
        values = (s["median"], s["min"], s["max"])
        assert all(math.isfinite(v) and v >= 0 for v in values), path
        assert s["min"] <= s["median"] <= s["max"], path
        assert s["n"] == results["plan"]["repeats"], path
        if path.rsplit("/", 1)[-1] in POSITIVE:
            assert s["median"] > 0, path


@pytest.mark.slow
def test_ocp_contenders_agree(results: dict) -> None:
    for name, c in results["ocp"]["contenders"].items():
        assert c["success"] and c["same_objective"], name
        assert c["speedup"]["solve_s"] > 0, name
    assert results["ocp"]["contenders"]["jit-O1"]["compile_s"]["median"] > 0
    assert "skipped" in results["ocp"]["previous_run"]  # --quick is not the paper's full OCP


@pytest.mark.slow
def test_floor_counts_the_jet_and_the_kernel(results: dict) -> None:
    ops = operation_counts()
    for kernel, order in (("rhs", 2), ("rhs_jac", 3)):
        f = results["floor"][kernel]
        assert [name for name, _ in f["parts"]] == [f"jet_paper_o{order}", kernel]
        assert f["ops"]["total"] == sum(ops[name]["total"] for name, _ in f["parts"])
        assert f["arithmetic_ops"] == sum(
            f["floor_macros"][k] for k in ("FLOOR_ADD", "FLOOR_MUL", "FLOOR_DIV")
        )
        assert f["sin_cos_calls"] == 2 * f["floor_macros"]["FLOOR_SINCOS"] > 0
        assert f["ratio"] > 0 and f["track"] == "paper"


@pytest.mark.slow
def test_tracks_first_use_and_other_tracks(results: dict) -> None:
    first = results["tracks"]["first_use"]
    assert first["user_track"]["name"] == USER_TRACK_NAME
    for key in ("first_use", "cached", "builtin"):
        assert {"load_s", "first_eval_s", "total_s", "wall_s"} <= first[key].keys(), key
    assert math.isfinite(first["cached_adds_s"])
    assert set(results["tracks"]["ocp"]) == set(OTHER_TRACKS)
    for name, t in results["tracks"]["ocp"].items():
        assert t["success"] and t["iterations"]["median"] > 0, name
        assert t["N"] == round(t["T"] / 0.01), name


@pytest.mark.slow
def test_objectives_and_solvers(results: dict) -> None:
    """--quick: the paper's distance and min-time problems, each with both solvers and IPOPT's
    make_constraint, at the same optimum; the other tracks are the full run's."""
    problems = results["objectives"]["problems"]
    assert set(problems) == {
        f"paper/{o}/{s}" for o in ("distance", "min-time") for s in ("ipopt", "fatrop")
    } | {f"paper/{o}/ipopt/make_constraint" for o in ("distance", "min-time")}
    for key, p in problems.items():
        assert p["success"] and p["max_defect"] <= 1e-8, key
        assert p["N"] == 20 and p["iterations"]["median"] > 0, key
    pairs = results["objectives"]["pairs"]
    assert set(pairs) == {"paper/distance", "paper/min-time"}
    assert all(p["same_optimum"] for p in pairs.values())
    lap = problems["paper/min-time/ipopt"]
    assert lap["objective_value"] == pytest.approx(lap["T"], rel=1e-12)


@pytest.mark.slow
def test_targets(results: dict) -> None:
    rows = results["targets"]
    assert len(rows) == 22  # 20, and benchmark 11's two min-time ratios (--quick: no periodic)
    for name in ("rollers: realistic / ideal min-time", "oval: realistic / ideal min-time"):
        assert sum(t["target"].startswith(name) for t in rows) == 1, name
    figures = [t for t in rows if t["target"].startswith("warm end-to-end solve with all figures")]
    assert len(figures) == 1 and "--no-figures" in figures[0]["measured"]
    assert {t["status"] for t in rows} <= {"met", "missed", "skipped"}
    for prefix in (*TRACK_TARGETS, "sweep: 2 workers", "sweep: per-point overhead"):
        assert sum(t["target"].startswith(prefix) for t in rows) == 1, prefix
    skipped = [t["target"] for t in rows if t["status"] == "skipped"]
    assert sum(t.startswith("paper's") for t in skipped) == 2
    assert sum(t.startswith("min-time on the") and "paper" not in t for t in skipped) == 2


@pytest.mark.slow
def test_the_hard_problems_and_their_twins(results: dict) -> None:
    """Benchmark 11 in --quick: realistic and ideal min-time on the rollers and the oval on
    60 intervals, each pair's ratio from its medians; the periodic lap and its twin left out."""
    hard = results["hard"]
    tracks_ = ("rollers", "oval")
    assert set(hard["problems"]) == {f"{t}/{m}" for t in tracks_ for m in ("ideal", "realistic")}
    for key, p in hard["problems"].items():
        assert p["N"] == 60 and p["iterations"]["median"] > 0, key
        assert p["model"] == key.split("/")[1], key
    for t in tracks_:
        q = hard["ratios"][f"{t}: realistic / ideal min-time"]
        times = [hard["problems"][f"{t}/{m}"]["total_s"]["median"] for m in ("realistic", "ideal")]
        assert q["ratio"] == pytest.approx(times[0] / times[1]) and q["limit"] == 3.0
    assert len(hard["ratios"]) == 2


@pytest.mark.slow
def test_the_figures_benchmark_stands_alone(results: dict) -> None:
    """``--only figures``: its table, target and notes from its section alone."""
    alone = {key: results[key] for key in ("machine", "plan", "figures")}
    rows = targets(alone)
    assert [t["target"] for t in rows] == ["warm end-to-end solve with all figures <= 2 s"]
    alone["targets"], alone["notes"] = rows, notes(alone)
    assert len(alone["notes"]) == 1 and "--no-figures" in alone["notes"][0]
    text = markdown(alone)
    assert f"all {PAPER_FIGURES} figures (PNG)" in text and "ride.html" in text
    assert "OCP N=" not in text


@pytest.mark.slow
def test_sweep_throughput_and_warm_starts(results: dict) -> None:
    s = results["sweep"]
    expected = {"in_process", "ceiling", "workers_1", "workers_2", "warm_m_r", "warm_l_max"}
    assert set(s["contenders"]) == expected and s["points"] == 4
    assert 0 < s["contenders"]["ceiling"]["ceiling"]["median"] <= 2.5
    for name in expected - {"in_process", "ceiling"}:
        c = s["contenders"][name]
        assert c["points_per_s"]["median"] > 0 and c["iterations"]["median"] > 0, name
        assert 0 < c["in_flight"]["median"] <= (2 if name == "workers_2" else 1) + 1e-9, name
    assert s["speedup_2_workers"] > 0 and math.isfinite(s["overhead"])


@pytest.mark.slow
def test_markdown_holds_the_tables(out: Path, results: dict) -> None:
    text = (out / "results.md").read_text(encoding="utf-8")
    assert results["machine"]["cpu"] in text and "CasADi" in text
    assert USER_TRACK_NAME in text and "rollers" in text
    rows = [line for line in text.splitlines() if line.startswith("|")]
    assert "| --- |" in text and len(rows) > 30
    assert all(line.endswith("|") for line in rows)


@pytest.mark.slow
def test_full_run_comparison_with_the_previous_run(results: dict) -> None:
    """The full run's previous-run comparison, targets, notes and table, on the quick figures."""
    r = copy.deepcopy(results)
    plan = replace(plan_for(True, 1), reference=True)
    prev = PREVIOUS_RUN
    samples = {
        k: {"iterations": [prev["iterations"][k]] * 2, "objective": [prev["objective"]] * 2}
        for k in r["ocp"]["contenders"]
    }
    r["ocp"]["previous_run"] = versus_previous(plan, r["ocp"]["contenders"], samples)
    p = r["ocp"]["previous_run"]
    assert p["same_iterations"] and p["same_objective"] and p["objective_rel_diff"] == 0
    assert p["native_solve_ratio"] == pytest.approx(
        r["ocp"]["contenders"]["native"]["solve_s"]["median"] / prev["native_solve_s"]["median"]
    )
    r["targets"] = targets(r)
    by_name = {t["target"]: t for t in r["targets"]}
    unchanged = next(t for name, t in by_name.items() if name.startswith("paper's OCP unchanged"))
    assert unchanged["status"] == "met"
    ratio = next(t for name, t in by_name.items() if name.startswith("paper's native solve"))
    assert ratio["status"] in ("met", "missed") and "not within one run" in ratio["measured"]
    r["notes"] = notes(r)
    assert any("across two runs" in n for n in r["notes"])
    assert "against the previous run" in markdown(r)

    samples["native"]["iterations"] = [26, 25]
    changed = versus_previous(plan, r["ocp"]["contenders"], samples)
    assert not changed["same_iterations"] and changed["iterations"]["native"] == [25, 26]


def test_bench_is_not_installed() -> None:
    """bench/ is a repository tool like derive/: setuptools' explicit package list leaves it
    out of the wheel (neither a top-level bench nor pumptrack.bench)."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    packages = config["tool"]["setuptools"]["packages"]
    assert isinstance(packages, list), "packages are discovered: check bench/ stays out"
    assert [p for p in packages if "bench" in p.split(".")] == []


def test_user_track_file_is_a_renamed_copy(tmp_path: Path) -> None:
    path = user_track_file(tmp_path)
    spec = spec_of(str(path))
    assert spec.name == USER_TRACK_NAME and not spec.source.startswith("builtin:")
    original = (BUILTIN_TRACKS / "oval.toml").read_text(encoding="utf-8").splitlines()
    copied = path.read_text(encoding="utf-8").splitlines()
    assert [a for a, b in zip(original, copied, strict=True) if a != b] == ['name = "oval"']


def test_user_track_file_needs_the_name_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    builtin = tmp_path / "builtin"
    builtin.mkdir()
    (builtin / "odd.toml").write_text('name = "other"\n', encoding="utf-8")
    monkeypatch.setattr("bench.tracks_bench.BUILTIN_TRACKS", builtin)
    with pytest.raises(ValueError, match="rename"):
        user_track_file(tmp_path, builtin="odd")


def test_executed_parts_follow_the_rider_composition() -> None:
    ops = operation_counts()
    assert executed_parts("rhs_jac", "paper", ops) == ["jet_paper_o3", "rhs_jac"]
    assert executed_parts("sdd_hess", "paper", ops) == ["jet_paper_o4", "sdd_hess"]
    banked = executed_parts("rhs", "oval", ops)
    assert banked == [
        "jet_oval_o2",
        "normalise_jet",
        "upright_jet",
        "normalise_jet",
        "banked_jet",
        "rhs",
    ]
    twice = summed_ops(banked, ops)
    assert twice["total"] == sum(ops[k]["total"] for k in banked)
    with pytest.raises(ValueError, match="no kernel"):
        executed_parts("rhs_jac", "nowhere", ops)


def test_floor_macros_pair_sin_with_cos() -> None:
    macros = floor_macros(
        {
            "ADD": 3,
            "SUB": 1,
            "NEG": 1,
            "MUL": 4,
            "POW": 2,
            "DIV": 1,
            "SIN": 2,
            "COS": 2,
            "total": 16,
        }
    )
    assert macros == {"FLOOR_SINCOS": 2, "FLOOR_ADD": 5, "FLOOR_MUL": 6, "FLOOR_DIV": 1}
    with pytest.raises(ValueError, match="pairs sin"):
        floor_macros({"SIN": 1, "total": 1})
    with pytest.raises(ValueError, match="no operation class"):
        floor_macros({"ABS": 1, "total": 1})

"""The sweep's parts without a cluster: the sweep file and its one-line errors, the points and
their ids, the Latin hypercube, the durable store, warm-start chains, one point's task against a
direct solve, the progress bar, the plot, and the native library built once under concurrency."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pyarrow.parquet as pq
import pytest

from pumptrack import ocp
from pumptrack.figure_kit import STYLE
from pumptrack.problem import OcpSettings
from pumptrack.sweep import plot, spec, units, warm
from pumptrack.sweep.__main__ import main
from pumptrack.sweep.points import resolve, sample_rows, settings_of
from pumptrack.sweep.progress import Progress
from pumptrack.sweep.spec import SweepError
from pumptrack.sweep.store import Store
from pumptrack.sweep.task import flatten, solve_point, summary_row
from tests import figure_checks
from tests.conftest import needs_native

REPO = Path(__file__).resolve().parents[1]


def write(tmp_path: Path, text: str, name: str = "s.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_grid_lists_ranges_params_and_elements(tmp_path: Path) -> None:
    path = write(tmp_path, """
[base]
T = 1.0
[grid]
params.m_r = {start = 60, stop = 80, num = 3}
param.R = [4.0, 4.5]
"l_bounds[1]" = [0.5]
""")
    sweep = spec.read(path)
    assert sweep.varied == ("m_r", "param.R", "l_bounds[1]")
    points = resolve(sweep)
    assert len(points) == 6 and [p.index for p in points] == list(range(6))
    first = settings_of(points[0].opts)
    default = OcpSettings()
    assert first.params.m_r == 60.0 and first.track.parameters["R"] == 4.0 and first.T == 1.0
    # the upper bound is the grid's, the lower one the track's default
    assert first.l_bounds == (default.l_bounds[0], 0.5)
    assert [p.varied["m_r"] for p in points] == [60.0, 60.0, 70.0, 70.0, 80.0, 80.0]
    assert len({p.id for p in points}) == 6


def test_point_ids_are_stable_and_follow_the_problem(tmp_path: Path) -> None:
    a = resolve(spec.read(write(tmp_path, "[grid]\nm_r = [60, 70]\nT = [1.0, 2.0]\n", "a.toml")))
    b = resolve(spec.read(write(tmp_path, "[grid]\nT = [2.0, 1.0]\nm_r = [70.0, 60]\n", "b.toml")))
    assert {p.id for p in a} == {p.id for p in b}  # same problems, other order and spelling
    c = resolve(spec.read(write(tmp_path, "[base]\nh = 0.02\n[grid]\nm_r = [60, 70]\nT = [1.0, "
                                          "2.0]\n", "c.toml")))  # fmt: skip
    assert not {p.id for p in a} & {p.id for p in c}


def test_latin_hypercube_is_seeded_stratified_and_combined_with_the_grid(tmp_path: Path) -> None:
    text = """
[grid]
T = [1.0, 2.0]
[sample]
n = 8
seed = 3
[sample.ranges]
m_r = [60.0, 100.0]
param.R = [3.5, 5.0]
"""
    sweep = spec.read(write(tmp_path, text))
    rows = sample_rows(sweep)
    assert rows == sample_rows(spec.read(write(tmp_path, text, "again.toml")))
    assert rows != sample_rows(spec.read(write(tmp_path, text.replace("seed = 3", "seed = 4"),
                                               "other.toml")))  # fmt: skip
    for name, lo, hi in (("m_r", 60.0, 100.0), ("param.R", 3.5, 5.0)):
        strata = sorted(int((r[name] - lo) / (hi - lo) * 8) for r in rows)
        assert strata == list(range(8))  # one point in each eighth of every range
    points = resolve(sweep)
    assert len(points) == 16 and {p.varied["T"] for p in points} == {1.0, 2.0}


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[base]\nT = 'long'\n[grid]\nm_r = [60]", "[base]: key 'T' must be a number [s], got the "
                                                   "text 'long'"),
        ("[base]\nhorizon = 3\n[grid]\nm_r = [60]", "[base]: unknown key 'horizon'"),
        ("[base]\nout = 'x'\n[grid]\nm_r = [60]", "[base]: 'out' is not a setting"),
        ("[grid]\nT = [1.0, 'x']", "[grid]: key 'T' must be a number [s], got the text 'x'"),
        ("[grid]\nT = []", "'T' must be a non-empty list"),
        ("[grid]\nT = [1.0, 1.0]", "'T' lists a value twice"),
        ("[grid]\ntrack = {start = 1, stop = 2, num = 2}", "'track' is not a number setting"),
        ("[grid]\n'l_bounds[2]' = [0.5]", "l_bounds has no element 2"),
        ("[grid]\nT = [1.005]", "point 0 (T = 1.005): T = 1.005 s is not a whole multiple of h"),
        ("[grid]\nparam.nope = [1.0]", "point 0 (param.nope = 1.0): builtin:paper: no parameter"),
        ("[grid]\nT = [1, 1.0]", "points 0 (T = 1) and 1 (T = 1.0) are the same problem"),
        ("[base]\nm_r = 70\n[grid]\nm_r = [60]", "'m_r' is both fixed in [base] and varied"),
        ("[base]\nT = 1.0", "nothing to sweep"),
        ("[sample]\nn = 0\n[sample.ranges]\nm_r = [1, 2]", "n must be a whole number"),
        ("[sample]\nn = 2\n[sample.ranges]\nm_r = [2, 1]", "'m_r' must be [low, high]"),
    ],
)
def test_bad_sweep_files_are_one_line_and_exit_2(tmp_path, text, message, capsys) -> None:
    path = write(tmp_path, text)
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert message in err and err.startswith("error: ") and err.count("\n") == 1, err
    assert not out.exists()  # nothing submitted, nothing written


def test_warm_start_axis_is_checked(tmp_path: Path, capsys) -> None:
    path = write(tmp_path, "[grid]\nT = [1.0, 2.0]\nm_r = [60, 70]\n")
    for axis, message in (("T", "another number of intervals"), ("q", "not a [grid] axis")):
        assert main([str(path), "--out", str(tmp_path / "o"), "--warm-start", axis]) == 2
        assert message in capsys.readouterr().err


def _row(point, objective: float) -> dict:
    return {"success": True, "status": "Solve_Succeeded", "objective": objective,
            "ipopt_iterations": 9, "warm_from": None}  # fmt: skip


def test_store_is_exactly_once_and_refuses_another_sweep(tmp_path: Path, capsys) -> None:
    path = write(tmp_path, "[base]\nT = 1.0\n[grid]\nm_r = [60, 70, 80]\n")
    sweep = spec.read(path)
    points = resolve(sweep)
    out = tmp_path / "out"
    store = Store(out, sweep, points)
    store.open()
    store.begin({"scheduler": None})
    with pytest.raises(SweepError, match="another sweep is writing"):
        Store(out, sweep, points).begin({"scheduler": None})
    store.put(points[2], _row(points[2], -3.0), None)
    store.put(points[0], _row(points[0], -1.0), "t,phi\n0,0\n")
    store.put(points[0], _row(points[0], -1.0), "t,phi\n0,0\n")  # again: the same file
    (out / "points" / f".{points[1].id}.json.123.tmp").write_text('{"id": "half')  # a torn write
    store.finish({"done": 2})
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["id"] for r in rows] == [points[0].id, points[2].id]  # design order, each once
    assert rows[0]["m_r"] == 60 and rows[0]["trajectory"] == f"trajectories/{points[0].id}.csv"
    assert (out / rows[0]["trajectory"]).read_text() == "t,phi\n0,0\n"
    record = json.loads((out / "sweep.json").read_text())
    assert record["sweep_text"] == path.read_text() and record["stored"] == 2
    assert record["runs"][0]["end"] and record["runs"][0]["done"] == 2
    # a different sweep file into the same folder is refused, before any cluster starts
    other = write(tmp_path, "[base]\nT = 1.0\n[grid]\nm_r = [60, 75]\n", "other.toml")
    assert main([str(other), "--out", str(out)]) == 2
    assert "belongs to another sweep" in capsys.readouterr().err
    (tmp_path / "results").mkdir()
    (tmp_path / "results" / "summary.json").write_text("{}")
    assert main([str(path), "--out", str(tmp_path / "results")]) == 2
    assert "is not a sweep's folder" in capsys.readouterr().err


def test_flatten_names_every_scalar() -> None:
    flat = flatten({"a": {"b": [1, 2.5], "c": None}, "d": "x", "e": [{"f": True}]})
    assert flat == {"a.b[0]": 1, "a.b[1]": 2.5, "a.c": None, "d": "x", "e[0].f": True}


def test_warm_chains_follow_the_axis_and_keep_workers_busy(tmp_path: Path) -> None:
    sweep = spec.read(write(tmp_path, "[grid]\nm_r = [60, 65, 70, 75, 80, 85]\nm_b = [10, 20]\n"))
    points = resolve(sweep)
    plan = warm.chains(sweep, points, "m_r", workers=2)
    assert len(plan.heads) == 2 and all(p.varied["m_r"] == 60 for p in plan.heads)
    for a, b in ((p, plan.after[p.id]) for p in points if p.id in plan.after):
        assert b.varied["m_b"] == a.varied["m_b"] and b.grid_index[0] == a.grid_index[0] + 1
    plan = warm.chains(sweep, points, "m_r", workers=4)  # each line split in two
    assert len(plan.heads) == 4 and len(plan.after) == len(points) - 4
    done = {points[4].id}  # m_r = 70, m_b = 10 stored before: its line breaks there
    plan = warm.chains(sweep, [p for p in points if p.id not in done], "m_r", workers=1)
    assert len(plan.heads) == 3 and points[2].id not in plan.after


@needs_native
def test_one_point_equals_a_direct_solve_and_warm_starts_from_a_neighbour(tmp_path) -> None:
    sweep = spec.read(write(tmp_path, "[base]\nT = 1.0\n[grid]\nm_r = [75, 80]\n"))
    first, second = resolve(sweep)
    cold = solve_point(first.id, first.opts, keep_trajectory=True, keep_solution=True)
    direct = ocp.solve(settings_of(first.opts))
    assert cold["row"]["objective"] == direct.objective
    assert cold["row"]["ipopt_iterations"] == direct.iterations
    assert cold["trajectory"].startswith("t,phi,dist_m,dphi,l,dl,u,speed,N")
    assert cold["trajectory"].count("\n") == direct.x.shape[0] + 1
    warm_result = solve_point(second.id, second.opts, neighbour=cold)
    row = warm_result["row"]
    assert row["warm_from"] == first.id and row["ipopt_success"]
    reference = ocp.solve(settings_of(second.opts))
    assert math.isclose(row["objective"], reference.objective, rel_tol=1e-8)


def test_progress_line_counts_rate_and_eta(tmp_path: Path) -> None:
    with (tmp_path / "log").open("w") as stream:
        progress = Progress(total=10, stored=4, stream=stream)
        progress.update(failed=False)
        progress.update(failed=True)
        line = progress.line()
    assert "6/10: 1 done, 1 failed, 4 remaining, 4 stored before" in line
    assert "points/s" in line and "ETA" in line
    assert (tmp_path / "log").read_text().count("\n") == 2  # a line per tenth off a terminal


def _fake_sweep(tmp_path: Path) -> Path:
    """A finished sweep folder whose rows are made up: quantity = m_r * l_max."""
    sweep = spec.read(write(tmp_path, "[grid]\nm_r = [60, 70, 80]\n'l_bounds[1]' = [0.5, 0.6]\n"
                                      "T = [1.0, 2.0]\n"))  # fmt: skip
    points = resolve(sweep)
    store = Store(tmp_path / "out", sweep, points)
    store.open()
    store.begin({"scheduler": None})
    for p in points:
        ok = p.varied["m_r"] != 70 or p.varied["l_bounds[1]"] != 0.6
        store.put(p, {"success": ok, "status": "Solve_Succeeded" if ok else "error: x",
                      "q": p.varied["m_r"] * p.varied["l_bounds[1]"]}, None)  # fmt: skip
    store.finish({})
    return tmp_path / "out"


def test_plot_line_and_heatmap(tmp_path: Path, capsys) -> None:
    out = _fake_sweep(tmp_path)
    assert plot.main([str(out), "--x", "m_r", "--y", "q", "--hue", "l_bounds[1]",
                      "--where", "T=1"]) == 0  # fmt: skip
    assert (out / "plot_q_by_m-r_l-bounds-1.png").stat().st_size > 1000
    assert (out / "plot_q_by_m-r_l-bounds-1.svg").is_file()
    assert main(["plot", str(out), "--x", "m_r", "--y", "q", "--hue", "l_bounds[1]", "--kind",
                 "heatmap", "--where", "T=2", "--out", str(tmp_path / "h")]) == 0  # fmt: skip
    assert (tmp_path / "h.png").is_file() and (tmp_path / "h.svg").is_file()
    capsys.readouterr()
    for args, message in (
        (["--x", "m_r", "--y", "qq"], "did you mean q"),
        (["--x", "m_r", "--y", "q", "--hue", "l_bounds[1]"], "'T' varies too"),
        (["--x", "m_r", "--y", "q", "--kind", "heatmap", "--where", "T=1"], "needs --hue"),
    ):
        assert plot.main([str(out), *args]) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1


def test_heatmap_values_are_the_rows(tmp_path: Path) -> None:
    out = _fake_sweep(tmp_path)
    rows, varied = plot.load(out)
    args = plot.parser().parse_args([str(out), "--x", "m_r", "--y", "q", "--hue", "l_bounds[1]",
                                     "--where", "T=1"])  # fmt: skip
    solved = plot.select(rows, varied, args)
    assert len(solved) == 5  # the failed point left out
    assert all(np.isclose(r["q"], r["m_r"] * r["l_bounds[1]"]) for r in solved)


def _narrow_sweep(tmp_path: Path) -> Path:
    """A finished sweep whose made-up min time T varies by 0.07 s around 2.3 s, with the track's
    units in each row as a solve's summary carries them; one point failed."""
    sweep = spec.read(write(tmp_path, "[grid]\nm_r = [60, 70, 80]\n'l_bounds[1]' = [0.5, 0.6]\n"))
    store = Store(tmp_path / "out", sweep, points := resolve(sweep))
    store.open()
    store.begin({"scheduler": None})
    for p in points:
        m, top = p.varied["m_r"], p.varied["l_bounds[1]"]
        ok = (m, top) != (70, 0.6)
        store.put(p, {"success": ok, "status": "Solve_Succeeded" if ok else "error: x",
                      "T": 2.3 + 0.003 * (m - 60) - 0.1 * (top - 0.5),
                      "track.coordinate": "phi", "track.units.phi": "rad"}, None)  # fmt: skip
    store.finish({})
    return tmp_path / "out"


@pytest.mark.parametrize("kind", ["line", "heatmap"])
def test_plot_has_units_a_readable_range_and_counts_the_failed(tmp_path: Path, kind) -> None:
    out = _narrow_sweep(tmp_path)
    rows, varied = plot.load(out)
    args = plot.parser().parse_args([str(out), "--x", "m_r", "--y", "T", "--hue", "l_bounds[1]",
                                     "--kind", kind])  # fmt: skip
    solved = plot.select(rows, varied, args)
    with mpl.rc_context(STYLE):
        fig = figure_checks.render(plot.draw(solved, args, failed=len(rows) - len(solved)))
        assert figure_checks.misplaced_texts(fig) == ([], [])
        assert not figure_checks.axes_without_units(fig)
        assert not figure_checks.legends_over_data(fig)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "m_r [kg]"
    if kind == "line":
        assert ax.get_ylabel() == "T [s]" and ax.get_legend().get_title().get_text() == (
            "l_bounds[1] [m]")
        assert ax.yaxis.get_offset_text().get_text() == ""  # the ticks read as values
    else:
        assert ax.get_ylabel() == "l_bounds[1] [m]" and fig.axes[1].get_ylabel() == "T [s]"
    values = [r["T"] for r in solved]
    lo, hi = min(values), max(values)
    assert hi - lo == pytest.approx(0.07)  # a narrow axis, as reported
    head = fig.get_suptitle()
    assert f"T: {lo:.3f} to {hi:.3f} s ({(hi - lo) / hi:.1%} of its size)" in head
    assert "5 points, 1 failed left out" in head


def test_the_example_sweep_resolves() -> None:
    for path in sorted((REPO / "examples").glob("*.sweep.toml")):
        points = resolve(spec.read(path))
        assert len(points) >= 4


PREPARE = """
import json
from pumptrack.sweep.native_once import prepare
print("imported", flush=True)
print(json.dumps(prepare([])))
"""


@pytest.mark.slow  # a new process waits on the build lock
@needs_native
def test_a_worker_waits_for_the_machine_s_build_then_loads_it(tmp_path: Path) -> None:
    """While one process holds the build lock (as the first worker does while it compiles),
    another worker's prepare waits; released, it finds the cache filled and compiles nothing."""
    import fcntl
    import shutil
    import time

    from pumptrack import native
    from pumptrack.sweep.native_once import LOCK_NAME

    built, _ = native.ensure_built()
    cache = tmp_path / "cache"
    cache.mkdir()
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(cache)}
    with (cache / LOCK_NAME).open("a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        proc = subprocess.Popen([sys.executable, "-c", PREPARE], env=env, stdout=subprocess.PIPE,
                                text=True, cwd=REPO)  # fmt: skip
        assert proc.stdout.readline() == "imported\n"
        time.sleep(0.5)
        assert proc.poll() is None  # waiting for the lock
        shutil.copytree(built.parent, cache / built.parent.name)  # "the first worker's build"
        fcntl.flock(lock, fcntl.LOCK_UN)
    report = json.loads(proc.communicate(timeout=120)[0])
    assert report == {"native": True, "built": False}


def test_pumptrack_sweep_is_the_same_command(tmp_path: Path, capsys) -> None:
    from pumptrack.__main__ import main as pumptrack_main

    path = write(tmp_path, "[grid]\nT = [-1.0]\n")
    assert pumptrack_main(["sweep", str(path), "--out", str(tmp_path / "o")]) == 2
    assert "T must be positive" in capsys.readouterr().err


def test_every_number_of_a_summary_has_a_unit(solved: Path) -> None:
    """Each number column a sweep's results.parquet can hold (a solve's summary.json flattened)
    gets a unit for the plot's axis; a few spot checks against the summary's own names."""
    summary = json.loads((solved / "summary.json").read_text(encoding="utf-8"))
    row = summary_row(summary)
    numbers = [k for k, v in row.items() if isinstance(v, (int, float)) and not isinstance(v, bool)]
    assert len(numbers) > 100
    assert [k for k in numbers if units.quantity_unit(k, row) is None] == []
    expected = {"T": "s", "s_T": "rad", "contact.normal_force_min_N": "N", "settings.m_r": "kg",
                "rider.work_link_J": "J", "lap_time_reduction_percent": "%",
                "settings.l_bounds[1]": "m", "passive.l_min.contact.grip_max_t": "s"}  # fmt: skip
    assert {k: units.quantity_unit(k, row) for k in expected} == expected
    assert units.setting_unit("x0[1]", row) == "rad/s" and units.setting_unit("m_r", row) == "kg"


@pytest.mark.slow  # a local cluster, twice
@needs_native
def test_failed_points_say_why_and_retry_failed_runs_them_again(tmp_path: Path, capsys) -> None:
    """With max_iter = 2 every point stops at IPOPT's iteration limit: stored as failed with a
    reason; a restart runs nothing but says how to retry; --retry-failed runs them again."""
    path = write(tmp_path, "[base]\nT = 1.0\nmax_iter = 2\n[grid]\nm_r = [75, 80]\n")
    out = tmp_path / "out"
    assert main([str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 1
    rows = pq.read_table(out / "results.parquet").to_pylist()
    assert [r["success"] for r in rows] == [False, False]
    for r in rows:
        assert r["reason"] == (f"ipopt stopped: Maximum_Iterations_Exceeded after 2 iterations, "
                               f"constraint violation {r['max_path_violation']:.1e}")  # fmt: skip
    capsys.readouterr()
    assert main([str(path), "--out", str(out), "--workers", "1", "--quiet"]) == 1
    said = capsys.readouterr()
    assert "2 stored points failed; --retry-failed runs them again" in said.err
    assert "0 solved and 0 failed in this run" in said.out
    assert main([str(path), "--out", str(out), "--workers", "1", "--quiet", "--retry-failed"]) == 1
    said = capsys.readouterr()
    assert "0 solved and 2 failed in this run" in said.out and "retried 2" in said.out
    record = json.loads((out / "sweep.json").read_text())
    assert [r["retried"] for r in record["runs"]] == [0, 0, 2]
    assert len(pq.read_table(out / "results.parquet")) == 2

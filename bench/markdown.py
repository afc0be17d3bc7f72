"""results.md: the machine, one table of all figures, the targets and the notes."""

from __future__ import annotations

import statistics

from bench.corpus_bench import DEFECT_TOL, PATH_TOL
from bench.sweep_bench import WARM_AXES
from bench.timing import Stat


def fmt(s: Stat, unit: str = "") -> str:
    """'median (min–max) unit' with three significant digits; the value alone for one run."""
    spread = f" ({s['min']:.3g}–{s['max']:.3g})" if s["n"] > 1 else ""
    return f"{s['median']:.3g}{spread}{unit}"


def ocp_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 1."""
    rows = []
    for c in r["ocp"]["contenders"].values():
        split = f"evals {fmt(c['nlp_eval_s'])} s, IPOPT {fmt(c['ipopt_s'])} s"
        extra = f"; compile {fmt(c['compile_s'])} s" if "compile_s" in c else ""
        same = "" if c["same_objective"] and c["success"] else " **objective differs / failed**"
        rows.append(
            [
                f"OCP N={r['ocp']['N']}: {c['label']}",
                fmt(c["solve_s"], " s"),
                f"{c['speedup']['solve_s']:.3g}x",
                f"set-up {fmt(c['setup_s'])} s{extra}; {split}; {c['iterations']['median']:.0f} it;"
                f" J = {c['objective']:.6f}{same}",
            ]
        )
    prev = r["ocp"]["previous_run"]
    if "skipped" not in prev:
        c = r["ocp"]["contenders"]["native"]
        same = prev["same_iterations"] and prev["same_objective"]
        rows.append(
            [
                f"OCP N={r['ocp']['N']}: (a) native, against the previous run"
                f" (sources {prev['previous']['sources']})",
                fmt(c["solve_s"], " s"),
                f"{prev['native_solve_ratio']:.3g}x",
                f"now / previous median {fmt(prev['previous_native_solve_s'])} s; across runs,"
                " not within one run; iterations and J"
                + (" as before" if same else " **differ from before**"),
            ]
        )
    probe = r["ocp"]["jit_expanded_probe"]
    if "compile_s" in probe:
        rows.append(
            [
                f"OCP N={probe['N']}: JIT of the expanded SX NLP, compile",
                f"{probe['compile_s']:.3g} s",
                "-",
                f"{probe['source_bytes'] / 1e6:.3g} MB of C",
            ]
        )
    return rows


def dynamics_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmarks 2 and 3."""
    dyn, floor = r["dynamics"], r["floor"]
    labels = {
        "native": "native C, evaluate() (batched)",
        f"kernel_{dyn['kernel']}": "native C kernel alone, output reused",
        "numpy": "NumPy fallback, evaluate()",
        "casadi_map": "CasADi SX, mapped, from/to NumPy",
    }
    rows = [
        [
            f"{dyn['kernel']} x {dyn['points']:,} points: {labels[k]}",
            fmt(c["ns_per_point"], " ns/pt"),
            f"{c['speedup']:.3g}x",
            f"vs NumPy; {c['page_faults']['median']:.0f} page faults per call",
        ]
        for k, c in dyn["contenders"].items()
    ]
    calls = {
        "evaluate": "evaluate (track given)",
        "jacobian": "jacobian (track given)",
        "jacobian_default_track": "jacobian (track=None: the default track)",
    }
    rows += [
        [f"one point from Python: {calls.get(k, k)}", fmt(s, " us"), "-", "native"]
        for k, s in dyn["single_call_us"].items()
    ]
    rows += [
        [
            f"floor of {k} on the {f['track']} track",
            fmt(f["floor_ns"], " ns/pt"),
            f"{f['ratio']:.3g}x",
            f"kernel alone {fmt(f['kernel_ns'])} ns/pt / floor; {f['arithmetic_ops']} arithmetic"
            f" ops, {f['sin_cos_calls']} sin/cos ("
            + " + ".join(f"{name} {ops}" for name, ops in f["parts"])
            + ")",
        ]
        for k, f in floor.items()
    ]
    return rows


def pipeline_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 4."""
    pipe = r["pipeline"]
    args = "".join(f" {a}" for a in pipe["solve_args"])
    labels = {
        "derive": "python -m derive --out tmp",
        "cffi_build": "cffi build (empty cache)",
        "solve_cold": f"python -m pumptrack.solve --quiet{args}, cold cache",
        "solve_warm": f"python -m pumptrack.solve --quiet{args}, warm cache",
        "import": "python -c 'import pumptrack.solve'",
    }
    rows = []
    for key, label in labels.items():
        entry = pipe[key]
        if "skipped" in entry:
            rows.append([label, "skipped", "-", entry["skipped"]])
            continue
        detail = f"compile alone {fmt(entry['compile_s'])} s" if "compile_s" in entry else ""
        rows.append([label, fmt(entry["wall_s"], " s"), "-", detail])
    return rows


def tracks_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 5."""
    first = r["tracks"]["first_use"]
    name, copy_of = first["user_track"]["name"], first["user_track"]["copy_of"]
    cold = first["first_use"]
    rows = [
        [
            f"track file {name} (copy of {copy_of}), first use, empty cache",
            fmt(cold["total_s"], " s"),
            "-",
            f"load and derivation {fmt(cold['load_s'])} s, base library build"
            f" {fmt(cold['base_library_s'])} s, jet module build and first evaluation"
            f" {fmt(cold['first_eval_s'])} s; without the base library {fmt(cold['track_s'])} s;"
            f" process {fmt(cold['wall_s'])} s",
        ]
    ]
    for key, label in (
        ("cached", f"track file {name}, cached"),
        ("builtin", f"built-in {copy_of}"),
    ):
        e = first[key]
        rows.append(
            [
                f"{label}, new process: load and first native evaluation",
                fmt(e["total_s"], " s"),
                "-",
                f"load {fmt(e['load_s'])} s, first evaluation {fmt(e['first_eval_s'])} s; process"
                f" {fmt(e['wall_s'])} s"
                + (
                    f"; {first['cached_adds_s'] * 1e3:+.3g} ms over built-in"
                    if key == "cached"
                    else ""
                ),
            ]
        )
    for t in r["tracks"]["ocp"].values():
        ok = "" if t["success"] else " **failed**"
        rows.append(
            [
                f"OCP N={t['N']} (T = {t['T']:g} s): {t['label']}",
                fmt(t["solve_s"], " s"),
                "-",
                f"set-up {fmt(t['setup_s'])} s; evals {fmt(t['nlp_eval_s'])} s, IPOPT"
                f" {fmt(t['ipopt_s'])} s; {t['iterations']['median']:.0f} it;"
                f" J = {t['objective']:.6f}{ok}",
            ]
        )
    return rows


def limits_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 6: the paper's OCP with losses and limits."""
    rows = []
    for c in r["limits"].values():
        failed = "" if c["success"] else " **failed**"
        rows.append(
            [
                f"OCP N={c['N']}: {c['label']}",
                fmt(c["solve_s"], " s"),
                f"{c['vs_free']:.3g}x the free solve's time",
                f"{c['iterations']['median']:.0f} it; s(T) = {c['s_T']:.6f}{failed}",
            ]
        )
    return rows


def sweep_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 7: parameter sweeps."""
    s = r["sweep"]
    c = s["contenders"]
    what = f"sweep of {s['points']} points (T = {s['T']:g} s)"
    rows = [
        [f"{what}: in this process", fmt(c["in_process"]["per_point_s"], " s/point"), "1x",
         f"solve, passive comparison, summary, one after another; CPU"
         f" {fmt(c['in_process']['cpu_per_point_s'])} s/point; load average"
         f" {s['load_average']['start']:.1f}-{s['load_average']['end']:.1f}"],
    ]  # fmt: skip
    for n in (1, 2):
        w = c[f"workers_{n}"]
        ratio = c["in_process"]["per_point_s"]["median"] / w["per_point_s"]["median"]
        rows.append([
            f"{what}: local cluster, {n} worker{'s' if n > 1 else ''}",
            fmt(w["per_point_s"], " s/point"), f"{ratio:.3g}x",
            f"{fmt(w['points_per_s'])} points/s; points in flight {fmt(w['in_flight'])}; CPU"
            f" {fmt(w['cpu_per_point_s'])} s/point (client {fmt(w['client_cpu_per_point_s'])})",
        ])  # fmt: skip
    spin = c["ceiling"]
    rows.append([
        "ceiling: two pure CPU loops at once vs one alone", fmt(spin["two_s"], " s"),
        f"{spin['ceiling']['median']:.3g}x",
        f"one alone {fmt(spin['one_s'])} s: what two processes can gain on this machine now",
    ])  # fmt: skip
    cold = c["workers_1"]
    for key, axis in WARM_AXES.items():
        w = c[f"warm_{key}"]
        rows.append([
            f"{what}: warm starts along {axis}, 1 worker", fmt(w["per_point_s"], " s/point"),
            f"{cold['per_point_s']['median'] / w['per_point_s']['median']:.3g}x",
            f"IPOPT iterations per point {fmt(w['iterations'])} (cold {fmt(cold['iterations'])});"
            f" IPOPT time {fmt(w['solve_s'])} s (cold {fmt(cold['solve_s'])} s)",
        ])  # fmt: skip
    return rows


def figures_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 7."""
    f = r["figures"]
    args = "".join(f" {a}" for a in f["solve_args"])
    base = f"python -m pumptrack.solve --quiet{args}, warm"
    n = len(f["figures_written"])
    rows = [
        [f"{base}, all {n} figures (PNG)", fmt(f["figures"]["wall_s"], " s"),
         f"{f['ratio']:.3g}x", "with / without figures, same run; figures in as many workers"
         f" as cores are idle; CPU {fmt(f['figures']['cpu_s'])} s"],
        [f"{base}, --no-figures", fmt(f["no_figures"]["wall_s"], " s"), "1x",
         f"ride.html still written; CPU {fmt(f['no_figures']['cpu_s'])} s"],
    ]  # fmt: skip
    for key, how in (("figures_serial", "in one process (PUMPTRACK_JOBS=1)"),
                     ("figures_parallel", "in two workers (PUMPTRACK_JOBS=2)")):  # fmt: skip
        if key in f:
            wall = f[key]["wall_s"]
            ratio = wall["median"] / f["no_figures"]["wall_s"]["median"]
            rows.append([f"{base}, all {n} figures {how}", fmt(wall, " s"), f"{ratio:.3g}x",
                         f"vs --no-figures; CPU {fmt(f[key]['cpu_s'])} s"])  # fmt: skip
    viewer = f["viewer"]
    load = (
        f"skipped: {viewer['skipped']}"
        if "skipped" in viewer
        else f"loads in headless Chromium (software WebGL) to its first frame in"
        f" {fmt(viewer['load_s'])} s"
    )
    rows.append(["ride.html", f"{f['ride_html_bytes'] / 1e6:.3g} MB", "-", load])
    a = f["animation"]
    if "skipped" not in a:
        sizes = f"ride.mp4 {a['mp4_bytes'] / 1e3:.0f} kB, ride.gif {a['gif_bytes'] / 1e3:.0f} kB"
        rows.append(["python -m pumptrack.view --mp4 --gif (once)", f"{a['wall_s']:.3g} s", "-",
                     sizes])  # fmt: skip
    return rows


def objective_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 7: the objectives and solvers."""
    rows = []
    for e in r["objectives"]["problems"].values():
        option = f", {e['options']}" if e["options"] else ""
        ok = "" if e["success"] else " **failed**"
        rows.append(
            [
                f"{e['objective']} on {e['track']} (N={e['N']}): {e['solver']}{option}",
                fmt(e["solve_s"], " s"),
                "-",
                f"set-up {fmt(e['setup_s'])} s, guess {fmt(e['guess_s'])} s; evals"
                f" {fmt(e['nlp_eval_s'])} s, solver {fmt(e['solver_s'])} s;"
                f" {e['iterations']['median']:.0f} it; J = {e['objective_value']:.10g},"
                f" T = {e['T']:.6g} s{ok}",
            ]
        )
    return rows


def jumps_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 10: minimum time with jumps."""
    return [
        [
            f"min-time with jumps (N={e['N']}): {e['label']}",
            fmt(e["solve_s"], " s"),
            f"{e['vs_baseline']:.2f}x",
            f"set-up {fmt(e['setup_s'])} s; {e['iterations']['median']:.0f} it; "
            f"T = {e['T']:.6f} s" + ("" if e["success"] else " **failed**"),
        ]
        for e in r["jumps"].values()
    ]


def hard_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 11: the hard problems and their easy twins."""
    h = r["hard"]
    rows = [
        [
            f"{e['label']} (N={e['N']}, {e['solver']})",
            fmt(e["total_s"], " s"),
            "-",
            f"{e['iterations']['median']:.0f} it; T = {e['T']:.6f} s"
            + ("" if e["success"] else " **failed**"),
        ]
        for e in h["problems"].values()
    ]
    rows += [[name, "-", f"{q['ratio']:.2f}x", f"bar: {q['limit']:g}x (guess, build and solve)"]
             for name, q in h["ratios"].items()]  # fmt: skip
    return rows


def _cell(run: dict | None) -> list[str]:
    """Status, iterations, solve time of one run, as table cells."""
    if run is None:
        return ["-", "-", "-"]
    status = run["verdict"] if run["verdict"] == "solved" else f"**{run['verdict']}**: {run['why']}"
    iterations = "-" if run.get("iterations") is None else f"{run['iterations']}"
    seconds = "-" if run.get("solve_seconds") is None else f"{run['solve_seconds']:.1f}"
    return [status, iterations, seconds]


def corpus_rows(r: dict) -> list[list[str]]:
    """Rows of the benchmarks' table: per objective, the realistic runs' median solve time,
    the median ratio to the ideal, and how many solved."""
    c = r["corpus"]
    out = []
    for name, by in c["totals"].items():
        if name == "all":
            continue
        mine = [x for x in c["rows"] if x["objective"] == name]
        solve_s = [x["realistic"]["solve_seconds"] for x in mine
                   if x["realistic"].get("solve_seconds") is not None]  # fmt: skip
        ratios = [x["ratio"] for x in mine if x["ratio"] is not None]
        t = by["realistic"]
        ideal = f"; ideal {by['ideal']['solved']}/{by['ideal']['runs']}" if "ideal" in by else ""
        out.append([
            f"corpus: {name}, realistic, {len(mine)} of {c['of']} tracks",
            f"{statistics.median(solve_s):.3g} s" if solve_s else "-",
            f"{statistics.median(ratios):.3g}" if ratios else "-",
            f"{t['solved']}/{t['runs']} solved ({t['solved_percent']:.0f} %), {t['answer']} "
            f"answered, {t['flagged']} flagged{ideal}; ratio: realistic / ideal figure",
        ])  # fmt: skip
    return out


def corpus_section(r: dict) -> list[str]:
    """corpus.md's own section: the runs' table (objective x track) and the totals."""
    c = r["corpus"]
    scope = ("the whole corpus, every objective" if c["full"] else
             f"a subset: the first {c['tracks']} of the {c['of']} tracks, objectives "
             f"{', '.join(c['objectives'])}"
             + (f", solve arguments {' '.join(c['extra_args'])}" if c["extra_args"] else ""))
    rows = [[x["objective"], x["track"], *_cell(x["realistic"]), *_cell(x["ideal"])[:1],
             "-" if x["ratio"] is None else f"{x['ratio']:.3f}"] for x in c["rows"]]  # fmt: skip
    sums = [[name, model, f"{t['runs']}", f"{t['solved']}", f"{t['solved_percent']:.1f} %",
             f"{t['answer']}", f"{t['flagged']}"]
            for name, by in c["totals"].items() for model, t in by.items()]  # fmt: skip
    return [
        "## The track corpus",
        "",
        f"Runs of {scope} (tests/data/corpus.py; `python -m bench --only corpus`). Solved: "
        f"exit 0, converged, defects <= {DEFECT_TOL:g}, path constraints held to {PATH_TOL:g} "
        "and (realistic) rideable; answer: exit 1 or 3 with the solver's status in "
        "summary.json; flagged: anything else. Time: the solver's seconds; ratio: the "
        "realistic distance in T (distance) or T (the others) over the ideal's.",
        "",
        table(["objective", "track", "realistic", "iterations", "time [s]", "ideal",
               "ratio"], rows),  # fmt: skip
        "",
        table(["objective", "model", "runs", "solved", "solved %", "answers", "flagged"], sums),
        "",
    ]


#: Which rows each benchmark's section adds, in the table's order.
SECTION_ROWS = (
    ("ocp", ocp_rows),
    ("dynamics", dynamics_rows),
    ("pipeline", pipeline_rows),
    ("tracks", tracks_rows),
    ("limits", limits_rows),
    ("figures", figures_rows),
    ("sweep", sweep_rows),
    ("objectives", objective_rows),
    ("jumps", jumps_rows),
    ("hard", hard_rows),
    ("corpus", corpus_rows),
)


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def markdown(r: dict) -> str:
    """results.md: the machine, one table of all figures, the targets, the notes."""
    m = r["machine"]
    rows = [row for key, section in SECTION_ROWS if key in r for row in section(r)]
    return "\n".join(
        [
            "# pumptrack benchmarks",
            "",
            f"Machine: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable); Python"
            f" {m['python']}, CasADi {m['casadi']}, NumPy {m['numpy']}; {m['compiler']};"
            f" {m['platform']}; {m['date']}; sources {m['commit']}.",
            f"Runs: {r['plan']['repeats']} per contender, alternating in one process; median"
            f" (min–max){'; --quick sizes' if r['plan']['quick'] else ''}. Speed-ups: baseline"
            " median / median (OCP: vs (b) SX; dynamics: vs NumPy; floor: native / floor); the"
            " paper's native solve against the previous run: now / then, across runs.",
            "",
            table(["benchmark", "median (min–max)", "ratio", "details"], rows),
            "",
            table(
                ["target", "measured", "status"],
                [[t["target"], t["measured"], t["status"]] for t in r["targets"]],
            ),
            "",
            "Notes:",
            "",
            *[f"- {n}" for n in r["notes"]],
            "",
            *(corpus_section(r) if "corpus" in r else []),
        ]
    )

"""The issue's targets, met or missed on the medians of the results."""

from __future__ import annotations

from bench.corpus_bench import SOLVED_GOAL_PERCENT
from bench.dynamics_speed import DYNAMICS_KERNEL
from bench.objectives_bench import (
    PAPER_RATIO_LIMIT,
    SAME_RTOL,
    TRACK_LIMIT_S,
    default_entry,
)
from bench.ocp_contenders import OCP_BASELINE
from bench.previous import PAPER_RTOL
from pumptrack.problem import DEFAULT_SOLVER

#: the issues' limits: a new track's first run (issue 23, "Hard problems in seconds": 5 s with
#: an empty cache; issue 9 had 15 s), what a cached one adds, and the paper's native solve
#: through the general path against the previous code (issue 9, "Tracks as data")
FIRST_USE_LIMIT_S = 5.0
CACHED_ADDS_LIMIT_S = 0.1
PAPER_SOLVE_RATIO_LIMIT = 1.1
#: issue 13's goals: 2 workers >= 1.7x the points per second of 1, <= 20 % overhead per point
SPEEDUP_GOAL = 1.7
OVERHEAD_GOAL = 0.20


def med(entry: dict, key: str = "wall_s") -> float:
    """Median of a stat inside a results entry."""
    return entry[key]["median"]


def overlaps(a: dict, b: dict, key: str = "solve_s") -> bool:
    """Whether two contenders' min–max ranges of a stat overlap (the order is then noise)."""
    return a[key]["min"] <= b[key]["max"] and b[key]["min"] <= a[key]["max"]


def target(name: str, measured: str, met: bool | None) -> dict:
    """One row of the targets table; met None: not measured in this run."""
    status = "skipped" if met is None else "met" if met else "missed"
    return {"target": name, "measured": measured, "status": status}


#: issue 14: the default command, warm, end to end with all its figures
FIGURES_LIMIT_S = 2.0


def targets(r: dict) -> list[dict]:
    """The issue's targets of the benchmarks that ran, evaluated on the medians."""
    rows = core_targets(r) if "ocp" in r else []
    if "tracks" in r:
        rows += track_targets(r)
    if "figures" in r:
        rows += figures_targets(r)
    if "sweep" in r:
        rows += sweep_targets(r)
    if "objectives" in r:
        rows += objective_targets(r)
    if "hard" in r:
        rows += hard_targets(r)
    if "corpus" in r:
        rows.append(corpus_target(r))
    return rows


def hard_targets(r: dict) -> list[dict]:
    """Issue 23's ratios: each hard problem's time against its easy twin's, within its bar."""
    return [
        target(f"{name} <= {q['limit']:g}x", f"{q['ratio']:.2f}x",
               q["ratio"] <= q["limit"] and r["hard"]["problems"][q["hard"]]["success"])
        for name, q in r["hard"]["ratios"].items()
    ]  # fmt: skip


def corpus_target(r: dict) -> dict:
    """The issue's bar on the corpus: the realistic runs solved, none flagged; measured on the
    whole corpus only (a subset's share is said, not judged)."""
    c = r["corpus"]
    t = c["totals"]["all"]["realistic"]
    measured = (f"{t['solved_percent']:.1f} % solved, {t['flagged']} flagged, of {t['runs']} "
                f"runs" + ("" if c["full"] else f" (a subset: {c['tracks']} of {c['of']} tracks)"))
    met = t["solved_percent"] >= SOLVED_GOAL_PERCENT and t["flagged"] == 0
    return target(f"corpus: >= {SOLVED_GOAL_PERCENT:g} % of the realistic runs solved, the rest "
                  "answered", measured, met if c["full"] else None)


def figures_targets(r: dict) -> list[dict]:
    """Issue 14's target: warm, end to end, with all figures, within the limit."""
    f = r["figures"]
    with_figures = med(f["figures"])
    return [
        target(
            f"warm end-to-end solve with all figures <= {FIGURES_LIMIT_S:g} s",
            f"{with_figures:.3g} s (--no-figures {med(f['no_figures']):.3g} s: {f['ratio']:.2f}x)",
            with_figures <= FIGURES_LIMIT_S,
        )
    ]


def core_targets(r: dict) -> list[dict]:
    """Issue 6's targets: the native OCP, the dynamics, derive, the warm solve."""
    ocp, dyn, floor, pipe = r["ocp"]["contenders"], r["dynamics"], r["floor"], r["pipeline"]
    native_s = med(ocp["native"], "solve_s")
    jits = {k: med(v, "solve_s") for k, v in ocp.items() if k.startswith("jit")}
    best_jit = min(jits, key=jits.__getitem__)
    overlap = "; min–max ranges overlap" if overlaps(ocp["native"], ocp[best_jit]) else ""
    speedup = ocp["native"]["speedup"]["solve_s"]
    setup = med(ocp["native"], "setup_s")
    vs_numpy = dyn["contenders"]["native"]["speedup"]
    ratio = floor[DYNAMICS_KERNEL]["ratio"]
    api_ratio = med(dyn["contenders"]["native"], "ns_per_point") / med(
        floor[DYNAMICS_KERNEL], "floor_ns"
    )
    warm = med(pipe["solve_warm"])
    derive = med(pipe["derive"]) if "wall_s" in pipe["derive"] else None
    return [
        target(
            "native OCP solve faster than (c) JIT (compile excluded)",
            f"{native_s:.3g} s vs {jits[best_jit]:.3g} s ({best_jit}){overlap}",
            native_s < jits[best_jit],
        ),
        target(
            "native OCP solve >= 20x faster than (b) SX",
            f"{speedup:.1f}x ({native_s:.3g} s vs {med(ocp[OCP_BASELINE], 'solve_s'):.3g} s)",
            speedup >= 20,
        ),
        target("native NLP set-up < 1 s", f"{setup:.3g} s", setup < 1.0),
        target(
            "batched native dynamics >= 5x faster than NumPy", f"{vs_numpy:.1f}x", vs_numpy >= 5
        ),
        target(
            "batched native dynamics within 2x of the floor",
            f"{ratio:.2f}x (kernel alone; evaluate() {api_ratio:.2f}x)",
            ratio <= 2,
        ),
        target(
            "all OCP contenders reach the same objective",
            f"max rel. diff {max(c['objective_rel_diff'] for c in ocp.values()):.1e}",
            all(c["same_objective"] and c["success"] for c in ocp.values()),
        ),
        target(
            "make derive <= 30 s",
            "not run" if derive is None else f"{derive:.3g} s",
            None if derive is None else derive <= 30,
        ),
        target("warm end-to-end solve <= 2 s", f"{warm:.3g} s", warm <= 2.0),
    ]


def track_targets(r: dict) -> list[dict]:
    """Issue 9's targets: a user's track file cold and cached, the paper's solve as before."""
    first, prev = r["tracks"]["first_use"], r["ocp"]["previous_run"]
    cold, cached, builtin = first["first_use"], first["cached"], first["builtin"]
    name = first["user_track"]["name"]
    adds = first["cached_adds_s"]
    rows = [
        target(
            f"a new track's first run (derivation + build) <= {FIRST_USE_LIMIT_S:g} s",
            f"{med(cold, 'total_s'):.3g} s for {name} in an empty cache (load and derivation"
            f" {med(cold, 'load_s'):.3g} s, base library build {med(cold, 'base_library_s'):.3g} s,"
            f" the track's jet module and first evaluation {med(cold, 'first_eval_s'):.3g} s;"
            f" {med(cold, 'track_s'):.3g} s without the base library)",
            med(cold, "total_s") <= FIRST_USE_LIMIT_S,
        ),
        target(
            f"a cached track adds <= {CACHED_ADDS_LIMIT_S:g} s",
            f"{adds * 1e3:+.3g} ms: cached {name} {med(cached, 'total_s'):.3g} s vs built-in"
            f" {first['user_track']['copy_of']} {med(builtin, 'total_s'):.3g} s (load and first"
            " native evaluation, new process)",
            adds <= CACHED_ADDS_LIMIT_S,
        ),
    ]
    if "skipped" in prev:
        skipped = f"not run ({prev['skipped']})"
        return rows + [
            target(
                f"paper's native solve <= {PAPER_SOLVE_RATIO_LIMIT:g}x the previous code's",
                skipped,
                None,
            ),
            target("paper's OCP unchanged (iterations, J to 1e-9)", skipped, None),
        ]
    ratio = prev["native_solve_ratio"]
    now = med(r["ocp"]["contenders"]["native"], "solve_s")
    its = ", ".join(f"{k} {'/'.join(map(str, v))}" for k, v in prev["iterations"].items())
    return rows + [
        target(
            f"paper's native solve <= {PAPER_SOLVE_RATIO_LIMIT:g}x the previous code's",
            f"{ratio:.2f}x ({now:.3g} s vs {prev['previous_native_solve_s']['median']:.3g} s on"
            f" sources {prev['previous']['sources']}): medians of two runs, not within one run",
            ratio <= PAPER_SOLVE_RATIO_LIMIT,
        ),
        target(
            "paper's OCP unchanged (iterations, J to 1e-9)",
            f"iterations {its}; max rel. diff of J {prev['objective_rel_diff']:.1e} vs"
            f" {prev['previous']['sources']}",
            prev["same_iterations"] and prev["objective_rel_diff"] <= PAPER_RTOL,
        ),
    ]


def sweep_targets(r: dict) -> list[dict]:
    """Issue 13's two goals."""
    s = r["sweep"]
    c = s["contenders"]
    per_s = {n: c[f"workers_{n}"]["points_per_s"]["median"] for n in (1, 2)}
    return [
        target(
            f"sweep: 2 workers >= {SPEEDUP_GOAL:g}x the points per second of 1",
            f"{s['speedup_2_workers']:.2f}x ({per_s[2]:.3g} vs {per_s[1]:.3g} points/s; points"
            f" in flight with 2 workers {c['workers_2']['in_flight']['median']:.2f}; two CPU"
            f" loops at once ran {c['ceiling']['ceiling']['median']:.2f}x one alone; load"
            f" average {s['load_average']['start']:.1f})",
            s["speedup_2_workers"] >= SPEEDUP_GOAL,
        ),
        target(
            f"sweep: per-point overhead <= {OVERHEAD_GOAL:.0%} of an in-process solve",
            f"{s['overhead']:+.1%} wall ({c['workers_1']['per_point_s']['median']:.3g} s vs"
            f" {c['in_process']['per_point_s']['median']:.3g} s per point, 1 worker),"
            f" {s['cpu_overhead']:+.1%} CPU",
            s["overhead"] <= OVERHEAD_GOAL,
        ),
    ]


def _seconds(by_solver: dict[str, float]) -> str:
    return ", ".join(f"{solver} {t:.3g} s" for solver, t in by_solver.items())


def objective_targets(r: dict) -> list[dict]:
    """Issue 11's targets: min-time on the paper's track against its fixed-T problem, on the
    rollers and the oval under a second, and both solvers at the same optimum."""
    probs, pair = r["objectives"]["problems"], r["objectives"]["pairs"]
    distance = default_entry(r, "paper", "distance")["solve_s"]["median"]
    lap = default_entry(r, "paper", "min-time")["solve_s"]["median"]
    rows = [
        target(
            f"min-time on the paper's track <= {PAPER_RATIO_LIMIT:g}x its fixed-T solve",
            f"{lap / distance:.2f}x ({lap:.3g} s vs {distance:.3g} s, default solvers)",
            lap / distance <= PAPER_RATIO_LIMIT,
        )
    ]
    for track in ("rollers", "oval"):
        key = f"{track}/min-time/{DEFAULT_SOLVER['min-time']}"
        if key not in probs:
            rows.append(target(f"min-time on the {track} < {TRACK_LIMIT_S:g} s", "not run", None))
            continue
        solve_s = probs[key]["solve_s"]["median"]
        rows.append(
            target(
                f"min-time on the {track} < {TRACK_LIMIT_S:g} s",
                f"{solve_s:.3g} s ({probs[key]['iterations']['median']:.0f} iterations)",
                solve_s < TRACK_LIMIT_S,
            )
        )
    faster = r["objectives"]["faster"]
    rows.append(
        target(
            "the default solver of each objective is the faster (set-up + guess + solve, summed)",
            "; ".join(
                f"{k}: {v['faster']} ({_seconds(v['total_s'])}), default {v['default']}"
                for k, v in faster.items()
            ),
            all(v["faster"] == v["default"] for v in faster.values()),
        )
    )
    worst = max(p["objective_rel_diff"] for p in pair.values())
    rows.append(
        target(
            f"IPOPT and fatrop reach the same optimum (J to {SAME_RTOL:g})",
            f"max rel. diff {worst:.1e} over {len(pair)} problems",
            all(p["same_optimum"] for p in pair.values()),
        )
    )
    return rows

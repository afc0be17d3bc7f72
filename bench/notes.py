"""The notes under the tables: where the time goes, and why a missed target is missed."""

from __future__ import annotations

from bench.dynamics_speed import DYNAMICS_KERNEL
from bench.ocp_contenders import OCP_BASELINE
from bench.previous import PREVIOUS_RUN
from bench.targets import med, overlaps


def per_interval_us(c: dict, fn: str, calls: str, n: int) -> float:
    """Microseconds per shooting interval of one call of an NLP function."""
    return c["split_s"][fn]["median"] / med(c, calls) / n * 1e6


def ocp_notes(r: dict) -> list[str]:
    """Where the time of the OCP solves goes, from the split, IPOPT's timing and perf."""
    ocp, n = r["ocp"]["contenders"], r["ocp"]["N"]
    a, b = ocp["native"], ocp[OCP_BASELINE]
    out = [
        f"(a) spends {med(a, 'nlp_eval_s'):.3g} s in NLP evaluations and {med(a, 'ipopt_s'):.3g} s"
        f" in IPOPT itself; per interval, one Jacobian of the constraints costs"
        f" {per_interval_us(a, 'nlp_jac_g', 'jac_g_calls', n):.3g} us and one Hessian of the"
        f" Lagrangian {per_interval_us(a, 'nlp_hess_l', 'hess_l_calls', n):.3g} us. (b) SX spends"
        f" {med(b, 'nlp_eval_s') / med(b, 'solve_s'):.0%} of its solve in evaluations.",
        "(c) JIT-compiles the NLP as built with expand=False: CasADi generates the SX RK4 step"
        " and its derivatives once and loops over the intervals; its compile time is its set-up"
        " minus the MX set-up of the same round.",
    ]
    probe = r["ocp"]["jit_expanded_probe"]
    if "compile_s" in probe:
        out.append(
            f"JIT of the expanded SX NLP (expand=True, every interval inlined) is no contender:"
            f" at N = {probe['N']} it already takes {probe['compile_s']:.3g} s to compile"
            f" {probe['source_bytes'] / 1e6:.3g} MB of C, and the source grows with N."
        )
    t = r["ocp"]["native_ipopt_timing_s"]
    out.append(
        f"IPOPT's own timing of a native solve (median of {r['plan']['repeats']}): overall"
        f" {t['OverallAlgorithm']:.3g} s, function evaluations {t['Function Evaluations']:.3g} s,"
        f" search directions (KKT factorisations and solves by MUMPS)"
        f" {t['ComputeSearchDirection']:.3g} s."
    )
    profile = r["ocp"]["native_profile"]
    if "percent_by_library" in profile:
        shares = profile["percent_by_library"]
        out.append(
            f"perf over {profile['solves']} native solves (process start-up included), CPU"
            " samples by library: " + ", ".join(f"{k} {v:.1f}%" for k, v in shares.items()) + "."
        )
    return out


def miss_notes(r: dict) -> list[str]:
    """Why each missed target is missed, from the measured figures."""
    ocp, dyn, floor, pipe = r["ocp"]["contenders"], r["dynamics"], r["floor"], r["pipeline"]
    a, b = ocp["native"], ocp[OCP_BASELINE]
    missed = {t["target"] for t in r["targets"] if t["status"] == "missed"}
    jits = {k: c for k, c in ocp.items() if k.startswith("jit")}
    out = []
    if "native OCP solve >= 20x faster than (b) SX" in missed:
        bound, own = med(b, "solve_s") / 20, med(a, "ipopt_s")
        kkt = r["ocp"]["native_ipopt_timing_s"]["ComputeSearchDirection"]
        room = (
            "so no speed-up of the evaluations can reach it"
            if own >= bound
            else f"so the evaluations would have to fit in {bound - own:.3g} s"
        )
        out.append(
            f"Missed 20x: it needs the native solve <= {bound:.3g} s; IPOPT's own part alone"
            f" takes {own:.3g} s (its KKT solves by MUMPS {kkt:.3g} s), {room} (now"
            f" {med(a, 'nlp_eval_s'):.3g} s). Reaching it needs a faster KKT solver than MUMPS"
            " (HSL MA27/MA57 are not in CasADi's wheel) or a structure-exploiting OCP solver,"
            " as well as cheaper evaluations."
        )
    if "native OCP solve faster than (c) JIT (compile excluded)" in missed:
        parts = {"native": a, **jits}
        noise = any(overlaps(a, c) for c in jits.values())
        out.append(
            "Missed vs the JIT: evaluations "
            + ", ".join(f"{k} {med(c, 'nlp_eval_s'):.3g} s" for k, c in parts.items())
            + "; IPOPT's own part "
            + ", ".join(f"{k} {med(c, 'ipopt_s'):.3g} s" for k, c in parts.items())
            + " (the same iterations and KKT systems: differences there are noise and CasADi's"
            " per-call overhead outside its function timers)."
            + (
                " The min–max ranges overlap: the order is within the machine's noise."
                if noise
                else ""
            )
        )
    if "batched native dynamics >= 5x faster than NumPy" in missed:
        ops = floor[DYNAMICS_KERNEL]["ops"]["total"]
        numpy_ns = med(dyn["contenders"]["numpy"], "ns_per_point")
        out.append(
            f"Missed 5x vs NumPy: NumPy runs each of the {ops} operations (jet and kernel) as one"
            f" pass over all {dyn['points']:,} points, {numpy_ns / ops:.3g} ns per operation and"
            f" point; the native kernel runs at {floor[DYNAMICS_KERNEL]['ratio']:.2f}x its floor."
        )
    if "batched native dynamics within 2x of the floor" in missed:
        f = floor[DYNAMICS_KERNEL]
        out.append(
            f"Missed 2x of the floor: the floor does the same {f['arithmetic_ops']} operations"
            f" but stores one value per point, the kernel all {r['dynamics']['kernel']}'s"
            " outputs; compare them per point in the table."
        )
    if "warm end-to-end solve <= 2 s" in missed:
        out.append(
            f"Missed warm solve: it includes importing pumptrack, CasADi and NumPy"
            f" ({med(pipe['import']):.3g} s of {med(pipe['solve_warm']):.3g} s)."
        )
    return out


def dynamics_notes(r: dict) -> list[str]:
    """Agreement of the dynamics contenders, the default-track call, and what the floor counts."""
    dyn, floor = r["dynamics"], r["floor"][DYNAMICS_KERNEL]
    api, alone = dyn["contenders"]["native"], dyn["contenders"][f"kernel_{dyn['kernel']}"]
    agree = dyn["max_rel_diff_vs_native"]
    calls = dyn["single_call_us"]
    parts = " and ".join(f"{name} ({ops} operations)" for name, ops in floor["parts"])
    before = PREVIOUS_RUN["floor_rhs_jac"]
    return [
        f"evaluate() (the raw batch API, without input checks) allocates its output on every"
        f" call: {api['page_faults']['median']:.0f} page faults per call against"
        f" {alone['page_faults']['median']:.0f} for the kernel alone into a reused array, and"
        f" {med(api, 'ns_per_point') - med(alone, 'ns_per_point'):.3g} ns per point more; how"
        " much depends on whether Linux hands out huge pages.",
        f"jacobian() without a track (track=None: the paper's, loaded once per process by"
        f" pumptrack.tracks.default): {med(calls, 'jacobian_default_track'):.3g} us per call"
        f" against {calls['jacobian']['median']:.3g} us with the track given.",
        "Dynamics outputs agree with native to "
        + ", ".join(f"{k} {v:.1e}" for k, v in agree.items())
        + f" (max abs. difference / max |output|), on the {dyn['track']} track.",
        f"The floor of {DYNAMICS_KERNEL} does the arithmetic one call on the {floor['track']} track"
        f" executes per point: {parts}, {floor['ops']['total']} operations (before the tracks"
        f" redesign the kernel had the torus inlined: {before['ops']} operations,"
        f" {before['kernel_ns']:.3g} ns per point against a floor of {before['floor_ns']:.3g} ns,"
        " in the previous run). The glue between the two (the raw"
        " jet zeroed and copied into the mechanics' jet, two indirect calls) moves memory and is"
        " not in the floor. The budget is SymPy's count after CSE (bench/floor.c): a power counts"
        " as one multiplication and a negation as one addition; the emitted C writes x**n as"
        " n - 1 multiplications and the compiler folds operations on constants, so the executed"
        " code can differ by a few operations. sin/cos of one angle merge into one sincos call"
        " in both.",
    ]


def track_notes(r: dict) -> list[str]:
    """What a user's track file costs on first use and cached; the paper against the previous
    run; the other tracks' OCPs."""
    first, prev = r["tracks"]["first_use"], r["ocp"]["previous_run"]
    cold, cached, builtin = first["first_use"], first["cached"], first["builtin"]
    name, copy_of = first["user_track"]["name"], first["user_track"]["copy_of"]
    out = [
        f"First use of a track file ({name}: pumptrack/tracks/builtin/{copy_of}.toml renamed, so"
        f" that it is a user's file) in a child process with an empty PUMPTRACK_CACHE_DIR:"
        f" tracks.load {med(cold, 'load_s'):.3g} s (parse, degeneracy check, SymPy derivation"
        f" and CSE of its jet, C and Python written), the base library's build"
        f" {med(cold, 'base_library_s'):.3g} s (once per cache, not per track), the track's"
        f" jet module (its jet compiled alone) and the first native evaluation"
        f" {med(cold, 'first_eval_s'):.3g} s; the child's start and imports"
        f" ({med(cold, 'import_s'):.3g} s) are not counted, its whole wall time was"
        f" {med(cold, 'wall_s'):.3g} s.",
        f"Cached: the same file in a new process takes {med(cached, 'load_s'):.3g} s to load and"
        f" {med(cached, 'first_eval_s'):.3g} s to its first native evaluation; the built-in"
        f" {copy_of} {med(builtin, 'load_s'):.3g} s and {med(builtin, 'first_eval_s'):.3g} s"
        f" (what the cached file adds: {first['cached_adds_s'] * 1e3:+.3g} ms, medians).",
    ]
    if "skipped" not in prev:
        p = prev["previous_native_solve_s"]
        now = r["ocp"]["contenders"]["native"]["solve_s"]
        out.append(
            f"The paper's native solve is compared with the last run before the tracks redesign"
            f" ({prev['previous']['results']}, sources {prev['previous']['sources']},"
            f" {prev['previous']['date']}): {p['median']:.3g} ({p['min']:.3g}–{p['max']:.3g}) s"
            f" then, {now['median']:.3g} ({now['min']:.3g}–{now['max']:.3g}) s now; evaluations"
            f" {PREVIOUS_RUN['native_nlp_eval_s']:.3g} s then,"
            f" {med(r['ocp']['contenders']['native'], 'nlp_eval_s'):.3g} s now, IPOPT itself"
            f" {PREVIOUS_RUN['native_ipopt_s']:.3g} s then,"
            f" {med(r['ocp']['contenders']['native'], 'ipopt_s'):.3g} s now. The code it ran is"
            " gone, so the ratio is across two runs on a shared machine, not within one run;"
            " differences of the order of the ranges are noise."
        )
    for name, t in r["tracks"]["ocp"].items():
        solved = "solved" if t["success"] else "NOT solved"
        out.append(
            f"OCP on {name} (its [defaults], N = {t['N']}, T = {t['T']:g} s): {solved}"
            f" in {t['iterations']['median']:.0f} iterations, J = {t['objective']:.6f};"
            f" evaluations {med(t, 'nlp_eval_s'):.3g} s, IPOPT {med(t, 'ipopt_s'):.3g} s"
            f" ({med(t, 'nlp_eval_s') / t['iterations']['median'] * 1e3:.3g} ms of evaluations"
            " per iteration)."
        )
    return out


def track_miss_notes(r: dict) -> list[str]:
    """Why a missed target of issue 9 is missed, from the measured parts."""
    missed = [t["target"] for t in r["targets"] if t["status"] == "missed"]
    first = r["tracks"]["first_use"]
    cold = first["first_use"]
    out = []
    if any(t.startswith("a new track's first run") for t in missed):
        out.append(
            f"Missed first use: of {med(cold, 'total_s'):.3g} s, {med(cold, 'load_s'):.3g} s is"
            f" the load with the SymPy derivation and {med(cold, 'base_library_s'):.3g} +"
            f" {med(cold, 'first_eval_s'):.3g} s the library's build (once per cache) and the"
            " jet module's."
        )
    if any(t.startswith("a cached track adds") for t in missed):
        c, b = first["cached"], first["builtin"]
        out.append(
            f"Missed cached use: load {med(c, 'load_s'):.3g} s vs {med(b, 'load_s'):.3g} s for"
            f" the built-in, first evaluation {med(c, 'first_eval_s'):.3g} s vs"
            f" {med(b, 'first_eval_s'):.3g} s (the jet module's import and registration)."
        )
    if any(t.startswith("paper's native solve") for t in missed):
        out.append(
            "Missed 1.1x of the previous code: the comparison is across runs (see above), so"
            " first check whether the previous run's range and this one's overlap; a slower"
            " evaluation per iteration points at the split kernel (jet + mechanics per point)."
        )
    return out


def figures_notes(r: dict) -> list[str]:
    """Benchmark 6 in words: with and without figures, the viewer, the animation."""
    f = r["figures"]
    out = [
        f"The default command takes {med(f['figures']):.3g} s warm with all"
        f" {len(f['figures_written'])} figures and {med(f['no_figures']):.3g} s with --no-figures"
        f" ({f['ratio']:.2f}x; ride.html is written by both)"
        + (
            f"; the figures drawn in the process alone {med(f['figures_serial']):.3g} s (CPU"
            f" {med(f['figures_serial'], 'cpu_s'):.3g} s), in two workers"
            f" {med(f['figures_parallel']):.3g} s"
            f" (CPU {med(f['figures_parallel'], 'cpu_s'):.3g} s)."
            if "figures_serial" in f
            else "."
        )
    ]
    viewer, a = f["viewer"], f["animation"]
    if "skipped" not in viewer:
        out.append(
            f"ride.html is {f['ride_html_bytes'] / 1e6:.2f} MB (plotly.js gzip-packed) and loads"
            f" in headless Chromium with software WebGL in {med(viewer, 'load_s'):.3g} s to its"
            " first frame" + (f"; errors: {viewer['errors']}" if viewer["errors"] else ".")
        )
    if "skipped" not in a:
        out.append(
            f"The animation in real time: ride.mp4 {a['mp4_bytes'] / 1e3:.0f} kB and ride.gif"
            f" {a['gif_bytes'] / 1e3:.0f} kB, both written in {a['wall_s']:.3g} s."
        )
    return out


def objective_notes(r: dict) -> list[str]:
    """Which solver is faster per problem and whether the default is it."""
    out = []
    for name, p in r["objectives"]["pairs"].items():
        out.append(
            f"{name}: faster solve {p['faster_solve']}, faster set-up + guess + solve"
            f" {p['faster_total']} (default {p['default']}); J differs by"
            f" {p['objective_rel_diff']:.1e} relative"
        )
    return out


def notes(r: dict) -> list[str]:
    """What the figures say, and why a missed target is missed."""
    out = []
    if "ocp" in r:
        out += ocp_notes(r) + miss_notes(r) + dynamics_notes(r) + track_notes(r)
        out += track_miss_notes(r)
    if "figures" in r:
        out += figures_notes(r)
    if "objectives" in r:
        out += objective_notes(r)
    return out

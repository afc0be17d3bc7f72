"""The notes under the tables: where the time goes, and why a missed target is missed."""

from __future__ import annotations

from pumptrack.bench.dynamics_speed import DYNAMICS_KERNEL
from pumptrack.bench.ocp_contenders import OCP_BASELINE
from pumptrack.bench.targets import med, overlaps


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
            f"Missed 5x vs NumPy: NumPy runs each of the kernel's {ops} operations as one pass"
            f" over all {dyn['points']:,} points, {numpy_ns / ops:.3g} ns per operation and point;"
            f" the native kernel runs at {floor[DYNAMICS_KERNEL]['ratio']:.2f}x its floor."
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
    """Agreement of the dynamics contenders and what the floor counts."""
    dyn = r["dynamics"]
    api, alone = dyn["contenders"]["native"], dyn["contenders"][f"kernel_{dyn['kernel']}"]
    agree = dyn["max_rel_diff_vs_native"]
    return [
        f"evaluate() (the raw batch API, without input checks) allocates its output on every"
        f" call: {api['page_faults']['median']:.0f} page faults per call against"
        f" {alone['page_faults']['median']:.0f} for the kernel alone into a reused array, and"
        f" {med(api, 'ns_per_point') - med(alone, 'ns_per_point'):.3g} ns per point more; how"
        " much depends on whether Linux hands out huge pages.",
        "Dynamics outputs agree with native to "
        + ", ".join(f"{k} {v:.1e}" for k, v in agree.items())
        + " (max abs. difference / max |output|). The floor (bench/floor.c) counts a power as"
        " one multiplication and a negation as one addition, as the operation count does;"
        " sin/cos of one angle merge into one sincos call in both.",
    ]


def notes(r: dict) -> list[str]:
    """What the figures say, and why a missed target is missed."""
    return ocp_notes(r) + miss_notes(r) + dynamics_notes(r)

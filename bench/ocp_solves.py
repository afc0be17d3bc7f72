"""Benchmark 1: the paper's OCP solved by every contender, alternated, with set-up and split."""

from __future__ import annotations

import statistics
import tempfile
from dataclasses import replace
from pathlib import Path

from bench.ocp_contenders import OCP_BASELINE, OcpContender, build_in, ocp_contenders
from bench.ocp_profile import ipopt_timing, perf_profile
from bench.plan import Plan
from bench.previous import PAPER_RTOL, PREVIOUS_RUN
from bench.timing import Run, alternate, stat
from pumptrack import native
from pumptrack.guess import Guess
from pumptrack.initial_guesses import passive_guess
from pumptrack.nlp import NLP_FUNCTIONS, build_nlp
from pumptrack.ocp import solve
from pumptrack.problem import OcpSettings

#: relative objective difference above which contenders did not reach the same optimum
OBJECTIVE_RTOL = 1e-6


def ocp_run(c: OcpContender, settings: OcpSettings, guess: Guess) -> Run:
    """One sample: build the solver, solve from ``guess``, split the time."""

    def run() -> dict[str, float]:
        s = replace(settings, hessian=c.hessian)
        with tempfile.TemporaryDirectory(prefix="pumptrack-jit-") as folder:
            nlp = build_in(folder, s, c)
        result = solve(s, guess=guess, nlp=nlp)
        stats = nlp.solver.stats()
        evals = sum(result.timings[k] for k in NLP_FUNCTIONS)
        return {
            "setup_s": nlp.build_seconds,
            "solve_s": result.solve_seconds,
            "nlp_eval_s": evals,
            "ipopt_s": result.solve_seconds - evals,
            **{f"{k}_s": result.timings[k] for k in NLP_FUNCTIONS},
            "hess_l_calls": stats.get("n_call_nlp_hess_l", 0),
            "jac_g_calls": stats["n_call_nlp_jac_g"],
            "iterations": result.iterations,
            "objective": result.objective,
            "s_T": float(result.x[-1, 0]),
            "success": float(result.success),
        }

    return run


OCP_STAT_KEYS = (
    "setup_s",
    "solve_s",
    "nlp_eval_s",
    "ipopt_s",
    "iterations",
    "hess_l_calls",
    "jac_g_calls",
)


def ocp_summary(c: OcpContender, s: dict[str, list[float]], base: dict[str, list[float]]) -> dict:
    """Stats of one contender and its ratios to the baseline (baseline median / its median)."""
    out: dict = {"label": c.label, **{k: stat(s[k]) for k in OCP_STAT_KEYS}}
    out["split_s"] = {k: stat(s[f"{k}_s"]) for k in NLP_FUNCTIONS}
    out["objective"] = s["objective"][-1]
    out["success"] = all(v == 1.0 for v in s["success"])
    out["speedup"] = {
        k: statistics.median(base[k]) / statistics.median(s[k])
        for k in ("solve_s", "nlp_eval_s", "ipopt_s")
    }
    return out


def same_objective(contenders: dict[str, dict], samples: dict[str, dict[str, list[float]]]) -> None:
    """Mark every contender whose objectives (every run) differ from the baseline's."""
    ref = contenders[OCP_BASELINE]["objective"]
    for name, c in contenders.items():
        rel = max(abs(f - ref) for f in samples[name]["objective"]) / max(1.0, abs(ref))
        c["objective_rel_diff"] = rel
        c["same_objective"] = rel <= OBJECTIVE_RTOL


def versus_previous(
    plan: Plan, contenders: dict[str, dict], samples: dict[str, dict[str, list[float]]]
) -> dict:
    """The paper's OCP now against the last run before the tracks redesign (across runs).

    Iterations and objectives must be the previous ones (every run of every contender); the
    native solve time is compared by its median: a ratio across runs, not within this one.
    """
    if not plan.reference:
        return {"skipped": "--quick: not the paper's full OCP"}
    prev = PREVIOUS_RUN
    ref = prev["objective"]
    iterations = {k: sorted({int(v) for v in s["iterations"]}) for k, s in samples.items()}
    rel = max(abs(f - ref) for s in samples.values() for f in s["objective"]) / abs(ref)
    return {
        "previous": {k: prev[k] for k in ("results", "sources", "date", "machine", "N")},
        "previous_native_solve_s": prev["native_solve_s"],
        "native_solve_ratio": contenders["native"]["solve_s"]["median"]
        / prev["native_solve_s"]["median"],
        "iterations": iterations,
        "previous_iterations": prev["iterations"],
        "same_iterations": all(
            iterations[k] == [prev["iterations"][k]] for k in iterations if k in prev["iterations"]
        ),
        "objective_rel_diff": rel,
        "same_objective": rel <= PAPER_RTOL,
    }


def jit_probe(plan: Plan) -> dict:
    """JIT of the expanded SX NLP (every interval inlined) on a tiny horizon, once."""
    if plan.probe_T is None:
        return {"skipped": "--quick"}
    settings = OcpSettings(T=plan.probe_T)
    c = OcpContender("(c) CasADi JIT of the expanded SX NLP", "python", True, jit_flag="-O1")
    with tempfile.TemporaryDirectory(prefix="pumptrack-jit-") as folder:
        nlp = build_in(folder, settings, c)
        source = sum(p.stat().st_size for p in Path(folder).glob("*.c"))
    return {"N": settings.N, "flag": "-O1", "compile_s": nlp.build_seconds, "source_bytes": source}


def warm_up(settings: OcpSettings) -> None:
    """Load the native library, the generated module and IPOPT's plugin before timing."""
    if native.library() is None:
        raise SystemExit("bench: the native library is unavailable; nothing to compare")
    tiny = replace(settings, T=settings.h * 2)
    for backend in ("native", "python"):
        solve(tiny, nlp=build_nlp(tiny, backend, expand=backend == "python"))


def ocp_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 1: the same NLP, IPOPT options and guess for every contender; and profiles."""
    warm_up(plan.settings)
    guess = passive_guess(plan.settings)
    contenders = ocp_contenders(plan)
    samples = alternate(
        {k: ocp_run(c, plan.settings, guess) for k, c in contenders.items()}, plan.repeats
    )
    base = samples[OCP_BASELINE]
    out = {k: ocp_summary(c, samples[k], base) for k, c in contenders.items()}
    same_objective(out, samples)
    for name in contenders:
        if contenders[name].jit_flag is not None:  # compile = set-up beyond the MX one, per round
            pairs = zip(samples[name]["setup_s"], samples["mx_vm"]["setup_s"], strict=True)
            out[name]["compile_s"] = stat([a - b for a, b in pairs])
    return {
        "N": plan.settings.N,
        "baseline": OCP_BASELINE,
        "contenders": out,
        "previous_run": versus_previous(plan, out, samples),
        "jit_expanded_probe": jit_probe(plan),
        "native_ipopt_timing_s": ipopt_timing(plan.settings, guess, plan.repeats),
        "native_profile": perf_profile(plan, folder),
    }

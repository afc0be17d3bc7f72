"""Benchmark 10 (issue 12): minimum time with jumps on the roller benchmark, alternated.

Contenders, each a build of its NLP and a solve from its guess (native externals for the
ground, SX for the flight, IPOPT, exact Hessian):

- ``flight``: the multi-phase NLP over the passive ride's sequence (ground, flight, ground);
- ``held``: the same code over one ground phase (the optimum that never flies, N >= 0);
- ``baseline``: pumptrack.ocp's min-time with N >= 0 (``--no-lift-off``), the same problem
  as ``held`` in the single-phase NLP: the ratio every contender is given against.

``--quick`` solves them on N = 60.
"""

from __future__ import annotations

import time

from bench.plan import Plan
from bench.timing import Run, alternate, stat
from pumptrack import jump_starts, ocp
from pumptrack.hybrid_model import HybridModel
from pumptrack.initial_guesses import initial_guess
from pumptrack.multiphase import build, solve
from pumptrack.nlp import build_nlp
from pumptrack.phase_functions import phase_functions
from pumptrack.problem import OcpSettings
from pumptrack.scenarios import roller_benchmark as bench
from pumptrack.tracks import load

QUICK_N = 60


def settings_for(plan: Plan) -> OcpSettings:
    """The roller benchmark's min-time problem (N = 500; --quick: QUICK_N)."""
    return OcpSettings(
        objective="min-time", track=load(bench.TRACK), params=bench.PARAMS, x0=bench.X0,
        l_bounds=bench.L_BOUNDS, u_bounds=bench.U_BOUNDS, target=bench.TARGET,
        intervals=QUICK_N if plan.quick else None, solver="ipopt",
    )  # fmt: skip


def _multi_phase(settings: OcpSettings, jumps: bool) -> Run:
    model = HybridModel(settings.track, settings.params)
    fns = phase_functions(settings.params, settings.track)
    start = jump_starts.from_run("", jump_starts.passive_run(model, settings, jumps), settings)

    def run() -> dict[str, float]:
        start_s = time.perf_counter()
        nlp = build(settings, start.plan, fns)
        setup = time.perf_counter() - start_s
        r = solve(nlp, start.guess)
        return {"setup_s": setup, "solve_s": r.solve_seconds, "iterations": r.iterations,
                "T": r.T, "success": float(r.success),
                "phases": len(start.plan.modes)}  # fmt: skip

    return run


def _baseline(settings: OcpSettings) -> Run:
    held = settings.with_(min_normal_force=0.0)

    def run() -> dict[str, float]:
        nlp = build_nlp(held, "native")
        r = ocp.solve(held, guess=initial_guess(held, nlp.backend), nlp=nlp)
        return {"setup_s": nlp.build_seconds, "solve_s": r.solve_seconds,
                "iterations": r.iterations, "T": r.T, "success": float(r.success),
                "phases": 1.0}  # fmt: skip

    return run


LABELS = {
    "flight": "multi-phase, ground-flight-ground (the passive ride's sequence)",
    "held": "multi-phase code, one ground phase (N >= 0)",
    "baseline": "pumptrack.ocp min-time, N >= 0 (--no-lift-off)",
}


def jumps_bench(plan: Plan) -> dict:
    """Set-up and solve time, iterations and T of each contender, solve time vs the baseline."""
    settings = settings_for(plan)
    runs = {"flight": _multi_phase(settings, True), "held": _multi_phase(settings, False),
            "baseline": _baseline(settings)}  # fmt: skip
    for r in runs.values():  # warm up: libraries, IPOPT, the externals
        r()
    samples = alternate(runs, plan.repeats)
    base = stat(samples["baseline"]["solve_s"])["median"]
    out = {}
    for name, s in samples.items():
        solve_s = stat(s["solve_s"])
        out[name] = {"label": LABELS[name], "N": settings.N, "setup_s": stat(s["setup_s"]),
                     "solve_s": solve_s, "iterations": stat(s["iterations"]), "T": s["T"][-1],
                     "phases": int(s["phases"][-1]),
                     "success": all(v == 1.0 for v in s["success"]),
                     "vs_baseline": solve_s["median"] / base}  # fmt: skip
    return out

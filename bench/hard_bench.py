"""Benchmark 11 (issue 23): the hard problems against their easy twins, alternated in one process.

- minimum time with the realistic defaults (the commands': the trained rider on asphalt, the
  ground only pushing, grip, losses, the rider's limits and W') against the ideal model
  (``--ideal``) on the same track, the rollers and the oval (the issue's bar: at most 3x);
- the fastest steady lap at 300 W against the distance solve, both realistic, on the oval (at
  most 10x).

A sample makes the objective's guess, builds the NLP and solves it (:func:`pumptrack.ocp.solve`,
:func:`pumptrack.steady.solve`), the same path as the command; ``--quick`` solves on N = 60
without the periodic lap and its distance twin (on 60 intervals the oval's lap is too coarse
to hold).
"""

from __future__ import annotations

import time

from bench.plan import Plan
from bench.timing import Run, alternate, stat
from pumptrack import ocp, solve, steady
from pumptrack.problem import OcpSettings

QUICK_N = 60
#: the issue's bars: realistic min-time against ideal, the periodic lap against distance
REALISTIC_LIMIT = 3.0
PERIODIC_LIMIT = 10.0
#: what --quick leaves out
QUICK_SKIPS = ("oval/periodic", "oval/distance")
#: at most this many repeats (a full sample takes about a minute and a half)
MAX_REPEATS = 3
#: name -> (label, the command's options)
PROBLEMS: dict[str, tuple[str, dict]] = {
    "rollers/ideal": ("min-time on the rollers, ideal", {"track": "rollers", "ideal": True}),
    "rollers/realistic": ("min-time on the rollers, realistic", {"track": "rollers"}),
    "oval/ideal": ("min-time on the oval, ideal", {"track": "oval", "ideal": True}),
    "oval/realistic": ("min-time on the oval, realistic", {"track": "oval"}),
    "oval/distance": ("distance on the oval, realistic",
                      {"track": "oval", "objective": "distance"}),
    "oval/periodic": ("periodic lap at 300 W on the oval, realistic",
                      {"track": "oval", "objective": "periodic", "power": 300.0}),
}  # fmt: skip
#: ratio name -> (the hard problem, its easy twin, the bar)
RATIOS = {
    "rollers: realistic / ideal min-time": ("rollers/realistic", "rollers/ideal", REALISTIC_LIMIT),
    "oval: realistic / ideal min-time": ("oval/realistic", "oval/ideal", REALISTIC_LIMIT),
    "oval: periodic at 300 W / distance": ("oval/periodic", "oval/distance", PERIODIC_LIMIT),
}


def settings_for(plan: Plan, options: dict) -> OcpSettings:
    """The command's settings of these options (min-time unless said; --quick: QUICK_N)."""
    opts = {"objective": "min-time", **options}
    if plan.quick:  # distance: a short horizon of the paper's step; the others: few intervals
        opts.update({"T": QUICK_N * 0.01} if opts["objective"] == "distance" else {"N": QUICK_N})
    return solve.settings_from(opts)


def _sample(settings: OcpSettings) -> Run:
    def run() -> dict[str, float]:
        start = time.perf_counter()
        if settings.objective == "periodic":
            outcome = steady.solve(settings)
            result, iterations = outcome.result, outcome.info["iterations_total"]
        else:
            result = ocp.solve(settings)
            iterations = result.iterations
        return {"total_s": time.perf_counter() - start, "iterations": float(iterations),
                "success": float(result.success), "T": result.T}  # fmt: skip

    return run


def hard_bench(plan: Plan) -> dict:
    """Each problem's time (guess, build, solve), iterations and T; the ratios to the bars."""
    chosen = {k: v for k, v in PROBLEMS.items() if not (plan.quick and k in QUICK_SKIPS)}
    settings = {k: settings_for(plan, opts) for k, (_, opts) in chosen.items()}
    samples = alternate({k: _sample(s) for k, s in settings.items()},
                        min(plan.repeats, MAX_REPEATS))  # fmt: skip
    problems: dict[str, dict] = {}
    for key, (label, _) in chosen.items():
        s, got = settings[key], samples[key]
        problems[key] = {"label": label, "N": s.N, "solver": s.solver,
                         "model": "ideal" if not s.limits.active else "realistic",
                         "success": all(got["success"]), "T": got["T"][-1],
                         **{k: stat(got[k]) for k in ("total_s", "iterations")}}  # fmt: skip
    ratios = {}
    for name, (hard, easy, limit) in RATIOS.items():
        if hard not in problems or easy not in problems:
            continue
        times = [samples[k]["total_s"] for k in (hard, easy)]
        ratio = stat(times[0])["median"] / stat(times[1])["median"]
        ratios[name] = {"ratio": ratio, "limit": limit, "hard": hard, "easy": easy}
    return {"problems": problems, "ratios": ratios}

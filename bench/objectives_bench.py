"""Benchmark 6 (issue 11): the objectives and the solvers, native, alternated in one process.

The paper's fixed-T problem (distance) and the minimum lap time (min-time) on the paper's
track, the minimum time on the rollers and the oval (their files' x0, one lap or the length),
each with IPOPT and fatrop, and IPOPT with ``fixed_variable_treatment = make_constraint``
on the paper's two problems. A sample builds the NLP (set-up), makes the objective's initial
guess and solves from it; both solvers must reach the same optimum (objective to 1e-8
relative). ``--quick`` solves the paper's two problems on N = 20 only.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from bench.plan import Plan
from bench.timing import Run, alternate, stat
from pumptrack.initial_guesses import initial_guess
from pumptrack.nlp import NLP_FUNCTIONS, build_nlp
from pumptrack.ocp import solve as solve_ocp
from pumptrack.problem import DEFAULT_SOLVER, OcpSettings
from pumptrack.tracks import load

#: relative objective difference within which two solvers reached the same optimum
SAME_RTOL = 1e-8
#: the issue's limits: min-time on the paper's track against its fixed-T problem (ratio of
#: solve times), and on the other tracks (seconds)
PAPER_RATIO_LIMIT = 2.0
TRACK_LIMIT_S = 1.0
MAKE_CONSTRAINT = {"ipopt": {"fixed_variable_treatment": "make_constraint"}}
STAT_KEYS = ("setup_s", "guess_s", "solve_s", "total_s", "nlp_eval_s", "solver_s", "iterations")


@dataclass(frozen=True)
class Problem:
    """One objective on one track, solved by one solver (and extra solver options)."""

    track: str
    objective: str
    solver: str
    options: str = ""  #: "" or "make_constraint"

    @property
    def key(self) -> str:
        tail = f"/{self.options}" if self.options else ""
        return f"{self.track}/{self.objective}/{self.solver}{tail}"


def problems(plan: Plan) -> list[Problem]:
    """What benchmark 6 solves: every problem with both solvers, IPOPT's option on the paper."""
    out = []
    for objective in ("distance", "min-time"):
        out += [Problem("paper", objective, s) for s in ("ipopt", "fatrop")]
        out.append(Problem("paper", objective, "ipopt", "make_constraint"))
    if not plan.quick:
        for track in ("rollers", "oval"):
            out += [Problem(track, "min-time", s) for s in ("ipopt", "fatrop")]
    return out


def settings_of(plan: Plan, p: Problem) -> OcpSettings:
    """The problem's settings: the track file's defaults, N = 20 with --quick."""
    kw: dict[str, Any] = {"objective": p.objective, "solver": p.solver, "track": load(p.track)}
    if plan.quick:
        kw.update({"T": 0.2} if p.objective == "distance" else {"intervals": 20})
    return OcpSettings(**kw)


def sample(plan: Plan, p: Problem) -> Run:
    """One sample: set-up, initial guess and solve, timed apart, and the solver's account."""
    settings = settings_of(plan, p)
    options = MAKE_CONSTRAINT if p.options == "make_constraint" else None

    def run() -> dict[str, float]:
        nlp = build_nlp(settings, "native", solver_options=options)
        start = time.perf_counter()
        guess = initial_guess(settings, nlp.backend)
        guess_s = time.perf_counter() - start
        result = solve_ocp(settings, guess=guess, nlp=nlp)
        evals = sum(result.timings[k] for k in NLP_FUNCTIONS)
        return {
            "setup_s": nlp.build_seconds,
            "guess_s": guess_s,
            "solve_s": result.solve_seconds,
            "total_s": nlp.build_seconds + guess_s + result.solve_seconds,
            "nlp_eval_s": evals,
            "solver_s": result.solve_seconds - evals,
            "iterations": result.iterations,
            "objective": result.objective,
            "T": result.T,
            "success": float(result.success),
            "max_defect": result.max_defect,
        }

    return run


def objectives_bench(plan: Plan) -> dict:
    """Benchmark 6: every problem and solver alternated; same-optimum checks and defaults."""
    todo = problems(plan)
    for p in todo:  # warm up: libraries, IPOPT's and fatrop's plugins, the horizon patterns
        sample(plan, p)()
    samples = alternate({p.key: sample(plan, p) for p in todo}, plan.repeats)
    entries = {}
    for p in todo:
        s = samples[p.key]
        entries[p.key] = {
            "track": p.track,
            "objective": p.objective,
            "solver": p.solver,
            "options": p.options,
            "N": settings_of(plan, p).N,
            **{k: stat(s[k]) for k in STAT_KEYS},
            "objective_value": s["objective"][-1],
            "T": s["T"][-1],
            "max_defect": max(s["max_defect"]),
            "success": all(v == 1.0 for v in s["success"]),
        }
    return {"problems": entries, "pairs": pairs(entries), "faster": faster_per_objective(entries)}


def pairs(entries: dict) -> dict:
    """Per problem: both solvers' objectives and times, whether they agree, the faster."""
    out = {}
    for e in entries.values():
        if e["solver"] != "ipopt" or e["options"]:
            continue
        name = f"{e['track']}/{e['objective']}"
        f = entries[f"{name}/fatrop"]
        ref = e["objective_value"]
        rel = abs(f["objective_value"] - ref) / abs(ref)
        faster = {
            k: "fatrop" if f[k]["median"] < e[k]["median"] else "ipopt"
            for k in ("solve_s", "total_s")
        }
        out[name] = {
            "objective_rel_diff": rel,
            "same_optimum": rel <= SAME_RTOL and e["success"] and f["success"],
            "faster_solve": faster["solve_s"],
            "faster_total": faster["total_s"],
            "default": DEFAULT_SOLVER[e["objective"]],
        }
    return out


def faster_per_objective(entries: dict) -> dict:
    """Per objective, each solver's set-up + guess + solve summed over the benchmark's problems
    of that objective (medians; what a user waits for), and which is faster: the rule for
    DEFAULT_SOLVER where both reach the same optimum."""
    out: dict = {}
    for e in entries.values():
        if e["options"]:
            continue
        sums = out.setdefault(e["objective"], {"total_s": {}, "solve_s": {}})
        for key in ("total_s", "solve_s"):
            sums[key][e["solver"]] = sums[key].get(e["solver"], 0.0) + e[key]["median"]
    for objective, sums in out.items():
        sums["faster"] = min(sums["total_s"], key=sums["total_s"].get)
        sums["default"] = DEFAULT_SOLVER[objective]
    return out


def default_entry(r: dict, track: str, objective: str) -> dict:
    """The entry of a problem solved by its objective's default solver."""
    return r["objectives"]["problems"][f"{track}/{objective}/{DEFAULT_SOLVER[objective]}"]

"""Benchmark 6: the paper's OCP with losses and with each contact or power limit, against the
free problem, alternated in one process (native externals, exact Hessian, passive guess)."""

from __future__ import annotations

from dataclasses import replace

from bench.ocp_contenders import OcpContender
from bench.ocp_solves import ocp_run, warm_up
from bench.plan import Plan
from bench.timing import alternate, stat
from pumptrack.initial_guesses import passive_guess
from pumptrack.loss_presets import PRESETS
from pumptrack.params import Params

#: name -> (label, the settings changed from the paper's)
CASES: dict[str, tuple[str, dict]] = {
    "free": ("no limits (the paper's problem)", {}),
    "max_power": ("P_link <= 1539 W (elite BMX peak)", {"max_power": 1539.0}),
    "no_lift_off": ("N >= 1000 N", {"min_normal_force": 1000.0}),
    "grip": ("grip <= 0.2", {"grip": 0.2}),
    "losses": ("asphalt losses", {"params": Params(**PRESETS["asphalt"])}),
    "all": (
        "asphalt losses, N >= 0, grip <= 0.8, P_link <= 1539 W",
        {"params": Params(**PRESETS["asphalt"]), "min_normal_force": 0.0, "grip": 0.8,
         "max_power": 1539.0},
    ),  # fmt: skip
}


def limits_bench(plan: Plan) -> dict:
    """Solve time, iterations and phi(T) of each case, and the time against the free problem."""
    native = OcpContender("(a) native externals", "native", False)
    settings = {name: replace(plan.settings, **change) for name, (_, change) in CASES.items()}
    for s in settings.values():
        warm_up(s)
    runs = {name: ocp_run(native, s, passive_guess(s)) for name, s in settings.items()}
    samples = alternate(runs, plan.repeats)
    free = stat(samples["free"]["solve_s"])["median"]
    out = {}
    for name, s in settings.items():
        solve_s = stat(samples[name]["solve_s"])
        out[name] = {
            "label": CASES[name][0],
            "N": s.N,
            "solve_s": solve_s,
            "iterations": stat(samples[name]["iterations"]),
            "objective": samples[name]["objective"][-1],
            "s_T": samples[name]["s_T"][-1],
            "success": all(v == 1.0 for v in samples[name]["success"]),
            "vs_free": solve_s["median"] / free,
        }
    return out


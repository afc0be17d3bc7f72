"""The last benchmark run before the tracks redesign: the figures a run now is compared with.

The code that ran the paper's OCP through the torus-specific path is gone, so the paper's solve
through the general path cannot be timed against it in the same run. These are the medians
(7 runs, alternating) of bench/results.json as committed in ba58a96 ("Benchmark results from the
committed sources"), measured on sources 3e4c05d. Ratios to them are across runs, on a shared
machine at another time: noise of the order of the min-max ranges is expected.
"""

from __future__ import annotations

from typing import Any

#: a JSON record: values are strings, numbers and nested records
PREVIOUS_RUN: dict[str, Any] = {
    "results": "bench/results.json at commit ba58a96",
    "sources": "3e4c05d",
    "date": "2026-12-14 08:53 UTC",
    "machine": "AMD EPYC, 2 cores (2 usable); Python 3.11.7, CasADi 3.8.2, NumPy 2.4.6",
    "N": 500,
    #: the paper's OCP solved with native externals (exact Hessian): solve_s of "native"
    "native_solve_s": {
        "median": 0.1336377130000983,
        "min": 0.1123179269998218,
        "max": 0.14834374000020034,
        "n": 7,
    },
    #: its split (medians): time in the NLP functions and in IPOPT itself
    "native_nlp_eval_s": 0.062119479000000005,
    "native_ipopt_s": 0.0715182340000983,
    #: IPOPT iterations of each contender, and the native objective
    "iterations": {
        "native": 25,
        "native_lbfgs": 28,
        "sx_vm": 25,
        "mx_vm": 25,
        "jit-O1": 25,
        "jit-O2": 25,
    },
    "objective": -1610.71108522168,
    #: the floor of rhs_jac then: the torus inlined in one kernel (no separate jet)
    "floor_rhs_jac": {"ops": 431, "kernel_ns": 110.4528420000861, "floor_ns": 107.1304200004306},
}

#: Every objective of every contender must match the previous native one to this (relative): the
#: issue's "results stay as they are, to 1e-9 relative" (the limited-memory Hessian's optimum
#: differed by 1.8e-10 before the redesign too).
PAPER_RTOL = 1e-9

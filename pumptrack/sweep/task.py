"""What a worker does with one point: the flow of ``python -m pumptrack.solve`` (solve, passive
comparison, summary), returning the point's row instead of writing files.

The row holds the IPOPT status and every number of the point's summary.json, flattened (nested
keys joined by ``.``, list elements as ``[i]``), the point's wall and CPU time on the worker and
the worker's address. With ``keep_trajectory`` the trajectory.csv text comes back too, and with
``keep_solution`` the solution and IPOPT's multipliers, for a neighbour's warm start.
"""

from __future__ import annotations

import json
import socket
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from pumptrack import results
from pumptrack.evaluation import Evaluation
from pumptrack.guess import Guess
from pumptrack.nlp import WARM_START_OPTIONS, OcpResult
from pumptrack.pipeline import solve_problem
from pumptrack.scenarios.registry import for_track
from pumptrack.sweep.points import settings_of

#: IPOPT options for a start from a neighbour's solution and multipliers: that point is near,
#: not at, this problem's optimum, so the barrier starts small but not at the 1e-9 of a restart
#: of the same problem, and the point is pushed 1e-6 into the bounds. Measured on the paper's
#: OCP (README, "Parameter sweeps"): fewest iterations of the variants tried.
NEIGHBOUR_OPTIONS = {
    **WARM_START_OPTIONS,
    "mu_init": 1e-5,
    **{k: 1e-6 for k in WARM_START_OPTIONS if k.endswith(("_push", "_frac"))},
}
#: summary.json entries left out of a row: the unit of each trajectory.csv column
NOT_IN_ROW = ("trajectory_columns",)
#: the guide's entries left out of a row: its stretches (guide.csv's rows, one per feature the
#: run passes, not numbers of the point) and their units; its habits stay
GUIDE_NOT_IN_ROW = ("stretches", "columns")


def summary_row(summary: dict) -> dict[str, Any]:
    """A point's summary.json as the scalars of its row (:func:`flatten`)."""
    kept = {k: v for k, v in summary.items() if k not in NOT_IN_ROW}
    if "guide" in kept:
        kept["guide"] = {k: v for k, v in kept["guide"].items() if k not in GUIDE_NOT_IN_ROW}
    return flatten(json.loads(json.dumps(kept)))


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Scalars of a JSON value by path: ``{"a": {"b": [1, 2]}}`` -> ``{"a.b[0]": 1, ...}``."""
    if isinstance(value, dict):
        flat: dict[str, Any] = {}
        for key, item in value.items():
            flat.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
        return flat
    if isinstance(value, list):
        flat = {}
        for i, item in enumerate(value):
            flat.update(flatten(item, f"{prefix}[{i}]"))
        return flat
    return {prefix: value}


def _worker() -> str:
    """The Dask worker's address (the host name when called outside a worker)."""
    try:
        from distributed import get_worker

        return get_worker().address
    except ValueError:
        return socket.gethostname()


def _guess(opts: dict, settings, neighbour: dict | None) -> tuple[Guess | None, str | None]:
    """The initial guess: the neighbour's solution, else the [base] warm-start file, else None
    (the passive roll-out); and the id of the neighbour used."""
    solution = (neighbour or {}).get("solution")
    if solution is not None and len(solution["u"]) == settings.N:
        x, u, lam_x, lam_g = (
            np.asarray(solution[k], dtype=float) for k in ("x", "u", "lam_x", "lam_g")
        )
        return Guess(x, u, lam_x, lam_g, T=solution.get("T")), solution["id"]
    if opts.get("warm_start"):
        guess, _ = results.warm_start(Path(opts["warm_start"]), settings)
        return guess, None
    return None, None


def _trajectory_csv(result: OcpResult, evaluation: Evaluation) -> str:
    """The point's trajectory.csv, written by the same code as a solve's."""
    with tempfile.TemporaryDirectory(prefix="pumptrack-point-") as tmp:
        path = Path(tmp) / "trajectory.csv"
        results.write_trajectory(path, result, evaluation.optimum)
        return path.read_text(encoding="utf-8")


def solve_point(
    point_id: str,
    opts: dict,
    keep_trajectory: bool = False,
    keep_solution: bool = False,
    neighbour: dict | None = None,
) -> dict:
    """Solve one point; ``{"row": ..., "trajectory": text | None, "solution": ... | None}``.

    Raises on an unexpected error (Dask retries the task, then the sweep records the error); an
    IPOPT failure is a result like any other (its status in the row).
    """
    start, cpu = time.perf_counter(), time.process_time()
    settings = settings_of(opts)
    guess, warm_from = _guess(opts, settings, neighbour)
    # IPOPT's warm-start options only for IPOPT (fatrop refuses an "ipopt" entry)
    neighbour_ipopt = warm_from is not None and settings.solver == "ipopt"
    options = {"ipopt": NEIGHBOUR_OPTIONS} if neighbour_ipopt else None
    solved = solve_problem(settings, opts.get("backend", "native"), guess, solver_options=options,
                           scenarios=for_track(settings.track))  # fmt: skip
    result, evaluation = solved.result, solved.evaluation
    row = {
        "status": result.status,
        **summary_row(solved.summary),
        "point_seconds": time.perf_counter() - start,
        "point_cpu_seconds": time.process_time() - cpu,
        "worker": _worker(),
        "warm_from": warm_from,
    }
    solution = None
    if keep_solution and result.lam_x is not None and result.lam_g is not None:
        solution = {"id": point_id, "x": result.x, "u": result.u, "lam_x": result.lam_x,
                    "lam_g": result.lam_g, "T": result.T}  # fmt: skip
    return {
        "row": row,
        "trajectory": _trajectory_csv(result, evaluation) if keep_trajectory else None,
        "solution": solution,
    }

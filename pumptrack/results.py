"""What a solve reports: the summary numbers, and the result files a user opens.

``trajectory.csv`` has columns ``t,phi,dphi,l,dl,u,speed`` (SI units, u empty on the last row,
speed the bike's |dx^b/dt|); ``summary.json`` holds the paper's quantities, IPOPT's account,
the energy drift of the passive runs and every setting used. ``load_result`` reads both back
into an OcpResult, so that figures and report can be redrawn without solving again.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from pumptrack import dynamics
from pumptrack.ocp import OcpResult, OcpSettings
from pumptrack.params import Params
from pumptrack.passive import (
    PassiveRun,
    lap_time_reduction_percent,
    relative_energy_drift,
    time_to_reach,
)

#: Where the paper compares the speed gain [s] (Section III-C).
T_COMPARE = 2.89
TRAJECTORY_COLUMNS = ("t", "phi", "dphi", "l", "dl", "u", "speed")
#: The paper's reported figures, for side-by-side tables.
PAPER = {
    "phi_T": 2 * math.pi,
    "speed_0": 9.43,
    "delta_v": 1.49,
    "passive_l_max_time": 6.13,
    "passive_best": "l_max",  # "simulating with ... l_max results in the fastest motion"
    "delta_t": 1.13,
    "lap_time_reduction_percent": 18.43,
}


def speed_at(t: np.ndarray, speed: np.ndarray, when: float) -> float:
    """Speed at time ``when``, linearly interpolated on the grid."""
    if not t[0] <= when <= t[-1]:
        raise ValueError(f"t = {when} s lies outside the solution's [{t[0]}, {t[-1]}] s")
    return float(np.interp(when, t, speed))


def _max_drift(run: PassiveRun, params: Params, backend: str) -> float:
    """Largest |relative drift of K + U| along a passive run."""
    return float(np.max(np.abs(relative_energy_drift(run.trajectory, params, backend))))


def summarize(result: OcpResult, runs: list[PassiveRun]) -> dict:
    """The summary.json content."""
    s = result.settings
    speed = dynamics.kinematics(result.x, s.params).speed
    speed_0 = float(speed[0])
    speed_2_89 = speed_at(result.t, speed, T_COMPARE) if result.t[-1] >= T_COMPARE else None
    passive = {r.label: {"l0": r.l0, "time_to_phi_T": r.time_to_phi_T} for r in runs}
    arrived = [r for r in runs if r.time_to_phi_T is not None]
    best = min(arrived, key=lambda r: r.time_to_phi_T) if arrived else None
    drift = {r.label: _max_drift(r, s.params, result.backend) for r in runs}
    return {
        "phi_T": float(result.x[-1, 0]),
        "speed_0": speed_0,
        "speed_2_89": speed_2_89,
        "delta_v": None if speed_2_89 is None else speed_2_89 - speed_0,
        "objective": result.objective,
        "ipopt_status": result.status,
        "ipopt_success": result.success,
        "ipopt_iterations": result.iterations,
        "solve_seconds": result.solve_seconds,
        "build_seconds": result.build_seconds,
        "max_defect": result.max_defect,
        "backend": result.backend,
        "passive": passive,
        "passive_best": None if best is None else best.label,
        "passive_best_time": None if best is None else best.time_to_phi_T,
        "delta_t": None if best is None else best.time_to_phi_T - s.T,
        "lap_time_reduction_percent": lap_time_reduction_percent(runs, s.T),
        #: the passive times to the paper's phi(T) ~ 2 pi, for comparison with its 6.13 s
        "passive_time_to_2pi": {r.label: time_to_reach(r.trajectory, 2 * math.pi) for r in runs},
        "passive_energy_drift": {
            "duration_seconds": max(float(r.trajectory.t[-1]) for r in runs),
            "max_relative": drift,
        },
        "nlp_timings_seconds": result.timings,
        "settings": s.as_dict(),
        "paper": PAPER,
    }


def write_trajectory(path: Path, result: OcpResult) -> None:
    """trajectory.csv of the solution."""
    speed = dynamics.kinematics(result.x, result.settings.params).speed
    with path.open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(TRAJECTORY_COLUMNS)
        for k in range(result.x.shape[0]):
            u = repr(float(result.u[k])) if k < result.u.shape[0] else ""
            row = [repr(float(result.t[k])), *(repr(float(v)) for v in result.x[k])]
            writer.writerow([*row, u, repr(float(speed[k]))])


def write_summary(path: Path, summary: dict) -> None:
    """summary.json, with NaN/inf refused so that the file stays valid JSON."""
    path.write_text(json.dumps(summary, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def read_trajectory(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t (N+1,), x (N+1, 4) and u (N,) from a trajectory.csv; ValueError if malformed."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from exc
    if not rows or tuple(rows[0]) != TRAJECTORY_COLUMNS:
        raise ValueError(f"{path} is not a trajectory.csv (header {','.join(TRAJECTORY_COLUMNS)})")
    try:
        data = [[float(v) if v != "" else math.nan for v in row] for row in rows[1:]]
        table = np.array(data, dtype=float)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    if table.ndim != 2 or table.shape[0] < 2 or table.shape[1] != len(TRAJECTORY_COLUMNS):
        raise ValueError(f"{path}: expected at least 2 rows of {len(TRAJECTORY_COLUMNS)} columns")
    u = table[:-1, 5]
    if not (np.all(np.isfinite(table[:, :5])) and np.all(np.isfinite(u))):
        raise ValueError(f"{path}: non-finite or missing values")
    return table[:, 0], table[:, 1:5], u


def warm_start(path: Path, settings: OcpSettings) -> tuple[np.ndarray, np.ndarray]:
    """An initial guess from a previous trajectory.csv, interpolated onto this grid."""
    t, x, u = read_trajectory(path)
    grid = settings.h * np.arange(settings.N + 1)
    if t[-1] < grid[-1] - 1e-9:
        raise ValueError(f"{path} ends at t = {t[-1]} s, before T = {settings.T} s")
    xg = np.stack([np.interp(grid, t, x[:, i]) for i in range(4)], axis=1)
    ug = np.interp(grid[:-1], t[:-1], u)
    return xg, ug


def read_summary(path: Path) -> dict:
    """A summary.json as a dict; ValueError if it cannot be read or is not a summary."""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from exc
    if not isinstance(summary, dict) or "settings" not in summary:
        raise ValueError(f"{path} is not a pumptrack summary.json (no 'settings')")
    return summary


def settings_from_dict(d: dict) -> OcpSettings:
    """OcpSettings from its ``as_dict`` form (summary["settings"]); the derived N is ignored."""
    kwargs = {k: v for k, v in d.items() if k not in ("N", "params")}
    return OcpSettings(params=Params(**d["params"]), **kwargs)


def load_result(folder: Path) -> OcpResult:
    """The OcpResult of a results folder, from its summary.json and trajectory.csv."""
    summary = read_summary(folder / "summary.json")
    t, x, u = read_trajectory(folder / "trajectory.csv")
    try:
        settings = settings_from_dict(summary["settings"])
        if t.shape[0] != settings.N + 1:
            raise ValueError(f"trajectory.csv has {t.shape[0]} rows, N + 1 = {settings.N + 1}")
        return OcpResult(
            t=t,
            x=x,
            u=u,
            objective=summary["objective"],
            status=summary["ipopt_status"],
            success=summary["ipopt_success"],
            iterations=summary["ipopt_iterations"],
            solve_seconds=summary["solve_seconds"],
            build_seconds=summary["build_seconds"],
            backend=summary["backend"],
            max_defect=summary["max_defect"],
            timings=summary["nlp_timings_seconds"],
            settings=settings,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{folder / 'summary.json'}: missing or invalid entry ({exc})") from exc

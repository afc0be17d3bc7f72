"""What a solve reports: the summary numbers, and the result files a user opens.

``trajectory.csv`` has columns ``t,<s>,dist_m,d<s>,l,dl,u,speed,N,T,S,grip,P_link,P_int`` with
the track's coordinate name for s (``t,phi,dist_m,dphi,...`` on the paper's track; SI units, u
empty on the last row, ``dist_m`` the distance along the line from s = 0, speed the bike's
``|dx^b/dt|``, its speed along the line); ``summary.json`` holds the track (name, spec hash,
parameters), IPOPT's account, the passive comparison, the energy drift of the passive runs,
every setting used, the run's metre forms (``s_T_m``, ``distance_m``, ``target_m``, ``lap_m``:
:func:`pumptrack.result_files.in_metres`) and each scenario's entry
(:class:`pumptrack.scenario.Scenario`: on the paper's track, the paper's).
``load_result`` reads both back into an OcpResult, so that figures and report can be redrawn
without solving again.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np

from pumptrack import derived, layout, line_output, result_files, rideable, tracks
from pumptrack.arrays import FloatArray
from pumptrack.derived import Derived
from pumptrack.evaluation import Evaluation
from pumptrack.guess import Guess
from pumptrack.nlp import OcpResult, line_of
from pumptrack.params import Params
from pumptrack.passive import (
    GROUND_RIDE,
    FlyingCoast,
    PassiveRun,
    compared,
    lap_time_reduction_percent,
    reduction_note,
)
from pumptrack.problem import FREE_TIME, OcpSettings
from pumptrack.result_files import Column
from pumptrack.riders import Rider
from pumptrack.scenario import Scenario
from pumptrack.tracks import Track
from pumptrack.trajectory import LAP_TOL, Trajectory, lap_times, resample, time_to_reach

#: trajectory.csv's columns after the state, input and speed: the contact forces [N], the grip
#: [-] and the rider's powers [W] (pumptrack.derived), evaluated with the input held from there.
CONTACT_COLUMNS = ("N", "T", "S", "grip", "P_link", "P_int")


def column_units(track: Track, settings: OcpSettings | None = None) -> dict[str, str]:
    """Each trajectory.csv column's unit (summary.json's ``trajectory_columns``), a free
    line's columns after the others (:mod:`pumptrack.line_output`) when the settings have one.

    The last row's ``u`` is empty: an input is held over the interval that starts at its row.
    """
    s_unit = result_files.coordinate_unit(track)
    units = ("s", s_unit, result_files.DISTANCE_UNIT, f"{s_unit}/s", "m", "m/s",
             "m/s^2 (empty on the last row)", "m/s", "N", "N", "N", "1", "W", "W")  # fmt: skip
    own = dict(zip(trajectory_columns(track.coordinate), units, strict=True))
    line = None if settings is None else line_of(settings)
    return own if line is None else {**own, **line_output.column_units(line)}


def trajectory_columns(coordinate: str) -> tuple[str, ...]:
    """The header of trajectory.csv for a track coordinate (phi: t,phi,dist_m,dphi,l,dl,...)."""
    return ("t", coordinate, result_files.DISTANCE, f"d{coordinate}", "l", "dl", "u", "speed",
            *CONTACT_COLUMNS)  # fmt: skip


def summarize(
    result: OcpResult,
    runs: list[PassiveRun],
    evaluation: Evaluation,
    scenarios: tuple[Scenario, ...],
    coasts: list[FlyingCoast] | str,
) -> dict:
    """The summary.json content, from the solution, its passive runs and their evaluation, with
    an entry of each scenario that has one; ``coasts``: the passive runs with flight
    (:func:`pumptrack.passive.flying_coasts`), or why there are none."""
    s = result.settings
    track = s.track
    speed = evaluation.optimum.kin.speed
    T = result.T
    flying = {c.label: c for c in coasts} if isinstance(coasts, list) else {}
    times = {r.label: compared(r, flying.get(r.label)) for r in runs}
    passive = {
        r.label: {
            "l0": r.l0,
            "time_to_target": r.time_to_target,
            "reached": r.time_to_target is not None,
            "lap_times": (
                lap_times(r.trajectory, track.extent, _laps_done(result)) if track.closed else None
            ),
            **derived.summary(evaluation.passive[r.label], r.trajectory.x[:, 0], track),
            "rideable": rideable.judge(
                evaluation.passive[r.label], s, r.trajectory.x, r.trajectory.u
            ),  # fmt: skip
            "with_flight": flying[r.label].as_dict() if r.label in flying else None,
            #: the time the comparison reads, and of which ride: "with flight" where the coast
            #: flew (held on the ground it would need the ground to pull), else "ground"
            "compared_time": times[r.label][0],
            "compared_ride": times[r.label][1],
        }
        for r in runs
    }
    arrived = [(t, label) for label, (t, _) in times.items() if t is not None]
    best_time, best = min(arrived, key=lambda a: a[0]) if arrived else (None, None)
    drift = {r.label: float(np.max(np.abs(evaluation.drift(r.label)))) for r in runs}
    passive_duration = max(float(r.trajectory.t[-1]) for r in runs)
    s0 = float(result.x[0, 0])
    summary = {
        "track": track.as_dict(),
        "coordinate": track.coordinate,
        "objective_kind": s.objective,
        "T": T,
        "s_T": float(result.x[-1, 0]),
        "target": s.target,
        **result_files.in_metres(track, s0, float(result.x[-1, 0]), "s_T", s.target),
        "laps": (float(result.x[-1, 0]) - s0) / track.extent if track.closed else None,
        "lap_times": lap_times(result.trajectory(), track.extent) if track.closed else None,
        "speed_0": float(speed[0]),
        "speed_T": float(speed[-1]),
        "mean_speed": float(np.trapezoid(speed, result.t) / (result.t[-1] - result.t[0])),
        "speed_gain": float(speed[-1] - speed[0]),
        "mean_power_W": derived.mean_positive_power(evaluation.optimum),
        **derived.summary(evaluation.optimum, result.x[:, 0], track),
        "rideable": rideable.judge(evaluation.optimum, s, result.x, result.u),
        "objective": result.objective,
        "solver": s.solver,
        "solver_fallback_from": result.fallback_from,
        "ipopt_status": result.status,
        "ipopt_success": result.success,
        "ipopt_iterations": result.iterations,
        "solve_seconds": result.solve_seconds,
        "build_seconds": result.build_seconds,
        "max_defect": result.max_defect,
        "max_path_violation": result.max_path_violation,
        "backend": result.backend,
        "passive": passive,
        #: why the passive runs have no with_flight (None: they have)
        "passive_with_flight_note": None if isinstance(coasts, list) else coasts,
        "passive_best": best,
        "passive_best_time": best_time,
        "delta_t": None if best_time is None else best_time - T,
        "lap_time_reduction_percent": lap_time_reduction_percent([t for t, _ in times.values()], T),
        #: why there is no time reduction, when there is none
        "lap_time_reduction_note": reduction_note(
            [t for t, _ in times.values()], passive_duration, track.coordinate
        ),
        #: closed tracks: the passive times to one lap from the start
        "passive_time_to_lap": (
            {r.label: time_to_reach(r.trajectory, s0 + track.extent) for r in runs}
            if track.closed
            else None
        ),
        "passive_energy_drift": {
            "duration_seconds": passive_duration,
            "max_relative": drift,
        },
        "nlp_timings_seconds": result.timings,
        "settings": s.as_dict(),
        "trajectory_columns": column_units(track, s),
        "line": _line(result, evaluation.optimum),
    }
    for scenario in scenarios:
        entry = scenario.summary(result.t, speed, summary)
        if entry is not None:
            summary[scenario.name] = entry
    return summary


def _line(result: OcpResult, optimum: Derived) -> dict:
    """summary.json's ``line``: the mode, and on a free line what it chose."""
    line = line_of(result.settings)
    return {"mode": "fixed"} if line is None else line_output.summary(result, optimum, line)


def passive_label(label: str, run: dict) -> str:
    """A passive run's name in tables: its l0, and "flying" where its compared time is of the
    coast with flight (summary.json's passive[label])."""
    return f"{label}, flying" if run["compared_ride"] != GROUND_RIDE else label


def _laps_done(result: OcpResult) -> int:
    """Completed laps of the optimum (closed tracks): how many lap times a passive run gets."""
    track = result.settings.track
    return int(np.floor((result.x[-1, 0] - result.x[0, 0]) / track.extent + LAP_TOL))


def write_trajectory(path: Path, result: OcpResult, optimum: Derived) -> None:
    """trajectory.csv of the solution, with its derived quantities (``optimum``)."""
    c, x = optimum.contact, result.x
    track = result.settings.track
    dist = result_files.distance_column(track, x[:, 0]).values
    values = (result.t, x[:, 0], dist, *x[:, 1 : layout.N_STATE].T, np.append(result.u, np.nan),
              optimum.kin.speed, c.normal, c.along, c.lateral, c.grip, c.power_link,
              c.power_internal)  # fmt: skip
    units = column_units(track)
    own = [Column(n, unit, v) for (n, unit), v in zip(units.items(), values, strict=True)]
    line = line_of(result.settings)
    more = [] if line is None else line_output.columns(result, optimum, line)
    result_files.write_trajectory(path, own + more)


def read_trajectory(path: Path) -> tuple[FloatArray, FloatArray, FloatArray]:
    """t (N+1,), x (N+1, 4) and u (N,) from a trajectory.csv; a run on a free line's (its
    columns after the others, :mod:`pumptrack.line_output`) x (N+1, 7) and u (N, 2), (u, v).
    ValueError if malformed."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from exc
    columns = trajectory_columns(rows[0][1]) if rows and len(rows[0]) > 1 else ()
    header = tuple(rows[0]) if rows else ()
    line = header[len(columns) :]
    free = len(line) == len(line_output.LINE_COLUMNS) and line[-1] == line_output.LINE_COLUMNS[-1]
    if not rows or header[: len(columns)] != columns or (line and not free):
        header_text = ",".join(trajectory_columns("s"))
        raise ValueError(f"{path} is not a trajectory.csv (header {header_text}, s the coordinate)")
    try:
        data = [[float(v) if v != "" else math.nan for v in row] for row in rows[1:]]
        table = np.array(data, dtype=float)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc
    if table.ndim != 2 or table.shape[0] < 2 or table.shape[1] != len(header):
        raise ValueError(f"{path}: expected at least 2 rows of {len(header)} columns")
    c = columns[1]
    names = [c, f"d{c}", "l", "dl", *line[: len(layout.LINE_STATE)]]
    x = table[:, [header.index(name) for name in names]]
    u = table[:-1, [header.index(name) for name in ("u", *line[3:4])]]
    u = u[:, 0] if u.shape[1] == 1 else u
    if not (np.all(np.isfinite(table[:, 0])) and np.all(np.isfinite(x))
            and np.all(np.isfinite(u))):  # fmt: skip
        raise ValueError(f"{path}: non-finite or missing values")
    return table[:, 0], x, u


WARM_START_FILE = "warm_start.json"


def write_warm_start(path: Path, result: OcpResult) -> None:
    """warm_start.json: the solution's decision vector and IPOPT's multipliers, with the
    settings they belong to (read by ``--warm-start``)."""
    data = {
        "settings": result.settings.as_dict(),
        "fingerprint": result.settings.fingerprint(),
        "T": result.T,
        "x": result.x.tolist(),
        "u": result.inputs.tolist(),
        "lam_x": None if result.lam_x is None else result.lam_x.tolist(),
        "lam_g": None if result.lam_g is None else result.lam_g.tolist(),
    }
    path.write_text(json.dumps(data, allow_nan=False) + "\n", encoding="utf-8")


def warm_start(path: Path, settings: OcpSettings) -> tuple[Guess, str | None]:
    """An initial guess from a previous run's trajectory.csv (or its folder), and a notice.

    When the run's warm_start.json belongs to the same problem (the settings' fingerprint:
    then the NLP's dimensions are the same too), its exact point and the solver's multipliers
    are used (a restart from an optimum then takes one iteration). Otherwise (other limits,
    another objective, another N, ...) the trajectory is resampled onto this grid, without
    multipliers, and the notice says so.
    """
    if path.is_dir():
        path = path / "trajectory.csv"
    saved = path.parent / WARM_START_FILE
    if saved.is_file():
        try:
            data = json.loads(saved.read_text(encoding="utf-8"))
            same = data.get("fingerprint") == settings.fingerprint()
            if same and data["lam_x"] is not None:
                x, u, lam_x, lam_g = (
                    np.asarray(data[k], dtype=float) for k in ("x", "u", "lam_x", "lam_g")
                )
                return Guess(x, u, lam_x, lam_g, T=data.get("T")), None
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ValueError(f"{saved}: not a pumptrack warm_start.json ({exc})") from exc
    t, x, u = read_trajectory(path)
    T = settings.T
    if settings.target is not None:  # free time, continuation: the run up to the target
        reached = time_to_reach(Trajectory(t, x, u), settings.target)
        if reached is None:
            raise ValueError(f"{path} never reaches the target {settings.target:g}")
        T = reached
    elif t[-1] < T - 1e-9:
        raise ValueError(f"{path} ends at t = {t[-1]} s, before T = {T} s")
    on_grid = resample(Trajectory(t, x, u), T / settings.N * np.arange(settings.N + 1))
    notice = (
        f"warm start: {path} is from another problem (or has no multipliers): its states are "
        f"interpolated onto this grid (N = {settings.N}, h = {T / settings.N:g} s) with its "
        "inputs held, the solver's multipliers start afresh"
    )
    x, u = on_grid.x, on_grid.u
    if settings.line == "fixed" and x.shape[1] != layout.N_STATE:  # a run on a free line
        x, u = x[:, : layout.N_STATE], u[:, 0]
        notice += "; its free line is left out (this run rides the track file's path)"
    return Guess(x, u, T=T if settings.free_time else None), notice


def read_summary(path: Path) -> dict:
    """A summary.json as a dict; ValueError if it cannot be read or is not a summary."""
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"cannot read {path}: {exc}") from exc
    if not isinstance(summary, dict) or "settings" not in summary:
        raise ValueError(f"{path} is not a pumptrack summary.json (no 'settings')")
    return summary


def track_from_dict(d: dict) -> Track:
    """The track of a summary's ``track`` entry (its source and parameter values)."""
    source = d["source"]
    name = source.removeprefix("builtin:") if source.startswith("builtin:") else source
    return tracks.load(name, d["parameters"])


def settings_from_dict(d: dict) -> OcpSettings:
    """OcpSettings from its ``as_dict`` form (summary["settings"]); what the objective derives
    (distance: N = T / h; free time: T and h) is ignored."""
    free_time = d.get("objective", "distance") in FREE_TIME
    dropped = ("params", "track", "rider", "N", "v0_m_s", *(("T", "h") if free_time else ()))
    kwargs = {k: v for k, v in d.items() if k not in dropped}
    rider = Rider.from_dict(d["rider"]) if d.get("rider") else None
    return OcpSettings(params=Params(**d["params"]), track=track_from_dict(d["track"]),
                       rider=rider, **kwargs)  # fmt: skip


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
            u=u if u.ndim == 1 else u[:, 0],
            line_input=None if u.ndim == 1 else u[:, 1],
            objective=summary["objective"],
            status=summary["ipopt_status"],
            success=summary["ipopt_success"],
            iterations=summary["ipopt_iterations"],
            solve_seconds=summary["solve_seconds"],
            build_seconds=summary["build_seconds"],
            backend=summary["backend"],
            max_defect=summary["max_defect"],
            max_path_violation=summary.get("max_path_violation", 0.0),
            timings=summary["nlp_timings_seconds"],
            settings=settings,
        )
    except (KeyError, TypeError, ValueError) as exc:
        raise ValueError(f"{folder / 'summary.json'}: missing or invalid entry ({exc})") from exc

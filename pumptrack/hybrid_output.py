"""What a hybrid roll-out reports: trajectory.csv (with a ``phase`` column) and summary.json.

Every row of trajectory.csv is a state of the run in SI units; an event gives two rows at its
time, before and after (their ``phase`` differs, or at a rebound the gap rate). The columns are
``t,phase,<s>,dist_m,d<s>,gap,dgap,l,dl,u,bike_x,bike_z,rider_x,rider_z,speed,N,P,K,U,E`` (named
after the track's coordinate: ``t,phase,x,dist_m,dx,...`` on the rollers; ``dist_m`` the
distance along the line from s = 0 to s, in flight to the point under the bike); ``N`` is empty
in flight, ``u`` is held from its row on, ``P`` is the rider's power on K + U (on the ground the
link power ``(F_r . n) l'``, in flight that of the force pair ``F_r . (v_r - v_b)``).
summary.json holds the phases and the events (their s also in metres along the line:
``s0_m``, ``s1_m``, ``s_m``) with the energy each event changed, the time to the target, the
run's metre forms (``s_final_m``, ``distance_m``, ``target_m``, ``lap_m``, and ``v0_m_s``, the
start's speed along the line) and the energy account (the rider's work and the rolling and air
losses by the trapezoidal rule over each step, with the step's u at both ends).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pumptrack import dynamics, layout, result_files
from pumptrack.event_rollout import FLIGHT, GROUND, LANDING, HybridRun, HybridSettings
from pumptrack.hybrid_model import HybridModel
from pumptrack.result_files import Column
from pumptrack.tracks import start
from pumptrack.tracks.arclength import arc_length


@dataclass(frozen=True)
class RunTable:
    """The derived columns of a run's rows."""

    bike: np.ndarray  #: (n, 3) [m]
    rider: np.ndarray  #: (n, 3) [m]
    speed: np.ndarray  #: the bike's speed ``|v_b|`` [m/s]
    normal: np.ndarray  #: N on the ground [N], NaN in flight
    power: np.ndarray  #: the rider's power on K + U [W] (u held from the row on)
    power_end: np.ndarray  #: (n - 1,) the same at the end of each step, with the step's u
    power_link: np.ndarray  #: the link power (F_r . n) l' [W], on the ground and in flight
    force_link: np.ndarray  #: the rider's push along the link F_r . n [N], ground and flight
    loss: np.ndarray  #: the power lost to rolling resistance and the air [W]
    loss_end: np.ndarray  #: (n - 1,) the same at the end of each step, with the step's u
    kinetic: np.ndarray  #: [J]
    potential: np.ndarray  #: [J]

    @property
    def energy(self) -> np.ndarray:
        """K + U [J]."""
        return self.kinetic + self.potential


def _contact(model: HybridModel, xf: np.ndarray, u: np.ndarray) -> dynamics.Contact:
    x = xf[:, list(layout.GROUND_IN_FLIGHT)]
    return dynamics.contact(x, u, model.params, model.backend, model.track)


def _powers(
    model: HybridModel, xf: np.ndarray, u: np.ndarray, mode: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The rider's power on K + U and the power lost (rolling, air) at states xf with inputs u
    in the phases ``mode``: d(K + U)/dt = first - second."""
    kin = model.kinematics(xf, u)
    power, loss = kin["P_int"][:, 0], kin["P_air"][:, 0]
    ground = mode == GROUND
    if np.any(ground):
        contact = _contact(model, xf[ground], u[ground])
        power[ground] = contact.power_link
        loss[ground] = contact.power_rolling + contact.power_air
    return power, loss


def table(model: HybridModel, run: HybridRun) -> RunTable:
    """Evaluate positions, speeds, N, powers and energies at every row (batched)."""
    kin = model.kinematics(run.x, run.u)
    ground = run.mode == GROUND
    normal = np.full(run.t.shape, np.nan)
    power_link, force_link = kin["P_link"][:, 0].copy(), kin["F_link"][:, 0].copy()
    if np.any(ground):
        contact = _contact(model, run.x[ground], run.u[ground])
        normal[ground] = contact.normal
        power_link[ground], force_link[ground] = contact.power_link, contact.force_link
    power, loss = _powers(model, run.x, run.u, run.mode)
    power_end, loss_end = _powers(model, run.x[1:], run.u[:-1], run.mode[:-1])
    return RunTable(
        bike=kin["bike"],
        rider=kin["rider"],
        speed=np.linalg.norm(kin["v_bike"], axis=1),
        normal=normal,
        power=power,
        power_end=power_end,
        power_link=power_link,
        force_link=force_link,
        loss=loss,
        loss_end=loss_end,
        kinetic=kin["kinetic"][:, 0],
        potential=kin["potential"][:, 0],
    )


def columns(coordinate: str) -> tuple[str, ...]:
    """The header of trajectory.csv."""
    c = coordinate
    return ("t", "phase", c, result_files.DISTANCE, f"d{c}", "gap", "dgap", "l", "dl", "u",
            "bike_x", "bike_z", "rider_x", "rider_z", "speed", "N", "P", "K", "U", "E")  # fmt: skip


def column_units(model: HybridModel) -> dict[str, str]:
    """Each column's unit (summary.json's ``trajectory_columns``)."""
    track = model.track
    s_unit = result_files.coordinate_unit(track)
    units = ("s", "ground | flight", s_unit, result_files.DISTANCE_UNIT, f"{s_unit}/s", "m",
             "m/s", "m", "m/s", "m/s^2 (held from the row on)", "m", "m", "m", "m", "m/s",
             "N (empty in flight)", "W", "J", "J", "J")  # fmt: skip
    return dict(zip(columns(track.coordinate), units, strict=True))


def write_trajectory(path: Path, model: HybridModel, run: HybridRun, tab: RunTable) -> None:
    """trajectory.csv."""
    dist = result_files.distance_column(model.track, run.x[:, 0]).values
    values = (run.t, run.mode, run.x[:, 0], dist, *run.x[:, 1:].T, run.u, tab.bike[:, 0],
              tab.bike[:, 2], tab.rider[:, 0], tab.rider[:, 2], tab.speed, tab.normal, tab.power,
              tab.kinetic, tab.potential, tab.energy)  # fmt: skip
    units = column_units(model)
    result_files.write_trajectory(
        path, [Column(n, unit, v) for (n, unit), v in zip(units.items(), values, strict=True)]
    )


def _work(run: HybridRun, start: np.ndarray, end: np.ndarray) -> float:
    """The trapezoidal rule over each step (events take none) of a power [W]: work [J]."""
    return float(np.sum(np.diff(run.t) * (start[:-1] + end) / 2))


def _none_if_nan(value: float) -> float | None:
    return None if not np.isfinite(value) else float(value)


def summarize(
    model: HybridModel, run: HybridRun, tab: RunTable, settings: HybridSettings, extra: dict
) -> dict:
    """summary.json's content; ``extra`` (settings as given, scenario, provenance) is merged."""
    flights = [p for p in run.phases if p.mode == FLIGHT]
    landings = [e for e in run.events if e.kind == LANDING]
    in_flight = run.mode == FLIGHT
    ground_n = tab.normal[~np.isnan(tab.normal)]
    l_col = layout.FLIGHT_STATE.index("l")
    lost = float(-sum(e.energy_change for e in landings))
    work, losses = _work(run, tab.power, tab.power_end), _work(run, tab.loss, tab.loss_end)
    track = model.track
    s_all = [*(p.s0 for p in run.phases), *(p.s1 for p in run.phases), *(e.s for e in run.events)]
    arc = arc_length(track, [*s_all, *run.x[:, 0]])

    def at(s: float) -> float:
        return float(arc.metres(s))

    return {
        "track": model.track.as_dict(),
        "coordinate": model.track.coordinate,
        "params": model.params.as_dict(),
        "backend": model.backend,
        "phases": [{**p.as_dict(), "s0_m": at(p.s0), "s1_m": at(p.s1)} for p in run.phases],
        "events": [{**e.as_dict(), "s_m": at(e.s)} for e in run.events],
        "time_to_target": run.time_to_target,
        "end": run.end,
        "t_final": float(run.t[-1]),
        "s_final": float(run.x[-1, 0]),
        **result_files.in_metres(track, float(run.x[0, 0]), float(run.x[-1, 0]), "s_final",
                                 settings.target),  # fmt: skip
        "v0_m_s": start.speed_along_line(track, run.x[0]),
        "speed_final": float(tab.speed[-1]),
        "flight": {
            "count": len(flights),
            "airtime_s": float(sum(p.t1 - p.t0 for p in flights)),
            "max_gap_m": float(np.max(run.x[in_flight, layout.FLIGHT_GAP], initial=0.0)),
        },
        "ground": {
            "N_min_N": _none_if_nan(np.min(ground_n)) if ground_n.size else None,
            "N_max_N": _none_if_nan(np.max(ground_n)) if ground_n.size else None,
            "pulls": [{"t0": a, "t1": b} for a, b in run.pulls],
        },
        "energy": {
            "initial_J": float(tab.energy[0]),
            "final_J": float(tab.energy[-1]),
            "lost_at_landings_J": lost,
            "rider_work_J": work,
            "rolling_and_air_J": losses,
            "balance_residual_J": float(tab.energy[-1] - tab.energy[0] + lost + losses - work),
        },
        "l_range_m": [float(np.min(run.x[:, l_col])), float(np.max(run.x[:, l_col]))],
        "settings": {
            "h": settings.h,
            "e": settings.e,
            "jumps": settings.jumps,
            "t_end": settings.t_end,
            "target": settings.target,
            "t_max": settings.t_max,
        },
        "trajectory_columns": column_units(model),
        **extra,
    }


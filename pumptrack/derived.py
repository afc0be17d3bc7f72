"""What follows from a run's states and inputs, evaluated once: kinematics, contact, work.

Every output (trajectory.csv, summary.json, the figures, the report) reads one :class:`Derived`
of the optimum and one per passive run, instead of evaluating the same states again.

At the grid points the input is the one held over the interval that starts there (the last
point takes the last interval's). Work is the integrator's own quadrature: over each RK4 step
of size h, ``h/6 (P_1 + 2 P_2 + 2 P_3 + P_4)`` with P at the four stages, which is what RK4
gives for the energy of an augmented state W' = P; so
``Delta(K + U) = W_link - W_rolling - W_air`` closes to the integrator's accuracy. Extremes of
N and grip are taken over the grid points and the stages; the grip a line needs, ``|(S, T)| / N``,
grows without bound as N nears 0 (2e8 on a crest ridden at N = 0), so it is reported, and
drawn, only where the ground carries at least :data:`GRIP_MIN_LOAD` of the weight.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pumptrack import dynamics
from pumptrack.arrays import FloatArray
from pumptrack.integrator import STAGE_OFFSETS, STAGE_WEIGHTS, stages
from pumptrack.params import Params
from pumptrack.tracks import Track
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.surface_line import SurfaceLine

#: What riders deliver: elite BMX riders' peak pedalling power, 1539 +- 148 W over 50 m sprints
#: (Rylands, Roberts, Cheetham, Baker, JEPonline 16(3):40-50, 2013, SRM power meter).
RIDER_PEAK_POWER_W = 1539.0
#: The share of the weight (m_b + m_r) g the ground must carry for the grip a line needs to be
#: reported (summary.json, report.md) and drawn (contact.png): below it the ratio says nothing.
GRIP_MIN_LOAD = 0.1


@dataclass(frozen=True)
class Derived:
    """Derived quantities of one run (grid points unless named otherwise)."""

    t: FloatArray  #: (N+1,) [s]
    u_nodes: FloatArray  #: (N+1,) input at each grid point [m/s^2]
    kin: dynamics.Kinematics
    contact: dynamics.Contact
    stage_t: FloatArray  #: (N, 4) times of the RK4 stages [s]
    stage_s: FloatArray  #: (N, 4) the track coordinate at the RK4 stages
    stage_contact: dynamics.Contact  #: at the stages, shape (N, 4)
    work_link: FloatArray  #: (N+1,) cumulative rider link work [J]
    #: (N+1,) cumulative positive link work [J]: what the rider puts in (the quadrature of
    #: max(P_link, 0) over the stages)
    work_link_positive: FloatArray
    work_internal: FloatArray  #: (N+1,) cumulative work of the internal force pair [J]
    work_rolling: FloatArray  #: (N+1,) cumulative energy lost to rolling resistance [J]
    work_air: FloatArray  #: (N+1,) cumulative energy lost to air drag [J]
    weight: float  #: (m_b + m_r) g [N]

    @property
    def energy(self) -> FloatArray:
        """K + U at the grid points [J]."""
        return self.kin.kinetic + self.kin.potential

    @property
    def energy_residual(self) -> FloatArray:
        """``K + U - (K + U)(0) - W_link + W_rolling + W_air`` [J]: zero for the exact dynamics
        (with or without losses, whatever the rider does), so the integrator's error."""
        balance = self.work_link - self.work_rolling - self.work_air
        return self.energy - self.energy[0] - balance


def _stages(x: FloatArray, u: FloatArray, h: float, params, backend, track) -> FloatArray:
    """States at the four RK4 stages of every interval, shape (N, 4, n_x)."""
    states, _ = stages(lambda w, uu: dynamics.rhs(w, uu, params, backend, track), x[:-1], u, h)
    return np.stack(states, axis=1)


def _held(u: FloatArray) -> FloatArray:
    """Inputs at the grid points: each interval's at its start, the last one's at the end."""
    return np.concatenate([u, u[-1:]]) if u.size else np.zeros((1, *u.shape[1:]))


def evaluate(
    t: FloatArray,
    x: FloatArray,
    u: FloatArray,
    h: float,
    params: Params,
    track: Track | SurfaceLine,
    backend: str = "native",
) -> Derived:
    """The derived quantities of states x (N+1, 4) under inputs u (N,) with RK4 steps h; on a
    free line (``track`` its SurfaceLine) x (N+1, 7) and u (N, 2), u_nodes the rider's."""
    held = _held(u)
    u_nodes = held if held.ndim == 1 else held[:, 0]
    kin = dynamics.kinematics(x, params, backend, track)
    contact = dynamics.contact(x, held, params, backend, track)
    stages = _stages(x, u, h, params, backend, track)
    n = u.shape[0]
    stage_u = np.repeat(u[:, None], 4, axis=1)
    stage_contact = dynamics.contact(stages, stage_u, params, backend, track)
    weights = h * np.asarray(STAGE_WEIGHTS)

    def cumulative(power: FloatArray) -> FloatArray:
        return np.concatenate([[0.0], np.cumsum(power @ weights)])

    return Derived(
        t=t,
        u_nodes=u_nodes,
        kin=kin,
        contact=contact,
        stage_t=t[:n, None] + h * np.asarray(STAGE_OFFSETS)[None, :],
        stage_s=stages[..., 0],
        stage_contact=stage_contact,
        work_link=cumulative(stage_contact.power_link),
        work_link_positive=cumulative(np.maximum(stage_contact.power_link, 0.0)),
        work_internal=cumulative(stage_contact.power_internal),
        work_rolling=cumulative(stage_contact.power_rolling),
        work_air=cumulative(stage_contact.power_air),
        weight=(params.m_b + params.m_r) * params.g_grav,
    )


def grip_shown(normal: FloatArray, grip: FloatArray, weight: float) -> FloatArray:
    """The grip a line needs where the ground carries at least GRIP_MIN_LOAD of the weight,
    NaN elsewhere (in flight, where the ground pulls, where N nears 0)."""
    return np.where(normal >= GRIP_MIN_LOAD * weight, grip, np.nan)


def _over_all(d: Derived, name: str) -> tuple[FloatArray, FloatArray]:
    """A contact quantity at the grid points and the stages, with the matching times."""
    values = np.concatenate([getattr(d.contact, name), getattr(d.stage_contact, name).ravel()])
    return values, np.concatenate([d.t, d.stage_t.ravel()])


def _grip_peak(d: Derived, s: FloatArray, track: Track) -> dict:
    """The largest grip shown (grid points and stages), its time and its distance along the
    line [m]; None where the ground never carries GRIP_MIN_LOAD of the weight."""
    normal, times = _over_all(d, "normal")
    grip = grip_shown(normal, _over_all(d, "grip")[0], d.weight)
    if np.isnan(grip).all():
        return {"grip_max": None, "grip_max_t": None, "grip_max_dist_m": None}
    k = int(np.nanargmax(grip))
    at = np.concatenate([s, d.stage_s.ravel()])[k]
    return {
        "grip_max": float(grip[k]),
        "grip_max_t": float(times[k]),
        "grip_max_dist_m": float(arc_length(track, [at]).metres(at)),
    }


def work_by_lap(d: Derived, s: FloatArray, track: Track) -> list[float] | None:
    """Link work in each completed lap of a closed track [J] (laps cut at grid points)."""
    if not track.closed:
        return None
    laps = np.floor((s - s[0]) / track.extent).astype(int)
    edges = [0, *[int(np.argmax(laps >= k)) for k in range(1, int(laps.max()) + 1)]]
    return [
        float(d.work_link[b] - d.work_link[a]) for a, b in zip(edges[:-1], edges[1:], strict=True)
    ]


def summary(d: Derived, s: FloatArray, track: Track) -> dict:
    """summary.json's ``contact``, ``rider`` and ``losses`` entries of one run."""
    normal, times = _over_all(d, "normal")
    k_min, k_max = int(np.argmin(normal)), int(np.argmax(normal))
    stage = d.stage_contact
    return {
        "contact": {
            "normal_force_min_N": float(normal[k_min]),
            "normal_force_min_t": float(times[k_min]),
            "normal_force_max_N": float(normal[k_max]),
            **_grip_peak(d, s, track),
            "lift_off": bool(normal[k_min] < 0),
        },
        "rider": {
            "work_link_J": float(d.work_link[-1]),
            "work_internal_J": float(d.work_internal[-1]),
            "power_link_max_W": float(max(d.contact.power_link.max(), stage.power_link.max())),
            "power_internal_max_W": float(
                max(d.contact.power_internal.max(), stage.power_internal.max())
            ),
            "work_by_lap_J": work_by_lap(d, s, track),
        },
        "losses": {"rolling_J": float(d.work_rolling[-1]), "air_J": float(d.work_air[-1])},
    }


def mean_positive_power(d: Derived) -> float:
    """The mean positive link power over the run [W]: positive link work / duration."""
    return float(d.work_link_positive[-1] / (d.t[-1] - d.t[0]))

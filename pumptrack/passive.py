"""The passive comparison: u = 0 roll-outs and the time they need to reach the optimum's target.

The target is the optimum's s(T) for the distance objective and the free-time problems' s_target
(the same thing there), the passive runs step with the optimum's h over HORIZON_FACTOR times its
T; a run that never gets there within it is reported as not reached (time None).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from pumptrack import layout
from pumptrack.event_rollout import HybridSettings
from pumptrack.event_rollout import simulate as roll_out_with_flight
from pumptrack.hybrid_model import HybridModel, flight_unsupported
from pumptrack.nlp import OcpResult
from pumptrack.params import Params
from pumptrack.rollout import simulate
from pumptrack.tracks import Track
from pumptrack.tracks.start import l_names
from pumptrack.trajectory import Trajectory, time_to_reach

#: How much longer than the optimum's horizon a passive run may take before it counts as stalled.
HORIZON_FACTOR = 4.0


@dataclass(frozen=True)
class PassiveRun:
    """A u = 0 run from x0 with l0 replaced."""

    label: str  #: "l_min", "l_mid" or "l_max"
    l0: float  #: initial (and constant) link length [m]
    time_to_target: float | None  #: first time s reaches the target [s]; None if never
    trajectory: Trajectory



def passive_runs(
    x0: tuple[float, float, float, float],
    l_bounds: tuple[float, float],
    target: float,
    T: float,
    h: float,
    params: Params | None = None,
    backend: str = "native",
    track: Track | None = None,
) -> list[PassiveRun]:
    """Roll-outs with u = 0 from l0 in {l_min, (l_min + l_max)/2, l_max}
    (:func:`pumptrack.tracks.start.l_names`)."""
    n = int(np.ceil(HORIZON_FACTOR * T / h))
    runs = []
    for label, l0 in l_names(l_bounds).items():
        start = np.array(x0, dtype=float)
        start[layout.STATE_L], start[layout.STATE_L + 1] = l0, 0.0
        traj = simulate(start, np.zeros(n), h, params, backend, track)
        runs.append(PassiveRun(label, l0, time_to_reach(traj, target), traj))
    return runs


def runs_for(result: OcpResult) -> list[PassiveRun]:
    """The passive runs an optimum is compared with: same x0 (periodic: the lap's entry state,
    its speed being free), T, h, model and target."""
    s = result.settings
    target = float(result.x[-1, 0]) if s.target is None else s.target  # the free-time target
    x0 = tuple(result.x[0]) if s.objective == "periodic" else s.initial_state
    return passive_runs(
        x0, s.l_bounds, target, result.T, result.h, s.params, result.backend, s.track
    )



@dataclass(frozen=True)
class FlyingCoast:
    """A passive run of a model whose ground only pushes: where the ground would have to pull,
    the coasting bike flies and lands (plastic impact), as ``simulate --jumps`` rolls it out."""

    label: str  #: the ground run's label ("l_min", ...)
    time_to_target: float | None  #: [s]; None if it never gets there
    flights: int
    landing_loss_J: float  #: K + U lost at the landings [J] (>= 0)
    end: str  #: why the roll-out stopped

    def as_dict(self) -> dict:
        """summary.json's passive run's ``with_flight``."""
        return {
            "time_to_target": self.time_to_target,
            "reached": self.time_to_target is not None,
            "flights": self.flights,
            "landing_loss_J": self.landing_loss_J,
            "end": self.end,
        }


def flying_coasts(result: OcpResult, runs: list[PassiveRun]) -> list[FlyingCoast] | str:
    """The passive runs again with flight where the ground would pull, for a run whose ground
    only pushes (the realistic model); a sentence why not otherwise (the ideal model, whose
    ground may pull; a track without a flight model)."""
    s = result.settings
    if s.min_normal_force is None:
        return "the model's ground may pull: the coast stays on the ground"
    if why := flight_unsupported(s.track):
        return f"no flight on this track ({why})"
    model = HybridModel(s.track, s.params, "native" if result.backend == "native" else "python")
    target = float(result.x[-1, 0]) if s.target is None else s.target
    settings = HybridSettings(h=result.h, e=0.0, jumps=True, target=target,
                              t_max=HORIZON_FACTOR * result.T)  # fmt: skip
    coasts = []
    for run in runs:
        x0 = run.trajectory.x[0]
        ride = roll_out_with_flight(model, x0, None, settings)
        coasts.append(FlyingCoast(
            label=run.label,
            time_to_target=ride.time_to_target,
            flights=sum(e.kind == "lift-off" for e in ride.events),
            landing_loss_J=-sum((e.energy_change for e in ride.events if e.kind == "landing"), 0.0),
            end=ride.end,
        ))  # fmt: skip
    return coasts


#: Which ride a passive comparison reads: the run held on the ground, or its flying coast.
GROUND_RIDE, FLYING_RIDE = "ground", "with flight"


def compared(run: PassiveRun, coast: FlyingCoast | None) -> tuple[float | None, str]:
    """A passive run's time to the target as the comparison reads it, and the ride it is of:
    the flying coast's where the bike flew (the ground would have had to pull, so the run held
    on the ground cannot happen), the ground run's otherwise (the same ride then, up to the
    arrival's interpolation)."""
    if coast is not None and coast.flights > 0:
        return coast.time_to_target, FLYING_RIDE
    return run.time_to_target, GROUND_RIDE


def lap_time_reduction_percent(times: Sequence[float | None], T: float) -> float | None:
    """100 (t_passive - T) / t_passive for the fastest passive run (``times``: each run's time
    to the target, None where it never arrives).

    None when no passive run arrives, or when the target is no further than the start (a passive
    run is there at t = 0, so there is no time to compare).
    """
    arrived = [t for t in times if t is not None]
    if not arrived or min(arrived) <= 0.0:
        return None
    best = min(arrived)
    return 100.0 * (best - T) / best


def reduction_note(
    times: Sequence[float | None], duration: float, coordinate: str
) -> str | None:
    """Why :func:`lap_time_reduction_percent` has no value (None when it has one); ``duration``:
    how long the passive runs went on [s]."""
    arrived = [t for t in times if t is not None]
    if not arrived:
        return f"no passive run reaches the optimum's {coordinate} within {duration:.4g} s"
    if min(arrived) <= 0.0:
        return f"the optimum's {coordinate}(T) is not ahead of the start: no time to compare"
    return None

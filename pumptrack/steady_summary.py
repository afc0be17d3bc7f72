"""What summary.json and the terminal say of a periodic solve: the continuation's outcome, the
entry speed, and the coasting comparison from the lap's entry state."""

from __future__ import annotations

from pumptrack import dynamics
from pumptrack.nlp import OcpResult
from pumptrack.passive import PassiveRun
from pumptrack.problem import OcpSettings
from pumptrack.steady import Continuation, Outcome, describe, guess_of
from pumptrack.trajectory import values_at


def summary(
    settings: OcpSettings, result: OcpResult, outcome: Outcome | None, runs: list[PassiveRun]
) -> dict:
    """summary.json's ``periodic``: the outcome (a warm-started run: its one solve), the entry
    speed and the coasting comparison: u = 0 from the lap's entry state with the losses, how far
    (in laps) and how fast the bike gets in T."""
    if outcome is None:  # a warm-started run: its one solve
        c = Continuation(settings, result.backend, guess_of(result), 1.0)
        c.record(1.0, result)
        outcome = Outcome(result, result.success, c, describe(settings, result, True, c))
    info = dict(outcome.info)
    s0, T, lap = float(result.x[0, 0]), result.T, settings.track.extent
    params, track, backend = result.settings.params, settings.track, result.backend
    info["entry_speed_m_s"] = float(dynamics.kinematics(result.x[:1], params, backend, track)
                                    .speed[0])  # fmt: skip
    coasting = {}
    for run in runs:
        traj = run.trajectory
        at_T = values_at(T, traj.t, traj.x)
        end = dynamics.kinematics(at_T[None, :], params, backend, track)
        coasting[run.label] = {
            "l0": run.l0,
            "laps_in_T": (at_T[0] - s0) / lap,
            "speed_at_T_m_s": float(end.speed[0]),
            "time_to_lap_s": run.time_to_target,
        }
    info["coasting"] = coasting
    return info


def answer(info: dict) -> str:
    """One line: no steady lap at these losses, the largest loss scale that holds one."""
    lo, hi = info["max_loss_scale_bracket"]
    at = info["max_loss_scale_at_lap_time_s"]
    return (
        f"no steady lap at the full losses{'' if at is None else f' (lap time {at:.4g} s)'}: "
        f"the largest loss scale that holds one is {lo:.4g} of c_rr and CdA (none found at "
        f"{hi:.4g}); summary.json: periodic.max_loss_scale, the lap written is the one at "
        f"{lo:.4g}"
    )

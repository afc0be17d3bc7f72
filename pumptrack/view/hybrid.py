"""ride.html of a hybrid run (a solve with jumps): the viewer's scene on a uniform time grid.

The viewer plays its rows at a fixed step, so the run (phases of different steps, an event's
two rows at one time) is interpolated onto the grid ``VIEW_STEP`` apart; in flight the ground
pushes with nothing (N = 0, no arrow). The readout shows the link power and the push along
the link on the ground and in flight, and the line marks where the limits bind or break (the
ground's and the grip's on the ground only).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pumptrack import dynamics, layout, rideable
from pumptrack.event_rollout import GROUND, HybridRun
from pumptrack.hybrid_model import HybridModel, ground_part
from pumptrack.hybrid_output import RunTable
from pumptrack.problem import OcpSettings
from pumptrack.trajectory import values_at
from pumptrack.view import heading, page
from pumptrack.view.scene import compose

#: Step of the viewer's grid [s].
VIEW_STEP = 2e-3


def _ground(model: HybridModel, run: HybridRun) -> dict[str, np.ndarray]:
    """The ground's force on the bike (n, 3) [N], its along-track and lateral parts and the
    grip it needs (n,) at every row: zero in flight."""
    out = {"force": np.zeros((run.t.size, 3)),
           **{name: np.zeros(run.t.size) for name in ("along", "lateral", "grip")}}  # fmt: skip
    ground = run.mode == GROUND
    if np.any(ground):
        x = np.array([ground_part(row) for row in run.x[ground]])
        c = dynamics.contact(x, run.u[ground], model.params, model.backend, model.track)
        for name, values in out.items():
            values[ground] = getattr(c, name)
    return out


def write(
    out: Path, model: HybridModel, run: HybridRun, tab: RunTable, settings: OcpSettings
) -> list[str]:
    """``out``/ride.html of the run, its limits marked as judged for ``settings``' rider
    (:func:`pumptrack.rideable.marks_of`); the names written."""
    grid = np.arange(0.0, float(run.t[-1]), VIEW_STEP)
    grid = np.append(grid, float(run.t[-1]))

    def at(values: np.ndarray) -> np.ndarray:
        return values_at(grid, run.t, values)

    l_col = layout.FLIGHT_STATE.index("l")
    ground = {name: at(values) for name, values in _ground(model, run).items()}
    in_flight = at((run.mode != GROUND).astype(float)) > 0
    q = {"normal": np.where(in_flight, np.inf, at(np.nan_to_num(tab.normal, nan=0.0))),
         "along": ground["along"], "lateral": ground["lateral"], "grip": ground["grip"],
         "power_link": at(tab.power_link), "force_link": at(tab.force_link),
         "rate_link": at(run.x[:, layout.FLIGHT_STATE.index("dl")])}  # fmt: skip
    sc = compose(model.track, grid, at(run.x[:, 0]), at(run.x[:, l_col]), q["rate_link"],
                 at(tab.speed),
                 np.where(in_flight, 0.0, q["normal"]), at(tab.bike), at(tab.rider),
                 ground["force"],
                 q["power_link"], q["force_link"], model.backend,
                 rideable.marks_of(q, settings))  # fmt: skip
    page.write(out / page.FILE, sc, VIEW_STEP, heading(sc) + f" · {len(run.events)} events")
    return [page.FILE]

"""ride.html of a hybrid run (a solve with jumps): the viewer's scene on a uniform time grid.

The viewer plays its rows at a fixed step, so the run (phases of different steps, an event's
two rows at one time) is interpolated onto the grid ``VIEW_STEP`` apart; in flight the ground
pushes with nothing (N = 0, no arrow). The readout shows the link power and the push along
the link on the ground and in flight; the limits are not marked on a hybrid run yet.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pumptrack import dynamics, layout
from pumptrack.event_rollout import GROUND, HybridRun
from pumptrack.hybrid_model import HybridModel, ground_part
from pumptrack.hybrid_output import RunTable
from pumptrack.trajectory import values_at
from pumptrack.view import heading, page
from pumptrack.view.scene import compose

#: Step of the viewer's grid [s].
VIEW_STEP = 2e-3


def _force(model: HybridModel, run: HybridRun) -> np.ndarray:
    """The ground's force on the bike at every row (n, 3) [N]: zero in flight."""
    force = np.zeros((run.t.size, 3))
    ground = run.mode == GROUND
    if np.any(ground):
        x = np.array([ground_part(row) for row in run.x[ground]])
        c = dynamics.contact(x, run.u[ground], model.params, model.backend, model.track)
        force[ground] = c.force
    return force


def write(out: Path, model: HybridModel, run: HybridRun, tab: RunTable) -> list[str]:
    """``out``/ride.html of the run; the names written."""
    grid = np.arange(0.0, float(run.t[-1]), VIEW_STEP)
    grid = np.append(grid, float(run.t[-1]))

    def at(values: np.ndarray) -> np.ndarray:
        return values_at(grid, run.t, values)

    l_col = layout.FLIGHT_STATE.index("l")
    normal = np.nan_to_num(tab.normal, nan=0.0)
    sc = compose(model.track, grid, at(run.x[:, 0]), at(run.x[:, l_col]), at(tab.speed),
                 at(normal), at(tab.bike), at(tab.rider), at(_force(model, run)),
                 at(tab.power_link), at(tab.force_link), model.backend)  # fmt: skip
    page.write(out / page.FILE, sc, VIEW_STEP, heading(sc) + f" · {len(run.events)} events")
    return [page.FILE]

"""guide.png: the link, the push, the power and the speed against the distance along the line,
with the track's features marked and the link coloured by phase (compress, extend, hold).

Closed tracks are drawn lap over lap against the distance within a lap (from s = 0), so a
coach compares the laps at the same place; open tracks against the distance from s = 0.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pumptrack import guide
from pumptrack.arrays import FloatArray
from pumptrack.figure_kit import BOUND, OPTIMUM, FigureData, frame, legend_below
from pumptrack.guide_colours import FEATURE_COLOURS, PHASE_COLOURS

#: How each feature kind is drawn: line style and colour.
FEATURE_STYLE = {
    kind: (style, FEATURE_COLOURS[kind])
    for kind, style in (("crest", "-"), ("trough", ":"), ("berm entry", "--"), ("apex", "-"),
                        ("berm exit", "-."))
}  # fmt: skip


def _along(g: guide.Guide) -> FloatArray:
    """The x of each grid point: distance within the lap (closed) or from s = 0 (open); NaN
    where a lap wraps, so that lines break there."""
    if np.isnan(g.lap_m):
        return g.m
    x = np.mod(g.m, g.lap_m)
    wrap = np.flatnonzero(np.diff(x) < 0) + 1
    return np.insert(x, wrap, np.nan)


def _values(g: guide.Guide, values: FloatArray) -> FloatArray:
    """Values aligned with :func:`_along` (NaN at the lap wraps)."""
    if np.isnan(g.lap_m):
        return values
    wrap = np.flatnonzero(np.diff(np.mod(g.m, g.lap_m)) < 0) + 1
    return np.insert(values.astype(float), wrap, np.nan)


def _features(ax: Axes, g: guide.Guide, labelled: bool) -> None:
    """The features as vertical lines, one legend entry per kind, labels on the top panel."""
    seen: set[str] = set()
    for f in g.features:
        style, colour = FEATURE_STYLE[f.kind]
        ax.axvline(f.m, ls=style, color=colour, lw=0.8, alpha=0.8,
                   label=f.kind if labelled and f.kind not in seen else None)  # fmt: skip
        seen.add(f.kind)


def draw(d: FigureData) -> Figure:
    """The guide figure of a solve."""
    r, o = d.result, d.evaluation.optimum
    g = guide.of_run(r, o)
    x = _along(g)
    fig = Figure(figsize=(7.6, 7.4))
    axes = fig.subplots(4, 1, sharex=True)
    link, push, power, speed = axes
    l_values = _values(g, r.x[:, 2])
    for name, colour in PHASE_COLOURS.items():
        mask = _values(g, np.array([p == name for p in g.phase], dtype=float)) == 1.0
        # a phase's points joined only with their neighbours of the same phase
        link.plot(x, np.where(mask, l_values, np.nan), color=colour, lw=2.0, label=name)
    lo, hi = r.settings.l_bounds
    link.axhline(lo, color=BOUND, ls="--", lw=0.8)
    link.axhline(hi, color=BOUND, ls="--", lw=0.8, label="the rider's link range")
    link.set(ylabel="link l [m]", title="Link length: short = compressed, long = extended")
    c = o.contact
    push.plot(x, _values(g, c.force_link), color=OPTIMUM)
    push.set(ylabel="push [N]", title="The rider's push along the link (< 0: a pull)")
    power.plot(x, _values(g, c.power_link), color=OPTIMUM)
    power.set(ylabel="power [W]", title="Link power (> 0: the rider puts energy in)")
    speed.plot(x, _values(g, o.kin.speed), color=OPTIMUM)
    where = "distance within the lap from s = 0 [m]" if not np.isnan(g.lap_m) else \
        "distance along the line [m]"  # fmt: skip
    speed.set(ylabel="speed [m/s]", xlabel=where, title="Bike speed")
    for k, ax in enumerate(axes):
        _features(ax, g, labelled=k == 0)
    if not np.isnan(g.lap_m):
        link.set_xlim(0.0, g.lap_m)
    bottom = legend_below(fig, [link], ncols=5)
    frame(fig, bottom=0.44 + bottom)
    return fig

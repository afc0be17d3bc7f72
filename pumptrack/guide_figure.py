"""guide.png: the link, the push, the power and the speed against the distance along the line,
with the track's features marked and the link coloured by phase (compress, extend, hold).

Closed tracks are drawn lap over lap against the distance within a lap (from s = 0), so a
coach compares the laps at the same place; open tracks against the distance from s = 0.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from pumptrack import guide, layout
from pumptrack.arrays import FloatArray
from pumptrack.figure_kit import BOUND, OPTIMUM, FigureData, frame, legend_below
from pumptrack.guide_colours import FEATURE_COLOURS, PHASE_COLOURS
from pumptrack.tracks.features import Feature

#: How each feature kind is drawn: line style and colour.
FEATURE_STYLE = {
    kind: (style, FEATURE_COLOURS[kind])
    for kind, style in (("crest", "-"), ("trough", ":"), ("berm entry", "--"), ("apex", "-"),
                        ("berm exit", "-."), ("lift-off", "-"), ("landing", "--"))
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


def _features(ax: Axes, features: tuple[Feature, ...], labelled: bool) -> None:
    """The features as vertical lines, one legend entry per kind (on the top panel)."""
    seen: set[str] = set()
    for f in features:
        style, colour = FEATURE_STYLE[f.kind]
        ax.axvline(f.m, ls=style, color=colour, lw=0.8, alpha=0.8,
                   label=f.kind if labelled and f.kind not in seen else None)  # fmt: skip
        seen.add(f.kind)


def figure(
    g: guide.Guide, link_length: FloatArray, push: FloatArray, power: FloatArray,
    speed: FloatArray, l_bounds: tuple[float, float],
) -> Figure:  # fmt: skip
    """The guide figure of a run: its guide and, at the same grid points, the link [m], the
    push [N], the link power [W] and the bike's speed [m/s]."""
    x = _along(g)
    fig = Figure(figsize=(7.6, 7.4))
    axes = fig.subplots(4, 1, sharex=True)
    top, middle, low, bottom = axes
    l_values = _values(g, link_length)
    for name, colour in PHASE_COLOURS.items():
        mask = _values(g, np.array([p == name for p in g.phase], dtype=float)) == 1.0
        # a phase's points joined only with their neighbours of the same phase
        top.plot(x, np.where(mask, l_values, np.nan), color=colour, lw=2.0, label=name)
    top.axhline(l_bounds[0], color=BOUND, ls="--", lw=0.8)
    top.axhline(l_bounds[1], color=BOUND, ls="--", lw=0.8, label="the rider's link range")
    top.set(ylabel="link l [m]", title="Link length: short = compressed, long = extended")
    middle.plot(x, _values(g, push), color=OPTIMUM)
    middle.set(ylabel="push [N]", title="The rider's push along the link (< 0: a pull)")
    low.plot(x, _values(g, power), color=OPTIMUM)
    low.set(ylabel="power [W]", title="Link power (> 0: the rider puts energy in)")
    bottom.plot(x, _values(g, speed), color=OPTIMUM)
    closed = not np.isnan(g.lap_m)
    where = "distance within the lap from s = 0 [m]" if closed else "distance along the line [m]"
    bottom.set(ylabel="speed [m/s]", xlabel=where, title="Bike speed")
    jumps = tuple(replace(f, m=float(np.mod(f.m, g.lap_m)) if closed else f.m) for f in g.jumps)
    for k, ax in enumerate(axes):
        _features(ax, (*g.features, *jumps), labelled=k == 0)
    if closed:
        top.set_xlim(0.0, g.lap_m)
    else:
        top.set_xlim(float(g.m[0]), float(np.max(g.m)))
    bottom_in = legend_below(fig, [top], ncols=5)
    frame(fig, bottom=0.44 + bottom_in)
    return fig


def draw(d: FigureData) -> Figure:
    """The guide figure of a solve."""
    r, o = d.result, d.evaluation.optimum
    c = o.contact
    return figure(guide.of_run(r, o), r.x[:, layout.STATE_L], c.force_link, c.power_link,
                  o.kin.speed, r.settings.l_bounds)  # fmt: skip

"""Checks of a drawn figure's layout a reader relies on, shared by the figures' tests: every text
on the canvas and clear of the others, every axis with a unit, no legend over plotted data."""

from __future__ import annotations

import re

import numpy as np
from matplotlib.axes import Axes
from matplotlib.axis import Axis
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.patches import StepPatch
from matplotlib.transforms import Bbox

#: A unit in an axis label: the figures' convention, in brackets ("[m]", "[m/s]", "[-]").
UNIT = re.compile(r"\[[^\]]+\]")
#: Most pixels between the points a line's segments are checked at.
STEP_PX = 2.0


def render(fig: Figure) -> Figure:
    """The figure drawn once by Agg (so that every extent is known)."""
    FigureCanvasAgg(fig).draw()
    return fig


def texts(fig: Figure) -> list[tuple[str, object, Bbox]]:
    """The figure's titles, axis labels, shown tick labels and legends: (text, owner, window
    bbox); a tick label's owner is its axis, the others' None."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    boxes: list[tuple[str, object, Bbox]] = []
    for ax in fig.axes:
        ticks = [(t, ax.xaxis) for t in _shown_ticks(ax, ax.xaxis)]
        ticks += [(t, ax.yaxis) for t in _shown_ticks(ax, ax.yaxis)]
        for text, owner in [(ax.title, None), (ax.xaxis.label, None), (ax.yaxis.label, None),
                            *ticks]:  # fmt: skip
            if text.get_visible() and text.get_text():
                boxes.append((text.get_text(), owner, text.get_window_extent(renderer)))
    for legend in fig.legends:
        boxes.append(("figure legend", None, legend.get_window_extent(renderer)))
    return boxes


def misplaced_texts(fig: Figure) -> tuple[list[str], list[tuple[str, str]]]:
    """The texts off the canvas, and the pairs that clash (a tick label may touch its axis's
    neighbours)."""
    boxes = texts(fig)
    canvas = fig.bbox
    outside = [text for text, _, b in boxes if b.x0 < -1 or b.y0 < -1 or b.x1 > canvas.x1 + 1
               or b.y1 > canvas.y1 + 1]  # fmt: skip
    clashes = [
        (a, b)
        for i, (a, owner_a, box_a) in enumerate(boxes)
        for b, owner_b, box_b in boxes[i + 1 :]
        if not (owner_a is not None and owner_a is owner_b) and box_a.overlaps(box_b)
    ]
    return outside, clashes


def _shown_ticks(ax: Axes, axis: Axis) -> list:
    """The tick labels of an axis that are drawn: visible, non-empty, within the view."""
    if not axis.get_visible():
        return []
    lo, hi = sorted(ax.get_xlim() if axis is ax.xaxis else ax.get_ylim())
    k = 0 if axis is ax.xaxis else 1
    return [t for t in axis.get_ticklabels() if t.get_visible() and t.get_text()
            and lo <= t.get_position()[k] <= hi]  # fmt: skip


def axes_without_units(fig: Figure) -> list[str]:
    """Every axis that shows tick labels but whose label names no unit: "title: x label"."""
    missing = []
    for ax in fig.axes:
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            text = axis.label.get_text()
            if _shown_ticks(ax, axis) and not UNIT.search(text):
                missing.append(f"{ax.get_title() or fig.get_suptitle()!r}: {name} {text!r}")
    return missing


def _display_points(ax: Axes) -> list[np.ndarray]:
    """The drawn points of every line (lines, stairs, line collections) of an axes in display
    coordinates (segments sampled every STEP_PX), those inside the axes only (the rest is
    clipped)."""
    paths: list[tuple[np.ndarray, bool]] = []
    for line in ax.lines:
        if line.get_visible():
            xy = line.get_transform().transform(np.asarray(line.get_xydata(), dtype=float))
            paths.append((xy, line.get_linestyle() not in ("None", "none", " ", "")))
    for patch in ax.patches:  # stairs (the piecewise-constant input) are a patch
        if isinstance(patch, StepPatch) and patch.get_visible():
            paths.append((patch.get_transform().transform(patch.get_path().vertices), True))
    for collection in ax.collections:
        if isinstance(collection, LineCollection) and collection.get_visible():
            transform = collection.get_transform()
            paths += [(transform.transform(seg), True) for seg in collection.get_segments()]
    box = ax.bbox
    out = []
    for xy, joined in paths:
        if joined and len(xy) > 1:
            a, b = xy[:-1], xy[1:]
            ok = np.all(np.isfinite(a), axis=1) & np.all(np.isfinite(b), axis=1)
            a, b = a[ok], b[ok]
            n = np.maximum(1, np.ceil(np.linalg.norm(b - a, axis=1) / STEP_PX)).astype(int)
            k = np.repeat(np.arange(len(a)), n)
            f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.repeat(n, n)
            xy = np.vstack([xy, a[k] + f[:, None] * (b[k] - a[k])])
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        inside = ((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0)
                  & (xy[:, 1] <= box.y1))  # fmt: skip
        out.append(xy[inside])
    return out


def legends_over_data(fig: Figure) -> list[str]:
    """Each legend (of an axes or of the figure) that covers a drawn point of a line of any
    axes: "legend of TITLE covers N points"."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    legends: list[tuple[str, Legend]] = [(f"legend of {ax.get_title()!r}", leg) for ax in fig.axes
                                         if (leg := ax.get_legend()) is not None]  # fmt: skip
    legends += [("figure legend", leg) for leg in fig.legends]
    points = [p for ax in fig.axes for p in _display_points(ax)]
    found = []
    for name, legend in legends:
        box = legend.get_window_extent(renderer)
        covered = sum(int(np.sum((p[:, 0] > box.x0 + 1) & (p[:, 0] < box.x1 - 1)
                                 & (p[:, 1] > box.y0 + 1) & (p[:, 1] < box.y1 - 1)))
                      for p in points)  # fmt: skip
        if covered:
            found.append(f"{name} covers {covered} points")
    return found

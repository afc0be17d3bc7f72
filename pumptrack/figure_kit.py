"""The figure toolkit: one style, colours, a fixed-margin layout, legends below the panels,
the data every figure is drawn from, and PNG/SVG saving. The figures themselves are catalogues
built on it (:mod:`pumptrack.figures`, a scenario's own).

Figures are built on ``matplotlib.figure.Figure`` directly (no pyplot, no global backend
state); PNGs are rendered by Agg once each (no tight-bbox pass: the fixed layout already fits
the figure) and stored as palette PNGs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from pumptrack import dynamics
from pumptrack.arrays import FloatArray
from pumptrack.evaluation import Evaluation
from pumptrack.nlp import OcpResult
from pumptrack.passive import PassiveRun
from pumptrack.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.typing import (
        RcKeyType,  # a type only: matplotlib.typing is not imported at run time
    )

#: One small style for every figure.
STYLE: dict[RcKeyType, Any] = {
    "font.size": 8.5,
    "axes.titlesize": 9,
    "axes.labelsize": 8.5,
    "legend.fontsize": 7.5,
    "legend.framealpha": 0.9,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "lines.linewidth": 1.4,
    "axes.titley": 1.0,  # titles at a fixed height: no search above the tick labels per draw
    "figure.dpi": 150,
    "savefig.dpi": 150,
    "svg.hashsalt": "pumptrack",  # stable SVG ids, so that re-rendering gives the same file
}
OPTIMUM = "#1f4e79"
MEASURED = "#b2182b"
BOUND = "0.35"
PASSIVE = {"l_min": "#e08214", "l_mid": "#8073ac", "l_max": "#1b9e77"}
#: The formats figures can be written in; PNG always, SVG on request (--svg).
FORMATS = ("png", "svg")

@dataclass(frozen=True)
class FigureData:
    """What the figures are drawn from: the optimum, its kinematics and the passive runs."""

    result: OcpResult
    runs: list[PassiveRun]
    evaluation: Evaluation  #: the optimum's and the passive runs' derived quantities
    scenarios: tuple[Scenario, ...] = ()  #: the scenarios that apply to the run's track

    @property
    def kin(self) -> dynamics.Kinematics:
        """Kinematics of the optimum."""
        return self.evaluation.optimum.kin

    @property
    def speed(self) -> FloatArray:
        """Bike speed of the optimum [m/s]."""
        return self.kin.speed


#: Figure margins in inches: room for tick labels and an axis label (left, bottom), a title
#: (top), and between panels for the neighbour's labels.
LEFT, RIGHT, TOP, BOTTOM, WGAP, HGAP = 0.62, 0.12, 0.26, 0.44, 0.72, 0.42
#: Height of one legend row, of a legend title and the legend's padding, in inches, at the
#: style's font size (measured: 0.19 in for one row, 0.51 for three, 0.44 for a title and a row).
LEGEND_ROW, LEGEND_TITLE, LEGEND_PAD = 0.165, 0.26, 0.12
#: How much taller than a text row a row of formulae may be (fractions, roots, subscripts).
LEGEND_TALL = 1.3


def frame(
    fig: Figure,
    *,
    left: float = LEFT,
    right: float = RIGHT,
    top: float = TOP,
    bottom: float = BOTTOM,
    wgap: float = WGAP,
    hgap: float = HGAP,
) -> None:
    """Place the figure's subplot grid with margins and gaps given in inches.

    A fixed layout, not matplotlib's constrained one: that measures every text twice per
    draw and took 27 % of the figures' time, for margins that hardly vary between runs.
    """
    width, height = fig.get_size_inches()
    spec = fig.axes[0].get_subplotspec()
    assert spec is not None, "frame() places a grid of subplots"
    grid = spec.get_gridspec()
    rows, cols = grid.get_geometry()
    inner_w = width - left - right
    inner_h = height - top - bottom
    panel_w = (inner_w - wgap * (cols - 1)) / cols
    panel_h = (inner_h - hgap * (rows - 1)) / rows
    fig.subplots_adjust(
        left=left / width,
        right=1 - right / width,
        top=1 - top / height,
        bottom=bottom / height,
        wspace=wgap / panel_w,
        hspace=hgap / panel_h,
    )


def legend_below(fig: Figure, axes: list[Axes], ncols: int, title: str | None = None) -> float:
    """One legend for ``axes`` centred at the figure's foot; the height it takes [in]."""
    handles, labels = [], []
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        handles += h
        labels += lab
    rows = -(-len(labels) // ncols)
    fig.legend(handles, labels, loc="lower center", ncols=ncols, title=title,
               bbox_to_anchor=(0.5, 0.02 / fig.get_size_inches()[1]))  # fmt: skip
    return rows * LEGEND_ROW + (LEGEND_TITLE if title else 0.0) + LEGEND_PAD


def legend_on_top(ax: Axes, loc: Literal["upper right", "upper left"] = "upper right",
                  ncols: int = 1) -> None:  # fmt: skip
    """The axes' legend at its top, with the y range raised so that the legend sits above every
    line whatever the data (no legend hides a curve); once the axes has its size (after frame
    or tight_layout), as the room it needs is its height over the axes'."""
    _, labels = ax.get_legend_handles_labels()
    rows = -(-len(labels) // ncols)
    need = rows * LEGEND_ROW * LEGEND_TALL + LEGEND_PAD
    fig = ax.get_figure(root=True)
    assert isinstance(fig, Figure), "legend_on_top places a legend in a figure's axes"
    share = min(need / (ax.get_position().height * fig.get_size_inches()[1]), 0.6)
    y0, y1 = ax.get_ylim()
    top = y0 + (y1 - y0) / (1 - share)
    if ax.get_aspect() == "auto":
        ax.set_ylim(y0, top)
    else:  # a fixed aspect adjusts the limits to the data: extend the data instead
        ax.update_datalim([(ax.get_xlim()[0], top)])
        ax.autoscale_view()
    ax.legend(loc=loc, ncols=ncols)


def bounds_lines(ax: Axes, bounds: tuple[float, float], label: str) -> None:
    """Both bounds as dashed horizontal lines, one legend entry."""
    for k, value in enumerate(bounds):
        ax.axhline(value, color=BOUND, ls="--", lw=0.9, label=label if k == 0 else None)

def dot(ax: Axes, x: float, y: float, color: str) -> None:
    """Mark one point (an arrival, a compared instant)."""
    ax.plot(x, y, "o", color=color, ms=4)


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its file stem, what it shows (for the report) and how it is drawn."""

    stem: str
    caption: str
    draw: Callable[[FigureData], Figure]


def save_png(fig: Figure, path: Path) -> None:
    """Render with Agg and store as a 256-colour palette PNG.

    Line art loses nothing visible, and the file is a third of the RGB one, which keeps the
    committed docs/results small. Fast octree quantisation: 15 ms a figure, against 100 ms
    for median cut with an optimised encoder, and smaller files.
    """
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    rgba = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw")
    rgba.convert("RGB").quantize(256, method=Image.Quantize.FASTOCTREE).save(path, format="png")


def save(fig: Figure, out: Path, stem: str, formats: tuple[str, ...] = FORMATS) -> list[str]:
    """The figure as PNG and, if asked, SVG (without a date: redrawing gives the same bytes)."""
    save_png(fig, out / f"{stem}.png")
    if "svg" in formats:
        fig.savefig(out / f"{stem}.svg", metadata={"Date": None})
    return [f"{stem}.{ext}" for ext in formats]

"""The figure of a hybrid roll-out (``ride.png``, ``ride.svg``): flight phases marked.

Top: the side view (x-z plane) of the track's line, the bike's and the rider's paths with the
link drawn every 0.1 s, flights in colour, lift-offs and landings marked. Middle: the gap in
flight and the normal force on the ground against time. Bottom: the bike's speed and the energy
K + U against time. Flights are shaded in the lower panels. :func:`draw_rides` overlays several
rides of one track (the passive and optimal ones of a solve with jumps): paths, gaps, speeds.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from pumptrack import guide_figure, layout
from pumptrack.event_rollout import FLIGHT, LANDING, LIFT_OFF, HybridRun
from pumptrack.figure_kit import STYLE, legend_on_top, save
from pumptrack.guide import Guide
from pumptrack.hybrid_model import HybridModel
from pumptrack.hybrid_output import RunTable

GROUND_COLOUR = "#1f4e79"
FLIGHT_COLOUR = "#d95f02"
RIDER_COLOUR = "0.45"
TRACK_COLOUR = "0.2"
#: Time between the drawn links [s].
LINK_EVERY = 0.1


def _shade_flights(ax, run: HybridRun) -> None:
    for p in run.phases:
        if p.mode == FLIGHT and p.t1 > p.t0:
            ax.axvspan(p.t0, p.t1, color=FLIGHT_COLOUR, alpha=0.12, lw=0)


def _side_view(ax, model: HybridModel, run: HybridRun, tab: RunTable) -> None:
    s = np.linspace(min(run.x[:, 0].min(), 0.0) - 0.2, run.x[:, 0].max() + 0.2, 800)
    line = model.track.jet(s, 1, "python")
    ax.fill_between(line[:, 0], line[:, 2], line[:, 2].min() - 0.1, color="0.9", lw=0)
    ax.plot(line[:, 0], line[:, 2], color=TRACK_COLOUR, lw=1.0, label="track")
    flying = run.mode == FLIGHT
    for mask, colour, label in ((~flying, GROUND_COLOUR, "bike on the ground"),
                                (flying, FLIGHT_COLOUR, "bike in flight")):  # fmt: skip
        path = np.where(mask, tab.bike[:, 2], np.nan)
        ax.plot(tab.bike[:, 0], path, color=colour, lw=1.8, label=label)
    ax.plot(tab.rider[:, 0], tab.rider[:, 2], color=RIDER_COLOUR, lw=1.0, ls="--", label="rider")
    marks = np.searchsorted(run.t, np.arange(0.0, run.t[-1], LINK_EVERY))
    for k in np.unique(marks):
        ax.plot([tab.bike[k, 0], tab.rider[k, 0]], [tab.bike[k, 2], tab.rider[k, 2]],
                color=RIDER_COLOUR, lw=0.6, alpha=0.6)  # fmt: skip
    for ev in run.events:
        k = int(np.searchsorted(run.t, ev.t))
        marker = "^" if ev.kind == LIFT_OFF else "v"
        ax.plot(tab.bike[k, 0], tab.bike[k, 2], marker, color="k", ms=5)
        text = f"{ev.kind}\nt = {ev.t:.3f} s"
        if ev.kind == LANDING:
            text += f"\n{ev.energy_change:.0f} J"
        offset = (0, 14 if ev.kind == LIFT_OFF else -30)
        ax.annotate(text, (tab.bike[k, 0], tab.bike[k, 2]), xytext=offset,
                    textcoords="offset points", ha="center", fontsize=6.5)  # fmt: skip
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m] (not to scale)")


def _gap_and_force(ax, run: HybridRun, tab: RunTable) -> None:
    flying = run.mode == FLIGHT
    ax.plot(run.t, np.where(flying, run.x[:, 2], np.nan), color=FLIGHT_COLOUR, label="gap [m]")
    ax.set_ylabel("gap [m]")
    twin = ax.twinx()
    twin.plot(run.t, tab.normal / 1000.0, color=GROUND_COLOUR, label="N [kN]")
    twin.axhline(0.0, color="0.5", lw=0.6)
    twin.set_ylabel("N on the ground [kN]")
    twin.grid(False)
    _shade_flights(ax, run)
    ax.set_xlabel("t [s]")


def _speed_and_energy(ax, run: HybridRun, tab: RunTable) -> None:
    ax.plot(run.t, tab.speed, color=GROUND_COLOUR)
    ax.set_ylabel("bike speed [m/s]")
    twin = ax.twinx()
    twin.plot(run.t, tab.energy, color="#7570b3")
    twin.set_ylabel("K + U [J]", color="#7570b3")
    twin.grid(False)
    _shade_flights(ax, run)
    ax.set_xlabel("t [s]")


def draw(model: HybridModel, run: HybridRun, tab: RunTable) -> Figure:
    """The figure (module docstring)."""
    fig = Figure(figsize=(7.5, 7.2))
    axes = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1.5, 1, 1]})
    _side_view(axes[0], model, run, tab)
    _gap_and_force(axes[1], run, tab)
    _speed_and_energy(axes[2], run, tab)
    axes[0].set_title(f"{model.track.name}: flights shaded/coloured, {len(run.events)} events")
    fig.tight_layout()
    legend_on_top(axes[0], ncols=4)
    return fig


def write(out: Path, model: HybridModel, run: HybridRun, tab: RunTable) -> list[str]:
    """ride.png and ride.svg in ``out``; the names written."""
    with mpl.rc_context(STYLE):
        return save(draw(model, run, tab), out, "ride")


#: Colours of the rides a comparison figure overlays, in order.
RIDE_COLOURS = ("0.55", "#1b9e77", "#7570b3", "#e7298a")


def draw_rides(model: HybridModel, rides: list[tuple[str, HybridRun, RunTable]]) -> Figure:
    """Rides over the same track compared: the bike's path (top; flights drawn thick, lift-offs
    and landings marked), the gap in flight against x (middle; symmetric-log scale, so that a
    hop of millimetres shows beside a jump of decimetres) and the bike's speed against time
    (bottom; each ride's flights shaded)."""
    fig = Figure(figsize=(7.5, 7.4))
    top, middle, bottom = fig.subplots(3, 1, gridspec_kw={"height_ratios": [1.4, 0.8, 1]})
    s = np.linspace(0.0, max(float(r.x[:, 0].max()) for _, r, _ in rides) + 0.2, 800)
    line = model.track.jet(s, 1, "python")
    top.fill_between(line[:, 0], line[:, 2], line[:, 2].min() - 0.1, color="0.92", lw=0)
    top.plot(line[:, 0], line[:, 2], color=TRACK_COLOUR, lw=0.8)
    for (label, run, tab), colour in zip(rides, RIDE_COLOURS, strict=False):
        flying = run.mode == FLIGHT
        top.plot(tab.bike[:, 0], np.where(flying, np.nan, tab.bike[:, 2]), color=colour, lw=1.2,
                 label=f"{label}: T = {run.time_to_target:.4f} s")  # fmt: skip
        top.plot(tab.bike[:, 0], np.where(flying, tab.bike[:, 2], np.nan), color=colour, lw=3.0,
                 alpha=0.8)  # fmt: skip
        middle.plot(run.x[:, 0], np.where(flying, run.x[:, 2], np.nan), color=colour, lw=1.5)
        for ev in run.events:
            k = int(np.searchsorted(run.t, ev.t))
            top.plot(tab.bike[k, 0], tab.bike[k, 2], "^" if ev.kind == LIFT_OFF else "v",
                     color=colour, ms=6, mec="k", mew=0.5)  # fmt: skip
        bottom.plot(run.t, tab.speed, color=colour, lw=1.2)
        for p in run.phases:
            if p.mode == FLIGHT and p.t1 > p.t0:
                bottom.axvspan(p.t0, p.t1, color=colour, alpha=0.15, lw=0)
    top.set_xlabel(f"{model.track.coordinate} [m]")
    top.set_ylabel("bike height z [m]")
    top.set_title("flights thick (^ lift-off, v landing)", fontsize=9)
    middle.set_yscale("symlog", linthresh=1e-3)
    middle.set_xlim(top.get_xlim())
    middle.set_xlabel(f"{model.track.coordinate} [m]")
    middle.set_ylabel("gap in flight [m]")
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("bike speed [m/s] (flights shaded)")
    fig.tight_layout()
    legend_on_top(top, "upper left")
    return fig


def write_rides(out: Path, model: HybridModel, rides: list[tuple[str, HybridRun, RunTable]],
                stem: str = "rides") -> list[str]:  # fmt: skip
    """The comparison figure as ``<stem>.png`` (and .svg) in ``out``; the names written."""
    with mpl.rc_context(STYLE):
        return save(draw_rides(model, rides), out, stem)


def write_guide(out: Path, pumping: Guide, run: HybridRun, tab: RunTable,
                l_bounds: tuple[float, float]) -> list[str]:  # fmt: skip
    """guide.png of a run with flight (pumptrack.guide_figure); the names written."""
    l_col = layout.FLIGHT_STATE.index("l")
    with mpl.rc_context(STYLE):
        fig = guide_figure.figure(pumping, run.x[:, l_col], tab.force_link, tab.power_link,
                                  tab.speed, l_bounds)  # fmt: skip
        return save(fig, out, "guide")

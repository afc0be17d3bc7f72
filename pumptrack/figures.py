"""The figures of a solve on any track, as PNG (and SVG on request): the catalogue.

``write_all`` draws every figure of :func:`figures_for` (the generic :data:`FIGURES`, and those
of the scenarios that apply, e.g. the paper's on its track) for a solved OCP and its passive
runs, one figure per worker (:mod:`pumptrack.parallel`), with the toolkit of
:mod:`pumptrack.figure_kit`. The 3-D view of a run is the viewer's (:mod:`pumptrack.view`);
``track.png`` shows the plan and the elevation.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from pumptrack import derived, guide_figure, layout, parallel
from pumptrack.arrays import FloatArray
from pumptrack.evaluation import Evaluation
from pumptrack.figure_kit import (
    BOTTOM,
    BOUND,
    FORMATS,
    LEFT,
    MEASURED,
    OPTIMUM,
    PASSIVE,
    STYLE,
    TOP,
    FigureData,
    FigureSpec,
    bounds_lines,
    dot,
    frame,
    legend_below,
    legend_on_top,
    save,
)
from pumptrack.nlp import OcpResult, line_of
from pumptrack.passive import PassiveRun
from pumptrack.scenario import Scenario
from pumptrack.trajectory import values_at
from pumptrack.view.scene import centreline, ribbon, strip, surface_span


def _until_target(run: PassiveRun) -> tuple[FloatArray, FloatArray]:
    """A passive run's t and x up to the time it reaches s(T) (its whole length if never)."""
    t, x = run.trajectory.t, run.trajectory.x
    if run.time_to_target is None:
        return t, x
    keep = t < run.time_to_target
    x_end = values_at(run.time_to_target, t, x)
    return np.append(t[keep], run.time_to_target), np.vstack([x[keep], x_end])


def _passive_label(run: PassiveRun) -> str:
    return rf"passive, $l_0$ = {run.label} = {run.l0:.3f} m"


def _coordinate(d: FigureData) -> tuple[str, str]:
    """The track coordinate's TeX symbol and unit label (phi: rad; others: the track's)."""
    track = d.result.settings.track
    c = track.coordinate
    unit = track.spec.units.get(c, "-").split(":")[0].strip()
    return (r"\varphi" if c == "phi" else c), unit


def _states(d: FigureData) -> Figure:
    """The paper's Fig. (a)-(d) on any track: s, l, bike speed with its gain, and u* over time."""
    r, s = d.result, d.result.settings
    sym, unit = _coordinate(d)
    fig = Figure(figsize=(7.6, 5.4))
    (a, b), (c, e) = fig.subplots(2, 2, sharex=True)
    a.plot(r.t, r.x[:, 0], color=OPTIMUM, label="optimum")
    if s.track.closed:
        lap = float(r.x[0, 0]) + s.track.extent
        a.axhline(lap, color=BOUND, ls=":", lw=0.9, label=f"one lap ({lap:.3g} {unit})")
    dot(a, r.t[-1], r.x[-1, 0], OPTIMUM)
    a.annotate(
        rf"${sym}(T)$ = {r.x[-1, 0]:.3f} {unit}",
        (r.t[-1], r.x[-1, 0]),
        xytext=(-4, -12),
        textcoords="offset points",
        ha="right",
    )
    a.set(ylabel=rf"${sym}$ [{unit}]", title=rf"(a) state ${sym}$")
    b.plot(r.t, r.x[:, layout.STATE_L], color=OPTIMUM, label="optimum")
    bounds_lines(b, s.l_bounds, r"$l$ bounds")
    b.set(ylabel=r"$l$ [m]", title=r"(b) state $l$")
    _delta_v(c, d)
    e.stairs(r.u, r.t, color=OPTIMUM, baseline=None, label=r"$u^\star$ (piecewise constant)")
    bounds_lines(e, s.u_bounds, r"$u$ bounds")
    e.set(ylabel=r"$u^\star = \ddot{l}$ [m/s²]", title=r"(d) optimal input $u^\star$")
    for ax in (c, e):
        ax.set_xlabel("t [s]")
    frame(fig)
    for ax in (a, b, c, e):
        legend_on_top(ax, "upper left")
    return fig


def _delta_v(ax: Axes, d: FigureData) -> None:
    """Panel (c): bike speed, with its gain from t = 0 to a scenario's compare time (the
    paper's 2.89 s) or to T."""
    r = d.result
    ax.plot(r.t, d.speed, color=OPTIMUM, label="optimum")
    ax.set(ylabel=r"$|v|$ [m/s]", title=r"(c) bike speed $|v|$")
    given = [sc.compare_time for sc in d.scenarios if sc.compare_time is not None]
    t1 = given[0] if given else float(r.t[-1])
    if r.t[-1] >= t1:
        v0, v1 = float(d.speed[0]), float(np.interp(t1, r.t, d.speed))
        dot(ax, 0.0, v0, OPTIMUM)
        dot(ax, t1, v1, OPTIMUM)
        # The value goes into the legend, which stays inside the panel whatever T and t1 are.
        ax.hlines(v0, 0.0, t1, color=BOUND, ls=":", lw=0.9,
                  label=rf"$\Delta v$ = {v1 - v0:.2f} m/s (t = 0 → {t1:g} s)")  # fmt: skip
        ax.annotate("", (t1, v1), (t1, v0), arrowprops={"arrowstyle": "<->", "lw": 0.9})


def _versus_passive(d: FigureData) -> Figure:
    """phi(t) and speed of the optimum and of the three u = 0 runs, up to phi(T)."""
    r = d.result
    sym, unit = _coordinate(d)
    s_T = float(r.x[-1, 0])
    fig = Figure(figsize=(7.6, 3.6))
    a, b = fig.subplots(1, 2, sharex=True)
    reach = rf"optimum: reaches its ${sym}(T)$ at T = {r.t[-1]:.2f} s"
    a.plot(r.t, r.x[:, 0], color=OPTIMUM, label=reach)
    b.plot(r.t, d.speed, color=OPTIMUM)
    dot(a, r.t[-1], s_T, OPTIMUM)
    for run in d.runs:
        t, x = _until_target(run)
        full = d.evaluation.passive[run.label]
        speed = np.interp(t, full.t, full.kin.speed)
        color = PASSIVE[run.label]
        arrival = "never" if run.time_to_target is None else f"at {run.time_to_target:.2f} s"
        a.plot(t, x[:, 0], color=color, lw=1.1, label=f"{_passive_label(run)}: {arrival}")
        b.plot(t, speed, color=color, lw=1.1)
        if run.time_to_target is not None:
            dot(a, t[-1], x[-1, 0], color)
            dot(b, t[-1], speed[-1], color)
    a.axhline(s_T, color=BOUND, ls=":", lw=0.9, label=rf"${sym}(T)$ = {s_T:.3f} {unit}")
    a.set(
        xlabel="t [s]",
        ylabel=rf"${sym}$ [{unit}]",
        title=rf"Progress; dots: ${sym}$ = ${sym}(T)$ reached",
    )
    b.set(xlabel="t [s]", ylabel=r"$|v|$ [m/s]", title=rf"Bike speed $|v|$ until ${sym}(T)$")
    frame(fig, bottom=BOTTOM + legend_below(fig, [a], ncols=2))
    return fig


def _energy(d: FigureData) -> Figure:
    """The energy balance's residual along the passive runs (zero for the exact dynamics)."""
    fig = Figure(figsize=(7.6, 3.2))
    ax = fig.subplots()
    worst = 0.0
    for run in d.runs:
        drift = d.evaluation.drift(run.label)
        worst = max(worst, float(np.max(np.abs(drift))))
        ax.plot(
            run.trajectory.t, drift, color=PASSIVE[run.label], lw=1.0, label=_passive_label(run)
        )
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    frame(fig, top=TOP + 0.1, bottom=BOTTOM + legend_below(fig, [ax], ncols=3))
    if d.result.settings.params.has_losses:
        ylabel = r"$(E(t) - E(0) - W_\mathrm{link} + W_\mathrm{loss})\,/\,E(0)$ [-]"
        what = "Energy balance"
    else:
        ylabel, what = r"$(E(t) - E(0))\,/\,E(0)$ [-]", "Energy"
    ax.set(
        xlabel="t [s]",
        ylabel=ylabel,
        title=rf"{what} $E = K + U$ along the $u = 0$ runs (RK4, h = {d.result.h:.4g} s): "
        f"max |drift| = {worst:.1e}",
    )
    return fig


def _contact(d: FigureData) -> Figure:
    """Normal force with lift-off, the grip the line needs, and the rider's powers."""
    r, o = d.result, d.evaluation.optimum
    c, weight = o.contact, o.weight
    fig = Figure(figsize=(7.6, 6.2))
    a, b, e = fig.subplots(3, 1, sharex=True)
    a.plot(r.t, c.normal, color=OPTIMUM, label=r"normal force $N = G \cdot \nu$")
    a.plot(o.stage_t.ravel(), o.stage_contact.normal.ravel(), ".", color=OPTIMUM, ms=1.2,
           alpha=0.4, label="at the RK4 stages")  # fmt: skip
    a.axhline(weight, color=BOUND, ls=":", lw=0.9, label=f"total weight {weight:.0f} N")
    a.axhline(0.0, color=MEASURED, lw=0.9, label="lift-off (N < 0)")
    a.fill_between(r.t, c.normal, 0.0, where=c.normal < 0, color=MEASURED, alpha=0.3)
    a.set(ylabel="N [N]", title="Ground force on the bike, normal to the surface")
    where = f"where $N \\geq$ {derived.GRIP_MIN_LOAD:.0%} of the weight"
    b.plot(r.t, derived.grip_shown(c.normal, c.grip, weight), color=OPTIMUM,
           label=r"$\sqrt{S^2 + T^2} / N$ " + where)  # fmt: skip
    b.set(ylabel="grip needed [-]", title="Friction coefficient the line needs")
    e.plot(r.t, c.power_link / 1e3, color=OPTIMUM, label=r"$P_\mathrm{link} = (F_r \cdot n)\,l'$")
    e.plot(r.t, c.power_internal / 1e3, color=PASSIVE["l_mid"], lw=1.0,
           label=r"$P_\mathrm{int} = F_r \cdot (v_r - v_b)$")  # fmt: skip
    e.axhline(derived.RIDER_PEAK_POWER_W / 1e3, color=BOUND, ls="--", lw=0.9,
              label="elite BMX peak pedalling power (1.54 kW)")  # fmt: skip
    e.set(xlabel="t [s]", ylabel="power [kW]",
          title=f"Rider power; link work {o.work_link[-1]:.0f} J over the run")  # fmt: skip
    frame(fig, left=LEFT + 0.12)
    for ax, ncols in ((a, 2), (b, 1), (e, 2)):
        legend_on_top(ax, ncols=ncols)
    return fig


def _track(d: FigureData) -> Figure:
    """Plan view of the track with the line coloured by speed and the rider; elevation profile.

    The 3-D view is the viewer's (ride.html): here each axis keeps a readable scale.
    """
    r = d.result
    track = r.settings.track
    s = r.x[:, 0]
    keep = s <= s[0] + track.extent if track.closed else np.ones_like(s, bool)
    norm = Normalize(float(d.speed[keep].min()), float(d.speed[keep].max()))
    fig = Figure(figsize=(7.6, 4.0))
    plan, profile = fig.subplots(1, 2, width_ratios=(1, 1.15))
    line = line_of(r.settings)
    span = surface_span(track, s)
    band = ribbon(track, span, r.backend) if line is None else strip(line, span)
    for edge in (band[:, 0], band[:, -1]):
        plan.plot(edge[0], edge[1], color="0.6", lw=0.7)
    surface = "track surface (2 m wide)" if line is None else "the strip the line may use"
    plan.fill(np.append(band[0, 0], band[0, -1][::-1]), np.append(band[1, 0], band[1, -1][::-1]),
              color="0.9", lw=0, label=surface)  # fmt: skip
    own = None
    if line is not None:  # the file's own path beside the chosen line
        own = centreline(track, s, r.backend)
        plan.plot(own[keep, 0], own[keep, 1], color="0.3", lw=1.0, ls="--",
                  label="the track file's path")  # fmt: skip
    bike = d.kin.bike[keep]
    path = LineCollection(list(np.stack([bike[:-1, :2], bike[1:, :2]], axis=1)), cmap="viridis",
                          norm=norm, linewidths=2.2)  # fmt: skip
    path.set_array(d.speed[keep][:-1])
    plan.add_collection(path)
    marks = np.linspace(0, int(np.flatnonzero(keep)[-1]), 9).astype(int)
    for b, rr in zip(d.kin.bike[marks], d.kin.rider[marks], strict=True):
        plan.plot(*np.stack([b, rr])[:, :2].T, color="k", lw=0.9)
    plan.plot(*d.kin.rider[marks, :2].T, "o", color=MEASURED, ms=3.5, label="rider, 9 instants")
    plan.set_aspect("equal", adjustable="datalim")
    shown = "first lap" if track.closed and s[-1] >= s[0] + track.extent else "horizon"
    free = "" if line is None else ", free line"
    plan.set(
        xlabel="x [m]", ylabel="y [m]", title=f"Track '{track.name}' from above, {shown}{free}"
    )
    sym, unit = _coordinate(d)
    profile.plot(s, d.kin.bike[:, 2], color="k", lw=1.1, label="bike (track height)")
    profile.plot(s, d.kin.rider[:, 2], color=MEASURED, lw=1.1, label="rider")
    if own is not None:
        profile.plot(s, own[:, 2], color="0.3", lw=1.0, ls="--", label="the file's path")
    profile.set(xlabel=rf"${sym}$ [{unit}]", ylabel="z [m]", title="Elevation along the run")
    bar = 0.12  # the colour bar's height [in], below the panels' axis labels
    frame(fig, left=LEFT + 0.1, bottom=BOTTOM + bar + 0.5)
    legend_on_top(profile)
    legend_on_top(plan)
    height = fig.get_size_inches()[1]
    cax = fig.add_axes((0.25, 0.42 / height, 0.5, bar / height))
    fig.colorbar(path, cax=cax, orientation="horizontal", label="bike speed [m/s]")
    return fig


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "states", "the paper's Fig. (a)-(d): s, l, bike speed with Delta v, input u", _states
    ),
    FigureSpec("passive", "optimal pumping vs the three passive (u = 0) runs", _versus_passive),
    FigureSpec(
        "energy",
        "relative drift of the energy balance (K + U, work) along the passive runs",
        _energy,
    ),
    FigureSpec(
        "track", "the track from above, the line coloured by speed, the rider; elevation", _track
    ),
    FigureSpec("contact", "normal force and lift-off, grip needed, rider power", _contact),
    FigureSpec(
        "guide",
        "the pumping guide: link (coloured by phase), push, power and speed against the "
        "distance along the line, with the track's crests, troughs and berms",
        guide_figure.draw,
    ),
)


def figures_for(scenarios: tuple[Scenario, ...] = ()) -> tuple[FigureSpec, ...]:
    """The figures of a solve: the generic ones, then each scenario's own."""
    return FIGURES + tuple(spec for sc in scenarios for spec in sc.figures())


def file_names(specs: tuple[FigureSpec, ...], formats: tuple[str, ...] = FORMATS) -> list[str]:
    """Every file write_all may write for these figures, in order."""
    return [f"{spec.stem}.{ext}" for spec in specs for ext in formats]


def captions(specs: tuple[FigureSpec, ...]) -> dict[str, str]:
    """The caption of each figure, by file stem."""
    return {spec.stem: spec.caption for spec in specs}


def announcement(count: int, formats: tuple[str, ...], processes: int) -> str:
    """The terminal line shown while ``count`` figures are drawn."""
    n = min(processes, count)
    kinds = ", ".join(f.upper() for f in FORMATS if f in formats or f == "png")
    return f"pumptrack: drawing {count} figures ({kinds}, {n} process{'es' if n > 1 else ''}) ..."


def write_all(
    out: Path,
    result: OcpResult,
    runs: list[PassiveRun],
    evaluation: Evaluation,
    formats: tuple[str, ...] = ("png",),
    processes: int | None = None,
    scenarios: tuple[Scenario, ...] = (),
) -> list[str]:
    """Draw every figure into ``out`` (PNG, and SVG if in ``formats``); the file names written.

    ``evaluation`` holds the derived quantities (evaluated once by the caller). The figures
    are drawn one per job in ``processes`` workers (default: as many as cores are idle,
    :func:`pumptrack.parallel.workers`); the files do not depend on that.
    """
    data = FigureData(result, runs, evaluation, scenarios)
    specs = figures_for(scenarios)
    formats = tuple(f for f in FORMATS if f in formats or f == "png")

    def draw(i: int) -> list[str]:
        with mpl.rc_context(STYLE):
            return save(specs[i].draw(data), out, specs[i].stem, formats)

    return [name for names in parallel.run(draw, len(specs), processes) for name in names]

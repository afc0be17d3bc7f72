"""The paper's figures and the reproduction's checks, as PNG and SVG.

``write_all`` draws every figure of :data:`FIGURES` for a solved OCP and its passive runs.
Figures are built on ``matplotlib.figure.Figure`` directly (no pyplot, no global backend
state); PNGs are rendered by Agg. ``python -m pumptrack.plots RESULTS_DIR`` redraws them from
RESULTS_DIR/trajectory.csv and summary.json without solving again (the passive runs are
re-simulated from the recorded settings).
"""

from __future__ import annotations

import argparse
import io
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator
from mpl_toolkits.mplot3d.art3d import Line3DCollection
from PIL import Image

from pumptrack import dynamics, experiment, passive, results
from pumptrack.ocp import OcpResult
from pumptrack.passive import PassiveRun

#: One small style for every figure.
STYLE = {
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
    "savefig.bbox": "tight",
    "savefig.dpi": 150,
    "svg.hashsalt": "pumptrack",  # stable SVG ids, so that re-rendering gives the same file
}
OPTIMUM = "#1f4e79"
MEASURED = "#b2182b"
BOUND = "0.35"
PASSIVE = {"l_min": "#e08214", "l_mid": "#8073ac", "l_max": "#1b9e77"}
FORMATS = ("png", "svg")
#: The curve's entry (where the measured record's t = 0 is placed on the optimum), apex, exit.
PHASES = (
    (math.pi / 4, r"entry, $\varphi = \pi/4$"),
    (math.pi / 2, r"apex, $\varphi = \pi/2$"),
    (3 * math.pi / 4, r"exit, $\varphi = 3\pi/4$"),
)
ALIGNMENT = (
    "time is shifted only, not scaled: the measurement's t = 0 (the start of its record) is "
    "placed where the optimum first passes phi = pi/4, half way in phi between the middle of "
    "the straight (phi = 0) and the first apex (phi = pi/2)"
)


@dataclass(frozen=True)
class _Data:
    """What the figures are drawn from: the optimum, its kinematics and the passive runs."""

    result: OcpResult
    runs: list[PassiveRun]
    kin: dynamics.Kinematics  #: of the optimum

    @property
    def speed(self) -> np.ndarray:
        """Bike speed of the optimum [m/s]."""
        return self.kin.speed


def _bounds(ax: Axes, bounds: tuple[float, float], label: str) -> None:
    """Both bounds as dashed horizontal lines, one legend entry."""
    for k, value in enumerate(bounds):
        ax.axhline(value, color=BOUND, ls="--", lw=0.9, label=label if k == 0 else None)


def _time_at_phi(t: np.ndarray, phi: np.ndarray, target: float) -> float | None:
    """First time phi(t) reaches ``target``, linearly interpolated; None if it never does."""
    k = int(np.argmax(phi >= target))
    if phi[k] < target:
        return None
    if k == 0:
        return float(t[0])
    return float(np.interp(target, phi[k - 1 : k + 1], t[k - 1 : k + 1]))


def _until_phi_T(run: PassiveRun) -> tuple[np.ndarray, np.ndarray]:
    """A passive run's t and x up to the time it reaches phi(T) (its whole length if never)."""
    t, x = run.trajectory.t, run.trajectory.x
    if run.time_to_phi_T is None:
        return t, x
    keep = t < run.time_to_phi_T
    x_end = np.array([np.interp(run.time_to_phi_T, t, x[:, i]) for i in range(x.shape[1])])
    return np.append(t[keep], run.time_to_phi_T), np.vstack([x[keep], x_end])


def _passive_label(run: PassiveRun) -> str:
    return rf"passive, $l_0$ = {run.label} = {run.l0:.3f} m"


def _dot(ax: Axes, x: float, y: float, color: str) -> None:
    """Mark one point (an arrival, a compared instant)."""
    ax.plot(x, y, "o", color=color, ms=4)


def _states(d: _Data) -> Figure:
    """The paper's Fig. (a)-(d): phi, l, bike speed with Delta v, and u* over time."""
    r, s = d.result, d.result.settings
    fig = Figure(figsize=(7.6, 5.4), layout="constrained")
    (a, b), (c, e) = fig.subplots(2, 2, sharex=True)
    a.plot(r.t, r.x[:, 0], color=OPTIMUM, label="optimum")
    a.axhline(
        2 * math.pi, color=BOUND, ls=":", lw=0.9, label=r"$2\pi$ (paper: $\varphi(T)\approx 2\pi$)"
    )
    _dot(a, r.t[-1], r.x[-1, 0], OPTIMUM)
    a.annotate(
        rf"$\varphi(T)$ = {r.x[-1, 0]:.3f} rad",
        (r.t[-1], r.x[-1, 0]),
        xytext=(-4, -12),
        textcoords="offset points",
        ha="right",
    )
    a.set(ylabel=r"$\varphi$ [rad]", title=r"(a) state $\varphi$")
    a.legend(loc="upper left")
    b.plot(r.t, r.x[:, 2], color=OPTIMUM, label="optimum")
    _bounds(b, s.l_bounds, r"$l$ bounds")
    b.set(ylabel=r"$l$ [m]", title=r"(b) state $l$")
    b.legend(loc="center right")
    _delta_v(c, d)
    e.stairs(r.u, r.t, color=OPTIMUM, baseline=None, label=r"$u^\star$ (piecewise constant)")
    _bounds(e, s.u_bounds, r"$u$ bounds")
    e.set(ylabel=r"$u^\star = \ddot{l}$ [m/s²]", title=r"(d) optimal input $u^\star$")
    e.legend(loc="center right")
    for ax in (c, e):
        ax.set_xlabel("t [s]")
    return fig


def _delta_v(ax: Axes, d: _Data) -> None:
    """Panel (c): bike speed, with the speed gain between t = 0 and t = 2.89 s if T reaches it."""
    r = d.result
    ax.plot(r.t, d.speed, color=OPTIMUM, label="optimum")
    ax.set(ylabel=r"$|v|$ [m/s]", title=r"(c) bike speed $|v|$")
    ax.legend(loc="upper left")
    t1 = results.T_COMPARE
    if r.t[-1] < t1:
        return
    v0, v1 = float(d.speed[0]), results.speed_at(r.t, d.speed, t1)
    _dot(ax, 0.0, v0, OPTIMUM)
    _dot(ax, t1, v1, OPTIMUM)
    ax.hlines(v0, 0.0, t1, color=BOUND, ls=":", lw=0.9)
    ax.annotate("", (t1, v1), (t1, v0), arrowprops={"arrowstyle": "<->", "lw": 0.9})
    ax.annotate(
        rf"$\Delta v$ = {v1 - v0:.2f} m/s" + f"\n(t = 0 → {t1} s)",
        (t1, (v0 + v1) / 2),
        xytext=(6, 0),
        textcoords="offset points",
        va="center",
    )


def _versus_passive(d: _Data) -> Figure:
    """phi(t) and speed of the optimum and of the three u = 0 runs, up to phi(T)."""
    r = d.result
    phi_T = float(r.x[-1, 0])
    fig = Figure(figsize=(7.6, 3.6), layout="constrained")
    a, b = fig.subplots(1, 2, sharex=True)
    reach = rf"optimum: reaches its $\varphi(T)$ at T = {r.t[-1]:.2f} s"
    a.plot(r.t, r.x[:, 0], color=OPTIMUM, label=reach)
    b.plot(r.t, d.speed, color=OPTIMUM)
    _dot(a, r.t[-1], phi_T, OPTIMUM)
    for run in d.runs:
        t, x = _until_phi_T(run)
        speed = dynamics.kinematics(x, r.settings.params, r.backend).speed
        color = PASSIVE[run.label]
        arrival = "never" if run.time_to_phi_T is None else f"at {run.time_to_phi_T:.2f} s"
        a.plot(t, x[:, 0], color=color, lw=1.1, label=f"{_passive_label(run)}: {arrival}")
        b.plot(t, speed, color=color, lw=1.1)
        if run.time_to_phi_T is not None:
            _dot(a, t[-1], x[-1, 0], color)
            _dot(b, t[-1], speed[-1], color)
    a.axhline(phi_T, color=BOUND, ls=":", lw=0.9, label=rf"$\varphi(T)$ = {phi_T:.3f} rad")
    a.set(
        xlabel="t [s]",
        ylabel=r"$\varphi$ [rad]",
        title=r"Progress; dots: $\varphi$ = $\varphi(T)$ reached",
    )
    b.set(xlabel="t [s]", ylabel=r"$|v|$ [m/s]", title=r"Bike speed $|v|$ until $\varphi(T)$")
    fig.legend(loc="outside lower center", ncols=2)
    return fig


def _validation(d: _Data) -> Figure:
    """Measured l(t) beside the optimal l(t) over the first curve, aligned at the curve entry."""
    r = d.result
    m = experiment.load_measurement()
    phi = r.x[:, 0]
    times = [_time_at_phi(r.t, phi, at) for at, _ in PHASES]
    t_entry = times[0]
    shift = 0.0 if t_entry is None else t_entry
    curve = phi <= math.pi
    fig = Figure(figsize=(7.6, 3.6), layout="constrained")
    ax = fig.subplots()
    optimum = r"optimum, $\varphi \in [0, \pi]$" + (
        " (never enters: not aligned)" if t_entry is None else ""
    )
    ax.plot(r.t[curve] - shift, r.x[curve, 2], color=OPTIMUM, label=optimum)
    ax.plot(m.t, m.l, color=MEASURED, label=f"measured ({m.t[-1]:.2f} s at 100 Hz)")
    _bounds(ax, r.settings.l_bounds, r"$l$ bounds (min/max of the measurement)")
    reached = [
        (t - shift, name) for t, (_, name) in zip(times, PHASES, strict=True) if t is not None
    ]
    for k, (at, _) in enumerate(reached):
        ax.axvline(
            at, color="k", ls=":", lw=0.8, label=None if k else "optimum's entry, apex, exit"
        )
    top = ax.secondary_xaxis("top")
    top.set_xticks([at for at, _ in reached], labels=[name for _, name in reached], fontsize=7)
    top.tick_params(length=0)
    ax.set(
        xlabel=r"$t - t_\mathrm{entry}$ [s]",
        ylabel=r"$l$ [m]",
        title=r"Measured vs optimal $l(t)$ over one curve, aligned at the curve entry:"
        "\n"
        r"the optimum's first pass through $\varphi = \pi/4$ = the start of the measured record",
    )
    fig.legend(loc="outside lower center", ncols=4)
    return fig


def _a_vs_l_ddot(d: _Data) -> Figure:
    """Measured a(t) and the Savitzky-Golay l''(t) of the measured l(t)."""
    m = experiment.load_measurement()
    _, l_ddot = experiment.smoothed_derivatives(m.t, m.l)
    c = experiment.compare_a_with_l_ddot(m.t, m.l, m.a)
    fig = Figure(figsize=(7.6, 3.4), layout="constrained")
    ax = fig.subplots()
    ax.plot(m.t, m.a, color=MEASURED, label=r"$a(t)$, measured")
    ax.plot(
        m.t,
        l_ddot,
        color=OPTIMUM,
        label=rf"$\ddot{{l}}(t)$ of the measured $l$, Savitzky-Golay "
        f"({experiment.SAVGOL_WINDOW_SAMPLES} samples, order {experiment.SAVGOL_POLYORDER})",
    )
    _bounds(ax, d.result.settings.u_bounds, r"$u$ bounds (min/max of $a$)")
    ax.set(
        xlabel="t [s]",
        ylabel="acceleration [m/s²]",
        title=r"Measured $a(t)$ vs $\ddot{l}(t)$; the paper bounds $u = \ddot{l}$ by $a$",
    )
    fig.legend(
        loc="outside lower center",
        ncols=3,
        title=rf"correlation {c.correlation:.3f}, RMS($a - \ddot{{l}}$) = "
        f"{c.rms_difference_m_per_s2:.1f} m/s²",
    )
    return fig


def _energy(d: _Data) -> Figure:
    """Relative drift of K + U along the passive runs (exactly conserved by the ODE)."""
    s = d.result.settings
    fig = Figure(figsize=(7.6, 3.2), layout="constrained")
    ax = fig.subplots()
    worst = 0.0
    for run in d.runs:
        drift = passive.relative_energy_drift(run.trajectory, s.params, d.result.backend)
        worst = max(worst, float(np.max(np.abs(drift))))
        ax.plot(
            run.trajectory.t, drift, color=PASSIVE[run.label], lw=1.0, label=_passive_label(run)
        )
    ax.ticklabel_format(axis="y", style="sci", scilimits=(0, 0))
    fig.legend(loc="outside lower center", ncols=3)
    ax.set(
        xlabel="t [s]",
        ylabel=r"$(E(t) - E(0))\,/\,E(0)$ [-]",
        title=rf"Energy $E = K + U$ along the $u = 0$ runs (RK4, h = {s.h} s): "
        f"max |drift| = {worst:.1e}",
    )
    return fig


def _surface(d: _Data, phi_range: tuple[float, float]) -> tuple[np.ndarray, ...]:
    """x, y, z of the torus band theta in [0, pi/2] (the path's range) over ``phi_range``."""
    p = d.result.settings.params
    n_phi = max(2, round(72 * (phi_range[1] - phi_range[0]) / math.pi))
    phi, theta = np.meshgrid(np.linspace(*phi_range, n_phi), np.linspace(0, np.pi / 2, 9))
    rho = p.r * np.cos(theta)
    return (p.R + rho) * np.cos(phi), (p.lam * p.R + rho) * np.sin(phi), p.r * (1 - np.sin(theta))


def _path_3d(ax: Axes, d: _Data, keep: np.ndarray, norm: Normalize) -> Line3DCollection:
    """The bike's path over the samples ``keep``, coloured by speed."""
    bike = d.kin.bike[keep]
    path = Line3DCollection(np.stack([bike[:-1], bike[1:]], axis=1), cmap="viridis", norm=norm)
    path.set_linewidth(2.2)
    path.set_array(d.speed[keep][:-1])
    ax.add_collection(path)
    return path


def _riders_3d(ax: Axes, d: _Data, marks: list[int]) -> None:
    """Rider and bike at the samples ``marks``, joined by the link l."""
    bike, rider = d.kin.bike[marks], d.kin.rider[marks]
    for b, r in zip(bike, rider, strict=True):
        ax.plot(*np.stack([b, r]).T, color="k", lw=0.9)
    ax.scatter(*rider.T, color=MEASURED, s=10, depthshade=False, label=r"rider $x^r$")
    ax.scatter(*bike.T, color="k", s=5, depthshade=False, label=r"bike $x^b$, link $l$")


def _track(d: _Data) -> Figure:
    """3-D view of the track band with the first lap coloured by speed, and a zoom on the apex."""
    r = d.result
    phi = r.x[:, 0]
    lap = phi <= 2 * math.pi
    apex = (phi >= 3 * math.pi / 8) & (phi <= 5 * math.pi / 8)
    norm = Normalize(float(d.speed[lap].min()), float(d.speed[lap].max()))
    fig = Figure(figsize=(7.6, 4.4), layout="constrained")
    full = fig.add_subplot(1, 2, 1, projection="3d")
    zoom = fig.add_subplot(1, 2, 2, projection="3d")
    for ax, (lo, hi) in ((full, (0.0, 2 * math.pi)), (zoom, (3 * math.pi / 8, 5 * math.pi / 8))):
        ax.plot_surface(*_surface(d, (lo, hi)), color="0.75", alpha=0.3, linewidth=0, shade=False)
    path = _path_3d(full, d, lap, norm)
    _path_3d(zoom, d, apex, norm)
    eighths = [k * math.pi / 4 for k in range(8) if k * math.pi / 4 <= phi[-1]]
    _riders_3d(full, d, [int(np.argmax(phi >= target)) for target in eighths])
    every = max(1, int(apex.sum()) // 12)
    _riders_3d(zoom, d, list(np.flatnonzero(apex)[::every]))
    span = "First lap" if phi[-1] >= 2 * math.pi else "Horizon"
    full.set_title(rf"{span} ($t \leq$ {r.t[lap][-1]:.2f} s); rider at $\varphi = k\pi/4$")
    zoom.set_title(
        rf"First apex, $\varphi \in [3\pi/8, 5\pi/8]$; rider every {every * r.settings.h:.2g} s"
    )
    for axis in (zoom.xaxis, zoom.yaxis):
        axis.set_major_locator(MaxNLocator(4))
    for ax in (full, zoom):
        ax.set_aspect("equal")
        ax.set(xlabel="x [m]", ylabel="y [m]")
        ax.set_zticks([0.0, 1.0])
        ax.zaxis.set_rotate_label(False)
    full.set_zlabel("z [m]", rotation=90, labelpad=-1)
    zoom.set_zlabel("z [m]", rotation=90)
    full.view_init(elev=35, azim=-60)
    zoom.view_init(elev=30, azim=-135)
    fig.colorbar(
        path, ax=[full, zoom], location="bottom", shrink=0.5, label=r"bike speed $|v|$ [m/s]"
    )
    zoom.legend(loc="upper right")
    fig.suptitle(
        r"Track: the torus band $\theta \in [0, \pi/2]$ holding the path "
        r"$\theta = \frac{\pi}{2}\cos^2\varphi$"
    )
    return fig


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its file stem, what it shows (for the report) and how it is drawn."""

    stem: str
    caption: str
    draw: Callable[[_Data], Figure]


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "states", "the paper's Fig. (a)-(d): phi, l, bike speed with Delta v, input u", _states
    ),
    FigureSpec("passive", "optimal pumping vs the three passive (u = 0) runs", _versus_passive),
    FigureSpec(
        "validation",
        "measured vs optimal l(t) over one curve, aligned at the curve entry phi = pi/4",
        _validation,
    ),
    FigureSpec("a_vs_l_ddot", "measured a(t) vs l''(t) of the measured l(t)", _a_vs_l_ddot),
    FigureSpec("energy", "relative drift of K + U along the passive runs", _energy),
    FigureSpec("track", "the track band, the path coloured by speed, rider positions", _track),
)


def file_names() -> list[str]:
    """Every file write_all writes, in order."""
    return [f"{spec.stem}.{ext}" for spec in FIGURES for ext in FORMATS]


def caption(stem: str) -> str:
    """The caption of the figure with this file stem."""
    return next(spec.caption for spec in FIGURES if spec.stem == stem)


def _save_png(fig: Figure, path: Path) -> None:
    """Render with Agg and store as a 256-colour palette PNG.

    Line art loses nothing visible, and the file is a third of the RGBA one, which keeps the
    committed docs/results small.
    """
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    buffer.seek(0)
    with Image.open(buffer) as rgba:
        rgba.convert("RGB").quantize(256).save(path, format="png", optimize=True)


def _save(fig: Figure, out: Path, stem: str) -> list[str]:
    """The figure as PNG and SVG (without a date, so that redrawing gives the same bytes)."""
    _save_png(fig, out / f"{stem}.png")
    fig.savefig(out / f"{stem}.svg", metadata={"Date": None})
    return [f"{stem}.{ext}" for ext in FORMATS]


def write_all(out: Path, result: OcpResult, runs: list[PassiveRun]) -> list[str]:
    """Draw every figure into ``out`` as PNG and SVG; the file names written."""
    kin = dynamics.kinematics(result.x, result.settings.params, result.backend)
    data = _Data(result, runs, kin)
    names = []
    with mpl.rc_context(STYLE):
        for spec in FIGURES:
            names += _save(spec.draw(data), out, spec.stem)
    return names


def main(argv: list[str] | None = None) -> int:
    """Redraw the figures of a results folder; 0 on success, 2 if the folder is unusable."""
    p = argparse.ArgumentParser(
        prog="python -m pumptrack.plots", description=__doc__.split("\n")[0]
    )
    p.add_argument("results", type=Path, help="folder with trajectory.csv and summary.json")
    folder = p.parse_args(argv).results
    try:
        result = results.load_result(folder)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    names = write_all(folder, result, passive.runs_for(result))
    print(f"wrote {', '.join(names)} to {folder}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())

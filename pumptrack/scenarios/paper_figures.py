"""The paper's own figures: its measured ride against the optimum, and its measured a vs l''.

Drawn only on the paper's track (:mod:`pumptrack.scenarios.paper_scenario`).
"""

from __future__ import annotations

import math

from matplotlib.figure import Figure

from pumptrack import experiment
from pumptrack import figure_kit as kit
from pumptrack.scenarios import paper
from pumptrack.trajectory import crossing


def _validation(d: kit.FigureData) -> Figure:
    """Measured l(t) beside the optimal l(t) over the first curve, aligned at the curve entry."""
    r = d.result
    m = experiment.load_measurement()
    phi = r.x[:, 0]
    times = [crossing(r.t, phi, at) for at, _ in paper.PHASES]
    t_entry = times[0]
    shift = 0.0 if t_entry is None else t_entry
    curve = phi <= math.pi
    fig = Figure(figsize=(7.6, 4.0))
    ax = fig.subplots()
    optimum = r"optimum, $\varphi \in [0, \pi]$" + (
        " (never enters: not aligned)" if t_entry is None else ""
    )
    ax.plot(r.t[curve] - shift, r.x[curve, 2], color=kit.OPTIMUM, label=optimum)
    ax.plot(m.t, m.l, color=kit.MEASURED, label=f"measured ({m.t[-1]:.2f} s at 100 Hz)")
    kit.bounds_lines(ax, r.settings.l_bounds, r"$l$ bounds (min/max of the measurement)")
    reached = [
        (t - shift, name) for t, (_, name) in zip(times, paper.PHASES, strict=True) if t is not None
    ]
    for k, (at, _) in enumerate(reached):
        ax.axvline(
            at, color="k", ls=":", lw=0.8, label=None if k else "optimum's entry, apex, exit"
        )
    top = ax.secondary_xaxis("top")
    top.set_xticks([at for at, _ in reached], labels=[name for _, name in reached], fontsize=7)
    top.tick_params(length=0)
    ax.set(xlabel=r"$t - t_\mathrm{entry}$ [s]", ylabel=r"$l$ [m]")
    ax.set_title(
        r"Measured vs optimal $l(t)$ over one curve, aligned at the curve entry:"
        "\n"
        r"the optimum's first pass through $\varphi = \pi/4$ = the start of the measured record",
        y=1.08,  # above the phase names on the top axis
    )
    kit.frame(fig, top=kit.TOP + 0.42, bottom=kit.BOTTOM + kit.legend_below(fig, [ax], 2))
    return fig


def _a_vs_l_ddot(d: kit.FigureData) -> Figure:
    """Measured a(t) and the Savitzky-Golay l''(t) of the measured l(t)."""
    m = experiment.load_measurement()
    _, l_ddot = experiment.smoothed_derivatives(m.t, m.l)
    c = experiment.compare_a_with_l_ddot(m.t, m.l, m.a)
    fig = Figure(figsize=(7.6, 3.4))
    ax = fig.subplots()
    ax.plot(m.t, m.a, color=kit.MEASURED, label=r"$a(t)$, measured")
    ax.plot(
        m.t,
        l_ddot,
        color=kit.OPTIMUM,
        label=rf"$\ddot{{l}}(t)$ of the measured $l$, Savitzky-Golay "
        f"({experiment.SAVGOL_WINDOW_SAMPLES} samples, order {experiment.SAVGOL_POLYORDER})",
    )
    kit.bounds_lines(ax, d.result.settings.u_bounds, r"$u$ bounds (min/max of $a$)")
    ax.set(
        xlabel="t [s]",
        ylabel="acceleration [m/s²]",
        title=r"Measured $a(t)$ vs $\ddot{l}(t)$; the paper bounds $u = \ddot{l}$ by $a$",
    )
    title = (
        rf"correlation {c.correlation:.3f}, RMS($a - \ddot{{l}}$) = "
        f"{c.rms_difference_m_per_s2:.1f} m/s²"
    )
    kit.frame(fig, bottom=kit.BOTTOM + kit.legend_below(fig, [ax], 3, title))
    return fig


FIGURES: tuple[kit.FigureSpec, ...] = (
    kit.FigureSpec(
        "validation",
        "measured vs optimal l(t) over one curve, aligned at the curve entry phi = pi/4",
        _validation,
    ),
    kit.FigureSpec("a_vs_l_ddot", "measured a(t) vs l''(t) of the measured l(t)", _a_vs_l_ddot),
)

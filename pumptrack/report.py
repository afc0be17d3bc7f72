"""report.md: every number the paper reports beside ours, and the checks behind them.

Numbers come from summary.json, from the generated Appendix A check and from the package's
measured data, never typed in here. ``python -m pumptrack.report RESULTS_DIR`` rewrites
RESULTS_DIR/report.md from its summary.json, linking the figures present in the folder.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pumptrack import experiment, plots, results
from pumptrack.sources import GENERATED

APPENDIX_A_CHECK = GENERATED / "appendix_a_check.json"
#: Decimals of the "ours" column (and of the difference).
DIGITS = 4


@dataclass(frozen=True)
class Row:
    """One line of the comparison table: what, the paper's value and ours (None: not given)."""

    label: str
    paper: Callable[[dict], float | str | None]
    ours: Callable[[dict], float | str | None]


def _passive_row(label: str) -> Row:
    paper_key = "passive_l_max_time" if label == "l_max" else None
    return Row(
        f"passive, l0 = {label}: time to reach phi(T) [s]",
        lambda p: p[paper_key] if paper_key else None,
        lambda s: s["passive"][label]["time_to_phi_T"],
    )


ROWS: tuple[Row, ...] = (
    Row("initial bike speed, t = 0 [m/s]", lambda p: p["speed_0"], lambda s: s["speed_0"]),
    Row("phi(T) [rad] (paper: ~ 2 pi)", lambda p: p["phi_T"], lambda s: s["phi_T"]),
    Row(
        f"Delta v, t = 0 -> {results.T_COMPARE:g} s [m/s]",
        lambda p: p["delta_v"],
        lambda s: s["delta_v"],
    ),
    *(_passive_row(label) for label in ("l_min", "l_mid", "l_max")),
    Row("fastest passive run", lambda p: p["passive_best"], lambda s: s["passive_best"]),
    Row(
        "best passive time [s]", lambda p: p["passive_l_max_time"], lambda s: s["passive_best_time"]
    ),
    Row("Delta t = best passive - T [s]", lambda p: p["delta_t"], lambda s: s["delta_t"]),
    Row(
        "lap-time reduction [%]",
        lambda p: p["lap_time_reduction_percent"],
        lambda s: s["lap_time_reduction_percent"],
    ),
)


def _value(v: float | str | None, digits: int | None = None) -> str:
    """A table cell: None as "-", floats with ``digits`` decimals (None: as printed)."""
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}f}" if digits is not None else f"{v:g}"


def _difference(paper: float | str | None, ours: float | str | None) -> str:
    """ours - paper, absolute and relative; "same"/"differs" for labels."""
    if paper is None or ours is None:
        return "-"
    if isinstance(paper, str) or isinstance(ours, str):
        return "same" if paper == ours else "differs"
    rel = f" ({100 * (ours - paper) / abs(paper):+.1f} %)" if paper else ""
    return f"{ours - paper:+.{DIGITS}f}{rel}"


def comparison_table(summary: dict) -> str:
    """The Markdown table: quantity | paper | ours | ours - paper."""
    lines = ["| quantity | paper | ours | ours - paper |", "| --- | ---: | ---: | ---: |"]
    for row in ROWS:
        paper, ours = row.paper(summary["paper"]), row.ours(summary)
        cells = (row.label, _value(paper), _value(ours, DIGITS), _difference(paper, ours))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def appendix_a_section(check: dict) -> str:
    """The verdict of derive/check_appendix.py on the paper's Appendix A, with its table."""
    terms = check["terms"]
    agree = all(t["symbolic"] == "agree" and t["numeric_within_tolerance"] for t in terms.values())
    verdict = "**agree**" if agree else "**do not agree**"
    lines = [
        f"The derived M, F, Q, P and the paper's printed Appendix A {verdict}: symbolically "
        f"(the difference reduces to 0) and numerically at {check['points']} random points for "
        f"{len(check['parameter_sets'])} parameter sets ({', '.join(check['parameter_sets'])}), "
        f"relative tolerance {check['tolerance_relative']:g} ({check['check']}).",
        "",
        "| term | symbolic | numeric within tolerance |",
        "| --- | --- | --- |",
    ]
    lines += [
        f"| {name} | {t['symbolic']} | {'yes' if t['numeric_within_tolerance'] else 'no'} |"
        for name, t in sorted(terms.items())
    ]
    return "\n".join(lines)


def _figure(stem: str, names: list[str]) -> str:
    """The PNG embed of a figure (with its SVG link), or a note when it was not drawn."""
    if f"{stem}.png" not in names:
        return f"*(figure `{stem}` not drawn: run `python -m pumptrack.plots` on this folder)*"
    svg = f" ([SVG]({stem}.svg))" if f"{stem}.svg" in names else ""
    return f"![{stem}]({stem}.png)\n\nFigure `{stem}`: {plots.caption(stem)}.{svg}"


def _solver(summary: dict) -> str:
    s = summary["settings"]
    return "\n".join(
        [
            f"- IPOPT status: **{summary['ipopt_status']}** "
            f"(success: {'yes' if summary['ipopt_success'] else 'no'})",
            f"- iterations: {summary['ipopt_iterations']}",
            f"- solve time: {summary['solve_seconds']:.3f} s, NLP build time: "
            f"{summary['build_seconds']:.3f} s ({summary['backend']} backend)",
            f"- objective: {summary['objective']:.6f}, largest continuity defect: "
            f"{summary['max_defect']:.1e}",
            f"- grid: T = {s['T']:g} s, h = {s['h']:g} s, N = {s['N']} RK4 shooting intervals",
        ]
    )


def _notes(summary: dict) -> str:
    """Where our numbers and the paper's part, stated from the numbers."""
    laps = summary["phi_T"] / (2 * math.pi)
    to_2pi = summary["passive_time_to_2pi"]
    duration = summary["passive_energy_drift"]["duration_seconds"]
    never = f"not within its {duration:g} s"
    times = ", ".join(f"{k}: {never if v is None else f'{v:.3f} s'}" for k, v in to_2pi.items())
    return (
        f"- Our optimum reaches phi(T) = {summary['phi_T']:.3f} rad = {laps:.3f} laps in "
        f"T = {summary['settings']['T']:g} s; the paper's reaches ~ 2 pi. The passive times "
        "above are to *our* phi(T).\n"
        f"- Time of the passive runs to the paper's phi(T) = 2 pi: {times}. The paper's "
        f"passive l_max run needs {summary['paper']['passive_l_max_time']:g} s for its ~ 2 pi."
    )


def _energy(summary: dict, names: list[str]) -> str:
    e = summary["passive_energy_drift"]
    worst = max(e["max_relative"].values())
    runs = ", ".join(f"{k}: {v:.2e}" for k, v in e["max_relative"].items())
    return (
        f"With u = 0 the link does no work, so K + U is a constant of the exact dynamics; "
        f"its drift along the passive runs ({e['duration_seconds']:g} s each, RK4, h = "
        f"{summary['settings']['h']:g} s) measures the integrator's error. Largest relative "
        f"drift |E(t) - E(0)| / E(0): **{worst:.2e}** ({runs}).\n\n" + _figure("energy", names)
    )


def _acceleration(names: list[str]) -> str:
    m = experiment.load_measurement()
    c = experiment.compare_a_with_l_ddot(m.t, m.l, m.a)
    return (
        "The paper bounds u = l'' by the min/max of the measured a(t). Compared with l''(t) "
        f"of the measured l(t) (Savitzky-Golay, {experiment.SAVGOL_WINDOW_SAMPLES} samples, "
        f"order {experiment.SAVGOL_POLYORDER}): {c.verdict} The OCP keeps the paper's u "
        "bounds (min/max of a) as printed.\n\n" + _figure("a_vs_l_ddot", names)
    )


def render(summary: dict, figure_names: list[str], appendix_check: dict) -> str:
    """The whole report.md text."""
    figure_list = "\n".join(f"- [{n}]({n})" for n in figure_names) or "- (none drawn)"
    sections = [
        "# Reproduction report: optimal pumping on a pump-track curve",
        "Golembiewski et al., *The Dynamics of a Bicycle on a Pump Track*, Section III-C. "
        "Every number below is read from `summary.json` of this folder or computed from the "
        "package's data.",
        "## The paper's numbers and ours",
        comparison_table(summary),
        _notes(summary),
        _figure("states", figure_names),
        _figure("passive", figure_names),
        "## IPOPT",
        _solver(summary),
        "## Appendix A",
        appendix_a_section(appendix_check),
        "## Energy conservation",
        _energy(summary, figure_names),
        "## Validation against the measured ride",
        f"Alignment: {plots.ALIGNMENT}.\n\n" + _figure("validation", figure_names),
        "## Is the measured a the l''?",
        _acceleration(figure_names),
        "## The track",
        _figure("track", figure_names),
        "## Figures",
        figure_list,
    ]
    return "\n\n".join(sections) + "\n"


def write(out: Path, summary: dict, figure_names: list[str]) -> Path:
    """Write out/report.md; its path."""
    check = json.loads(APPENDIX_A_CHECK.read_text(encoding="utf-8"))
    path = out / "report.md"
    path.write_text(render(summary, figure_names, check), encoding="utf-8")
    return path


def main(argv: list[str] | None = None) -> int:
    """Rewrite RESULTS_DIR/report.md; 0 on success, 2 if summary.json is unusable."""
    p = argparse.ArgumentParser(
        prog="python -m pumptrack.report", description=__doc__.split("\n")[0]
    )
    p.add_argument("results", type=Path, help="folder with summary.json (and the figures)")
    folder = p.parse_args(argv).results
    names = [n for n in plots.file_names() if (folder / n).is_file()]
    try:
        path = write(folder, results.read_summary(folder / "summary.json"), names)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyError as exc:
        print(f"error: {folder / 'summary.json'} has no entry {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

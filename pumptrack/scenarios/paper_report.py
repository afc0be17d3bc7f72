"""The paper's sections of report.md: its numbers beside ours, Appendix A, the measured ride.

Used by the paper's scenario (:mod:`pumptrack.scenarios.paper_scenario`) on its track only.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass

from pumptrack import experiment
from pumptrack.report_text import DIGITS, value_cell
from pumptrack.scenarios import paper
from pumptrack.sources import GENERATED

APPENDIX_A_CHECK = GENERATED / "appendix_a_check.json"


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
        lambda s: s["passive"][label]["time_to_target"],
    )


ROWS: tuple[Row, ...] = (
    Row("initial bike speed, t = 0 [m/s]", lambda p: p["speed_0"], lambda s: s["speed_0"]),
    Row("phi(T) [rad] (paper: ~ 2 pi)", lambda p: p["phi_T"], lambda s: s["s_T"]),
    Row(
        f"Delta v, t = 0 -> {paper.T_COMPARE:g} s [m/s]",
        lambda p: p["delta_v"],
        lambda s: s["paper"]["delta_v"],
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
        ref, ours = row.paper(summary["paper"]["reference"]), row.ours(summary)
        cells = (row.label, value_cell(ref), value_cell(ours, DIGITS), _difference(ref, ours))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def lap_claim_table(summary: dict) -> str:
    """A minimum-time lap beside the paper's lap-time claim (quantity | paper | ours)."""
    lines = ["| quantity | paper | ours |", "| --- | ---: | ---: |"]
    lines += [f"| {a} | {b} | {c} |" for a, b, c in paper.lap_rows(summary)]
    return "\n".join(lines) + (
        "\n\nThe paper reads its lap-time reduction off a 5 s horizon that covers about one lap "
        "(phi(T) ~ 2 pi) against its passive l_max lap of 6.13 s; here the lap is the least time "
        "to phi = 2 pi from the same start, beside the passive runs' times to the same phi."
    )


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


def _notes(summary: dict) -> str:
    """Where our numbers and the paper's part, stated from the numbers."""
    laps = summary["laps"]
    to_2pi = summary["passive_time_to_lap"]
    duration = summary["passive_energy_drift"]["duration_seconds"]
    never = f"not within its {duration:g} s"
    times = ", ".join(f"{k}: {never if v is None else f'{v:.3f} s'}" for k, v in to_2pi.items())
    return (
        f"- Our optimum reaches phi(T) = {summary['s_T']:.3f} rad = {laps:.3f} laps in "
        f"T = {summary['settings']['T']:g} s; the paper's reaches ~ 2 pi. The passive times "
        "above are to *our* phi(T).\n"
        f"- Time of the passive runs to the paper's phi(T) = 2 pi: {times}. The paper's "
        f"passive l_max run needs {summary['paper']['reference']['passive_l_max_time']:g} s "
        "for its ~ 2 pi."
    )


def _acceleration(names: list[str], figure) -> str:
    m = experiment.load_measurement()
    c = experiment.compare_a_with_l_ddot(m.t, m.l, m.a)
    return (
        "The paper bounds u = l'' by the min/max of the measured a(t). Compared with l''(t) "
        f"of the measured l(t) (Savitzky-Golay, {experiment.SAVGOL_WINDOW_SAMPLES} samples, "
        f"order {experiment.SAVGOL_POLYORDER}): {c.verdict} The OCP keeps the paper's u "
        "bounds (min/max of a) as printed.\n\n" + figure("a_vs_l_ddot", names)
    )


def head_sections(summary: dict, names: list[str], figure) -> list[str]:
    """Title, the comparison table with its notes, and the states and passive figures."""
    return [
        "# Reproduction report: optimal pumping on a pump-track curve",
        "Golembiewski et al., *The Dynamics of a Bicycle on a Pump Track*, Section III-C. "
        "Every number below is read from `summary.json` of this folder or computed from the "
        "package's data.",
        "## The paper's numbers and ours",
        comparison_table(summary),
        _notes(summary),
        figure("states", names),
        figure("passive", names),
    ]


def tail_sections(names: list[str], figure) -> list[str]:
    """Appendix A, the validation against the measured ride, and the a vs l'' check."""
    check = json.loads(APPENDIX_A_CHECK.read_text(encoding="utf-8"))
    return [
        "## Appendix A",
        appendix_a_section(check),
        "## Validation against the measured ride",
        f"Alignment: {paper.ALIGNMENT}.\n\n" + figure("validation", names),
        "## Is the measured a the l''?",
        _acceleration(names, figure),
    ]

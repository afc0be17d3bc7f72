"""The pumping guide in words: report.md's section and the terminal's line, from summary.json's
``guide`` (pumptrack.guide)."""

from __future__ import annotations

from collections.abc import Callable

HEADER = ("| from | to | along the line [m] | do | link [m] | push up to [N] | power [W] | "
          "speed [m/s] |\n|---|---|---|---|---|---|---|---|")  # fmt: skip


def habits(guide: dict) -> str:
    """What the rider mostly does between kinds of feature, e.g. "crest to trough: extend
    (5 of 5)", the commonest pairs first."""
    parts = []
    ranked = sorted(guide["habits"].items(), key=lambda item: -sum(item[1].values()))
    for kinds, counts in ranked:
        phase, n = max(counts.items(), key=lambda item: (item[1], item[0]))
        parts.append(f"{kinds.replace(' -> ', ' to ')}: {phase} ({n} of {sum(counts.values())})")
    return "; ".join(parts) if parts else "the run passes too few crests, troughs or berms"


def _row(r: dict) -> str:
    return (
        f"| {r['start']} | {r['end']} | {r['from_m']:.1f} - {r['to_m']:.1f} | {r['do']} | "
        f"{r['l_from_m']:.2f} to {r['l_to_m']:.2f} | {r['push_N']:.0f} | {r['power_W']:.0f} | "
        f"{r['speed_from_m_s']:.2f} to {r['speed_to_m_s']:.2f} |"
    )


def tables(guide: dict) -> str:
    """One table per lap (closed tracks) or one for the run (open ones)."""
    laps = sorted({r["lap"] for r in guide["stretches"]})
    out = []
    for lap in laps:
        rows = [_row(r) for r in guide["stretches"] if r["lap"] == lap]
        title = f"Lap {lap}:\n\n" if lap else ""
        out.append(title + HEADER + "\n" + "\n".join(rows))
    return "\n\n".join(out)


def section(summary: dict, names: list[str], embed: Callable[[str, list[str]], str]) -> str:
    """report.md's "The pumping guide" section."""
    g = summary["guide"]
    return "\n\n".join(
        [
            "Where on the track the rider compresses (the link shortening faster than "
            f"{g['hold_rate_m_s']:g} m/s), extends (lengthening) or holds, between the "
            f"track's features. Mostly: {habits(g)}.",
            embed("guide", names),
            "Each stretch between two features the run passes (metres along the line from "
            "s = 0): the phases in order with the link's change over each, the link at either "
            "end, the largest push along the link and the link power of largest magnitude "
            "(< 0: the rider absorbs), and the speed at either end. `guide.csv` holds the "
            "same rows.",
            tables(g),
        ]
    )


def line(summary: dict) -> str:
    """The terminal's line."""
    return f"guide: {habits(summary['guide'])} (guide.png, guide.csv)"

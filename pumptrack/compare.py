"""How the pumping of solved runs differs: ``python -m pumptrack.compare DIR ... --out FILE``.

Each DIR is a results folder of ``pumptrack.solve`` (its trajectory.csv and summary.json). The
figure has, against the track coordinate, the link length l (compressed or extended), the
rider's link power with each run's peak-power limit, and the normal force N with N = 0 (below
it the ground pulls); the legend names each run's model, time and verdict (rideable or not).
Written as PNG (a .svg name: as SVG too, beside it); exit status 2, with one line, on a folder
that is not a solve's results or on runs on different tracks.
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import matplotlib as mpl
from matplotlib.figure import Figure

from pumptrack.figure_kit import BOUND, STYLE, frame, legend_below, save

#: The trajectory.csv columns drawn, with their axis labels (the coordinate is column 1).
PANELS = (("l", "l [m]"), ("P_link", "link power [W]"), ("N", "N [kN]"))


class CompareError(ValueError):
    """A folder that cannot be compared (one line)."""


def _run(folder: Path) -> tuple[dict, str, dict[str, list[float]]]:
    """A results folder's summary, track coordinate and trajectory columns."""
    try:
        summary = json.loads((folder / "summary.json").read_text(encoding="utf-8"))
        with (folder / "trajectory.csv").open(encoding="utf-8", newline="") as f:
            rows = list(csv.reader(f))
    except (OSError, json.JSONDecodeError) as exc:
        raise CompareError(f"{folder}: not a solve's results ({exc})") from exc
    header, body = rows[0], rows[1:]
    if not {"t", "l", "P_link", "N"} <= set(header) or "rideable" not in summary:
        raise CompareError(f"{folder}: not a solve's results (no t, l, P_link, N or rideable)")
    columns = {name: [float(r[i]) if r[i] else float("nan") for r in body]
               for i, name in enumerate(header)}  # fmt: skip
    return summary, header[1], columns


def _label(folder: Path, summary: dict) -> str:
    model = (summary.get("model") or {}).get("name", "ideal")
    verdict = "rideable" if summary["rideable"]["verdict"] == "yes" else "not rideable"
    name = model if folder.name == model else f"{folder.name} ({model} model)"
    return f"{name}, T = {summary['T']:.3f} s, {verdict}"


def figure(folders: list[Path]) -> Figure:
    """The comparison figure of these results folders (drawn in the figures' STYLE)."""
    runs = [(folder, *_run(folder)) for folder in folders]
    names = {s["track"]["name"] for _, s, _, _ in runs}
    if len(names) != 1:
        raise CompareError(f"the runs are on different tracks ({', '.join(sorted(names))})")
    with mpl.rc_context(STYLE):
        fig = Figure(figsize=(7.5, 6.5))
        axes = list(fig.subplots(len(PANELS), 1, sharex=True))
        for folder, summary, coordinate, col in runs:
            label = _label(folder, summary)
            for ax, (key, _) in zip(axes, PANELS, strict=True):
                scale = 1e-3 if key == "N" else 1.0
                ax.plot(col[coordinate], [v * scale for v in col[key]],
                        label=label if ax is axes[0] else None)  # fmt: skip
        peaks = {s["settings"]["max_power"] for _, s, _, _ in runs} - {None}
        for k, peak in enumerate(sorted(peaks)):
            axes[1].axhline(peak, color=BOUND, ls="--", lw=0.9,
                            label="peak power limit" if k == 0 else None)  # fmt: skip
        axes[2].axhline(0.0, color=BOUND, ls=":", lw=0.9, label="N = 0: below, the ground pulls")
        for ax, (_, ylabel) in zip(axes, PANELS, strict=True):
            ax.set_ylabel(ylabel)
        coordinate, track = runs[0][2], runs[0][1]["track"]
        unit = track.get("units", {}).get(coordinate, "-").split(":")[0].strip()
        axes[-1].set_xlabel(f"{coordinate} [{unit}] (the track's coordinate)")
        axes[0].set_title(f"How the pumping differs on {names.pop()}")
        bottom = legend_below(fig, axes, ncols=1)
        frame(fig, bottom=bottom + 0.45)
    return fig


def draw(folders: list[Path], out: Path) -> Path:
    """The comparison figure of these results folders, written to ``out`` (.png or .svg)."""
    fig = figure(folders)
    out.parent.mkdir(parents=True, exist_ok=True)
    with mpl.rc_context(STYLE):
        save(fig, out.parent, out.stem, ("png",) if out.suffix == ".png" else ("png", "svg"))
    return out


def main(argv: list[str] | None = None) -> int:
    """Entry point: 0, or 2 with one line on stderr."""
    p = argparse.ArgumentParser(prog="python -m pumptrack.compare", description=__doc__)
    p.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="results folders")
    p.add_argument("--out", type=Path, required=True, help="the figure, FILE.png or FILE.svg")
    args = p.parse_args(argv)
    if args.out.suffix not in (".png", ".svg"):
        print(f"error: --out must end in .png or .svg, got {args.out}", file=sys.stderr)
        return 2
    try:
        print(f"wrote {draw(args.folders, args.out)}")
    except CompareError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Extract the measured motion-capture series from the paper's LaTeX source into package CSVs.

The paper (Section III-B, "Experimental Results") prints the measured rider-bike distance l(t)
and acceleration a(t) only as pgfplots tables inside two figures. This script finds each figure
by its ``\\label``, parses the tikzpicture preceding the label and writes the first ``\\addplot``
table (the series) together with the two dashed tables (max/min lines) as CSV files under
``pumptrack/data/``. Numbers are copied as text, so the CSVs keep the paper's exact digits.

Usage: ``python -m derive.extract_data [--paper PATH] [--out DIR]``
"""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_PAPER = Path(__file__).resolve().parents[2] / "shared/paper/pump-track-paper.tex"
DEFAULT_OUT = REPO_ROOT / "pumptrack" / "data"

SAMPLING_HZ = 100


@dataclass(frozen=True)
class FigureSpec:
    """Where a measured series lives in the paper and how its CSV is named."""

    label: str  #: LaTeX label of the figure, without the ``fig:`` prefix
    filename: str  #: CSV file written under the output folder
    column: str  #: CSV column name of the value (SI unit in the name)
    unit: str  #: SI unit of the value, for the comment header
    description: str  #: what the series is, for the comment header


FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        label="exp_results_l",
        filename="measured_l.csv",
        column="l_m",
        unit="m",
        description="distance l between rider CoM and bike down tube",
    ),
    FigureSpec(
        label="exp_results_a",
        filename="measured_a.csv",
        column="a_m_per_s2",
        unit="m/s^2",
        description="acceleration a of the rider CoM relative to the bike down tube",
    ),
)


class ExtractionError(ValueError):
    """The paper source does not contain a figure, table or field in the expected form."""


@dataclass(frozen=True)
class Series:
    """One measured series as printed in the paper, every number kept as its source text."""

    label: str  #: figure label, e.g. ``exp_results_l``
    section: str  #: title of the (sub)section that contains the figure
    caption: str  #: figure caption
    t_s: tuple[str, ...]  #: sample times [s]
    values: tuple[str, ...]  #: measured values, same length as ``t_s``
    max_line: str  #: value of the upper dashed line
    min_line: str  #: value of the lower dashed line


_TABLE_RE = re.compile(
    r"\\addplot\s*\[(?P<options>[^\]]*)\]\s*table\s*\[row sep=crcr\]\s*\{%?(?P<body>.*?)\};",
    re.DOTALL,
)
_CAPTION_RE = re.compile(r"\\caption\{([^{}]*)\}")
_TITLE_RE = re.compile(r"\\title\{([^{}]*)\}")
_SECTION_RE = re.compile(r"\\(?:sub)*section\*?\{([^{}]*)\}")


def _parse_rows(body: str, where: str) -> list[tuple[str, str]]:
    """Split a ``row sep=crcr`` table body into (x, y) text pairs, checking both are numbers."""
    rows: list[tuple[str, str]] = []
    for raw in body.split(r"\\"):
        fields = raw.split()
        if not fields:
            continue
        if len(fields) != 2:
            raise ExtractionError(f"{where}: expected 2 columns per row, got {raw.strip()!r}")
        for text in fields:
            try:
                float(text)
            except ValueError:
                raise ExtractionError(f"{where}: {text!r} is not a number") from None
        rows.append((fields[0], fields[1]))
    if not rows:
        raise ExtractionError(f"{where}: empty table")
    return rows


def _constant_line(rows: list[tuple[str, str]], where: str) -> str:
    """Return the y value of a horizontal dashed line, checking that it is constant."""
    values = {y for _, y in rows}
    if len(values) != 1:
        raise ExtractionError(f"{where}: dashed line is not horizontal: {sorted(values)}")
    return rows[0][1]


def _figure_source(tex: str, label: str) -> tuple[str, str, str]:
    """Return (tikzpicture, caption, section title) of the figure with ``\\label{fig:<label>}``."""
    marker = rf"\label{{fig:{label}}}"
    at = tex.find(marker)
    if at < 0:
        raise ExtractionError(f"figure label {marker} not found in the paper source")
    figure_start = tex.rfind(r"\begin{figure}", 0, at)
    begin = tex.rfind(r"\begin{tikzpicture}", 0, at)
    end = tex.find(r"\end{tikzpicture}", begin, at) if begin >= 0 else -1
    if begin < 0 or begin < figure_start or end < 0:
        raise ExtractionError(f"no tikzpicture found in the figure with {marker}")
    caption = _CAPTION_RE.search(tex, end, at)
    if caption is None:
        raise ExtractionError(f"no \\caption found in the figure with {marker}")
    sections = _SECTION_RE.findall(tex, 0, at)
    if not sections:
        raise ExtractionError(f"no \\section before the figure with {marker}")
    return tex[begin:end], " ".join(caption.group(1).split()), " ".join(sections[-1].split())


def extract_series(tex: str, label: str) -> Series:
    """Parse the figure ``fig:<label>``: first table = series, dashed tables = max/min lines."""
    picture, caption, section = _figure_source(tex, label)
    tables = list(_TABLE_RE.finditer(picture))
    if not tables:
        raise ExtractionError(f"figure fig:{label}: no '\\addplot ... table' found")
    rows = _parse_rows(tables[0]["body"], f"fig:{label} series")
    lines = [
        _constant_line(_parse_rows(m["body"], f"fig:{label} dashed line"), f"fig:{label}")
        for m in tables[1:]
        if "dashed" in m["options"]
    ]
    if len(lines) != 2:
        raise ExtractionError(f"figure fig:{label}: expected 2 dashed tables, found {len(lines)}")
    low, high = sorted(lines, key=float)
    return Series(
        label=label,
        section=section,
        caption=caption,
        t_s=tuple(t for t, _ in rows),
        values=tuple(v for _, v in rows),
        max_line=high,
        min_line=low,
    )


def extract(tex: str) -> dict[str, Series]:
    """Extract every series of ``FIGURES`` from the paper source, keyed by figure label."""
    return {spec.label: extract_series(tex, spec.label) for spec in FIGURES}


def paper_title(tex: str) -> str:
    """Return the paper title as plain text (font switches and line breaks removed)."""
    match = _TITLE_RE.search(tex)
    if match is None:
        raise ExtractionError("\\title{...} not found in the paper source")
    title = re.sub(r"\\(LARGE|Large|large|bf)\b", " ", match.group(1)).replace("\\\\", " ")
    return " ".join(title.split())


def render_csv(series: Series, spec: FigureSpec, title: str) -> str:
    """Format one series as CSV text with a '#' provenance header and the paper's digits."""
    header = [
        f"# Measured {spec.description}.",
        f'# Source: "{title}", section "{series.section}",',
        f"#   Figure fig:{spec.label} ({series.caption}).",
        f"# Units: t_s [s], {spec.column} [{spec.unit}]; "
        f"motion capture sampled at {SAMPLING_HZ} Hz.",
        f"# Dashed lines in the figure: max {series.max_line}, min {series.min_line}.",
        "# extracted by derive/extract_data.py; do not edit",
        f"t_s,{spec.column}",
    ]
    rows = [f"{t},{v}" for t, v in zip(series.t_s, series.values, strict=True)]
    return "\n".join(header + rows) + "\n"


def write_csvs(tex: str, out_dir: Path) -> list[Path]:
    """Extract all series from ``tex`` and write their CSVs into ``out_dir``; return the paths."""
    title = paper_title(tex)
    series = extract(tex)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for spec in FIGURES:
        path = out_dir / spec.filename
        path.write_text(render_csv(series[spec.label], spec, title), encoding="utf-8", newline="\n")
        written.append(path)
    return written


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paper", type=Path, default=DEFAULT_PAPER, help="paper LaTeX source")
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder for CSVs")
    args = parser.parse_args(argv)
    for path in write_csvs(args.paper.read_text(encoding="utf-8"), args.out):
        print(f"wrote {path}")


if __name__ == "__main__":
    main()

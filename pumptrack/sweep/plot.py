"""``python -m pumptrack.sweep plot DIR --x SETTING --y QUANTITY [--hue SETTING]``.

A line plot of a quantity (any number column of results.parquet) over a varied setting, one line
per value of ``--hue``; or with ``--kind heatmap`` the quantity in colour over ``--x`` and
``--hue``. Points that failed are left out (the title counts them). Settings varied
besides x and hue must be pinned with ``--where SETTING=VALUE``. Writes PNG and SVG into DIR.

Every axis carries its unit (:mod:`pumptrack.sweep.units`); tick labels are the values
themselves (no offset), and the title gives the quantity's range, its span relative to its
size and the count of points, so a narrow axis (0.06 s out of 2.3 s) cannot read as a large
change.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import re
import sys
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
import pyarrow.parquet as pq
from matplotlib.figure import Figure

from pumptrack.cli_common import add_options
from pumptrack.figure_kit import STYLE
from pumptrack.options import SWEEP_PLOT
from pumptrack.sweep.cli import Parser
from pumptrack.sweep.spec import SweepError
from pumptrack.sweep.store import RESULTS, SWEEP_JSON
from pumptrack.sweep.units import label, quantity_unit, setting_unit

#: most heat-map cells that get their value written in
ANNOTATED_CELLS = 100


def parser() -> argparse.ArgumentParser:
    """The command line of ``plot``."""
    p = Parser(
        prog="python -m pumptrack.sweep plot",
        description="A quantity of a finished sweep over a varied setting: a line per --hue "
        "value, or a heat map over --x and --hue (PNG and SVG into DIR).",
    )
    add_options(p, SWEEP_PLOT)
    return p


def _unknown(kind: str, name: str, choices: list[str]) -> SweepError:
    close = difflib.get_close_matches(name, choices, n=3)
    hint = f"; did you mean {', '.join(close)}?" if close else f" (choices: {', '.join(choices)})"
    return SweepError(f"{kind} '{name}' is not in the results{hint}")


def _matches(value: Any, text: str) -> bool:
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        try:
            return math.isclose(float(value), float(text), rel_tol=1e-9, abs_tol=1e-12)
        except ValueError:
            return False
    return str(value) == text


def load(folder: Path) -> tuple[list[dict[str, Any]], list[str]]:
    """The rows of a sweep's results.parquet and the names of its varied settings."""
    try:
        rows = pq.read_table(folder / RESULTS).to_pylist()
        varied = json.loads((folder / SWEEP_JSON).read_text(encoding="utf-8"))["varied"]
    except (OSError, ValueError, KeyError) as exc:
        raise SweepError(f"{folder} is not a finished sweep's folder: {exc}") from exc
    return rows, varied


def select(rows: list[dict], varied: list[str], args: argparse.Namespace) -> list[dict]:
    """The solved rows to plot, checked: x and hue varied, y a number, the rest pinned."""
    if args.kind == "heatmap" and args.hue is None:
        raise SweepError("--kind heatmap needs --hue (the heat map's second axis)")
    columns = list(rows[0]) if rows else []
    for name in (args.x, args.hue):
        if name is not None and name not in varied:
            raise _unknown("setting", name, varied)
    if args.y not in columns:
        raise _unknown("quantity", args.y, columns)
    pinned = []
    for item in args.where:
        name, sep, text = item.partition("=")
        if not sep or name not in varied:
            raise SweepError(f"--where {item!r}: expected SETTING=VALUE with a varied setting")
        rows = [r for r in rows if _matches(r.get(name), text)]
        pinned.append(name)
    solved = [r for r in rows if r.get("success")]
    for name in varied:
        if name in (args.x, args.hue) or name in pinned:
            continue
        values = {json.dumps(r.get(name)) for r in solved}
        if len(values) > 1:
            raise SweepError(
                f"'{name}' varies too ({len(values)} values): pin it with --where {name}=VALUE"
            )
    for r in solved:
        for name in (args.x, args.y):
            v = r.get(name)
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise SweepError(f"'{name}' is not a number column (found {v!r})")
    return solved


def _line(fig: Figure, rows: list[dict], args: argparse.Namespace) -> None:
    ax = fig.add_subplot()
    ax.ticklabel_format(useOffset=False)
    groups: dict[Any, list[dict]] = {}
    for r in rows:
        groups.setdefault(r.get(args.hue) if args.hue else None, []).append(r)
    for key in sorted(groups, key=lambda k: (k is None, k)):
        group = sorted(groups[key], key=lambda r: r[args.x])
        name = None if args.hue is None else f"{key:g}" if isinstance(key, float) else str(key)
        ax.plot([r[args.x] for r in group], [r[args.y] for r in group], "o-", ms=3, label=name)
    ax.set_xlabel(label(args.x, setting_unit(args.x, rows[0])))
    ax.set_ylabel(label(args.y, quantity_unit(args.y, rows[0])))
    ax.grid(alpha=0.3)
    if args.hue is not None:
        ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5),
                  title=label(args.hue, setting_unit(args.hue, rows[0])))  # fmt: skip


def _heatmap(fig: Figure, rows: list[dict], args: argparse.Namespace) -> None:
    ax = fig.add_subplot()
    xs = sorted({r[args.x] for r in rows})
    hs = sorted({r[args.hue] for r in rows})
    z = np.full((len(hs), len(xs)), np.nan)
    for r in rows:
        z[hs.index(r[args.hue]), xs.index(r[args.x])] = r[args.y]
    mesh = ax.pcolormesh(xs, hs, z, shading="nearest", cmap="viridis")
    ax.grid(False)
    fig.colorbar(mesh, ax=ax, label=label(args.y, quantity_unit(args.y, rows[0])))
    if z.size <= ANNOTATED_CELLS:
        middle, digits = np.nanmean(z), decimals([r[args.y] for r in rows])
        for i, h in enumerate(hs):
            for j, x in enumerate(xs):
                if np.isfinite(z[i, j]):
                    colour = "black" if z[i, j] > middle else "white"
                    ax.text(x, h, f"{z[i, j]:.{digits}f}", ha="center", va="center", fontsize=6.5,
                            color=colour)  # fmt: skip
    ax.set_xlabel(label(args.x, setting_unit(args.x, rows[0])))
    ax.set_ylabel(label(args.hue, setting_unit(args.hue, rows[0])))


def decimals(values: list[float]) -> int:
    """Decimals that resolve the values' span to a tenth of it (2.29 to 2.36 s: 3)."""
    span = max(values) - min(values)
    return max(0, 1 - math.floor(math.log10(span))) if span > 0 else 4


def title(rows: list[dict], y: str, failed: int) -> str:
    """The quantity, its range and span relative to its size, the points and those failed."""
    values = np.array([r[y] for r in rows], dtype=float)
    unit = quantity_unit(y, rows[0])
    shown = "" if unit in (None, "-", "mixed units") else f" {unit}"
    lo, hi = float(values.min()), float(values.max())
    size = max(abs(lo), abs(hi))
    span = f" ({(hi - lo) / size:.1%} of its size)" if size > 0 else ""
    note = f", {failed} failed left out" if failed else ""
    d = decimals(list(values))
    return f"{y}: {lo:.{d}f} to {hi:.{d}f}{shown}{span}\n{len(rows)} points{note}"


def _stem(args: argparse.Namespace) -> Path:
    if args.out:
        return Path(args.out)
    parts = [args.y, "by", args.x] + ([args.hue] if args.hue else [])
    name = "_".join(re.sub(r"[^A-Za-z0-9]+", "-", p).strip("-") for p in parts)
    return args.dir / f"plot_{name}"


def draw(rows: list[dict], args: argparse.Namespace, failed: int) -> Figure:
    """The figure of the solved rows (a line plot or a heat map), ``failed`` points counted."""
    fig = Figure(figsize=(5.2, 3.6))
    (_heatmap if args.kind == "heatmap" else _line)(fig, rows, args)
    fig.suptitle(title(rows, args.y, failed), fontsize=9)
    fig.subplots_adjust(top=0.82, bottom=0.15, left=0.15, right=0.72 if args.hue and
                        args.kind != "heatmap" else 0.95)  # fmt: skip
    return fig


def main(argv: list[str] | None = None) -> int:
    """Draw the figure; exit status 0, or 2 with one line on bad input."""
    try:
        args = parser().parse_args(argv)
        rows, varied = load(args.dir)
        failed = sum(1 for r in rows if not r.get("success"))
        solved = select(rows, varied, args)
        if not solved:
            raise SweepError(f"{args.dir}: no solved point to plot")
        with mpl.rc_context(STYLE):
            fig = draw(solved, args, failed)
            stem = _stem(args)
            fig.savefig(f"{stem}.png")
            fig.savefig(f"{stem}.svg", metadata={"Date": None})
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"wrote {stem}.png and {stem}.svg")
    return 0

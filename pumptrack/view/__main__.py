"""``python -m pumptrack.view DIR [--mp4] [--gif]`` (also ``pumptrack view``): see a solved run.

Writes DIR/ride.html (the interactive 3-D viewer) from DIR/trajectory.csv and summary.json,
and with --mp4 / --gif the run in real time as ride.mp4 / ride.gif. Exit status 0, or 2 when
the folder holds no usable result.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pumptrack import derived, results, rideable, view
from pumptrack.options import VIEW, add_options
from pumptrack.view.animation import FORMATS


def parser() -> argparse.ArgumentParser:
    """The command line: the folder and --quiet from :mod:`pumptrack.options`, a flag per
    animation format (:data:`pumptrack.view.animation.FORMATS`)."""
    p = argparse.ArgumentParser(prog="python -m pumptrack.view", description=__doc__.split("\n")[0])
    add_options(p, VIEW)
    for fmt in FORMATS:
        p.add_argument(f"--{fmt}", action="store_true", help=f"also write ride.{fmt} (real time)")
    return p


def main(argv: list[str] | None = None) -> int:
    """Write the viewer (and the animations asked for) of a results folder."""
    args = parser().parse_args(argv)
    say = None if args.quiet else (lambda line: print(line, flush=True))
    folder: Path = args.results
    try:
        result = results.load_result(folder)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    s = result.settings
    optimum = derived.evaluate(
        result.t, result.x, result.u, result.h, s.params, s.track, result.backend
    )
    if say is not None:
        say(f"pumptrack: writing ride.html to {folder}/ ...")
    asked = [f for f in FORMATS if getattr(args, f)]
    limits = rideable.marks(optimum, s)
    names = view.write(folder, result.trajectory(), s.track, optimum, result.backend, asked, say,
                       limits)  # fmt: skip
    print(f"wrote {', '.join(names)} to {folder}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())

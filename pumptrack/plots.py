"""Redraw the figures of a results folder from its trajectory.csv and summary.json.

``python -m pumptrack.plots RESULTS_DIR [--svg]`` does it without solving again (the passive
runs are re-simulated from the recorded settings); the figures are :mod:`pumptrack.figures`'.
"""

from __future__ import annotations

import argparse
import sys

from pumptrack import parallel, passive, results
from pumptrack.cli_common import add_options
from pumptrack.evaluation import evaluate_solution
from pumptrack.figures import announcement, figures_for, write_all
from pumptrack.options import PLOTS
from pumptrack.scenarios.registry import for_track


def parser() -> argparse.ArgumentParser:
    """The command line (its options from :mod:`pumptrack.options`)."""
    p = argparse.ArgumentParser(
        prog="python -m pumptrack.plots", description=__doc__.split("\n")[0]
    )
    add_options(p, PLOTS)
    return p


def main(argv: list[str] | None = None) -> int:
    """Redraw the figures of a results folder; 0 on success, 2 if the folder is unusable."""
    args = parser().parse_args(argv)
    folder = args.results
    try:
        result = results.load_result(folder)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    runs = passive.runs_for(result)
    formats = ("png", "svg") if args.svg else ("png",)
    processes = parallel.workers()
    scenarios = for_track(result.settings.track)
    print(announcement(len(figures_for(scenarios)), formats, processes), flush=True)
    evaluation = evaluate_solution(result, runs)
    names = write_all(folder, result, runs, evaluation, formats, processes, scenarios)
    print(f"wrote {', '.join(names)} to {folder}/")
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""Rewrite a results folder's report.md from its summary.json.

``python -m pumptrack.report RESULTS_DIR`` links the figures present in the folder; the text is
:mod:`pumptrack.report_text`'s, with the sections of the scenarios of the run's track.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pumptrack import results
from pumptrack.cli_common import add_options
from pumptrack.figures import figures_for, file_names
from pumptrack.options import REPORT
from pumptrack.report_text import write
from pumptrack.scenarios.registry import for_track


def parser() -> argparse.ArgumentParser:
    """The command line (its options from :mod:`pumptrack.options`)."""
    p = argparse.ArgumentParser(
        prog="python -m pumptrack.report", description=__doc__.split("\n")[0]
    )
    add_options(p, REPORT)
    return p


def main(argv: list[str] | None = None) -> int:
    """Rewrite RESULTS_DIR/report.md; 0 on success, 2 if summary.json is unusable."""
    folder: Path = parser().parse_args(argv).results
    try:
        summary = results.read_summary(folder / "summary.json")
        scenarios = for_track(results.track_from_dict(summary["track"]))
        names = [n for n in file_names(figures_for(scenarios)) if (folder / n).is_file()]
        path = write(folder, summary, names, scenarios)
    except ValueError as exc:  # a TrackError too
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyError as exc:
        print(f"error: {folder / 'summary.json'} has no entry {exc}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

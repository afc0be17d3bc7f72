"""``python -m pumptrack.sweep``: run a parameter study, or plot one.

    python -m pumptrack.sweep SWEEP.toml --out DIR [--scheduler ADDRESS] [--workers N]
        [--keep-trajectories] [--warm-start AXIS] [--retry-failed] [--quiet]
    python -m pumptrack.sweep plot DIR --x SETTING --y QUANTITY [--hue SETTING]
        [--kind line|heatmap] [--where SETTING=VALUE ...]

Exit status: 0 every point stored and solved, 1 some point failed (recorded) or was not run,
2 bad input (nothing run), 130 interrupted by Ctrl-C or SIGTERM (what finished is stored, the
points running are recorded in sweep.json as interrupted; run again to finish). A failed
point's row says why (``reason``); ``--retry-failed`` runs the stored failed points again.
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import TYPE_CHECKING

from pumptrack import __version__
from pumptrack.cli_common import add_options
from pumptrack.options import SWEEP_RUN
from pumptrack.sweep.cli import Parser
from pumptrack.sweep.spec import SweepError

if TYPE_CHECKING:  # lazy: a type only here, the store's modules are imported in main()
    from pumptrack.sweep.store import Store

# The rest is imported in main(): the local cluster's worker processes import this module again
# (as the parent's __main__), and need none of the plotting and storing.


def parser() -> argparse.ArgumentParser:
    """The command line of a sweep run."""
    p = Parser(
        prog="python -m pumptrack.sweep",
        description="Solve the OCP for every point of a sweep file on a Dask cluster "
        "('plot DIR ...' draws a finished sweep; 'plot --help').",
    )
    add_options(p, SWEEP_RUN)
    p.add_argument("--version", action="version", version=f"pumptrack {__version__}")
    return p


def _say(line: str) -> None:
    print(line, file=sys.stderr)


def _terminate(signum: int, frame: object) -> None:
    """SIGTERM ends a sweep as Ctrl-C does: what finished stored, the running points
    recorded as interrupted."""
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    """Entry point; see the module docstring for the exit status."""
    # lazy: the OCP, Dask and matplotlib behind these are not needed for --help or a bad spec
    from pumptrack.sweep import plot, warm
    from pumptrack.sweep.points import resolve
    from pumptrack.sweep.spec import read
    from pumptrack.sweep.store import Store

    args = sys.argv[1:] if argv is None else list(argv)
    if args[:1] == ["plot"]:
        return plot.main(args[1:])
    store: Store | None = None
    previous = signal.signal(signal.SIGTERM, _terminate)
    try:
        opts = parser().parse_args(args)
        if opts.workers is not None and opts.workers < 1:
            raise SweepError(f"--workers must be at least 1, got {opts.workers}")
        sweep = read(opts.sweep)
        if opts.warm_start:
            warm.check_axis(sweep, opts.warm_start)
        points = resolve(sweep, _say)
        store = Store(opts.out, sweep, points)
        store.open()
        _say(f"pumptrack: sweep of {len(points)} points over {', '.join(sweep.varied)}")
        return _run(store, opts)
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        where = ""
        if store is not None and store.record:
            where = (f": {len(store.stored())} of {len(store.points)} points are stored in "
                     f"{store.out}; run the same command again to run the others")  # fmt: skip
        print(f"\ninterrupted{where}", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
        if store is not None:
            store.close()


def _run(store: Store, opts: argparse.Namespace) -> int:
    """Connect, run, print the summary; the exit status."""
    # lazy: as in main (Dask)
    from pumptrack.sweep.run import connect, run

    stored = store.stored()
    failed = sum(not row["success"] for row in stored.values())
    if opts.retry_failed and failed:
        _say(f"pumptrack: running the {failed} stored points that failed again (--retry-failed)")
    elif failed:
        _say(f"pumptrack: {failed} stored points failed; --retry-failed runs them again")
    if len(stored) - (failed if opts.retry_failed else 0) == len(store.points):  # no cluster
        outcome = run(store, None, opts.keep_trajectories, opts.warm_start, quiet=opts.quiet)
    else:
        client, cluster = connect(opts.scheduler, opts.workers)
        try:
            outcome = run(store, client, opts.keep_trajectories, opts.warm_start,
                          quiet=opts.quiet, retry_failed=opts.retry_failed)  # fmt: skip
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    print(outcome.summary(opts.out))
    rows = store.stored()
    solved = len(rows) == len(store.points) and all(r["success"] for r in rows.values())
    return 0 if solved else 1


if __name__ == "__main__":
    sys.exit(main())

"""``python -m pumptrack COMMAND ...`` (also the ``pumptrack`` console command).

Commands: ``solve`` (python -m pumptrack.solve), ``simulate`` (python -m pumptrack.simulate),
``tracks`` (python -m pumptrack.tracks), ``sweep`` (python -m pumptrack.sweep), ``view``
(python -m pumptrack.view: ride.html and the animation of a results folder), ``compare``
(python -m pumptrack.compare: how the pumping of solved runs differs);
``--version`` prints the version. Unknown commands exit 2 with one line.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

from pumptrack import __version__


def _commands() -> dict[str, Callable[[list[str] | None], int]]:
    # lazy: each command imports its own modules; `pumptrack --version` needs none of them
    from pumptrack import compare, simulate, solve
    from pumptrack.sweep import __main__ as sweep_main
    from pumptrack.tracks import __main__ as tracks_main
    from pumptrack.view import __main__ as view_main

    return {
        "solve": solve.main,
        "simulate": simulate.main,
        "tracks": tracks_main.main,
        "view": view_main.main,
        "sweep": sweep_main.main,
        "compare": compare.main,
    }


def main(argv: list[str] | None = None) -> int:
    """Dispatch to a command; its exit status."""
    args = sys.argv[1:] if argv is None else argv
    if args[:1] in (["--version"], ["-V"]):
        print(f"pumptrack {__version__}")
        return 0
    names = "solve, simulate, tracks, sweep, view, compare"
    if not args or args[0] in ("-h", "--help"):
        print(f"usage: pumptrack {{{names.replace(', ', ',')}}} ... | --version\n{__doc__}")
        return 0 if args else 2
    commands = _commands()
    if args[0] not in commands:
        print(f"error: unknown command {args[0]!r} (commands: {names})", file=sys.stderr)
        return 2
    return commands[args[0]](args[1:])


if __name__ == "__main__":
    sys.exit(main())

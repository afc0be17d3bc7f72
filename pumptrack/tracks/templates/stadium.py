"""``tracks new stadium``: two banked 180-degree berms joined by straights with rollers, the
loop of :mod:`.loop` with N = 2 berms (its module docstring tells how the line is built)."""

from __future__ import annotations

import argparse

from pumptrack.tracks.templates import loop

NAME = "stadium"
HELP = "two banked 180-degree berms joined by straights with rollers (a sampled loop)"
#: A stadium's berms.
BERMS = 2
write = loop.write


def arguments(p: argparse.ArgumentParser) -> None:
    """The loop's numbers without ``--berms``: a stadium has two."""
    loop.arguments(p, berms=None)
    p.set_defaults(berms=BERMS)

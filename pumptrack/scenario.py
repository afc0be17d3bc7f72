"""What a scenario poses and what it adds to a run's outputs, as a protocol the core calls without
naming any scenario: the options it sets (a published problem's settings, ``--scenario NAME``),
an entry in summary.json, the terminal table's rows, figures and report sections.

A scenario (the paper's, :mod:`pumptrack.scenarios`) subclasses :class:`Scenario` and
overrides what it adds; every default adds nothing. The command line finds the scenarios that
apply to a track (:func:`pumptrack.scenarios.registry.for_track`) and hands them down.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from pumptrack.arrays import FloatArray
from pumptrack.tracks import Track

#: The report's figure embed: ``figure(stem, names)`` -> Markdown.
FigureEmbed = Callable[[str, list[str]], str]


class Scenario:
    """A scenario's hooks; the defaults add nothing."""

    #: summary.json's key for the scenario's entry
    name: str = ""
    #: when the states figure measures the speed gain (None: at the end of the run) [s]
    compare_time: float | None = None
    def options(self, command: str) -> dict[str, Any]:
        """The option values (keys of :data:`pumptrack.options.ALL`) the scenario sets for a
        command (``pumptrack.options.SOLVE``, ``SIMULATE``) run as ``--scenario NAME``; the
        command line wins over them."""
        return {}

    def record(self) -> dict | None:
        """What the scenario sets, as summary.json records it; None: nothing."""
        return None

    def applies(self, track: Track) -> bool:
        """Whether the scenario's outputs join a run on this track."""
        return False

    def figures(self) -> tuple[Any, ...]:
        """The scenario's own figures (pumptrack.figure_kit.FigureSpec), drawn after the
        generic ones."""
        return ()

    def summary(self, t: FloatArray, speed: FloatArray, summary: dict) -> dict | None:
        """The scenario's entry of summary.json from the optimum's t and bike speed and the
        generic summary; None: none."""
        return None

    def table_rows(self, summary: dict) -> list[tuple[str, str, str]] | None:
        """The terminal table's rows (quantity, the scenario's value, ours); None: the generic
        table."""
        return None

    def report_sections(
        self, summary: dict, names: list[str], figure: FigureEmbed, head: list[str]
    ) -> tuple[list[str], list[str]]:
        """The report's opening sections (given the generic ``head``) and closing ones."""
        return head, []

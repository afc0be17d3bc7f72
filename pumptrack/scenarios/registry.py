"""The scenarios the command line knows: those a run can name with ``--scenario`` (a published
problem's settings; solve and simulate read this), and those whose outputs join any run on
their track (:func:`for_track`)."""

from __future__ import annotations

from pumptrack.scenario import Scenario
from pumptrack.scenarios.paper_scenario import PaperScenario
from pumptrack.scenarios.roller_benchmark import RollerBenchmark
from pumptrack.tracks import Track

#: The scenarios a run can name (``--scenario NAME``): the options they set.
SCENARIOS: dict[str, Scenario] = {sc.name: sc for sc in (RollerBenchmark(),)}
#: The scenarios with outputs of their own (summary entry, table, figures, report sections).
OUTPUT_SCENARIOS: tuple[Scenario, ...] = (PaperScenario(),)


def for_track(track: Track) -> tuple[Scenario, ...]:
    """The output scenarios that apply to a run on this track."""
    return tuple(sc for sc in OUTPUT_SCENARIOS if sc.applies(track))


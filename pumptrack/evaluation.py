"""A solved run evaluated once for every output: the optimum's derived quantities and its
passive runs'."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from pumptrack.arrays import FloatArray
from pumptrack.derived import Derived, evaluate
from pumptrack.nlp import OcpResult, line_of
from pumptrack.passive import PassiveRun


@dataclass(frozen=True)
class Evaluation:
    """The derived quantities of an optimum and of its passive runs, by label."""

    optimum: Derived
    passive: dict[str, Derived]

    def drift(self, label: str) -> FloatArray:
        """The energy balance's residual along a passive run relative to ``|E(0)|``, E = K + U:
        without losses (u = 0, l' = 0) the drift of E; the integrator's error either way."""
        run = self.passive[label]
        return run.energy_residual / abs(run.energy[0])


def evaluate_solution(result: OcpResult, runs: Sequence[PassiveRun]) -> Evaluation:
    """Evaluate an OcpResult and its PassiveRuns once, for every output to read."""
    s = result.settings
    passive = {
        run.label: evaluate(
            run.trajectory.t, run.trajectory.x, run.trajectory.u, result.h, s.params, s.track,
            result.backend,
        )
        for run in runs
    }  # fmt: skip
    ground = line_of(s) or s.track  # the optimum's line: the file's path or a free line
    optimum = evaluate(
        result.t, result.x, result.inputs, result.h, s.params, ground, result.backend
    )
    return Evaluation(optimum=optimum, passive=passive)

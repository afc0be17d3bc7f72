"""One solve from settings to its summary, the same for ``pumptrack.solve`` and for every point
of a sweep: the solve (periodic: the loss-scale continuation unless warm-started; the others
from their guess on one NLP), the passive comparison, the derived quantities and summary.json's
content. The commands add their files and terminal lines around it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from pumptrack import guide, passive, results, steady, steady_summary
from pumptrack.evaluation import Evaluation, evaluate_solution
from pumptrack.guess import Guess
from pumptrack.guide import Guide
from pumptrack.nlp import OcpResult, build_nlp
from pumptrack.ocp import solve
from pumptrack.passive import PassiveRun
from pumptrack.problem import OcpSettings
from pumptrack.scenario import Scenario

Say = Callable[[str], None]
#: How the solvers are named in messages.
SOLVER_NAMES = {"ipopt": "IPOPT", "fatrop": "fatrop"}


@dataclass(frozen=True)
class Solved:
    """A solve and everything its outputs read."""

    result: OcpResult
    outcome: steady.Outcome | None  #: the periodic continuation's (None: one NLP solved)
    runs: list[PassiveRun]
    evaluation: Evaluation
    summary: dict
    guide: Guide  #: the pumping guide of the optimum (summary["guide"])


def _quiet(_: str) -> None:
    """Say nothing."""


def solve_problem(
    settings: OcpSettings,
    backend: str = "native",
    guess: Guess | None = None,
    say: Say = _quiet,
    progress: Say | None = None,
    solver_options: dict | None = None,
    scenarios: tuple[Scenario, ...] = (),
) -> Solved:
    """Solve, compare with the passive runs, evaluate and summarise. ``guess``: a warm start
    (its multipliers make the NLP a warm-started one); ``solver_options`` go to nlpsol."""
    result, outcome = _solve(settings, backend, guess, say, progress, solver_options)
    runs = passive.runs_for(result)
    evaluation = evaluate_solution(result, runs)
    coasts = passive.flying_coasts(result, runs)
    summary = results.summarize(result, runs, evaluation, scenarios, coasts)
    if settings.objective == "periodic":
        summary["periodic"] = steady_summary.summary(settings, result, outcome, runs)
    pumping = guide.of_run(result, evaluation.optimum)
    summary["guide"] = pumping.as_dict()
    return Solved(result, outcome, runs, evaluation, summary, pumping)


def _solve(
    settings: OcpSettings,
    backend: str,
    guess: Guess | None,
    say: Say,
    progress: Say | None,
    solver_options: dict | None,
) -> tuple[OcpResult, steady.Outcome | None]:
    """The solve: periodic by continuation in the loss scale (unless warm-started), the others
    from their guess on one NLP."""
    if settings.objective == "periodic" and guess is None:
        say("pumptrack: solving the periodic problem by continuation in the loss scale "
            f"(N = {settings.N}, {SOLVER_NAMES[settings.solver]}) ...")  # fmt: skip
        outcome = steady.solve(settings, backend, say)
        return outcome.result, outcome
    say(f"pumptrack: building the NLP (N = {settings.N}, backend {backend}) ...")
    nlp = build_nlp(
        settings,
        backend,
        progress=progress,
        warm_start=guess is not None and guess.lam_x is not None,
        solver_options=solver_options,
    )
    solver = SOLVER_NAMES[settings.solver]
    if settings.solver == "fatrop":
        solver += " (no per-iteration progress)"
    say(
        f"pumptrack: NLP built in {nlp.build_seconds:.2f} s on the {nlp.backend} backend; "
        f"solving the {settings.objective} problem with {solver}"
    )
    result = solve(settings, backend, guess, progress, nlp)  # no guess: the objective's own
    return result, None

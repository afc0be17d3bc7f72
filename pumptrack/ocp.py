"""Solve the optimal control problem of some settings: from the objective's initial guess
unless one is given, and where fatrop is only the default and stops, again with IPOPT.

::

    distance (the paper's):  min  int_0^T q^T x + u^2 dt
    min-time, laps:          min  T + w_u int_0^T u^2 dt   s.t.  s(T) = s_target, T free
    periodic:                a steady lap (pumptrack.periodic)
    all s.t.  x' = f(x, u),  x(0) = x0,  l_min <= l <= l_max,  u_min <= u <= u_max
               [contact and power limits, pumptrack.path_constraints]

The settings are :class:`pumptrack.problem.OcpSettings`, the NLP :mod:`pumptrack.nlp`, the
guesses :mod:`pumptrack.initial_guesses`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace
from typing import Any

from pumptrack import nlp as transcription
from pumptrack.arrays import FloatArray
from pumptrack.guess import Guess
from pumptrack.initial_guesses import initial_guess
from pumptrack.nlp import Nlp, OcpResult, build_nlp
from pumptrack.problem import OcpSettings


def fixed_line_start(
    settings: OcpSettings, backend: str, progress: Callable[[str], None] | None
) -> Guess:
    """A free line's start: the optimum on the file's path, which the free line holds as one of
    its candidates (from the objective's own guess the oval's realistic distance stopped at a
    worse local optimum than the fixed line's, J -1445 after 77 iterations against -1484.29);
    the objective's guess if that solve fails."""
    if progress:
        progress("pumptrack: the free line starts from the optimum on the track file's path ...")
    fixed = solve(settings.with_(line="fixed"), backend, None, progress)
    if not fixed.success:
        return initial_guess(settings, backend)
    return Guess(fixed.x, fixed.u, T=fixed.T if settings.free_time else None)


def solve(
    settings: OcpSettings | None = None,
    backend: str = "native",
    guess: Guess | tuple[FloatArray, FloatArray] | None = None,
    progress: Callable[[str], None] | None = None,
    nlp: Nlp | None = None,
    **overrides: Any,
) -> OcpResult:
    """Solve the OCP from ``guess`` (default: the objective's, :func:`initial_guess`).

    A :class:`Guess` with multipliers warm-starts IPOPT's duals too (build the NLP with
    ``warm_start=True`` for that to pay).

    Any OcpSettings field can be given as a keyword, as for :func:`build_nlp`
    (``solve(T=3.0, track=tracks.load("oval"))``). With a prebuilt ``nlp``, its settings are
    the ones solved (``settings`` must then be None or the same, and no keywords given).
    """
    if nlp is not None and (overrides or (settings is not None and settings != nlp.settings)):
        raise ValueError("solve: settings differ from the prebuilt nlp's settings")
    nlp = nlp or build_nlp(settings, backend, progress, **overrides)
    settings = nlp.settings
    if guess is None and settings.line == "free":
        guess = fixed_line_start(settings, backend, progress)
    elif guess is None:
        guess = initial_guess(settings, nlp.backend)
    elif not isinstance(guess, Guess):
        guess = Guess(*guess)
    result = transcription.solve_from(nlp, guess)
    if result.success or settings.solver != "fatrop" or settings.given("solver"):
        return result
    # fatrop is the default where it is faster, but it stops on some problems IPOPT solves
    # (e.g. two laps of the oval: return flag 4 after 46 iterations; IPOPT: 754 iterations)
    if progress:
        progress(f"pumptrack: fatrop stopped ({result.status}); IPOPT from the same guess ...")
    again = solve(settings.with_(solver="ipopt"), nlp.backend, guess, progress)
    return replace(again, fallback_from=f"fatrop: {result.status}, {result.iterations} iterations")

"""What the command lines of ``solve`` and ``simulate`` share: their options, built from the
one table of them (:mod:`pumptrack.options`), one-line input errors, track parameter overrides,
and the model's parameters with the losses preset."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from typing import Any, NoReturn

from pumptrack import loss_presets, options
from pumptrack.params import PARAM_NAMES, Params
from pumptrack.problem import HESSIAN_MODES, LINES, OBJECTIVES, SOLVERS
from pumptrack.scenarios.registry import SCENARIOS
from pumptrack.view.animation import FORMATS as ANIMATION_FORMATS

#: The table of options with the choices defined above the facts layer bound: where each
#: option's choices live (the problem's objectives, solvers and Hessian modes, the viewer's
#: formats, the scenarios a run can name).
OPTIONS: tuple[options.Option, ...] = options.bind(
    scenario=tuple(sorted(SCENARIOS)),
    objective=OBJECTIVES,
    solver=SOLVERS,
    line=LINES,
    hessian=HESSIAN_MODES,
    animate=ANIMATION_FORMATS,
)


class InputError(ValueError):
    """Bad input: reported in one line, exit status 2."""


class OneLineParser(argparse.ArgumentParser):
    """An argument parser that raises InputError instead of printing usage and exiting."""

    def error(self, message: str) -> NoReturn:
        raise InputError(message)


def param_overrides(values: list[str] | dict | None) -> dict[str, float]:
    """--param NAME=VALUE items (or a config's param table) as a dict; InputError if malformed."""
    if values is None:
        return {}
    if isinstance(values, dict):
        items = list(values.items())
    else:
        items = []
        for item in values:
            name, sep, text = item.partition("=")
            if not sep or not name.strip():
                raise InputError(f"--param {item!r}: expected NAME=VALUE, e.g. R=4")
            try:
                items.append((name.strip(), float(text)))
            except ValueError as exc:
                raise InputError(f"--param {item!r}: {text!r} is not a number") from exc
    return dict(items)


def add_options(
    parser: argparse.ArgumentParser,
    command: str,
    facts: Mapping[str, Any] | None = None,
    defaults: bool = True,
) -> None:
    """:func:`pumptrack.options.add_options` with the choices bound (:data:`OPTIONS`)."""
    options.add_options(parser, command, facts, defaults, OPTIONS)


def model_params(opts: Mapping[str, Any], base: Params | None = None) -> Params:
    """Params from ``base`` (default: Table I, no losses), then the ``losses`` preset, then the
    values given by name (None: not given). ValueError names a bad value."""
    values = (base or Params()).as_dict()
    if opts.get("losses"):
        values |= loss_presets.preset(opts["losses"])
    values |= {k: opts[k] for k in PARAM_NAMES if opts.get(k) is not None}
    return Params(**values)

"""What the command lines of ``solve`` and ``simulate`` share: their options, built from the
one table of them (:mod:`pumptrack.options`), one-line input errors, track parameter overrides,
and the model's parameters with the losses preset."""

from __future__ import annotations

import argparse
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NoReturn

from pumptrack import loss_presets, options
from pumptrack.params import PARAM_NAMES, Params
from pumptrack.problem import HESSIAN_MODES, OBJECTIVES, SOLVERS
from pumptrack.scenarios.registry import SCENARIOS
from pumptrack.view.animation import FORMATS as ANIMATION_FORMATS

#: The table of options with the choices defined above the facts layer bound: where each
#: option's choices live (the problem's objectives, solvers and Hessian modes, the viewer's
#: formats, the scenarios a run can name).
OPTIONS: tuple[options.Option, ...] = options.bind(
    scenario=tuple(sorted(SCENARIOS)),
    objective=OBJECTIVES,
    solver=SOLVERS,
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
    """Every option of the table (:data:`OPTIONS`) that ``command`` takes, on ``parser``, in the
    table's order and in the command's groups (:data:`pumptrack.options.GROUPS`). ``facts``
    fill the ``{name}`` fields of the help texts; ``defaults``: the table's defaults as the
    parser's (False: every default None, for a command that merges a config file after)."""
    holders: dict[str, Any] = {}
    for key, group in options.GROUPS.get(command, {}).items():
        holder: Any = parser.add_argument_group(group.title) if group.title else parser
        holders[key] = holder.add_mutually_exclusive_group() if group.exclusive else holder
    for option in OPTIONS:
        if command in option.commands:
            opt = option.of(command)
            holder = holders.get(opt.group or "", parser)
            holder.add_argument(f"--{opt.name}", **_argument(opt, facts or {}, defaults))


def _argument(opt: options.Option, facts: Mapping[str, Any], defaults: bool) -> dict[str, Any]:
    """argparse's keywords for one option."""
    kw: dict[str, Any] = {"dest": opt.key, "help": opt.help.format_map(facts)}
    if opt.kind == options.FLAG:
        kw["action"] = "store_false" if opt.default else "store_true"
    elif opt.kind == options.TABLE:
        kw["action"] = "append"
    else:
        kw["type"] = {options.NUMBER: float, options.NUMBERS: float, options.WHOLE: int,
                      options.PATH: Path}.get(opt.kind)  # fmt: skip
    if opt.kind == options.NUMBERS:
        kw["nargs"] = opt.count or "+"
    if opt.kind == options.CHOICE:
        kw["choices"] = opt.choices
    if opt.bare is not None:
        kw |= {"nargs": "?", "const": opt.bare}
    if opt.metavar is not None:
        kw["metavar"] = opt.metavar
    if opt.required:
        kw["required"] = True
    else:
        kw["default"] = opt.default if defaults else None
    return {k: v for k, v in kw.items() if v is not None or k == "default"}


def model_params(opts: Mapping[str, Any], base: Params | None = None) -> Params:
    """Params from ``base`` (default: Table I, no losses), then the ``losses`` preset, then the
    values given by name (None: not given). ValueError names a bad value."""
    values = (base or Params()).as_dict()
    if opts.get("losses"):
        values |= loss_presets.preset(opts["losses"])
    values |= {k: opts[k] for k in PARAM_NAMES if opts.get(k) is not None}
    return Params(**values)

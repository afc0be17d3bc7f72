"""The options have one home, :mod:`pumptrack.options`: solve's and simulate's parsers, the
``--config`` schema, the plausibility warnings and the OcpSettings fields are built from it, and
the guide's list of solve's options names every one of them."""

from __future__ import annotations

import argparse
import ast
import dataclasses
import re
from pathlib import Path

import pytest

from pumptrack import config, options, plots, report, solve
from pumptrack import simulate as simulate_cli
from pumptrack.cli_common import OPTIONS
from pumptrack.problem import HESSIAN_MODES, OBJECTIVES, SOLVERS, OcpSettings
from pumptrack.sources import REPO
from pumptrack.sweep import __main__ as sweep_main
from pumptrack.sweep import plot as sweep_plot
from pumptrack.view import __main__ as view_main
from pumptrack.view.animation import FORMATS

PARSERS = {
    options.SOLVE: solve.parser,
    options.SIMULATE: simulate_cli.parser,
    options.SWEEP_RUN: sweep_main.parser,
    options.SWEEP_PLOT: sweep_plot.parser,
    options.VIEW: view_main.parser,
    options.PLOTS: plots.parser,
    options.REPORT: report.parser,
}
#: Options a parser has beside the table's: the viewer's flag per animation format, whose one
#: home is pumptrack.view.animation.FORMATS.
OWN = {options.VIEW: [f"--{fmt}" for fmt in FORMATS]}


def _taken(command: str) -> list[options.Option]:
    return [o.of(command) for o in OPTIONS if command in o.commands]


def _actions(p: argparse.ArgumentParser) -> list[argparse.Action]:
    """The parser's options but argparse's own (--help, --version)."""
    own = (argparse._HelpAction, argparse._VersionAction)
    return [a for a in p._actions if not isinstance(a, own)]


@pytest.mark.parametrize("command", list(PARSERS))
def test_a_parser_takes_exactly_the_tables_options(command: str) -> None:
    """Every option of the parser is the table's, and every option of the table for the command
    is the parser's, with its key, help, choices and arity from the table."""
    own = OWN.get(command, [])
    actions = [a for a in _actions(PARSERS[command]()) if not set(a.option_strings) & set(own)]
    table = _taken(command)
    expected = [[] if o.positional else [f"--{o.name}"] for o in table]
    assert [a.option_strings for a in actions] == expected
    for action, opt in zip(actions, table, strict=True):
        assert action.dest == opt.key
        if "{" not in opt.help:  # the others are filled from the command's facts
            assert action.help == opt.help
        if opt.kind == options.CHOICE:
            assert tuple(action.choices or ()) == opt.choices
        if opt.kind in (options.NUMBERS, options.EXPRESSIONS):
            assert action.nargs == (opt.count or "+")
        assert action.required == (opt.required or opt.positional)


def test_help_fields_are_filled() -> None:
    for p in PARSERS.values():
        assert not [a.help for a in _actions(p()) if "{" in (a.help or "")]


def test_config_takes_exactly_the_tables_keys(tmp_path: Path) -> None:
    """The schema is the table's keys (a flag's own name too: no_figures); a file with every key
    is read, and a key of no option for a config file is refused in one line, exit status 2."""
    keys = [k for o in OPTIONS if options.CONFIG in o.commands for k in o.config_keys]
    assert list(config.SCHEMA) == keys == list(config.KEYS)
    sample = {options.NUMBER: "1.0", options.WHOLE: "1", options.TEXT: '"x"',
              options.PATH: '"x"', options.FLAG: "true", options.TABLE: "{}"}  # fmt: skip
    lines = []
    for key in keys:
        o = config.KEYS[key]
        if o.kind == options.CHOICE:
            lines.append(f'{key} = "{o.choices[0]}"')
        elif o.kind == options.NUMBERS:
            lines.append(f"{key} = [{', '.join(['1.0'] * (o.count or 1))}]")
        elif o.kind == options.EXPRESSIONS:  # numbers and expressions in the l bounds
            entries = ["1.0", "'l_mid'"] * (o.count or 2)
            lines.append(f"{key} = [{', '.join(entries[: o.count or 2])}]")
        else:
            lines.append(f"{key} = {sample[o.kind]}")
    every = tmp_path / "every.toml"
    every.write_text("\n".join(lines) + "\n")
    assert set(config.read(every)) >= set(keys) - {"params", "no_figures"}
    outside = ["t_end", "u", "e", "config", "l-bounds", "version", "help", "cda", "N_MIN"]
    for key in outside:
        bad = tmp_path / f"{key}.toml"
        bad.write_text(f"{key} = 1\n")
        assert solve.main(["--config", str(bad), "--out", str(tmp_path / "o")]) == 2


def test_unknown_config_key_is_one_line(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "c.toml"
    bad.write_text("t_end = 1.0\n")  # simulate's, not solve's
    assert solve.main(["--config", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and "unknown key 't_end'" in err and err.count("\n") == 1


#: The application modules that once declared options of their own.
DECLARING = ("solve.py", "simulate.py", "cli_common.py", "config.py", "sweep/__main__.py",
             "sweep/plot.py", "plots.py", "report.py", "view/__main__.py")  # fmt: skip


def _elements(node: ast.AST) -> list[ast.expr]:
    if isinstance(node, ast.Dict):
        return [k for k in node.keys if k is not None]
    return list(getattr(node, "elts", []))


@pytest.mark.parametrize("module", DECLARING)
def test_no_option_is_declared_outside_the_table(module: str) -> None:
    """No ``add_argument("--...")`` but argparse's own --version, and no literal list of the
    options' keys."""
    tree = ast.parse((REPO / "pumptrack" / module).read_text(encoding="utf-8"))
    declared = [
        node.args[0].value
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "add_argument"
        and node.args
        and isinstance(node.args[0], ast.Constant)
    ]
    assert set(declared) <= {"--version"}  # view's per-format flags are f-strings, not literals
    # a literal of four option keys or more (the old SETTING_KEYS, SCHEMA, solve's defaults)
    literal_tables = [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, (ast.Dict, ast.Tuple, ast.List, ast.Set))
        and len({e.value for e in _elements(node) if isinstance(e, ast.Constant)}
                & set(config.KEYS)) >= 4
    ]  # fmt: skip
    assert literal_tables == []


def test_the_tables_options_are_unique() -> None:
    names = [o.name for o in options.ALL]
    assert len(names) == len(set(names))
    for command in (options.SOLVE, options.SIMULATE):
        keys = [o.key for o in options.ALL if command in o.commands]
        assert len(keys) == len(set(keys)), command


def test_units_are_in_the_help() -> None:
    """An option with a unit says it in brackets, in each command's help."""
    for o in options.ALL:
        for command in o.commands:
            if o.unit is not None and command in PARSERS:
                assert f"[{o.unit}]" in o.of(command).help, (o.name, command)


def test_settings_are_fields_of_the_problem() -> None:
    fields = {f.name for f in dataclasses.fields(OcpSettings)}
    assert set(options.SETTINGS.values()) <= fields
    assert solve.SETTING_KEYS == tuple(options.SETTINGS)
    assert options.SETTINGS["N"] == "intervals"
    assert options.SETTINGS["no_lift_off"] == "min_normal_force"


def test_choices_are_bound_from_where_they_are_defined() -> None:
    bound = {o.key: o.choices for o in OPTIONS if o.kind == options.CHOICE}
    assert all(bound.values())
    assert bound["objective"] == OBJECTIVES and bound["solver"] == SOLVERS
    assert bound["hessian"] == HESSIAN_MODES and bound["animate"] == FORMATS
    with pytest.raises(ValueError, match="bind the choices of exactly"):
        options.bind(objective=OBJECTIVES)
    with pytest.raises(ValueError, match="unknown kind"):
        options.Option("x", "colour", "help")


def test_plausibility_is_the_tables() -> None:
    ranged = [o for o in options.ALL if o.plausible is not None]
    assert [row[0] for row in config.PLAUSIBLE] == [o.key for o in ranged]
    for o in ranged:
        assert o.unit is not None and o.plausible is not None
        assert o.plausible.low < o.plausible.high
        (warning,) = config.implausible({o.key: o.plausible.high + 1000.0})
        assert f"{o.key} = " in warning and f" {o.unit} " in warning


def test_the_guide_names_every_option_of_solve() -> None:
    """docs/api/guide/solve.md's list of options names each of the table's for solve."""
    page = (REPO / "docs" / "api" / "guide" / "solve.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(--[A-Za-z0-9-]+)", page))
    assert {f"--{o.name}" for o in OPTIONS if options.SOLVE in o.commands} <= named

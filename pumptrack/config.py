"""The ``--config FILE.toml`` schema of ``python -m pumptrack.solve``: keys, types, choices, built
from the table of options (:mod:`pumptrack.options`), and the plausibility warnings.

Keys are the long options with underscores (``l_bounds``, ``max_iter``, ...; ``CdA`` as the model
names it), plus ``param`` (a table of track parameters, as ``--param``), ``params`` (a table of
the model parameters, as summary.json nests them) and ``no_figures`` beside ``figures``;
``animate = "mp4"`` is ``--animate mp4``. Every value is checked for its type before anything
runs; an error names the file, the key, what was expected and what was found.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from pumptrack.cli_common import OPTIONS
from pumptrack.layout import PARAM_NAMES
from pumptrack.options import (
    CHOICE,
    CONFIG,
    EXPRESSIONS,
    FLAG,
    NUMBERS,
    PATH,
    TABLE,
    TEXT,
    WHOLE,
    Option,
)
from pumptrack.options import NUMBER as ONE_NUMBER

NUMBER = "a number"
#: The options a config file takes, by key (a flag's own name too: ``no_figures``).
KEYS: dict[str, Option] = {key: o for o in OPTIONS if CONFIG in o.commands for key in o.config_keys}


def _what(o: Option) -> str:
    """What a value of ``o`` must be, as an error message says it."""
    if o.kind == NUMBERS:
        return f"{o.count} numbers"
    if o.kind == EXPRESSIONS:
        return f"{o.count} numbers or expressions"
    return {ONE_NUMBER: NUMBER, TABLE: "a table of numbers", PATH: "text",
            FLAG: "true or false"}.get(o.kind, o.kind)  # fmt: skip


#: key -> (what it must be, its unit or choices for the message)
SCHEMA: dict[str, tuple[str, str]] = {
    key: (_what(o), ", ".join(o.choices) if o.kind == CHOICE else o.unit or "")
    for key, o in KEYS.items()
}


class ConfigError(ValueError):
    """A config file is refused; one line naming the file and the key."""


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _kind(value: Any) -> str:
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, str):
        return f"the text {value!r}"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "a table"
    return repr(value)


def _check(key: str, value: Any) -> bool:
    o = KEYS[key]
    if o.kind == ONE_NUMBER:
        return _number(value)
    if o.kind == NUMBERS:
        return isinstance(value, list) and len(value) == o.count and all(map(_number, value))
    if o.kind == EXPRESSIONS:
        return isinstance(value, list) and len(value) == o.count and all(
            _number(v) or (isinstance(v, str) and v.strip() != "") for v in value
        )
    if o.kind in (TEXT, PATH):
        return isinstance(value, str)
    if o.kind == TABLE:
        return isinstance(value, dict) and all(_number(v) for v in value.values())
    if o.kind == CHOICE:
        return value in o.choices
    if o.kind == WHOLE:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, bool)


def read(path: Path) -> dict[str, Any]:
    """The validated options of a config file (``no_figures`` and ``params`` folded in)."""
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read config {path}: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"config {path} is not valid TOML: {exc}") from exc
    return validate(data, f"config {path}")


def check(key: str, value: Any, where: str) -> None:
    """Refuse ``value`` for ``key`` unless the schema allows it; ``where`` starts the message."""
    if key not in SCHEMA:
        raise ConfigError(f"{where}: unknown key '{key}' (keys: {', '.join(SCHEMA)})")
    if not _check(key, value):
        what, detail = SCHEMA[key]
        expected = f"one of {detail}" if what == "choice" else what
        unit = f" [{detail}]" if detail and what != "choice" else ""
        raise ConfigError(f"{where}: key '{key}' must be {expected}{unit}, got {_kind(value)}")


def validate(data: dict[str, Any], where: str) -> dict[str, Any]:
    """The options of a parsed config table, each value checked (also a sweep's ``[base]``)."""
    for key, value in data.items():
        check(key, value, where)
    options = dict(data)
    for name, value in options.pop("params", {}).items():
        if name not in PARAM_NAMES:
            known = ", ".join(PARAM_NAMES)
            raise ConfigError(f"{where}: params.{name} is not one of {known}")
        options.setdefault(name, value)
    for key in [k for k in options if KEYS[k].key != k]:  # a flag by its own name: given or not
        flag = KEYS[key]
        options[flag.key] = not flag.default if options.pop(key) else flag.default
    return options


#: Ranges outside which a value is almost surely a unit slip (centimetres for metres, grams for
#: kilograms): (setting, low, high, unit, what is sensible), the table's. A solve still runs,
#: with a warning.
PLAUSIBLE: tuple[tuple[str, float, float, str, str], ...] = tuple(
    (o.key, o.plausible.low, o.plausible.high, o.unit or "-", o.plausible.why)
    for o in OPTIONS
    if o.plausible is not None
)


def implausible(values: dict[str, Any]) -> list[str]:
    """One warning per setting far outside what the model's physics makes sensible."""
    warnings = []
    for key, low, high, unit, why in PLAUSIBLE:
        value = values.get(key)
        if value is None:
            continue
        numbers = list(value) if isinstance(value, (list, tuple)) else [value]
        bad = [v for v in numbers if not low <= v <= high]
        if bad:
            warnings.append(
                f"warning: {key} = {value} {unit} is outside {low:g}..{high:g} {unit} ({why}); "
                "check the units"
            )
    return warnings

"""The ``--config FILE.toml`` schema of ``python -m pumptrack.solve``: keys, types, choices.

Keys are the long options with underscores (``l_bounds``, ``max_iter``, ...), plus ``param``
(a table of track parameters, as ``--param``), ``params`` (a table of the model parameters, as
summary.json nests them) and ``no_figures``; ``animate = "mp4"`` is ``--animate mp4``. Every
value is checked for its type before anything runs; an error names the file, the key, what
was expected and what was found.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from pumptrack.layout import PARAM_NAMES
from pumptrack.loss_presets import PRESETS
from pumptrack.problem import HESSIAN_MODES, OBJECTIVES, SOLVERS
from pumptrack.view.animation import FORMATS as ANIMATION_FORMATS

NUMBER = "a number"
#: key -> (what it must be, unit or choices for the message)
SCHEMA: dict[str, tuple[str, str]] = {
    "track": ("text", "a built-in track name or a .toml file"),
    "scenario": ("choice", "roller-benchmark"),
    "param": ("table", "track parameters, NAME = number"),
    "params": ("table", f"model parameters, {' / '.join(PARAM_NAMES)} = number"),
    "objective": ("choice", ", ".join(OBJECTIVES)),
    "target": (NUMBER, "s(T) to reach, in the track's coordinate"),
    "laps": ("whole number", "laps"),
    "u_weight": (NUMBER, "s^4/m^2"),
    "power": (NUMBER, "W: periodic, the mean positive link power"),
    "lap_time": (NUMBER, "s: periodic, the lap time to hold"),
    "N": ("whole number", "shooting intervals"),
    "T": (NUMBER, "s"),
    "h": (NUMBER, "s"),
    "l_bounds": ("2 numbers", "m"),
    "u_bounds": ("2 numbers", "m/s^2"),
    "q": ("4 numbers", "weights of (s, s', l, l')"),
    "x0": ("4 numbers", "s, s', l [m], l' [m/s]"),
    "no_lift_off": (NUMBER, "N: the least normal force"),
    "jumps": ("true or false", "min-time with flight phases"),
    "grip": (NUMBER, "friction coefficient"),
    "max_power": (NUMBER, "W"),
    **{name: (NUMBER, "model parameter") for name in PARAM_NAMES},
    "losses": ("choice", ", ".join(PRESETS)),
    "backend": ("choice", "native, python"),
    "solver": ("choice", ", ".join(SOLVERS)),
    "hessian": ("choice", ", ".join(HESSIAN_MODES)),
    "max_iter": ("whole number", "solver iterations"),
    "out": ("text", "output folder"),
    "warm_start": ("text", "a trajectory.csv"),
    "quiet": ("true or false", ""),
    "figures": ("true or false", ""),
    "no_figures": ("true or false", ""),
    "svg": ("true or false", ""),
    "animate": ("choice", ", ".join(ANIMATION_FORMATS)),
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
    what, detail = SCHEMA[key]
    if what == NUMBER:
        return _number(value)
    if what.endswith(" numbers"):
        n = int(what.split()[0])
        return isinstance(value, list) and len(value) == n and all(_number(v) for v in value)
    if what == "text":
        return isinstance(value, str)
    if what == "table":
        return isinstance(value, dict) and all(_number(v) for v in value.values())
    if what == "choice":
        return value in detail.split(", ")
    if what == "whole number":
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
    if "no_figures" in options:
        options["figures"] = not options.pop("no_figures")
    return options


#: Ranges outside which a value is almost surely a unit slip (centimetres for metres, grams for
#: kilograms): (setting, low, high, unit, what is sensible). A solve still runs, with a warning.
PLAUSIBLE: tuple[tuple[str, float, float, str, str], ...] = (
    ("l_bounds", 0.05, 1.5, "m", "a rider's centre of mass is 0.05-1.5 m from the bike"),
    ("u_bounds", -200.0, 200.0, "m/s^2", "a rider moves the body at most ~20 g"),
    ("m_b", 3.0, 60.0, "kg", "bikes weigh 3-60 kg"),
    ("m_r", 10.0, 200.0, "kg", "riders weigh 10-200 kg"),
    ("g_grav", 1.0, 30.0, "m/s^2", "g is 9.81 m/s^2 on Earth"),
    ("c_rr", 0.0, 0.1, "-", "bicycle tyres roll at c_rr 0.002-0.05"),
    ("CdA", 0.0, 1.5, "m^2", "a rider's drag area is 0.2-0.7 m^2"),
    ("rho", 0.5, 1.5, "kg/m^3", "air is 0.7-1.3 kg/m^3 from 4000 m to sea level"),
    ("T", 0.0, 600.0, "s", "a pump-track run lasts seconds to minutes"),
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

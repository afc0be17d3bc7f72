"""A sweep file (``SWEEP.toml``): the ``[base]`` settings, ``[grid]`` axes and ``[sample]`` design.

``[base]`` takes every key of ``python -m pumptrack.solve --config`` that is a setting of the
problem, checked by the same schema (:mod:`pumptrack.config`). A varied setting is named as in
``[base]`` (``T``, ``m_r``, ``l_bounds``, ``track``, ...), or ``param.NAME`` for a track parameter
(TOML's dotted key ``param.R = ...`` is that table), ``params.m_r`` for a model parameter (as
``[params]`` in a config file), or ``KEY[i]`` for one element of a list-valued setting
(``"l_bounds[1]"``: the upper link bound, the lower one staying the base's or the track's).

``[grid]``: each setting a list of values, or ``{start, stop, num}`` (``num`` evenly spaced
numbers, both ends included, to 12 significant digits); the points are the cartesian product.
``[sample]``: ``n`` points of a Latin hypercube (``scipy.stats.qmc``) with ``seed`` (default 0)
over ``[sample.ranges]``, each a ``[low, high]`` pair. With both, every grid point is combined
with every sample point. Relative track and warm-start file paths are taken from the sweep
file's folder.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pumptrack import tracks
from pumptrack.config import KEYS, NUMBER, SCHEMA, ConfigError, check, validate
from pumptrack.layout import PARAM_NAMES
from pumptrack.options import SWEEP

TABLES = ("base", "grid", "sample")
#: solve's config keys that are about one run's output, not the problem: refused in a sweep
#: (the options table's that a sweep does not take: out, quiet, figures, no_figures)
RUN_ONLY = tuple(key for key, o in KEYS.items() if SWEEP not in o.commands)
#: settings that can be in [base] but not vary (one initial-guess file for every point)
BASE_ONLY = ("warm_start",)
#: the setting names that are file paths (made absolute against the sweep file's folder)
PATHS = ("track", "warm_start")
ELEMENT = re.compile(r"^(\w+)\[(\d+)\]$")
SAMPLE_KEYS = ("n", "seed", "ranges")


class SweepError(ValueError):
    """A sweep file or one of its points is refused; one line, exit status 2."""


@dataclass(frozen=True)
class Axis:
    """One varied setting of the grid and its values, in order."""

    name: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Sample:
    """A Latin hypercube of ``n`` points over ``ranges`` (name, low, high)."""

    n: int
    seed: int
    ranges: tuple[tuple[str, float, float], ...]


@dataclass(frozen=True)
class Sweep:
    """A checked sweep file."""

    path: Path
    text: str
    base: dict[str, Any]  #: validated options, as ``solve --config`` reads them
    grid: tuple[Axis, ...]
    sample: Sample | None
    digest: str  #: hash of the parsed file (comments and layout do not count)

    @property
    def varied(self) -> tuple[str, ...]:
        """The names of the varied settings: the grid's axes, then the sampled ones."""
        sampled = tuple(name for name, _, _ in self.sample.ranges) if self.sample else ()
        return tuple(a.name for a in self.grid) + sampled


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _whole(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def numeric(name: str) -> bool:
    """True when the setting ``name`` takes one number (a range or a sample can vary it)."""
    return name.startswith("param.") or bool(ELEMENT.match(name)) or SCHEMA[name][0] == NUMBER


def check_value(name: str, value: Any, where: str) -> None:
    """Refuse a value of a varied setting with the schema's one-line message."""
    element = ELEMENT.match(name)
    if name.startswith("param.") or element:
        if not _is_number(value):
            raise SweepError(f"{where}: '{name}' must be a number, got {value!r}")
        return
    try:
        check(name, value, where)
    except ConfigError as exc:
        raise SweepError(str(exc)) from exc


def _setting_names(table: dict[str, Any], where: str) -> list[tuple[str, Any]]:
    """(setting name, entry) of a [grid] or [sample.ranges] table, nested tables flattened."""
    named = []
    for key, value in table.items():
        if key in ("param", "params") and isinstance(value, dict) and not _is_range(value):
            for sub, entry in value.items():
                if key == "params" and sub not in PARAM_NAMES:
                    known = ", ".join(PARAM_NAMES)
                    raise SweepError(f"{where}: params.{sub} is not one of {known}")
                named.append((f"param.{sub}" if key == "param" else sub, entry))
            continue
        element = ELEMENT.match(key)
        base = element.group(1) if element else key
        if base in RUN_ONLY or base in BASE_ONLY or base in ("param", "params"):
            raise SweepError(f"{where}: '{key}' cannot vary in a sweep")
        if base not in SCHEMA:
            raise SweepError(f"{where}: unknown setting '{key}' (settings: {', '.join(SCHEMA)})")
        if element:
            size = KEYS[base].count or 0
            if int(element.group(2)) >= size:
                raise SweepError(f"{where}: '{key}': {base} has no element {element.group(2)}")
        named.append((key, value))
    return named


def _is_range(value: Any) -> bool:
    return isinstance(value, dict) and set(value) == {"start", "stop", "num"}


def _axis(name: str, entry: Any, where: str) -> Axis:
    if _is_range(entry):
        start, stop, num = entry["start"], entry["stop"], entry["num"]
        if not numeric(name):
            raise SweepError(f"{where}: '{name}' is not a number setting; give a list of values")
        if not (_is_number(start) and _is_number(stop) and _whole(num) and num >= 1):
            raise SweepError(
                f"{where}: '{name}' range needs numbers start and stop and a whole num >= 1, "
                f"got {entry!r}"
            )
        # 12 significant digits: 0.6, not linspace's 0.6000000000000001
        values = [float(f"{v:.12g}") for v in np.linspace(start, stop, num)]
    elif isinstance(entry, dict):
        raise SweepError(f"{where}: '{name}' must be a list of values or {{start, stop, num}}")
    elif not isinstance(entry, list) or not entry:
        raise SweepError(f"{where}: '{name}' must be a non-empty list of values or a range")
    else:
        values = entry
    for value in values:
        check_value(name, value, where)
    if len({json.dumps(v) for v in values}) != len(values):
        raise SweepError(f"{where}: '{name}' lists a value twice")
    return Axis(name, tuple(values))


def _sample(table: Any, where: str) -> Sample:
    if not isinstance(table, dict):
        raise SweepError(f"{where} must be a table (n, seed, ranges)")
    for key in table:
        if key not in SAMPLE_KEYS:
            raise SweepError(f"{where}: unknown key '{key}' (keys: {', '.join(SAMPLE_KEYS)})")
    n, seed, ranges = table.get("n"), table.get("seed", 0), table.get("ranges")
    if not (isinstance(n, int) and _whole(n) and n >= 1):
        raise SweepError(f"{where}: n must be a whole number of points >= 1, got {n!r}")
    if not (isinstance(seed, int) and _whole(seed) and seed >= 0):
        raise SweepError(f"{where}: seed must be a whole number >= 0, got {seed!r}")
    if not isinstance(ranges, dict) or not ranges:
        raise SweepError(f"{where}: needs a [sample.ranges] table: setting = [low, high]")
    named = []
    for name, pair in _setting_names(ranges, f"{where}.ranges"):
        if not numeric(name):
            raise SweepError(f"{where}.ranges: '{name}' is not a number setting")
        ok = isinstance(pair, list) and len(pair) == 2 and all(_is_number(v) for v in pair)
        if not ok or not pair[0] < pair[1]:
            raise SweepError(f"{where}.ranges: '{name}' must be [low, high] with low < high")
        for value in pair:
            check_value(name, value, f"{where}.ranges")
        named.append((name, float(pair[0]), float(pair[1])))
    return Sample(n, seed, tuple(named))


def _absolute(value: Any, folder: Path) -> Any:
    """A track or warm-start file path relative to the sweep file made absolute."""
    if not isinstance(value, str) or value in tracks.builtin_names() or Path(value).is_absolute():
        return value
    return str((folder / value).resolve())


def read(path: Path) -> Sweep:
    """The checked sweep file; SweepError (one line) if anything is wrong."""
    try:
        text = path.read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, UnicodeDecodeError) as exc:
        raise SweepError(f"cannot read sweep file {path}: {exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise SweepError(f"sweep file {path} is not valid TOML: {exc}") from exc
    for key, value in data.items():
        if key not in TABLES or not isinstance(value, dict):
            raise SweepError(f"{path}: unknown entry '{key}' (tables: {', '.join(TABLES)})")
    if "grid" not in data and "sample" not in data:
        raise SweepError(f"{path}: no [grid] and no [sample]: nothing to sweep")
    base_table = data.get("base", {})
    for key in base_table:
        if key in RUN_ONLY:
            raise SweepError(f"{path} [base]: '{key}' is not a setting of the problem in a sweep")
    try:
        base = validate(base_table, f"{path} [base]")
    except ConfigError as exc:
        raise SweepError(str(exc)) from exc
    folder = path.parent
    base = {k: _absolute(v, folder) if k in PATHS else v for k, v in base.items()}
    grid = tuple(
        _axis(name, entry, f"{path} [grid]")
        for name, entry in _setting_names(data.get("grid", {}), f"{path} [grid]")
    )
    grid = tuple(
        Axis(a.name, tuple(_absolute(v, folder) for v in a.values)) if a.name in PATHS else a
        for a in grid
    )
    sample = _sample(data["sample"], f"{path} [sample]") if "sample" in data else None
    sweep = Sweep(path, text, base, grid, sample, _digest(data))
    _no_overlap(sweep)
    return sweep


def _no_overlap(sweep: Sweep) -> None:
    """Refuse a setting varied twice, or varied and also fixed in [base]."""
    varied = sweep.varied
    for i, name in enumerate(varied):
        if name in varied[:i]:
            raise SweepError(f"{sweep.path}: '{name}' is both in [grid] and in [sample]")
        element = ELEMENT.match(name)
        if element and element.group(1) in varied:
            raise SweepError(f"{sweep.path}: '{name}' and '{element.group(1)}' both vary")
        if name.startswith("param."):
            fixed = name.removeprefix("param.") in sweep.base.get("param", {})
        else:
            fixed = name in sweep.base
        if fixed:
            raise SweepError(f"{sweep.path}: '{name}' is both fixed in [base] and varied")


def _digest(data: dict) -> str:
    """A hash of the parsed file (key order, comments and layout do not change it)."""
    canonical = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]

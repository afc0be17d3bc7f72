"""The unit of a sweep's column, for the plot's axis labels: a varied setting's, a measured
quantity's (a flattened summary.json entry: ``contact.normal_force_min_N``, ``T``, ...).

A setting's unit is the option table's (:mod:`pumptrack.options`; ``params.NAME`` and
``KEY[i]`` as their option), a track parameter's (``param.NAME``) the track's own ``[units]``
as the row carries them (``track.units.NAME``). A quantity's unit is read from its innermost
name that tells one: summary.json says a unit by a name's suffix (:data:`SUFFIXES`: ``_N``,
``_W``, ``_J``, ``_m``, ``_time``, ...), :data:`NAMED` and :data:`ALONG` hold the names without
one. None: not known (the label then shows the name alone).
"""

from __future__ import annotations

from typing import Any

from pumptrack.options import ALL
from pumptrack.sweep.spec import ELEMENT

#: Units by the suffix of a quantity's last name, longest first.
SUFFIXES = (("_m_s", "m/s"), ("_percent", "%"), ("_seconds", "s"), ("seconds", "s"),
            ("_time", "s"), ("_N", "N"), ("_W", "W"), ("_J", "J"), ("_m", "m"),
            ("_t", "s"))  # fmt: skip
#: The summary's names in the track coordinate's unit.
ALONG = ("s_T", "target", "length", "lap", "phi_T")
#: Units of the summary's other names that carry none in a suffix.
NAMED = {
    "T": "s", "t": "s", "t_first": "s", "t_last": "s", "delta_t": "s",
    "time_to_target": "s", "compared_time": "s", "passive_time_to_lap": "s", "delta_v": "m/s",
    "speed_2_89": "m/s", "lap_times": "s", "lap_time_s": "s",
    "speed_0": "m/s", "speed_T": "m/s", "mean_speed": "m/s", "speed_gain": "m/s",
    "l0": "m", "l_bounds": "m", "u_min": "m/s^2",
    "u_max": "m/s^2", "u_bounds": "m/s^2", "grip_max": "-", "max": "-", "limit": "-",
    "share": "-", "max_relative": "-", "laps": "laps", "ipopt_iterations": "-", "N": "-",
    "max_iter": "-", "tol": "-", "constr_viol_tol": "-", "habits": "-",
}  # fmt: skip
#: Names whose values mix units (the objective's depends on its kind, the defects' on the state
#: element): labelled so.
MIXED = ("objective", "max_defect", "max_path_violation", "q")
#: Each option's unit, by its key.
OPTION_UNITS = {o.key: o.unit for o in ALL if o.unit is not None}


def _base(name: str) -> str:
    """A name without its element index (``l_bounds[1]`` -> ``l_bounds``)."""
    match = ELEMENT.match(name)
    return match.group(1) if match else name


def _track_unit(row: dict[str, Any], name: str) -> str | None:
    """The unit the row's track gives a parameter or its coordinate (``[units]``, whose
    entries may go on with a colon and a description)."""
    unit = row.get(f"track.units.{name}")
    return None if unit is None else str(unit).split(":")[0].strip()


def _x0_unit(i: int, row: dict[str, Any]) -> str | None:
    """The unit of the initial state's element i: s, s', l, l'."""
    along = _track_unit(row, str(row.get("track.coordinate")))
    return (along, None if along is None else f"{along}/s", "m", "m/s")[i]


def setting_unit(name: str, row: dict[str, Any]) -> str | None:
    """The unit of a varied setting (``m_r``, ``params.m_r``, ``l_bounds[1]``, ``param.R``,
    ``x0[1]``)."""
    if name.startswith("param."):
        return _track_unit(row, name.removeprefix("param."))
    match = ELEMENT.match(name)
    if match and match.group(1) == "x0":
        return _x0_unit(int(match.group(2)), row)
    return OPTION_UNITS.get(_base(name.removeprefix("params.")))


def quantity_unit(name: str, row: dict[str, Any]) -> str | None:
    """The unit of a results column (a flattened summary.json entry, or a setting)."""
    setting = name.removeprefix("settings.")
    if setting.startswith(("params.", "param.", "x0[")) or _base(setting) in OPTION_UNITS:
        return setting_unit(setting, row)
    if setting.startswith("track.parameters."):
        return _track_unit(row, setting.removeprefix("track.parameters."))
    for part in reversed([_base(p) for p in setting.split(".")]):  # innermost name first
        if part in MIXED:
            return "mixed units"
        if part in ALONG:
            return _track_unit(row, str(row.get("track.coordinate")))
        if part in NAMED:
            return NAMED[part]
        unit = next((unit for suffix, unit in SUFFIXES if part.endswith(suffix)), None)
        if unit is not None:
            return unit
    return None


def label(name: str, unit: str | None) -> str:
    """An axis label: the name with its unit in brackets (the figures' convention)."""
    return name if unit is None else f"{name} [{unit}]"

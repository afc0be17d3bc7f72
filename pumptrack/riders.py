"""The human rider: reach, quickness and strength, from a preset or a measured rider's file.

A rider is what bounds the pumping: the link range and the l'' bounds (reach and quickness),
the force-velocity profile of a push (``F_link <= F0 (1 - l' / v0)``) and how hard the arms pull
(``F_link >= -pull``), the peak link power, and the critical-power model (CP, W'). The presets
and their sources are in ``pumptrack/data/riders.toml``; a preset's per-kilogram values are
multiplied by the rider's mass, its reach scaled with height from the paper's rider and its
l'' bounds with its force per kilogram against the trained rider's (the file's header says why).

:func:`rider` resolves one, with the source of every value (preset, file, given), and
:func:`for_mass` rescales a preset to another body mass (a 60 kg rider is not a 100 kg one).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from importlib.resources import files
from pathlib import Path
from typing import Any

#: The presets' file (package data).
PRESET_FILE = files("pumptrack.data").joinpath("riders.toml")
#: The preset whose reach and quickness were measured (the paper's rider) and the one whose
#: force per kilogram the others' l'' bounds are scaled against.
MEASURED, REFERENCE = "paper", "trained"
#: The rider presets a realistic run takes unless told (pumptrack.model_defaults).
DEFAULT = "trained"
#: A preset's or file's keys: the per-kilogram strengths, the body and the optional reach.
PER_KG = ("F0_per_kg", "pull_per_kg", "P_peak_per_kg", "CP_per_kg", "W_prime_per_kg")
BODY = ("mass", "height", "v0")
REACH = ("l_bounds", "u_bounds")
FILE_KEYS = ("base", "description", *BODY, *PER_KG, *REACH)
#: The plausible range of each value (outside: one-line error, exit 2): a unit slip or a typo.
RANGES: dict[str, tuple[float, float, str]] = {
    "mass": (20.0, 200.0, "kg"),
    "height": (1.0, 2.3, "m"),
    "v0": (0.5, 8.0, "m/s"),
    "F0_per_kg": (5.0, 80.0, "N/kg"),
    "pull_per_kg": (0.0, 30.0, "N/kg"),
    "P_peak_per_kg": (1.0, 40.0, "W/kg"),
    "CP_per_kg": (0.5, 8.0, "W/kg"),
    "W_prime_per_kg": (20.0, 600.0, "J/kg"),
}


class RiderError(ValueError):
    """A rider preset or file that cannot be used (one line, naming the value)."""


@dataclass(frozen=True)
class Rider:
    """One rider's limits, absolute and in SI units, with where each value came from."""

    name: str
    description: str
    mass: float  #: [kg]
    height: float  #: [m]
    l_bounds: tuple[float, float]  #: link range [m]
    u_bounds: tuple[float, float]  #: l'' bounds [m/s^2]
    push_force: float  #: F0: the push along the link at l' = 0 [N]
    push_speed: float  #: v0: the extension rate at which the push vanishes [m/s]
    pull_force: float  #: the largest pull of the bike towards the body [N]
    peak_power: float  #: P_peak [W]
    critical_power: float  #: CP [W]
    w_prime: float  #: W' [J]
    #: field name -> "preset NAME", "FILE" or "scaled from preset NAME" (reach, quickness)
    sources: dict[str, str] = field(default_factory=dict, compare=False)

    def as_dict(self) -> dict[str, Any]:
        """The rider as JSON: every value and its source."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "sources"}
        d["l_bounds"], d["u_bounds"] = list(self.l_bounds), list(self.u_bounds)
        d["sources"] = dict(self.sources)
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Rider:
        """The rider of its :meth:`as_dict` form (a summary's settings)."""
        values = {f.name: d[f.name] for f in fields(cls) if f.name in d}
        for key in REACH:
            values[key] = tuple(float(v) for v in values[key])
        return cls(**values)


def presets() -> dict[str, dict[str, Any]]:
    """The presets as written in the file."""
    return tomllib.loads(PRESET_FILE.read_text(encoding="utf-8"))


def preset_names() -> tuple[str, ...]:
    return tuple(presets())


def _number(raw: dict[str, Any], key: str, where: str) -> float:
    value = raw[key]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RiderError(f"{where}: {key} must be a finite number, got {value!r}")
    if key in RANGES:
        lo, hi, unit = RANGES[key]
        if not lo <= value <= hi:
            raise RiderError(f"{where}: {key} = {value:g} {unit} is outside {lo:g}..{hi:g} {unit}")
    return float(value)


def _pair(raw: dict[str, Any], key: str, where: str) -> tuple[float, float]:
    value = raw[key]
    ok = isinstance(value, list) and len(value) == 2
    pair = tuple(v for v in value if isinstance(v, (int, float)) and not isinstance(v, bool)) \
        if ok else ()  # fmt: skip
    if len(pair) != 2 or not all(math.isfinite(v) for v in pair) or not pair[0] < pair[1]:
        raise RiderError(f"{where}: {key} must be two increasing finite numbers, got {value!r}")
    if key == "l_bounds" and pair[0] <= 0:
        raise RiderError(f"{where}: l_bounds must be above 0 m, got {value!r}")
    return float(pair[0]), float(pair[1])


def _resolve(name: str, raw: dict[str, Any], origin: str, base: str) -> Rider:
    """A rider from a complete set of keys (``raw``), ``origin`` naming where each came from."""
    table = presets()
    measured, reference = table[MEASURED], table[REFERENCE]
    values = {k: _number(raw, k, origin) for k in (*BODY, *PER_KG)}
    sources = {k: raw.get("_source", {}).get(k, origin) for k in (*BODY, *PER_KG)}
    reach: dict[str, tuple[float, float]] = {}
    for key in REACH:
        if key in raw:
            reach[key] = _pair(raw, key, origin)
            sources[key] = raw.get("_source", {}).get(key, origin)
        else:
            ratio = (
                values["height"] / measured["height"]
                if key == "l_bounds"
                else values["F0_per_kg"] / reference["F0_per_kg"]
            )
            lo, hi = (float(v) * ratio for v in measured[key])
            reach[key] = (lo, hi)
            by = "height" if key == "l_bounds" else "F0 per kg"
            sources[key] = f"scaled from preset {MEASURED} ({by})"
    m = values["mass"]
    rider = Rider(
        name=name,
        description=str(raw.get("description", "")),
        mass=m,
        height=values["height"],
        l_bounds=reach["l_bounds"],
        u_bounds=reach["u_bounds"],
        push_force=values["F0_per_kg"] * m,
        push_speed=values["v0"],
        pull_force=values["pull_per_kg"] * m,
        peak_power=values["P_peak_per_kg"] * m,
        critical_power=values["CP_per_kg"] * m,
        w_prime=values["W_prime_per_kg"] * m,
        sources={
            {"F0_per_kg": "push_force", "pull_per_kg": "pull_force", "P_peak_per_kg":
             "peak_power", "CP_per_kg": "critical_power", "W_prime_per_kg": "w_prime",
             "v0": "push_speed"}.get(k, k): v
            for k, v in sources.items()
        },  # fmt: skip
    )
    if rider.critical_power >= rider.peak_power:
        raise RiderError(f"{origin}: the critical power must lie below the peak power")
    return rider


def rider(name: str = DEFAULT, file: str | Path | None = None) -> Rider:
    """The preset ``name``, or the rider of ``file`` (a TOML of FILE_KEYS over its ``base``
    preset, default ``name``); RiderError names what is wrong."""
    table = presets()
    if file is None:
        if name not in table:
            raise RiderError(f"unknown rider {name!r} (presets: {', '.join(table)})")
        return _resolve(name, table[name], f"preset {name}", name)
    path = Path(file)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RiderError(f"rider file {path}: {exc.strerror or exc}") from exc
    except tomllib.TOMLDecodeError as exc:
        raise RiderError(f"rider file {path}: not TOML ({exc})") from exc
    bad = sorted(set(raw) - set(FILE_KEYS))
    if bad:
        keys = ", ".join(FILE_KEYS)
        raise RiderError(f"rider file {path}: unknown key {bad[0]!r} (keys: {keys})")
    base = str(raw.get("base", name))
    if base not in table:
        raise RiderError(f"rider file {path}: unknown base {base!r} (presets: {', '.join(table)})")
    # the base's measured reach holds for the base's body only
    keep_reach = "height" not in raw
    merged = {k: v for k, v in table[base].items() if k not in REACH or keep_reach}
    merged.update(raw)
    merged["_source"] = {k: (str(path) if k in raw else f"preset {base}") for k in merged}
    return _resolve(path.stem, merged, str(path), base)


def for_mass(r: Rider, mass: float) -> Rider:
    """The same kind of rider at another body mass: the strengths per kilogram kept, the height
    (and with it the reach) scaled as mass^(1/3) (geometric similarity) unless the reach was
    given."""
    if mass == r.mass:
        return r
    k = mass / r.mass
    scale = k ** (1.0 / 3.0)
    measured_reach = not r.sources.get("l_bounds", "").startswith("scaled")
    l_bounds = r.l_bounds if measured_reach else (r.l_bounds[0] * scale, r.l_bounds[1] * scale)
    sources = dict(r.sources)
    for key in ("push_force", "pull_force", "peak_power", "critical_power", "w_prime"):
        sources[key] = f"{sources[key]}, per kg at {mass:g} kg"
    if not measured_reach:
        sources["l_bounds"] = f"{sources['l_bounds']}, height as mass^(1/3)"
    return Rider(
        name=r.name,
        description=r.description,
        mass=mass,
        height=r.height * scale,
        l_bounds=l_bounds,
        u_bounds=r.u_bounds,
        push_force=r.push_force * k,
        push_speed=r.push_speed,
        pull_force=r.pull_force * k,
        peak_power=r.peak_power * k,
        critical_power=r.critical_power * k,
        w_prime=r.w_prime * k,
        sources=sources,
    )

"""A track file (TOML) read and validated into a :class:`TrackSpec`: data, never code.

Keys (see the README for a worked file):

- ``name``, ``description``, ``coordinate`` (the name of s; default "s"), ``closed`` (a loop),
  ``lap`` (one lap in s, for closed tracks) or ``length`` (the extent in s, for open ones).
- One geometry: ``surface = [x, y, z]`` in (s, ``surface_coordinate``) with ``path = "w(s)"``;
  or ``centreline = [x, y, z]`` in s with ``bank = "beta(s)"`` [rad]; or ``samples = "file.csv"``
  (columns ``s,x,y,z`` and optionally ``bank`` or ``nx,ny,nz``) with ``harmonics``.
- ``line_strip = [w_min, w_max]`` (a surface) or ``width`` (a centreline: the banked ribbon's
  width, m) and ``line_jerk``: the strip of the surface coordinate a free line
  (``--line free``) may use (on a centreline the offset w across the ribbon, within
  [-width/2, width/2]), and the bound on ``|d^3 w / ds^3|`` of the line w(s)
  (:mod:`pumptrack.tracks.surface_line`).
- ``rider``: "normal" (default), "vertical", "samples" (the CSV's nx,ny,nz) or three expressions.
  ``flip_normal`` reverses the surface normal, which otherwise points up at the start.
- ``[parameters]`` (numbers, overridable at run time), ``[units]``, ``[definitions]`` (named
  sub-expressions, each may use the ones before it) and ``[defaults]`` (T, h, x0, v0, q,
  l_bounds, u_bounds for ``solve --track``). ``x0 = [s, s', l, l']``: numbers or expressions in
  the parameters and ``l_min``, ``l_mid``, ``l_max`` (the l bounds in use and their middle);
  ``v0``: the start speed along the line [m/s], a positive number that replaces x0's s' by
  ``v0 / |c'(s0)|`` (with no x0: the start s = 0, l = l_mid, l' = 0), as ``--v0`` does
  (:mod:`pumptrack.tracks.start`).

Every error is a :class:`TrackError` with one line naming the file, the key and the problem.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pumptrack import loss_presets
from pumptrack.tracks.expressions import CONSTANT_NAMES, FUNCTION_NAMES

MAX_FILE_BYTES = 1_000_000
MAX_NAMES = 64
MAX_HARMONICS = 200
GEOMETRIES = ("surface", "centreline", "samples")
RIDER_MODELS = ("normal", "vertical", "samples")
DEFAULT_KEYS = ("T", "h", "x0", "v0", "q", "l_bounds", "u_bounds", "model", "surface")
#: [defaults] keys that name something (pumptrack.model_defaults checks the names they give).
DEFAULT_NAMES = ("model", "surface")
#: The models a track's [defaults] may declare (pumptrack.model_defaults: what each means);
#: a track that declares none has the first.
MODELS = ("realistic", "ideal")
KEYS = (
    "name", "description", "coordinate", "closed", "lap", "length", *GEOMETRIES,
    "surface_coordinate", "path", "bank", "harmonics", "rider", "flip_normal",
    "line_strip", "width", "line_jerk", "parameters", "units", "definitions", "defaults",
)  # fmt: skip


class TrackError(ValueError):
    """A track file or setting is refused; the message is one line naming the place."""


@dataclass(frozen=True)
class TrackSpec:
    """A validated track file. Expressions are kept as text; :mod:`symbolic` parses them."""

    source: str  #: where it came from (a path, or "builtin:NAME")
    name: str
    description: str
    coordinate: str
    closed: bool
    extent: str  #: lap (closed) or length (open), an expression in the parameters
    geometry: str  #: one of GEOMETRIES
    surface: tuple[str, str, str] | None
    surface_coordinate: str
    path: str | None
    centreline: tuple[str, str, str] | None
    bank: str
    samples: Path | None
    harmonics: int | None
    rider: str | tuple[str, str, str]
    flip_normal: bool
    parameters: dict[str, float]
    units: dict[str, str]
    definitions: dict[str, str]
    defaults: dict[str, Any]
    #: a free line's strip [w_min, w_max] in the surface coordinate (a centreline's
    #: [-width/2, width/2] across its banked ribbon), and the bound on ``|d^3 w / ds^3|``
    #: (``--line free``; None: the file leaves no line free)
    line_strip: tuple[str, str] | None
    line_jerk: str | None
    digest: str = field(repr=False)  #: SHA-256 of the file's data (and of its samples file)

    def where(self, key: str) -> str:
        """The prefix of an error about ``key``."""
        return f"{self.source}: key '{key}'"


def _fail(source: str, key: str | None, message: str) -> TrackError:
    return TrackError(f"{source}: key '{key}': {message}" if key else f"{source}: {message}")


def start_speed(value: Any, where: str) -> float:
    """A start speed along the line [m/s] (``--v0``, ``[defaults] v0``) as a float; TrackError
    unless it is a positive finite number (``where`` starts the message)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise TrackError(f"{where}: the start speed must be a number [m/s], got {value!r}")
    if not (math.isfinite(value) and value > 0):
        raise TrackError(
            f"{where}: the start speed must be positive and finite [m/s], got {value!r}"
        )
    return float(value)


def _text(data: dict, key: str, source: str, default: str | None = None) -> str | None:
    value = data.get(key, default)
    if value is not None and not isinstance(value, str):
        raise _fail(source, key, f"must be a string, got {type(value).__name__}")
    return value


def _expression(data: dict, key: str, source: str, default: str | None = None) -> str | None:
    """An expression key: a string, or a plain number (written as its repr)."""
    value = data.get(key, default)
    if isinstance(value, bool):
        raise _fail(source, key, "must be an expression or a number, got a boolean")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise _fail(source, key, f"must be finite, got {value!r}")
        return repr(value)
    return _text(data, key, source, default)


def _triple(data: dict, key: str, source: str) -> tuple[str, str, str] | None:
    value = data.get(key)
    if value is None:
        return None
    if not (isinstance(value, list) and len(value) == 3):
        raise _fail(source, key, "must be a list of three expressions [x, y, z]")
    items = [_expression({key: v}, key, source) for v in value]
    return (items[0], items[1], items[2])  # type: ignore[return-value]


def _strip(data: dict, source: str, geometry: str) -> tuple[tuple[str, str] | None, str | None]:
    """A free line's strip and ``line_jerk``: on a surface ``line_strip`` (two expressions), on
    a centreline ``width`` (the strip [-width/2, width/2] across the banked ribbon, m); the
    jerk bound with either, and neither without it."""
    own = "line_strip" if geometry == "surface" else "width"
    present = [k for k in ("line_strip", "width", "line_jerk") if k in data]
    if not present:
        return None, None
    wrong = next((k for k in present if k in ("line_strip", "width") and k != own), None)
    if wrong is not None:
        needs = "surface" if wrong == "line_strip" else "centreline"
        raise _fail(source, wrong, f"applies to a {needs} geometry only")
    if own not in data or "line_jerk" not in data:
        missing, given = (own, "line_jerk") if own not in data else ("line_jerk", own)
        raise _fail(source, missing, f"is required with {given}")
    jerk = _expression(data, "line_jerk", source)
    if own == "width":
        width = _expression(data, "width", source)
        assert width is not None and jerk is not None  # present, and TOML has no null
        return (f"-({width})/2", f"({width})/2"), jerk
    value = data["line_strip"]
    if not (isinstance(value, list) and len(value) == 2):
        raise _fail(source, "line_strip", "must be a list of two expressions [w_min, w_max]")
    lo, hi = (_expression({"line_strip": v}, "line_strip", source) for v in value)
    assert lo is not None and hi is not None and jerk is not None  # present, TOML has no null
    return (lo, hi), jerk


def _identifier(name: object, source: str, key: str) -> str:
    if not (isinstance(name, str) and name.isidentifier() and name.isascii()):
        raise _fail(source, key, f"{name!r} is not a valid name")
    if name.startswith("_") or len(name) > 32:
        raise _fail(source, key, f"{name!r}: names must not start with '_' or exceed 32 letters")
    if name in FUNCTION_NAMES or name in CONSTANT_NAMES:
        raise _fail(source, key, f"{name!r} is a reserved function or constant name")
    return name


def _table(data: dict, key: str, source: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise _fail(source, key, "must be a table")
    if len(value) > MAX_NAMES:
        raise _fail(source, key, f"has {len(value)} entries, at most {MAX_NAMES}")
    return value


def _parameters(data: dict, source: str) -> dict[str, float]:
    out = {}
    for name, value in _table(data, "parameters", source).items():
        _identifier(name, source, f"parameters.{name}")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(source, f"parameters.{name}", f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise _fail(source, f"parameters.{name}", f"must be finite, got {value!r}")
        out[name] = float(value)
    return out


def _read(path: Path, source: str) -> dict:
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise TrackError(f"{source}: cannot read the track file ({exc.strerror})") from exc
    if len(raw) > MAX_FILE_BYTES:
        raise TrackError(f"{source}: the file has {len(raw)} bytes, at most {MAX_FILE_BYTES}")
    try:
        return tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise TrackError(f"{source}: not UTF-8 text ({exc.reason})") from exc
    except tomllib.TOMLDecodeError as exc:
        raise TrackError(f"{source}: not valid TOML ({exc})") from exc


def read(path: Path, source: str | None = None) -> TrackSpec:
    """Read and validate a track file; :class:`TrackError` on anything wrong."""
    source = source or str(path)
    data = _read(path, source)
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise _fail(source, unknown[0], f"unknown key (allowed: {', '.join(KEYS)})")
    name = _text(data, "name", source)
    if not name:
        raise _fail(source, "name", "is required")
    closed = data.get("closed", False)
    if not isinstance(closed, bool):
        raise _fail(source, "closed", "must be true or false")
    extent_key = "lap" if closed else "length"
    extent = _expression(data, extent_key, source)
    if extent is None:
        raise _fail(
            source, extent_key, f"is required for {'a closed' if closed else 'an open'} track"
        )
    other = "length" if closed else "lap"
    if other in data:
        raise _fail(source, other, f"does not apply to {'a closed' if closed else 'an open'} track")
    present = [g for g in GEOMETRIES if g in data]
    if len(present) != 1:
        raise TrackError(
            f"{source}: give exactly one geometry key of {', '.join(GEOMETRIES)} "
            f"(found {', '.join(present) or 'none'})"
        )
    geometry = present[0]
    coordinate = _identifier(_text(data, "coordinate", source, "s"), source, "coordinate")
    surface_coordinate = _identifier(
        _text(data, "surface_coordinate", source, "w"), source, "surface_coordinate"
    )
    parameters = _parameters(data, source)
    definitions = {}
    for key, value in _table(data, "definitions", source).items():
        _identifier(key, source, f"definitions.{key}")
        where = f"definitions.{key}"
        expression = _expression({where: value}, where, source)
        assert expression is not None  # the key is present, and TOML has no null
        definitions[key] = expression
    names = [coordinate, *parameters, *definitions] + (
        [surface_coordinate] if geometry == "surface" else []
    )
    clash = sorted({n for n in names if names.count(n) > 1})
    if clash:
        raise TrackError(f"{source}: the name '{clash[0]}' is defined twice")
    units = {}
    for key, value in _table(data, "units", source).items():
        if key not in parameters and key != coordinate:
            raise _fail(source, f"units.{key}", "names no parameter or the coordinate")
        unit = _text({key: value}, key, source)
        assert unit is not None  # the key is present, and TOML has no null
        units[key] = unit
    rider_value = data.get("rider", "normal")
    if isinstance(rider_value, list):
        rider: str | tuple[str, str, str] = _triple(data, "rider", source)  # type: ignore[assignment]
    elif rider_value in RIDER_MODELS:
        rider = rider_value
    else:
        raise _fail(source, "rider", f"must be one of {', '.join(RIDER_MODELS)} or [x, y, z]")
    if rider == "samples" and geometry != "samples":
        raise _fail(source, "rider", "'samples' needs a samples geometry")
    if isinstance(rider, tuple) and geometry == "samples":
        raise _fail(source, "rider", "a sampled track takes 'normal', 'vertical' or 'samples'")
    flip = data.get("flip_normal", False)
    if not isinstance(flip, bool):
        raise _fail(source, "flip_normal", "must be true or false")
    samples = None
    harmonics = data.get("harmonics")
    extra = b""
    if geometry == "samples":
        rel = _text(data, "samples", source)
        assert rel is not None  # the samples geometry is the one whose key is present
        samples = (path.parent / rel).resolve()
        if not closed:
            raise _fail(
                source, "samples", "sampled tracks must be closed (Fourier fit); see README"
            )
        try:
            extra = samples.read_bytes()
        except OSError as exc:
            raise _fail(source, "samples", f"cannot read {rel} ({exc.strerror})") from exc
    if harmonics is not None and (
        isinstance(harmonics, bool)
        or not isinstance(harmonics, int)
        or not 1 <= harmonics <= MAX_HARMONICS
    ):
        raise _fail(source, "harmonics", f"must be a whole number from 1 to {MAX_HARMONICS}")
    for key, needs in (
        ("path", "surface"),
        ("surface_coordinate", "surface"),
        ("bank", "centreline"),
        ("harmonics", "samples"),
    ):
        if key in data and geometry != needs:
            raise _fail(source, key, f"applies to a {needs} geometry only")
    if geometry == "surface" and "path" not in data:
        raise _fail(source, "path", "is required with a surface")
    defaults = _table(data, "defaults", source)
    bad = sorted(set(defaults) - set(DEFAULT_KEYS))
    if bad:
        raise _fail(source, f"defaults.{bad[0]}", f"unknown (allowed: {', '.join(DEFAULT_KEYS)})")
    for key in DEFAULT_NAMES:
        if key in defaults and not isinstance(defaults[key], str):
            raise _fail(source, f"defaults.{key}", f"must be a name, got {defaults[key]!r}")
    if "v0" in defaults:
        start_speed(defaults["v0"], f"{source}: key 'defaults.v0'")
    if defaults.get("surface", loss_presets.DEFAULT_SURFACE) not in loss_presets.SURFACES:
        surfaces = ", ".join(loss_presets.SURFACES)
        raise _fail(source, "defaults.surface", f"must be one of {surfaces}")
    if defaults.get("model", MODELS[0]) not in MODELS:
        raise _fail(source, "defaults.model", f"must be one of {', '.join(MODELS)}")
    line_strip, line_jerk = _strip(data, source, geometry)
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode() + b"\0" + extra).hexdigest()
    return TrackSpec(
        source=source,
        name=name,
        description=_text(data, "description", source, "") or "",
        coordinate=coordinate,
        closed=closed,
        extent=extent,
        geometry=geometry,
        surface=_triple(data, "surface", source),
        surface_coordinate=surface_coordinate,
        path=_expression(data, "path", source),
        centreline=_triple(data, "centreline", source),
        bank=_expression(data, "bank", source, "0") or "0",
        samples=samples,
        harmonics=harmonics,
        rider=rider,
        flip_normal=flip,
        parameters=parameters,
        units=units,
        definitions=definitions,
        defaults=dict(defaults),
        line_strip=line_strip,
        line_jerk=line_jerk,
        digest=digest,
    )

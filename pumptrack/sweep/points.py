"""The points of a sweep: each combination of its grid and sample as the options a worker solves,
checked exactly as ``python -m pumptrack.solve`` checks its options, with a stable id.

A point's id is a hash of its resolved settings (every OCP setting, the track's name, source,
hash and parameter values, the backend, the initial-guess file): the same problem has the same id
in every run, whatever the order of the points, which is what lets a restarted sweep find the
points it already has.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from pumptrack import tracks
from pumptrack.config import implausible
from pumptrack.problem import OcpSettings
from pumptrack.solve import InputError, param_overrides, settings_from
from pumptrack.sweep.spec import ELEMENT, Sweep, SweepError

Say = Callable[[str], None] | None


@dataclass(frozen=True)
class Point:
    """One problem of the sweep."""

    index: int  #: position in the design (grid order, then sample order)
    id: str  #: stable: a hash of the resolved settings
    varied: dict[str, Any]  #: the varied settings' values, by name
    opts: dict[str, Any]  #: everything the worker needs, as ``solve``'s merged options
    grid_index: tuple[int, ...]  #: position along each grid axis
    sample_index: int | None  #: row of the Latin hypercube, None without [sample]


@lru_cache(maxsize=256)
def _load_track(name: str, params: tuple[tuple[str, float], ...]) -> tracks.Track:
    return tracks.load(name, dict(params))


def track_of(opts: dict[str, Any]) -> tracks.Track:
    """The track of a point's options, loaded once per process for all points that share it."""
    overrides = tuple(sorted(param_overrides(opts.get("param")).items()))
    try:
        return _load_track(opts.get("track") or tracks.DEFAULT_TRACK, overrides)
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc)) from exc


def settings_of(opts: dict[str, Any]) -> OcpSettings:
    """The OcpSettings of a point's options (``solve``'s own conversion and checks)."""
    return settings_from(opts, track=track_of(opts))


def sample_rows(sweep: Sweep) -> list[dict[str, float]]:
    """The Latin hypercube's points, scaled to the ranges (the same for the same seed)."""
    if sweep.sample is None:
        return []
    from scipy.stats import qmc  # 1 s to import: only for sweeps that sample

    names = [name for name, _, _ in sweep.sample.ranges]
    unit = qmc.LatinHypercube(d=len(names), rng=sweep.sample.seed).random(sweep.sample.n)
    lows = [lo for _, lo, _ in sweep.sample.ranges]
    highs = [hi for _, _, hi in sweep.sample.ranges]
    scaled = qmc.scale(unit, lows, highs)
    return [dict(zip(names, map(float, row), strict=True)) for row in scaled]


def _apply(opts: dict[str, Any], name: str, value: Any) -> None:
    if name.startswith("param."):
        opts["param"] = {**opts.get("param", {}), name.removeprefix("param."): value}
    else:
        opts[name] = value


def _elements(opts: dict[str, Any], elements: dict[str, Any]) -> dict[str, Any]:
    """Options with single elements set (``l_bounds[1]``), the rest of each list being the
    base's, else what the track's defaults resolve to (x0 last: its default follows l)."""
    out = dict(opts)
    for keys in ([n for n in elements if not n.startswith("x0[")], [n for n in elements if
                                                                   n.startswith("x0[")]):
        if not keys:
            continue
        settings = settings_of(out)
        for name in keys:
            key, i = ELEMENT.match(name).groups()  # type: ignore[union-attr]
            resolved = settings.initial_state if key == "x0" else getattr(settings, key)
            values = list(out.get(key) or resolved)
            values[int(i)] = elements[name]
            out[key] = values
    return out


def point_id(settings: OcpSettings, opts: dict[str, Any]) -> str:
    """The stable id of a point: a hash of everything that defines its problem."""
    problem = {
        "settings": settings.as_dict(),
        "backend": opts.get("backend", "native"),
        "warm_start": opts.get("warm_start"),
    }
    return hashlib.sha256(json.dumps(problem, sort_keys=True).encode()).hexdigest()[:12]


def describe(varied: dict[str, Any]) -> str:
    """``m_r = 70, T = 1`` for messages."""
    return ", ".join(f"{k} = {v}" for k, v in varied.items()) or "the base point"


def resolve(sweep: Sweep, say: Say = None) -> list[Point]:
    """Every point, checked before anything runs; SweepError names the first bad one."""
    combos = list(itertools.product(*(range(len(a.values)) for a in sweep.grid)))
    rows: list[dict[str, float] | None] = [*sample_rows(sweep)] or [None]
    points: list[Point] = []
    seen: dict[str, Point] = {}
    warnings: dict[str, int] = {}
    for combo, (k, row) in itertools.product(combos, enumerate(rows)):
        varied = {a.name: a.values[i] for a, i in zip(sweep.grid, combo, strict=True)}
        varied.update(row or {})
        opts = dict(sweep.base)
        for name, value in varied.items():
            if not ELEMENT.match(name):
                _apply(opts, name, value)
        index = len(points)
        try:
            opts = _elements(opts, {n: v for n, v in varied.items() if ELEMENT.match(n)})
            settings = settings_of(opts)
        except InputError as exc:
            raise SweepError(f"{sweep.path}: point {index} ({describe(varied)}): {exc}") from exc
        checked = {**settings.params.as_dict(), "T": settings.T, "l_bounds": settings.l_bounds,
                   "u_bounds": settings.u_bounds}  # fmt: skip
        for warning in implausible(checked):
            warnings[warning] = warnings.get(warning, 0) + 1
        point = Point(index, point_id(settings, opts), varied, opts, combo,
                      None if row is None else k)  # fmt: skip
        if point.id in seen:
            other = seen[point.id]
            raise SweepError(
                f"{sweep.path}: points {other.index} ({describe(other.varied)}) and {index} "
                f"({describe(varied)}) are the same problem"
            )
        seen[point.id] = point
        points.append(point)
    if say:
        for warning, count in warnings.items():
            say(f"pumptrack: {warning} ({count} of {len(points)} points)")
    return points

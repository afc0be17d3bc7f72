"""Tracks as data: the built-in tracks, track files, and :func:`load` to get a ridable Track.

``load("paper")`` (a built-in name) or ``load("my_track.toml")`` (a file) returns a
:class:`~pumptrack.tracks.track.Track`; ``params={"R": 4.0}`` overrides the file's parameters.
``python -m pumptrack.tracks list | show NAME`` lists and describes them.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from functools import cache
from pathlib import Path

from pumptrack.sources import BUILTIN_TRACKS, load_module
from pumptrack.tracks import build, fourier
from pumptrack.tracks.expressions import evaluate
from pumptrack.tracks.spec import TrackError, TrackSpec, read
from pumptrack.tracks.track import FOURIER_SYMBOL, Track, check_jet, closed_form_jet, fourier_jet

DEFAULT_TRACK = "paper"

__all__ = ["DEFAULT_TRACK", "Track", "TrackError", "builtin_names", "default", "load", "spec_of"]


def builtin_names() -> list[str]:
    """Names of the built-in tracks."""
    return sorted(p.stem for p in BUILTIN_TRACKS.glob("*.toml"))


def spec_of(name_or_path: str) -> TrackSpec:
    """The spec of a built-in track name or a track file path (re-read when the file changes)."""
    if name_or_path in builtin_names():
        return _read_cached(BUILTIN_TRACKS / f"{name_or_path}.toml", f"builtin:{name_or_path}", 0)
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        raise TrackError(
            f"unknown track '{name_or_path}' (built-in: {', '.join(builtin_names())}; "
            "or give a .toml file)"
        )
    try:
        stat = path.stat()
        version = hash((stat.st_mtime_ns, stat.st_size, stat.st_ino))
    except OSError:
        version = 0  # read() says why it cannot read the file
    return _read_cached(path, str(path), version)


@cache
def _read_cached(path: Path, source: str, version: int) -> TrackSpec:
    """read(), once per file version (a samples file is read again with its track file)."""
    return read(path, source)


@cache
def default() -> Track:
    """The default track (the paper's), loaded once per process."""
    return load(DEFAULT_TRACK)


def _values(spec: TrackSpec, params: Mapping[str, float] | None) -> dict[str, float]:
    values = dict(spec.parameters)
    for name, value in (params or {}).items():
        if name not in values:
            known = ", ".join(values) or "none"
            raise TrackError(f"{spec.source}: no parameter '{name}' (parameters: {known})")
        if (
            isinstance(value, bool)
            or not isinstance(value, (int, float))
            or not math.isfinite(value)
        ):
            raise TrackError(
                f"{spec.source}: parameter {name} must be a finite number, got {value!r}"
            )
        values[name] = float(value)
    return values


def _extent(spec: TrackSpec, values: dict[str, float]) -> float:
    key = "lap" if spec.closed else "length"
    value = evaluate(spec.extent, values, spec.where(key))
    if not (math.isfinite(value) and value > 0):
        raise TrackError(f"{spec.where(key)}: must be positive and finite, got {value!r}")
    return value


def load(
    name_or_path: str = DEFAULT_TRACK,
    params: Mapping[str, float] | None = None,
    say: Callable[[str], None] | None = None,
) -> Track:
    """A ridable track: checked with these parameter values, its jet code ready."""
    spec = spec_of(str(name_or_path))
    values = _values(spec, params)
    extent = _extent(spec, values)
    ordered = tuple(values.items())
    if spec.geometry == "samples":
        assert spec.samples is not None
        samples = fourier.read_samples(spec.samples, spec.where("samples"))
        rider = spec.rider if isinstance(spec.rider, str) else "normal"
        data = tuple(fourier.fit(samples, extent, rider, spec.harmonics, spec.where("samples")))
        track = Track(
            spec, ordered, "sampled", data, FOURIER_SYMBOL, fourier_jet(data), None, extent
        )
        check_jet(track)
        return track
    code = build.builtin_code(spec) or build.cached_user_code(spec)
    if code is None:  # first use: check the expressions before deriving anything
        from pumptrack.tracks import symbolic  # lazy: SymPy, only to derive a new track's jet

        symbolic.check(spec, values)
        code = build.user_code(spec, say)
    module = load_module(code.python, f"pumptrack_jet_{code.ident}")
    q = tuple(values.values())
    jet = closed_form_jet(module, code.ident, q)
    track = Track(spec, ordered, "closed-form", q, f"pt_jet_{code.ident}", jet, code.extra, extent)
    check_jet(track)
    return track

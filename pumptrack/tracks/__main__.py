"""``python -m pumptrack.tracks list | show NAME|FILE | new KIND --out FILE.toml``: the built-in
tracks, one described, or a new track file written from a builder's numbers
(:mod:`pumptrack.tracks.templates`).

``show`` loads the track (checks its geometry, builds its jet on first use) and prints its keys,
its geometry measured by :mod:`pumptrack.tracks.features` (length along the line, height range,
steepest slope, each berm's radius, bank and turn, each roller's crest and height, the crest
spacings, in m and degrees), parameters with units, defaults with the start speed [m/s] and the
horizon, and the model a solve on it uses unless told (realistic or ideal, with the surface and
the rider's limits). Exit status 2 on a bad name or file, with one line saying why.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import NoReturn

from pumptrack import loss_presets, riders, tracks
from pumptrack.tracks import features, start
from pumptrack.tracks.arclength import arc_length
from pumptrack.tracks.spec import MODELS
from pumptrack.tracks.templates import TEMPLATES
from pumptrack.tracks.templates.checks import TemplateError


def _facts(track: tracks.Track) -> list[str]:
    """The geometry measured on the track (pumptrack.tracks.features), in a builder's terms."""
    g = features.measure(track)
    low, high = g.height_range_m
    lines = [
        f"path length over {'one lap' if track.closed else 'the length'}: {g.length_m:.3f} m",
        f"height: {low:.3f} to {high:.3f} m, steepest slope {g.steepest_slope_deg:.1f} degrees",
    ]
    for b in g.berms:
        lines += [
            f"{b.apex.label} at {b.apex.m:.2f} m (entry {b.entry.m:.2f} m, exit {b.exit.m:.2f} "
            f"m): turn {b.turn_deg:+.0f} degrees ({'left' if b.turn_deg > 0 else 'right'})",
            f"  radius {b.radius_m:.2f} m tightest, {b.apex_radius_m:.2f} m at the apex; "
            f"bank {b.bank_deg:.1f} degrees at the apex",
        ]
    if g.rollers:
        lines.append(f"rollers: {len(g.rollers)}, crest at [m along the line]: height [m]")
        lines += [f"  {r.crest.label} at {r.crest.m:.2f} m: {r.height_m:.3f} m" for r in g.rollers]
        spacings = g.spacings_m()
        if spacings:
            lines.append("crest spacings: " + ", ".join(f"{d:.2f}" for d in spacings) + " m")
    else:
        lines.append(f"rollers: none (no crest {features.MIN_PROMINENCE_M:g} m above its troughs)")
    return lines


def _start(track: tracks.Track) -> list[str]:
    """The [defaults]' start and horizon in a rider's terms: where, how fast along the line."""
    declared = track.defaults_raw()
    if "x0" not in declared and "v0" not in declared:
        return []
    l_bounds = declared.get("l_bounds", riders.rider(riders.DEFAULT).l_bounds)
    state = start.initial_state(track, l_bounds)
    s0, ds0 = state[:2]
    speed = abs(start.speed_along_line(track, state))
    where = float(arc_length(track, [s0]).metres(s0))
    lines = [f"start: {track.coordinate} = {s0:g} ({where:.2f} m along the line) at "
             f"{speed:.2f} m/s ({track.coordinate}' = {ds0:.4g})"]  # fmt: skip
    if "T" in declared:
        lines.append(f"horizon: T = {declared['T']:g} s ({speed * declared['T']:.1f} m at the "
                     "start speed)")  # fmt: skip
    return lines


def _model(track: tracks.Track) -> list[str]:
    """The model a solve on this track uses unless told (pumptrack.model_defaults)."""
    declared = track.defaults_raw()
    if declared.get("model", MODELS[0]) != MODELS[0]:
        return [f"model: {declared['model']} (the track file's; --rider or --surface ask for "
                "the realistic one): the ground may pull, no losses, no human limits"]  # fmt: skip
    surface = declared.get("surface", loss_presets.DEFAULT_SURFACE)
    where = "the track file's" if "surface" in declared else "the default"
    losses = loss_presets.PRESETS[surface]  # a surface the track file's reader checked
    r = riders.rider(riders.DEFAULT)
    return [
        f"model: {MODELS[0]} (--ideal for the paper's): the ground only pushes (N >= 0)",
        f"  surface: {surface} ({where}; --surface): grip mu = "
        f"{loss_presets.GRIP[surface]:g}, c_rr = {losses['c_rr']:g}, CdA = {losses['CdA']:g} m^2",
        f"  rider: {r.name} (--rider, --rider-file): {r.mass:g} kg, l {r.l_bounds[0]:.3f}-"
        f"{r.l_bounds[1]:.3f} m, l'' {r.u_bounds[0]:.1f} to {r.u_bounds[1]:.1f} m/s^2, "
        f"peak {r.peak_power:.0f} W, push {r.push_force:.0f} N to 0 at {r.push_speed:g} m/s, "
        f"pull {r.pull_force:.0f} N, CP {r.critical_power:.0f} W, W' {r.w_prime / 1000:g} kJ",
    ]


def show(name: str) -> str:
    """The description of one track."""
    track = tracks.load(name, say=lambda line: print(line, file=sys.stderr))
    spec = track.spec
    extent = f"lap = {track.extent:.6g}" if track.closed else f"length = {track.extent:.6g}"
    lines = [
        f"{spec.name}: {spec.description}",
        f"source: {spec.source} (spec hash {spec.digest[:12]})",
        f"kind: {track.kind}, geometry: {spec.geometry}, rider: {spec.rider}",
        f"coordinate: {spec.coordinate}, {'closed' if track.closed else 'open'}, {extent}",
        *_facts(track),
        "parameters:" if spec.parameters else "parameters: none",
    ]
    for key, value in track.parameters.items():
        unit = spec.units.get(key)
        lines.append(f"  {key} = {value:g}" + (f"  ({unit})" if unit else ""))
    if spec.defaults:
        lines.append("defaults:")
        lines += [f"  {k} = {v}" for k, v in spec.defaults.items()]
        lines += [f"  {line}" for line in _start(track)]
    return "\n".join([*lines, *_model(track)])


class _OneLineParser(argparse.ArgumentParser):
    """Refuses bad arguments in one line (TemplateError) instead of usage and a message."""

    def error(self, message: str) -> NoReturn:
        raise TemplateError(message)


def _new(args: argparse.Namespace) -> list[Path]:
    """Write a template's track file; the paths written."""
    out = Path(args.out)
    if out.suffix != ".toml" or not out.parent.is_dir():
        raise TemplateError(f"--out {args.out}: must be a .toml file in an existing folder")
    return TEMPLATES[args.kind].write(args, out)


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit status 0, or 2 on a bad track or template parameter."""
    p = _OneLineParser(prog="python -m pumptrack.tracks", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="the built-in tracks")
    one = sub.add_parser("show", help="describe a built-in track or a track file")
    one.add_argument("track", help="a built-in name or a .toml file")
    new = sub.add_parser("new", help="write a track file from a builder's numbers")
    kinds = new.add_subparsers(dest="kind", required=True)
    for name, template in TEMPLATES.items():
        kind = kinds.add_parser(name, help=template.HELP, description=template.__doc__)
        kind.add_argument("--out", required=True, help="the track file to write (.toml)")
        template.arguments(kind)
    try:
        args = p.parse_args(argv)
        if args.command == "list":
            for name in tracks.builtin_names():
                print(f"{name:12s} {tracks.spec_of(name).description}")
        elif args.command == "new":
            print("wrote " + ", ".join(str(path) for path in _new(args)))
        else:
            print(show(args.track))
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

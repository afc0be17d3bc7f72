"""``python -m pumptrack.simulate``: a roll-out on a track, with flight and landings (--jumps).

    python -m pumptrack.simulate --track NAME|FILE [--jumps] [--x0 ...] [--t-end T | --target S]
        [--u FILE.csv] --out DIR

u = 0 unless a control file is given. Writes trajectory.csv, summary.json and the ride figure
(PNG and SVG) to DIR and prints the phases and events. ``--scenario roller-benchmark`` takes the
follow-up's settings (track, masses, gravity, x0, target; the command line wins).
Exit status: 0 done, 2 bad input (one line on stderr, nothing run).
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from pumptrack import (
    __version__,
    hybrid_output,
    input_schedule,
    layout,
    provenance,
    result_files,
    tracks,
)
from pumptrack.cli_common import (
    InputError,
    OneLineParser,
    add_options,
    model_params,
    param_overrides,
)
from pumptrack.event_rollout import (
    FLIGHT,
    H_DEFAULT,
    T_MAX,
    HybridSettings,
    StartError,
    simulate,
    start_state,
)
from pumptrack.hybrid_model import HybridModel, flight_unsupported
from pumptrack.options import SIMULATE
from pumptrack.problem import FALLBACK
from pumptrack.scenarios.registry import SCENARIOS
from pumptrack.tracks import start


def parser() -> argparse.ArgumentParser:
    """The command line, built from the table of options (:mod:`pumptrack.options`); every
    option's help states its unit."""
    p = OneLineParser(prog="python -m pumptrack.simulate", description=__doc__.split("\n\n")[0])
    p.add_argument("--version", action="version", version=f"pumptrack {__version__}")
    add_options(p, SIMULATE, {"t_max": T_MAX, "h_default": H_DEFAULT})
    return p


def _resolve(args: argparse.Namespace) -> tuple[HybridModel, np.ndarray, HybridSettings, dict]:
    """Model, start, settings and the scenario's record from the arguments; InputError if bad."""
    scenario = SCENARIOS[args.scenario] if args.scenario else None
    # the scenario's values, then the command line's
    given = {**(scenario.options(SIMULATE) if scenario else {}),
             **{k: v for k, v in vars(args).items() if v is not None}}  # fmt: skip
    try:
        track = tracks.load(given.get("track", tracks.DEFAULT_TRACK), param_overrides(args.param))
        params = model_params(given)
        defaults = track.defaults_raw()
        x0 = start.initial_state(track, defaults.get("l_bounds", FALLBACK["l_bounds"]),
                                 given.get("x0"), given.get("v0"),
                                 (layout.N_STATE, layout.N_FLIGHT))  # fmt: skip
        xf, mode = start_state(x0)
        target = args.target
        if target is None and args.t_end is None:
            target = given.get("target")
        t_end = args.t_end
        if t_end is None and target is None:
            t_end = float(defaults.get("T", 5.0))
        e = given.get("e", 0.0)
        settings = HybridSettings(h=args.h if args.h is not None else H_DEFAULT, e=e,
                                  jumps=args.jumps, t_end=t_end, target=target)  # fmt: skip
    except StartError as exc:
        raise InputError(f"--x0: {exc}") from exc
    except ValueError as exc:  # TrackError, Params, HybridSettings
        raise InputError(str(exc)) from exc
    if target is not None and target <= xf[0]:
        raise InputError(f"--target {target} is not ahead of the start s = {xf[0]}")
    if args.jumps and (why := flight_unsupported(track)):
        raise InputError(f"--jumps: no flight on track '{track.name}': {why} (flight is "
                         "modelled on tracks in the x-z plane that run forward in x)")  # fmt: skip
    if mode == FLIGHT and not args.jumps:
        raise InputError("--x0: a start in the air (gap > 0 or gap' > 0) needs --jumps")
    record = {"scenario": scenario.record() if scenario else None}
    return HybridModel(track, params, args.backend), np.array(x0, dtype=float), settings, record


def _report(run, summary: dict, coordinate: str) -> str:
    """The terminal's account of the run: the phases, the target, the metres along the line."""
    lines = []
    for p in summary["phases"]:
        lines.append(f"{p['mode']:<7} t = {p['t0']:.6f} .. {p['t1']:.6f} s, {coordinate} = "
                     f"{p['s0']:.4f} .. {p['s1']:.4f} ({p['s0_m']:.2f} .. {p['s1_m']:.2f} m "
                     "along the line)")  # fmt: skip
    if summary["time_to_target"] is not None:
        lines.append(f"time to {coordinate} = {summary['settings']['target']:.6g} "
                     f"({summary['target_m']:.2f} m): "
                     f"{summary['time_to_target']:.9f} s")  # fmt: skip
    lines.append(f"from {summary['v0_m_s']:.3f} m/s, {summary['distance_m']:.2f} m along the line "
                 f"to {summary['speed_final']:.3f} m/s")  # fmt: skip
    lines.append(
        f"stopped: {run.end} at t = {summary['t_final']:.6f} s; {len(run.events)} events, "
        f"{summary['energy']['lost_at_landings_J']:.3f} J lost at landings"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Entry point; see the module docstring for the exit status."""
    start = time.perf_counter()
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        args = parser().parse_args(argv)
        model, x0, settings, record = _resolve(args)
        try:
            schedule = (
                input_schedule.read(args.u) if args.u else input_schedule.InputSchedule.zero()
            )
        except input_schedule.InputFileError as exc:
            raise InputError(str(exc)) from exc
        try:
            args.out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise InputError(f"cannot create output folder {args.out}: {exc}") from exc
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    say = (lambda _: None) if args.quiet else (lambda line: print(line, flush=True))
    how = "with jumps" if settings.jumps else "on the ground"
    say(
        f"pumptrack: rolling out on {model.track.name} ({how}, {model.backend} backend, "
        f"h = {settings.h:g} s, e = {settings.e:g})"
    )
    run = simulate(model, x0, schedule, settings, say)
    tab = hybrid_output.table(model, run)
    extra = {**record, "x0": x0.tolist(), "u_source": schedule.source,
             "provenance": provenance.record(model.track.spec.digest, argv,
                                             module="pumptrack.simulate")}  # fmt: skip
    summary = hybrid_output.summarize(model, run, tab, settings, extra)
    hybrid_output.write_trajectory(args.out / "trajectory.csv", model, run, tab)
    result_files.write_summary(args.out / "summary.json", summary)
    written = ["trajectory.csv", "summary.json"]
    if args.figures:
        # lazy: matplotlib (0.5 s to import), only for a run with figures
        from pumptrack import ride_figures

        written += ride_figures.write(args.out, model, run, tab)
    print(_report(run, summary, model.track.coordinate))
    print(f"wrote {', '.join(written)} to {args.out}/ in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())

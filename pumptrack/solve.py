"""``python -m pumptrack.solve``: optimal pumping on a track from the command line.

Solves the OCP on ``--track`` (default: the paper's, with its Section III settings; any other
track's defaults come from its file), runs the passive comparison, writes trajectory.csv,
summary.json, ride.html (the 3-D viewer), report.md and the figures to --out (with
``--animate``, ride.mp4 or ride.gif too), and prints a short table.
Exit status: 0 solved, 1 IPOPT did not succeed (files still written, status recorded),
2 bad input (nothing solved), 3 periodic: no steady lap at the given losses (the answer, the
largest loss scale that holds one, in summary.json's ``periodic``; the files hold that lap),
130 interrupted (Ctrl-C or SIGTERM: the solver stops within an iteration, the files hold the
last iterate with the status ``interrupted``; ``--time-limit`` stops the same way, status
``time limit``, exit 1).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Callable
from pathlib import Path

from pumptrack import (
    __version__,
    guide_text,
    model_defaults,
    parallel,
    provenance,
    report_text,
    result_files,
    results,
    rideable,
    steady_summary,
    stop,
    tracks,
)
from pumptrack.cli_common import (
    OPTIONS,
    InputError,
    OneLineParser,
    add_options,
    model_params,
    param_overrides,
)
from pumptrack.config import ConfigError, implausible
from pumptrack.config import read as read_config
from pumptrack.evaluation import Evaluation
from pumptrack.guess import NoGuessError
from pumptrack.model_defaults import Model
from pumptrack.nlp import OcpResult, line_of
from pumptrack.options import SETTINGS, SOLVE
from pumptrack.passive import GROUND_RIDE
from pumptrack.pipeline import SOLVER_NAMES, solve_problem
from pumptrack.problem import OcpSettings
from pumptrack.scenario import Scenario
from pumptrack.scenarios.registry import SCENARIOS, for_track


def parser() -> argparse.ArgumentParser:
    """The command line, built from the table of options (:mod:`pumptrack.options`); every
    option's help states its unit."""
    p = OneLineParser(
        prog="python -m pumptrack.solve",
        description="Optimal pumping on a pump track (Golembiewski et al., Section III). "
        "Defaults reproduce the paper's problem; other tracks bring their own defaults.",
    )
    p.add_argument("--version", action="version", version=f"pumptrack {__version__}")
    # defaults None: a --config file and a scenario merge under the command line (options())
    add_options(p, SOLVE, {"tracks": ", ".join(tracks.builtin_names())}, defaults=False)
    return p


def options(argv: list[str] | None) -> dict:
    """Merge defaults, --config and the command line into one dict of settings."""
    args = vars(parser().parse_args(argv))
    try:
        config = read_config(args.pop("config")) if args.get("config") else {}
    except ConfigError as exc:
        raise InputError(str(exc)) from exc
    args.pop("config", None)
    merged = {o.key: o.default for o in OPTIONS if SOLVE in o.commands and o.default is not None}
    merged.update(config)
    scenario = args.get("scenario") or config.get("scenario")
    if scenario:
        merged.update(SCENARIOS[scenario].options(SOLVE))
    merged.update({k: v for k, v in args.items() if v is not None})
    return merged


#: Exit status of a periodic run that found no steady lap at the given losses and answers with
#: the largest loss scale that holds one (summary.json's periodic.max_loss_scale).
EXIT_NO_STEADY_LAP = 3
#: The options that set OcpSettings fields (the table's: key -> field, e.g. N -> intervals).
SETTING_KEYS = tuple(SETTINGS)


def settings_from(
    opts: dict, say: Callable[[str], None] | None = None, track: tracks.Track | None = None
) -> OcpSettings:
    """OcpSettings from merged options; InputError on anything invalid. ``track``: the track
    of ``opts`` already loaded (a sweep loads each track once for many points)."""
    return model_settings(opts, say, track)[0]


def model_settings(
    opts: dict, say: Callable[[str], None] | None = None, track: tracks.Track | None = None
) -> tuple[OcpSettings, Model]:
    """:func:`settings_from` and the model (realistic or ideal) whose values it filled in for
    the options not given (:mod:`pumptrack.model_defaults`)."""
    try:
        track = track or tracks.load(opts.get("track") or tracks.DEFAULT_TRACK,
                                     param_overrides(opts.get("param")), say)  # fmt: skip
        opts, model = model_defaults.apply(opts, track)
        params = model_params(opts)
        kwargs = {SETTINGS[k]: opts[k] for k in SETTING_KEYS if opts.get(k) is not None}
        if "laps" in kwargs and "objective" not in kwargs:
            kwargs["objective"] = "laps"
        if ("power" in kwargs or "lap_time" in kwargs) and "objective" not in kwargs:
            kwargs["objective"] = "periodic"
        return OcpSettings(params=params, track=track, rider=model.rider, **kwargs), model
    except (TypeError, ValueError) as exc:
        raise InputError(str(exc)) from exc


def _fmt(value: float | None, digits: int = 3) -> str:
    return "n/a" if value is None else f"{value:.{digits}f}"


def _rows(summary: dict) -> list[tuple[str, str]]:
    """The terminal table's rows (quantity, ours) on any track."""
    c = summary["coordinate"]
    rows = [("T [s]", _fmt(summary["T"])), (f"{c}(T)", _fmt(summary["s_T"]))]
    if summary["laps"] is not None:
        rows.append(("laps in T", _fmt(summary["laps"])))
    for k, lap in enumerate(summary["lap_times"] or [], start=1):
        rows.append((f"lap {k} [s]", _fmt(lap)))
    rows += [
        ("speed at t = 0 [m/s]", _fmt(summary["speed_0"])),
        ("speed at t = T [m/s]", _fmt(summary["speed_T"])),
        ("mean speed [m/s]", _fmt(summary["mean_speed"])),
        ("mean positive link power [W]", _fmt(summary["mean_power_W"], 0)),
    ]
    periodic = summary.get("periodic")
    if periodic is not None:
        rows += [
            ("steady lap: power budget [W]", _fmt(periodic["power_W"], 1))
            if periodic["mode"] == "power"
            else ("steady lap: lap time [s]", _fmt(periodic["lap_time_s"])),
            ("entry speed [m/s]", _fmt(periodic["entry_speed_m_s"])),
            ("loss scale solved", _fmt(periodic["loss_scale"], 4)),
        ]
        for label, run in periodic["coasting"].items():
            rows.append((f"coasting {label}: laps in T", _fmt(run["laps_in_T"])))
            rows.append((f"coasting {label}: speed at T [m/s]", _fmt(run["speed_at_T_m_s"])))
    for label, run in summary["passive"].items():
        name = results.passive_label(label, run)
        rows.append((f"passive {name} to {c}(T) [s]", _fmt(run["compared_time"])))
    rows += [
        ("Delta t vs best passive [s]", _fmt(summary["delta_t"])),
        ("time reduction vs best passive [%]", _fmt(summary["lap_time_reduction_percent"], 2)),
    ]
    return rows


def table(summary: dict, scenarios: tuple[Scenario, ...] = ()) -> str:
    """The terminal table: ours, with a scenario's figures beside where it has a table (the
    paper's on its track)."""
    rows = next((r for sc in scenarios if (r := sc.table_rows(summary)) is not None), None)
    if rows is not None:
        width = max(len(r[0]) for r in rows)
        lines = [f"{'quantity':<{width}}  {'paper':>8}  {'ours':>8}"]
        lines += [f"{a:<{width}}  {b:>8}  {c:>8}" for a, b, c in rows]
    else:
        generic = _rows(summary)
        width = max(len(r[0]) for r in generic)
        lines = [f"track {summary['track']['name']}", f"{'quantity':<{width}}  {'ours':>8}"]
        lines += [f"{a:<{width}}  {b:>8}" for a, b in generic]
    lines.append(along_line(summary))
    if summary.get("line", {}).get("mode") == "free":
        lines.append(report_text.free_line_sentence(summary))
    if summary["lap_time_reduction_note"]:
        lines.append(f"no time reduction: {summary['lap_time_reduction_note']}")
    lines.append(
        f"{SOLVER_NAMES[summary['solver']]} {summary['ipopt_status']} in "
        f"{summary['ipopt_iterations']} iterations, "
        f"{summary['solve_seconds']:.2f} s ({summary['backend']} backend), objective "
        f"{summary['objective']:.4f}, best passive: {summary['passive_best']}"
    )
    return "\n".join(lines)


def along_line(summary: dict) -> str:
    """The run in metres along the line, as the terminal says it (summary.json's metre forms)."""
    c = summary["coordinate"]
    lap = f", one lap {summary['lap_m']:.2f} m" if summary["lap_m"] is not None else ""
    return (
        f"along the line: {summary['distance_m']:.2f} m in {summary['T']:.3f} s from "
        f"{summary['settings']['v0_m_s']:.2f} m/s, to {c}(T) = {summary['s_T']:.4g} at "
        f"{summary['s_T_m']:.2f} m from {c} = 0{lap}"
    )


def coast_line(flight: dict) -> str:
    """A passive run with flight, as the terminal says it."""
    if not flight["reached"]:
        return f"does not reach the target ({flight['end']})"
    lost = flight["landing_loss_J"]
    joules = f"{lost:.0f} J" if lost >= 0.5 else "under 1 J"  # not "-0": a roundoff's sign
    landings = f", {joules} lost landing" if flight["flights"] else ""
    n = flight["flights"]
    return f"{flight['time_to_target']:.3f} s to the target, {n} flight{'s' * (n != 1)}{landings}"


def verdicts(summary: dict) -> str:
    """The terminal's last lines: the model, and whether the optimum and the best passive run
    can be ridden (summary.json's rideable)."""
    judged = summary["rideable"]["judged_against"]
    model = summary.get("model") or {"name": "ideal"}
    if model["name"] == "ideal":
        head = f"model: ideal (judged against the {judged['rider']} rider on {judged['surface']})"
    else:
        head = f"model: realistic (the {model['rider']} rider on {model['surface']})"
    lines = [head]
    best = summary.get("passive_best") or next(iter(summary["passive"]), None)
    if best is not None:
        run = summary["passive"][best]
        flight = run.get("with_flight")
        held = " held on the ground" if flight is not None else ""
        lines.append(f"passive {best}{held}: {rideable.line(run['rideable'])}")
        if flight is not None:
            used = " (compared)" if run["compared_ride"] != GROUND_RIDE else ""
            lines.append(
                f"passive {best} flying where the ground would pull{used}: {coast_line(flight)}"
            )
    lines.append(rideable.line(summary["rideable"]))
    return "\n".join(lines)


def run(opts: dict, settings: OcpSettings) -> int:
    """Solve, compare, write the files; the exit status."""
    checked = {**settings.params.as_dict(), "l_bounds": settings.l_bounds,
               "u_bounds": settings.u_bounds, "v0": settings.v0}  # fmt: skip
    if not settings.free_time:
        checked["T"] = settings.T
    for warning in implausible(checked):
        print(f"pumptrack: {warning}", file=sys.stderr)
    out = Path(opts["out"])
    guess = None
    if opts.get("warm_start"):
        try:
            guess, notice = results.warm_start(Path(opts["warm_start"]), settings)
        except ValueError as exc:
            raise InputError(f"warm start: {exc}") from exc
        if notice:
            print(f"pumptrack: {notice}", file=sys.stderr)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {out}: {exc}") from exc
    say = (lambda _: None) if opts["quiet"] else (lambda line: print(line, flush=True))
    scenarios = for_track(settings.track)
    progress = None if opts["quiet"] else say
    try:
        solved = solve_problem(settings, opts["backend"], guess, say, progress, None, scenarios)
    except NoGuessError as exc:
        raise InputError(str(exc)) from exc
    result, outcome, runs = solved.result, solved.outcome, solved.runs
    evaluation, summary = solved.evaluation, solved.summary
    if result.fallback_from:
        print(f"pumptrack: fatrop did not succeed ({result.fallback_from}); the result is "
              "IPOPT's, from the same guess (--solver chooses)", file=sys.stderr)  # fmt: skip
    summary["provenance"] = provenance.record(settings.track.spec.digest, opts.get("argv"))
    summary["model"] = opts.get("model")
    results.write_trajectory(out / "trajectory.csv", result, evaluation.optimum)
    results.write_warm_start(out / results.WARM_START_FILE, result)
    solved.guide.write_csv(out / "guide.csv")
    result_files.write_summary(out / "summary.json", summary)
    written = ["trajectory.csv", "guide.csv", "summary.json", results.WARM_START_FILE]
    if result.success:
        written += _views(out, opts, result, evaluation, say)
    if opts["figures"] and result.success:
        written += _figures_and_report(out, opts, result, runs, summary, evaluation, scenarios, say)
    print(table(summary, scenarios))
    print(f"wrote {', '.join(written)} to {out}/")
    print(guide_text.line(summary))
    print(verdicts(summary))
    if outcome is not None and result.success and not outcome.exists:
        print(f"answer: {steady_summary.answer(summary['periodic'])}")
        return EXIT_NO_STEADY_LAP
    if not result.success:
        print(
            f"error: {SOLVER_NAMES[result.settings.solver]} did not succeed ({result.status}); "
            "the files hold the last iterate and are not a result",
            file=sys.stderr,
        )
        return 1
    return 0


def _views(out: Path, opts: dict, result: OcpResult, evaluation: Evaluation, say):
    """ride.html, and the animation if asked for."""
    # lazy: the viewer reads plotly's bundle; a run without it does not import it
    from pumptrack import view

    say("pumptrack: writing ride.html (3-D viewer) ...")
    animations = [opts["animate"]] if opts.get("animate") else []
    try:
        limits = rideable.marks(evaluation.optimum, result.settings)
        return view.write(out, result.trajectory(), result.settings.track, evaluation.optimum,
                          result.backend, animations, say, limits,
                          line_of(result.settings))  # fmt: skip
    except RuntimeError as exc:  # e.g. the plotly package missing: the results stand
        print(f"pumptrack: ride.html not written: {exc}", file=sys.stderr)
        return []


def _figures_and_report(
    out: Path, opts: dict, result: OcpResult, runs, summary: dict,
    evaluation: Evaluation, scenarios: tuple[Scenario, ...], say,
) -> list[str]:  # fmt: skip
    """Figures and report.md."""
    # lazy: these modules import matplotlib (0.5 s), which a run without figures does not need
    from pumptrack import figures, report_text

    formats = ("png", "svg") if opts.get("svg") else ("png",)
    processes = parallel.workers()
    say(figures.announcement(len(figures.figures_for(scenarios)), formats, processes))
    names = figures.write_all(out, result, runs, evaluation, formats, processes, scenarios)
    say("pumptrack: writing report.md ...")
    report_text.write(out, summary, names, scenarios)
    return [*names, "report.md"]


def main(argv: list[str] | None = None) -> int:
    """Entry point; see the module docstring for the exit status."""
    start = time.perf_counter()
    try:
        opts = options(argv)
        opts["argv"] = list(sys.argv[1:] if argv is None else argv)
        if opts.get("jumps"):
            # lazy: the jump stack's modules are imported only for a run with jumps
            from pumptrack import solve_jumps

            solve_jumps.check_options(opts)
        limit = opts.get("time_limit")
        if limit is not None and not limit > 0:
            raise InputError(f"--time-limit must be positive [s], got {limit:g}")
        with stop.stoppable(limit) as request:
            settings, model = model_settings(opts, None if opts["quiet"] else print)
            opts["model"] = model.as_dict()
            status = solve_jumps.run(opts, settings) if opts.get("jumps") else run(opts, settings)
            if request.reason == stop.INTERRUPTED:
                print("pumptrack: interrupted; the files hold the last iterate", file=sys.stderr)
                status = stop.EXIT_INTERRUPTED
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if not opts["quiet"]:
        print(f"pumptrack: done in {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())

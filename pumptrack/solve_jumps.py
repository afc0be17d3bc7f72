"""``python -m pumptrack.solve ... --objective min-time --jumps``: minimum time with flight.

Solves :func:`pumptrack.jump_search.solve_with_jumps`, compares with the ground-only
optima of :mod:`pumptrack.ocp` on the same target (the ground held down, N >= 0: what
``--no-lift-off`` solves; and the ground allowed to pull: plain min-time), and writes to --out:
trajectory.csv (the hybrid columns with ``phase``; replays through ``pumptrack.simulate --u``),
summary.json (simulate's ``phases``/``events``, T, the sequences tried, the replay's agreement,
the comparisons), ride.html (the viewer), rides.png/.svg (passive and optimal rides, flights
marked) and report.md.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from pumptrack import guide, guide_text, hybrid_output, ocp, provenance, result_files
from pumptrack.cli_common import InputError
from pumptrack.event_rollout import H_DEFAULT, HybridRun, HybridSettings
from pumptrack.hybrid_model import HybridModel, flight_unsupported
from pumptrack.jump_search import JumpSolution, replay, solve_with_jumps
from pumptrack.nlp import OcpResult
from pumptrack.problem import OcpSettings

#: Options a solve with jumps does not take, and why.
REFUSED = {
    "warm_start": "--warm-start is not supported with --jumps",
    "animate": "--animate is not supported with --jumps",
    "laps": "--jumps solves min-time to a target, not laps",
}


def check_options(opts: dict) -> None:
    """InputError (one line) for options a solve with jumps does not support."""
    if opts.get("objective") != "min-time":
        raise InputError(
            f"--jumps needs --objective min-time (got {opts.get('objective') or 'distance'})"
        )
    for key, why in REFUSED.items():
        if opts.get(key) is not None:
            raise InputError(why)
    if opts.get("line", "fixed") != "fixed":
        raise InputError("--jumps rides the track file's line: --line free has no flight yet")
    if opts.get("solver") == "fatrop":
        raise InputError("--jumps is solved with IPOPT: fatrop's stages need one state size")
    if opts.get("hessian", "exact") != "exact":
        raise InputError("--jumps uses the exact Hessian")


def check(settings: OcpSettings) -> None:
    """InputError (one line) when the track has no flight model."""
    if why := flight_unsupported(settings.track):
        raise InputError(f"--jumps: no flight on track '{settings.track.name}': {why}")


def _event_gap(a: HybridRun, b: HybridRun) -> float | None:
    """Largest difference of the event times of two runs [s] (None: different events)."""
    if [e.kind for e in a.events] != [e.kind for e in b.events]:
        return None
    return max((abs(x.t - y.t) for x, y in zip(a.events, b.events, strict=True)), default=0.0)


def _agreement(run: HybridRun, again: HybridRun, h: float) -> dict:
    """A replay's phases and events, and how far its time and events are from the run's."""
    gap = None
    if again.time_to_target is not None and run.time_to_target is not None:
        gap = abs(again.time_to_target - run.time_to_target)
    return {**_ride(again), "h": h, "time_difference_s": gap,
            "event_time_difference_s": _event_gap(run, again)}  # fmt: skip


def _ride(run: HybridRun) -> dict:
    return {"time_to_target": run.time_to_target,
            "phases": [p.as_dict() for p in run.phases],
            "events": [e.as_dict() for e in run.events]}  # fmt: skip


def _candidate(c: JumpSolution) -> dict:
    r = c.result
    return {"start": c.start, "T": r.T, "consistent": c.consistent, "status": r.status,
            "phase_durations": [ph.T for ph in r.phases],
            "rounds": [x.as_dict() for x in c.rounds], **_ride(c.run)}  # fmt: skip


def _ground_only(settings: OcpSettings, backend: str, held: OcpResult | None) -> dict:
    """The ground-only min-time optima on the same target: held down (N >= 0; the jump
    search's own, ``held``, when it has one) and pulling."""
    ground = settings.with_(solver="ipopt")
    down = held or ocp.solve(ground.with_(min_normal_force=0.0), backend)
    pulls = ocp.solve(ground.with_(min_normal_force=None), backend)
    return {name: {"T": res.T if res.success else None, "status": res.status,
                   "iterations": res.iterations, "solve_seconds": res.solve_seconds}
            for name, res in (("no_lift_off", down), ("ground_pulls", pulls))}  # fmt: skip


def summarize(model: HybridModel, sol: JumpSolution, settings: OcpSettings,
              ground: dict, argv: list[str] | None) -> dict:  # fmt: skip
    """summary.json of a solve with jumps."""
    r = sol.result
    fine_h = min(H_DEFAULT, min(p.T / p.u.size for p in r.phases) / 2)
    fine = replay(model, r, settings, h=fine_h)
    tab = hybrid_output.table(model, sol.run)
    hs = HybridSettings(h=max(p.T / p.u.size for p in r.phases), e=0.0, target=settings.target)
    extra = {
        "objective_kind": "min-time",
        "jumps": True,
        "T": r.T,
        "ocp": {
            "status": r.status,
            "success": r.success,
            "iterations": r.iterations,
            "iterations_all_rounds": sum(x.iterations for c in sol.candidates for x in c.rounds),
            "solve_seconds": r.solve_seconds,
            "build_seconds": r.build_seconds,
            "solve_seconds_all": sum(x.solve_seconds for c in sol.candidates for x in c.rounds),
            "max_defect": r.max_defect,
            "min_normal_force_N": r.min_normal_force,
            "max_path_violation": r.max_path_violation,
            "min_gap_m": None if r.min_gap == float("inf") else r.min_gap,
            "lift_off_normal_N": r.lift_off_normal,
            "intervals": list(r.plan.intervals),
            "phase_durations": [ph.T for ph in r.phases],
            "start": sol.start,
            "consistent": sol.consistent,
        },  # fmt: skip
        "limits": {
            "min_normal_force_N": settings.min_normal_force,
            "grip": settings.grip,
            "max_power_W": settings.max_power,
            "push_force_N": settings.limits.push_force,
            "push_speed_m_s": settings.limits.push_speed,
            "pull_force_N": settings.limits.pull_force,
            "critical_power_W": settings.limits.critical_power,
            "w_prime_J": settings.limits.w_prime,
        },
        #: the least W' left over the ride [J], the NLP's state (None: not a state)
        "w_prime_min_J": r.min_balance,
        "link_power_max_W": float(np.max(tab.power_link)),
        "sequences": [_candidate(c) for c in sol.candidates],
        "replay": _agreement(sol.run, sol.replay, hs.h),
        "replay_fine": _agreement(sol.run, fine, fine_h),
        "passive": _ride(sol.passive),
        "ground_only": ground,
        "settings_ocp": settings.as_dict(),
        "provenance": provenance.record(settings.track.spec.digest, argv),
    }
    return hybrid_output.summarize(model, sol.run, tab, hs, extra)


def table(summary: dict) -> str:
    """The terminal lines."""
    o, g = summary["ocp"], summary["ground_only"]
    lines = [f"{p['mode']:<7} t = {p['t0']:.6f} .. {p['t1']:.6f} s, {summary['coordinate']} = "
             f"{p['s0']:.4f} .. {p['s1']:.4f}" for p in summary["phases"]]  # fmt: skip
    lines += [
        f"minimal time with flight allowed: T = {summary['T']:.6f} s ({len(summary['events'])} "
        f"events; from the {o['start']} start)",
        *(
            f"  from the {c['start']} start: T = {c['T']:.6f} s, "
            f"{sum(1 for p in c['phases'] if p['mode'] == 'flight')} flights, "
            f"{'consistent' if c['consistent'] else 'NOT consistent'}"
            for c in summary["sequences"]
        ),
        f"passive: {summary['passive']['time_to_target']:.6f} s; ground only, held down: "
        f"{_ground(g['no_lift_off'])}; ground pulling: {_ground(g['ground_pulls'])}",
        "replay through the simulator: T differs by "
        f"{_t(summary['replay']['time_difference_s'], '.2e', 'n/a (no arrival)')}",
        f"IPOPT {o['status']} in {o['iterations']} iterations, {o['solve_seconds']:.2f} s "
        f"({o['iterations_all_rounds']} iterations, {o['solve_seconds_all']:.2f} s over all "
        "sequences)",
    ]
    return "\n".join(lines)


def _t(v: float | None, form: str, missing: str) -> str:
    return missing if v is None else f"{v:{form}} s"


def _ground(optimum: dict) -> str:
    """A ground-only optimum's T, or the solver's status where it has none (e.g. interrupted)."""
    return _t(optimum["T"], ".6f", f"none ({optimum['status']})")


def report(summary: dict, figures: list[str]) -> str:
    """report.md: the terminal lines and the ride_figures."""
    rides = [n for n in figures if n.endswith(".png") and n != "guide.png"]
    images = "".join(f"\n![{name}]({name})\n" for name in rides)
    head = f"# Minimum time with jumps\n\n```\n{table(summary)}\n```\n{images}"
    return f"{head}\n## The pumping guide\n\n{guide_text.section(summary, figures, _embed)}\n"


def _embed(stem: str, names: list[str]) -> str:
    """The guide figure's embed in report.md (when drawn)."""
    return f"![{stem}]({stem}.png)" if f"{stem}.png" in names else "*(guide figure not drawn)*"


def _viewer(out: Path, model: HybridModel, sol: JumpSolution, settings: OcpSettings) -> list[str]:
    """ride.html of the optimum, its limits marked as judged for the settings' rider (skipped
    with a line when the viewer cannot be written)."""
    # lazy: the viewer reads plotly's bundle, only when a ride is written
    from pumptrack.view import hybrid as hybrid_view

    try:
        tab = hybrid_output.table(model, sol.run)
        return hybrid_view.write(out, model, sol.run, tab, settings)
    except RuntimeError as exc:  # e.g. the plotly package missing: the results stand
        print(f"pumptrack: ride.html not written: {exc}", file=sys.stderr)
        return []


def run(opts: dict, settings: OcpSettings) -> int:
    """Solve with jumps, compare, write the files; the exit status (0 solved, 1 not)."""
    check(settings)
    out = Path(opts["out"])
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder {out}: {exc}") from exc
    say = (lambda _: None) if opts["quiet"] else (lambda line: print(line, flush=True))
    start = time.perf_counter()
    try:
        sol = solve_with_jumps(settings, opts["backend"], say, None if opts["quiet"] else say)
    except ValueError as exc:
        raise InputError(str(exc)) from exc
    model = HybridModel(settings.track, settings.params, opts["backend"])
    say("pumptrack: the ground-only optima on the same target ...")
    summary = summarize(model, sol, settings, _ground_only(settings, opts["backend"], sol.held),
                        opts.get("argv"))  # fmt: skip
    summary["wall_seconds"] = time.perf_counter() - start
    tab = hybrid_output.table(model, sol.run)
    pumping = guide.of_hybrid(settings.track, sol.run, tab)
    summary["guide"] = pumping.as_dict()
    hybrid_output.write_trajectory(out / "trajectory.csv", model, sol.run, tab)
    pumping.write_csv(out / "guide.csv")
    result_files.write_summary(out / "summary.json", summary)
    written = ["trajectory.csv", "guide.csv", "summary.json"]
    written += _viewer(out, model, sol, settings)
    if opts["figures"]:
        # lazy: matplotlib (0.5 s to import), only for a run with figures
        from pumptrack import ride_figures

        rides = [("passive", sol.passive)]
        rides += [(f"optimum, {len(c.run.events) // 2} flight(s) (from the {c.start} start)",
                   c.run) for c in sol.candidates if c.result.success]  # fmt: skip
        names = ride_figures.write_rides(
            out, model, [(n, r, hybrid_output.table(model, r)) for n, r in rides]
        )
        names += ride_figures.write_guide(out, pumping, sol.run, tab, settings.l_bounds)
        (out / "report.md").write_text(report(summary, names), encoding="utf-8")
        written += [*names, "report.md"]
    print(table(summary))
    print(f"wrote {', '.join(written)} to {out}/")
    print(guide_text.line(summary))
    if not (sol.result.success and sol.consistent):
        print("error: no consistent optimum (see summary.json, sequences)", file=sys.stderr)
        return 1
    return 0

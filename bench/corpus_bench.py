"""Benchmark 12: every objective on the track corpus (tests/data/corpus.py), realistic and ideal.

For each corpus track and each objective that applies to it (:data:`OBJECTIVES`: distance and
min-time everywhere, laps and periodic on the loops, min-time with jumps on the planar
straights) ``python -m pumptrack.solve`` runs in this process, once with the realistic defaults
and once ``--ideal`` (periodic has no ideal: a steady lap needs losses), each into its own
folder with ``--quiet --no-figures``. A run is judged from its exit status and summary.json
(:func:`outcome`): **solved** when the solve exited 0, the solver converged and the result
replays: its defects at most :data:`DEFECT_TOL`, its path constraints held to
:data:`PATH_TOL` and, with the realistic model, its rideable verdict yes; an **answer** when it
exited 1 or 3 with summary.json holding the solver's status (a clear "no"); **flagged**
otherwise: a traceback, a bad-input exit, a missing status, or exit 0 on a result that does not
replay (a silent wrong answer). The ratio is the realistic figure over the ideal one: the
distance ridden in T (distance) or the time T (the others). ``--quick`` solves the first track's
distance problem over the plan's short horizon.
"""

from __future__ import annotations

import contextlib
import io
import json
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from bench.plan import Plan
from pumptrack import solve
from tests.data.corpus import CorpusTrack, write_corpus

#: The largest continuity defect of a replaying result (the tests' bar on every solve).
DEFECT_TOL = 1e-8
#: The largest path-constraint violation of a replaying result (limits held) [their units].
PATH_TOL = 1e-6
#: The issue's bar: the realistic runs solved on the whole corpus [%].
SOLVED_GOAL_PERCENT = 97.0
#: The exit statuses of a clear answer that is no optimum: 1 (the solver did not succeed, the
#: files hold its status) and 3 (periodic: no steady lap at the losses).
ANSWER_EXITS = (1, 3)
#: The models each objective runs with, and their solve arguments.
MODELS = {"realistic": (), "ideal": ("--ideal",)}
#: A run's verdicts (:func:`outcome`).
VERDICTS = ("solved", "answer", "flagged")


@dataclass(frozen=True)
class Objective:
    """One objective of the corpus runs: its solve arguments and the tracks it applies to."""

    args: tuple[str, ...]
    applies: Callable[[CorpusTrack], bool]
    figure: str  #: summary.json's key of the figure compared with the ideal
    ideal: bool = True  #: whether an ideal run exists to compare with


OBJECTIVES: dict[str, Objective] = {
    "distance": Objective(("--objective", "distance"), lambda t: True, "distance_m"),
    "min-time": Objective(("--objective", "min-time"), lambda t: True, "T"),
    "laps": Objective(("--laps", "2"), lambda t: t.closed, "T"),
    "periodic": Objective(("--power", "300"), lambda t: t.closed, "T", ideal=False),
    "jumps": Objective(("--objective", "min-time", "--jumps"), lambda t: t.planar, "T"),
}


def _ocp(summary: dict) -> dict:
    """The solver's account in either summary.json (a solve with jumps nests it in ``ocp``)."""
    if "ocp" in summary:
        o = summary["ocp"]
        converged = bool(o["success"] and o["consistent"])
        return {"solver_status": o["status"], "converged": converged,
                "iterations": o["iterations"], "solve_seconds": o["solve_seconds"],
                "max_defect": o["max_defect"], "max_path_violation": o["max_path_violation"],
                "rideable": None}  # fmt: skip
    return {"solver_status": summary["ipopt_status"], "converged": summary["ipopt_success"],
            "iterations": summary["ipopt_iterations"], "solve_seconds": summary["solve_seconds"],
            "max_defect": summary["max_defect"],
            "max_path_violation": summary["max_path_violation"],
            "rideable": summary["rideable"]["verdict"]}  # fmt: skip


def outcome(code: int | None, summary: dict | None, model: str) -> tuple[str, str]:
    """(verdict, why) of one run: solved, answer or flagged (module docstring)."""
    if code is None:
        return "flagged", "raised"
    if summary is None:
        return "flagged", f"exit {code}, no summary.json"
    o = _ocp(summary)
    if code in ANSWER_EXITS:
        return "answer", f"exit {code}: {o['solver_status']}"
    if code != 0:
        return "flagged", f"exit {code}"
    replays = o["converged"] and o["max_defect"] <= DEFECT_TOL
    replays = replays and o["max_path_violation"] <= PATH_TOL
    if not replays or (model == "realistic" and o["rideable"] != "yes"):
        why = (f"exit 0 but does not replay (defect {o['max_defect']:.1e}, path "
               f"{o['max_path_violation']:.1e}, rideable {o['rideable']})")  # fmt: skip
        return "flagged", why
    return "solved", o["solver_status"]


def run_one(track: CorpusTrack, objective: str, model: str, out: Path,
            extra: tuple[str, ...] = ()) -> dict:  # fmt: skip
    """One solve in this process into ``out``: its verdict, the solver's account and figure."""
    args = [*OBJECTIVES[objective].args, *MODELS[model], *extra]
    argv = ["--track", str(track.path), *args, "--quiet", "--no-figures", "--out", str(out)]
    said, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    code: int | None
    with contextlib.redirect_stdout(said), contextlib.redirect_stderr(err):
        try:
            code = solve.main(argv)
        except SystemExit as exc:  # argparse's own exit (a --help or a usage error)
            code = exc.code if isinstance(exc.code, int) else 2
        except Exception as exc:  # a traceback: recorded, never the benchmark's end
            code = None
            print(f"{type(exc).__name__}: {exc}", file=err)
    wall = time.perf_counter() - start
    path = out / "summary.json"
    summary = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
    verdict, why = outcome(code, summary, model)
    entry: dict = {"track": track.name, "family": track.family, "objective": objective,
                   "model": model, "args": args, "exit": code, "verdict": verdict,
                   "why": why, "wall_seconds": wall,
                   "stderr": err.getvalue().strip().splitlines()[-1:]}  # fmt: skip
    if summary is not None:
        entry.update(_ocp(summary))
        entry["figure"] = summary.get(OBJECTIVES[objective].figure)
    return entry


def _ratio(realistic: dict, ideal: dict | None) -> float | None:
    """The realistic figure over the ideal one, where both solved."""
    if ideal is None or realistic["verdict"] != "solved" or ideal["verdict"] != "solved":
        return None
    return realistic["figure"] / ideal["figure"]


def totals(rows: list[dict]) -> dict:
    """Per objective and in all, per model: runs, solved, answers, flagged, solved %."""
    out: dict = {}
    for key in [*dict.fromkeys(r["objective"] for r in rows), "all"]:
        for model in MODELS:
            runs = [r[model] for r in rows if r[model] and key in ("all", r["objective"])]
            if not runs:
                continue
            count = {v: sum(r["verdict"] == v for r in runs) for v in VERDICTS}
            share = 100 * count["solved"] / len(runs)
            out.setdefault(key, {})[model] = {"runs": len(runs), **count, "solved_percent": share}
    return out


def _said(run: dict) -> None:
    """One line on stderr per run, as it ends (the corpus takes hours)."""
    done = f"{run.get('iterations', '-')} iterations, {run['wall_seconds']:.1f} s"
    print(f"corpus: {run['track']} {run['objective']} {run['model']}: {run['verdict']} "
          f"({run['why']}), {done}", file=sys.stderr, flush=True)  # fmt: skip


def corpus_bench(plan: Plan, tmp: Path, tracks: int | None = None,
                 objectives: tuple[str, ...] | None = None,
                 extra: tuple[str, ...] = ()) -> dict:  # fmt: skip
    """Benchmark 12 on the first ``tracks`` corpus tracks (all: None) and ``objectives`` (all:
    None); ``extra`` arguments go to every solve (--quick: the plan's short horizon)."""
    if plan.quick:
        tracks, objectives, extra = 1, ("distance",), (*plan.solve_args, *extra)
    corpus = write_corpus(tmp / "corpus")
    chosen = corpus[:tracks] if tracks is not None else corpus
    names = objectives or tuple(OBJECTIVES)
    rows = []
    for track in chosen:
        for name in names:
            if not OBJECTIVES[name].applies(track):
                continue
            row: dict = {"track": track.name, "family": track.family, "objective": name}
            for model in MODELS:
                wanted = model == "realistic" or OBJECTIVES[name].ideal
                folder = tmp / "runs" / track.name / name / model
                row[model] = run_one(track, name, model, folder, extra) if wanted else None
                if row[model] is not None:
                    _said(row[model])
            row["ratio"] = _ratio(row["realistic"], row["ideal"])
            rows.append(row)
    return {"tracks": len(chosen), "of": len(corpus), "objectives": list(names),
            "extra_args": list(extra), "full": len(chosen) == len(corpus)
            and set(names) == set(OBJECTIVES) and not extra,
            "rows": rows, "totals": totals(rows)}  # fmt: skip

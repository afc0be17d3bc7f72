"""``python -m bench``: the native path against CasADi's own evaluators, same problem.

Twelve benchmarks (issues 6, 9, 11, 12, 13, 14 and 23, the OCP limits and the track corpus),
the first eleven written to ``OUT/results.json`` and ``OUT/results.md``:

1. the paper's OCP solve: native externals, CasADi SX/MX on CasADi's virtual machine, and the
   NLP compiled by CasADi's JIT; set-up, solve, the split between NLP evaluations and IPOPT;
   the native solve against the last run before the tracks redesign (across runs);
2. the dynamics (s'' with Jacobian) on the paper's track over many points: native C, the NumPy
   fallback and a mapped CasADi SX function; and the cost of one call from Python;
3. the floor: a C loop (bench/floor.c) doing only the operations one native call executes per
   point (the track's jet and the generic kernel), against the native call;
4. the pipeline: derive, the cffi build, and ``python -m pumptrack.solve`` cold and warm;
5. tracks as data: a user's track file on first use (empty cache: derivation and builds) and
   cached, against the built-in; the OCP on the other built-in tracks;
6. the paper's OCP with losses and limits (``limits_bench``);
7. the figures: ``python -m pumptrack.solve`` end to end with all its figures against
   ``--no-figures``, the viewer's size and load time, the animation's time and size;
8. parameter sweeps on Dask: points per second with 1 and 2 local workers, the per-point
   overhead against an in-process solve, and the warm starts' savings;
9. the objectives and solvers: the paper's fixed-T problem and minimum lap time, the minimum
   time on the rollers and the oval, each with IPOPT and fatrop (``objectives_bench``);
10. minimum time with jumps on the roller benchmark: the multi-phase NLP with a flight, and
    over one ground phase, against pumptrack.ocp's ground-only min-time (``jumps_bench``);
11. the hard problems against their easy twins: realistic against ideal min-time on the rollers
    and the oval, the periodic lap at 300 W against the distance solve (``hard_bench``);
12. the track corpus (tests/data/corpus.py): every objective that applies on each of its
    tracks, realistic and ideal, solved or answered (``corpus_bench``; hours in full, so only
    with ``--only corpus``, which ``make bench`` runs after the others; ``--tracks K`` and
    ``--objectives a,b`` choose a part).

The machines are shared and noisy, so every comparison runs in this one process (the pipeline
from subprocesses it starts), alternating the contenders in a rotating order, repeated; the
tables give medians and min-max. ``--quick`` runs tiny sizes once (for the test).
``--only figures`` runs benchmark 7 alone (its table, target and notes stand alone) into
``OUT/figures.json`` and ``OUT/figures.md``, leaving results.json as it is; ``--only
objectives`` runs benchmark 9 so, into ``OUT/objectives.json`` and ``OUT/objectives.md``, and
``--only jumps`` benchmark 10 into ``OUT/jumps.json`` and ``OUT/jumps.md``, ``--only hard``
benchmark 11 into ``OUT/hard.json`` and ``OUT/hard.md``, ``--only corpus`` benchmark 12 into
``OUT/corpus.json`` and ``OUT/corpus.md`` (with its table of runs).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from bench.corpus_bench import OBJECTIVES as CORPUS_OBJECTIVES
from bench.corpus_bench import corpus_bench
from bench.dynamics_speed import dynamics_bench
from bench.figures_bench import figures_bench
from bench.hard_bench import hard_bench
from bench.jumps_bench import jumps_bench
from bench.limits_bench import limits_bench
from bench.machine import machine
from bench.markdown import markdown
from bench.notes import notes
from bench.objectives_bench import objectives_bench
from bench.ocp_solves import ocp_bench
from bench.paths import BENCH
from bench.pipeline import pipeline_bench
from bench.plan import Plan, plan_for
from bench.sweep_bench import sweep_bench
from bench.targets import targets
from bench.tracks_bench import tracks_bench

#: The benchmarks by name, in the order of a full run; the ones --only can run alone.
#: The corpus (hours) runs only alone: ``make bench`` runs it after the others.
BENCHMARKS = ("ocp", "dynamics", "pipeline", "tracks", "limits", "figures", "sweep", "objectives",
              "jumps", "hard")  # fmt: skip
ALONE = ("figures", "objectives", "jumps", "hard", "corpus")


def run(plan: Plan, only: str | None = None, corpus: dict | None = None) -> dict:
    """The first ten benchmarks (or ``only`` one), the targets and the notes; ``corpus``: the
    corpus benchmark's choice of tracks and objectives (:func:`corpus_bench`)."""
    results: dict = {
        "machine": machine(),
        "plan": {
            "quick": plan.quick,
            "repeats": plan.repeats,
            "N": plan.settings.N,
            "points": plan.points,
            "jit_flags": list(plan.jit_flags),
            "track": plan.settings.track.name,
            "track_T": plan.track_T,
        },
    }
    wanted = BENCHMARKS if only is None else (only,)
    with tempfile.TemporaryDirectory(prefix="pumptrack-bench-") as tmp:
        if "ocp" in wanted:
            results["ocp"] = ocp_bench(plan, Path(tmp))
        if "dynamics" in wanted:
            results["dynamics"], results["floor"] = dynamics_bench(plan, Path(tmp))
        if "pipeline" in wanted:
            results["pipeline"] = pipeline_bench(plan, Path(tmp))
        if "tracks" in wanted:
            results["tracks"] = tracks_bench(plan, Path(tmp))
        if "limits" in wanted:
            results["limits"] = limits_bench(plan)
        if "figures" in wanted:
            results["figures"] = figures_bench(plan, Path(tmp))
        if "sweep" in wanted:
            results["sweep"] = sweep_bench(plan, Path(tmp))
        if "objectives" in wanted:
            results["objectives"] = objectives_bench(plan)
        if "jumps" in wanted:
            results["jumps"] = jumps_bench(plan)
        if "hard" in wanted:
            results["hard"] = hard_bench(plan)
        if "corpus" in wanted:
            results["corpus"] = corpus_bench(plan, Path(tmp), **(corpus or {}))
    results["targets"] = targets(results)
    results["notes"] = notes(results)
    return results


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks and write results.json and results.md."""
    p = argparse.ArgumentParser(
        prog="python -m bench", description=__doc__.split("\n")[0]
    )
    p.add_argument("--quick", action="store_true", help="tiny sizes, one repeat (for the test)")
    p.add_argument("--repeats", type=int, help="runs per contender (default: 7; --quick: 1)")
    p.add_argument("--out", type=Path, default=BENCH, help="output folder")
    p.add_argument("--only", choices=ALONE, help="run this benchmark alone")
    p.add_argument("--tracks", type=int, help="corpus: only its first K tracks (default: all)")
    p.add_argument("--objectives", help="corpus: only these objectives, comma-separated, of "
                   + ", ".join(CORPUS_OBJECTIVES) + " (default: all)")  # fmt: skip
    args = p.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        p.error("--repeats must be at least 1")
    if args.tracks is not None and args.tracks < 1:
        p.error("--tracks must be at least 1")
    objectives = tuple(args.objectives.split(",")) if args.objectives else None
    if objectives and not set(objectives) <= CORPUS_OBJECTIVES.keys():
        p.error(f"--objectives {args.objectives}: each one of {', '.join(CORPUS_OBJECTIVES)}")
    corpus = {"tracks": args.tracks, "objectives": objectives}
    results = run(plan_for(args.quick, args.repeats), args.only, corpus)
    args.out.mkdir(parents=True, exist_ok=True)
    stem = args.only or "results"
    (args.out / f"{stem}.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    (args.out / f"{stem}.md").write_text(markdown(results), encoding="utf-8")
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``python -m derive``: check the mechanics against Appendix A, write pumptrack/generated/."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive import check_appendix, emit, hybrid_emit
from derive.hybrid_kernels import hybrid_kernels
from derive.kernels import composition_kernels, mechanics_kernels
from derive.mechanics import mechanics
from pumptrack import tracks
from pumptrack.sources import GENERATED
from pumptrack.tracks import jets, symbolic
from pumptrack.tracks.build import track_id


def builtin_jets() -> dict:
    """The CSE'd jet kernels of every built-in closed-form track, by track id."""
    out = {}
    for name in tracks.builtin_names():
        spec = tracks.spec_of(name)
        if spec.geometry != "samples":
            ident = track_id(spec.name)
            out[ident] = jets.jet_cse(symbolic.build(spec), ident)
    return out


def main(argv: list[str] | None = None) -> int:
    """Check Appendix A (printing the report) and regenerate the emitted code."""
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("--out", type=Path, default=GENERATED, help="output folder")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    terms = check_appendix.paper_terms()
    verdicts = check_appendix.compare(terms, check_appendix.DEFAULT_POINTS)
    print(check_appendix.report(verdicts, check_appendix.DEFAULT_POINTS, terms))
    status = 0 if check_appendix.all_agree(verdicts) else 1
    kernels = mechanics_kernels(mechanics())
    extra = composition_kernels()
    hybrid = hybrid_kernels()
    bad = [
        getattr(k, "kernel", k).name for k in [*kernels, *extra, *hybrid] if k.unknown_symbols()
    ]
    if bad:
        print(f"error: kernels depend on unknown symbols: {bad}", file=sys.stderr)
        return 1
    files = emit.render(kernels, extra, builtin_jets())
    files.update(hybrid_emit.render(hybrid, emit.input_hash()))
    files[check_appendix.VERDICT_FILE] = check_appendix.verdict_json(verdicts)
    for path in emit.write(files, args.out):
        print(f"wrote {path}")
    print(f"derive: {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())

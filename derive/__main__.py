"""``python -m derive``: derive the model, check it against Appendix A, write generated/."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from derive import check_appendix
from derive.emit import render
from derive.kernels import build_kernels, free_symbols_ok
from derive.model import derive

REPO = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    """Check Appendix A (printing the report) and regenerate the emitted code."""
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("--out", type=Path, default=REPO / "generated", help="output folder")
    args = parser.parse_args(argv)

    start = time.perf_counter()
    eom = derive()
    verdicts = check_appendix.compare(eom, check_appendix.DEFAULT_POINTS)
    print(check_appendix.report(verdicts, eom, check_appendix.DEFAULT_POINTS))
    status = 0 if check_appendix.all_agree(verdicts) else 1
    kernels = build_kernels(eom)
    bad = [k.name for k in kernels if not free_symbols_ok(k)]
    if bad:
        print(f"error: kernels depend on unknown symbols: {bad}", file=sys.stderr)
        return 1
    args.out.mkdir(parents=True, exist_ok=True)
    files = render(kernels)
    files[check_appendix.VERDICT_FILE] = check_appendix.verdict_json(verdicts)
    for name, text in files.items():
        (args.out / name).write_text(text, encoding="utf-8")
        print(f"wrote {args.out / name}")
    print(f"derive: {time.perf_counter() - start:.1f} s")
    return status


if __name__ == "__main__":
    sys.exit(main())

"""The cffi build of the native library; run as ``python -m pumptrack.native_build OUTDIR``.

:mod:`pumptrack.native` runs this in a child process so that the compiler's own output can be
captured and shown when a build fails.
"""

from __future__ import annotations

import sys
from pathlib import Path

import cffi

from pumptrack.sources import CSRC, GENERATED, native_sources

MODULE_NAME = "_pumptrack_native"
#: -fno-math-errno lets the compiler merge sin/cos pairs and inline sqrt; no fast-math, so
#: results stay IEEE-exact and match the Python fallback to rounding.
COMPILE_ARGS = ("-O3", "-fno-math-errno", "-std=c99")


def api_header() -> str:
    """The cffi cdef: csrc/pumptrack_api.h without its comments."""
    return (CSRC / "pumptrack_api.h").read_text(encoding="utf-8")


def build(outdir: Path) -> Path:
    """Compile csrc/ and generated/ into a cffi extension module in ``outdir``; return its path."""
    ffi = cffi.FFI()
    ffi.cdef(api_header())
    ffi.set_source(
        MODULE_NAME,
        '#include "pumptrack_api.h"\n',
        sources=[str(p) for p in native_sources()],
        include_dirs=[str(CSRC), str(GENERATED)],
        extra_compile_args=list(COMPILE_ARGS),
        libraries=["m"],
    )
    return Path(ffi.compile(tmpdir=str(outdir), verbose=False))


if __name__ == "__main__":
    print(build(Path(sys.argv[1])))

"""The cffi build of the native library; run as ``python -m pumptrack.native_build OUTDIR MODULE
[EXTRA.c EXTRA.h ...]``.

:mod:`pumptrack.native` runs this in a child process so that the compiler's own output can be
captured and shown when a build fails. The extra pairs build a user track's generated jet alone
(its C file and the header with its dispatcher's prototype) into a module of its own.

cffi writes the module's glue C; the glue and the sources are compiled here, one compiler per
core at once, the largest first, with the flags Python's own extension builds use (sysconfig's
CFLAGS and CCSHARED, then COMPILE_ARGS), and linked with its LDSHARED. cffi's own compile runs
them one after the other: the library took 7.0 s that way on this 2-core machine, of which
pumptrack_model.c alone is 2.4 s.
"""

from __future__ import annotations

import os
import shlex
import subprocess
import sys
import sysconfig
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cffi

from pumptrack.sources import CSRC, GENERATED, native_sources

MODULE_NAME = "_pumptrack_native"
#: -fno-math-errno lets the compiler merge sin/cos pairs and inline sqrt; no fast-math, so
#: results stay IEEE-exact and match the Python fallback to rounding. -g0 overrides Python's
#: -g: debug information for generated code costs a fifth of the build (the model's C file
#: 2.62 -> 2.02 s; a user track's first use 4.62 -> 3.99 s, median of 3) and helps no user.
COMPILE_ARGS = ("-O3", "-g0", "-fno-math-errno", "-std=c99", "-D_DEFAULT_SOURCE")
EXT_SUFFIX = sysconfig.get_config_var("EXT_SUFFIX") or ".so"


class BuildFailed(RuntimeError):
    """A compile or the link failed; the message is the compiler's output."""


def compiler() -> list[str]:
    """The C compiler command (``$CC`` or the one Python's extensions are built with)."""
    cc = os.environ.get("CC") or sysconfig.get_config_var("CC") or "cc"
    return shlex.split(cc)


def _config(name: str) -> list[str]:
    return shlex.split(sysconfig.get_config_var(name) or "")


def linker() -> list[str]:
    """Python's LDSHARED, its compiler replaced by ``$CC`` when that is set (as setuptools)."""
    ldshared, python_cc = _config("LDSHARED") or ["cc", "-shared"], _config("CC")
    if os.environ.get("CC") and ldshared[: len(python_cc)] == python_cc:
        ldshared = compiler() + ldshared[len(python_cc) :]
    return ldshared


def cdef() -> str:
    """The library's cffi cdef: the API header and the built-in jets' prototypes."""
    headers = [CSRC / "pumptrack_api.h", GENERATED / "pumptrack_jets.h"]
    return "\n".join(h.read_text(encoding="utf-8") for h in headers)


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise BuildFailed((proc.stdout + proc.stderr).strip() or f"{cmd[0]} failed")


def build(outdir: Path, module: str = MODULE_NAME, extra: Sequence[tuple[Path, Path]] = ()) -> Path:
    """Compile csrc/ and generated/ into a cffi extension, or with ``extra`` only those sources
    (a user track's jet: its calls into the library, e.g. pt_compose, are resolved when it is
    loaded after the library, :func:`pumptrack.native.library`); return its path."""
    ffi = cffi.FFI()
    if extra:
        ffi.cdef("\n".join(h.read_text(encoding="utf-8") for _, h in extra))
        head, sources = "", [c for c, _ in extra]
    else:
        ffi.cdef(cdef())
        head = '#include "pumptrack_api.h"\n#include "pumptrack_jets.h"\n'
        sources = native_sources()
    ffi.set_source(module, head + "".join(f'#include "{h}"\n' for _, h in extra))
    outdir.mkdir(parents=True, exist_ok=True)
    glue = outdir / f"{module}.c"
    ffi.emit_c_code(str(glue))
    python = sorted({sysconfig.get_paths()[k] for k in ("include", "platinclude")})
    includes = [str(CSRC), str(GENERATED), *python]
    flags = [*_config("CFLAGS"), *_config("CCSHARED"), *(f"-I{d}" for d in includes)]
    units = sorted([glue, *sources], key=lambda p: -p.stat().st_size)  # the largest first
    objects = [outdir / f"{i:02d}_{p.stem}.o" for i, p in enumerate(units)]
    commands = [[*compiler(), *flags, "-c", str(src), "-o", str(obj), *COMPILE_ARGS]
                for src, obj in zip(units, objects, strict=True)]  # fmt: skip
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        list(pool.map(_run, commands))
    target = outdir / f"{module}{EXT_SUFFIX}"
    _run([*linker(), *map(str, sorted(objects)), "-lm", "-o", str(target)])
    return target


if __name__ == "__main__":
    args = [Path(a) for a in sys.argv[3:]]
    pairs = list(zip(args[::2], args[1::2], strict=True))
    try:
        print(build(Path(sys.argv[1]), sys.argv[2], pairs))
    except BuildFailed as exc:
        print(exc, file=sys.stderr)
        raise SystemExit(1) from None

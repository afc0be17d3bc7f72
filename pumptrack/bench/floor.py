"""The floor: bench/floor.c doing only a kernel's operation count, compiled like the kernels."""

from __future__ import annotations

import ctypes
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np

from pumptrack import native
from pumptrack.bench.timing import Stat
from pumptrack.native_build import COMPILE_ARGS
from pumptrack.sources import REPO

FLOOR_SOURCE = REPO / "bench" / "floor.c"
FLOOR_KERNELS = ("rhs_jac", "rhs")


#: operation classes of the floor (bench/floor.c macros) for each counted SymPy operation
FLOOR_CLASS = {
    "ADD": "FLOOR_ADD",
    "SUB": "FLOOR_ADD",
    "NEG": "FLOOR_ADD",
    "MUL": "FLOOR_MUL",
    "POW": "FLOOR_MUL",
    "DIV": "FLOOR_DIV",
}


def floor_macros(ops: dict[str, int]) -> dict[str, int]:
    """The floor's operation budget from a kernel's CSE'd operation count."""
    if ops.get("SIN", 0) != ops.get("COS", 0):
        raise ValueError(f"the floor pairs sin with cos; counts differ: {ops}")
    macros = {"FLOOR_SINCOS": ops.get("SIN", 0), "FLOOR_ADD": 0, "FLOOR_MUL": 0, "FLOOR_DIV": 0}
    for op, count in ops.items():
        if op in ("SIN", "COS", "total"):
            continue
        if op not in FLOOR_CLASS:
            raise ValueError(f"the floor has no operation class for {op}")
        macros[FLOOR_CLASS[op]] += count
    return macros


def compile_floor(
    kernel: str, ops: dict[str, int], folder: Path, z: np.ndarray
) -> Callable[[], None]:
    """bench/floor.c with a kernel's budget and COMPILE_ARGS: a call over z into a reused output."""
    macros = floor_macros(ops)
    lib_path = folder / f"floor_{kernel}.so"
    defines = [f"-D{k}={v}" for k, v in macros.items()]
    cmd = [*native.compiler(), *COMPILE_ARGS, "-fPIC", "-shared", *defines]
    subprocess.run([*cmd, "-o", str(lib_path), str(FLOOR_SOURCE), "-lm"], check=True)
    fn = ctypes.CDLL(str(lib_path)).floor_batch
    fn.argtypes = [ctypes.c_long, ctypes.c_void_p, ctypes.c_void_p]
    fn.restype = None
    out = np.zeros(z.shape[0])
    return lambda: fn(z.shape[0], z.ctypes.data, out.ctypes.data)


def floor_summary(counted: dict[str, int], floor_ns: Stat, kernel_ns: Stat) -> dict:
    """A kernel's operation count, its floor and the native kernel's ratio to the floor."""
    trig = counted.get("SIN", 0) + counted.get("COS", 0)
    return {
        "ops": counted,
        "arithmetic_ops": counted["total"] - trig,
        "sin_cos_calls": trig,
        "floor_macros": floor_macros(counted),
        "floor_ns": floor_ns,
        "kernel_ns": kernel_ns,
        "ratio": kernel_ns["median"] / floor_ns["median"],
    }

"""The floor: bench/floor.c doing only the operations one kernel call executes per point.

Since the tracks redesign a kernel call on a track does two generated pieces of arithmetic per
point (csrc/batch.c): the track's jet at the kernel's order (the raw jet kernel
``jet_<track>_o<k>`` and, unless the track's rider direction is already unit, the generic jet
compositions, csrc/compose.c), then the generic mechanics kernel on that jet. The floor's budget
is the sum of their operation counts (generated/pumptrack_model_ops.json, SymPy's count after
CSE); the glue between them (zeroing the raw jet, copying it into the mechanics' jet, two
indirect calls) moves memory and does no arithmetic, so it is not in the floor.
"""

from __future__ import annotations

import ctypes
import subprocess
from collections.abc import Callable
from pathlib import Path

import numpy as np

from bench.paths import BENCH
from bench.timing import Stat
from pumptrack import layout, native
from pumptrack.native_build import COMPILE_ARGS
from pumptrack.sources import GENERATED, load_module
from pumptrack.tracks.build import track_id

FLOOR_SOURCE = BENCH / "floor.c"
FLOOR_KERNELS = ("rhs_jac", "rhs")
#: the track whose per-point operations the floors count (the dynamics benchmark's track)
FLOOR_TRACK = "paper"

#: the generic jet operations each rider composition runs per jet (csrc/compose.c), in order
COMPOSITION_KERNELS: dict[str, tuple[str, ...]] = {
    "unit": (),
    "normalise": ("normalise_jet",),
    "banked": ("normalise_jet", "upright_jet", "normalise_jet", "banked_jet"),
}

#: operation classes of the floor (bench/floor.c macros) for each counted SymPy operation
FLOOR_CLASS = {
    "ADD": "FLOOR_ADD",
    "SUB": "FLOOR_ADD",
    "NEG": "FLOOR_ADD",
    "MUL": "FLOOR_MUL",
    "POW": "FLOOR_MUL",
    "DIV": "FLOOR_DIV",
}


def jet_kernel(track: str, order: int) -> str:
    """The raw jet kernel a built-in track's dispatcher runs for a jet of ``order``."""
    return f"jet_{track_id(track)}_o{min(max(order, 1), layout.JET_ORDER)}"


def composition(track: str) -> str:
    """How a built-in track's raw rider part becomes the unit n (its generated COMPOSITION)."""
    ident = track_id(track)
    module = load_module(GENERATED / f"pumptrack_jet_{ident}.py", f"pumptrack_jet_{ident}")
    return module.COMPOSITION


def executed_parts(kernel: str, track: str, ops: dict[str, dict[str, int]]) -> list[str]:
    """The generated kernels one call of ``kernel`` runs per point on a built-in track, in order."""
    jet = jet_kernel(track, layout.KERNEL_JET_ORDER[kernel])
    missing = [k for k in (jet, kernel) if k not in ops]
    if missing:
        raise ValueError(f"the operation counts have no kernel {', '.join(missing)}")
    return [jet, *COMPOSITION_KERNELS[composition(track)], kernel]


def summed_ops(parts: list[str], ops: dict[str, dict[str, int]]) -> dict[str, int]:
    """Operation counts of several kernels added up (a kernel listed twice counts twice)."""
    total: dict[str, int] = {}
    for part in parts:
        for op, count in ops[part].items():
            total[op] = total.get(op, 0) + count
    return dict(sorted(total.items()))


def floor_macros(ops: dict[str, int]) -> dict[str, int]:
    """The floor's operation budget from a CSE'd operation count."""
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
    """bench/floor.c with a budget and COMPILE_ARGS: a call over z into a reused output."""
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


def floor_summary(
    parts: list[str], ops: dict[str, dict[str, int]], floor_ns: Stat, kernel_ns: Stat
) -> dict:
    """The executed kernels' operation counts, their floor and the native call's ratio to it."""
    counted = summed_ops(parts, ops)
    trig = counted.get("SIN", 0) + counted.get("COS", 0)
    return {
        "track": FLOOR_TRACK,
        "parts": [[p, ops[p]["total"]] for p in parts],  #: (kernel, its operations) in order
        "ops": counted,
        "arithmetic_ops": counted["total"] - trig,
        "sin_cos_calls": trig,
        "floor_macros": floor_macros(counted),
        "floor_ns": floor_ns,
        "kernel_ns": kernel_ns,
        "ratio": kernel_ns["median"] / floor_ns["median"],
    }

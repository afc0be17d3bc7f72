"""Benchmarks 2 and 3: the dynamics over many points on the paper's track (native, NumPy,
CasADi, the floors) and the cost of one call from Python."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from bench.floor import (
    FLOOR_KERNELS,
    FLOOR_TRACK,
    compile_floor,
    executed_parts,
    floor_summary,
    summed_ops,
)
from bench.plan import Plan
from bench.timing import Stat, alternate, per_call, per_point, stat
from pumptrack import dynamics, layout
from pumptrack.casadi_model import sx_rhs
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.sources import GENERATED, generated_module
from pumptrack.tracks import Track

OPS_FILE = GENERATED / "pumptrack_model_ops.json"
DYNAMICS_BASELINE = "numpy"
DYNAMICS_KERNEL = "rhs_jac"
#: the default-track call rebuilds the track each time: this many times fewer calls per sample
DEFAULT_TRACK_CALL_DIVISOR = 1000


def sample_points(n: int, settings: OcpSettings) -> np.ndarray:
    """n points z = (s, s', l, l', u) spread over the OCP's range, (n, 5) C-contiguous."""
    rng = np.random.default_rng(6)
    lo = (-math.pi, -3.0, settings.l_bounds[0], -1.0, settings.u_bounds[0])
    hi = (math.pi, 3.0, settings.l_bounds[1], 1.0, settings.u_bounds[1])
    return np.ascontiguousarray(rng.uniform(lo, hi, size=(n, layout.N_Z)))


def mapped_sx(params: Params, track: Track, n: int) -> ca.Function:
    """(x', df/d(x, u)) of sx_rhs (kernel and the track's jet in SX) mapped over n points."""
    x, u = ca.SX.sym("x", layout.N_STATE), ca.SX.sym("u")
    xdot = sx_rhs(params, track)(x, u)
    f = ca.Function("rhs_jac", [x, u], [xdot, ca.jacobian(xdot, ca.vertcat(x, u))])
    return f.map(n)


def casadi_eval(f: ca.Function, z: np.ndarray) -> np.ndarray:
    """The mapped SX Function from and to NumPy: rows (x', J row-major) like the kernel."""
    nx, nz = layout.N_STATE, layout.N_Z
    xdot, jac = f(z[:, :nx].T, z[:, nx][None, :])
    n = z.shape[0]
    j = np.asarray(jac).reshape(nx, n, nz).transpose(1, 0, 2).reshape(n, nx * nz)
    return np.hstack([np.asarray(xdot).T, j])


def native_kernel(kernel: str, z: np.ndarray, p: np.ndarray, track: Track) -> Callable[[], None]:
    """pt_batch of a kernel on the track's geometry into a reused output: compute only, like
    the floor (the track's jet and the mechanics kernel, per point)."""
    geometry = track.native_geometry()
    if geometry is None:
        raise RuntimeError(f"track {track.name}: no native geometry")
    lib, gid = geometry
    module = generated_module()
    out = np.zeros((z.shape[0], module.N_OUT[kernel]))
    args = (
        module.KERNELS.index(kernel),
        z.shape[0],
        lib.ffi.from_buffer("double[]", z),
        gid,
        lib.ffi.from_buffer("double[]", p),
        lib.ffi.from_buffer("double[]", out, require_writable=True),
    )

    def run() -> None:
        if lib.lib.pt_batch(*args) != 0:
            raise RuntimeError(f"pt_batch({kernel}) on geometry {gid} failed")

    return run


def agreement(z: np.ndarray, p: np.ndarray, track: Track, f: ca.Function) -> dict[str, float]:
    """Largest difference of the NumPy fallback and CasADi from native, relative to max |out|."""
    ref = dynamics.evaluate(DYNAMICS_KERNEL, z, p, "native", track)
    scale = float(np.max(np.abs(ref)))
    others = {
        "numpy": dynamics.evaluate(DYNAMICS_KERNEL, z, p, "python", track),
        "casadi_map": casadi_eval(f, z),
    }
    return {k: float(np.max(np.abs(v - ref))) / scale for k, v in others.items()}


def single_call(plan: Plan, z: np.ndarray, p: np.ndarray, track: Track) -> dict[str, Stat]:
    """Microseconds of one native call from Python: the kernel API and the public jacobian(),
    given the track, and jacobian() on its default track (track=None)."""
    x1, u1 = z[0, : layout.N_STATE], z[0, layout.N_STATE]
    params = plan.settings.params
    few = max(1, plan.single_calls // DEFAULT_TRACK_CALL_DIVISOR)
    runs = {
        "evaluate": per_call(
            lambda: dynamics.evaluate(DYNAMICS_KERNEL, z[:1], p, "native", track),
            plan.single_calls,
        ),
        "jacobian": per_call(
            lambda: dynamics.jacobian(x1, u1, params, track=track), plan.single_calls
        ),
        "jacobian_default_track": per_call(lambda: dynamics.jacobian(x1, u1, params), few),
    }
    return {k: stat(v["us_per_call"]) for k, v in alternate(runs, plan.repeats).items()}


def operation_counts() -> dict[str, dict[str, int]]:
    """Operations after CSE of every generated kernel (generic and per-track jets)."""
    kernels = json.loads(OPS_FILE.read_text(encoding="utf-8"))["kernels"]
    return {k: v["ops_after_cse"] for k, v in kernels.items()}


def dynamics_bench(plan: Plan, folder: Path) -> tuple[dict, dict]:
    """Benchmarks 2 and 3 in one alternation: native, NumPy, CasADi and the floors."""
    n, params, track = plan.points, plan.settings.params, plan.settings.track
    if track.spec.source != f"builtin:{FLOOR_TRACK}":
        raise ValueError(f"the dynamics benchmark runs on the built-in {FLOOR_TRACK!r} track")
    z, p = sample_points(n, plan.settings), np.ascontiguousarray(params.as_array())
    ops = operation_counts()
    parts = {k: executed_parts(k, FLOOR_TRACK, ops) for k in FLOOR_KERNELS}
    f = mapped_sx(params, track, n)
    runs = {
        "native": per_point(lambda: dynamics.evaluate(DYNAMICS_KERNEL, z, p, "native", track), n),
        "numpy": per_point(lambda: dynamics.evaluate(DYNAMICS_KERNEL, z, p, "python", track), n),
        "casadi_map": per_point(lambda: casadi_eval(f, z), n),
    }
    for k in FLOOR_KERNELS:
        runs[f"kernel_{k}"] = per_point(native_kernel(k, z, p, track), n)
        runs[f"floor_{k}"] = per_point(compile_floor(k, summed_ops(parts[k], ops), folder, z), n)
    samples = alternate(runs, plan.repeats)
    ns = {k: stat(v["ns_per_point"]) for k, v in samples.items()}
    m = min(n, 10**4)
    dyn = {
        "kernel": DYNAMICS_KERNEL,
        "track": track.name,
        "points": n,
        "baseline": DYNAMICS_BASELINE,
        "contenders": {
            k: {
                "ns_per_point": ns[k],
                "page_faults": stat(samples[k]["page_faults"]),
                "speedup": ns[DYNAMICS_BASELINE]["median"] / ns[k]["median"],
            }
            for k in ("native", f"kernel_{DYNAMICS_KERNEL}", "numpy", "casadi_map")
        },
        "single_call_us": single_call(plan, z, p, track),
        "max_rel_diff_vs_native": agreement(z[:m], p, track, mapped_sx(params, track, m)),
    }
    floor = {
        k: floor_summary(parts[k], ops, ns[f"floor_{k}"], ns[f"kernel_{k}"]) for k in FLOOR_KERNELS
    }
    return dyn, floor

"""Benchmarks 2 and 3: the dynamics over many points (native, NumPy, CasADi, the floors) and
the cost of one call from Python."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from pumptrack import dynamics, native
from pumptrack.bench.floor import FLOOR_KERNELS, compile_floor, floor_summary
from pumptrack.bench.plan import Plan
from pumptrack.bench.timing import Stat, alternate, per_call, per_point, stat
from pumptrack.casadi_model import sx_rhs
from pumptrack.ocp import OcpSettings
from pumptrack.params import Params
from pumptrack.sources import GENERATED

OPS_FILE = GENERATED / "pumptrack_model_ops.json"
DYNAMICS_BASELINE = "numpy"
DYNAMICS_KERNEL = "rhs_jac"


def sample_points(n: int, settings: OcpSettings) -> np.ndarray:
    """n points z = (phi, phi', l, l', u) spread over the OCP's range, (n, 5) C-contiguous."""
    rng = np.random.default_rng(6)
    lo = (-math.pi, -3.0, settings.l_bounds[0], -1.0, settings.u_bounds[0])
    hi = (math.pi, 3.0, settings.l_bounds[1], 1.0, settings.u_bounds[1])
    return np.ascontiguousarray(rng.uniform(lo, hi, size=(n, 5)))


def mapped_sx(params: Params, n: int) -> ca.Function:
    """(x' , df/d(x, u)) of sx_rhs as one SX Function, mapped over n points."""
    x, u = ca.SX.sym("x", 4), ca.SX.sym("u")
    xdot = sx_rhs(params)(x, u)
    f = ca.Function("rhs_jac", [x, u], [xdot, ca.jacobian(xdot, ca.vertcat(x, u))])
    return f.map(n)


def casadi_eval(f: ca.Function, z: np.ndarray) -> np.ndarray:
    """The mapped SX Function from and to NumPy: rows (x', J row-major) like the kernel."""
    xdot, jac = f(z[:, :4].T, z[:, 4][None, :])
    n = z.shape[0]
    j = np.asarray(jac).reshape(4, n, 5).transpose(1, 0, 2).reshape(n, 20)
    return np.hstack([np.asarray(xdot).T, j])


def native_kernel(kernel: str, z: np.ndarray, p: np.ndarray) -> Callable[[], None]:
    """The native batch kernel over z into a reused output: compute only, like the floor."""
    lib = native.library()
    module = dynamics.generated_module()
    out = np.zeros((z.shape[0], module.N_OUT[kernel]))
    args = (
        module.KERNELS.index(kernel),
        z.shape[0],
        lib.ffi.from_buffer("double[]", z),
        lib.ffi.from_buffer("double[]", p),
        lib.ffi.from_buffer("double[]", out, require_writable=True),
    )
    return lambda: lib.lib.pt_batch(*args)


def agreement(z: np.ndarray, p: np.ndarray, f: ca.Function) -> dict[str, float]:
    """Largest difference of the NumPy fallback and CasADi from native, relative to max |out|."""
    ref = dynamics.evaluate(DYNAMICS_KERNEL, z, p, "native")
    scale = float(np.max(np.abs(ref)))
    others = {
        "numpy": dynamics.evaluate(DYNAMICS_KERNEL, z, p, "python"),
        "casadi_map": casadi_eval(f, z),
    }
    return {k: float(np.max(np.abs(v - ref))) / scale for k, v in others.items()}


def single_call(plan: Plan, z: np.ndarray, p: np.ndarray) -> dict[str, Stat]:
    """Microseconds of one native call from Python: the kernel API and the public jacobian()."""
    x1, u1 = z[0, :4], z[0, 4]
    runs = {
        "evaluate": per_call(
            lambda: dynamics.evaluate(DYNAMICS_KERNEL, z[:1], p, "native"), plan.single_calls
        ),
        "jacobian": per_call(
            lambda: dynamics.jacobian(x1, u1, plan.settings.params), plan.single_calls
        ),
    }
    return {k: stat(v["us_per_call"]) for k, v in alternate(runs, plan.repeats).items()}


def dynamics_bench(plan: Plan, folder: Path) -> tuple[dict, dict]:
    """Benchmarks 2 and 3 in one alternation: native, NumPy, CasADi and the floors."""
    n, params = plan.points, plan.settings.params
    z, p = sample_points(n, plan.settings), np.ascontiguousarray(params.as_array())
    ops = {k: v["ops_after_cse"] for k, v in json.loads(OPS_FILE.read_text())["kernels"].items()}
    f = mapped_sx(params, n)
    runs = {
        "native": per_point(lambda: dynamics.evaluate(DYNAMICS_KERNEL, z, p, "native"), n),
        "numpy": per_point(lambda: dynamics.evaluate(DYNAMICS_KERNEL, z, p, "python"), n),
        "casadi_map": per_point(lambda: casadi_eval(f, z), n),
    }
    for k in FLOOR_KERNELS:
        runs[f"kernel_{k}"] = per_point(native_kernel(k, z, p), n)
        runs[f"floor_{k}"] = per_point(compile_floor(k, ops[k], folder, z), n)
    samples = alternate(runs, plan.repeats)
    ns = {k: stat(v["ns_per_point"]) for k, v in samples.items()}
    m = min(n, 10**4)
    dyn = {
        "kernel": DYNAMICS_KERNEL,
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
        "single_call_us": single_call(plan, z, p),
        "max_rel_diff_vs_native": agreement(z[:m], p, mapped_sx(params, m)),
    }
    floor = {k: floor_summary(ops[k], ns[f"floor_{k}"], ns[f"kernel_{k}"]) for k in FLOOR_KERNELS}
    return dyn, floor

"""``python -m pumptrack.bench``: the native path against CasADi's own evaluators, same problem.

Four benchmarks (issue 6), written to ``OUT/results.json`` and ``OUT/results.md``:

1. the paper's OCP solve: native externals, CasADi SX/MX on CasADi's virtual machine, and the
   NLP compiled by CasADi's JIT; set-up, solve, the split between NLP evaluations and IPOPT;
2. the dynamics (phi'' with Jacobian) over many points: native C, the NumPy fallback and a
   mapped CasADi SX function; and the cost of one call from Python;
3. the floor: a C loop (bench/floor.c) doing only the kernels' operation count, against the
   native kernels;
4. the pipeline: derive, the cffi build, and ``python -m pumptrack.solve`` cold and warm.

The machines are shared and noisy, so every comparison runs in this one process (the pipeline
from subprocesses it starts), alternating the contenders in a rotating order, repeated; the
tables give medians and min-max. ``--quick`` runs tiny sizes once (for the test).
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import json
import math
import os
import platform
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from datetime import UTC, datetime
from pathlib import Path

import casadi as ca
import numpy as np

from pumptrack import dynamics, native
from pumptrack.casadi_model import sx_rhs
from pumptrack.native_build import COMPILE_ARGS
from pumptrack.ocp import NLP_FUNCTIONS, Nlp, OcpSettings, build_nlp, passive_guess, solve
from pumptrack.params import Params
from pumptrack.sources import GENERATED

REPO = Path(__file__).resolve().parents[1]
FLOOR_SOURCE = REPO / "bench" / "floor.c"
OPS_FILE = GENERATED / "pumptrack_model_ops.json"
OCP_BASELINE = "sx_vm"
DYNAMICS_BASELINE = "numpy"
DYNAMICS_KERNEL = "rhs_jac"
FLOOR_KERNELS = ("rhs_jac", "rhs")
#: relative objective difference above which contenders did not reach the same optimum
OBJECTIVE_RTOL = 1e-6
#: operation classes of the floor (bench/floor.c macros) for each counted SymPy operation
FLOOR_CLASS = {
    "ADD": "FLOOR_ADD",
    "SUB": "FLOOR_ADD",
    "NEG": "FLOOR_ADD",
    "MUL": "FLOOR_MUL",
    "POW": "FLOOR_MUL",
    "DIV": "FLOOR_DIV",
}

Stat = dict[str, float]
Run = Callable[[], dict[str, float]]


@dataclass(frozen=True)
class Plan:
    """Sizes and repeats of one benchmark run."""

    quick: bool
    repeats: int
    settings: OcpSettings  #: the OCP of benchmark 1
    points: int  #: points of benchmark 2
    single_calls: int  #: calls per sample of the one-point timing
    jit_flags: tuple[str, ...]  #: gcc optimisation flags of the JIT contenders
    probe_T: float | None  #: horizon [s] of the expanded-SX JIT probe, None: skipped
    solve_args: tuple[str, ...]  #: extra arguments of the end-to-end solve
    derive: bool  #: whether to time python -m derive


def plan_for(quick: bool, repeats: int | None) -> Plan:
    """The full run (the paper's sizes) or the quick one (tiny sizes, one repeat)."""
    if quick:
        return Plan(
            quick=True,
            repeats=repeats or 1,
            settings=OcpSettings(T=0.2),
            points=10**3,
            single_calls=200,
            jit_flags=("-O1",),
            probe_T=None,
            solve_args=("--T", "0.2"),
            derive=False,
        )
    return Plan(
        quick=False,
        repeats=repeats or 7,
        settings=OcpSettings(),
        points=10**6,
        single_calls=20_000,
        jit_flags=("-O1", "-O2"),
        probe_T=0.05,
        solve_args=(),
        derive=True,
    )


def stat(values: list[float]) -> Stat:
    """Median and range of repeated samples."""
    return {
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "n": len(values),
    }


def alternate(contenders: dict[str, Run], repeats: int) -> dict[str, dict[str, list[float]]]:
    """Run every contender once per round, rotating the order; samples per contender and key."""
    names = list(contenders)
    samples: dict[str, dict[str, list[float]]] = {name: {} for name in names}
    for r in range(repeats):
        k = r % len(names)
        for name in names[k:] + names[:k]:
            for key, value in contenders[name]().items():
                samples[name].setdefault(key, []).append(float(value))
    return samples


def seconds(fn: Callable[[], object]) -> float:
    """Wall time of one call [s]."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


# --- 1. the OCP ---------------------------------------------------------------------------


@dataclass(frozen=True)
class OcpContender:
    """One way of building the same NLP."""

    label: str
    backend: str
    expand: bool
    hessian: str = "exact"
    jit_flag: str | None = None


def ocp_contenders(plan: Plan) -> dict[str, OcpContender]:
    """(a) native, exact and limited-memory Hessian; (b) SX and MX on the VM; (c) the JIT."""
    contenders = {
        "native": OcpContender("(a) native externals", "native", False),
        "native_lbfgs": OcpContender(
            "(a) native, limited-memory Hessian", "native", False, "limited-memory"
        ),
        OCP_BASELINE: OcpContender("(b) SX on CasADi's VM (expand=True)", "python", True),
        "mx_vm": OcpContender("(b) MX on CasADi's VM (expand=False)", "python", False),
    }
    for flag in plan.jit_flags:
        contenders[f"jit{flag}"] = OcpContender(
            f"(c) CasADi JIT, gcc {flag}", "python", False, jit_flag=flag
        )
    return contenders


def jit_options(flag: str | None) -> dict | None:
    """nlpsol options compiling every NLP function with gcc ``flag`` (None: no JIT).

    CasADi keeps its sources and objects: the caller's temporary folder removes them (CasADi
    would try to when the solver is freed, after the folder is gone).
    """
    if flag is None:
        return None
    return {
        "jit": True,
        "compiler": "shell",
        "jit_cleanup": False,
        "jit_options": {"compiler": "gcc", "flags": [flag], "verbose": False, "cleanup": False},
    }


def build_in(folder: str, settings: OcpSettings, c: OcpContender) -> Nlp:
    """build_nlp for a contender, from ``folder`` (CasADi's JIT writes its sources to the cwd)."""
    with contextlib.chdir(folder):
        nlp = build_nlp(
            settings,
            c.backend,
            expand=c.expand,
            solver_options=jit_options(c.jit_flag),
        )
    if nlp.backend != c.backend:
        raise RuntimeError(f"{c.label}: built on the {nlp.backend} backend")
    return nlp


def ocp_run(c: OcpContender, settings: OcpSettings, guess: tuple[np.ndarray, np.ndarray]) -> Run:
    """One sample: build the solver, solve from ``guess``, split the time."""

    def run() -> dict[str, float]:
        s = replace(settings, hessian=c.hessian)
        with tempfile.TemporaryDirectory(prefix="pumptrack-jit-") as folder:
            nlp = build_in(folder, s, c)
        result = solve(s, guess=guess, nlp=nlp)
        stats = nlp.solver.stats()
        evals = sum(result.timings[k] for k in NLP_FUNCTIONS)
        return {
            "setup_s": nlp.build_seconds,
            "solve_s": result.solve_seconds,
            "nlp_eval_s": evals,
            "ipopt_s": result.solve_seconds - evals,
            **{f"{k}_s": result.timings[k] for k in NLP_FUNCTIONS},
            "hess_l_calls": stats.get("n_call_nlp_hess_l", 0),
            "jac_g_calls": stats["n_call_nlp_jac_g"],
            "iterations": result.iterations,
            "objective": result.objective,
            "success": float(result.success),
        }

    return run


OCP_STAT_KEYS = (
    "setup_s",
    "solve_s",
    "nlp_eval_s",
    "ipopt_s",
    "iterations",
    "hess_l_calls",
    "jac_g_calls",
)


def ocp_summary(c: OcpContender, s: dict[str, list[float]], base: dict[str, list[float]]) -> dict:
    """Stats of one contender and its ratios to the baseline (baseline median / its median)."""
    out: dict = {"label": c.label, **{k: stat(s[k]) for k in OCP_STAT_KEYS}}
    out["split_s"] = {k: stat(s[f"{k}_s"]) for k in NLP_FUNCTIONS}
    out["objective"] = s["objective"][-1]
    out["success"] = all(v == 1.0 for v in s["success"])
    out["speedup"] = {
        k: statistics.median(base[k]) / statistics.median(s[k])
        for k in ("solve_s", "nlp_eval_s", "ipopt_s")
    }
    return out


def same_objective(contenders: dict[str, dict], samples: dict[str, dict[str, list[float]]]) -> None:
    """Mark every contender whose objectives (every run) differ from the baseline's."""
    ref = contenders[OCP_BASELINE]["objective"]
    for name, c in contenders.items():
        rel = max(abs(f - ref) for f in samples[name]["objective"]) / max(1.0, abs(ref))
        c["objective_rel_diff"] = rel
        c["same_objective"] = rel <= OBJECTIVE_RTOL


def c_stdout(fn: Callable[[], object]) -> str:
    """What fn writes to file descriptor 1 (IPOPT prints from C, past sys.stdout)."""
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile() as f:
        os.dup2(f.fileno(), 1)
        try:
            fn()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        f.seek(0)
        return f.read().decode(errors="replace")


IPOPT_TIMING = re.compile(r"^\s*(\w[\w ]*?)\.{2,}:.*wall:\s*([\d.]+)\)", re.MULTILINE)


def ipopt_timing(
    settings: OcpSettings, guess: tuple[np.ndarray, np.ndarray], repeats: int
) -> dict[str, float]:
    """IPOPT's own timing statistics [s, wall] of native solves, median per entry."""
    extra = {"ipopt": {"print_level": 3, "print_timing_statistics": "yes"}}
    nlp = build_nlp(settings, "native", solver_options=extra)
    runs: dict[str, list[float]] = {}
    for _ in range(repeats):
        text = c_stdout(lambda: solve(settings, guess=guess, nlp=nlp))
        for name, wall in IPOPT_TIMING.findall(text):
            runs.setdefault(name, []).append(float(wall))
    return {name: statistics.median(values) for name, values in runs.items()}


PERF_LINE = re.compile(r"^\s*([\d.]+)%\s+(\S+)", re.MULTILINE)
PROFILE_SNIPPET = """from pumptrack.ocp import OcpSettings, build_nlp, passive_guess, solve
s = OcpSettings(T={T!r}, h={h!r}); g = passive_guess(s); nlp = build_nlp(s, "native")
for _ in range({solves}):
    solve(s, guess=g, nlp=nlp)
"""


def perf_profile(plan: Plan, folder: Path, solves: int = 40) -> dict:
    """Shares [%] of CPU samples per library over repeated native solves (Linux perf)."""
    if plan.quick:
        return {"skipped": "--quick"}
    if shutil.which("perf") is None:
        return {"skipped": "perf is not installed"}
    data = folder / "perf.data"
    code = PROFILE_SNIPPET.format(T=plan.settings.T, h=plan.settings.h, solves=solves)
    record = ["perf", "record", "-q", "-o", str(data), sys.executable, "-c", code]
    if subprocess.run(record, cwd=REPO, capture_output=True).returncode != 0:
        return {"skipped": "perf record failed (perf_event_paranoid?)"}
    report = ["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "dso", "-q"]
    text = subprocess.run(report, capture_output=True, text=True).stdout
    shares = {lib: float(pct) for pct, lib in PERF_LINE.findall(text)[:8]}
    return {"solves": solves, "percent_by_library": shares}


def jit_probe(plan: Plan) -> dict:
    """JIT of the expanded SX NLP (every interval inlined) on a tiny horizon, once."""
    if plan.probe_T is None:
        return {"skipped": "--quick"}
    settings = OcpSettings(T=plan.probe_T)
    c = OcpContender("(c) CasADi JIT of the expanded SX NLP", "python", True, jit_flag="-O1")
    with tempfile.TemporaryDirectory(prefix="pumptrack-jit-") as folder:
        nlp = build_in(folder, settings, c)
        source = sum(p.stat().st_size for p in Path(folder).glob("*.c"))
    return {"N": settings.N, "flag": "-O1", "compile_s": nlp.build_seconds, "source_bytes": source}


def warm_up(settings: OcpSettings) -> None:
    """Load the native library, the generated module and IPOPT's plugin before timing."""
    if native.library() is None:
        raise SystemExit("pumptrack.bench: the native library is unavailable; nothing to compare")
    tiny = replace(settings, T=settings.h * 2)
    for backend in ("native", "python"):
        solve(tiny, nlp=build_nlp(tiny, backend, expand=backend == "python"))


def ocp_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 1: the same NLP, IPOPT options and guess for every contender; and profiles."""
    warm_up(plan.settings)
    guess = passive_guess(plan.settings)
    contenders = ocp_contenders(plan)
    samples = alternate(
        {k: ocp_run(c, plan.settings, guess) for k, c in contenders.items()}, plan.repeats
    )
    base = samples[OCP_BASELINE]
    out = {k: ocp_summary(c, samples[k], base) for k, c in contenders.items()}
    same_objective(out, samples)
    for name in contenders:
        if contenders[name].jit_flag is not None:  # compile = set-up beyond the MX one, per round
            pairs = zip(samples[name]["setup_s"], samples["mx_vm"]["setup_s"], strict=True)
            out[name]["compile_s"] = stat([a - b for a, b in pairs])
    return {
        "N": plan.settings.N,
        "baseline": OCP_BASELINE,
        "contenders": out,
        "jit_expanded_probe": jit_probe(plan),
        "native_ipopt_timing_s": ipopt_timing(plan.settings, guess, plan.repeats),
        "native_profile": perf_profile(plan, folder),
    }


# --- 2. and 3. the dynamics and the floor ---------------------------------------------------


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


def minor_faults() -> int:
    """Minor page faults of this process so far (first touches of fresh memory)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_minflt


def per_point(fn: Callable[[], object], n: int) -> Run:
    """A sample of fn: nanoseconds per point, and the page faults it took."""

    def run() -> dict[str, float]:
        faults = minor_faults()
        ns = seconds(fn) / n * 1e9
        return {"ns_per_point": ns, "page_faults": minor_faults() - faults}

    return run


def per_call(fn: Callable[[], object], calls: int) -> Run:
    """A sample of ``calls`` calls of fn in microseconds per call."""

    def run() -> dict[str, float]:
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        return {"us_per_call": (time.perf_counter() - start) / calls * 1e6}

    return run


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


# --- 4. the pipeline ----------------------------------------------------------------------


def run_child(args: list[str], cache: Path | None = None) -> tuple[float, str]:
    """Wall time [s] and stdout of ``python args...`` from the repository root."""
    env = dict(os.environ)
    if cache is not None:
        env["PUMPTRACK_CACHE_DIR"] = str(cache)
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, *args], cwd=REPO, env=env, capture_output=True, text=True, check=False
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"python {' '.join(args)} failed:\n{proc.stdout}{proc.stderr}")
    return wall, proc.stdout


BUILD_SNIPPET = "from pumptrack import native; print(native.ensure_built()[1])"


def pipeline_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 4 from subprocesses: derive, the cffi build, the solve cold and warm."""

    def fresh() -> Path:
        return Path(tempfile.mkdtemp(dir=folder))

    warm = fresh()
    run_child(["-c", BUILD_SNIPPET], warm)
    solve_cmd = ["-m", "pumptrack.solve", "--quiet", "--no-figures", *plan.solve_args]

    def build() -> dict[str, float]:
        wall, out = run_child(["-c", BUILD_SNIPPET], fresh())
        return {"wall_s": wall, "compile_s": float(out.split()[-1])}

    runs: dict[str, Run] = {
        "cffi_build": build,
        "solve_cold": lambda: {
            "wall_s": run_child([*solve_cmd, "--out", str(fresh())], fresh())[0]
        },
        "solve_warm": lambda: {"wall_s": run_child([*solve_cmd, "--out", str(fresh())], warm)[0]},
        "import": lambda: {"wall_s": run_child(["-c", "import pumptrack.solve"], warm)[0]},
    }
    if plan.derive:
        runs["derive"] = lambda: {"wall_s": run_child(["-m", "derive", "--out", str(fresh())])[0]}
    samples = alternate(runs, plan.repeats)
    out: dict = {k: {key: stat(v) for key, v in s.items()} for k, s in samples.items()}
    out.setdefault("derive", {"skipped": "--quick"})
    out["solve_args"] = list(plan.solve_args)
    return out


# --- targets, notes, machine, report ------------------------------------------------------


def med(entry: dict, key: str = "wall_s") -> float:
    """Median of a stat inside a results entry."""
    return entry[key]["median"]


def overlaps(a: dict, b: dict, key: str = "solve_s") -> bool:
    """Whether two contenders' min–max ranges of a stat overlap (the order is then noise)."""
    return a[key]["min"] <= b[key]["max"] and b[key]["min"] <= a[key]["max"]


def target(name: str, measured: str, met: bool | None) -> dict:
    """One row of the targets table; met None: not measured in this run."""
    status = "skipped" if met is None else "met" if met else "missed"
    return {"target": name, "measured": measured, "status": status}


def targets(r: dict) -> list[dict]:
    """The issue's targets, evaluated on the medians."""
    ocp, dyn, floor, pipe = r["ocp"]["contenders"], r["dynamics"], r["floor"], r["pipeline"]
    native_s = med(ocp["native"], "solve_s")
    jits = {k: med(v, "solve_s") for k, v in ocp.items() if k.startswith("jit")}
    best_jit = min(jits, key=jits.get)
    overlap = "; min–max ranges overlap" if overlaps(ocp["native"], ocp[best_jit]) else ""
    speedup = ocp["native"]["speedup"]["solve_s"]
    setup = med(ocp["native"], "setup_s")
    vs_numpy = dyn["contenders"]["native"]["speedup"]
    ratio = floor[DYNAMICS_KERNEL]["ratio"]
    api_ratio = med(dyn["contenders"]["native"], "ns_per_point") / med(
        floor[DYNAMICS_KERNEL], "floor_ns"
    )
    warm = med(pipe["solve_warm"])
    derive = med(pipe["derive"]) if "wall_s" in pipe["derive"] else None
    return [
        target(
            "native OCP solve faster than (c) JIT (compile excluded)",
            f"{native_s:.3g} s vs {jits[best_jit]:.3g} s ({best_jit}){overlap}",
            native_s < jits[best_jit],
        ),
        target(
            "native OCP solve >= 20x faster than (b) SX",
            f"{speedup:.1f}x ({native_s:.3g} s vs {med(ocp[OCP_BASELINE], 'solve_s'):.3g} s)",
            speedup >= 20,
        ),
        target("native NLP set-up < 1 s", f"{setup:.3g} s", setup < 1.0),
        target(
            "batched native dynamics >= 5x faster than NumPy", f"{vs_numpy:.1f}x", vs_numpy >= 5
        ),
        target(
            "batched native dynamics within 2x of the floor",
            f"{ratio:.2f}x (kernel alone; evaluate() {api_ratio:.2f}x)",
            ratio <= 2,
        ),
        target(
            "all OCP contenders reach the same objective",
            f"max rel. diff {max(c['objective_rel_diff'] for c in ocp.values()):.1e}",
            all(c["same_objective"] and c["success"] for c in ocp.values()),
        ),
        target(
            "make derive <= 30 s",
            "not run" if derive is None else f"{derive:.3g} s",
            None if derive is None else derive <= 30,
        ),
        target("warm end-to-end solve <= 2 s", f"{warm:.3g} s", warm <= 2.0),
    ]


def per_interval_us(c: dict, fn: str, calls: str, n: int) -> float:
    """Microseconds per shooting interval of one call of an NLP function."""
    return c["split_s"][fn]["median"] / med(c, calls) / n * 1e6


def ocp_notes(r: dict) -> list[str]:
    """Where the time of the OCP solves goes, from the split, IPOPT's timing and perf."""
    ocp, n = r["ocp"]["contenders"], r["ocp"]["N"]
    a, b = ocp["native"], ocp[OCP_BASELINE]
    out = [
        f"(a) spends {med(a, 'nlp_eval_s'):.3g} s in NLP evaluations and {med(a, 'ipopt_s'):.3g} s"
        f" in IPOPT itself; per interval, one Jacobian of the constraints costs"
        f" {per_interval_us(a, 'nlp_jac_g', 'jac_g_calls', n):.3g} us and one Hessian of the"
        f" Lagrangian {per_interval_us(a, 'nlp_hess_l', 'hess_l_calls', n):.3g} us. (b) SX spends"
        f" {med(b, 'nlp_eval_s') / med(b, 'solve_s'):.0%} of its solve in evaluations.",
        "(c) JIT-compiles the NLP as built with expand=False: CasADi generates the SX RK4 step"
        " and its derivatives once and loops over the intervals; its compile time is its set-up"
        " minus the MX set-up of the same round.",
    ]
    probe = r["ocp"]["jit_expanded_probe"]
    if "compile_s" in probe:
        out.append(
            f"JIT of the expanded SX NLP (expand=True, every interval inlined) is no contender:"
            f" at N = {probe['N']} it already takes {probe['compile_s']:.3g} s to compile"
            f" {probe['source_bytes'] / 1e6:.3g} MB of C, and the source grows with N."
        )
    t = r["ocp"]["native_ipopt_timing_s"]
    out.append(
        f"IPOPT's own timing of a native solve (median of {r['plan']['repeats']}): overall"
        f" {t['OverallAlgorithm']:.3g} s, function evaluations {t['Function Evaluations']:.3g} s,"
        f" search directions (KKT factorisations and solves by MUMPS)"
        f" {t['ComputeSearchDirection']:.3g} s."
    )
    profile = r["ocp"]["native_profile"]
    if "percent_by_library" in profile:
        shares = profile["percent_by_library"]
        out.append(
            f"perf over {profile['solves']} native solves (process start-up included), CPU"
            " samples by library: " + ", ".join(f"{k} {v:.1f}%" for k, v in shares.items()) + "."
        )
    return out


def miss_notes(r: dict) -> list[str]:
    """Why each missed target is missed, from the measured figures."""
    ocp, dyn, floor, pipe = r["ocp"]["contenders"], r["dynamics"], r["floor"], r["pipeline"]
    a, b = ocp["native"], ocp[OCP_BASELINE]
    missed = {t["target"] for t in r["targets"] if t["status"] == "missed"}
    jits = {k: c for k, c in ocp.items() if k.startswith("jit")}
    out = []
    if "native OCP solve >= 20x faster than (b) SX" in missed:
        bound, own = med(b, "solve_s") / 20, med(a, "ipopt_s")
        kkt = r["ocp"]["native_ipopt_timing_s"]["ComputeSearchDirection"]
        room = (
            "so no speed-up of the evaluations can reach it"
            if own >= bound
            else f"so the evaluations would have to fit in {bound - own:.3g} s"
        )
        out.append(
            f"Missed 20x: it needs the native solve <= {bound:.3g} s; IPOPT's own part alone"
            f" takes {own:.3g} s (its KKT solves by MUMPS {kkt:.3g} s), {room} (now"
            f" {med(a, 'nlp_eval_s'):.3g} s). Reaching it needs a faster KKT solver than MUMPS"
            " (HSL MA27/MA57 are not in CasADi's wheel) or a structure-exploiting OCP solver,"
            " as well as cheaper evaluations."
        )
    if "native OCP solve faster than (c) JIT (compile excluded)" in missed:
        parts = {"native": a, **jits}
        noise = any(overlaps(a, c) for c in jits.values())
        out.append(
            "Missed vs the JIT: evaluations "
            + ", ".join(f"{k} {med(c, 'nlp_eval_s'):.3g} s" for k, c in parts.items())
            + "; IPOPT's own part "
            + ", ".join(f"{k} {med(c, 'ipopt_s'):.3g} s" for k, c in parts.items())
            + " (the same iterations and KKT systems: differences there are noise and CasADi's"
            " per-call overhead outside its function timers)."
            + (
                " The min–max ranges overlap: the order is within the machine's noise."
                if noise
                else ""
            )
        )
    if "batched native dynamics >= 5x faster than NumPy" in missed:
        ops = floor[DYNAMICS_KERNEL]["ops"]["total"]
        numpy_ns = med(dyn["contenders"]["numpy"], "ns_per_point")
        out.append(
            f"Missed 5x vs NumPy: NumPy runs each of the kernel's {ops} operations as one pass"
            f" over all {dyn['points']:,} points, {numpy_ns / ops:.3g} ns per operation and point;"
            f" the native kernel runs at {floor[DYNAMICS_KERNEL]['ratio']:.2f}x its floor."
        )
    if "batched native dynamics within 2x of the floor" in missed:
        f = floor[DYNAMICS_KERNEL]
        out.append(
            f"Missed 2x of the floor: the floor does the same {f['arithmetic_ops']} operations"
            f" but stores one value per point, the kernel all {r['dynamics']['kernel']}'s"
            " outputs; compare them per point in the table."
        )
    if "warm end-to-end solve <= 2 s" in missed:
        out.append(
            f"Missed warm solve: it includes importing pumptrack, CasADi and NumPy"
            f" ({med(pipe['import']):.3g} s of {med(pipe['solve_warm']):.3g} s)."
        )
    return out


def dynamics_notes(r: dict) -> list[str]:
    """Agreement of the dynamics contenders and what the floor counts."""
    dyn = r["dynamics"]
    api, alone = dyn["contenders"]["native"], dyn["contenders"][f"kernel_{dyn['kernel']}"]
    agree = dyn["max_rel_diff_vs_native"]
    return [
        f"evaluate() (the raw batch API, without input checks) allocates its output on every"
        f" call: {api['page_faults']['median']:.0f} page faults per call against"
        f" {alone['page_faults']['median']:.0f} for the kernel alone into a reused array, and"
        f" {med(api, 'ns_per_point') - med(alone, 'ns_per_point'):.3g} ns per point more; how"
        " much depends on whether Linux hands out huge pages.",
        "Dynamics outputs agree with native to "
        + ", ".join(f"{k} {v:.1e}" for k, v in agree.items())
        + " (max abs. difference / max |output|). The floor (bench/floor.c) counts a power as"
        " one multiplication and a negation as one addition, as the operation count does;"
        " sin/cos of one angle merge into one sincos call in both.",
    ]


def notes(r: dict) -> list[str]:
    """What the figures say, and why a missed target is missed."""
    return ocp_notes(r) + miss_notes(r) + dynamics_notes(r)


def cpu_model() -> str:
    """The CPU's model name from /proc/cpuinfo (or the platform's guess)."""
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown"


def source_version() -> str:
    """The repository's commit, "-dirty" when the working tree has changes (or "unknown")."""
    git = ["git", "describe", "--always", "--dirty"]
    with contextlib.suppress(OSError):
        proc = subprocess.run(git, cwd=REPO, capture_output=True, text=True)
        if proc.returncode == 0:
            return proc.stdout.strip()
    return "unknown"


def machine() -> dict:
    """Where the benchmark ran, and on which sources."""
    cc = subprocess.run([*native.compiler(), "--version"], capture_output=True, text=True)
    return {
        "commit": source_version(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": len(os.sched_getaffinity(0)),
        "python": platform.python_version(),
        "casadi": ca.__version__,
        "numpy": np.__version__,
        "compiler": (cc.stdout.splitlines() or ["unknown"])[0],
        "platform": platform.platform(),
        "date": datetime.now(UTC).strftime("%Y-%m-%d %H:%M UTC"),
    }


def fmt(s: Stat, unit: str = "") -> str:
    """'median (min–max) unit' with three significant digits; the value alone for one run."""
    spread = f" ({s['min']:.3g}–{s['max']:.3g})" if s["n"] > 1 else ""
    return f"{s['median']:.3g}{spread}{unit}"


def ocp_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 1."""
    rows = []
    for c in r["ocp"]["contenders"].values():
        split = f"evals {fmt(c['nlp_eval_s'])} s, IPOPT {fmt(c['ipopt_s'])} s"
        extra = f"; compile {fmt(c['compile_s'])} s" if "compile_s" in c else ""
        same = "" if c["same_objective"] and c["success"] else " **objective differs / failed**"
        rows.append(
            [
                f"OCP N={r['ocp']['N']}: {c['label']}",
                fmt(c["solve_s"], " s"),
                f"{c['speedup']['solve_s']:.3g}x",
                f"set-up {fmt(c['setup_s'])} s{extra}; {split}; {c['iterations']['median']:.0f} it;"
                f" J = {c['objective']:.6f}{same}",
            ]
        )
    probe = r["ocp"]["jit_expanded_probe"]
    if "compile_s" in probe:
        rows.append(
            [
                f"OCP N={probe['N']}: JIT of the expanded SX NLP, compile",
                f"{probe['compile_s']:.3g} s",
                "-",
                f"{probe['source_bytes'] / 1e6:.3g} MB of C",
            ]
        )
    return rows


def dynamics_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmarks 2 and 3."""
    dyn, floor = r["dynamics"], r["floor"]
    labels = {
        "native": "native C, evaluate() (batched)",
        f"kernel_{dyn['kernel']}": "native C kernel alone, output reused",
        "numpy": "NumPy fallback, evaluate()",
        "casadi_map": "CasADi SX, mapped, from/to NumPy",
    }
    rows = [
        [
            f"{dyn['kernel']} x {dyn['points']:,} points: {labels[k]}",
            fmt(c["ns_per_point"], " ns/pt"),
            f"{c['speedup']:.3g}x",
            f"vs NumPy; {c['page_faults']['median']:.0f} page faults per call",
        ]
        for k, c in dyn["contenders"].items()
    ]
    rows += [
        [f"one point from Python: {k}", fmt(s, " us"), "-", "native"]
        for k, s in dyn["single_call_us"].items()
    ]
    rows += [
        [
            f"floor of {k}",
            fmt(f["floor_ns"], " ns/pt"),
            f"{f['ratio']:.3g}x",
            f"kernel alone {fmt(f['kernel_ns'])} ns/pt / floor; {f['arithmetic_ops']} arithmetic"
            f" ops, {f['sin_cos_calls']} sin/cos",
        ]
        for k, f in floor.items()
    ]
    return rows


def pipeline_rows(r: dict) -> list[list[str]]:
    """Table rows of benchmark 4."""
    pipe = r["pipeline"]
    args = "".join(f" {a}" for a in pipe["solve_args"])
    labels = {
        "derive": "python -m derive --out tmp",
        "cffi_build": "cffi build (empty cache)",
        "solve_cold": f"python -m pumptrack.solve --quiet{args}, cold cache",
        "solve_warm": f"python -m pumptrack.solve --quiet{args}, warm cache",
        "import": "python -c 'import pumptrack.solve'",
    }
    rows = []
    for key, label in labels.items():
        entry = pipe[key]
        if "skipped" in entry:
            rows.append([label, "skipped", "-", entry["skipped"]])
            continue
        detail = f"compile alone {fmt(entry['compile_s'])} s" if "compile_s" in entry else ""
        rows.append([label, fmt(entry["wall_s"], " s"), "-", detail])
    return rows


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    return "\n".join(lines + ["| " + " | ".join(row) + " |" for row in rows])


def markdown(r: dict) -> str:
    """results.md: the machine, one table of all figures, the targets, the notes."""
    m = r["machine"]
    rows = ocp_rows(r) + dynamics_rows(r) + pipeline_rows(r)
    return "\n".join(
        [
            "# pumptrack benchmarks",
            "",
            f"Machine: {m['cpu']}, {m['cores']} cores ({m['cores_usable']} usable); Python"
            f" {m['python']}, CasADi {m['casadi']}, NumPy {m['numpy']}; {m['compiler']};"
            f" {m['platform']}; {m['date']}; sources {m['commit']}.",
            f"Runs: {r['plan']['repeats']} per contender, alternating in one process; median"
            f" (min–max){'; --quick sizes' if r['plan']['quick'] else ''}. Speed-ups: baseline"
            " median / median (OCP: vs (b) SX; dynamics: vs NumPy; floor: native / floor).",
            "",
            table(["benchmark", "median (min–max)", "ratio", "details"], rows),
            "",
            table(
                ["target", "measured", "status"],
                [[t["target"], t["measured"], t["status"]] for t in r["targets"]],
            ),
            "",
            "Notes:",
            "",
            *[f"- {n}" for n in r["notes"]],
            "",
        ]
    )


def run(plan: Plan) -> dict:
    """All four benchmarks, the targets and the notes."""
    results: dict = {
        "machine": machine(),
        "plan": {
            "quick": plan.quick,
            "repeats": plan.repeats,
            "N": plan.settings.N,
            "points": plan.points,
            "jit_flags": list(plan.jit_flags),
        },
    }
    with tempfile.TemporaryDirectory(prefix="pumptrack-bench-") as tmp:
        results["ocp"] = ocp_bench(plan, Path(tmp))
        results["dynamics"], results["floor"] = dynamics_bench(plan, Path(tmp))
        results["pipeline"] = pipeline_bench(plan, Path(tmp))
    results["targets"] = targets(results)
    results["notes"] = notes(results)
    return results


def main(argv: list[str] | None = None) -> int:
    """Run the benchmarks and write results.json and results.md."""
    p = argparse.ArgumentParser(
        prog="python -m pumptrack.bench", description=__doc__.split("\n")[0]
    )
    p.add_argument("--quick", action="store_true", help="tiny sizes, one repeat (for the test)")
    p.add_argument("--repeats", type=int, help="runs per contender (default: 7; --quick: 1)")
    p.add_argument("--out", type=Path, default=REPO / "bench", help="output folder")
    args = p.parse_args(argv)
    if args.repeats is not None and args.repeats < 1:
        p.error("--repeats must be at least 1")
    results = run(plan_for(args.quick, args.repeats))
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    (args.out / "results.md").write_text(markdown(results), encoding="utf-8")
    print(markdown(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())

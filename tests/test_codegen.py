"""Generated code: fresh, deterministic, and numerically equal to the SymPy expressions."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive.emit import apply_cse, input_hash
from derive.kernels import TRIL, Kernel, Z
from derive.model import PARAMS
from pumptrack import dynamics
from pumptrack.sources import GENERATED, REPO

PARAM_SETS = [(15.0, 80.0, 9.8067, 3.0, 1.0, 3.0), (9.0, 55.0, 9.81, 4.0, 1.5, 1.0)]
N_POINTS = 10_000


def test_generated_is_fresh_and_independent_of_hash_seed(tmp_path: Path) -> None:
    """Regenerating (with another hash seed) gives the committed files byte for byte."""
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    subprocess.run(
        [sys.executable, "-m", "derive", "--out", str(tmp_path)],
        cwd=REPO,
        env=env,
        check=True,
        capture_output=True,
    )
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == sorted(p.name for p in GENERATED.iterdir() if p.is_file())
    for name in names:
        fresh = (tmp_path / name).read_bytes()
        committed = (GENERATED / name).read_bytes()
        assert fresh == committed, f"generated/{name} is stale: run 'make derive'"


def test_banner_names_generator_and_input_hash() -> None:
    digest = input_hash()
    for path in GENERATED.iterdir():
        head = path.read_text()[:600]
        if path.name == "appendix_a_check.json":
            assert '"symbolic": "agree"' in path.read_text()
        elif path.suffix == ".json":
            assert digest in head
        else:
            assert "DO NOT EDIT" in head and "python -m derive" in head and digest in head


def _points(seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo, hi = [0, -3, 0.2, -2, -10], [2 * np.pi, 3, 0.7, 2, 30]
    return rng.uniform(lo, hi, size=(N_POINTS, 5))


def _reference(kernel: Kernel, z: np.ndarray, p: tuple[float, ...]) -> np.ndarray:
    """Direct (non-CSE) SymPy evaluation."""
    cols = _lambdified(kernel)(z.T, p)
    return np.stack([np.broadcast_to(c, z.shape[:1]) for c in cols], axis=1)


_LAMBDIFIED: dict[str, object] = {}


def _lambdified(kernel: Kernel):
    if kernel.name not in _LAMBDIFIED:
        _LAMBDIFIED[kernel.name] = sp.lambdify((Z, PARAMS), list(kernel.outputs), "numpy")
    return _LAMBDIFIED[kernel.name]


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference per output column, relative to that column's largest magnitude.

    A column that vanishes analytically (d phi''/du on a round torus, lam = 1, is zero up to
    rounding) is measured against 1e-2 of the kernel's largest output instead of its own
    rounding noise.
    """
    col = np.max(np.abs(b), axis=0)
    scale = np.maximum(col, 1e-2 * np.max(col))
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


@pytest.mark.parametrize("name", ["rhs", "rhs_jac", "phidd_hess", "kinematics"])
def test_native_python_and_sympy_agree(kernels: list[Kernel], name: str) -> None:
    kernel = next(k for k in kernels if k.name == name)
    for seed, p in enumerate(PARAM_SETS):
        z = _points(seed)
        ref = _reference(kernel, z, p)
        for backend in ("native", "python"):
            got = dynamics.evaluate(name, z, np.array(p), backend)
            assert _rel(got, ref) < 1e-12, f"{name} on {backend}, parameters {p}"


def test_cse_reduces_and_preserves_value(kernels: list[Kernel]) -> None:
    """CSE'd and plain expressions give the same numbers, and CSE shrinks the count."""
    kernel = next(k for k in kernels if k.name == "rhs")
    cse = apply_cse(kernel)
    assert cse.ops_after["total"] < cse.ops_before["total"]
    point = (0.7, 1.1, 0.4, 0.3, 5.0, *PARAM_SETS[0])
    subs = {s: sp.Float(v, 30) for s, v in zip(Z + PARAMS, point, strict=True)}
    values = {}
    for sym, expr in cse.temporaries:
        values[sym] = expr.xreplace(values | subs).evalf(30)
    got = [float(e.xreplace(values | subs).evalf(30)) for e in cse.outputs]
    want = [float(e.xreplace(subs).evalf(30)) for e in kernel.outputs]
    assert got == pytest.approx(want, rel=1e-14)


def test_jacobian_and_hessian_match_central_differences() -> None:
    z = _points(7)[:200]
    p = np.array(PARAM_SETS[0])
    eps = 1e-6
    jac = dynamics.evaluate("rhs_jac", z, p, "native")[:, 4:].reshape(-1, 4, 5)
    hess_packed = dynamics.evaluate("phidd_hess", z, p, "native")
    grad = hess_packed[:, 1:6]
    for a in range(5):
        dz = np.zeros(5)
        dz[a] = eps
        f_plus = dynamics.evaluate("rhs", z + dz, p, "native")
        f_minus = dynamics.evaluate("rhs", z - dz, p, "native")
        fd = (f_plus - f_minus) / (2 * eps)
        np.testing.assert_allclose(jac[:, :, a], fd, rtol=1e-6, atol=1e-6)
        g_plus = dynamics.evaluate("phidd_hess", z + dz, p, "native")[:, 1:6]
        g_minus = dynamics.evaluate("phidd_hess", z - dz, p, "native")[:, 1:6]
        fd_h = (g_plus - g_minus) / (2 * eps)
        for n, (i, j) in enumerate(TRIL):
            if j == a:
                np.testing.assert_allclose(hess_packed[:, 6 + n], fd_h[:, i], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(jac[:, 1, :], grad, rtol=1e-12, atol=1e-12)

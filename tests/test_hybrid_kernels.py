"""The generated hybrid kernels: native and Python agree, the emitted Jacobians are the
derivatives (central differences), and they run on CasADi SX with exact AD (what an OCP needs)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pumptrack import layout, tracks
from pumptrack.hybrid_model import HybridModel, hybrid_module
from pumptrack.scenarios import roller_benchmark as bench
from tests.conftest import needs_native

P = bench.PARAMS


def _points(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(0, 6, n), rng.uniform(-9, 9, n), rng.uniform(0, 0.5, n), rng.uniform(-3, 3, n),
        rng.uniform(0.28, 0.6, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-8, 30, n),
    ])  # fmt: skip


@needs_native
@pytest.mark.parametrize("track_name", ["rollers", "paper"])
def test_native_and_python_agree(track_name: str) -> None:
    track = tracks.load(track_name)
    native, python = HybridModel(track, P, "native"), HybridModel(track, P, "python")
    assert native.backend == "native" and python.backend == "python"
    z = _points(300, 1)
    for kernel in hybrid_module().KERNELS:
        a, b = native.hybrid(kernel, z, 0.3), python.hybrid(kernel, z, 0.3)
        assert a.shape == (300, layout.n_out_hybrid(kernel))
        np.testing.assert_allclose(a, b, rtol=1e-11, atol=1e-9, err_msg=kernel)


def _central(model: HybridModel, kernel: str, block: str, z: np.ndarray, n_vars: int, e: float):
    """d(outputs of block)/dz[:n_vars] by central differences (the jet re-evaluated at s)."""
    cols = []
    for j in range(n_vars):
        step = 1e-6 * max(1.0, abs(z[j]))
        hi, lo = z.copy(), z.copy()
        hi[j] += step
        lo[j] -= step
        diff = model.hybrid(kernel, hi, e)[0] - model.hybrid(kernel, lo, e)[0]
        cols.append(diff / (2 * step))
    offset, length = layout.HYBRID_KERNEL_OUTPUTS[kernel][block]
    return np.array(cols).T[offset : offset + length]


def test_emitted_jacobians_are_the_derivatives() -> None:
    model = HybridModel(tracks.load("rollers"), P, "python")
    for z in _points(5, 2):
        jac = model.hybrid("flight_rhs_jac", z)[0]
        df = jac[layout.N_FLIGHT :].reshape(layout.N_FLIGHT, layout.N_FLIGHT_Z)
        np.testing.assert_allclose(df, _central(model, "flight_rhs", "f", z, 7, 0.0),
                                   rtol=1e-6, atol=1e-6)  # fmt: skip
        z[layout.FLIGHT_GAP] = 0.0
        z[layout.FLIGHT_DGAP] = -abs(z[layout.FLIGHT_DGAP]) - 0.1
        out = model.hybrid("impact_jac", z, 0.6)[0]
        dplus = out[2:].reshape(2, layout.N_FLIGHT)
        fd = np.vstack([_central(model, "impact", b, z, 6, 0.6) for b in ("ds_plus", "dgap_plus")])
        np.testing.assert_allclose(dplus, fd, rtol=1e-6, atol=1e-6)


def test_kernels_run_on_casadi_sx_with_exact_derivatives() -> None:
    """The flight dynamics and the impact map as CasADi functions: AD Jacobians equal the
    emitted ones, so a multi-phase OCP can take them (exact Hessians by AD too)."""
    track = tracks.load("rollers")
    module = hybrid_module()
    z = ca.SX.sym("z", layout.N_FLIGHT_Z)
    params, restitution = list(P.as_array()), [0.6]

    def function(kernel: str) -> ca.Function:
        jet = track.jet_ns(layout.HYBRID_KERNEL_JET_ORDER[kernel], z[0], ca)
        return ca.Function(kernel, [z], [ca.vertcat(*getattr(module, kernel)(
            z, jet, params, restitution, ca))])  # fmt: skip

    rhs, impact = function("flight_rhs"), function("impact")
    jac_rhs = ca.Function("j", [z], [ca.jacobian(rhs(z), z)])
    jac_impact = ca.Function("ji", [z], [ca.jacobian(impact(z)[:2], z)])
    model = HybridModel(track, P, "python")
    for point in _points(5, 3):
        emitted = model.hybrid("flight_rhs_jac", point)[0][layout.N_FLIGHT :]
        np.testing.assert_allclose(np.array(jac_rhs(point)).ravel(), emitted, rtol=1e-12,
                                   atol=1e-12)  # fmt: skip
        point[layout.FLIGHT_GAP] = 0.0
        emitted = model.hybrid("impact_jac", point, 0.6)[0][2:].reshape(2, layout.N_FLIGHT)
        np.testing.assert_allclose(np.array(jac_impact(point))[:, : layout.N_FLIGHT], emitted,
                                   rtol=1e-10, atol=1e-10)  # fmt: skip

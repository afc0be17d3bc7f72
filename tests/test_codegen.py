"""Generated code: fresh, deterministic, and numerically equal to the SymPy expressions.

The generic kernels take (z, jet, p). On the paper's track they are compared with SymPy twice:
the kernels' own (non-CSE) expressions fed with the jet of SymPy's derivatives of c(phi), n(phi),
and the generic s'' put on the concrete torus (``on_path``) and differentiated there, which
shares neither the jet nor the implicit differentiation with the generated code. On the other
built-in tracks the native and Python backends must agree.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive.emit import input_hash
from derive.mechanics import PARAMS, Mechanics, Z, dl, ds, jet_symbols, l, on_path, u
from pumptrack import Params, dynamics, layout, tracks
from pumptrack.codegen.emit import Kernel, apply_cse
from pumptrack.sources import GENERATED, REPO, generated_module
from pumptrack.tracks import symbolic

#: (physical parameters, paper-track parameters): Table I, and a lighter, rounder torus.
PAPER_CASES = [
    (Params(), {"R": 3.0, "r": 1.0, "lam": 3.0}),
    (Params(m_b=9, m_r=55, g_grav=9.81), {"R": 4.0, "r": 1.5, "lam": 1.5}),
]
MECHANICS_KERNELS = ("rhs", "rhs_jac", "sdd_hess", "kinematics", "contact")
N_POINTS = 10_000


@pytest.mark.slow  # regenerates everything (python -m derive): half a minute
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
    for builtin in tracks.builtin_names():
        if tracks.spec_of(builtin).geometry != "samples":
            assert f"pumptrack_jet_{builtin}.c" in names and f"pumptrack_jet_{builtin}.py" in names
    for name in names:
        fresh = (tmp_path / name).read_bytes()
        committed = (GENERATED / name).read_bytes()
        assert fresh == committed, f"generated/{name} is stale: run 'make derive'"


def test_banner_names_generator_and_input_hash() -> None:
    digest = input_hash()
    files = [p for p in GENERATED.iterdir() if p.is_file()]
    names = {p.name for p in files}
    assert {"pumptrack_layout.h", "pumptrack_jets.h", "pumptrack_model.c"} <= names
    for path in files:
        head = path.read_text()[:600]
        if path.name == "appendix_a_check.json":
            assert '"symbolic": "agree"' in path.read_text()
            assert '"symbolic": "differ"' not in path.read_text()
        elif path.suffix == ".json":
            assert digest in head
        else:
            assert "DO NOT EDIT" in head and "python -m derive" in head and digest in head


def test_layout_header_matches_layout_module() -> None:
    """generated/pumptrack_layout.h spells out exactly pumptrack.layout's numbers."""
    text = (GENERATED / "pumptrack_layout.h").read_text()
    for name, value in layout.c_header_defines():
        assert f"#define {name} {value}\n" in text
    module = generated_module()
    path = ("contact_jac", "contact_hess")
    assert module.KERNELS == MECHANICS_KERNELS + path + tuple(layout.LOSSY_KERNELS.values())
    for kernel in module.KERNELS:
        assert module.N_OUT[kernel] == layout.n_out(kernel)


# --- points, SymPy references -------------------------------------------------------------


def _points(seed: int, extent: float = 2 * np.pi, n: int = N_POINTS) -> np.ndarray:
    """Random z = (s, s', l, l', u) with s over one lap (or the length) of a track."""
    rng = np.random.default_rng(seed)
    lo, hi = [0, -3, 0.2, -2, -10], [extent, 3, 0.7, 2, 30]
    return rng.uniform(lo, hi, size=(n, 5))


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """Largest difference per output column, relative to that column's largest magnitude.

    A column that vanishes analytically (an entry of a jet that is zero on this track, say) is
    measured against 1e-2 of the largest output instead of its own rounding noise.
    """
    col = np.max(np.abs(b), axis=0)
    scale = np.maximum(col, 1e-2 * np.max(col))
    return float(np.max(np.max(np.abs(a - b), axis=0) / scale))


def _columns(cols: list, n: int) -> np.ndarray:
    return np.stack([np.broadcast_to(np.asarray(c, dtype=float), (n,)) for c in cols], axis=1)


@pytest.fixture(scope="module")
def sympy_jets():
    """name -> (s, values) -> jet (n, N_JET) from SymPy's derivatives of the track's c, n, nu."""
    cache: dict[str, object] = {}

    def jet(name: str, s: np.ndarray, values: dict[str, float]) -> np.ndarray:
        if name not in cache:
            track = symbolic.build(tracks.spec_of(name))
            dc, dn, dnu = [track.c], [track.n], [track.nu]
            for _ in range(layout.JET_ORDER):
                dc.append(dc[-1].diff(track.s))
                dn.append(dn[-1].diff(track.s))
            for _ in range(layout.NU_ORDER):
                dnu.append(dnu[-1].diff(track.s))
            entries: list[sp.Expr] = [sp.S.Zero] * layout.N_JET
            for k in range(layout.JET_ORDER + 1):
                for i in range(3):
                    entries[layout.jet_c(k, i)] = dc[k][i]
                    entries[layout.jet_n(k, i)] = dn[k][i]
                    if k <= layout.NU_ORDER:
                        entries[layout.jet_nu(k, i)] = dnu[k][i]
            fn = sp.lambdify((track.s, track.params), entries, "numpy")
            cache[name] = (fn, [p.name for p in track.params])
        fn, names = cache[name]
        return _columns(fn(s, [values[k] for k in names]), s.shape[0])

    return jet


_LAMBDIFIED: dict[str, object] = {}


def _kernel_reference(kernel: Kernel, z: np.ndarray, jet: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Direct (non-CSE) SymPy evaluation of a generic kernel at z with the given jet."""
    if kernel.name not in _LAMBDIFIED:
        _LAMBDIFIED[kernel.name] = sp.lambdify((Z, jet_symbols(), PARAMS), list(kernel.outputs))
    return _columns(_LAMBDIFIED[kernel.name](z.T, jet.T, p), z.shape[0])


@pytest.fixture(scope="module")
def paper_concrete(mech: Mechanics):
    """s'', its gradient and packed Hessian in (phi, phi', l, l', u) on the SymPy torus.

    A function of (z.T, p, (R, r, lam)) returning the sdd_hess layout.
    """
    track = symbolic.build(tracks.spec_of("paper"))
    acc = on_path(mech.s_ddot, track.c, track.n, track.s)
    assert not acc.free_symbols & set(jet_symbols())
    z = (track.s, ds, l, dl, u)
    grad = [acc.diff(a) for a in z]
    hess = [grad[j].diff(z[i]) for i, j in layout.TRIL]
    fn = sp.lambdify((z, PARAMS, track.params), [acc, *grad, *hess], "numpy")
    names = [p.name for p in track.params]
    return lambda zz, p, values: _columns(fn(zz.T, p, [values[k] for k in names]), zz.shape[0])


# --- generated jets -----------------------------------------------------------------------


@pytest.mark.slow  # SymPy's jets, lambdified
@pytest.mark.parametrize("case", range(len(PAPER_CASES)))
def test_paper_and_rollers_jets_equal_sympy_derivatives(sympy_jets, case: int) -> None:
    """track.jet (generated raw kernels, composition) on both backends = SymPy's c, n, nu jets."""
    cases = (("paper", PAPER_CASES[case][1]), ("rollers", {"A": 0.2 + 0.1 * case, "k": 2.0 - case}))
    for name, values in cases:
        track = tracks.load(name, values)
        s = _points(case, track.extent)[:, 0]
        want = sympy_jets(name, s, track.parameters)
        for backend in ("native", "python"):
            got = track.jet(s, layout.JET_ORDER | layout.JET_WITH_NORMAL, backend)
            assert got.shape == (s.shape[0], layout.N_JET)
            assert _rel(got, want) < 1e-12, f"jet of {name} on {backend}, {values}"


def test_banked_jet_of_the_oval() -> None:
    """The oval's composed jet: backends agree, n is the unit banked normal, and each entry is
    the derivative of the one below it (4th-order central differences of the jet itself)."""
    track = tracks.load("oval")
    s = _points(3, track.extent, 2000)[:, 0]
    jet = track.jet(s, layout.JET_ORDER, "native")
    assert _rel(track.jet(s, layout.JET_ORDER, "python"), jet) < 1e-12

    def block(j: np.ndarray, which, k: int) -> np.ndarray:
        return j[:, [which(k, i) for i in range(3)]]

    c1, n0 = block(jet, layout.jet_c, 1), block(jet, layout.jet_n, 0)
    np.testing.assert_allclose(np.sum(n0 * n0, axis=1), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.sum(n0 * c1, axis=1), 0.0, rtol=0, atol=1e-13)
    sym = symbolic.build(tracks.spec_of("oval"))
    n_fn = sp.lambdify((sym.s, sym.params), list(sym.n), "numpy")
    values = [track.parameters[p.name] for p in sym.params]
    np.testing.assert_allclose(n0, _columns(n_fn(s, values), s.shape[0]), rtol=0, atol=1e-14)
    c_fn = sp.lambdify((sym.s, sym.params), list(sym.c), "numpy")
    c0 = block(jet, layout.jet_c, 0)
    np.testing.assert_allclose(c0, _columns(c_fn(s, values), s.shape[0]), rtol=0, atol=1e-13)

    # Fourth order: the error falls 16-fold per halving (measured 1.2e-9 here, 2e-8 at 5e-4).
    step = 2.5e-4
    shifted = {k: track.jet(s + k * step, layout.JET_ORDER, "native") for k in (-2, -1, 1, 2)}
    for which in (layout.jet_c, layout.jet_n):
        for k in range(layout.JET_ORDER):
            f = {d: block(j, which, k) for d, j in shifted.items()}
            fd = (f[-2] - 8 * f[-1] + 8 * f[1] - f[2]) / (12 * step)
            exact = block(jet, which, k + 1)
            scale = np.max(np.abs(exact))
            assert np.max(np.abs(fd - exact)) < 1e-8 * scale, (which.__name__, k)


# --- generic kernels ----------------------------------------------------------------------


@pytest.mark.slow  # the kernels fixture (10 s of SymPy) and 10,000-point lambdified references
@pytest.mark.parametrize("name", MECHANICS_KERNELS)
def test_native_python_and_sympy_agree_on_the_paper(
    kernels: list[Kernel], sympy_jets, name: str
) -> None:
    kernel = next(k for k in kernels if k.name == name)
    for seed, (params, values) in enumerate(PAPER_CASES):
        track = tracks.load("paper", values)
        z = _points(seed)
        p = params.as_array()
        ref = _kernel_reference(kernel, z, sympy_jets("paper", z[:, 0], values), p)
        for backend in ("native", "python"):
            got = dynamics.evaluate(name, z, p, backend, track)
            assert got.shape == (N_POINTS, layout.n_out(name))
            assert _rel(got, ref) < 1e-12, f"{name} on {backend}, parameters {params}, {values}"


@pytest.mark.slow  # s'' differentiated twice on the SymPy torus
def test_paper_acceleration_and_derivatives_equal_the_concrete_torus(paper_concrete) -> None:
    """s'', d s''/dz and d2 s''/dz2 of the generated kernels = SymPy on the torus directly."""
    for seed, (params, values) in enumerate(PAPER_CASES):
        track = tracks.load("paper", values)
        z = _points(10 + seed)
        p = params.as_array()
        want = paper_concrete(z, p, values)
        for backend in ("native", "python"):
            hess = dynamics.evaluate("sdd_hess", z, p, backend, track)
            assert _rel(hess, want) < 1e-12, f"sdd_hess on {backend}, {params}, {values}"
            f = dynamics.evaluate("rhs", z, p, backend, track)
            assert _rel(f[:, layout.ROW_ACC : layout.ROW_ACC + 1], want[:, :1]) < 1e-12
            jac = dynamics.evaluate("rhs_jac", z, p, backend, track)[:, layout.N_STATE :]
            grad = jac.reshape(-1, layout.N_STATE, layout.N_Z)[:, layout.ROW_ACC]
            assert _rel(grad, want[:, 1 : 1 + layout.N_Z]) < 1e-12


@pytest.mark.parametrize(
    "track_name", ["rollers", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
@pytest.mark.parametrize("name", MECHANICS_KERNELS)
def test_native_and_python_agree_on_other_tracks(track_name: str, name: str) -> None:
    track = tracks.load(track_name)
    z = _points(5, track.extent)
    for params in (Params(), Params(m_b=9, m_r=55, g_grav=9.81)):
        p = params.as_array()
        native = dynamics.evaluate(name, z, p, "native", track)
        python = dynamics.evaluate(name, z, p, "python", track)
        assert np.all(np.isfinite(python))
        assert _rel(native, python) < 1e-12, f"{name} on {track_name}, {params}"


@pytest.mark.slow  # the kernels fixture
def test_composition_kernels_equal_sympy(kernels: list[Kernel]) -> None:
    """normalise_jet, upright_jet and banked_jet (generated Python) at random jets."""
    module = generated_module()
    rng = np.random.default_rng(11)
    n = 500
    for name in ("normalise_jet", "upright_jet", "banked_jet"):
        kernel = next(k for k in kernels if k.name == name)
        inputs = [rng.uniform(-1, 1, (len(syms), n)) for _, syms in kernel.args]
        if name == "upright_jet":  # a unit tangent t, not vertical, and its derivatives
            inputs[0][:3] /= np.linalg.norm(inputs[0][:3], axis=0)
        fn = sp.lambdify([syms for _, syms in kernel.args], list(kernel.outputs), "numpy")
        want = _columns(fn(*inputs), n)
        got = _columns(getattr(module, name)(*inputs, np), n)
        assert got.shape == (n, len(kernel.outputs))
        assert _rel(got, want) < 1e-12, name


@pytest.mark.slow  # the kernels fixture
def test_cse_reduces_and_preserves_value(kernels: list[Kernel]) -> None:
    """CSE'd and plain expressions give the same numbers, and CSE shrinks the count."""
    for name in ("rhs", "normalise_jet"):
        kernel = next(k for k in kernels if k.name == name)
        cse = apply_cse(kernel)
        assert cse.ops_after["total"] < cse.ops_before["total"]
        rng = np.random.default_rng(1)
        symbols = [s for _, syms in kernel.args for s in syms]
        subs = {s: sp.Float(rng.uniform(0.5, 2.0), 30) for s in symbols}
        values: dict = {}
        for sym, expr in cse.temporaries:
            values[sym] = expr.xreplace(values | subs).evalf(30)
        got = [float(e.xreplace(values | subs).evalf(30)) for e in cse.outputs]
        want = [float(e.xreplace(subs).evalf(30)) for e in kernel.outputs]
        assert got == pytest.approx(want, rel=1e-14)
        assert len(set(want)) > 1  # not a vacuous comparison of constants


@pytest.mark.parametrize("track_name", ["paper", "oval"])
def test_jacobian_and_hessian_match_central_differences(track_name: str) -> None:
    track = tracks.load(track_name)
    z = _points(7, track.extent)[:200]
    p = Params().as_array()
    eps = 1e-6

    def run(kernel: str, zz: np.ndarray) -> np.ndarray:
        return dynamics.evaluate(kernel, zz, p, "native", track)

    jac = run("rhs_jac", z)[:, layout.N_STATE :].reshape(-1, layout.N_STATE, layout.N_Z)
    hess_packed = run("sdd_hess", z)
    grad = hess_packed[:, 1 : 1 + layout.N_Z]
    tril = hess_packed[:, 1 + layout.N_Z :]
    for a in range(layout.N_Z):
        dz = np.zeros(layout.N_Z)
        dz[a] = eps
        fd = (run("rhs", z + dz) - run("rhs", z - dz)) / (2 * eps)
        np.testing.assert_allclose(jac[:, :, a], fd, rtol=1e-6, atol=1e-6)
        g_plus = run("sdd_hess", z + dz)[:, 1 : 1 + layout.N_Z]
        g_minus = run("sdd_hess", z - dz)[:, 1 : 1 + layout.N_Z]
        fd_h = (g_plus - g_minus) / (2 * eps)
        for n, (i, j) in enumerate(layout.TRIL):
            if j == a:
                np.testing.assert_allclose(tril[:, n], fd_h[:, i], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(jac[:, layout.ROW_ACC, :], grad, rtol=1e-12, atol=1e-12)

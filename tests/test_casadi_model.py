"""The CasADi functions: native externals against CasADi's AD of the SX fallback, per track."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pumptrack import Params, layout, tracks
from pumptrack.casadi_model import constants, external, model_functions, path_step
from pumptrack.rollout import simulate
from tests.conftest import needs_native

#: (physical parameters, track, track parameters).
CASES = {
    "paper, Table I": (Params(), "paper", None),
    "paper, light rider": (
        Params(m_b=9, m_r=55, g_grav=9.81),
        "paper",
        {"R": 4, "r": 1.5, "lam": 1.5},
    ),
    "rollers": (Params(), "rollers", None),
    "oval": (Params(m_r=70.0), "oval", None),
    "oval-survey": (Params(), "oval-survey", None),
}


def _case(label: str) -> tuple[Params, tracks.Track]:
    params, name, values = CASES[label]
    return params, tracks.load(name, values)


def _states(rng: np.random.Generator, track: tracks.Track, shape=()) -> np.ndarray:
    lo, hi = [0, -3, 0.2, -2], [track.extent, 3, 0.7, 2]
    return rng.uniform(lo, hi, (*shape, 4))


def _derivative_function(fn: ca.Function) -> ca.Function:
    """(x, u, lam) -> (y, dy/dz, d2(lam^T y)/dz2) with z = (x, u), by CasADi AD over fn."""
    x, u, lam = ca.MX.sym("x", 4), ca.MX.sym("u"), ca.MX.sym("lam", 4)
    y = fn(x, u)
    z = ca.vertcat(x, u)
    hess = ca.hessian(ca.dot(lam, y), z)[0]
    return ca.Function("d", [x, u, lam], [y, ca.jacobian(y, z), hess])


def test_cases_cover_every_builtin_track() -> None:
    assert {name for _, name, _ in CASES.values()} == set(tracks.builtin_names())


@needs_native
@pytest.mark.parametrize(
    "label", [c if c != "oval-survey" else pytest.param(c, marks=pytest.mark.slow) for c in CASES]
)
@pytest.mark.parametrize("which", ["ode", "step"])
def test_native_derivatives_match_casadi_ad(label: str, which: str) -> None:
    params, track = _case(label)
    funcs = {b: model_functions(params, 0.01, b, track) for b in ("native", "python")}
    assert funcs["native"].backend == "native" and funcs["python"].backend == "python"
    native, python = (_derivative_function(getattr(funcs[b], which)) for b in funcs)
    rng = np.random.default_rng(3)
    for _ in range(100):
        args = (_states(rng, track), rng.uniform(-10, 30), rng.normal(size=4))
        for got, want in zip(native(*args), python(*args), strict=True):
            got, want = np.array(got), np.array(want)
            assert np.all(np.isfinite(want)) and np.max(np.abs(want)) > 0
            assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


@needs_native
@pytest.mark.parametrize("label", ["paper, Table I", "oval"])
def test_step_matches_simulate_and_backends_are_reported(label: str) -> None:
    params, track = _case(label)
    native = model_functions(params, h=0.02, track=track)
    assert native.backend == "native" and native.h == 0.02
    x0, u = np.array([0.3, 1.2, 0.5, 0.1]), 4.0
    traj = simulate(x0, [u], h=0.02, params=params, track=track)
    np.testing.assert_allclose(np.array(native.step(x0, u)).ravel(), traj.x[1], rtol=1e-14)
    python = model_functions(params, h=0.02, backend="python", track=track)
    assert python.backend == "python"
    np.testing.assert_allclose(np.array(python.step(x0, u)).ravel(), traj.x[1], rtol=1e-12)


def test_rejects_bad_step() -> None:
    with pytest.raises(ValueError, match="step size h must be positive"):
        model_functions(h=-0.01)


@pytest.mark.slow  # the Python backend's step on every track
def test_tracks_and_parameters_change_the_functions() -> None:
    x0, u = np.array([0.3, 1.2, 0.5, 0.1]), 4.0
    steps = [
        np.array(model_functions(p, 0.01, "python", tracks.load(t, v)).step(x0, u)).ravel()
        for p, t, v in CASES.values()
    ]
    for i in range(len(steps)):
        for j in range(i):
            assert np.max(np.abs(steps[i] - steps[j])) > 1e-6, (i, j)


@needs_native
@pytest.mark.parametrize("label", ["paper, Table I", "oval"])
def test_every_external_level_matches_the_sx_derivatives(label: str) -> None:
    """F, jac_F, jac_jac_F, adj1_F and jac_adj1_F of pt_rk4, block by block."""
    params, track = _case(label)
    h = 0.01
    geometry = track.native_geometry()
    assert geometry is not None
    lib, gid = geometry
    ext = external("pt_rk4", lib)
    sx = model_functions(params, h, "python", track).step
    x, u, lam = ca.SX.sym("x", 4), ca.SX.sym("u"), ca.SX.sym("lam", 4)
    z = ca.vertcat(x, u)
    y = sx(x, u)
    jac = ca.jacobian(y, z)
    hess = [ca.hessian(y[i], z)[0] for i in range(4)]
    ref = ca.Function("ref", [x, u, lam], [y, jac, *hess, ca.hessian(ca.dot(lam, y), z)[0]])
    c = constants(params, h, gid)
    assert c.numel() == layout.N_C_STEP and float(c[layout.C_GEOMETRY]) == gid
    n_c = layout.N_C_STEP
    xv, uv, lv = np.array([0.9, 1.3, 0.35, -0.4]), 7.0, np.array([0.3, -1.2, 2.0, 0.7])
    y_ref, j_ref, *h_ref, lh_ref = (np.array(v) for v in ref(xv, uv, lv))
    z4 = np.zeros(4)

    def close(got, want) -> None:
        np.testing.assert_allclose(np.array(got), want, rtol=1e-12, atol=1e-12)

    close(ext(xv, uv, c).full().ravel(), y_ref.ravel())
    jx, ju, jc = ext.jacobian()(xv, uv, c, z4)
    close(jx, j_ref[:, :4])
    close(ju.full().ravel(), j_ref[:, 4])
    assert jc.nnz() == 0
    blocks = ext.jacobian().jacobian()(xv, uv, c, z4, np.zeros((4, 4)), z4, np.zeros((4, n_c)))
    hxx = np.array(blocks[0])  # row i + 4 j, column k: d2 y_i / dx_j dx_k
    for i in range(4):
        close(hxx[i::4, :], h_ref[i][:4, :4])
        close(np.array(blocks[5]).ravel()[i], h_ref[i][4, 4])
    adj_x, adj_u, _ = ext.reverse(1)(xv, uv, c, z4, lv)
    close(adj_x.full().ravel(), j_ref[:, :4].T @ lv)
    close(float(adj_u), j_ref[:, 4] @ lv)
    jadj = ext.reverse(1).jacobian()(xv, uv, c, z4, lv, z4, 0.0, np.zeros(n_c))
    close(jadj[0], lh_ref[:4, :4])
    close(jadj[1].full().ravel(), lh_ref[:4, 4])
    close(jadj[4], j_ref[:, :4].T)
    close(float(jadj[6]), lh_ref[4, 4])
    close(jadj[9].full().ravel(), j_ref[:, 4])


@needs_native
@pytest.mark.parametrize("label", ["paper, Table I", "oval"])
@pytest.mark.parametrize("n", [1, 7])
def test_native_horizon_matches_the_mapped_step(label: str, n: int) -> None:
    """pt_rk4_horizon and its derivatives equal the per-interval step mapped over n columns."""
    params, track = _case(label)
    funcs = [model_functions(params, 0.02, b, track).horizon(n) for b in ("native", "python")]
    X, U, lam = ca.MX.sym("X", 4, n), ca.MX.sym("U", 1, n), ca.MX.sym("lam", 4, n)
    w = ca.vertcat(ca.vec(X), ca.vec(U))
    derivs = []
    for f in funcs:
        y = f(X, U)
        hess = ca.hessian(ca.dot(lam, y), w)[0]
        derivs.append(ca.Function("d", [X, U, lam], [y, ca.jacobian(y, w), hess]))
    rng = np.random.default_rng(n)
    args = (_states(rng, track, (n,)).T, rng.uniform(-10, 30, (1, n)), rng.normal(size=(4, n)))
    for got, want in zip(derivs[0](*args), derivs[1](*args), strict=True):
        got, want = np.array(got), np.array(want)
        assert np.max(np.abs(want)) > 0
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


@needs_native
def test_horizons_of_different_lengths_coexist() -> None:
    """Each horizon keeps its own sparsity: built 3 then 5, both Jacobians are right."""
    model = model_functions()
    horizons = {n: model.horizon(n) for n in (3, 5)}
    x = np.tile([[0.2], [1.0], [0.4], [0.0]], (1, 5))
    for n, f in horizons.items():
        X, U = ca.MX.sym("X", 4, n), ca.MX.sym("U", 1, n)
        jac = ca.Function("j", [X, U], [ca.jacobian(f(X, U), ca.vertcat(ca.vec(X), ca.vec(U)))])
        J = np.array(jac(x[:, :n], np.ones((1, n))))
        assert J.shape == (4 * n, 5 * n)
        assert np.count_nonzero(J[:4, 4 : 4 * n]) == 0  # interval 0 ignores the other states
        jx, ju, _ = (np.array(b) for b in model.step.jacobian()(x[:, 0], 1.0, model.h, x[:, 0]))
        np.testing.assert_allclose(J[:4, :4], jx, rtol=1e-14)
        np.testing.assert_allclose(J[:4, 4 * n], ju.ravel(), rtol=1e-14)
    with pytest.raises(ValueError, match="positive integer"):
        model.horizon(0)


def _free_derivatives(fn: ca.Function, n: int) -> ca.Function:
    """(X, U, H, lam) -> (Y, dY/dw, d2(lam . Y)/dw2), w = (X, U, H), of a free-step horizon."""
    X, U, H = ca.MX.sym("X", 4, n), ca.MX.sym("U", 1, n), ca.MX.sym("H", 1, n)
    lam = ca.MX.sym("lam", 4, n)
    y = fn(X, U, H)
    w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(H))
    return ca.Function(
        "d", [X, U, H, lam], [y, ca.jacobian(y, w), ca.hessian(ca.dot(lam, y), w)[0]]
    )


@needs_native
@pytest.mark.parametrize("label", ["paper, Table I", "oval"])
@pytest.mark.parametrize("n", [1, 5])
def test_free_step_derivatives_match_casadi_ad(label: str, n: int) -> None:
    """step(x, u, dt) and horizon_dt(n): native values, Jacobians and Hessians (dt included)
    equal CasADi's AD of the SX step."""
    params, track = _case(label)
    models = [model_functions(params, 0.01, b, track) for b in ("native", "python")]
    rng = np.random.default_rng(10 + n)
    args = (
        _states(rng, track, (n,)).T,
        rng.uniform(-10, 30, (1, n)),
        rng.uniform(0.002, 0.03, (1, n)),
        rng.normal(size=(4, n)),
    )
    if n == 1:  # the single-step function, through a one-column horizon of itself
        fns = [lambda X, U, H, m=m: m.step(X, U, H) for m in models]
    else:
        fns = [m.horizon_dt(n) for m in models]
    for got, want in zip(
        _free_derivatives(fns[0], n)(*args), _free_derivatives(fns[1], n)(*args), strict=True
    ):
        got, want = np.array(got), np.array(want)
        assert np.max(np.abs(want)) > 0
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))


@needs_native
def test_horizon_levels_return_the_same_bits_whatever_ran_before() -> None:
    """The horizon external remembers its last point (csrc/horizon_memo.c): each level (values,
    Jacobian, Lagrangian Hessian) returns the bits it returns from scratch, whichever levels ran
    before it and at which points, and points one part in 1e9 apart in X, U or H each get their
    own numbers, not the memo's."""
    params, track = _case("oval")
    n = 5
    fn = model_functions(params, 0.01, "native", track).horizon_dt(n)
    X, U, H, lam = (
        ca.MX.sym(name, rows, n) for name, rows in (("X", 4), ("U", 1), ("H", 1), ("l", 4))
    )
    y = fn(X, U, H)
    w = ca.vertcat(ca.vec(X), ca.vec(U), ca.vec(H))
    levels = [
        ca.Function("values", [X, U, H, lam], [y]),
        ca.Function("jacobian", [X, U, H, lam], [ca.jacobian(y, w)]),
        ca.Function("hessian", [X, U, H, lam], [ca.hessian(ca.dot(lam, y), w)[0]]),
    ]
    rng = np.random.default_rng(3)
    base = [
        _states(rng, track, (n,)).T,
        rng.uniform(-10, 30, (1, n)),
        rng.uniform(0.005, 0.02, (1, n)),
    ]
    lam_v = rng.normal(size=(4, n))
    points = [base]
    for part in range(3):  # one entry of X, U, H moved by one part in 1e9
        moved = [a.copy() for a in base]
        moved[part].flat[2] *= 1 + 1e-9
        points.append(moved)
    far = [base[0] + 0.1, base[1] + 1.0, base[2] * 1.5]

    def run(level: int, point: list) -> np.ndarray:
        return np.array(levels[level](*point, lam_v))

    fresh = {}
    for level in range(3):
        for i, point in enumerate(points):
            for other in range(3):
                run(other, far)  # the memo now holds another point at every order
            fresh[level, i] = run(level, point)
    for i in range(1, len(points)):
        assert not np.array_equal(fresh[0, i], fresh[0, 0])
        assert not np.array_equal(fresh[2, i], fresh[2, 0])
    for level, i in rng.integers(0, [3, len(points)], size=(60, 2)):
        assert np.array_equal(run(level, points[i]), fresh[level, i]), (level, i)


@needs_native
def test_free_step_derivatives_in_dt_match_finite_differences() -> None:
    """d/dt and d2/dt2 of the native step, and its mixed (x, dt) block, by central differences."""
    model = model_functions(track=tracks.load("oval"))
    d = _free_derivatives(lambda X, U, H: model.step(X, U, H), 1)
    x, u, dt, lam = np.array([0.7, 1.4, 0.42, -0.3]), 6.0, 0.012, np.array([0.3, -1.0, 0.8, 2.0])
    y0, jac, hess = (np.array(v) for v in d(x, u, dt, lam))

    def at(step: float) -> tuple[np.ndarray, ...]:
        return tuple(np.array(v) for v in d(x, u, dt + step, lam)[:2])

    (yp, jp), (ym, jm) = at(1e-6), at(-1e-6)
    np.testing.assert_allclose(jac[:, 5], ((yp - ym) / 2e-6).ravel(), rtol=1e-8, atol=1e-9)
    mixed = lam @ ((jp - jm) / 2e-6)  # d2 (lam . y) / dz dt
    np.testing.assert_allclose(hess[:5, 5], mixed[:5], rtol=1e-7, atol=1e-8)
    (yp, _), (ym, _) = at(1e-4), at(-1e-4)
    assert hess[5, 5] == pytest.approx(lam @ ((yp - 2 * y0 + ym) / 1e-8).ravel(), rel=1e-5)
    # the step of size h is the fixed-step function, to the last bit
    assert np.array_equal(np.array(model.step(x, u)), np.array(model.step(x, u, model.h)))


@needs_native
def test_every_free_step_external_level_matches_the_sx_derivatives() -> None:
    """pt_rk4_dt's jac_jac level (the one the AD tests above do not reach), block by block."""
    params, track = _case("oval")
    lib, gid = track.native_geometry()
    ext = external("pt_rk4_dt", lib)
    sx = model_functions(params, 0.01, "python", track).step
    x, u, dt = ca.SX.sym("x", 4), ca.SX.sym("u"), ca.SX.sym("dt")
    parts = (x, u, dt)
    y = sx(x, u, dt)
    ref = ca.Function(
        "r", list(parts), [ca.jacobian(ca.jacobian(y, a), b) for a in parts for b in parts]
    )
    c = constants(params, 0.01, gid)
    xv, uv, dtv = np.array([0.9, 1.3, 0.35, -0.4]), 7.0, 0.02
    jj = ext.jacobian().jacobian()
    blocks = jj(
        xv,
        uv,
        dtv,
        c,
        np.zeros(4),
        np.zeros((4, 4)),
        np.zeros(4),
        np.zeros(4),
        np.zeros((4, layout.N_C_STEP)),
    )
    want = [np.array(v) for v in ref(xv, uv, dtv)]
    for o in range(3):  # d(jac_y_part_o) / d(part_i): output o of jac_F, input i
        for i in range(3):
            np.testing.assert_allclose(
                np.array(blocks[o * 5 + i]), want[o * 3 + i], rtol=1e-11, atol=1e-12
            )


@needs_native
def test_free_step_path_quantities_match_casadi_ad() -> None:
    """pt_path_dt: the path quantities at the four stages of a step of size dt, with Jacobian
    and Hessian in (x, u, dt), equal CasADi's AD of the SX version; at dt = h they are pt_path."""
    params, track = _case("paper, Table I")
    fns = [path_step(params, 0.01, b, track, free=True) for b in ("native", "python")]
    x, u, dt = ca.MX.sym("x", 4), ca.MX.sym("u"), ca.MX.sym("dt")
    n_y = fns[0].size1_out(0)
    lam = ca.MX.sym("lam", n_y)
    z = ca.vertcat(x, u, dt)
    derivs = []
    for f in fns:
        y = f(x, u, dt)
        derivs.append(
            ca.Function(
                "d", [x, u, dt, lam], [y, ca.jacobian(y, z), ca.hessian(ca.dot(lam, y), z)[0]]
            )
        )
    rng = np.random.default_rng(5)
    args = (_states(rng, track), 6.0, 0.013, rng.normal(size=n_y))
    for got, want in zip(derivs[0](*args), derivs[1](*args), strict=True):
        got, want = np.array(got), np.array(want)
        assert np.max(np.abs(want)) > 0
        assert np.max(np.abs(got - want)) <= 1e-10 * np.max(np.abs(want))
    fixed = path_step(params, 0.013, "native", track)
    np.testing.assert_array_equal(
        np.array(fixed(args[0], 6.0)), np.array(fns[0](args[0], 6.0, 0.013))
    )

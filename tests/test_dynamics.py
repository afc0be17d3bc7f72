"""The public dynamics and simulation API: shapes, validation, tracks and backend agreement."""

from __future__ import annotations

import numpy as np
import pytest

from pumptrack import Params, dynamics, layout, tracks
from pumptrack.rollout import simulate

X = np.array([0.7, 1.1, 0.4, 0.3])


def test_shapes_follow_the_batch() -> None:
    x = np.tile(X, (3, 2, 1))
    u = np.full((3, 2), 5.0)
    assert dynamics.s_ddot(x, u).shape == (3, 2)
    assert dynamics.rhs(x, u).shape == (3, 2, 4)
    assert dynamics.jacobian(x, u).shape == (3, 2, 4, 5)
    h = dynamics.hessian(x, u)
    assert h.shape == (3, 2, 5, 5)
    np.testing.assert_array_equal(h, np.swapaxes(h, -1, -2))
    kin = dynamics.kinematics(x)
    assert kin.bike.shape == kin.rider.shape == (3, 2, 3)
    assert kin.speed.shape == kin.kinetic.shape == kin.potential.shape == (3, 2)
    assert dynamics.s_ddot(X, 5.0).shape == ()


@pytest.mark.parametrize(
    "name", ["paper", "rollers", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_rhs_rows_are_the_state_rates(name: str) -> None:
    track = tracks.load(name)
    f = dynamics.rhs(X, 5.0, track=track)
    assert f[0] == X[1] and f[2] == X[3] and f[3] == 5.0
    assert f[1] == dynamics.s_ddot(X, 5.0, track=track)
    jac = dynamics.jacobian(X, 5.0, track=track)
    np.testing.assert_array_equal(np.delete(jac, layout.ROW_ACC, axis=0), np.eye(5)[[1, 3, 4]])


def test_default_track_is_the_paper() -> None:
    paper = tracks.load("paper")
    assert dynamics.s_ddot(X, 5.0) == dynamics.s_ddot(X, 5.0, track=paper)
    python = dynamics.s_ddot(X, 5.0, backend="python")
    assert python == dynamics.s_ddot(X, 5.0, backend="python", track=paper)
    assert python == pytest.approx(dynamics.s_ddot(X, 5.0), rel=1e-14)


def test_kinematics_follow_the_track() -> None:
    """The bike is on the centreline and the rider at l along n, for each track."""
    rng = np.random.default_rng(2)
    for name in tracks.builtin_names():
        track = tracks.load(name)
        x = rng.uniform([0, -3, 0.2, -2], [track.extent, 3, 0.7, 2], (50, 4))
        kin = dynamics.kinematics(x, track=track)
        jet = track.jet(x[:, 0], 1)
        c0 = jet[:, [layout.jet_c(0, i) for i in range(3)]]
        c1 = jet[:, [layout.jet_c(1, i) for i in range(3)]]
        n0 = jet[:, [layout.jet_n(0, i) for i in range(3)]]
        np.testing.assert_allclose(kin.bike, c0, rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(kin.rider, c0 + x[:, 2:3] * n0, rtol=1e-14, atol=1e-14)
        speed = np.linalg.norm(c1, axis=1) * np.abs(x[:, 1])
        np.testing.assert_allclose(kin.speed, speed, rtol=1e-14)


@pytest.mark.parametrize(
    ("x", "u", "message"),
    [
        (np.zeros(3), 0.0, r"x must have shape \(\.\.\., 4\)"),
        (np.zeros((2, 4)), np.zeros(3), r"u must have shape \(2,\)"),
        (np.array([0, np.nan, 0.4, 0]), 0.0, "x contains non-finite"),
        (X, np.inf, "u contains non-finite"),
    ],
)
def test_bad_input_is_named(x, u, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        dynamics.s_ddot(x, u)


def test_unknown_backend() -> None:
    with pytest.raises(ValueError, match="backend must be one of"):
        dynamics.rhs(X, 0.0, backend="fortran")


def test_parameters_and_tracks_change_the_dynamics() -> None:
    base = dynamics.s_ddot(X, 5.0)
    assert dynamics.s_ddot(X, 5.0, Params(m_r=60)) != base
    assert dynamics.s_ddot(X, 5.0, track=tracks.load("paper", {"R": 4.0})) != base
    values = {float(dynamics.s_ddot(X, 5.0, track=tracks.load(n))) for n in tracks.builtin_names()}
    assert len(values) == len(tracks.builtin_names())


@pytest.mark.parametrize(
    "name", ["paper", "rollers", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_simulation_backends_agree_and_match_kernel_steps(name: str) -> None:
    track = tracks.load(name)
    u = np.sin(np.linspace(0, 6, 200)) * 10
    x0 = [0.0, np.pi / 3, 0.45, 0.0]
    native = simulate(x0, u, track=track)
    python = simulate(x0, u, backend="python", track=track)
    np.testing.assert_allclose(native.x, python.x, rtol=1e-12, atol=1e-12)
    assert native.t[-1] == pytest.approx(2.0) and native.x.shape == (201, 4)
    assert np.ptp(native.x[:, 0]) > 0.1  # the bike moved along s
    # l and l' integrate u exactly: RK4 is exact for l'' = u piecewise constant.
    dl = x0[3] + np.concatenate([[0.0], np.cumsum(u) * 0.01])
    np.testing.assert_allclose(native.x[:, 3], dl, atol=1e-12)

    def f(x, uk):
        return dynamics.rhs(x, uk, backend="python", track=track)

    x, h = native.x[0], 0.01  # one step is the RK4 step of the rhs kernel
    k1 = f(x, u[0])
    k2 = f(x + h / 2 * k1, u[0])
    k3 = f(x + h / 2 * k2, u[0])
    k4 = f(x + h * k3, u[0])
    np.testing.assert_allclose(native.x[1], x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4), rtol=1e-13)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"x0": [0, 1, 0.4], "u": [0.0]}, "x0 must have shape"),
        ({"x0": [0, 1, 0.4, 0], "u": [[0.0]]}, "u must be a 1-D"),
        ({"x0": [0, 1, 0.4, 0], "u": [0.0], "h": 0.0}, "step size h must be positive"),
        ({"x0": [0, 1, 0.4, np.nan], "u": [0.0]}, "must be finite"),
    ],
)
def test_simulate_validates(kwargs, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        simulate(**kwargs)

"""The public dynamics and simulation API: shapes, validation and backend agreement."""

from __future__ import annotations

import numpy as np
import pytest

from pumptrack import Params, dynamics
from pumptrack.simulate import simulate

X = np.array([0.7, 1.1, 0.4, 0.3])


def test_shapes_follow_the_batch() -> None:
    x = np.tile(X, (3, 2, 1))
    u = np.full((3, 2), 5.0)
    assert dynamics.phi_ddot(x, u).shape == (3, 2)
    assert dynamics.rhs(x, u).shape == (3, 2, 4)
    assert dynamics.jacobian(x, u).shape == (3, 2, 4, 5)
    h = dynamics.hessian(x, u)
    assert h.shape == (3, 2, 5, 5)
    np.testing.assert_array_equal(h, np.swapaxes(h, -1, -2))
    assert dynamics.kinematics(x).bike.shape == (3, 2, 3)
    assert dynamics.phi_ddot(X, 5.0).shape == ()


def test_rhs_rows_are_the_state_rates() -> None:
    f = dynamics.rhs(X, 5.0)
    assert f[0] == X[1] and f[2] == X[3] and f[3] == 5.0
    assert f[1] == dynamics.phi_ddot(X, 5.0)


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
        dynamics.phi_ddot(x, u)


def test_unknown_backend() -> None:
    with pytest.raises(ValueError, match="backend must be one of"):
        dynamics.rhs(X, 0.0, backend="fortran")


def test_parameters_change_the_dynamics() -> None:
    assert dynamics.phi_ddot(X, 5.0, Params(m_r=60)) != dynamics.phi_ddot(X, 5.0)


def test_simulation_backends_agree_and_match_kernel_steps() -> None:
    u = np.sin(np.linspace(0, 6, 200)) * 10
    x0 = [0.0, np.pi / 3, 0.45, 0.0]
    native = simulate(x0, u)
    python = simulate(x0, u, backend="python")
    np.testing.assert_allclose(native.x, python.x, rtol=1e-12, atol=1e-12)
    assert native.t[-1] == pytest.approx(2.0) and native.x.shape == (201, 4)
    # l and l' integrate u exactly: RK4 is exact for l'' = u piecewise constant.
    dl = x0[3] + np.concatenate([[0.0], np.cumsum(u) * 0.01])
    np.testing.assert_allclose(native.x[:, 3], dl, atol=1e-12)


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

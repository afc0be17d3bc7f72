"""The OCP's contact and power limits: exact native derivatives, active where they bind, held at
every RK4 stage."""

from __future__ import annotations

import json
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from pumptrack import derived, layout, ocp, report_text, solve, tracks
from pumptrack.casadi_model import path_step
from pumptrack.initial_guesses import passive_guess
from pumptrack.nlp import OcpResult
from pumptrack.params import Params
from pumptrack.path_constraints import GRIP_SMOOTHING
from pumptrack.problem import OcpSettings

N_Q = len(layout.PATH_QUANTITIES)


@pytest.fixture(scope="module")
def free() -> OcpResult:
    """The paper's optimum without limits."""
    return ocp.solve(OcpSettings())


def _stage_quantities(result: OcpResult) -> derived.Derived:
    s = result.settings
    return derived.evaluate(result.t, result.x, result.u, s.h, s.params, s.track)


@pytest.mark.parametrize("name", ["paper", "oval"])
@pytest.mark.parametrize("params", [Params(), Params(c_rr=0.015, CdA=0.5)])
def test_native_path_derivatives_equal_casadi_ad_of_the_python_kernels(name, params) -> None:
    """Jacobian and Lagrangian Hessian of the stage quantities: native forward mode through the
    step vs CasADi's AD of the generated Python kernels (independent routes)."""
    track = tracks.load(name)
    h = 0.01
    native, python = (path_step(params, h, b, track) for b in ("native", "python"))
    x, u = ca.MX.sym("x", layout.N_STATE), ca.MX.sym("u")
    lam = ca.MX.sym("lam", 4 * N_Q)
    z = ca.vertcat(x, u)

    def derivatives(f: ca.Function) -> ca.Function:
        q = f(x, u)
        hess = ca.hessian(ca.dot(lam, q), z)[0]
        return ca.Function("d", [x, u, lam], [q, ca.jacobian(q, z), hess])

    d_native, d_python = derivatives(native), derivatives(python)
    rng = np.random.default_rng(2)
    for _ in range(5):
        xv = rng.uniform([0, 1, 0.3, -1], [track.extent, 3, 0.6, 1])
        uv, lv = rng.uniform(-8, 30), rng.normal(size=4 * N_Q)
        for a, b in zip(d_native(xv, uv, lv), d_python(xv, uv, lv), strict=True):
            a, b = np.asarray(a), np.asarray(b)
            assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))


def test_stage_quantities_are_the_contact_kernel_at_the_rk4_stages() -> None:
    """pt_path's values equal pumptrack.derived's stage evaluation (another code path)."""
    track = tracks.load("paper")
    s = OcpSettings()
    guess = passive_guess(s)
    x, u = guess.x, guess.u
    u = np.sin(np.arange(u.size) * 0.05) * 10
    q = np.asarray(path_step(s.params, s.h, "native", track).map(s.N)(x[:-1].T, u[None, :]))
    d = derived.evaluate(s.h * np.arange(s.N + 1), x, u, s.h, s.params, track)
    # derived evaluates the stages of the given states, here not a consistent trajectory: fine,
    # each stage is a function of its interval's start
    np.testing.assert_allclose(q[0::N_Q].T, d.stage_contact.normal, rtol=1e-12)
    np.testing.assert_allclose(q[3::N_Q].T, d.stage_contact.power_link, rtol=1e-12, atol=1e-9)


@pytest.mark.parametrize(
    ("limit", "value"),
    [
        ("max_power", 1539.0),
        ("min_normal_force", 1000.0),
        pytest.param("grip", 0.2, marks=pytest.mark.slow),
    ],
)
def test_each_limit_binds_and_holds_at_every_stage(free, limit: str, value: float) -> None:
    result = ocp.solve(OcpSettings(**{limit: value}))
    assert result.success and result.max_defect < 1e-8
    assert result.max_path_violation < 1e-8
    stages = _stage_quantities(result).stage_contact
    free_stages = _stage_quantities(free).stage_contact
    if limit == "max_power":
        got, was = stages.power_link.max(), free_stages.power_link.max()
        assert got <= value + 1e-8 and was > value
        assert got == pytest.approx(value, rel=1e-6)  # active: the limit stops the optimum
    elif limit == "min_normal_force":
        got, was = stages.normal.min(), free_stages.normal.min()
        assert got >= value - 1e-8 and was < value
        assert got == pytest.approx(value, rel=1e-6)
    else:  # the smoothed cone: friction <= mu N + GRIP_SMOOTHING (1e-3 N on kilonewtons)
        gap = value * stages.normal + GRIP_SMOOTHING - np.hypot(stages.along, stages.lateral)
        assert gap.min() >= -1e-8 and free_stages.grip.max() > value
        # active: the limit stops the optimum (to 1e-8 of the friction's scale, mu N_max)
        assert abs(gap.min()) <= 1e-8 * value * stages.normal.max()
        # the friction coefficient the line needs where it binds: mu, to GRIP_SMOOTHING / N
        k = np.unravel_index(np.argmax(stages.grip), stages.grip.shape)
        assert value - 1e-6 <= stages.grip[k] <= value + GRIP_SMOOTHING / stages.normal[k]
    assert result.x[-1, 0] < free.x[-1, 0]  # and it costs distance


@pytest.mark.slow  # two solves on the oval
def test_no_lift_off_keeps_the_oval_optimum_on_the_ground() -> None:
    track = tracks.load("oval")
    free = ocp.solve(OcpSettings(track=track))
    assert _stage_quantities(free).stage_contact.normal.min() < 0  # the ideal optimum lifts off
    held = ocp.solve(OcpSettings(track=track, min_normal_force=0.0))
    assert held.success and held.max_path_violation < 1e-8
    assert _stage_quantities(held).stage_contact.normal.min() >= -1e-8


def test_limits_from_the_command_line(tmp_path: Path, capsys) -> None:
    out = tmp_path / "limited"
    argv = ["--quiet", "--no-figures", "--T", "2", "--no-lift-off", "--max-power", "1500",
            "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["min_normal_force"] == 0.0
    assert summary["settings"]["max_power"] == 1500.0
    assert summary["max_path_violation"] < 1e-8
    assert summary["rider"]["power_link_max_W"] <= 1500.0 + 1e-6
    said = report_text.limits_sentence(summary)
    assert "N >= 0 N" in said and "P_link <= 1500 W" in said and "grip" not in said
    for argv, what in ((["--grip", "-1"], "grip"), (["--max-power", "inf"], "max_power"),
                       (["--no-lift-off", "-5"], "min_normal_force")):  # fmt: skip
        status = solve.main(["--quiet", "--no-figures", "--out", str(tmp_path / "x"), *argv])
        assert status == 2
        err = capsys.readouterr().err
        assert what in err and "Traceback" not in err

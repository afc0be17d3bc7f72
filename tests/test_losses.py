"""Rolling resistance and air drag: limits, exact derivatives, energy bookkeeping, interfaces."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from pumptrack import derived, dynamics, layout, loss_presets, ocp, report_text, solve, tracks
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.rollout import simulate
from pumptrack.sources import generated_module

LOSSY = Params(c_rr=0.015, CdA=0.5, rho=1.2)


def _points(track: tracks.Track, n: int = 60, seed: int = 5) -> np.ndarray:
    rng = np.random.default_rng(seed)
    x = rng.uniform([0, 0.5, 0.3, -1, -8], [track.extent, 3, 0.6, 1, 30], (n, 5))
    return x


def test_a_flat_straight_decelerates_as_rolling_and_drag_say() -> None:
    """On a level straight with the link held: s'' = -(c_rr m g sigma + k v^2) / m, N = m g."""
    flat = tracks.load("rollers", {"A": 0.0})
    x = np.array([[1.0, 6.0, 0.45, 0.0], [2.0, 2.0, 0.3, 0.0], [5.0, -3.0, 0.5, 0.0]])
    m = LOSSY.m_b + LOSSY.m_r
    v = x[:, 1]
    sigma = v / np.sqrt(v**2 + 1e-4)  # the documented smoothing, V_EPS = 0.01 m/s
    speed = np.sqrt(v**2 + 1e-4)
    drag = 0.5 * LOSSY.rho * LOSSY.CdA * speed * v
    want = -(LOSSY.c_rr * m * LOSSY.g_grav * sigma + drag) / m
    for backend in ("native", "python"):
        got = dynamics.s_ddot(x, np.zeros(3), LOSSY, backend, flat)
        np.testing.assert_allclose(got, want, rtol=1e-13)
        c = dynamics.contact(x, np.zeros(3), LOSSY, backend, flat)
        np.testing.assert_allclose(c.normal, m * LOSSY.g_grav, rtol=1e-13)
        np.testing.assert_allclose(c.power_rolling, LOSSY.c_rr * m * LOSSY.g_grav * sigma * v)
        np.testing.assert_allclose(c.power_air, drag * v, rtol=1e-13)
    # backwards (s' < 0) rolling resistance reverses with the motion: it decelerates there too
    assert want[2] > 0


@pytest.mark.parametrize(
    "name", ["paper", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_lossy_kernels_at_zero_loss_are_the_lossless_ones(name: str) -> None:
    track = tracks.load(name)
    z = _points(track)
    p = Params().as_array()
    module = generated_module()
    for kernel, twin in layout.LOSSY_KERNELS.items():
        jet = track.jet(z[:, 0], layout.KERNEL_JET_ORDER[twin], "native")
        cols = getattr(module, twin)(z.T, jet.T, p, np)
        lossy = np.stack([np.broadcast_to(c, z.shape[:1]) for c in cols])
        lossless = dynamics.evaluate(kernel, z, p, "native", track).T
        np.testing.assert_allclose(lossy, lossless, rtol=1e-12, atol=1e-12 * np.abs(lossless).max())


@pytest.mark.parametrize("name", ["paper", "oval", "rollers"])
def test_lossy_derivatives_match_finite_differences(name: str) -> None:
    """Gradient and Hessian of the lossy s'' against central differences."""
    track = tracks.load(name)
    z = _points(track, 40)
    p = LOSSY.as_array()
    h = dynamics.evaluate("sdd_hess", z, p, "native", track)
    eps = 1e-6
    for j in range(layout.N_Z):
        dz = np.zeros(layout.N_Z)
        dz[j] = eps
        plus = dynamics.evaluate("sdd_hess", z + dz, p, "native", track)
        minus = dynamics.evaluate("sdd_hess", z - dz, p, "native", track)
        fd = (plus[:, : 1 + layout.N_Z] - minus[:, : 1 + layout.N_Z]) / (2 * eps)
        grad = h[:, 1 + j]
        hess = np.stack(
            [h[:, 1 + layout.N_Z + layout.TRIL.index((max(i, j), min(i, j)))] for i in range(5)], 1
        )
        # rounding in a central difference of values of size G is ~2e-16 G / eps = 2e-10 G
        grad_scale = np.max(np.abs(h[:, 1:6]))
        assert np.max(np.abs(fd[:, 0] - grad)) <= 1e-7 * grad_scale, j
        hess_scale = np.max(np.abs(hess))
        assert np.max(np.abs(fd[:, 1:] - hess)) <= 1e-6 * hess_scale + 1e-8 * grad_scale, j
    jac = dynamics.evaluate("rhs_jac", z, p, "native", track)[:, layout.N_STATE :]
    grad_from_jac = jac.reshape(-1, layout.N_STATE, layout.N_Z)[:, layout.ROW_ACC]
    np.testing.assert_allclose(grad_from_jac, h[:, 1 : 1 + layout.N_Z], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "name", ["paper", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_native_and_python_agree_with_losses(name: str) -> None:
    track = tracks.load(name)
    z = _points(track)
    p = LOSSY.as_array()
    for kernel in ("rhs", "rhs_jac", "sdd_hess", "contact"):
        a = dynamics.evaluate(kernel, z, p, "native", track)
        b = dynamics.evaluate(kernel, z, p, "python", track)
        assert np.max(np.abs(a - b)) <= 1e-10 * np.max(np.abs(a)), kernel


# The residual is the integrator's: it falls 2^5-fold per halving of h (RK4's local order), with
# or without losses: on the oval 2.8 J at h = 5 ms, 0.08 J at 2.5 ms; paper 1e-4 J at 5 ms.
@pytest.mark.parametrize(("name", "h"), [("paper", 0.005), ("rollers", 0.005), ("oval", 0.001)])
def test_energy_balance_closes_with_losses(name: str, h: float) -> None:
    """Delta(K + U) = W_link - W_rolling - W_air along a pumped run, to the integrator."""
    track = tracks.load(name)
    s = OcpSettings(track=track, params=LOSSY)
    n = int(round(3.0 / h))
    u = 10.0 * np.sin(np.arange(n) * h * 7.0)
    traj = simulate(np.array(s.initial_state), u, h, LOSSY, track=track)
    d = derived.evaluate(traj.t, traj.x, traj.u, h, LOSSY, track)
    change = d.energy[-1] - d.energy[0]
    books = d.work_link[-1] - d.work_rolling[-1] - d.work_air[-1]
    assert d.work_rolling[-1] > 100 and d.work_air[-1] > 20  # the losses are not negligible
    scale = abs(d.work_link[-1]) + d.work_rolling[-1] + d.work_air[-1]
    assert abs(change - books) < 1e-6 * scale


def test_lossy_optimum_closes_its_energy_balance_and_reports_losses(tmp_path: Path) -> None:
    out = tmp_path / "lossy"
    argv = ["--quiet", "--no-figures", "--T", "2", "--losses", "asphalt", "--out", str(out)]
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["settings"]["params"]["c_rr"] == loss_presets.PRESETS["asphalt"]["c_rr"]
    assert summary["losses"]["rolling_J"] > 0 and summary["losses"]["air_J"] > 0
    for run in summary["passive"].values():
        assert run["losses"]["rolling_J"] > 0
    # the passive runs' energy check is the balance with the losses (K + U alone drops by 10s of %)
    assert max(summary["passive_energy_drift"]["max_relative"].values()) < 1e-5
    said = report_text.losses_sentence(summary)
    assert f"rolling resistance took {summary['losses']['rolling_J']:.0f} J" in said
    settings = OcpSettings(T=2.0, params=Params(**loss_presets.PRESETS["asphalt"]))
    result = ocp.solve(settings)
    assert result.success
    assert result.objective == pytest.approx(summary["objective"], rel=1e-10)
    d = derived.evaluate(result.t, result.x, result.u, settings.h, settings.params, settings.track)
    change = d.energy[-1] - d.energy[0]
    books = d.work_link[-1] - d.work_rolling[-1] - d.work_air[-1]
    assert abs(change - books) < 1e-6 * abs(change)
    assert d.energy_residual[-1] == pytest.approx(change - books, abs=1e-9)
    # the losses cost distance: the lossless optimum over the same horizon gets further
    lossless = ocp.solve(OcpSettings(T=2.0))
    assert lossless.x[-1, 0] > result.x[-1, 0]


def test_loss_settings_are_validated(capsys) -> None:
    for argv, what in (
        (["--c-rr", "-0.01"], "c_rr"),
        (["--cda", "nan"], "CdA"),
        (["--rho", "0"], "rho"),
        (["--losses", "ice"], "invalid choice"),
    ):
        try:
            status = solve.main(["--quiet", "--no-figures", "--out", "/nonexistent/x", *argv])
        except SystemExit as exc:  # argparse refuses a choice itself
            status = exc.code
        assert status == 2
        err = capsys.readouterr().err
        assert what in err and len(err.strip().splitlines()) <= 3 and "Traceback" not in err

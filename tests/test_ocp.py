"""The paper's OCP: a verified optimum on both backends, and the passive comparison."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from pumptrack import ocp, passive, tracks, trajectory
from pumptrack.casadi_model import model_functions
from pumptrack.nlp import OcpResult, build_nlp
from pumptrack.problem import OcpSettings
from pumptrack.rollout import simulate
from tests.conftest import native_available, needs_native


@pytest.fixture(scope="module")
def native() -> OcpResult:
    return ocp.solve(OcpSettings(), backend="native")


@pytest.fixture(scope="module")
def python() -> OcpResult:
    return ocp.solve(OcpSettings(), backend="python")


def test_solves_the_paper_problem(native: OcpResult) -> None:
    assert native.status == "Solve_Succeeded" and native.success
    assert native.x.shape == (501, 4) and native.u.shape == (500,)
    np.testing.assert_array_equal(native.x[0], OcpSettings().initial_state)


def test_continuity_defects_are_below_1e_8(native: OcpResult) -> None:
    step = model_functions(native.settings.params, native.settings.h).horizon(native.u.size)
    predicted = np.array(step(native.x[:-1].T, native.u[None, :])).T
    assert np.max(np.abs(native.x[1:] - predicted)) <= 1e-8
    assert native.max_defect <= 1e-8


def test_replaying_u_reproduces_the_states(native: OcpResult) -> None:
    replay = simulate(native.settings.initial_state, native.u, native.settings.h)
    assert np.max(np.abs(replay.x - native.x)) <= 1e-8


def test_bounds_hold(native: OcpResult) -> None:
    s = native.settings
    assert np.all(native.x[:, 2] >= s.l_bounds[0]) and np.all(native.x[:, 2] <= s.l_bounds[1])
    assert np.all(native.u >= s.u_bounds[0]) and np.all(native.u <= s.u_bounds[1])
    # The optimum pumps: it uses both l bounds (the paper's Fig. (b)).
    assert np.isclose(native.x[:, 2].min(), s.l_bounds[0], atol=1e-6)
    assert np.isclose(native.x[:, 2].max(), s.l_bounds[1], atol=1e-6)


@pytest.mark.slow  # the python fixture: the paper's solve on the Python backend
def test_native_and_fallback_reach_the_same_optimum(native: OcpResult, python: OcpResult) -> None:
    assert python.backend == "python" and python.status == "Solve_Succeeded"
    assert native.backend == ("native" if native_available() else "python")
    assert abs(native.objective - python.objective) <= 1e-6 * abs(python.objective)
    assert np.max(np.abs(native.x - python.x)) < 1e-5


def test_objective_is_the_documented_discretisation(native: OcpResult) -> None:
    s, x, u = native.settings, native.x, native.u
    q = np.array(s.q)
    cost = s.h * (np.sum((x[:-1] + x[1:]) / 2 @ q) + np.sum(u**2))
    assert cost == pytest.approx(native.objective, rel=1e-12)


def test_passive_runs_never_beat_the_optimum(native: OcpResult) -> None:
    s = native.settings
    runs = passive.passive_runs(s.initial_state, s.l_bounds, native.x[-1, 0], s.T, s.h)
    assert [r.label for r in runs] == ["l_min", "l_mid", "l_max"]
    for run in runs:
        assert run.time_to_target is not None and run.time_to_target > s.T
        assert np.all(run.trajectory.x[:, 2] == run.l0)  # u = 0 keeps l constant
    reduction = passive.lap_time_reduction_percent([r.time_to_target for r in runs], s.T)
    best = min(r.time_to_target for r in runs)
    assert reduction == pytest.approx(100 * (best - s.T) / best)


def test_time_to_reach_interpolates() -> None:
    traj = simulate([0.0, 1.0, 0.4, 0.0], np.zeros(100), 0.01)
    target = 0.5 * (traj.x[10, 0] + traj.x[11, 0])
    assert trajectory.time_to_reach(traj, target) == pytest.approx(0.105, abs=1e-4)
    assert trajectory.time_to_reach(traj, 1e3) is None


@needs_native
def test_hessian_and_jacobian_are_native_externals() -> None:
    nlp = build_nlp(OcpSettings(T=0.2), backend="native")
    for name in ("nlp_jac_g", "nlp_hess_l"):
        used = nlp.solver.get_function(name).find_functions()
        assert {f.class_name() for f in used} <= {"External", "MXFunction", "Map"}
    hess_externals = {
        f.name()
        for f in nlp.solver.get_function("nlp_hess_l").find_functions()
        if f.class_name() == "External"
    }
    # sum_k sum_i lam_ik d2 F_i(x_k, u_k): one native call for the whole horizon
    assert hess_externals == {"jac_adj1_pt_rk4_horizon"}


def test_limited_memory_hessian_reaches_the_optimum(native: OcpResult) -> None:
    lbfgs = ocp.solve(OcpSettings(hessian="limited-memory", max_iter=3000))
    assert lbfgs.success
    assert lbfgs.objective == pytest.approx(native.objective, rel=1e-5)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"T": 5.005}, "not a whole multiple"),
        ({"h": 0.0}, "h must be positive"),
        ({"T": -1.0}, "T must be positive"),
        ({"l_bounds": (0.6, 0.3)}, "l_bounds are inverted or empty"),
        ({"u_bounds": (1.0, 1.0)}, "u_bounds are inverted or empty"),
        ({"x0": (0, 1, 0.9, 0)}, "outside the l bounds"),
        ({"q": (1, 2, 3)}, "q must be 4 finite weights"),
        ({"hessian": "bfgs"}, "hessian must be one of"),
    ],
)
def test_settings_are_validated(kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        OcpSettings(**kwargs)


def test_default_initial_state_is_the_bound_midpoint() -> None:
    s = OcpSettings()  # the paper track's defaults; pi/3 parsed exactly and rounded once
    mid = (0.278028432325324 + 0.595589962783839) / 2
    assert s.initial_state == pytest.approx((0.0, math.pi / 3, mid, 0.0), rel=1e-15, abs=0)
    assert s.initial_state[2] == mid
    assert s.N == 500


def test_builder_takes_settings_as_keywords() -> None:
    nlp = build_nlp(T=0.5, q=(-50, -50, 0, 0), l_bounds=(0.3, 0.55))
    assert nlp.settings.N == 50 and nlp.settings.q == (-50.0, -50.0, 0.0, 0.0)
    assert nlp.lbw[2] == nlp.ubw[2] == pytest.approx(0.425)  # x0's l: the new bound midpoint
    result = ocp.solve(nlp=nlp)
    assert result.success and result.x.shape == (51, 4)
    with pytest.raises(ValueError, match="settings differ"):
        ocp.solve(OcpSettings(), nlp=nlp)


def test_progress_is_one_line_per_iteration_and_restarts_per_solve() -> None:
    lines: list[str] = []
    nlp = build_nlp(T=0.5, progress=lines.append)
    first = ocp.solve(nlp=nlp)
    count = len(lines)
    assert count == first.iterations + 1  # iteration 0 is the initial point
    assert lines[0].startswith("iter    0  objective") and "defect" in lines[0]
    ocp.solve(nlp=nlp)
    assert lines[count].startswith("iter    0")


def test_progress_columns_are_the_defect_and_the_limits_violation() -> None:
    """A limited solve (N >= 0, 1 kW): the last line's defect is the continuity rows' largest
    |g - b| (the result's max_defect), its violation how far any limit is exceeded (0 at a
    solution), not the size of the limits' rows (N is kilonewtons)."""
    lines: list[str] = []
    nlp = build_nlp(T=0.5, min_normal_force=0.0, max_power=1000.0, progress=lines.append)
    result = ocp.solve(nlp=nlp)
    assert result.success
    last = dict(re.findall(r"(defect|violation)\s+(\S+)", lines[-1]))
    assert float(last["defect"]) == pytest.approx(result.max_defect, rel=0.01, abs=1e-15)
    assert float(last["violation"]) <= 1e-8
    seen = [float(v) for line in lines for _, v in re.findall(r"(defect|violation)\s+(\S+)", line)]
    assert max(seen) > 1e-8  # the iterates leave the feasible set: the columns are not all 0


def test_solve_takes_settings_as_keywords_like_build_nlp() -> None:
    result = ocp.solve(T=0.5, q=(-50, -50, 0, 0))
    assert result.success and result.settings.N == 50 and result.settings.q[0] == -50.0
    nlp = build_nlp(T=0.5)
    with pytest.raises(ValueError, match="settings differ"):
        ocp.solve(nlp=nlp, T=0.6)


def test_a_new_track_brings_its_own_defaults() -> None:
    """solve(track=...) takes that track's [defaults]; settings given explicitly stay."""
    oval = tracks.load("oval")
    on_oval = build_nlp(track=oval).settings
    assert on_oval.T == 6.0 and on_oval.initial_state[1] == 1.5
    explicit = OcpSettings(T=2.0).with_(track=oval)
    assert explicit.T == 2.0 and explicit.initial_state[1] == 1.5

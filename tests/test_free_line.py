"""A free line across a surface track (``--line free``): its jet, its dynamics, its energy, its
NLP on the paper's problem, and the refusals."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pumptrack import layout, nlp, ocp, tracks
from pumptrack.casadi_model import sx_rhs
from pumptrack.generated import pumptrack_model as generated
from pumptrack.guess import Guess
from pumptrack.line_model import line_energy, line_functions, line_rhs, on_path
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.tracks.spec import TrackError
from pumptrack.tracks.surface_line import LINE_JET_ORDER, free_line

PAPER_PHI_T = 7.3013  # the paper's phi(T) on its own line (Section III)


@pytest.fixture(scope="module")
def line():
    return free_line(tracks.load("paper"))


def _jet_function(line):
    s, w, dw, ddw = (ca.SX.sym(n) for n in ("s", "w", "dw", "ddw"))
    return ca.Function("jet", [s, w, dw, ddw], [ca.vertcat(*line.jet(s, w, dw, ddw))])


def _provided() -> np.ndarray:
    """The jet entries a free line fills: c, n and nu to LINE_JET_ORDER."""
    mask = np.zeros(layout.N_JET, bool)
    for k in range(LINE_JET_ORDER + 1):
        for i in range(3):
            mask[[layout.jet_c(k, i), layout.jet_n(k, i), layout.jet_nu(k, i)]] = True
    return mask


@pytest.mark.parametrize("name", ["paper", "oval"])
def test_the_line_on_the_files_path_has_the_tracks_jet(name):
    """w(s) = the paper's theta(phi) with its derivatives, or the oval's centreline (offset 0
    across its banked ribbon): the jet is the track's own (its banked normal composed by the
    generic jet operations, the line's by CasADi's derivatives of the ribbon)."""
    line = free_line(tracks.load(name))
    jet = _jet_function(line)
    s = np.linspace(0.0, 2 * np.pi, 13)
    path = line.path(s)
    reference = line.track.jet(s, LINE_JET_ORDER | layout.JET_WITH_NORMAL, "python")
    mask = _provided()
    for k, at in enumerate(s):
        got = np.asarray(jet(at, *path[k, :3])).ravel()
        np.testing.assert_allclose(got[mask], reference[k][mask], rtol=0, atol=1e-13)


def test_the_kernels_read_no_jet_entry_a_free_line_leaves_out():
    """rhs, its lossy twin and contact read the jet to order 2 only: the zeros a free line
    leaves at the higher orders are never read."""
    jet = ca.SX.sym("jet", layout.N_JET)
    z, p = ca.SX.sym("z", layout.N_Z), ca.SX.sym("p", layout.N_PARAMS)
    unread = ca.vertcat(*[jet[i] for i in np.flatnonzero(~_provided())])
    for kernel in ("rhs", "rhs_lossy", "contact"):
        out = getattr(generated, kernel)(
            [z[i] for i in range(layout.N_Z)], [jet[i] for i in range(layout.N_JET)],
            [p[i] for i in range(layout.N_PARAMS)], ca,
        )  # fmt: skip
        assert not ca.depends_on(ca.vertcat(*out), unread), kernel
        assert ca.depends_on(ca.vertcat(*out), jet[layout.jet_c(2, 2)]), kernel


def test_on_the_files_path_the_free_line_moves_as_the_fixed_one(line):
    """Dynamics on the line w = theta(phi) (v = theta''') equal the fixed line's to 1e-13; the
    line's rows carry its derivatives in s along with s'."""
    params = Params()
    free, fixed = line_rhs(params, line), sx_rhs(params, line.track)
    rng = np.random.default_rng(7)
    for _ in range(20):
        x4 = np.array([rng.uniform(0, 2 * np.pi), rng.uniform(0.3, 2.0),
                       rng.uniform(0.3, 0.6), rng.uniform(-1, 1)])  # fmt: skip
        u = rng.uniform(-8, 30)
        x7 = on_path(line, x4)[0]
        v = line.path(x4[:1])[0, 3]
        got = np.asarray(free(x7, [u, v])).ravel()
        np.testing.assert_allclose(got[:4], np.asarray(fixed(x4, u)).ravel(), rtol=0, atol=1e-13)
        np.testing.assert_allclose(got[4:], x4[1] * np.r_[x7[5:], v], rtol=1e-15, atol=0)


def _energy_drift(
    line, h: float, seed: int = 3, start: tuple[float, float] = (1.0, np.pi / 2), jerk=3.0
) -> tuple[float, float]:
    """max |E(t) - E(0)| / E(0) over 2 s with u = 0 from s' and w ``start`` on a line whose v
    switches every 0.1 s at random within +-``jerk``, and the smallest s' on the way."""
    params = Params()
    step = line_functions(params, h, line, "python").step
    energy = line_energy(params, line)
    v = np.random.default_rng(seed).uniform(-jerk, jerk, 20)
    x = np.array([0.0, start[0], 0.45, 0.0, start[1], 0.0, 0.0])
    e0 = float(sum(energy(x)))
    drift, slowest = 0.0, x[1]
    for k in range(round(2.0 / h)):
        x = np.asarray(step(x, [0.0, v[int(k * h / 0.1 + 1e-9)]])).ravel()
        drift = max(drift, abs(float(sum(energy(x))) - e0))
        slowest = min(slowest, x[1])
    return drift / e0, slowest


def test_the_energy_is_conserved_along_any_chosen_line_to_the_integrators_order(line):
    """u = 0 and l' = 0: the ground's force across the line does no work, so E = K + U holds;
    RK4's error falls as h^4 (halving h divides the drift by 16)."""
    coarse, slowest = _energy_drift(line, 0.01)
    fine, _ = _energy_drift(line, 0.005)
    assert slowest > 0.3  # the bike rolls forward all along: the line is a curve w(s)
    assert coarse < 1e-5  # measured 2.4e-7 (1.0e-3 J of 4.2 kJ): RK4's error at h = 0.01 s
    assert 12 < coarse / fine < 20  # measured 15.5; 15.7 from 0.005 to 0.0025 s


def test_the_energy_is_conserved_across_a_banked_ribbon():
    """The same on the oval's banked ribbon, the offset swinging within its 2 m width."""
    line = free_line(tracks.load("oval"))
    coarse, slowest = _energy_drift(line, 0.01, start=(1.5, 0.0), jerk=2.0)
    fine, _ = _energy_drift(line, 0.005, start=(1.5, 0.0), jerk=2.0)
    assert slowest > 0.3
    assert coarse < 1e-5
    assert 12 < coarse / fine < 20


@pytest.mark.slow
def test_the_papers_free_line_goes_further_than_its_own():
    """The paper's problem (T, q, bounds, ideal model) with the line free across the torus:
    phi(T) at least the paper's 7.3013, the start the paper's, the strip and jerk kept."""
    settings = OcpSettings()
    fixed = ocp.solve(settings)
    free_settings = settings.with_(line="free")
    result = nlp.solve(free_settings, "native", Guess(x=fixed.x, u=fixed.u))
    assert result.backend == "native"  # the point functions compiled (pumptrack.line_native)
    python = nlp.solve(free_settings, "python", Guess(x=fixed.x, u=fixed.u))
    assert python.backend == "python" and python.iterations == result.iterations
    assert python.objective == pytest.approx(result.objective, rel=1e-12)
    np.testing.assert_allclose(python.x, result.x, rtol=0, atol=1e-9)
    line = free_line(settings.track)
    assert result.success and result.max_defect < 1e-9
    assert result.x.shape == (settings.N + 1, layout.N_LINE_STATE)
    assert result.inputs.shape == (settings.N, layout.N_LINE_INPUT)
    assert result.u.shape == (settings.N,)  # the rider's, as on the file's path
    assert result.x[-1, 0] > PAPER_PHI_T + 0.1
    assert result.objective < fixed.objective
    np.testing.assert_allclose(result.x[0, :4], settings.initial_state, atol=1e-12)
    np.testing.assert_allclose(result.x[0, 4:6], line.path(np.zeros(1))[0, :2], atol=1e-12)
    w = result.x[:, layout.LINE_W]
    assert w.min() >= line.strip[0] - 1e-9 and w.max() <= line.strip[1] + 1e-9
    assert result.line_input is not None
    assert np.max(np.abs(result.line_input)) <= line.jerk + 1e-9
    assert result.x[:, 1].min() >= -1e-9


def test_the_free_lines_c_is_the_same_whatever_the_hash_seed():
    """CasADi's C of the line's point functions (pumptrack.line_native) is byte-identical
    across interpreters with different hash seeds: its cache key and build reproduce."""
    import os
    import subprocess
    import sys

    code = (
        "import hashlib; from pumptrack import tracks; "
        "from pumptrack.line_native import source; "
        "from pumptrack.tracks.surface_line import free_line; "
        "print(hashlib.sha256(source(free_line(tracks.load('paper')), True).encode()).hexdigest())"
    )
    digests = {
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                       env={**os.environ, "PYTHONHASHSEED": seed}).stdout.strip()
        for seed in ("0", "1", "12345")
    }  # fmt: skip
    assert len(digests) == 1 and len(next(iter(digests))) == 64


def test_a_free_line_needs_a_surface_with_a_strip():
    with pytest.raises(ValueError, match="a centreline track with a width; 'rollers' has none"):
        OcpSettings(track=tracks.load("rollers"), line="free")
    with pytest.raises(ValueError, match="line must be one of"):
        OcpSettings(line="wavy")
    with pytest.raises(ValueError, match="--line free is solved by IPOPT"):
        OcpSettings(line="free", solver="fatrop")


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        (
            "width = 2.0",
            "width = 2.0\nline_strip = [0.0, 1.0]",
            "'line_strip': applies to a surface",
        ),
        ("line_jerk = 200.0", "", "'line_jerk': is required with width"),
        ("width = 2.0", "width = -2.0", "'width': must be positive and finite \\[m\\], got -2"),
    ],
)
def test_bad_widths_are_refused_in_one_line(tmp_path, old, new, message):
    text = (tracks.BUILTIN_TRACKS / "oval.toml").read_text().replace(old, new, 1)
    path = tmp_path / "oval.toml"
    path.write_text(text)
    with pytest.raises(TrackError, match=message) as err:
        free_line(tracks.load(str(path)))
    assert "\n" not in str(err.value)


def _paper_with(tmp_path, strip: str, jerk: str | None = '"4*pi"'):
    text = (tracks.BUILTIN_TRACKS / "paper.toml").read_text()
    text = text.replace('line_strip = [0.0, "pi/2"]', f"line_strip = {strip}")
    text = text.replace('line_jerk = "4*pi"', "" if jerk is None else f"line_jerk = {jerk}")
    path = tmp_path / "paper.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("strip", "jerk", "message"),
    [
        ('["pi/2", 0.0]', '"4*pi"', "line_strip': must be \\[w_min, w_max\\] with w_min < w_max"),
        ('[0.0, "pi/4"]', '"4*pi"', "the file's own path leaves the strip"),
        ('[0.0, "pi/2"]', "-1.0", "line_jerk': must be positive and finite"),
        ('[0.0, "pi/2"]', None, "line_jerk': is required with line_strip"),
        ("[0.0]", '"4*pi"', "must be a list of two expressions"),
    ],
)
def test_bad_strips_are_refused_in_one_line(tmp_path, strip, jerk, message):
    """Each refusal names the key and the problem in one line."""
    path = _paper_with(tmp_path, strip, jerk)
    with pytest.raises(TrackError, match=message) as err:
        free_line(tracks.load(str(path)))
    assert "\n" not in str(err.value)


@pytest.mark.slow
def test_solve_line_free_writes_the_line_beside_the_files_path(tmp_path, capsys):
    """``solve --line free``: summary.json's line, trajectory.csv's line columns (the bike's
    position on it, the distance along it), the viewer's strip and the file's path."""
    import csv
    import json

    from pumptrack import solve

    out = tmp_path / "free"
    assert solve.main(["--line", "free", "--quiet", "--no-figures", "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    line = summary["line"]
    assert line["mode"] == "free" and summary["settings"]["line"] == "free"
    assert summary["s_T"] > PAPER_PHI_T + 0.1
    assert 0.0 <= line["w_min"] <= line["w_max"] <= np.pi / 2 + 1e-9
    assert line["w_start"] == pytest.approx(np.pi / 2, abs=1e-9)  # the paper's start
    with (out / "trajectory.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(rows[0])[-8:] == list(summary["trajectory_columns"])[-8:]
    assert list(rows[0])[-8:] == ["w", "dw_dphi", "d2w_dphi2", "d3w_dphi3", "x_m", "y_m",
                                  "z_m", "line_dist_m"]  # fmt: skip
    t = np.array([float(r["t"]) for r in rows])
    speed = np.array([float(r["speed"]) for r in rows])
    ridden = np.array([float(r["line_dist_m"]) for r in rows])
    assert ridden[-1] == pytest.approx(line["distance_m"], rel=1e-12)
    assert ridden[-1] == pytest.approx(np.trapezoid(speed, t), rel=1e-9)
    assert line["distance_m"] < line["path_distance_m"]  # the inner, lower line is shorter
    # the bike's position is the surface at (phi, w): the torus' equation
    R, r, lam = 3.0, 1.0, 3.0
    for row in rows[::50]:
        phi, w = float(row["phi"]), float(row["w"])
        expected = ((R + r * np.cos(w)) * np.cos(phi), (lam * R + r * np.cos(w)) * np.sin(phi),
                    r * (1 - np.sin(w)))  # fmt: skip
        got = (float(row["x_m"]), float(row["y_m"]), float(row["z_m"]))
        np.testing.assert_allclose(got, expected, atol=1e-12)
    page = (out / "ride.html").read_text()
    assert "the track file's path (the line is free)" in page
    assert '"path":[[' in page
    assert "free line: w in [0, 1.571]" in capsys.readouterr().out


def test_solve_line_free_on_a_track_without_a_strip_is_refused_in_one_line(tmp_path, capsys):
    from pumptrack import solve

    args = ["--track", "rollers", "--line", "free", "--quiet", "--out", str(tmp_path)]
    assert solve.main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "--line free needs a surface track with a line_strip or a centreline" in err
    assert "\n" not in err


def test_the_ribbons_product_rule_jet_is_casadis_derivative():
    """On the oval's banked ribbon the line's jet by the product rule from the track's own jet
    (pumptrack.tracks.ribbon) equals CasADi's total derivatives of the ribbon g = c + w a
    (surface_line's route for any surface) at random (s, w, w', w''), to 1e-12."""
    import dataclasses

    from pumptrack.tracks import surface_line, symbolic

    track = tracks.load("oval")
    line = free_line(track)
    assert line.ribbon_jet is not None
    off = symbolic.off_path(track.spec, track.parameters)
    q = [track.parameters[p.name] for p in off.params]
    s_grid = np.linspace(0.0, track.extent, symbolic.SIGN_POINTS)
    geometry = surface_line._geometry(off, q, s_grid, line.path(s_grid)[:, 0])
    derived = dataclasses.replace(line, ribbon_jet=None, geometry=geometry)
    rng = np.random.default_rng(11)
    points = np.column_stack([rng.uniform(0, 2 * np.pi, 30), rng.uniform(-1, 1, 30),
                              rng.uniform(-2, 2, 30), rng.uniform(-5, 5, 30)])  # fmt: skip
    mask = _provided()
    np.testing.assert_allclose(
        line.jet_at(points)[:, mask], derived.jet_at(points)[:, mask], rtol=0, atol=1e-12
    )


@pytest.mark.slow
def test_the_free_lines_lap_is_no_slower_than_the_files():
    """Minimum time over the paper's lap: the free line starts from the file's line's optimum
    (ocp.fixed_line_start) and ends faster (measured 3.9953 s against 4.1954 s)."""
    settings = OcpSettings(objective="min-time")
    fixed = ocp.solve(settings)
    free = ocp.solve(settings.with_(line="free"))
    assert fixed.success and free.success and free.max_defect < 1e-8
    assert free.T < fixed.T - 0.05
    assert free.x[-1, 0] == pytest.approx(settings.target, abs=1e-9)

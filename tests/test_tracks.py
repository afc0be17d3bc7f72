"""Tracks as data: built-in tracks, invariants per track, user files, sampled tracks."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pumptrack import dynamics, layout, ocp, passive, tracks
from pumptrack.params import Params
from pumptrack.problem import OcpSettings
from pumptrack.rollout import simulate
from pumptrack.sources import BUILTIN_TRACKS, REPO
from pumptrack.tracks import fourier

CLOSED_FORM = ("paper", "rollers", "oval")
L_BOUNDS = (0.278028432325324, 0.595589962783839)


def test_builtin_tracks_are_listed_and_shown() -> None:
    assert set(tracks.builtin_names()) == {"paper", "rollers", "oval", "oval-survey"}
    out = subprocess.run(
        [sys.executable, "-m", "pumptrack.tracks", "show", "oval"],
        capture_output=True, text=True, cwd=REPO, check=True,
    )  # fmt: skip
    assert "path length over one lap: 38.965 m" in out.stdout
    bad = subprocess.run(
        [sys.executable, "-m", "pumptrack.tracks", "show", "no-such-track"],
        capture_output=True, text=True, cwd=REPO,
    )  # fmt: skip
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and "unknown track" in bad.stderr


@pytest.mark.parametrize("name", CLOSED_FORM)
def test_mirror_symmetric_tracks_give_mirrored_passive_runs(name: str) -> None:
    """Each built-in closed form is mirror symmetric about s = 0 (c(-s) = R c(s), n(-s) = R n(s)
    with R a reflection), so riding off backwards is the forward run mirrored: s_-(t) = -s_+(t)."""
    track = tracks.load(name)
    x0 = np.array(OcpSettings(track=track).initial_state)
    forward = simulate(x0, np.zeros(300), 0.01, track=track).x
    backward = simulate(x0 * [1, -1, 1, -1], np.zeros(300), 0.01, track=track).x
    np.testing.assert_allclose(backward[:, 0], -forward[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(backward[:, 1], -forward[:, 1], rtol=0, atol=1e-11)


def test_a_flat_straight_rolls_at_constant_speed() -> None:
    """Rollers of height 0: nothing accelerates the bike, s'' = 0 with any constant l."""
    flat = tracks.load("rollers", {"A": 0.0})
    traj = simulate([0.0, 6.0, 0.5, 0.0], np.zeros(500), 0.01, track=flat)
    np.testing.assert_allclose(traj.x[:, 1], 6.0, rtol=0, atol=1e-13)
    np.testing.assert_allclose(traj.x[-1, 0], 30.0, rtol=1e-13)
    # and the rollers themselves do change the speed: the check above can fail
    bumpy = simulate([0.0, 6.0, 0.5, 0.0], np.zeros(500), 0.01, track=tracks.load("rollers"))
    assert np.ptp(bumpy.x[:, 1]) > 0.1


def test_vertical_rider_passive_runs_do_not_depend_on_l() -> None:
    """A vertical rider at constant l only shifts U by a constant: the same s(t) for every l0."""
    track = tracks.load("rollers")
    runs = passive.passive_runs((0.0, 6.0, 0.4, 0.0), L_BOUNDS, 10.0, 3.0, 0.01, track=track)
    times = [r.time_to_target for r in runs]
    assert max(times) - min(times) < 1e-12
    # on the paper's torus, whose rider direction turns with s, they differ (test can fail)
    paper = passive.passive_runs((0.0, 1.0, 0.4, 0.0), L_BOUNDS, 6.0, 5.0, 0.01)
    assert np.ptp([r.time_to_target for r in paper]) > 0.05


def _sampled_paper(folder: Path, n: int) -> Path:
    """The paper's track sampled at n points in phi, rider direction from the samples."""
    paper = tracks.load("paper")
    s = 2 * np.pi * np.arange(n) / n
    jet = paper.jet(s, 1)
    c = jet[:, [layout.jet_c(0, i) for i in range(3)]]
    rider = jet[:, [layout.jet_n(0, i) for i in range(3)]]
    rows = ["s,x,y,z,nx,ny,nz"] + [
        ",".join(repr(float(v)) for v in (s[k], *c[k], *rider[k])) for k in range(n)
    ]
    (folder / "paper.csv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    toml = folder / "paper-sampled.toml"
    toml.write_text(
        f'name = "paper-sampled-{n}"\ncoordinate = "phi"\nclosed = true\nlap = "2*pi"\n'
        'samples = "paper.csv"\nrider = "samples"\n'
        '[defaults]\nx0 = [0.0, "pi/3", "l_mid", 0.0]\n',
        encoding="utf-8",
    )
    return toml


def test_sampled_paper_track_converges_to_the_closed_form(tmp_path: Path) -> None:
    """Fourier fits of n samples: the passive lap times approach the closed form's spectrally
    (measured: 4e-3 s at n = 16, 3e-5 at 24, 1.2e-7 at 32, 7e-13 at 48)."""
    paper = tracks.load("paper")
    x0 = (0.0, np.pi / 3, sum(L_BOUNDS) / 2, 0.0)
    ref = passive.passive_runs(x0, L_BOUNDS, 2 * np.pi, 5.0, 0.01, track=paper)
    errors = []
    for n in (16, 32, 48):
        folder = tmp_path / str(n)
        folder.mkdir()
        track = tracks.load(str(_sampled_paper(folder, n)))
        runs = passive.passive_runs(x0, L_BOUNDS, 2 * np.pi, 5.0, 0.01, track=track)
        pairs = zip(runs, ref, strict=True)
        errors.append(max(abs(a.time_to_target - b.time_to_target) for a, b in pairs))
    assert errors[0] > 1e-4 and errors[1] < errors[0] / 1e3 and errors[2] < 1e-10, errors


def test_sampled_paper_track_reproduces_the_optimum(tmp_path: Path) -> None:
    """With 48 samples the OCP optimum equals the closed form's to 1e-10 relative."""
    track = tracks.load(str(_sampled_paper(tmp_path, 48)))
    ours = ocp.solve(OcpSettings(track=track))
    ref = ocp.solve(OcpSettings())
    assert ours.success and ours.iterations == ref.iterations
    assert ours.objective == pytest.approx(ref.objective, rel=1e-10)
    assert ours.x[-1, 0] == pytest.approx(ref.x[-1, 0], rel=1e-10)


@pytest.mark.slow  # six passive runs, three on the 156-point survey
def test_survey_track_reproduces_the_oval_lap_times() -> None:
    """oval-survey (156 points every 0.25 m, with bank) against the closed-form oval."""
    oval, survey = tracks.load("oval"), tracks.load("oval-survey")
    a = passive.passive_runs((0.0, 1.5, 0.4, 0.0), L_BOUNDS, 2 * np.pi, 6.0, 0.01, track=oval)
    b = passive.passive_runs((0.0, 7.2, 0.4, 0.0), L_BOUNDS, survey.extent, 6.0, 0.01,
                             track=survey)  # fmt: skip
    speed = dynamics.kinematics(np.array([0.0, 1.5, 0.4, 0.0]), track=oval).speed
    assert float(speed) == pytest.approx(7.2, rel=1e-12)
    for ra, rb in zip(a, b, strict=True):
        assert rb.time_to_target == pytest.approx(ra.time_to_target, abs=2e-4)


def _user_rollers(folder: Path, text_change: tuple[str, str] = ("", "")) -> Path:
    text = (BUILTIN_TRACKS / "rollers.toml").read_text(encoding="utf-8")
    text = text.replace('name = "rollers"', 'name = "my-rollers"').replace(*text_change)
    path = folder / "my-rollers.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.slow  # a user's track derived and built in an empty cache, in two processes
def test_user_track_file_is_generated_cached_and_equals_the_builtin(tmp_path: Path) -> None:
    """A copy of the rollers file as a user track: derived and compiled into the cache on first
    use, then loaded from it; its dynamics equal the built-in's."""
    path = _user_rollers(tmp_path)
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(tmp_path / "cache")}
    code = (
        "import sys, numpy as np; from pumptrack import Params, tracks, dynamics\n"
        f"t = tracks.load({str(path)!r}); b = tracks.load('rollers')\n"
        "x = np.random.default_rng(0).uniform([-5, -9, 0.3, -2], [5, 9, 0.6, 2], (1000, 4))\n"
        "u = np.linspace(-8, 30, 1000)\n"
        "for k in ('rhs_jac', 'sdd_hess'):\n"
        "    z = np.column_stack([x, u])\n"
        "    p = Params().as_array()\n"
        "    mine, builtin = (dynamics.evaluate(k, z, p, 'native', tr) for tr in (t, b))\n"
        "    d = abs(mine - builtin).max()\n"
        "    assert d < 1e-12, (k, d)\n"
        "print(t.library().path)\n"
    )  # fmt: skip
    first = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert first.returncode == 0, first.stderr
    generated = list((tmp_path / "cache" / "tracks").glob("*/pumptrack_jet_my_rollers_*.c"))
    assert len(generated) == 1
    # one library and, beside it, the track's jet compiled alone (not the library again)
    built = {p.name.split(".")[0]: p for p in (tmp_path / "cache").glob("*/*.so")}
    assert len(built) == 2 and "_pumptrack_native" in built
    (jet,) = (p for name, p in built.items() if name != "_pumptrack_native")
    assert jet.stat().st_size < built["_pumptrack_native"].stat().st_size / 10
    assert Path(first.stdout.strip()) == built["_pumptrack_native"]  # the track rides the library
    stamp = generated[0].stat().st_mtime_ns
    second = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert second.returncode == 0 and second.stdout == first.stdout
    assert generated[0].stat().st_mtime_ns == stamp  # reused, not regenerated


HOSTILE = {
    "import": ("A*(1 - cos(k*x))", "__import__('os').system('true')", "__import__"),
    "attribute": ("A*(1 - cos(k*x))", "x.__class__", "__class__"),
    "lambda": ("A*(1 - cos(k*x))", "(lambda: 1)()", "lambda"),
    "unknown name": ("A*(1 - cos(k*x))", "A*(1 - cos(q*x))", "'q'"),
    "tower": ("A*(1 - cos(k*x))", "10**10**10", "exponent"),
    "huge": ("A*(1 - cos(k*x))", "x+" * 200_000 + "x", "too long"),
    "NaN": ("A*(1 - cos(k*x))", "sqrt(-1 - x**2)", "not finite"),
}


@pytest.mark.parametrize(
    "case",  # each case a new process: two stay quick, a parse refusal and a value refusal
    [
        c if c in ("import", "NaN") else pytest.param(c, marks=pytest.mark.slow)
        for c in sorted(HOSTILE)
    ],
)
def test_hostile_track_files_are_refused_before_any_derivation(tmp_path: Path, case: str) -> None:
    old, new, token = HOSTILE[case]
    path = _user_rollers(tmp_path, (old, new))
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(tmp_path / "cache")}
    proc = subprocess.run(
        [sys.executable, "-m", "pumptrack.solve", "--track", str(path), "--out", str(tmp_path)],
        capture_output=True, text=True, env=env, cwd=REPO,
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr
    assert str(path) in proc.stderr and "centreline[2]" in proc.stderr and token in proc.stderr
    assert not (tmp_path / "cache" / "tracks").exists()


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('centreline = ["x", "0", "A*(1 - cos(k*x))"]', 'centreline = ["0", "0", "A"]'),
         "tangent dc/ds is zero"),
        (('rider = "vertical"', 'rider = ["0", "0", "0*x"]'), "rider direction is zero"),
        (('rider = "vertical"', 'rider = "normal"\nbank = "0"\n'
          'flip_normal = 1'), "flip_normal"),
        (('rider = "vertical"', 'rider = "vertical"\nsurface = ["x", "0", "0"]'),
         "exactly one geometry"),
        (('length = "12*pi/k"', 'length = "-1"'), "positive"),
        (('[parameters]', '[parameters]\nbad-name = 1'), "not a valid name"),
    ],
)  # fmt: skip
def test_degenerate_or_malformed_tracks_are_refused(tmp_path, edit, message) -> None:
    path = _user_rollers(tmp_path, edit)
    with pytest.raises(tracks.TrackError, match=message) as err:
        tracks.load(str(path))
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_track_parameters_override_and_are_validated() -> None:
    higher = tracks.load("rollers", {"A": 0.3})
    base = tracks.load("rollers")
    z = np.array([[np.pi / 4, 6.0, 0.4, 0.0, 0.0]])
    p = Params().as_array()
    assert not np.allclose(dynamics.evaluate("rhs", z, p, "native", higher),
                           dynamics.evaluate("rhs", z, p, "native", base))  # fmt: skip
    assert higher.parameters["A"] == 0.3 and base.parameters["A"] == 0.2
    with pytest.raises(tracks.TrackError, match="no parameter 'B'"):
        tracks.load("rollers", {"B": 1.0})
    with pytest.raises(tracks.TrackError, match="finite"):
        tracks.load("rollers", {"A": float("nan")})


@pytest.mark.parametrize(
    "name", [*CLOSED_FORM, pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_native_and_python_jets_agree(name: str) -> None:
    track = tracks.load(name)
    s = np.linspace(-1.0, track.extent + 1.0, 2000)
    native_jet, python_jet = track.jet(s, 4, "native"), track.jet(s, 4, "python")
    scale = np.maximum(np.max(np.abs(python_jet), axis=0), 1e-3 * np.max(np.abs(python_jet)))
    assert np.max(np.abs(native_jet - python_jet) / scale) < 1e-12
    n = python_jet[:, [layout.jet_n(0, i) for i in range(3)]]
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, rtol=0, atol=1e-14)


@pytest.mark.parametrize(
    "name", [*CLOSED_FORM, pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_jet_derivatives_match_finite_differences(name: str) -> None:
    """Each order of the jet is the derivative in s of the one before (central differences)."""
    track = tracks.load(name)
    s = np.linspace(0.1, track.extent - 0.1, 200)
    eps = 1e-5 * max(1.0, track.extent / 10)
    plus, minus, mid = track.jet(s + eps, 4), track.jet(s - eps, 4), track.jet(s, 4)
    for k in range(layout.JET_ORDER):
        for part in (layout.jet_c, layout.jet_n):
            lo = [part(k, i) for i in range(3)]
            hi = [part(k + 1, i) for i in range(3)]
            fd = (plus[:, lo] - minus[:, lo]) / (2 * eps)
            scale = max(1.0, float(np.max(np.abs(mid[:, hi]))))
            assert np.max(np.abs(fd - mid[:, hi])) < 1e-5 * scale, (name, part.__name__, k)


def test_survey_files_are_fresh(tmp_path: Path) -> None:
    """pumptrack/tracks/builtin/oval-survey.{csv,toml} are what derive/survey.py writes."""
    from derive import survey

    for path in survey.write(tmp_path):
        assert path.read_bytes() == (BUILTIN_TRACKS / path.name).read_bytes(), path.name


@pytest.mark.parametrize(
    "name",
    [
        "rollers",
        pytest.param("oval", marks=pytest.mark.slow),
        pytest.param("oval-survey", marks=pytest.mark.slow),
    ],
)
def test_python_fallback_reaches_the_native_optimum(name: str) -> None:
    """Every track works without a C compiler: CasADi SX of the generated Python and the jet."""
    settings = OcpSettings(track=tracks.load(name), T=1.0)
    native_result = ocp.solve(settings, backend="native")
    python_result = ocp.solve(settings, backend="python")
    assert native_result.success and python_result.success
    assert (
        python_result.backend == "python" and python_result.iterations == native_result.iterations
    )
    assert python_result.objective == pytest.approx(native_result.objective, rel=1e-12)


def test_an_edited_track_file_is_read_again(tmp_path: Path) -> None:
    path = _user_rollers(tmp_path)
    assert tracks.load(str(path)).parameters["A"] == 0.2
    path.write_text(path.read_text(encoding="utf-8").replace("A = 0.2", "A = 0.15"), "utf-8")
    assert tracks.load(str(path)).parameters["A"] == 0.15


@pytest.mark.slow  # a user's track derived and built in an empty cache, twice at once
def test_two_processes_deriving_one_new_track_at_once(tmp_path: Path) -> None:
    """First uses racing in an empty cache both succeed and leave one generated folder."""
    path = _user_rollers(tmp_path)
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(tmp_path / "cache")}
    code = (
        "import numpy as np; from pumptrack import dynamics, tracks\n"
        f"t = tracks.load({str(path)!r})\n"
        "print(float(dynamics.s_ddot(np.array([0.7, 6.0, 0.4, 0.0]), 1.0, track=t)))\n"
    )
    procs = [
        subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    assert [p.returncode for p in procs] == [0, 0] and outs[0] == outs[1]
    assert len(list((tmp_path / "cache" / "tracks").iterdir())) == 1


@pytest.mark.slow  # a user's track derived twice, in new processes
def test_user_track_code_is_the_same_whatever_the_hash_seed(tmp_path: Path) -> None:
    """The jet code generated for a user's file is byte-identical across hash seeds."""
    path = _user_rollers(tmp_path, ('rider = "vertical"', 'rider = "normal"\nbank = "0.1*x"'))
    code = f"from pumptrack.tracks import build, spec_of; build.user_code(spec_of({str(path)!r}))"
    files = []
    for seed in ("1", "4242"):
        cache = tmp_path / f"cache{seed}"
        env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(cache), "PYTHONHASHSEED": seed}
        subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=300)
        files.append({p.name: p.read_bytes() for p in sorted(cache.glob("tracks/*/*"))})
    assert len(files[0]) == 3 and files[0] == files[1]


def test_a_solve_on_a_built_in_track_does_not_import_sympy(tmp_path: Path) -> None:
    """SymPy (0.3 s to import) derives tracks; solving on a derived one must not need it."""
    code = (
        "import sys\n"
        "from pumptrack import solve\n"
        f"assert solve.main(['--quiet', '--no-figures', '--out', {str(tmp_path)!r}]) == 0\n"
        "print(sorted(m for m in sys.modules if m.split('.')[0] == 'sympy')[:3])\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip().splitlines()[-1] == "[]"


def test_the_native_fourier_jet_takes_the_harmonics_as_the_python_one() -> None:
    """csrc/fourier.c rotates cos and sin on as pumptrack.tracks.fourier does, reseeding at the
    same harmonics, so the two backends compute the same numbers."""
    text = (Path(fourier.__file__).parents[1] / "csrc" / "fourier.c").read_text()
    match = re.search(r"^#define RESEED (\d+)$", text, re.M)
    assert match is not None and int(match.group(1)) == fourier.RESEED

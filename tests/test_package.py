"""pumptrack outside its checkout: what the wheel ships, and an installed wheel at work.

The slow tests build the wheel from this checkout without build isolation, install it with no
dependencies into a fresh virtual environment, and let that environment find the dependencies in
this interpreter's site-packages through a .pth file (which adds the folder to sys.path without
running its .pth files, so the checkout's editable install stays inactive). Nothing is
downloaded; the native library is compiled into an empty cache from the sources in the wheel.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tomllib
import zipfile
from fnmatch import fnmatch
from importlib.util import find_spec
from pathlib import Path

import pytest

from pumptrack import native, provenance, sources, tracks
from pumptrack.sources import BUILTIN_TRACKS, CSRC, GENERATED, PACKAGE, REPO
from pumptrack.tracks import build

PAPER_OBJECTIVE = -1610.7110852216758
PAPER_ITERATIONS = 25

needs_compiler = pytest.mark.skipif(
    shutil.which(native.compiler()[0]) is None, reason="no C compiler on this machine"
)


def test_package_data_covers_the_native_sources_and_the_generated_code() -> None:
    """Every file in csrc/ and generated/ is declared package data, so the wheel ships it."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    globs = config["tool"]["setuptools"]["package-data"]["pumptrack"]
    files = [p for folder in (CSRC, GENERATED) for p in folder.iterdir() if p.is_file()]
    assert len(files) > 20
    for path in files:
        name = path.relative_to(PACKAGE).as_posix()
        assert any(fnmatch(name, g) for g in globs), f"{name} is not package data"


def test_recorded_input_hash_is_the_generators() -> None:
    """The hash a user track's cache key takes in place of derive/ is derive/'s current one."""
    from derive.emit import input_hash

    assert sources.generated_input_hash() == input_hash()


def test_without_derive_a_user_track_keys_the_same_and_no_commit_is_recorded(
    monkeypatch: pytest.MonkeyPatch, tmp_path: Path
) -> None:
    """As in an installed package (no checkout around it): the run time does not need derive/."""
    spec = tracks.spec_of("rollers")
    key = build.code_hash(spec)
    monkeypatch.setattr(sources, "REPO", tmp_path)
    monkeypatch.setattr(sources, "DERIVE", tmp_path / "derive")
    assert not sources.in_checkout()
    with pytest.raises(FileNotFoundError, match="repository only"):
        sources.generator_sources()
    assert build.code_hash(spec) == key
    provenance.git_commit.cache_clear()
    try:
        assert provenance.git_commit() is None
    finally:
        provenance.git_commit.cache_clear()


def _run(args: list[str], **kwargs) -> subprocess.CompletedProcess[str]:
    proc = subprocess.run(args, capture_output=True, text=True, check=False, **kwargs)
    assert proc.returncode == 0, f"{args} failed:\n{proc.stdout}\n{proc.stderr}"
    return proc


def _env(cache: Path) -> dict[str, str]:
    """The environment of the installed package: no path to the checkout, its own cache."""
    drop = {"PYTHONPATH", "PYTHONHOME", "PYTHONSTARTUP", "PUMPTRACK_BACKEND", "VIRTUAL_ENV"}
    env = {k: v for k, v in os.environ.items() if k not in drop}
    return env | {"PUMPTRACK_CACHE_DIR": str(cache), "PYTHONNOUSERSITE": "1"}


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The python of a fresh virtual environment with the wheel of this checkout installed."""
    for backend in ("setuptools", "wheel"):
        if find_spec(backend) is None:
            pytest.skip(f"{backend} is missing (pip install -e '.[dev]'): the wheel is built here")
    root = tmp_path_factory.mktemp("wheel")
    src = root / "src"  # a copy: the build writes build/ and an egg-info beside its sources
    src.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy2(REPO / name, src / name)
    skip = shutil.ignore_patterns("__pycache__", "*.py[cod]", "*.so", "*.egg-info")
    shutil.copytree(PACKAGE, src / "pumptrack", ignore=skip)
    pip = [sys.executable, "-m", "pip", "--disable-pip-version-check", "--no-input"]
    offline = ["--no-deps", "--no-index"]
    dist = root / "dist"
    _run([*pip, "wheel", *offline, "--no-build-isolation", "--wheel-dir", str(dist), str(src)])
    (wheel,) = dist.glob("pumptrack-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert {"pumptrack/csrc/pumptrack_api.h", "pumptrack/generated/pumptrack_model.c"} <= names
    assert not [n for n in names if n.startswith(("derive/", "tests/", "bench/"))]

    venv = root / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    python = venv / "bin" / "python"
    _run([*pip, "--python", str(python), "install", *offline, str(wheel)])
    query = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    site = Path(_run([str(python), "-c", query]).stdout.strip())
    ours = dict.fromkeys(sysconfig.get_paths()[k] for k in ("purelib", "platlib"))
    (site / "pumptrack_test_dependencies.pth").write_text("".join(f"{p}\n" for p in ours))
    return python


def _imported_from(python: Path, cwd: Path, env: dict[str, str]) -> tuple[Path, bool]:
    """pumptrack.__file__ as that python imports it, and whether it thinks it is in a checkout."""
    code = "import pumptrack, pumptrack.sources as s; print(pumptrack.__file__, s.in_checkout())"
    file, checkout = _run([str(python), "-c", code], cwd=cwd, env=env).stdout.split()
    return Path(file).resolve(), checkout == "True"


@pytest.mark.slow
@needs_compiler
def test_installed_wheel_solves_the_paper_in_an_empty_folder(installed: Path, tmp_path: Path):
    """python -m pumptrack.solve from the wheel: it compiles the native library from the sources
    it ships into an empty cache and gives the paper's optimum."""
    folder, out, cache = tmp_path / "empty", tmp_path / "out", tmp_path / "cache"
    folder.mkdir()
    env = _env(cache)
    file, checkout = _imported_from(installed, folder, env)
    assert file.is_relative_to(installed.parent.parent.resolve()) and not checkout, file
    proc = _run(
        [str(installed), "-m", "pumptrack.solve", "--quiet", "--no-figures", "--out", str(out)],
        cwd=folder, env=env, timeout=900,
    )  # fmt: skip
    assert "fallback" not in proc.stderr, proc.stderr
    summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
    assert summary["objective"] == PAPER_OBJECTIVE
    assert summary["ipopt_iterations"] == PAPER_ITERATIONS
    assert summary["backend"] == "native" and summary["build_seconds"] is not None  # built here
    assert summary["provenance"]["git_commit"] is None
    assert [p for p in cache.iterdir() if (p / native.DIGEST_NAME).is_file()]


@pytest.mark.slow
@needs_compiler
def test_installed_wheel_derives_and_compiles_a_user_track(installed: Path, tmp_path: Path):
    """A closed-form track file from the wheel: its jet derived with SymPy and compiled into a
    variant of the library; a copy of the rollers equals the built-in rollers."""
    text = (BUILTIN_TRACKS / "rollers.toml").read_text(encoding="utf-8")
    path = tmp_path / "my-rollers.toml"
    path.write_text(text.replace('name = "rollers"', 'name = "my-rollers"'), encoding="utf-8")
    folder, cache = tmp_path / "empty", tmp_path / "cache"
    folder.mkdir()
    code = (
        "import numpy as np; from pumptrack import Params, dynamics, tracks\n"
        f"t = tracks.load({str(path)!r}); b = tracks.load('rollers')\n"
        "x = np.random.default_rng(0).uniform([-5, -9, 0.3, -2], [5, 9, 0.6, 2], (200, 4))\n"
        "z = np.column_stack([x, np.linspace(-8, 30, 200)])\n"
        "p = Params().as_array()\n"
        "for k in ('rhs', 'rhs_jac'):\n"
        "    mine, builtin = (dynamics.evaluate(k, z, p, 'native', tr) for tr in (t, b))\n"
        "    assert abs(mine - builtin).max() < 1e-12, k\n"
        "print(t.library().path)\n"
    )  # fmt: skip
    proc = _run([str(installed), "-c", code], cwd=folder, env=_env(cache), timeout=900)
    assert "fallback" not in proc.stderr, proc.stderr
    library = Path(proc.stdout.strip().splitlines()[-1])
    assert library.is_relative_to(cache) and (cache / "tracks").is_dir()

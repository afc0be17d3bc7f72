"""The native library's cache, concurrent builds, corruption, and the Python fallback."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pumptrack import dynamics, native
from pumptrack.native_build import MODULE_NAME
from pumptrack.sources import REPO

needs_compiler = pytest.mark.skipif(
    shutil.which(native.compiler()[0]) is None, reason="no C compiler on this machine"
)

PROBE = (
    "import numpy as np; from pumptrack import dynamics, native; "
    "lib = native.library(); "
    "print('native' if lib else 'python', lib.build_seconds if lib else None); "
    "print(repr(float(dynamics.s_ddot(np.array([0.7, 1.1, 0.4, 0.3]), 5.0))))"
)


def _run(env_extra: dict[str, str]) -> subprocess.CompletedProcess[str]:
    env = {k: v for k, v in os.environ.items() if k != "PUMPTRACK_BACKEND"} | env_extra
    return subprocess.run(
        [sys.executable, "-c", PROBE], cwd=REPO, env=env, capture_output=True, text=True
    )


@pytest.mark.slow  # two builds of the library from scratch
@needs_compiler
def test_empty_cache_builds_then_reuses(tmp_path: Path) -> None:
    first = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path)})
    assert first.returncode == 0, first.stderr
    assert first.stdout.startswith("native ") and "None" not in first.stdout.split("\n")[0]
    second = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path)})
    assert second.stdout.split("\n")[0] == "native None"  # loaded from the cache, not rebuilt
    assert first.stdout.split("\n")[1] == second.stdout.split("\n")[1]
    shutil.rmtree(tmp_path)
    third = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path)})
    assert third.stdout.startswith("native ") and "None" not in third.stdout.split("\n")[0]


@pytest.mark.slow  # two builds of the library from scratch
@needs_compiler
def test_corrupted_cache_is_detected_and_rebuilt(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("PUMPTRACK_CACHE_DIR", str(tmp_path))
    path, seconds = native.ensure_built()
    assert seconds is not None
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 2])  # truncated, as after a crash mid-write
    rebuilt, seconds = native.ensure_built()
    assert seconds is not None and rebuilt.read_bytes() != good[: len(good) // 2]
    assert rebuilt.name == native._library_name(None)
    assert native._cached_library(rebuilt.parent, rebuilt.name) == rebuilt
    _, again = native.ensure_built()
    assert again is None


@pytest.mark.slow  # a build from scratch, twice at once
@needs_compiler
def test_two_processes_building_at_once_both_succeed(tmp_path: Path) -> None:
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(tmp_path)}
    env.pop("PUMPTRACK_BACKEND", None)
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", PROBE],
            cwd=REPO,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for _ in range(2)
    ]
    results = [p.communicate(timeout=300) for p in procs]
    assert all(p.returncode == 0 for p in procs), [err for _, err in results]
    assert all(out.startswith("native") for out, _ in results)
    assert results[0][0].split("\n")[1] == results[1][0].split("\n")[1]
    folders = [p for p in tmp_path.iterdir() if not p.name.startswith("build-")]
    assert len(folders) == 1 and not [p for p in tmp_path.iterdir() if p.name.startswith("build-")]


def test_hidden_compiler_falls_back_to_python(tmp_path: Path) -> None:
    proc = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path), "CC": "/nonexistent"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("python")
    assert proc.stderr.count("using the Python fallback") == 1
    assert "no C compiler found" in proc.stderr
    fallback = float(proc.stdout.split("\n")[1])
    expected = float(dynamics.s_ddot(np.array([0.7, 1.1, 0.4, 0.3]), 5.0, backend="python"))
    assert fallback == expected


def test_build_key_covers_the_extra_sources(tmp_path: Path) -> None:
    """A library variant with a user track's jet is cached apart, keyed by the jet's text."""
    c_file, h_file = tmp_path / "jet.c", tmp_path / "jet.h"
    c_file.write_text("void pt_jet_x(int order, double s, const double *q, double *jet) {}\n")
    h_file.write_text("void pt_jet_x(int order, double s, const double *q, double *jet);\n")
    extra = native.Extra(name="track_x", files=((c_file, h_file),))
    assert native._library_name(extra) != native._library_name(None)
    assert native._library_name(None).startswith(MODULE_NAME)
    key = native.build_key(extra)
    assert key != native.build_key(None) and key == native.build_key(extra)
    c_file.write_text(c_file.read_text() + "/* changed */\n")
    assert native.build_key(extra) != key


def test_failed_compile_shows_the_compilers_output(tmp_path: Path) -> None:
    fake_cc = tmp_path / "fake-cc"
    fake_cc.write_text("#!/bin/sh\necho 'fake-cc: error: pretend the build broke' >&2\nexit 1\n")
    fake_cc.chmod(0o755)
    proc = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path / "cache"), "CC": str(fake_cc)})
    assert proc.returncode == 0
    assert "the C build failed" in proc.stderr
    assert "fake-cc: error: pretend the build broke" in proc.stderr


def test_environment_forces_python_backend(tmp_path: Path) -> None:
    proc = _run({"PUMPTRACK_CACHE_DIR": str(tmp_path), "PUMPTRACK_BACKEND": "python"})
    assert proc.stdout.startswith("python")
    assert "PUMPTRACK_BACKEND=python" in proc.stderr
    assert not list(tmp_path.iterdir())  # nothing was built

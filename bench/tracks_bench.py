"""Benchmark 5: tracks as data. A user's track file used for the first time and cached, and the
OCP on the other built-in tracks.

First use: a copy of a built-in track file under another name (so that it is a user's file, not
the built-in) is loaded in a child process with an empty ``PUMPTRACK_CACHE_DIR``: SymPy derives
its jet, the C is written and compiled alone into the track's jet module (and, the cache being
empty, the base library is built first), then one native evaluation runs. Cached: the same file
in a new process with that cache filled; the built-in track of the same geometry in a new process
is the reference of what a cached user file adds. Every time is taken inside the child, after its
imports (the child's whole wall time is kept too).
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

from bench.ocp_contenders import OcpContender
from bench.ocp_solves import ocp_run, warm_up
from bench.paths import REPO
from bench.plan import OTHER_TRACKS, USER_TRACK, Plan
from bench.timing import Run, alternate, stat
from pumptrack.initial_guesses import passive_guess
from pumptrack.problem import OcpSettings
from pumptrack.sources import BUILTIN_TRACKS
from pumptrack.tracks import load

#: name of the user's copy of the built-in track file
USER_TRACK_NAME = f"bench-{USER_TRACK}"

#: One first use of a track in a fresh process: argv[1] is the track (name or file); prints JSON.
FIRST_USE_SNIPPET = """
import json, sys, time
t0 = time.perf_counter()
import numpy as np
from pumptrack import dynamics, native, tracks
from pumptrack.params import Params
t1 = time.perf_counter()
said = []
track = tracks.load(sys.argv[1], say=said.append)
t2 = time.perf_counter()
base = native.library()
t3 = time.perf_counter()
z = np.zeros((8, 5))
z[:, 0], z[:, 1], z[:, 2] = np.linspace(0.0, 1.0, 8), 1.0, 0.4
out = dynamics.evaluate("rhs_jac", z, Params().as_array(), "native", track)
t4 = time.perf_counter()
lib = track.library()
jet = native.library(track.extra) if track.extra is not None else None
if base is None or lib is None or not np.all(np.isfinite(out)):
    raise SystemExit("no native evaluation of the track")
print(json.dumps({
    "import_s": t1 - t0,
    "load_s": t2 - t1,
    "base_library_s": t3 - t2,
    "first_eval_s": t4 - t3,
    "total_s": t4 - t1,
    "track_s": (t2 - t1) + (t4 - t3),
    "derived": bool(said),
    "base_built": base.build_seconds is not None,
    "jet_module": track.extra is not None,
    "jet_built": jet is not None and jet.build_seconds is not None,
}))
"""

#: keys of a first-use sample that are times [s] (the others are flags, checked not timed)
FIRST_USE_TIMES = ("import_s", "load_s", "base_library_s", "first_eval_s", "total_s", "track_s")


def user_track_file(folder: Path, builtin: str = USER_TRACK, name: str = USER_TRACK_NAME) -> Path:
    """A copy of a built-in track file renamed to ``name``: a user's file to the toolchain."""
    text = (BUILTIN_TRACKS / f"{builtin}.toml").read_text(encoding="utf-8")
    renamed, count = re.subn(
        rf'^name\s*=\s*"{re.escape(builtin)}"\s*$', f'name = "{name}"', text, flags=re.MULTILINE
    )
    if count != 1:
        raise ValueError(f"{builtin}.toml has no single 'name = \"{builtin}\"' line to rename")
    path = folder / f"{name}.toml"
    path.write_text(renamed, encoding="utf-8")
    return path


def first_use(track: str, cache: Path) -> dict[str, float]:
    """One first use of ``track`` in a child process with ``cache`` as PUMPTRACK_CACHE_DIR."""
    env = {**os.environ, "PUMPTRACK_CACHE_DIR": str(cache)}
    env.pop("PUMPTRACK_BACKEND", None)
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, "-c", FIRST_USE_SNIPPET, track],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        raise RuntimeError(f"first use of {track} failed:\n{proc.stdout}{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return {"wall_s": wall, **{k: float(v) for k, v in out.items()}}


def expect(sample: dict[str, float], what: str, **flags: bool) -> dict[str, float]:
    """The sample, after checking that it did (or skipped) the derivation and builds it should."""
    wrong = [k for k, v in flags.items() if bool(sample[k]) != v]
    if wrong:
        raise RuntimeError(f"{what}: expected {flags}, got {[(k, sample[k]) for k in wrong]}")
    return {k: v for k, v in sample.items() if k not in flags}


def first_use_bench(plan: Plan, folder: Path) -> dict:
    """The user's track file cold (empty cache) and cached, and the built-in, alternated."""
    home = Path(tempfile.mkdtemp(prefix="track-", dir=folder))
    path = str(user_track_file(home))
    warm = Path(tempfile.mkdtemp(prefix="cache-", dir=folder))
    expect(first_use(path, warm), "filling the cache", derived=True, jet_built=True)

    def cold() -> dict[str, float]:
        fresh = Path(tempfile.mkdtemp(prefix="cache-", dir=folder))
        flags = {"derived": True, "base_built": True, "jet_module": True, "jet_built": True}
        return expect(first_use(path, fresh), "first use", **flags)

    flags = {"derived": False, "base_built": False, "jet_built": False}
    runs: dict[str, Run] = {
        "first_use": cold,
        "cached": lambda: expect(first_use(path, warm), "cached use", jet_module=True, **flags),
        "builtin": lambda: expect(
            first_use(USER_TRACK, warm), "built-in", jet_module=False, **flags
        ),
    }
    samples = alternate(runs, plan.repeats)
    out: dict = {k: {key: stat(v) for key, v in s.items()} for k, s in samples.items()}
    out["user_track"] = {"copy_of": USER_TRACK, "name": USER_TRACK_NAME}
    out["cached_adds_s"] = med(out["cached"], "total_s") - med(out["builtin"], "total_s")
    return out


def med(entry: dict, key: str) -> float:
    """Median of one stat of a contender."""
    return entry[key]["median"]


def track_settings(plan: Plan, name: str) -> OcpSettings:
    """The OCP of a built-in track: its file's [defaults], the horizon shortened by --quick."""
    settings = OcpSettings(track=load(name))
    return settings if plan.track_T is None else replace(settings, T=plan.track_T)


def track_ocp_bench(plan: Plan) -> dict:
    """Native solves of the OCP on the other built-in tracks, alternated."""
    native = OcpContender("(a) native externals", "native", False)
    settings = {name: track_settings(plan, name) for name in OTHER_TRACKS}
    for s in settings.values():
        warm_up(s)
    runs = {name: ocp_run(native, s, passive_guess(s)) for name, s in settings.items()}
    samples = alternate(runs, plan.repeats)
    keys = ("setup_s", "solve_s", "nlp_eval_s", "ipopt_s", "iterations")
    return {
        name: {
            "label": f"track {name}, native externals",
            "N": s.N,
            "T": s.T,
            "coordinate": s.track.coordinate,
            **{k: stat(samples[name][k]) for k in keys},
            "objective": samples[name]["objective"][-1],
            "objective_spread": max(samples[name]["objective"]) - min(samples[name]["objective"]),
            "success": all(v == 1.0 for v in samples[name]["success"]),
        }
        for name, s in settings.items()
    }


def tracks_bench(plan: Plan, folder: Path) -> dict:
    """Benchmark 5: a user's track file first used and cached; the OCP on the other tracks."""
    return {"first_use": first_use_bench(plan, folder), "ocp": track_ocp_bench(plan)}

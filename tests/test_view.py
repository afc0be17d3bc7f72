"""ride.html in a real headless Chromium, the scene it draws on every track, the animation.

The browser test needs Debian's chromium (/usr/bin/chromium; .ci/run installs it) and
playwright; without them it is skipped, except under CI, where it must run.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from pumptrack import (
    derived,
    figure_kit,
    figures,
    guide,
    guide_colours,
    layout,
    ocp,
    parallel,
    passive,
    solve,
    tracks,
)
from pumptrack.evaluation import evaluate_solution
from pumptrack.problem import OcpSettings
from pumptrack.scenarios.registry import OUTPUT_SCENARIOS
from pumptrack.view import animation, browser, page, scene
from pumptrack.view.__main__ import main as view_main

#: The page may ask for nothing but itself and what it makes in memory.
LOCAL_URL = re.compile(r"^(file|data|blob):")
SHOWN_TIME = re.compile(r"t = ([0-9.]+) s")


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The default command's output on a short horizon (the paper's track, figures included)."""
    out = tmp_path_factory.mktemp("short")
    assert solve.main(["--quiet", "--T", "0.6", "--out", str(out)]) == 0
    return out


def _ride_data(html: Path) -> dict:
    text = html.read_text(encoding="utf-8")
    block = re.search(r'<script id="ride-data" type="application/json">(.*?)</script>', text, re.S)
    assert block is not None
    return json.loads(block.group(1))


def _trajectory(folder: Path) -> dict[str, np.ndarray]:
    with (folder / "trajectory.csv").open(encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    return {name: np.array([float(row[name] or "nan") for row in rows]) for name in rows[0]}


def test_default_run_writes_the_viewer_and_png_figures_only(short_run: Path) -> None:
    names = figures.file_names(figures.figures_for(OUTPUT_SCENARIOS), formats=("png",))
    assert all((short_run / n).is_file() for n in names)
    assert not list(short_run.glob("*.svg"))
    html = short_run / page.FILE
    assert 1e6 < html.stat().st_size < 3e6  # plotly.js packed inside: self-contained, small
    text = html.read_text(encoding="utf-8")
    assert '<script src="http' not in text and "<link" not in text


def _needs_browser() -> None:
    missing = []
    if shutil.which(browser.CHROMIUM) is None:
        missing.append(f"no Chromium at {browser.CHROMIUM}")
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        missing.append("playwright is not installed")
    if missing and os.environ.get("CI"):
        pytest.fail("; ".join(missing) + " (.ci/run installs them)")
    if missing:
        pytest.skip("; ".join(missing))


@pytest.mark.slow  # a headless Chromium plays ride.html
def test_viewer_in_headless_chromium_plays_without_errors(solved: Path) -> None:
    _needs_browser()
    seen = browser.visit(solved / page.FILE, play_seconds=1.0, size=(960, 640))
    assert seen.errors == []
    assert seen.requests and all(LOCAL_URL.match(url) for url in seen.requests), seen.requests
    before, after = (SHOWN_TIME.search(text) for text in (seen.shown_before, seen.shown_after))
    assert before is not None and after is not None, (seen.shown_before, seen.shown_after)
    assert float(before.group(1)) == 0.0
    assert float(after.group(1)) > 0.0  # the animation advanced
    shot = np.asarray(Image.open(io.BytesIO(seen.screenshot)).convert("RGB")).astype(int)
    plot = shot[shot.shape[0] // 5 :]  # below the controls: the 3-D scene
    drawn = np.any(np.abs(plot - 255) > 40, axis=2)
    assert 0.05 < drawn.mean() < 0.9  # the surface, the line, the axes: not a blank page
    colours = np.unique(plot.reshape(-1, 3) // 8, axis=0)
    assert len(colours) > 200  # shaded surface and the speed colour scale, not a flat fill
    rider = np.all(np.abs(plot - np.array([178, 24, 43])) < 30, axis=2)
    assert rider.sum() > 20  # the rider is drawn
    extend = np.all(np.abs(plot - np.array([214, 96, 77])) < 20, axis=2)
    assert extend.sum() > 20  # the rider's path in the colour of its phase
    phase = re.search(r"phase: (\w+)", seen.shown_after)
    assert phase is not None and phase.group(1) in guide.PHASES, seen.shown_after


@pytest.mark.parametrize(
    "track", ["paper", "rollers", "oval", pytest.param("oval-survey", marks=pytest.mark.slow)]
)
def test_every_track_gets_a_viewer_that_shows_its_run(tmp_path: Path, track: str) -> None:
    out = tmp_path / track
    args = ["--quiet", "--no-figures", "--track", track, "--T", "0.5", "--out", str(out)]
    assert solve.main(args) == 0
    data, traj = _ride_data(out / page.FILE), _trajectory(out)
    assert data["track"] == track
    assert np.allclose(data["t"], traj["t"], atol=1e-4)
    assert np.allclose(data["normal"], traj["N"], atol=0.51)
    assert np.allclose(data["speed"], traj["speed"], atol=1e-3)
    bike, arrow = np.array(data["bike"]).T, np.array(data["arrow"])[:, :3]
    # the arrow is the ground force G = N nu + T t + S (nu x t) at the stated scale
    force = np.sqrt(traj["N"] ** 2 + traj["T"] ** 2 + traj["S"] ** 2)
    length = np.linalg.norm(arrow - bike, axis=1)
    assert np.allclose(length * data["newtonPerMetre"], force, rtol=1e-3, atol=5.0)
    low, high = np.array(data["bounds"]).T
    for points in (bike, np.array(data["rider"]).T, arrow):
        assert np.all(points >= low - 1e-3) and np.all(points <= high + 1e-3)
    assert data["zExaggeration"] >= 1.0
    # the readout's link power and push, and the limits marked where they bind or break
    assert np.allclose(data["power"], traj["P_link"], atol=0.51)
    judged = json.loads((out / "summary.json").read_text())["rideable"]
    assert [m["name"] for m in data["limits"]] == ["ground", "grip", "power", "push", "pull"]
    marked = {m["name"]: m for m in data["limits"]}
    peak = judged["power"]["limit_W"]
    for name, value, limit in (("ground", -traj["N"], 1.0),
                               ("power", traj["P_link"], peak * (1 + 1e-6))):  # fmt: skip
        beyond = np.zeros(value.size, bool)
        beyond[marked[name]["beyond"]] = True
        assert np.all(value[beyond] > limit - 1e-3) and np.all(value[~beyond] <= limit + 1e-3)
    at_peak = np.abs(peak - traj["P_link"])
    binds = np.zeros(at_peak.size, bool)
    binds[marked["power"]["binds"]] = True
    assert np.all(at_peak[binds] <= 1e-4 * peak + 1e-3)  # within AT_LIMIT of the peak
    assert np.all(binds[at_peak <= 1e-4 * peak - 1e-3])
    # the phase at every grid point as the guide reads it, in the guide's colours
    assert data["phase"] == list(guide.phases(traj["dl"]))
    assert data["phaseColours"] == guide_colours.PHASE_COLOURS
    assert {f["kind"] for f in data["features"]} <= set(data["featureColours"])
    if track == "rollers":  # realistic: the rider reaches the peak power, the ground never pulls
        assert binds.any() and not marked["ground"]["beyond"]


@pytest.mark.parametrize("name, laps", [("rollers", 0.0), ("oval", 2.5)])
def test_features_are_marked_on_the_line_where_the_run_passes_them(name: str, laps: float):
    """A made-up run along the line (2.5 laps of the oval from s = 0.3, the rollers' straight
    from 2 to 15): each measured feature is marked once per pass, on the drawn line itself (the
    laps lifted), at its distance along the line; the phases are the guide's of l'."""
    track = tracks.load(name)
    n = 4001
    lo, hi = (0.3, 0.3 + laps * track.extent) if track.closed else (2.0, 15.0)
    s = np.linspace(lo, hi, n)
    t = np.linspace(0.0, 4.0, n)
    bike = track.jet(s, 1)[:, [layout.jet_c(0, i) for i in range(3)]]
    rate = 0.2 * np.sin(7.0 * t)
    zero = np.zeros(n)
    sc = scene.compose(track, t, s, 0.3 + zero, rate, 5.0 + zero, 700.0 + zero, bike,
                       bike + [0.0, 0.0, 0.3], np.zeros((n, 3)), zero, zero)  # fmt: skip
    assert sc.phase == guide.phases(rate) and set(sc.phase) == set(guide.PHASES)
    measured = tracks.features.measure(track).features()
    shifts = [k * track.extent for k in range(-1, 4)] if track.closed else [0.0]
    expected = sorted((f.label, f.s + d) for f in measured for d in shifts if lo <= f.s + d <= hi)
    got = sorted((p.label, p.s) for p in sc.features)
    assert [g[0] for g in got] == [e[0] for e in expected]
    assert [g[1] for g in got] == pytest.approx([e[1] for e in expected], abs=1e-12)
    assert len(sc.features) > len(measured) if track.closed else len(sc.features) > 5
    arc = tracks.arclength.arc_length(track)
    for p in sc.features:
        drawn = [np.interp(p.s, s, sc.line[:, i]) for i in range(3)]
        assert np.allclose(p.point, drawn, atol=2e-3), p  # on the lap's line as drawn
        assert p.m == pytest.approx(float(arc.metres(p.s)), abs=1e-6)
        assert p.lap == (int((p.s - lo) // track.extent) + 1 if track.closed else 0)
    data = page.ride_data(sc, float(t[1]))
    assert [f["at"] for f in data["features"]] == [pytest.approx(p.point, abs=6e-4)
                                                   for p in sc.features]  # fmt: skip


def test_flat_tracks_are_drawn_with_exaggerated_heights() -> None:
    """Rollers of 0.3 m on a straight: heights are scaled up; the paper's torus much less."""
    factors = {}
    for name in ("rollers", "paper"):
        result = ocp.solve(OcpSettings(track=tracks.load(name)))  # the track's own T
        s = result.settings
        optimum = derived.evaluate(result.t, result.x, result.u, s.h, s.params, s.track)
        sc = scene.build(result.trajectory(), result.settings.track, optimum, result.backend)
        points = np.concatenate([sc.surface.reshape(3, -1).T, sc.bike, sc.rider])
        horizontal, height = scene.geometry_size(points)
        shown = sc.z_exaggeration * height
        assert shown >= scene.MIN_HEIGHT_FRACTION * horizontal - 0.05 * height  # 1 decimal
        assert sc.z_exaggeration == 1.0 or shown < 1.3 * scene.MIN_HEIGHT_FRACTION * horizontal
        moving = scene.at_times(sc, sc.t)
        assert np.allclose(moving["bike"], sc.bike) and np.allclose(moving["arrow"], sc.arrow)
        factors[name] = sc.z_exaggeration
    assert factors["rollers"] > 1.5 * factors["paper"] and factors["rollers"] > 3


@pytest.mark.slow  # renders a GIF and an MP4
def test_animation_is_in_real_time_and_moves(short_run: Path) -> None:
    out = short_run
    assert view_main([str(out), "--gif", "--mp4", "--quiet"]) == 0
    frames = round(0.6 * animation.FPS) + 1
    with Image.open(out / "ride.gif") as gif:
        assert gif.n_frames == frames
        assert gif.info["duration"] == 1000 // animation.FPS  # real time: 40 ms a frame
        first = np.asarray(gif.convert("RGB")).copy()
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
        assert gif.size == (animation.WIDTH, animation.HEIGHT)
    assert np.mean(np.any(first != last, axis=2)) > 0.001  # the rider moved, the readout changed
    import imageio_ffmpeg

    reader = imageio_ffmpeg.read_frames(str(out / "ride.mp4"))
    meta = next(reader)
    count = sum(1 for _ in reader)
    assert count == frames and meta["fps"] == animation.FPS
    assert meta["size"] == (animation.WIDTH, animation.HEIGHT)


def test_animate_option_and_its_config_key_are_checked(tmp_path: Path, capsys) -> None:
    assert solve.main(["--animate", "avi", "--out", str(tmp_path)]) == 2
    assert "invalid choice: 'avi'" in capsys.readouterr().err
    config = tmp_path / "c.toml"
    config.write_text('animate = "webm"\n', encoding="utf-8")
    assert solve.main(["--config", str(config), "--out", str(tmp_path)]) == 2
    assert "key 'animate' must be one of mp4, gif" in capsys.readouterr().err


def test_view_refuses_a_folder_without_results(tmp_path: Path, capsys) -> None:
    assert view_main([str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err


def test_parallel_run_keeps_order_and_raises() -> None:
    assert parallel.run(lambda i: i * i, 5, processes=2) == [0, 1, 4, 9, 16]
    assert parallel.run(lambda i: i, 3, processes=1) == [0, 1, 2]

    def fails(i: int) -> int:
        if i == 2:
            raise ValueError("job 2")
        return i

    with pytest.raises(ValueError, match="job 2"):
        parallel.run(fails, 4, processes=2)


@pytest.mark.skipif(sys.platform != "linux", reason="the runnable count is Linux's")
def test_workers_leave_a_core_to_a_process_that_is_running_now(monkeypatch) -> None:
    """A spinning process is runnable all the time: the workers count it at once, while the
    one-minute load average would have seen little of it yet."""
    monkeypatch.delenv("PUMPTRACK_JOBS", raising=False)
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.2)
        assert parallel.busy_cores() >= 1
        assert parallel.workers() <= max(1, parallel.usable_cores() - 1)
    finally:
        spinner.kill()
        spinner.wait()


def test_delta_v_label_stays_inside_its_panel_with_a_short_horizon() -> None:
    """With T = 3 the Delta v of states.png (c) used to spill out of the panel."""
    import matplotlib as mpl
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    result = ocp.solve(OcpSettings(T=3.0))
    runs = passive.runs_for(result)
    data = figure_kit.FigureData(result, runs, evaluate_solution(result, runs))
    with mpl.rc_context(figure_kit.STYLE):
        fig = figures.FIGURES[0].draw(data)
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        panel = fig.axes[2]  # (c) bike speed
        box = panel.get_window_extent(renderer)
        texts = [t for t in panel.get_legend().get_texts() if "Delta" in t.get_text()]
        assert len(texts) == 1
        extent = texts[0].get_window_extent(renderer)
        assert box.x0 <= extent.x0 and extent.x1 <= box.x1
        assert box.y0 <= extent.y0 and extent.y1 <= box.y1
        track = next(s for s in figures.FIGURES if s.stem == "track").draw(data)
        assert all(ax.name == "rectilinear" for ax in track.axes)  # no squashed 3-D axes


def test_a_missing_plotly_costs_the_viewer_not_the_results(tmp_path: Path, monkeypatch, capsys):
    def no_plotly() -> Path:
        raise RuntimeError("ride.html needs the plotly package: pip install plotly")

    monkeypatch.setattr(page, "plotly_js", no_plotly)
    args = ["--quiet", "--no-figures", "--T", "0.3", "--out", str(tmp_path)]
    assert solve.main(args) == 0
    assert "ride.html not written: ride.html needs the plotly package" in capsys.readouterr().err
    assert (tmp_path / "summary.json").is_file() and not (tmp_path / page.FILE).exists()

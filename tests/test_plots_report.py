"""Figures (pumptrack.plots) and report.md (pumptrack.report) of one real solve of the OCP."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import matplotlib as mpl
import numpy as np
import pytest
from matplotlib import image
from matplotlib.figure import Figure

from pumptrack import figure_kit, figures, passive, plots, report, report_text, results, tracks
from pumptrack.evaluation import evaluate_solution
from pumptrack.scenarios.registry import OUTPUT_SCENARIOS, for_track
from tests import figure_checks

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
MIN_PNG_BYTES = 10_000
STEMS = [spec.stem for spec in figures.figures_for(for_track(tracks.load("paper")))]
#: The report's table rows (label prefix) and where their "ours" value lives in summary.json.
OURS = {
    "initial bike speed": lambda s: s["speed_0"],
    "phi(T)": lambda s: s["s_T"],
    "Delta v": lambda s: s["paper"]["delta_v"],
    "passive, l0 = l_min": lambda s: s["passive"]["l_min"]["time_to_target"],
    "passive, l0 = l_mid": lambda s: s["passive"]["l_mid"]["time_to_target"],
    "passive, l0 = l_max": lambda s: s["passive"]["l_max"]["time_to_target"],
    "fastest passive run": lambda s: s["passive_best"],
    "best passive time": lambda s: s["passive_best_time"],
    "Delta t": lambda s: s["delta_t"],
    "lap-time reduction": lambda s: s["lap_time_reduction_percent"],
}


@pytest.fixture(scope="module")
def summary(solved: Path) -> dict:
    return json.loads((solved / "summary.json").read_text(encoding="utf-8"))


def _table(markdown: str) -> dict[str, list[str]]:
    """The comparison table of report.md: label -> [paper, ours, difference] cells."""
    start = markdown.index("| quantity | paper | ours |")
    rows = {}
    for line in markdown[start:].splitlines()[2:]:
        if not line.startswith("|"):
            break
        label, *cells = (c.strip() for c in line.strip("|").split("|"))
        rows[label] = cells
    return rows


def _rerun(module: str, folder: Path, *args: str) -> None:
    """Run ``python -m module folder args...`` as a user would."""
    done = subprocess.run(
        [sys.executable, "-m", module, str(folder), *args],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stderr


def test_solve_with_svg_writes_every_figure_in_both_formats(solved: Path) -> None:
    names = figures.file_names(figures.figures_for(for_track(tracks.load("paper"))))
    assert len(names) == 2 * len(STEMS) == len(set(names))
    missing = [n for n in names if not (solved / n).is_file()]
    assert not missing


@pytest.mark.parametrize("stem", STEMS)
def test_png_is_a_valid_non_trivial_image(solved: Path, stem: str) -> None:
    path = solved / f"{stem}.png"
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    assert path.stat().st_size > MIN_PNG_BYTES
    pixels = image.imread(path)
    assert pixels.ndim == 3 and pixels.shape[2] in (3, 4)
    assert min(pixels.shape[:2]) > 300
    rgb = np.round(pixels[..., :3] * 255).astype(np.uint32)
    colours = np.unique((rgb[..., 0] << 16) | (rgb[..., 1] << 8) | rgb[..., 2])
    assert colours.size > 16
    ink = np.mean(np.any(pixels[..., :3] < 0.9, axis=2))
    assert 0.01 < ink < 0.6  # drawn on, but not a filled block


@pytest.mark.parametrize("stem", STEMS)
def test_svg_parses_as_xml(solved: Path, stem: str) -> None:
    root = ET.parse(solved / f"{stem}.svg").getroot()
    assert root.tag.endswith("svg")
    assert len(list(root.iter())) > 50


def test_report_ours_column_equals_summary(solved: Path, summary: dict) -> None:
    rows = _table((solved / "report.md").read_text(encoding="utf-8"))
    assert len(rows) == len(OURS)
    for prefix, ours in OURS.items():
        (label,) = [label for label in rows if label.startswith(prefix)]
        value, cell = ours(summary), rows[label][1]
        if isinstance(value, str):
            assert cell == value, label
        else:
            assert float(cell) == pytest.approx(value, abs=0.5 * 10.0**-report_text.DIGITS), label


def test_report_paper_column_equals_summary_paper(solved: Path, summary: dict) -> None:
    rows = _table((solved / "report.md").read_text(encoding="utf-8"))
    paper = summary["paper"]["reference"]
    speed = next(cells for label, cells in rows.items() if label.startswith("initial bike speed"))
    assert float(speed[0]) == paper["speed_0"]
    assert rows["lap-time reduction [%]"][0] == f"{paper['lap_time_reduction_percent']:g}"
    assert rows["passive, l0 = l_min: time to reach phi(T) [s]"][0] == "-"


def test_report_links_only_existing_files(solved: Path) -> None:
    text = (solved / "report.md").read_text(encoding="utf-8")
    links = set(re.findall(r"\]\(([^)]+)\)", text))
    assert {f"{stem}.png" for stem in STEMS} <= links
    assert all((solved / link).is_file() for link in links)


def test_report_states_the_appendix_verdict_and_the_a_finding(solved: Path) -> None:
    text = (solved / "report.md").read_text(encoding="utf-8")
    assert "Appendix A **agree**" in text
    assert "a is not l''" in text
    assert "phi = pi/4" in text


def test_passive_runs_conserve_energy(summary: dict) -> None:
    drift = summary["passive_energy_drift"]["max_relative"]
    assert set(drift) == {"l_min", "l_mid", "l_max"}
    assert all(0.0 < v < 1e-6 for v in drift.values())


def test_summary_settings_round_trip(solved: Path, summary: dict) -> None:
    result = results.load_result(solved)
    assert json.loads(json.dumps(result.settings.as_dict())) == summary["settings"]
    assert result.x.shape == (summary["settings"]["N"] + 1, 4)


@pytest.mark.slow  # a new process draws every figure again
def test_plots_module_re_renders_identical_figures(solved: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(solved, copy)
    for name in figures.file_names(figures.figures_for(OUTPUT_SCENARIOS)):
        (copy / name).unlink()
    _rerun("pumptrack.plots", copy, "--svg")
    for name in figures.file_names(figures.figures_for(OUTPUT_SCENARIOS)):
        assert (copy / name).read_bytes() == (solved / name).read_bytes(), name


@pytest.mark.slow  # a new process writes the report again
def test_report_module_re_renders_the_same_report(solved: Path, tmp_path: Path) -> None:
    copy = tmp_path / "copy"
    shutil.copytree(solved, copy)
    (copy / "report.md").unlink()
    _rerun("pumptrack.report", copy)
    assert (copy / "report.md").read_text() == (solved / "report.md").read_text()


def test_modules_refuse_a_folder_without_results(tmp_path: Path, capsys) -> None:
    assert plots.main([str(tmp_path)]) == 2
    assert report.main([str(tmp_path)]) == 2
    assert "summary.json" in capsys.readouterr().err


@pytest.fixture(scope="module")
def figure_data(solved: Path) -> figure_kit.FigureData:
    result = results.load_result(solved)
    runs = passive.runs_for(result)
    return figure_kit.FigureData(
        result, runs, evaluate_solution(result, runs), for_track(result.settings.track)
    )


@pytest.mark.parametrize("stem", STEMS)
def test_figure_texts_fit_the_canvas_and_do_not_overlap(
    figure_data: figure_kit.FigureData, stem: str
) -> None:
    """The fixed layout (figure_kit.frame) leaves room for every label, title, tick label and
    legend: each lies on the canvas and clashes with none (but its own axis's tick labels);
    every axis that shows numbers names its unit, and no legend covers a line."""
    (spec,) = [s for s in figures.figures_for(figure_data.scenarios) if s.stem == stem]
    with mpl.rc_context(figure_kit.STYLE):
        fig = figure_checks.render(spec.draw(figure_data))
        outside, clashes = figure_checks.misplaced_texts(fig)
        assert not outside, outside
        assert not clashes, clashes
        assert not figure_checks.axes_without_units(fig)
        assert not figure_checks.legends_over_data(fig)


def test_the_layout_checks_see_a_legend_over_a_line_and_an_axis_without_unit() -> None:
    """The checks above can fail: a legend drawn over a flat line (and over stairs), a y axis
    labelled without a unit; the same line below an axes-top legend with room passes."""
    with mpl.rc_context(figure_kit.STYLE):
        fig = Figure(figsize=(4, 3))
        ax = fig.subplots()
        ax.plot([0, 1], [0.5, 0.5], label="flat")
        ax.stairs([0.2, 0.8], [0, 0.5, 1], label="steps")
        ax.set(xlabel="t [s]", ylabel="height", ylim=(0, 1))
        ax.legend(loc="center")
        figure_checks.render(fig)
        assert figure_checks.axes_without_units(fig) == ["'': y 'height'"]
        (covered,) = figure_checks.legends_over_data(fig)
        assert covered.startswith("legend of '' covers")
        ax.get_legend().remove()
        ax.set_ylim(0, 0.9)
        figure_kit.frame(fig)
        figure_kit.legend_on_top(ax)
        assert not figure_checks.legends_over_data(figure_checks.render(fig))

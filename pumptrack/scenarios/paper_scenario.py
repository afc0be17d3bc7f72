"""The paper's scenario as the core sees it (:class:`pumptrack.scenario.Scenario`): its entry in
summary.json, its side-by-side terminal table, its figures and its report sections, on the
paper's track only."""

from __future__ import annotations

from pumptrack.arrays import FloatArray
from pumptrack.scenario import FigureEmbed, Scenario
from pumptrack.scenarios import paper
from pumptrack.tracks import Track
from pumptrack.trajectory import LAP_TOL


class PaperScenario(Scenario):
    """Golembiewski et al.'s Section III: summary.json's ``paper``."""

    name = "paper"
    compare_time = paper.T_COMPARE

    def applies(self, track: Track) -> bool:
        return paper.applies(track)

    def figures(self) -> tuple:
        """The measured ride against the optimum, the measured a against l''."""
        # lazy: the figures import matplotlib, which a run without figures does not need
        from pumptrack.scenarios import paper_figures

        return paper_figures.FIGURES

    def summary(self, t: FloatArray, speed: FloatArray, summary: dict) -> dict:
        """The reference numbers and the speed gain; the lap-time claim on a one-lap min-time."""
        kind = summary["objective_kind"]
        one_lap = kind in ("min-time", "laps") and abs(summary["laps"] - 1.0) <= LAP_TOL
        return paper.summary(t, speed, one_lap)

    def table_rows(self, summary: dict) -> list[tuple[str, str, str]] | None:
        """The paper beside ours: its distance problem, or a minimum-time lap."""
        if summary["objective_kind"] == "distance" or summary[self.name]["lap_claim"]:
            return paper.table_rows(summary)
        return None

    def report_sections(
        self, summary: dict, names: list[str], figure: FigureEmbed, head: list[str]
    ) -> tuple[list[str], list[str]]:
        """The reproduction report on the distance problem on the paper's line; else the lap
        claim in the head (a free line is not the paper's problem)."""
        # lazy: as figures()
        from pumptrack.scenarios import paper_report

        if (
            summary["objective_kind"] == "distance"
            and summary.get("line", {}).get("mode") != "free"
        ):
            return (
                paper_report.head_sections(summary, names, figure),
                paper_report.tail_sections(names, figure),
            )
        if summary[self.name]["lap_claim"]:
            head = [*head[:4], "## The paper's lap-time claim",
                    paper_report.lap_claim_table(summary), *head[4:]]  # fmt: skip
        return head, []

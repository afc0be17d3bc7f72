"""report.md's text: the run's numbers, the solver's account and the checks behind them, on any
track, with the sections of the scenarios that apply (the paper's: every number it reports
beside ours, with its own checks). Numbers come from summary.json, never typed in here;
``python -m pumptrack.report`` is the command that rewrites a folder's report.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

from pumptrack import derived, guide_text
from pumptrack.figures import captions, figures_for
from pumptrack.params import Params
from pumptrack.results import passive_label
from pumptrack.scenario import FigureEmbed, Scenario

#: Decimals of the "ours" column (and of the difference).
DIGITS = 4


def value_cell(v: float | str | None, digits: int | None = None) -> str:
    """A table cell: None as "-", floats with ``digits`` decimals (None: as printed)."""
    if v is None:
        return "-"
    if isinstance(v, str):
        return v
    return f"{v:.{digits}f}" if digits is not None else f"{v:g}"


def results_table(summary: dict) -> str:
    """The Markdown table of a run's numbers on any track."""
    c = summary["coordinate"]
    rows = [
        ("objective", summary["objective_kind"]),
        ("T [s]", summary["T"]),
        (f"{c}(T)", summary["s_T"]),
        ("laps in T", summary["laps"]),
        *((f"lap {k} [s]", v) for k, v in enumerate(summary["lap_times"] or [], start=1)),
        ("initial bike speed [m/s]", summary["speed_0"]),
        ("final bike speed [m/s]", summary["speed_T"]),
        ("mean bike speed [m/s]", summary["mean_speed"]),
        ("mean positive link power [W]", summary["mean_power_W"]),
        *((f"passive, l0 = {passive_label(k, v)}: time to reach {c}(T) [s]", v["compared_time"])
          for k, v in summary["passive"].items()),
        ("fastest passive run", summary["passive_best"]),
        ("Delta t = best passive - T [s]", summary["delta_t"]),
        ("time reduction vs best passive [%]", summary["lap_time_reduction_percent"]),
    ]  # fmt: skip
    lines = ["| quantity | value |", "| --- | ---: |"]
    lines += [f"| {label} | {value_cell(v, DIGITS)} |" for label, v in rows]
    return "\n".join(lines)


def rideable_section(summary: dict, names: list[str], figure: FigureEmbed) -> str:
    """Does the optimum stay on the ground, what grip and power does it need (numbers)."""
    c, r = summary["contact"], summary["rider"]
    s = summary["settings"]["params"]
    weight = (s["m_b"] + s["m_r"]) * s["g_grav"]
    ground = (
        f"the ground would have to pull: N falls to {c['normal_force_min_N']:.0f} N at "
        f"t = {c['normal_force_min_t']:.3f} s (lift-off)"
        if c["lift_off"]
        else f"it stays on the ground: N >= {c['normal_force_min_N']:.0f} N "
        f"(t = {c['normal_force_min_t']:.3f} s), at most {c['normal_force_max_N']:.0f} N = "
        f"{c['normal_force_max_N'] / weight:.1f} times the weight"
    )
    peak, reference = r["power_link_max_W"], derived.RIDER_PEAK_POWER_W
    verdict = "above" if peak > reference else "within"
    return (
        f"Over grid points and RK4 stages {ground}. {grip_sentence(c)} The rider's link "
        f"power peaks at {peak:.0f} W ({peak / reference:.1f} "
        f"times, {verdict}, the {reference:.0f} W peak pedalling power of elite BMX "
        "riders: Rylands et al., JEPonline 16(3), 2013); the link work over the run is "
        f"{r['work_link_J']:.0f} J, the work of the internal force pair "
        f"{r['work_internal_J']:.0f} J (the difference is the ground's work along the imposed "
        f"path). {losses_sentence(summary)} {limits_sentence(summary)} "
        f"{verdict_sentence(summary)}\n\n" + figure("contact", names)
    )


def grip_sentence(contact: dict) -> str:
    """The friction coefficient the line needs, where and over which part: the ratio is
    reported only where the ground carries at least derived.GRIP_MIN_LOAD of the weight."""
    share = f"{derived.GRIP_MIN_LOAD:.0%}"
    if contact["grip_max"] is None:
        return (f"The ground never carries {share} of the weight, so no friction coefficient "
                "is reported.")  # fmt: skip
    return (
        f"The line needs a friction coefficient mu = {contact['grip_max']:.2f} (at "
        f"t = {contact['grip_max_t']:.2f} s, {contact['grip_max_dist_m']:.1f} m along the "
        f"line); where the ground carries under {share} of the weight the ratio is not shown."
    )


def _lossy(summary: dict) -> bool:
    """True when the run's model has rolling resistance or air drag."""
    return Params(**summary["settings"]["params"]).has_losses


#: summary.json's rideable checks whose limits may bind, with how the report names them.
BINDING = (("ground", "binds", "N >= 0"), ("grip", "binds", "the grip"),
           ("power", "binds", "the peak power"), ("force", "push_binds", "the force-velocity push"),
           ("force", "pull_binds", "the arms' pull"))  # fmt: skip


def verdict_sentence(summary: dict) -> str:
    """Whether the optimum can be ridden (summary.json's rideable), against whom, and where
    the rider's and the ground's limits bind."""
    r = summary.get("rideable")
    if r is None:
        return ""
    who = r["judged_against"]
    head = f"Judged against the {who['rider']} rider on {who['surface']}: " + (
        "rideable." if r["verdict"] == "yes" else f"not rideable: {'; '.join(r['reasons'])}."
    )
    binds = [
        f"{name} at {b['share']:.0%} of the points (t = {b['t_first']:.2f} to {b['t_last']:.2f} s)"
        for check, key, name in BINDING
        for b in [r.get(check, {}).get(key)]
        if b and b["share"] > 0
    ]
    return head + (f" At their limit: {', '.join(binds)}." if binds else "")


def losses_sentence(summary: dict) -> str:
    """What rolling resistance and air drag took, or that the model has none."""
    p, lost = summary["settings"]["params"], summary["losses"]
    if not _lossy(summary):
        return "Without losses (the paper's model) nothing is lost to rolling or air."
    return (
        f"With c_rr = {p['c_rr']:g}, CdA = {p['CdA']:g} m^2 and rho = {p['rho']:g} kg/m^3, "
        f"rolling resistance took {lost['rolling_J']:.0f} J and air drag {lost['air_J']:.0f} J."
    )


def limits_sentence(summary: dict) -> str:
    """Which limits the OCP enforced at the RK4 stages, and how well they hold."""
    s = summary["settings"]
    on = [
        text
        for key, text in (
            ("min_normal_force", "N >= {:g} N"),
            ("grip", "grip <= {:g}"),
            ("max_power", "P_link <= {:g} W"),
            ("pull_force", "F_link >= -{:g} N"),
        )
        if s.get(key) is not None
        for text in [text.format(s[key])]
    ]
    if s.get("push_force") is not None:
        on.append(f"F_link <= {s['push_force']:g} N (1 - l' / {s['push_speed']:g} m/s)")
    if not on:
        return "The OCP had no contact or power limits."
    return (
        f"The OCP enforced {', '.join(on)} at every RK4 stage (largest violation "
        f"{summary['max_path_violation']:.1e})."
    )


def provenance_line(summary: dict) -> str:
    """Versions, commit and command of the run (summary.json's provenance), if recorded."""
    p = summary.get("provenance")
    if not p:
        return "Provenance: not recorded in this summary.json."
    versions = ", ".join(f"{k} {p[k]}" for k in ("pumptrack", "python", "casadi", "ipopt", "sympy",
                                                 "numpy"))  # fmt: skip
    return (
        f"Provenance: {versions}; commit {p['git_commit'] or 'none (not a checkout)'}; "
        f"run {p['date']} as `{' '.join(p['command'])}`; track spec hash `{p['track_hash'][:12]}`."
    )


#: Where the report's free-line section points.
_LINE_FIGURE = "the figure `track` draws it beside the file's path, over the strip it may use."


def free_line_sentence(summary: dict) -> str:
    """The chosen line of a run on a free line (summary.json's ``line``), in one sentence."""
    f = summary["line"]
    w, (lo, hi) = f["coordinate"], f["strip"]
    return (
        f"free line: {w} in [{lo:.4g}, {hi:.4g}] chosen from {f['w_start']:.4g} to "
        f"{f['w_end']:.4g} (spans {f['w_min']:.4g}-{f['w_max']:.4g}, at most "
        f"{f['largest_offset_from_path']:.4g} from the file's path); {f['distance_m']:.2f} m "
        f"along it, {f['path_distance_m']:.2f} m along the file's path to the same "
        f"{summary['coordinate']} (the metres above are the path's)"
    )


def _track_section(summary: dict) -> str:
    tr = summary["track"]
    extent = f"lap {tr['lap']:.4g}" if tr["closed"] else f"length {tr['length']:.4g}"
    params = ", ".join(f"{k} = {v:g}" for k, v in tr["parameters"].items()) or "none"
    return (
        f"Track **{tr['name']}** ({tr['kind']}, from `{tr['source']}`, spec hash "
        f"`{tr['spec_hash'][:12]}`): coordinate {tr['coordinate']}, "
        f"{'closed' if tr['closed'] else 'open'}, {extent}; parameters {params}."
    )


def figure(stem: str, names: list[str], captions: dict[str, str]) -> str:
    """The PNG embed of a figure (with its SVG link and caption), or a note when it was not
    drawn."""
    if f"{stem}.png" not in names:
        return f"*(figure `{stem}` not drawn: run `python -m pumptrack.plots` on this folder)*"
    svg = f" ([SVG]({stem}.svg))" if f"{stem}.svg" in names else ""
    return f"![{stem}]({stem}.png)\n\nFigure `{stem}`: {captions[stem]}.{svg}"


def _solver(summary: dict) -> str:
    s = summary["settings"]
    return "\n".join(
        [
            f"- {summary['solver']} status: **{summary['ipopt_status']}** "
            f"(success: {'yes' if summary['ipopt_success'] else 'no'})",
            f"- iterations: {summary['ipopt_iterations']}",
            f"- solve time: {summary['solve_seconds']:.3f} s, NLP build time: "
            f"{summary['build_seconds']:.3f} s ({summary['backend']} backend)",
            f"- objective: {summary['objective']:.6f}, largest continuity defect: "
            f"{summary['max_defect']:.1e}",
            f"- grid: T = {summary['T']:g} s, h = {summary['T'] / s['N']:g} s, N = {s['N']} RK4 "
            "shooting intervals",
        ]
    )


def _energy(summary: dict, names: list[str], figure: FigureEmbed) -> str:
    e = summary["passive_energy_drift"]
    worst = max(e["max_relative"].values())
    runs = ", ".join(f"{k}: {v:.2e}" for k, v in e["max_relative"].items())
    h = summary["T"] / summary["settings"]["N"]
    if _lossy(summary):
        return (
            "With the losses, K + U changes by the link's work less what rolling resistance and "
            "air drag take, exactly for the exact dynamics; the residual of that balance along "
            f"the passive runs ({e['duration_seconds']:g} s each, RK4, h = {h:g} s; the work by "
            "the integrator's own stage quadrature) measures the integrator's error. Largest "
            f"relative residual |E(t) - E(0) - W_link + W_loss| / E(0): **{worst:.2e}** "
            f"({runs}).\n\n" + figure("energy", names)
        )
    return (
        f"With u = 0 the link does no work, so K + U is a constant of the exact dynamics; "
        f"its drift along the passive runs ({e['duration_seconds']:g} s each, RK4, h = "
        f"{h:g} s) measures the integrator's error. Largest relative "
        f"drift |E(t) - E(0)| / E(0): **{worst:.2e}** ({runs}).\n\n" + figure("energy", names)
    )


def render(summary: dict, figure_names: list[str], scenarios: tuple[Scenario, ...] = ()) -> str:
    """The whole report.md text, with the sections of the scenarios that apply."""
    figure_list = "\n".join(f"- [{n}]({n})" for n in figure_names) or "- (none drawn)"
    embed = partial(figure, captions=captions(figures_for(scenarios)))
    head = [
        f"# Optimal pumping on the track '{summary['track']['name']}' "
        f"({summary['objective_kind']})",
        "Every number below is read from `summary.json` of this folder.",
        "## The run",
        results_table(summary),
        embed("states", figure_names),
        embed("passive", figure_names),
    ]
    tail: list[str] = []
    for scenario in scenarios:
        head, more = scenario.report_sections(summary, figure_names, embed, head)
        tail += more
    if summary.get("line", {}).get("mode") == "free":
        head += ["## The line", free_line_sentence(summary).capitalize() + "; " + _LINE_FIGURE]
    if "guide" in summary:
        head += ["## The pumping guide", guide_text.section(summary, figure_names, embed)]
    sections = [
        *head,
        "## The solver",
        _solver(summary),
        "## Is it rideable? Contact, grip and the rider's power",
        rideable_section(summary, figure_names, embed),
        "## Energy conservation" if not _lossy(summary) else "## Energy balance",
        _energy(summary, figure_names, embed),
        *tail,
        "## The track",
        _track_section(summary) + "\n\n" + embed("track", figure_names),
        "## Figures",
        figure_list,
        "## Provenance",
        provenance_line(summary),
    ]
    return "\n\n".join(sections) + "\n"


def write(
    out: Path, summary: dict, figure_names: list[str], scenarios: tuple[Scenario, ...] = ()
) -> Path:
    """Write out/report.md; its path."""
    path = out / "report.md"
    path.write_text(render(summary, figure_names, scenarios), encoding="utf-8")
    return path

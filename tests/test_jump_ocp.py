"""Minimum time with jumps on the roller benchmark: the optimum's constraints, its replay
through the event-driven simulator, the comparisons, and the command line's refusals."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from pumptrack import (
    derived,
    dynamics,
    fatigue,
    guide,
    hybrid_output,
    integrator,
    jump_search,
    jump_starts,
    layout,
    loss_presets,
    ocp,
    simulate,
    solve,
    tracks,
)
from pumptrack.event_rollout import FLIGHT, GROUND, LANDING
from pumptrack.hybrid_model import HybridModel
from pumptrack.problem import OcpSettings
from pumptrack.scenarios import roller_benchmark as bench
from pumptrack.tracks.arclength import arc_length
from tests.test_view import _ride_data

#: Intervals of the test problem (the README's runs have the default 500).
N_TEST = 200


@pytest.fixture(scope="module")
def settings() -> OcpSettings:
    return OcpSettings(objective="min-time", track=tracks.load("rollers"), params=bench.PARAMS,
                           x0=bench.X0, l_bounds=bench.L_BOUNDS, u_bounds=bench.U_BOUNDS,
                           target=bench.TARGET, intervals=N_TEST, solver="ipopt")  # fmt: skip


@pytest.fixture(scope="module")
def solution(settings: OcpSettings) -> jump_search.JumpSolution:
    return jump_search.solve_with_jumps(settings)


def _by_start(solution: jump_search.JumpSolution, start: str) -> jump_search.JumpSolution:
    return next(c for c in solution.candidates if c.start == start)


@pytest.mark.slow  # the solution fixture: every sequence solved with jumps
def test_every_sequence_optimum_keeps_its_constraints(
    solution: jump_search.JumpSolution, settings: OcpSettings
) -> None:
    """Defects <= 1e-8, N >= 0 at the ground stages, gap >= 0 at the flight stages, the
    lift-off's N falling through 0, landing on the surface from above, the target reached."""
    assert [c.start for c in solution.candidates] == ["passive", "ground only", "grazing"]
    for c in solution.candidates:
        r = c.result
        assert r.success and c.consistent
        assert r.max_defect <= 1e-8
        assert r.min_normal_force >= -1e-8
        assert r.min_gap >= -1e-8
        for before, after in r.lift_off_normal:
            assert before >= -1e-8 and after <= 1e-8
        for ph in r.phases:
            assert ph.T > 0
            lo, hi = settings.l_bounds
            assert np.all((ph.x[:, -2] >= lo - 1e-9) & (ph.x[:, -2] <= hi + 1e-9))
        for a in r.phases[:-1]:
            if a.mode == FLIGHT:
                assert abs(a.x[-1, 2]) <= 1e-9 and a.x[-1, 3] < 0  # landing from above
        assert r.phases[-1].x[-1, 0] == pytest.approx(settings.target, abs=1e-9)


@pytest.mark.slow  # the solution fixture: every sequence solved with jumps
def test_the_passive_sequence_flies_and_loses_energy_at_landing(
    solution: jump_search.JumpSolution,
) -> None:
    """The optimum over ground-flight-ground flies (not a vanished phase) and its landing costs
    the energy the impact law gives (K+ - K- < 0, the run's energy account closes)."""
    c = _by_start(solution, "passive")
    assert tuple(ph.mode for ph in c.result.phases) == (GROUND, FLIGHT, GROUND)
    flight = c.result.phases[1]
    assert flight.T > 0.1 and np.max(flight.x[:, 2]) > 0.05
    (landing,) = [e for e in c.run.events if e.kind == LANDING]
    assert landing.energy_change < -100.0


@pytest.mark.slow  # the solution fixture: every sequence solved with jumps
def test_replay_through_the_simulator_agrees(
    solution: jump_search.JumpSolution, settings: OcpSettings
) -> None:
    """With the optimum's own steps the simulator integrates exactly what the NLP did, so T and
    the events agree to what the defects left (each <= max_defect, N of them, amplified at most
    tenfold along the ride) and the root finder (1e-12 s); with half the step (h^4 smaller RK4
    error) T moves by the grid's discretisation error only (< 1e-6 s). The grazing start's
    flights land at almost no normal speed, where a landing's time is fixed only to about
    sqrt(gap error / gap''): its replay is held to the phases and T (1e-6 s)."""
    model = HybridModel(settings.track, settings.params)
    for c in solution.candidates:
        r = c.result
        modes = tuple(ph.mode for ph in r.phases)
        tol = 1e-9 + 10 * sum(r.plan.intervals) * r.max_defect  # 1e-9 .. 5e-7 measured
        same = jump_search.replay(model, r, settings)
        assert jump_starts.phases_of(same)[0] == modes
        assert same.time_to_target == pytest.approx(r.T, abs=tol if c.start != "grazing" else 1e-6)
        if c.start != "grazing":
            for a, b in zip(c.run.events, same.events, strict=True):
                assert a.kind == b.kind and abs(a.t - b.t) < tol
        half = min(ph.T / ph.u.size for ph in r.phases) / 2
        fine = jump_search.replay(model, r, settings, h=half)
        assert jump_starts.phases_of(fine)[0] == modes
        assert abs(fine.time_to_target - r.T) < 1e-6


@pytest.mark.slow  # the solution fixture: every sequence solved with jumps
def test_optimum_beats_passive_and_matches_the_ground_only_solver(
    solution: jump_search.JumpSolution, settings: OcpSettings
) -> None:
    """Every sequence's optimum beats the passive ride (1.398 s); the optimum with flight allowed
    is no slower than the ground-only one of pumptrack.ocp (N >= 0, a different NLP), and its
    ground-only sequence reproduces that one."""
    held = ocp.solve(settings.with_(min_normal_force=0.0))
    assert held.success
    passive = solution.passive.time_to_target
    assert passive == pytest.approx(1.398254, abs=1e-6)
    for c in solution.candidates:
        assert c.result.T < passive
    assert solution.result.T <= held.T + 1e-9
    assert _by_start(solution, "ground only").result.T == pytest.approx(held.T, abs=1e-8)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--objective", "distance"], "--jumps needs --objective min-time"),
        (["--animate"], "--animate is not supported with --jumps"),
        (["--solver", "fatrop"], "fatrop"),
        (["--line", "free"], "--line free has no flight yet"),
        (["--track", "paper"], "no flight on track 'paper'"),
    ],
)
def test_bad_settings_are_refused_in_one_line(extra, message, tmp_path, capsys) -> None:
    argv = ["--scenario", "roller-benchmark", "--jumps", "--quiet", "--out", str(tmp_path)]
    if "--track" in extra:
        argv += ["--x0", "0", "1", "0.4", "0"]
    assert solve.main(argv + extra) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err


def test_command_line_writes_a_replayable_optimum(tmp_path, capsys, monkeypatch) -> None:
    """solve --jumps prints a progress line per iteration of every round (not --quiet; on one
    core, where no start's loop runs in a worker), and writes simulate's keys and a
    trajectory.csv with a phase column that pumptrack.simulate --u replays to the same time."""
    monkeypatch.setenv("PUMPTRACK_JOBS", "1")
    out = tmp_path / "opt"
    argv = ["--scenario", "roller-benchmark", "--jumps", "--N", "100", "--no-figures",
            "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    lines = [x for x in capsys.readouterr().out.splitlines() if x.startswith("iter ")]
    rounds = [r for c in summary["sequences"] for r in c["rounds"]]
    assert sum(x.split()[1] == "0" for x in lines) == len(rounds)  # each round from its start
    assert len(lines) >= sum(r["iterations"] + 1 for r in rounds)  # restoration's lines too
    assert all(" defect " in x and " violation " in x for x in lines)
    assert {"phases", "events", "T", "time_to_target", "sequences", "ground_only"} <= set(summary)
    assert summary["phases"][-1]["t1"] == pytest.approx(summary["T"], abs=1e-12)
    assert (out / "ride.html").stat().st_size > 100_000  # the viewer, plotly inlined
    data = _ride_data(out / "ride.html")
    marked = {m["name"]: m for m in data["limits"]}
    assert list(marked) == ["ground", "grip", "power", "push", "pull"]
    peak = summary["link_power_max_W"]  # the ideal optimum, judged against the paper's rider
    assert peak > 1200.0 and marked["power"]["beyond"]  # is marked where it is beyond 1.2 kW
    header = (out / "trajectory.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "phase"]
    # the guide's stretches end at the run's lift-offs and landings, where the events are
    arc = arc_length(tracks.load("rollers"), reach=[e["s"] for e in summary["events"]])
    ends = {r["end"]: r["to_m"] for r in summary["guide"]["stretches"]}
    assert summary["events"] and (out / "guide.csv").exists()
    count: dict[str, int] = {}
    for e in summary["events"]:
        count[e["kind"]] = count.get(e["kind"], 0) + 1
        label = f"{e['kind']} {count[e['kind']]}"
        at = next(m for name, m in ends.items() if label in name)
        assert at == pytest.approx(float(arc.metres(e["s"])), abs=1e-9)
    # the viewer's phases are the guide's of l' on its grid, flight included; the features the
    # run passes are marked on the line c(s) (s: the point of the line below the bike)
    rows = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1,
                      usecols=(0, header.index("x"), header.index("dl")))  # fmt: skip
    assert data["phase"] == list(guide.phases(np.interp(data["t"], rows[:, 0], rows[:, 2])))
    track = tracks.load(bench.TRACK)
    passed = [f for f in tracks.features.measure(track).features()
              if rows[0, 1] <= f.s <= rows[-1, 1]]  # fmt: skip
    assert [f["label"] for f in data["features"]] == [f.label for f in passed] != []
    c = track.jet(np.array([f.s for f in passed]), 1)[:, [layout.jet_c(0, i) for i in range(3)]]
    assert np.allclose([f["at"] for f in data["features"]], c, atol=6e-4)
    h = summary["replay"]["h"]
    again = tmp_path / "replay"
    assert simulate.main(["--scenario", "roller-benchmark", "--jumps", "--quiet",
                              "--no-figures", "--u", str(out / "trajectory.csv"), "--h", str(h),
                              "--out", str(again)]) == 0  # fmt: skip
    replayed = json.loads((again / "summary.json").read_text())
    assert replayed["time_to_target"] == pytest.approx(summary["T"], abs=1e-9)
    assert [e["kind"] for e in replayed["events"]] == [e["kind"] for e in summary["events"]]
    capsys.readouterr()


#: Intervals of the limited problems below (smaller: four more jump searches).
N_LIMITED = 150
#: The limits and losses composed with flight, and what each one changes in the settings.
LIMITED = {
    "max-power": {"max_power": 1000.0},
    "no-lift-off": {"min_normal_force": 200.0},
    "grip": {"grip": 0.8},
    "pull": {"pull_force": 60.0},  # the unlimited optimum pulls 108 N, in flight too
    "losses": {"params": replace(bench.PARAMS, **loss_presets.preset("asphalt"))},
}


@pytest.fixture(scope="module")
def limited(settings: OcpSettings) -> dict[str, tuple[OcpSettings, jump_search.JumpSolution]]:
    """Each of LIMITED's problems with jumps, solved."""
    out = {}
    for name, change in LIMITED.items():
        s = settings.with_(intervals=N_LIMITED, **change)
        out[name] = (s, jump_search.solve_with_jumps(s))
    return out


def _ground_nodes(sol: jump_search.JumpSolution) -> tuple[np.ndarray, np.ndarray]:
    """States (s, s', l, l') and inputs at the nodes of the ground phases (u held from each)."""
    xs, us = [], []
    for ph in sol.result.phases:
        if ph.mode == GROUND:
            xs.append(ph.x[:-1])
            us.append(ph.u)
    return np.concatenate(xs), np.concatenate(us)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(LIMITED))
def test_limits_and_losses_compose_with_flight(limited, solution, name: str) -> None:
    """Every limit and the losses apply with flight: the optimum is consistent, no faster than
    without the limit, and the limit holds at the nodes by the native kernels (code apart from
    the NLP's CasADi functions), binding where it binds (max-power to 1e-6 relative, no-lift-off
    to 1e-4 N, the pull along the link in flight to 1e-6 relative)."""
    s, sol = limited[name]
    r = sol.result
    assert r.success and sol.consistent
    assert r.max_defect <= 1e-8 and r.max_path_violation <= 1e-6
    assert r.T >= solution.result.T - 1e-9
    x, u = _ground_nodes(sol)
    contact = dynamics.contact(x, u, s.params, "native", s.track)
    if name == "max-power":
        model = HybridModel(s.track, s.params)
        power = hybrid_output.table(model, sol.run).power_link  # ground and flight nodes
        assert power.max() <= 1000.0 * (1 + 1e-6)
        assert power.max() >= 1000.0 * (1 - 1e-6)  # the limit binds
        assert np.max(contact.power_link) <= 1000.0 * (1 + 1e-6)
    elif name == "no-lift-off":
        assert contact.normal.min() >= 200.0 - 1e-6
        # binds at a stage, to the interior point's distance from an active bound (2.5e-6 N)
        assert r.min_normal_force == pytest.approx(200.0, abs=1e-4)
    elif name == "grip":
        assert np.max(contact.grip) <= 0.8 * (1 + 1e-6)
    elif name == "pull":  # the rider's limits hold in flight (kernel F_link at every node)
        model = HybridModel(s.track, s.params)
        flown = [c for c in sol.candidates
                 if c.result.success and c.consistent and np.any(c.run.mode == FLIGHT)]  # fmt: skip
        assert flown  # a consistent optimum flies: the limit is checked in flight
        in_flight = []
        for c in flown:
            force = hybrid_output.table(model, c.run).force_link
            assert force.min() >= -60.0 * (1 + 1e-6)
            in_flight.append(force[c.run.mode == FLIGHT].min())
        assert min(in_flight) <= -60.0 * (1 - 1e-6)  # and binds there
    else:  # losses: rolling and air take energy, the energy account closes
        assert s.params.has_losses
        model = HybridModel(s.track, s.params)
        tab = hybrid_output.table(model, sol.run)
        assert np.max(tab.loss) > 0.0


@pytest.mark.slow
def test_the_command_takes_the_limits_with_jumps(tmp_path, capsys) -> None:
    """solve --jumps --max-power: no longer refused; summary.json says the limit and the peak."""
    out = tmp_path / "limited"
    argv = ["--scenario", "roller-benchmark", "--jumps", "--max-power", "1000", "--N",
            str(N_LIMITED), "--quiet", "--no-figures", "--out", str(out)]  # fmt: skip
    assert solve.main(argv) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["limits"]["max_power_W"] == 1000.0
    assert summary["link_power_max_W"] <= 1000.0 * (1 + 1e-6)
    assert summary["ocp"]["max_path_violation"] <= 1e-6


def _stage_powers(model: HybridModel, s: OcpSettings, ph) -> np.ndarray:
    """The link power at the RK4 stages of a phase's intervals (n, 4), by code apart from the
    NLP's: the native contact kernel on the ground (derived.evaluate), the flight kernels
    stepped by NumPy in flight."""
    n = ph.u.size
    h = ph.T / n
    if ph.mode == GROUND:
        t = h * np.arange(n + 1)
        return derived.evaluate(t, ph.x, ph.u, h, s.params, s.track).stage_contact.power_link
    out = np.empty((n, 4))
    for k in range(n):
        def f(w, u):
            return model.block("flight_rhs", model.hybrid("flight_rhs", np.append(w, u)), "f")[0]

        points, _ = integrator.stages(f, ph.x[k], ph.u[k], h)
        out[k] = model.kinematics(np.array(points), np.full(4, ph.u[k]))["P_link"][:, 0]
    return out


@pytest.mark.slow  # two jump searches
def test_the_w_prime_balance_is_a_state_through_flight_and_landing(settings) -> None:
    """CP 300 W, W' 100 J on the roller benchmark with jumps: the balance binds (>= 0, at 0
    somewhere), and the exact balance of the optimum (Skiba's rate without smoothing, RK4 on the
    link power at every stage, phase after phase) is never below the NLP's and within the
    smoothing's SMOOTHING / 2 per second above it; a W' of 1000 J does not bind."""
    s = settings.with_(intervals=N_LIMITED, critical_power=300.0, w_prime=100.0)
    sol = jump_search.solve_with_jumps(s)
    r = sol.result
    assert r.success and sol.consistent and r.max_defect <= 1e-8
    assert any(ph.mode == FLIGHT for ph in r.phases)  # the balance goes through a flight
    assert r.min_balance is not None and -1e-6 <= r.min_balance <= 1e-3  # binds
    model = HybridModel(s.track, s.params)
    w, t0 = 100.0, 0.0
    for ph in r.phases:
        exact = fatigue.balance(_stage_powers(model, s, ph), ph.T / ph.u.size, 300.0, 100.0, w)
        nlp_balance = 100.0 * ph.b
        t_end = t0 + ph.T
        assert np.all(exact >= nlp_balance - 1e-6)  # the smoothing is on the safe side
        assert np.all(exact <= nlp_balance + fatigue.SMOOTHING / 2 * t_end + 1e-6)
        w, t0 = float(exact[-1]), t_end
    loose = jump_search.solve_with_jumps(s.with_(w_prime=1000.0)).result
    assert loose.success and loose.min_balance is not None and loose.min_balance > 100.0
    assert r.T >= loose.T - 1e-9  # the tighter W' costs time

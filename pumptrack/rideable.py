"""Can a rider ride it? A run's derived quantities judged against a human rider on real ground.

A converged optimum of the ideal model may need the ground to pull the bike down, a grip no
tyre has, or ten kilowatts from the rider: a wrong answer for a rider, however exact. Every
result is judged here, at the grid points and the RK4 stages, against the run's rider
(:mod:`pumptrack.riders`; an ideal run against the paper's measured rider, whose reach and
l'' bounds are the ideal model's and whose strength is the ``trained`` rider's, on ``asphalt``):

- ground: N >= 0 (the ground only pushes; GROUND_SLACK below zero allowed for the solver's
  tolerance);
- grip: sqrt(S^2 + T^2) <= mu N where the ground pushes, to the grip row's smoothing
  (pumptrack.path_constraints.GRIP_SMOOTHING, 0.03 N) and FORCE_SLACK;
- power: P_link <= the rider's peak power;
- force: the push along the link within the force-velocity profile,
  F_link <= F0 (1 - l' / v0), and the pull within the arms', F_link >= -pull;
- reach: l and l'' within the rider's bounds;
- w_prime: the W' balance of the critical-power model (:mod:`pumptrack.fatigue`) stays >= 0.

The result is summary.json's ``rideable`` and the terminal's last line (:func:`line`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from pumptrack import fatigue, layout, loss_presets, riders
from pumptrack.arrays import FloatArray
from pumptrack.derived import GRIP_MIN_LOAD, Derived, grip_shown
from pumptrack.path_constraints import GRIP_SMOOTHING
from pumptrack.problem import OcpSettings

#: How far below zero N may be and still count as the ground pushing [N] (the solver's
#: constraint tolerance is ~1e-8 of the forces, kilonewtons).
GROUND_SLACK = 1.0
#: The relative slack of the rider's and the surface's limits (the solver's tolerance).
RELATIVE_SLACK = 1e-6
#: The slack of a limit in newtons on forces of kilonewtons (the grip's friction) [N].
FORCE_SLACK = 1e-2
#: The surface an ideal run's grip is judged on.
JUDGED_SURFACE = "asphalt"


def _judged(settings: OcpSettings) -> tuple[riders.Rider, float, str]:
    """The rider, grip and surface a run is judged against."""
    rider = settings.rider or riders.rider(riders.MEASURED)
    if settings.rider is not None and settings.grip is not None:
        return rider, settings.grip, "the run's grip limit"
    return rider, loss_presets.GRIP[JUDGED_SURFACE], JUDGED_SURFACE


def _kw(watts: float) -> str:
    return f"{watts / 1000:.1f} kW" if abs(watts) >= 1000 else f"{watts:.0f} W"


#: Where summary.json's rideable puts each limit's ``binding``: (check, key).
BINDS_KEY = {"ground": ("ground", "binds"), "grip": ("grip", "binds"),
             "power": ("power", "binds"), "push": ("force", "push_binds"),
             "pull": ("force", "pull_binds")}  # fmt: skip
#: One check's figures (summary.json) and the reasons it fails (the terminal's verdict).
Check = tuple[dict[str, Any], list[str]]
#: How close to its limit a value counts as at it (relative to the limit's scale).
AT_LIMIT = 1e-4


def binding(gap: FloatArray, t: FloatArray, scale: float) -> dict[str, Any]:
    """Where a limit binds: the share of grid points and stages whose ``gap`` (limit minus
    value, >= 0 where it holds) is within AT_LIMIT of the scale, and the first and last time."""
    at = np.abs(gap) <= AT_LIMIT * scale
    if not at.any():
        return {"share": 0.0, "t_first": None, "t_last": None}
    return {"share": float(at.mean()), "t_first": float(t[at].min()), "t_last": float(t[at].max())}


#: Each limit's gap (limit minus value, >= 0 where it holds), the scale AT_LIMIT is of, and
#: how far beyond it still counts as held (the solver's tolerance), from the quantities.
Gaps = dict[str, tuple[FloatArray, float, float]]


def limit_gaps(q: Mapping[str, FloatArray], rider: riders.Rider, mu: float) -> Gaps:
    """The gaps of the ground (N >= 0), the grip (where the ground pushes), the peak power and
    the push and the pull along the link, from arrays of ``normal``, ``along``, ``lateral``,
    ``power_link``, ``force_link`` and ``rate_link`` (the contact's names)."""
    normal, force = q["normal"], q["force_link"]
    profile = rider.push_force * (1 - q["rate_link"] / rider.push_speed)
    return {
        "ground": (normal, GROUND_SLACK / AT_LIMIT, GROUND_SLACK),
        # in newtons: the friction within mu N and the grip row's smoothing (path_constraints)
        "grip": (np.where(normal > 0, mu * normal + GRIP_SMOOTHING
                          - np.hypot(q["along"], q["lateral"]), np.inf),
                 GROUND_SLACK / AT_LIMIT, FORCE_SLACK),  # fmt: skip
        "power": (rider.peak_power - q["power_link"], rider.peak_power,
                  rider.peak_power * RELATIVE_SLACK),
        "push": (profile - force, rider.push_force, rider.push_force * RELATIVE_SLACK),
        "pull": (force + rider.pull_force, rider.push_force, rider.pull_force * RELATIVE_SLACK),
    }  # fmt: skip


def limit_labels(rider: riders.Rider, mu: float, surface: str) -> dict[str, str]:
    """Each limit of :func:`limit_gaps` in words, with its value."""
    return {
        "ground": "the ground only pushes (N >= 0)",
        "grip": f"grip {mu:.2f} ({surface})",
        "power": f"peak link power {_kw(rider.peak_power)}",
        "push": f"push: force-velocity F0 {rider.push_force:.0f} N, v0 {rider.push_speed:.1f} m/s",
        "pull": f"pull: the arms' {rider.pull_force:.0f} N",
    }


#: The quantities the limits read (:func:`limit_gaps`), by the contact's names.
LIMIT_QUANTITIES = ("normal", "along", "lateral", "grip", "power_link", "force_link",
                    "rate_link")  # fmt: skip


def marks(d: Derived, settings: OcpSettings) -> list[dict[str, Any]]:
    """Where each limit binds and where it is broken, at the grid points of a run (the viewer
    marks them on the line): :func:`marks_of` the run's contact quantities."""
    return marks_of({name: np.ravel(getattr(d.contact, name)) for name in LIMIT_QUANTITIES},
                    settings)  # fmt: skip


def marks_of(q: Mapping[str, FloatArray], settings: OcpSettings) -> list[dict[str, Any]]:
    """Where each limit binds and where it is broken, from the LIMIT_QUANTITIES at the points
    of a run (a flight's points: N = +inf, grip 0, nothing on the ground to mark): name,
    label, and the indices of each, judged against the run's rider and surface."""
    rider, mu, surface = _judged(settings)
    labels = limit_labels(rider, mu, surface)
    out = []
    for name, (gap, scale, slack) in limit_gaps(q, rider, mu).items():
        at, beyond = np.abs(gap) <= AT_LIMIT * scale, gap < -slack
        out.append({"name": name, "label": labels[name],
                    "binds": np.flatnonzero(at & ~beyond).tolist(),
                    "beyond": np.flatnonzero(beyond).tolist()})  # fmt: skip
    return out


def _ground(normal: FloatArray, t: FloatArray) -> Check:
    k = int(np.argmin(normal))
    ok = bool(normal[k] >= -GROUND_SLACK)
    why = [] if ok else [f"the ground pulls {-normal[k] / 1000:.1f} kN at t = {t[k]:.2f} s"]
    return {"min_N": float(normal[k]), "t": float(t[k]), "ok": ok}, why


def _power(power: FloatArray, t: FloatArray, rider: riders.Rider, who: str) -> Check:
    k = int(np.argmax(power))
    ok = bool(power[k] <= rider.peak_power * (1 + RELATIVE_SLACK))
    why = [] if ok else [f"peak link power {_kw(power[k])} > {who} {_kw(rider.peak_power)}"]
    return {"peak_W": float(power[k]), "t": float(t[k]), "limit_W": rider.peak_power,
            "ok": ok}, why  # fmt: skip


def _grip(grip: FloatArray, gap: FloatArray, t: FloatArray, mu: float, surface: str) -> Check:
    """The grip a line needs within mu: held where the friction exceeds mu N by no more than
    the grip row's smoothing and FORCE_SLACK (``gap`` = mu N + smoothing - friction [N],
    limit_gaps'), however large the ratio where N is almost 0. ``grip`` is the ratio where
    it means something (derived.grip_shown: NaN elsewhere); its peak is ``max``, and a reason
    gives it only where it is shown, else the friction short in newtons."""
    worst = int(np.argmin(gap))
    ok = bool(gap[worst] >= -FORCE_SLACK)
    ratio = (f"grip {grip[worst]:.2f}" if np.isfinite(grip[worst]) else
             f"where the ground carries under {GRIP_MIN_LOAD:.0%} of the weight")  # fmt: skip
    why = [] if ok else [
        f"the line needs {-gap[worst]:.0f} N more friction than grip {mu:.2f} ({surface}) gives "
        f"at t = {t[worst]:.2f} s ({ratio})"
    ]  # fmt: skip
    shown = np.isfinite(grip).any()
    k = int(np.nanargmax(grip)) if shown else worst
    return {"max": float(grip[k]) if shown else None, "t": float(t[k]), "limit": mu,
            "surface": surface, "excess_max_N": float(max(-gap[worst], 0.0)),
            "ok": ok}, why  # fmt: skip


def _force(force: FloatArray, v_link: FloatArray, t: FloatArray, rider: riders.Rider,
           who: str) -> Check:  # fmt: skip
    """The push within the force-velocity profile, the pull within the arms'."""
    excess = force - rider.push_force * (1 - v_link / rider.push_speed)
    k_push, k_pull = int(np.argmax(excess)), int(np.argmin(force))
    push_ok = bool(excess[k_push] <= rider.push_force * RELATIVE_SLACK)
    pull_ok = bool(force[k_pull] >= -rider.pull_force * (1 + RELATIVE_SLACK))
    why = []
    if not push_ok:
        why.append(f"the push needs {excess[k_push]:.0f} N beyond {who} force-velocity "
                   f"profile at t = {t[k_push]:.2f} s")  # fmt: skip
    if not pull_ok:
        why.append(f"the arms must pull {-force[k_pull]:.0f} N > {who} "
                   f"{rider.pull_force:.0f} N at t = {t[k_pull]:.2f} s")  # fmt: skip
    figures = {"push_excess_max_N": float(excess[k_push]), "push_t": float(t[k_push]),
               "pull_max_N": float(-force[k_pull]), "pull_t": float(t[k_pull]),
               "F0_N": rider.push_force, "v0_m_s": rider.push_speed,
               "pull_limit_N": rider.pull_force, "ok": push_ok and pull_ok}  # fmt: skip
    return figures, why


def _reach(x: FloatArray, u: FloatArray, rider: riders.Rider, who: str) -> Check:
    """l within the rider's range, l'' within the rider's bounds (grid values)."""
    l = x[:, layout.STATE_L]
    lo, hi = rider.l_bounds
    u_lo, u_hi = (b * (1 + RELATIVE_SLACK) for b in rider.u_bounds)
    reach_ok = bool(l.min() >= lo - 1e-9 and l.max() <= hi + 1e-9)
    quick_ok = bool(u.min() >= u_lo - 1e-9 and u.max() <= u_hi + 1e-9)
    why = []
    if not reach_ok:
        why.append(f"l spans {l.min():.3f}-{l.max():.3f} m, beyond {who} reach "
                   f"{lo:.3f}-{hi:.3f} m")  # fmt: skip
    if not quick_ok:
        why.append(f"l'' spans {u.min():.1f} to {u.max():.1f} m/s^2, beyond {who} "
                   f"{rider.u_bounds[0]:.1f} to {rider.u_bounds[1]:.1f}")  # fmt: skip
    figures = {"l_min_m": float(l.min()), "l_max_m": float(l.max()), "l_bounds": [lo, hi],
               "u_min": float(u.min()), "u_max": float(u.max()),
               "u_bounds": list(rider.u_bounds), "ok": reach_ok and quick_ok}  # fmt: skip
    return figures, why


def _w_prime(stage_power: FloatArray, t: FloatArray, rider: riders.Rider, who: str) -> Check:
    h = float(t[1] - t[0]) if t.size > 1 else 0.0
    balance = fatigue.balance(stage_power, h, rider.critical_power, rider.w_prime)
    k = int(np.argmin(balance))
    ok = bool(balance[k] >= 0)
    why = [] if ok else [
        f"W' runs out at t = {t[int(np.argmax(balance < 0))]:.2f} s ({who} "
        f"{rider.w_prime / 1000:.1f} kJ above CP {rider.critical_power:.0f} W)"
    ]  # fmt: skip
    return {"min_J": float(balance[k]), "t": float(t[k]), "end_J": float(balance[-1]),
            "W_prime_J": rider.w_prime, "CP_W": rider.critical_power, "ok": ok}, why  # fmt: skip


def judge(d: Derived, settings: OcpSettings, x: FloatArray, u: FloatArray) -> dict[str, Any]:
    """summary.json's ``rideable`` of one run (states x on the grid, inputs u per interval):
    each check's figures, and the reasons of a ``no``."""
    rider, mu, surface = _judged(settings)
    who = f"the {rider.name} rider's"
    c, s = d.contact, d.stage_contact

    def everywhere(name: str) -> FloatArray:  # the grid points, then the stages
        return np.concatenate([np.ravel(getattr(c, name)), np.ravel(getattr(s, name))])

    t = np.concatenate([d.t, d.stage_t.ravel()])
    q = {name: everywhere(name) for name in LIMIT_QUANTITIES}
    normal = q["normal"]
    gaps = limit_gaps(q, rider, mu)
    checks = {
        "ground": _ground(normal, t),
        "power": _power(q["power_link"], t, rider, who),
        "grip": _grip(grip_shown(normal, q["grip"], d.weight), gaps["grip"][0], t, mu,
                      surface),  # fmt: skip
        "force": _force(q["force_link"], q["rate_link"], t, rider, who),
        "reach": _reach(x, u, rider, who),
        "w_prime": _w_prime(s.power_link, d.t, rider, who),
    }
    for name, (gap, scale, _) in gaps.items():
        check, key = BINDS_KEY[name]
        checks[check][0][key] = binding(gap, t, scale)
    checks["w_prime"][0]["constrained"] = settings.limits.fatigue  # a state of the NLP
    reasons = [why for _, whys in checks.values() for why in whys]
    model = "the run's" if settings.rider is not None else "ideal run, judged as realistic"
    return {
        "verdict": "yes" if not reasons else "no",
        "reasons": reasons,
        "judged_against": {"rider": rider.name, "surface": surface, "model": model},
        **{name: figures for name, (figures, _) in checks.items()},
    }


def line(rideable: dict[str, Any]) -> str:
    """The terminal's verdict: ``rideable: yes`` or ``not rideable: <reasons>``."""
    if rideable["verdict"] == "yes":
        return "rideable: yes"
    return "not rideable: " + "; ".join(rideable["reasons"])

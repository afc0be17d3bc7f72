"""The path limits a problem may set, validated: the ground's floor on N, the grip, the rider's
power and the rider's force-velocity profile (push and pull along the link), which the
transcription enforces at every RK4 stage (:mod:`pumptrack.path_constraints`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class PathLimits:
    """Which constraints are on (None: off), SI units."""

    min_normal_force: float | None = None  #: N_min [N]
    grip: float | None = None  #: friction coefficient mu [-]
    max_power: float | None = None  #: P_max [W]
    #: the push along the link F_link <= F0 (1 - l' / v0): F0 [N] and v0 [m/s], both or neither
    push_force: float | None = None
    push_speed: float | None = None
    pull_force: float | None = None  #: F_link >= -pull [N]: the arms pulling the bike up
    #: the critical-power model (pumptrack.fatigue): CP [W] and W' [J], both or neither; the
    #: W' balance is a state of the NLP, held >= 0 from a full W'
    critical_power: float | None = None
    w_prime: float | None = None

    def __post_init__(self) -> None:
        checks = (
            ("min_normal_force", "N", lambda v: v >= 0, "zero or positive"),
            ("grip", "-", lambda v: v > 0, "positive"),
            ("max_power", "W", lambda v: v > 0, "positive"),
            ("push_force", "N", lambda v: v > 0, "positive"),
            ("push_speed", "m/s", lambda v: v > 0, "positive"),
            ("pull_force", "N", lambda v: v >= 0, "zero or positive"),
            ("critical_power", "W", lambda v: v > 0, "positive"),
            ("w_prime", "J", lambda v: v > 0, "positive"),
        )
        for name, unit, ok, what in checks:
            value = getattr(self, name)
            if value is None:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"{name} must be a number [{unit}], got {value!r}")
            if not (math.isfinite(value) and ok(value)):
                raise ValueError(f"{name} must be {what} and finite [{unit}], got {value!r}")
            object.__setattr__(self, name, float(value))
        if (self.push_force is None) != (self.push_speed is None):
            raise ValueError(
                "the force-velocity limit needs both push_force F0 [N] and push_speed v0 [m/s]"
            )
        if (self.critical_power is None) != (self.w_prime is None):
            raise ValueError("the W' balance needs both critical_power [W] and w_prime [J]")

    @property
    def active(self) -> bool:
        return any(
            v is not None
            for v in (self.min_normal_force, self.grip, self.max_power, self.push_force,
                      self.pull_force, self.w_prime)
        )  # fmt: skip

    @property
    def fatigue(self) -> bool:
        """True when the W' balance is a state of the NLP."""
        return self.w_prime is not None

    @property
    def normal_floor(self) -> float | None:
        """The lower bound on N: N_min, or 0 when only the grip is limited."""
        if self.min_normal_force is not None:
            return self.min_normal_force
        return 0.0 if self.grip is not None else None

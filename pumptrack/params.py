"""Physical parameters of the bike-rider model, validated, with the paper's Table I as defaults."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields

import numpy as np

#: Order of the parameter vector ``p`` taken by the generated code (derive/model.py uses the same).
PARAM_NAMES: tuple[str, ...] = ("m_b", "m_r", "g_grav", "R", "r", "lam")


@dataclass(frozen=True)
class Params:
    """Bike mass, rider mass, gravity, torus radii and stretch (SI units).

    Defaults are Table I of Golembiewski et al.: m_b = 15 kg, m_r = 80 kg, g = 9.8067 m/s^2,
    R = 3 m, r = 1 m, lambda = 3.
    """

    m_b: float = 15.0  #: bike mass [kg]
    m_r: float = 80.0  #: rider mass [kg]
    g_grav: float = 9.8067  #: gravitational acceleration [m/s^2]
    R: float = 3.0  #: distance from the torus centre to the tube centre [m]
    r: float = 1.0  #: tube radius [m]
    lam: float = 3.0  #: stretch of the torus along y (lambda) [-]

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ValueError(f"parameter {f.name} must be a number, got {value!r}")
            if not math.isfinite(value) or value <= 0.0:
                raise ValueError(f"parameter {f.name} must be positive and finite, got {value!r}")
            object.__setattr__(self, f.name, float(value))
        if self.r >= self.R:
            raise ValueError(
                f"tube radius r = {self.r!r} m must be smaller than R = {self.R!r} m "
                "(otherwise the torus intersects itself)"
            )

    def as_array(self) -> np.ndarray:
        """The parameter vector ``p`` in the order of :data:`PARAM_NAMES`."""
        return np.array([getattr(self, name) for name in PARAM_NAMES], dtype=float)

    def as_dict(self) -> dict[str, float]:
        """The parameters by name, for reports and JSON."""
        return asdict(self)

"""What a template refuses: numbers out of a builder's range, each in one line naming it."""

from __future__ import annotations

import math

from pumptrack.tracks.spec import TrackError


class TemplateError(TrackError):
    """A template's parameter is refused; the message is one line naming it."""


def within(name: str, value: float, lo: float, hi: float, unit: str) -> float:
    """value if lo <= value <= hi (and finite), else TemplateError naming --name."""
    if not (math.isfinite(value) and lo <= value <= hi):
        raise TemplateError(f"--{name} {value:g}: must be {lo:g} to {hi:g} {unit}".rstrip())
    return value


def positive(name: str, value: float, unit: str) -> float:
    """value if it is positive and finite, else TemplateError naming --name."""
    if not (math.isfinite(value) and value > 0):
        raise TemplateError(f"--{name} {value:g}: must be positive ({unit})")
    return value

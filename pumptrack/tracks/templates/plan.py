"""A plan view from a curvature profile in arc length: straights, transitions and arcs.

A builder lays a loop out as straights and arcs of a radius, joined by transitions where the
turn tightens from straight to 1 / R. This module takes that as a list of :class:`Piece` and
gives the plan view: the curvature ramps by a raised cosine over each transition (so the
curvature and its rate are continuous, no jerk at the berm's entry), the heading is its
integral in closed form and x, y are integrated by Simpson's rule between the caller's points.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from pumptrack.arrays import FloatArray


@dataclass(frozen=True)
class Piece:
    """A stretch of plan-view length ``length`` [m] whose curvature goes linearly in a raised
    cosine from ``start`` to ``end`` [1/m] (equal for a straight or an arc; + = left)."""

    length: float
    start: float
    end: float


def straight(length: float) -> Piece:
    return Piece(length, 0.0, 0.0)


def berm(radius: float, transition: float, turn: float) -> list[Piece]:
    """A turn of ``turn`` [rad] (+ = left) at ``radius`` [m], entered and left through
    transitions of ``transition`` [m] (each turning half its length over the radius)."""
    k = math.copysign(1.0 / radius, turn)
    arc = arc_length(radius, transition, turn)
    return [Piece(transition, 0.0, k), Piece(arc, k, k), Piece(transition, k, 0.0)]


def arc_length(radius: float, transition: float, turn: float) -> float:
    """The length of the arc at ``radius`` in :func:`berm` [m] (negative: the transitions
    alone turn more than ``turn``)."""
    return abs(turn) * radius - transition


def layout(pieces: list[Piece], p: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """x, y [m] and the curvature [1/m] at the plan-view distances p (increasing, from 0) along
    the pieces, starting at the origin heading along +x."""
    x = running(lambda q: np.cos(_heading(pieces, q)[0]), p)
    y = running(lambda q: np.sin(_heading(pieces, q)[0]), p)
    return x, y, _heading(pieces, p)[1]


def _heading(pieces: list[Piece], p: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The heading [rad] (closed form) and the curvature [1/m] at plan-view distances p."""
    kappa, heading = np.zeros_like(p), np.zeros_like(p)
    start = 0.0
    for piece in pieces:
        if piece.length > 0:
            t = np.clip((p - start) / piece.length, 0.0, 1.0)
            rise = piece.end - piece.start
            heading += piece.length * (
                piece.start * t + rise / 2 * (t - np.sin(math.pi * t) / math.pi)
            )
            inside = (p >= start) & (p < start + piece.length)
            kappa[inside] = (piece.start + rise * (1 - np.cos(math.pi * t)) / 2)[inside]
        start += piece.length
    return heading, kappa


def running(f: Callable[[FloatArray], FloatArray], x: FloatArray) -> FloatArray:
    """The integral of f from x[0] to each x, by Simpson's rule on each interval (f at its
    ends and midpoint): exact to ~h^5 per interval for a smooth f."""
    mid = (x[:-1] + x[1:]) / 2
    ends, mids = f(x), f(mid)
    steps = np.diff(x) / 6 * (ends[:-1] + 4 * mids + ends[1:])
    return np.concatenate([[0.0], np.cumsum(steps)])

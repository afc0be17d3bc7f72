"""Sampled closed tracks: periodic Fourier series fitted to surveyed points, and their jets.

A survey gives points ``s, x, y, z`` (and optionally ``bank`` [rad] or a rider direction
``nx, ny, nz``) over one lap ``[0, L)``. The centreline and the rider vector are each fitted by
least squares with ``K`` harmonics; differentiating the series term by term gives exact,
continuous derivatives of every order, so the optimiser sees a C-infinity track. The rider vector
is fitted on its own (a banked normal would otherwise need the fifth derivative of the fitted
centreline) and re-normalised with the jet of ``v / |v|`` (generated ``normalise_jet``).

The surface normal (for the contact forces) is the banked normal of the fitted tangent and the
``bank`` column (0 without one), fitted the same way.

Data layout, shared with ``csrc/fourier.c``: ``(L, K, then for cx, cy, cz, vx, vy, vz, wx, wy,
wz (centreline, rider vector, normal vector): a_0, a_1..a_K, b_1..b_K)``.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from pumptrack import layout
from pumptrack.arrays import FloatArray
from pumptrack.sources import generated_module
from pumptrack.tracks.compose import banked_normal
from pumptrack.tracks.spec import TrackError

MAX_ROWS = 100_000
MIN_ROWS = 8
#: Default number of harmonics: interpolation of the samples, at most this many.
DEFAULT_MAX_HARMONICS = 64
N_SERIES = 9
#: cos(k w s) and sin(k w s) are rotated on from harmonic k - 1 and taken afresh from cos and
#: sin every RESEED harmonics: two trig calls per RESEED harmonics, the rotation's rounding
#: bounded by RESEED ulps; csrc/fourier.c's ``#define RESEED`` is the same (a test reads it).
RESEED = 16


def read_samples(path: Path, where: str) -> dict[str, FloatArray]:
    """The survey's columns as arrays; TrackError on a malformed file."""
    try:
        with path.open(newline="", encoding="utf-8") as f:
            rows = list(csv.reader(f))
    except (OSError, UnicodeDecodeError) as exc:
        raise TrackError(f"{where}: cannot read {path.name} ({exc})") from exc
    if not rows:
        raise TrackError(f"{where}: {path.name} is empty")
    header = [h.strip() for h in rows[0]]
    allowed = {"s", "x", "y", "z", "bank", "nx", "ny", "nz"}
    missing = [c for c in ("s", "x", "y", "z") if c not in header]
    if missing or not set(header) <= allowed or len(set(header)) != len(header):
        raise TrackError(
            f"{where}: {path.name} needs the columns s,x,y,z (and optionally bank or nx,ny,nz), "
            f"got {','.join(header)}"
        )
    body = rows[1:]
    if not MIN_ROWS <= len(body) <= MAX_ROWS:
        raise TrackError(f"{where}: {path.name} has {len(body)} rows, {MIN_ROWS} to {MAX_ROWS}")
    try:
        table = np.array([[float(v) for v in row] for row in body], dtype=float)
    except ValueError as exc:
        raise TrackError(f"{where}: {path.name}: {exc}") from exc
    if table.shape[1] != len(header) or not np.all(np.isfinite(table)):
        raise TrackError(f"{where}: {path.name} has missing or non-finite values")
    return {name: table[:, i] for i, name in enumerate(header)}


def _basis(s: FloatArray, period: float, harmonics: int, derivative: int = 0) -> FloatArray:
    """Columns (1, cos k w s, sin k w s) and their derivative of the given order."""
    w = 2 * math.pi / period
    constant = np.full((s.shape[0], 1), 1.0 if derivative == 0 else 0.0)
    k = np.arange(1, harmonics + 1)
    phase = np.outer(s, k * w) + derivative * math.pi / 2
    scale = (k * w) ** derivative
    return np.hstack([constant, np.cos(phase) * scale, np.sin(phase) * scale])


def _fit(s: FloatArray, values: FloatArray, period: float, harmonics: int) -> FloatArray:
    coef, *_ = np.linalg.lstsq(_basis(s, period, harmonics), values, rcond=None)
    return coef.astype(np.float64, copy=False)  # lstsq is typed as any floating dtype


def fit(
    samples: dict[str, FloatArray], period: float, rider: str, harmonics: int | None, where: str
) -> FloatArray:
    """The Fourier data of a survey (module docstring for the layout)."""
    s = samples["s"]
    if not (np.all(np.diff(s) > 0) and s[0] >= 0 and s[-1] < period):
        raise TrackError(f"{where}: s must increase strictly within one lap [0, {period:g})")
    n = s.shape[0]
    k = harmonics if harmonics is not None else min((n - 1) // 2, DEFAULT_MAX_HARMONICS)
    if 2 * k + 1 > n:
        raise TrackError(f"{where}: {k} harmonics need at least {2 * k + 1} samples, got {n}")
    centre = np.stack([samples[c] for c in "xyz"], axis=1)
    c_coef = [_fit(s, centre[:, i], period, k) for i in range(3)]
    tangent = np.stack([_basis(s, period, k, 1) @ c for c in c_coef], axis=1)
    normal = banked_normal(tangent, samples.get("bank", np.zeros(n)))
    if rider == "vertical":
        v = np.tile([0.0, 0.0, 1.0], (n, 1))
    elif rider == "samples":
        if not all(c in samples for c in ("nx", "ny", "nz")):
            raise TrackError(f"{where}: rider = 'samples' needs the columns nx, ny, nz")
        v = np.stack([samples[c] for c in ("nx", "ny", "nz")], axis=1)
    else:
        v = normal
    v_coef = [_fit(s, v[:, i], period, k) for i in range(3)]
    w_coef = [_fit(s, normal[:, i], period, k) for i in range(3)]
    return np.concatenate([[period, float(k)], *c_coef, *v_coef, *w_coef])


def jet(order: int, s, data, ns) -> list:
    """The jet (a list of layout.N_JET entries) at s; ``ns`` is numpy or casadi."""
    period, k_max = float(data[0]), int(data[1])
    omega = 2 * math.pi / period
    width = 2 * k_max + 1
    coef = [data[2 + f * width : 2 + (f + 1) * width] for f in range(N_SERIES)]
    d = [
        [coef[f][0] if j == 0 else 0.0 for f in range(N_SERIES)]
        for j in range(layout.JET_ORDER + 1)
    ]
    c1, s1 = ns.cos(omega * s), ns.sin(omega * s)
    ck, sk = 1.0, 0.0
    for k in range(1, k_max + 1):
        kw = k * omega
        if (k - 1) % RESEED == 0:  # the harmonics as csrc/fourier.c takes them (RESEED)
            ck, sk = ns.cos(kw * s), ns.sin(kw * s)
        else:
            ck, sk = ck * c1 - sk * s1, sk * c1 + ck * s1
        for f in range(N_SERIES):
            a, b = float(coef[f][k]), float(coef[f][k_max + k])
            re, im, scale = a * ck + b * sk, b * ck - a * sk, 1.0
            for j in range(layout.JET_ORDER + 1):
                d[j][f] = d[j][f] + scale * re
                re, im, scale = im, -re, scale * kw
    out: list = [0.0] * layout.N_JET
    normalise = generated_module().normalise_jet
    v = [d[j][3 + i] for j in range(layout.JET_ORDER + 1) for i in range(3)]
    w = [d[j][6 + i] for j in range(layout.JET_ORDER + 1) for i in range(3)]
    with_normal = bool(order & layout.JET_WITH_NORMAL)
    unit = normalise(v, ns)
    normal = normalise(w, ns) if with_normal else None
    top = min(max(order & (layout.JET_WITH_NORMAL - 1), 1), layout.JET_ORDER)
    for j in range(top + 1):
        for i in range(3):
            out[layout.jet_c(j, i)] = d[j][i]
            out[layout.jet_n(j, i)] = unit[3 * j + i]
            if normal is not None and j <= layout.NU_ORDER:
                out[layout.jet_nu(j, i)] = normal[3 * j + i]
    return out

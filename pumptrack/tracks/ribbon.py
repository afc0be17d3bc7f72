"""A line across a banked ribbon, its jet by the product rule from the track's own jet.

A ``centreline`` + ``bank`` track is the ribbon ``g(s, w) = c(s) + w a(s)``, ``a = n x t`` across
it (n the banked normal, t the unit tangent: :func:`pumptrack.tracks.symbolic.across`). Along
a line w(s) with w' and w'' (:mod:`pumptrack.tracks.surface_line`),

    c_L   = c + w a
    c_L'  = c' + w a' + w' a
    c_L'' = c'' + w a'' + 2 w' a' + w'' a

and the ribbon's normal ``N = (c' + w a') x a`` with

    N'  = (c'' + w' a' + w a'') x a + (c' + w a') x a'
    N'' = (c''' + w'' a' + 2 w' a'' + w a''') x a + 2 (c'' + w' a' + w a'') x a' + (c' + w a') x a''

normalised by the generated ``normalise_jet``, as are t from c' and ``a^(k) = sum_j C(k, j)
n^(j) x t^(k-j)``. Every piece is the track's own jet (c to order 4, n to order 3: its
generated, CSE'd kernel as SX), so the line's kernels stay smaller: on the oval their C is
3.4 MB where CasADi's derivatives of the normalised ribbon gave 7.2 MB; the two jets agree to
2e-14 at random points (tested). It needs the rider along the
surface normal (``rider = "normal"``, the default), whose jet is the banked normal's to order 4.
"""

from __future__ import annotations

from math import comb

import casadi as ca

from pumptrack import layout
from pumptrack.sources import generated_module
from pumptrack.tracks.track import Track

#: The orders of c, n and a the line's jet to order 2 reads (N'' needs c''' and a''').
ORDER = 3


def _vectors(jet: list, start: int, order: int) -> list[ca.SX]:
    return [ca.vertcat(*jet[start + 3 * k : start + 3 * k + 3]) for k in range(order + 1)]


def _padded(vectors: list[ca.SX]) -> list:
    """A jet of vectors (orders 0..k) as normalise_jet's input: entries to JET_ORDER, zeros
    above k (whose outputs above k are not read)."""
    flat = [v[i] for v in vectors for i in range(3)]
    return flat + [0.0] * (3 * (layout.JET_ORDER + 1) - len(flat))


def _across(jet: list) -> tuple[list[ca.SX], list[ca.SX]]:
    """c^(0..ORDER) and a^(0..ORDER) of the track's jet at s."""
    gen = generated_module()
    c = _vectors(jet, layout.jet_c(0, 0), ORDER + 1)
    n = _vectors(jet, layout.jet_n(0, 0), ORDER)
    t = gen.normalise_jet(_padded(c[1:]), ca)
    t = [ca.vertcat(*t[3 * k : 3 * k + 3]) for k in range(ORDER + 1)]
    a = [sum((comb(k, j) * ca.cross(n[j], t[k - j]) for j in range(k + 1)), ca.SX.zeros(3))
         for k in range(ORDER + 1)]  # fmt: skip
    return c, a


def line_jet(track: Track) -> ca.Function:
    """(s, w, w', w'') -> the jet of the line on the track's ribbon (module docstring)."""
    s, w, dw, ddw = (ca.SX.sym(name) for name in ("s", "w", "dw", "ddw"))
    c, a = _across(track.jet_ns((ORDER + 1) | layout.JET_WITH_NORMAL, s, ca))
    line = [c[0] + w * a[0], c[1] + w * a[1] + dw * a[0],
            c[2] + w * a[2] + 2 * dw * a[1] + ddw * a[0]]  # fmt: skip
    tangent = c[1] + w * a[1]
    bend = c[2] + dw * a[1] + w * a[2]
    normal = [ca.cross(tangent, a[0]), ca.cross(bend, a[0]) + ca.cross(tangent, a[1]),
              ca.cross(c[3] + ddw * a[1] + 2 * dw * a[2] + w * a[3], a[0])
              + 2 * ca.cross(bend, a[1]) + ca.cross(tangent, a[2])]  # fmt: skip
    nu = generated_module().normalise_jet(_padded(normal), ca)
    jet = [ca.SX(0)] * layout.N_JET
    for k in range(3):
        for i in range(3):
            jet[layout.jet_c(k, i)] = line[k][i]
            jet[layout.jet_n(k, i)] = jet[layout.jet_nu(k, i)] = nu[3 * k + i]
    point = ca.vertcat(s, w, dw, ddw)
    return ca.Function("ribbon_jet", [point], [ca.vertcat(*jet)], ["point"], ["jet"])


def geometry(track: Track) -> ca.Function:
    """(s, w) -> (g, rider direction, surface normal) on the ribbon, as the line's jet has them."""
    s, w = ca.SX.sym("s"), ca.SX.sym("w")
    jet = line_jet(track)(ca.vertcat(s, w, 0.0, 0.0))
    g = jet[layout.jet_c(0, 0) : layout.jet_c(0, 0) + 3]
    nu = jet[layout.jet_nu(0, 0) : layout.jet_nu(0, 0) + 3]
    return ca.Function("line_geometry", [s, w], [ca.vertcat(g, nu, nu)], ["s", "w"], ["g"])

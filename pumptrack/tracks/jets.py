"""The jet kernels of a closed-form track, and their C and Python text.

For each order k = 1..JET_ORDER one kernel ``jet_<id>_o<k>(s, q)`` returns the raw jet to order k
(pumptrack.layout: c^(j), one order more for a banked normal, and the rider part), placed at its
indices of the raw array. The C file adds a dispatcher ``pt_jet_<id>(order, s, q, jet)`` that
composes the raw jet into the mechanics' jet (csrc/compose.c); its address is what
``pt_geometry_add`` registers. The Python module has the raw kernels, ``COMPOSITION`` and
``OUT_INDEX``; :mod:`pumptrack.tracks.track` composes them with :mod:`pumptrack.tracks.compose`.
"""

from __future__ import annotations

from dataclasses import dataclass

from pumptrack import layout
from pumptrack.codegen.emit import (
    PREFIX,
    CseKernel,
    Kernel,
    apply_cse,
    banner,
    c_function,
    python_function,
)
from pumptrack.tracks.symbolic import SymbolicTrack

JET_SIGNATURE = "void {name}(int order, double s, const double *q, double *jet)"


def jet_function_name(ident: str) -> str:
    """The C name of a track's jet dispatcher."""
    return f"{PREFIX}jet_{ident}"


def jet_kernels(track: SymbolicTrack, ident: str) -> list[Kernel]:
    """One raw kernel per jet order (c and the rider part), then ``jet_<id>_nu``: the normal part
    to NU_ORDER (with the c^(k) a banked normal needs), called only when nu is asked for."""
    extra = 1 if track.composition == "banked" else 0
    dc, dr, dv = [track.c], [track.rider], [track.normal]
    for _ in range(layout.JET_ORDER + 1):
        dc.append(dc[-1].diff(track.s))
    for _ in range(layout.JET_ORDER):
        dr.append(dr[-1].diff(track.s))
    for _ in range(layout.NU_ORDER):
        dv.append(dv[-1].diff(track.s))
    args = (("s", (track.s,)), ("q", track.params))
    about = f"({track.composition} rider, {track.normal_composition} normal)"

    def kernel(name: str, doc: str, parts: list[tuple[list, int, int]]) -> Kernel:
        outputs, index = [], []
        for part, start, top in parts:
            dim = part[0].shape[0]
            for k in range(top + 1):
                outputs += list(part[k])
                index += [start + dim * k + i for i in range(dim)]
        return Kernel(name, doc, args, tuple(outputs), tuple(index))

    kernels = [
        kernel(
            f"jet_{ident}_o{order}",
            f"raw jet of track {track.spec.name} to order {order} {about}.",
            [(dc, 0, order + extra), (dr, layout.RAW_AUX, order)],
        )
        for order in range(1, layout.JET_ORDER + 1)
    ]
    c_top = layout.NU_ORDER + (1 if track.normal_composition == "banked" else 0)
    kernels.append(
        kernel(
            f"jet_{ident}_nu",
            f"the surface-normal part of the raw jet of track {track.spec.name} {about}.",
            [(dc, 0, c_top), (dv, layout.RAW_NU, layout.NU_ORDER)],
        )
    )
    return kernels


def _dispatch_c(ident: str, rider: str, normal: str) -> list[str]:
    name = jet_function_name(ident)
    lines = [
        JET_SIGNATURE.format(name=name),
        "{",
        "    double raw[PT_N_RAW] = {0};",
        "    const int with_normal = order & PT_JET_WITH_NORMAL;",
        "    switch (order & (PT_JET_WITH_NORMAL - 1)) {",
    ]
    for order in range(1, layout.JET_ORDER):
        case = "case 0: case 1:" if order == 1 else f"case {order}:"
        lines.append(f"    {case} {PREFIX}jet_{ident}_o{order}(&s, q, raw); break;")
    lines.append(f"    default: {PREFIX}jet_{ident}_o{layout.JET_ORDER}(&s, q, raw); break;")
    lines += [
        "    }",
        f"    if (with_normal) {PREFIX}jet_{ident}_nu(&s, q, raw);",
        f"    {PREFIX}compose(raw, {PREFIX}direction_{rider}, "
        f"with_normal ? {PREFIX}direction_{normal} : 0, jet);",
        "}",
    ]
    return lines


@dataclass(frozen=True)
class JetCse:
    """A track's CSE'd raw kernels and how their rider part is composed."""

    kernels: list[CseKernel]
    composition: str  #: of the rider part
    normal_composition: str


def render_c(jet: JetCse, ident: str, header: list[str]) -> str:
    """The C source of one track's jet kernels and dispatcher."""
    out = [banner("/*", header), "#include <math.h>", "", '#include "pumptrack_api.h"',
           '#include "pumptrack_layout.h"', ""]  # fmt: skip
    for ck in jet.kernels:
        out += c_function(ck, static=True) + [""]
    return "\n".join(out + _dispatch_c(ident, jet.composition, jet.normal_composition)) + "\n"


def render_python(jet: JetCse, ident: str, header: list[str]) -> str:
    """The Python module of one track's raw jet kernels (functions of ``ns``)."""
    out = [banner("#", header), '"""Generated jet kernels; see pumptrack/tracks/jets.py."""', "",
           "# ruff: noqa", ""]  # fmt: skip
    for ck in jet.kernels:
        out += ["", *python_function(ck), ""]
    index = {ck.kernel.name: list(ck.kernel.out_index or ()) for ck in jet.kernels}
    out += [
        "",
        f"COMPOSITION = {jet.composition!r}",
        f"NORMAL_COMPOSITION = {jet.normal_composition!r}",
        f"OUT_INDEX = {index!r}",
    ]
    return "\n".join(out) + "\n"


def jet_cse(track: SymbolicTrack, ident: str) -> JetCse:
    """The CSE'd jet kernels of a track."""
    kernels = [apply_cse(k) for k in jet_kernels(track, ident)]
    return JetCse(kernels, track.composition, track.normal_composition)

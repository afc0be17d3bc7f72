"""A free line's kernels as native code: CasADi's own C of the line's ODE and contact forces.

A free line has no generated kernels of ours: its jet is CasADi's total derivative of the
surface (:mod:`pumptrack.tracks.surface_line`). Its two point functions, the ODE
``(x[7], u[2], p) -> x'`` and the contact quantities ``(x, u, p) -> Q`` (layout.PATH_QUANTITIES),
with their Jacobians, reverse derivatives and the Jacobians of those (what an NLP's exact
Hessian needs), go through CasADi's code generator into one self-contained C file, compiled
once per track (its data and parameter values) and kind (with or without losses) into the
cache and loaded as CasADi external functions; the RK4 step around them is CasADi's (MX).
The model's parameters p are an input, so one compile serves every rider and every h.

Measured on the paper's torus (IPOPT, N = 500): the ideal free line 8.75 -> 1.84 s, the
realistic (trained rider) 104.6 -> 12.0 s, the same optimum to 1e-14 relative. Generating the
whole RK4 step instead gave 11 MB of C, 160 s to compile at -O1; the point functions are 0.77 MB,
7.6 s at -O1 (11.5 s at -O2). A banked ribbon's are larger (the oval's 7.2 MB: the across
direction normalised, differentiated three times), compiled at -O0 (:data:`OPTIMISE_BELOW`).
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca

from pumptrack import layout, native
from pumptrack.casadi_model import path_quantities
from pumptrack.native_build import EXT_SUFFIX, compiler
from pumptrack.sources import generated_module
from pumptrack.tracks.surface_line import SurfaceLine

#: The compiler's flags for the generated C, and the optimisation by the C's size: gcc's -O1
#: grows faster than the code. Measured: the paper's torus (0.77 MB) -O1 7.6 s, -O0 faster to
#: compile but its realistic solve 12.0 -> 18.5 s (ideal 1.84 -> 2.76 s); the oval's ribbon
#: (7.2 MB) -O1 199 s, -O0 11.4 s.
FLAGS = ("-shared", "-fPIC", "-g0", "-fno-math-errno")
OPTIMISE_BELOW = 2_000_000  #: -O1 below this many characters of C, -O0 above
ODE, CONTACT = "line_ode", "line_contact"
LIBRARY = f"pt_line{EXT_SUFFIX}"


def ground_point(x: ca.SX, u: ca.SX | None = None) -> list:
    """The ground model's point z = (s, s', l, l', u) of a free line's state and inputs (u = 0
    without inputs)."""
    return [x[i] for i in range(layout.N_STATE)] + [0.0 if u is None else u[0]]


def jet_at(line: SurfaceLine, x: ca.SX) -> list:
    """The line's jet at a free line's state (s and the line's states)."""
    w = layout.LINE_W
    return line.jet(x[0], x[w], x[w + 1], x[w + 2])


def point_functions(line: SurfaceLine, lossy: bool) -> tuple[ca.Function, ca.Function]:
    """(x[7], u[2], p) -> x'[7] and (x, u, p) -> the path quantities on the free line, SX:
    the generated ``rhs`` (``rhs_lossy`` with losses) and ``contact`` kernels on the line's
    jet, the line's own rows after the ground's (:mod:`pumptrack.line_model`)."""
    x = ca.SX.sym("x", layout.N_LINE_STATE)
    u = ca.SX.sym("u", layout.N_LINE_INPUT)
    p = ca.SX.sym("p", layout.N_PARAMS)
    gen, params, jet = generated_module(), [p[i] for i in range(layout.N_PARAMS)], jet_at(line, x)
    ground = getattr(gen, "rhs_lossy" if lossy else "rhs")(ground_point(x, u), jet, params, ca)
    w = layout.LINE_W
    carried = layout.line_rows(x[w + 1], x[w + 2], u[1], x[1])
    ode = ca.Function(ODE, [x, u, p], [ca.vertcat(*ground, *carried)], ["x", "u", "p"], ["xdot"])
    q = ca.vertcat(*path_quantities(gen.contact(ground_point(x, u), jet, params, ca)))
    return ode, ca.Function(CONTACT, [x, u, p], [q], ["x", "u", "p"], ["Q"])


def source(line: SurfaceLine, lossy: bool) -> str:
    """The C text of the point functions and their derivatives (CasADi's code generator)."""
    cg = ca.CodeGenerator("pt_line.c", {"with_header": False})
    for f in point_functions(line, lossy):
        adjoint = f.reverse(1)
        for g in (f, f.jacobian(), adjoint, adjoint.jacobian()):
            cg.add(g)
    with tempfile.TemporaryDirectory() as tmp:
        cg.generate(tmp + "/")
        return (Path(tmp) / "pt_line.c").read_text(encoding="utf-8")


def _compile(text: str, folder: Path) -> None:
    """Compile the C text into the library LIBRARY of ``folder`` (pumptrack.native.publish)."""

    def build(tmp: Path) -> None:
        (tmp / "pt_line.c").write_text(text, encoding="utf-8")
        level = "-O1" if len(text) < OPTIMISE_BELOW else "-O0"
        cmd = [*compiler(), *FLAGS, level, str(tmp / "pt_line.c"), "-o", str(tmp / LIBRARY), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if proc.returncode != 0:
            raise native.NativeUnavailable(f"the free line's C build failed: {proc.stderr.strip()}")

    native.publish(folder, build)


#: The loaded externals by line and kind: the C is generated (0.1 to 1 s) and loaded once per
#: process, and CasADi keeps each derivative level loaded.
_LOADED: dict[tuple, tuple[ca.Function, ca.Function]] = {}


def externals(line: SurfaceLine, lossy: bool) -> tuple[ca.Function, ca.Function]:
    """The point functions as CasADi externals of their compiled C (compiled on first use, said
    on stderr); raises native.NativeUnavailable without a compiler or when the build fails."""
    if (line.key, lossy) in _LOADED:
        return _LOADED[line.key, lossy]
    text = source(line, lossy)
    digest = hashlib.sha256((text + repr((FLAGS, OPTIMISE_BELOW, compiler()))).encode())
    folder = native.cache_root() / "lines" / digest.hexdigest()[:24]
    if not (folder / LIBRARY).is_file():
        if shutil.which(compiler()[0]) is None:
            raise native.NativeUnavailable("no C compiler found for the free line's kernels")
        size = len(text) / 1e6
        print(f"pumptrack: compiling the free line's kernels of track '{line.track.name}' "
              f"({size:.1f} MB of C, once per track: 10 to 20 s) ...", file=sys.stderr,
              flush=True)  # fmt: skip
        _compile(text, folder)
    path = str(folder / LIBRARY)
    _LOADED[line.key, lossy] = (ca.external(ODE, path), ca.external(CONTACT, path))
    return _LOADED[line.key, lossy]

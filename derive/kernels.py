"""The generic kernels emitted to C and Python: the mechanics of any track, and jet operations.

The mechanics kernels (dynamics, kinematics, contact forces and powers) take
``z = (s, s', l, l', u)``, the track's jet at ``s`` and ``p`` (layout.PARAM_NAMES); their output
layouts are :data:`pumptrack.layout.KERNEL_OUTPUTS`. The jet operations (``normalise_jet``,
``upright_jet``, ``banked_jet``) turn a track's raw jet into unit directions.
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp

from derive import losses
from derive.mechanics import (
    C_JET,
    N_JET,
    NEXT_JET,
    NU_JET,
    PARAMS,
    Mechanics,
    Z,
    d_ds,
    dl,
    ds,
    g_grav,
    jet_symbols,
    m_b,
    m_r,
)
from pumptrack import layout
from pumptrack.codegen import forward
from pumptrack.codegen.emit import CseKernel, Kernel
from pumptrack.codegen.forward import Seed

MECHANICS_ARGS = (("z", Z), ("jet", jet_symbols()), ("p", PARAMS))


def _d(expr: sp.Expr, index: int) -> sp.Expr:
    """d expr / d z[index]; d/ds is the total derivative through the jet."""
    return d_ds(expr) if index == 0 else expr.diff(Z[index])


def _check_layout(name: str, outputs: list[sp.Expr]) -> tuple[sp.Expr, ...]:
    if len(outputs) != layout.n_out(name):
        raise AssertionError(f"{name}: {len(outputs)} outputs, the layout has {layout.n_out(name)}")
    return tuple(outputs)


def implicit_acceleration(
    mass: sp.Expr,
    rest: sp.Expr,
    dm: list[sp.Expr],
    de: list[sp.Expr],
    d2m: list[sp.Expr] | None,
    d2e: list[sp.Expr] | None,
    hold: Callable[[sp.Expr], sp.Expr] = lambda e: e,
) -> tuple[sp.Expr, list[sp.Expr], list[sp.Expr]]:
    """s'' = -E/M, its gradient and packed Hessian from those of M and E (layout.TRIL order);
    without the second derivatives of M and E (None) the Hessian is left out (empty).

    ``hold`` is applied to s'' and to each gradient entry before they are used again (to name
    them, where the caller prints straight-line code).

    From M s'' + E = 0: M g_j = -(M_j s'' + E_j) and
    M h_ij = -(M_i g_j + M_j g_i + M_ij s'' + E_ij). Written this way the quotient -E/M and
    the gradient appear as shared subtrees that CSE keeps once, where differentiating the
    quotient directly yields ever longer sums (1288 operations instead of about 560 here).
    """
    acc = hold(-rest / mass)
    grad = [hold(-(dm[j] * acc + de[j]) / mass) for j in range(layout.N_Z)]
    if d2m is None or d2e is None:
        return acc, grad, []
    hess = [
        -(dm[i] * grad[j] + dm[j] * grad[i] + d2m[n] * acc + d2e[n]) / mass
        for n, (i, j) in enumerate(layout.TRIL)
    ]
    return acc, grad, hess


def acceleration_derivatives(mech: Mechanics) -> tuple[sp.Expr, list[sp.Expr], list[sp.Expr]]:
    """s'', its gradient and packed Hessian in z (:func:`implicit_acceleration`), lossless."""
    mass = mech.M
    rest = mech.F * ds**2 + mech.Q * ds + mech.P
    dm = [_d(mass, j) for j in range(layout.N_Z)]
    de = [_d(rest, j) for j in range(layout.N_Z)]
    d2m = [_d(dm[j], i) for i, j in layout.TRIL]
    d2e = [_d(de[j], i) for i, j in layout.TRIL]
    return implicit_acceleration(mass, rest, dm, de, d2m, d2e)


CONTACT_DOC = (
    "N, T, S [N]; grip [-]; P_link, P_int [W]; G [N] (3); G . v_b, P_rolling, P_air [W]; "
    "F_link [N]; v_link [m/s]."
)


def contact_outputs(mech: Mechanics, acc: sp.Expr | None = None) -> list[sp.Expr]:
    """The contact kernel's outputs (layout.KERNEL_OUTPUTS["contact"]), exact in z and the jet.

    Accelerations by the chain rule with the model's own s'' (with the losses of
    :mod:`derive.losses`; the lossless s'' when c_rr = CdA = 0):
    a_b = c'' s'^2 + c' s'',  a_r = (c'' + l n'') s'^2 + (c' + l n') s'' + 2 n' s' l' + n u.
    Gravity, the ground and the air are the only external forces, so the ground's force on the
    bike is G = m_b (a_b - g) + m_r (a_r - g) - F_air and the bike's on the rider
    F_r = m_r (a_r - g) - F_air, g = (0, 0, -g_grav). G is decomposed in the orthonormal frame
    (t, nu x t, nu) at the bike. ``acc`` stands for s'' (default: its expression).
    """
    c1 = C_JET[1]
    n0 = N_JET[0]
    nu = NU_JET[0]
    lo = losses.lossy(mech)
    acc = lo.s_ddot if acc is None else acc
    gravity = sp.Matrix([0, 0, -g_grav])
    a_bike, a_rider = lo.a_bike(acc), lo.a_rider(acc)
    ground = m_b * (a_bike - gravity) + m_r * (a_rider - gravity) - lo.f_air
    on_rider = m_r * (a_rider - gravity) - lo.f_air
    tangent = c1 / sp.sqrt(c1.dot(c1))
    normal_force = ground.dot(nu)
    along = ground.dot(tangent)
    lateral = ground.dot(nu.cross(tangent))
    return [
        normal_force,
        along,
        lateral,
        sp.sqrt(lateral**2 + along**2) / normal_force,
        on_rider.dot(n0) * dl,
        on_rider.dot(lo.v_rider - lo.v_bike),
        *ground,
        ground.dot(lo.v_bike),
        lo.p_rolling(acc),
        lo.p_air,
        on_rider.dot(n0),
        dl,
    ]


def _contact_program(mech: Mechanics) -> tuple[list[tuple[sp.Symbol, sp.Expr]], list[sp.Expr]]:
    """The contact outputs as straight-line code: s'' once, then the forces in terms of it.

    CSE of the outputs with the lossy s'' written out took 7.5 s.
    """
    lo = losses.lossy(mech)
    sdd = sp.Symbol("sdd", real=True)
    acc_temps, (acc,) = sp.cse(
        [lo.s_ddot], symbols=sp.numbered_symbols("q"), optimizations="basic", order="canonical"
    )
    temps, outputs = sp.cse(
        contact_outputs(mech, sdd),
        symbols=sp.numbered_symbols("r"),
        optimizations="basic",
        order="canonical",
    )
    return [*acc_temps, (sdd, acc), *temps], outputs


def _path_derivatives(mech: Mechanics, order: int, acceleration: Acceleration) -> CseKernel:
    """contact_jac (order 1) or contact_hess (order 2): each path quantity's value and
    derivatives in z (layout.PATH_QUANTITIES).

    s'' is a base symbol whose derivatives are those of :func:`lossy_acceleration` (forward
    mode through its quotient gave 30000 operations for contact_hess instead of ~5800).
    """
    sdd = sp.Symbol("sdd", real=True)
    program, acc, grad, hess = acceleration
    hess_names = [sp.Symbol(f"h{n}") for n in range(len(hess))]
    program = [*program, *zip(hess_names, hess, strict=True)]
    seed = Seed(grad=dict(enumerate(grad)), hess=dict(zip(layout.TRIL, hess_names, strict=False)))
    temps, forces = sp.cse(
        [contact_outputs(mech, sdd)[layout.KERNEL_OUTPUTS["contact"][name][0]]
         for name in layout.PATH_QUANTITIES],
        symbols=sp.numbered_symbols("r"), optimizations="basic", order="canonical",
    )  # fmt: skip
    d_program, d_outputs = forward.program_derivatives(
        temps, forces, layout.N_Z, order, lambda sym: seed if sym == sdd else _seed(sym), "e"
    )
    name = "contact_jac" if order == 1 else "contact_hess"
    what = "d/dz" if order == 1 else "d/dz, packed d2/dz2"
    doc = f"{'; '.join(layout.PATH_QUANTITIES)}: each value, {what}."
    program = [*program, (sdd, acc), *d_program]
    return forward.straight_line_kernel(name, doc, MECHANICS_ARGS, program, d_outputs)


def contact_kernels(mech: Mechanics, acceleration: dict[int, Acceleration]) -> list[CseKernel]:
    """contact, then the path quantities' derivatives (contact_jac, contact_hess);
    ``acceleration``: :func:`lossy_acceleration` by order."""
    assignments, outputs = _contact_program(mech)
    return [
        forward.straight_line_kernel("contact", CONTACT_DOC, MECHANICS_ARGS, assignments, outputs),
        _path_derivatives(mech, 1, acceleration[1]),
        _path_derivatives(mech, 2, acceleration[2]),
    ]


def _seed(symbol: sp.Symbol) -> Seed | None:
    """Derivatives in z of a base symbol: z_j has e_j; a jet symbol moves with s = z_0."""
    if symbol in Z:
        return Seed(grad={Z.index(symbol): sp.S.One})
    if symbol not in NEXT_JET:
        return None if symbol not in NEXT_JET.values() else _too_short(symbol)
    nxt = NEXT_JET[symbol]
    if nxt not in NEXT_JET:
        return _too_short(symbol)
    return Seed(grad={0: nxt}, hess={(0, 0): NEXT_JET[nxt]})


def _too_short(symbol: sp.Symbol) -> Seed:
    """A jet symbol whose second derivative in s the jet lacks (d_ds raises the same way)."""
    raise ValueError(f"the jet has no second derivative of {symbol}: raise JET_ORDER or NU_ORDER")


#: Straight-line assignments, then s'', its gradient and (order 2) packed Hessian in them.
Acceleration = tuple[list[tuple[sp.Symbol, sp.Expr]], sp.Expr, list[sp.Expr], list[sp.Expr]]


def lossy_acceleration(mech: Mechanics, order: int) -> Acceleration:
    """Assignments, then s'', its gradient and (order 2) Hessian with the losses.

    M and E of the lossy equation are differentiated by :mod:`pumptrack.codegen.forward`,
    then combined by :func:`implicit_acceleration`. Symbolic differentiation and CSE of the
    lossy s'' itself took about 50 s for ~4000 operations; forward mode on s'' directly, with
    its quotients and square roots, gave 28000.
    """
    lo = losses.lossy(mech)
    assignments, out = forward.derivatives([lo.mass, lo.rest], layout.N_Z, order, _seed)
    width = len(out) // 2
    m, e = out[:width], out[width:]
    n = layout.N_Z
    d2m, d2e = (m[1 + n :], e[1 + n :]) if order == 2 else (None, None)
    names = sp.numbered_symbols("a")

    def hold(expr: sp.Expr) -> sp.Symbol:
        sym = next(names)
        assignments.append((sym, expr))
        return sym

    acc, grad, hess = implicit_acceleration(
        m[0], e[0], m[1 : 1 + n], e[1 : 1 + n], d2m, d2e, hold
    )
    return assignments, acc, grad, hess


def lossy_kernels(acceleration: dict[int, Acceleration]) -> list[CseKernel]:
    """rhs, rhs_jac and sdd_hess with rolling and air losses (layout.LOSSY_KERNELS), from
    :func:`lossy_acceleration` by order."""
    first, acc, grad, _ = acceleration[1]
    f = [acc if row == layout.ROW_ACC else Z[c] for row, c in enumerate(layout.RHS_COPIES)]
    jac = [
        grad[j] if row == layout.ROW_ACC else _d(fi, j)
        for row, fi in enumerate(f)
        for j in range(layout.N_Z)
    ]
    second, acc2, grad2, hess = acceleration[2]
    names = layout.LOSSY_KERNELS
    specs = (
        (names["rhs"], first, f),
        (names["rhs_jac"], first, f + jac),
        (names["sdd_hess"], second, [acc2, *grad2, *hess]),
    )
    return [
        forward.straight_line_kernel(
            name, f"as {twin}, with rolling resistance and air drag.", MECHANICS_ARGS, a, out
        )
        for (name, a, out), twin in zip(specs, names, strict=True)
    ]


def mechanics_kernels(mech: Mechanics) -> list[Kernel | CseKernel]:
    """rhs, rhs_jac, sdd_hess, kinematics, contact and the lossy dynamics, in emission order.

    The first four go through SymPy's CSE when emitted; contact and the lossy kernels are
    built as straight-line code here (:func:`contact_kernels`, :func:`lossy_kernels`).
    """
    acc, grad, hess = acceleration_derivatives(mech)
    f = [acc if row == layout.ROW_ACC else Z[c] for row, c in enumerate(layout.RHS_COPIES)]
    jac = [
        grad[j] if row == layout.ROW_ACC else _d(fi, j)
        for row, fi in enumerate(f)
        for j in range(layout.N_Z)
    ]
    kin = [*mech.x_bike, *mech.x_rider, mech.bike_speed, mech.kinetic, mech.potential]
    specs = (
        ("rhs", "x' = f(x, u) = (s', s'', l', u).", f),
        ("rhs_jac", "f, then df/dz (4x5 row-major, z = (s, s', l, l', u)).", f + jac),
        (
            "sdd_hess",
            "s''; d s''/dz; d2 s''/dz2 packed lower triangle row by row ((0,0), (1,0), ...).",
            [acc, *grad, *hess],
        ),
        (
            "kinematics",
            "bike position [m]; rider position [m]; bike speed [m/s]; K [J]; U [J].",
            kin,
        ),
    )
    kernels: list[Kernel | CseKernel] = [
        Kernel(name, doc, MECHANICS_ARGS, _check_layout(name, outputs))
        for name, doc, outputs in specs
    ]
    acceleration = {order: lossy_acceleration(mech, order) for order in (1, 2)}
    straight = [*contact_kernels(mech, acceleration), *lossy_kernels(acceleration)]
    for ck in straight:
        _check_layout(ck.kernel.name, ck.outputs)
    return kernels + straight


def contact_reference(mech: Mechanics) -> Kernel:
    """The contact kernel's outputs as whole expressions (for tests; slow to CSE)."""
    return Kernel("contact", CONTACT_DOC, MECHANICS_ARGS, tuple(contact_outputs(mech)))


def _jet_kernel(name: str, doc: str, dims: dict[str, int], build) -> Kernel:
    """A kernel mapping the jets of vector functions of s to the jet of build(functions).

    ``dims`` names each input and its dimension; input ``a`` holds a^(k)_i at dim k + i for
    k = 0..JET_ORDER, and so does the output. Derivatives are SymPy's of undefined functions,
    replaced by the input symbols (highest order first).
    """
    t = sp.Symbol("t", real=True)
    order = layout.JET_ORDER
    funcs = {a: [sp.Function(f"{a}{i}", real=True)(t) for i in range(d)] for a, d in dims.items()}
    symbols = {
        a: [sp.Symbol(f"{a}{k}_{i}", real=True) for k in range(order + 1) for i in range(d)]
        for a, d in dims.items()
    }
    repl = [
        (funcs[a][i].diff(t, k) if k else funcs[a][i], symbols[a][d * k + i])
        for k in range(order, -1, -1)
        for a, d in dims.items()
        for i in range(d)
    ]
    current = build({a: sp.Matrix(f) for a, f in funcs.items()})
    outputs = []
    for _ in range(order + 1):
        outputs += [e.subs(repl) for e in current]
        current = current.diff(t)
    args = tuple((a, tuple(symbols[a])) for a in dims)
    return Kernel(name, doc, args, tuple(outputs))


def composition_kernels() -> list[Kernel]:
    """The generic jet operations that turn a track's raw jet into a unit rider direction.

    ``normalise_jet``: v -> v/|v|. ``upright_jet``: unit tangent t -> z-up minus its component
    along t. ``banked_jet``: (t, n0, beta) -> cos(beta) n0 + sin(beta) (n0 x t), the upright
    normal rotated about the tangent by the bank angle (positive: to the left).
    """
    up = sp.Matrix([0, 0, 1])
    return [
        _jet_kernel(
            "normalise_jet", "jet of v/|v| from the jet of v.", {"v": 3},
            lambda f: f["v"] / sp.sqrt(f["v"].dot(f["v"])),
        ),
        _jet_kernel(
            "upright_jet", "jet of e_z - t_z t from the jet of the unit tangent t.", {"t": 3},
            lambda f: up - f["t"][2] * f["t"],
        ),
        _jet_kernel(
            "banked_jet", "jet of cos(b) n0 + sin(b) n0 x t from the jets of t, n0 and b.",
            {"t": 3, "n0": 3, "b": 1},
            lambda f: sp.cos(f["b"][0]) * f["n0"] + sp.sin(f["b"][0]) * f["n0"].cross(f["t"]),
        ),
    ]  # fmt: skip

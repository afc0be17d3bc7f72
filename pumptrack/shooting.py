"""The multiple-shooting NLP's decision vector and gap constraints, in either solver's order.

Variables: the states x_k (k = 0..N), the inputs u_k (k < N), an objective's auxiliary
controls a_k (k < N, n_a per interval: periodic's power slacks) and its stage parameters p
(free time: T). Gap rows are stage-ordered in both orders.

- IPOPT (``stagewise=False``): ``w = (x_0 .. x_N, u_0 .. u_{N-1}, a_0 .. a_{N-1}, p)`` with one
  p, the gaps ``x_{k+1} - F(x_k, u_k; p)``: the paper's NLP exactly as before when there is no
  p and no a.
- fatrop (``stagewise=True``): ``w = (x_0, p_0, b_0, u_0, a_0, ..., x_N, p_N, b_N)`` with the
  balances b (the rider's W' balance) and the gaps ``(x_{k+1} - F(x_k, u_k; p_k),
  p_{k+1} - c_k, b_{k+1} - B(x_k, u_k, b_k))`` per stage, ``c_k = p_k`` unless
  the objective carries something else (periodic: the entry state copied on, the positive work
  summed up): fatrop's Riccati recursion allows couplings of consecutive stages only, so a
  parameter shared by all stages is carried along as a state with zero dynamics; its structure
  detection then reads the stages from the constraint Jacobian (``structure_detection: auto``).

The path constraints on interval k (on x_k, u_k) follow the gaps: IPOPT, all of them after all
the gaps, limit by limit (the order the paper's NLP with limits had before fatrop); fatrop,
each interval's right after its gap rows, where its stage structure wants them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from pumptrack import layout
from pumptrack.arrays import FloatArray, IntArray

NX = layout.N_STATE
#: The kinds of constraint rows: continuity (gap), path constraint, the objective's end.
DEFECT, PATH, END = 0, 1, 2


@dataclass(frozen=True)
class Stages:
    """The symbols of one NLP and where each lies in its decision vector w."""

    n: int  #: shooting intervals N
    n_p: int  #: stage parameters
    n_a: int  #: auxiliary controls per interval
    stagewise: bool  #: fatrop's order (see the module docstring)
    w: ca.MX  #: the decision vector
    X: ca.MX  #: states, 4 x (N+1)
    U: ca.MX  #: inputs, nu x N (a free line: u and v)
    A: ca.MX  #: auxiliary controls, n_a x N
    P: ca.MX  #: the parameters at each stage, n_p x (N+1) (IPOPT: one p repeated)
    index_x: IntArray  #: (N+1, 4) positions of the states in w
    index_u: IntArray  #: (N,) positions of the inputs ((N, nu) with more than one)
    index_a: IntArray  #: (N, n_a) positions of the auxiliary controls
    index_p: IntArray  #: (N+1, n_p) positions of the parameters (all the same for IPOPT)
    p: ca.MX | None = None  #: IPOPT's one parameter vector (n_p,); None: fatrop's, per stage
    #: balances: states of the NLP beside the model's, n_b x (N+1), whose gap rows (kind DEFECT)
    #: a limit writes (the rider's W' balance, pumptrack.fatigue); IPOPT's order: after p,
    #: fatrop's: each stage's after its parameters
    B: ca.MX | None = None
    index_b: IntArray | None = None  #: (N+1, n_b) positions of the balances

    @property
    def u_rider(self) -> ca.MX:
        """The rider's input u = l'' (1 x N): U itself, or its first row on a free line."""
        return self.U if self.U.shape[0] == 1 else self.U[0, :]

    def constraints(
        self,
        x_next: ca.MX,
        path: Sequence[tuple[Any, ...]],
        carried: ca.MX | None = None,
    ) -> tuple[ca.MX, FloatArray, FloatArray, IntArray]:
        """The gap and path rows (g, its bounds, each row's kind), in the solver's order, from
        the states the integrator predicts (nx x N), the path limits' rows (each rows x N, its
        bounds and, optionally, its kind: PATH unless given; a phase of the multi-phase NLP
        names its own; :func:`pumptrack.path_constraints.limit_rows`) and, for fatrop, what each
        stage parameter carries to the next stage (n_p x N; None: itself)."""
        gap = self.X[:, 1:] - x_next
        if self.stagewise and self.n_p:
            gap = ca.vertcat(gap, self.P[:, 1:] - (self.P[:, :-1] if carried is None else carried))
        if self.stagewise:  # a balance's gap rows first: the stage's dynamics, before its limits
            path = sorted(path, key=lambda row: row[3:4] != (DEFECT,))
        per_row = [
            (np.zeros(gap.shape[0]), np.zeros(gap.shape[0]), np.full(gap.shape[0], DEFECT)),
            *((np.full(e.shape[0], lo), np.full(e.shape[0], hi),
               np.full(e.shape[0], kind[0] if kind else PATH))
              for e, lo, hi, *kind in path),
        ]  # fmt: skip
        if self.stagewise:  # interval by interval: its gap rows, then its path rows
            g = ca.vec(ca.vertcat(gap, *(e for e, *_ in path)))
            lbg, ubg, kind = (
                np.tile(np.concatenate(c), self.n) for c in zip(*per_row, strict=True)
            )
            return g, lbg, ubg, kind
        g = ca.vertcat(ca.vec(gap), *(ca.vec(e) for e, *_ in path))
        lbg, ubg, kind = (
            np.concatenate([np.tile(r, self.n) for r in c]) for c in zip(*per_row, strict=True)
        )
        return g, lbg, ubg, kind

    def pack(
        self,
        x: FloatArray,
        u: FloatArray,
        p: FloatArray,
        a: FloatArray | None = None,
        b: FloatArray | None = None,
    ) -> FloatArray:
        """w from states (N+1, 4), inputs (N,), the parameters (n_p,) or per stage (N+1, n_p;
        IPOPT reads stage 0's), the auxiliary controls (N, n_a; None: none) and the balances
        (N+1, n_b; None: none)."""
        w = np.empty(self.w.shape[0])
        w[self.index_x] = np.asarray(x, float)
        w[self.index_u] = np.asarray(u, float)
        p = np.asarray(p, float)
        w[self.index_p] = p[None, :] if p.ndim == 1 else p[:1] if not self.stagewise else p
        if self.n_a:
            assert a is not None, "the auxiliary controls are part of w"
            w[self.index_a] = np.asarray(a, float)
        if self.index_b is not None and self.index_b.size:
            assert b is not None, "the balances are part of w"
            w[self.index_b] = np.asarray(b, float).reshape(self.index_b.shape)
        return w

    def unpack_balances(self, w: FloatArray) -> FloatArray | None:
        """The balances (N+1, n_b) of w, or None without any."""
        if self.index_b is None or not self.index_b.size:
            return None
        return np.asarray(w, float).reshape(-1)[self.index_b]

    def unpack(self, w: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """States (N+1, 4), inputs (N,) and the parameters (stage 0's, n_p) of w."""
        w = np.asarray(w, float).reshape(-1)
        return w[self.index_x], w[self.index_u], w[self.index_p[0]]

    def unpack_stages(self, w: FloatArray) -> tuple[FloatArray, FloatArray]:
        """The parameters at every stage (N+1, n_p) and the auxiliary controls (N, n_a) of w."""
        w = np.asarray(w, float).reshape(-1)
        return w[self.index_p], w[self.index_a]


def stages(
    n: int,
    n_p: int,
    stagewise: bool,
    n_a: int = 0,
    nx: int = NX,
    name: str = "",
    n_b: int = 0,
    nu: int = 1,
) -> Stages:
    """The NLP's symbols for N = n intervals, n_p stage parameters and n_a auxiliary controls
    per interval in the chosen order; ``nx`` states and ``nu`` inputs (IPOPT's order: a flight
    phase has 6 states, a free line 7 and 2 inputs), the symbols' names suffixed with ``name``
    (a phase's number); n_b balances (IPOPT's order)."""
    if not stagewise:
        X, U = ca.MX.sym(f"X{name}", nx, n + 1), ca.MX.sym(f"U{name}", nu, n)
        p = ca.MX.sym(f"p{name}", n_p)
        A = ca.MX.sym(f"A{name}", n_a, n)
        B = ca.MX.sym(f"B{name}", n_b, n + 1)
        inputs = nx * (n + 1) + np.arange(n * nu).reshape(n, nu)
        size = nx * (n + 1) + n * nu + n * n_a + n_p
        return Stages(
            n=n,
            n_p=n_p,
            n_a=n_a,
            stagewise=False,
            w=ca.vertcat(
                ca.vec(X),
                ca.vec(U),
                *([ca.vec(A)] if n_a else []),
                p,
                *([ca.vec(B)] if n_b else []),
            ),  # fmt: skip
            X=X,
            U=U,
            A=A,
            P=ca.repmat(p, 1, n + 1),
            index_x=np.arange(nx * (n + 1)).reshape(n + 1, nx),
            index_u=inputs[:, 0] if nu == 1 else inputs,
            index_a=nx * (n + 1) + n * nu + np.arange(n * n_a).reshape(n, n_a),
            index_p=np.tile(nx * (n + 1) + n * nu + n * n_a + np.arange(n_p), (n + 1, 1)),
            p=p,
            B=B,
            index_b=size + np.arange(n_b * (n + 1)).reshape(n + 1, n_b),
        )
    if (nx, nu) != (NX, 1):
        raise ValueError(f"fatrop's stage order holds the ground's {NX} states and one input, "
                         f"not {nx} and {nu}")  # fmt: skip
    carried = NX + n_p + n_b  # what a stage hands to the next: x_k, p_k, b_k
    width = carried + 1 + n_a  # one stage: x_k, p_k, b_k, u_k, a_k
    Z, last = ca.MX.sym("Z", width, n), ca.MX.sym("z_N", carried)
    start = width * np.arange(n + 1)[:, None]
    return Stages(
        n=n,
        n_p=n_p,
        n_a=n_a,
        stagewise=True,
        w=ca.vertcat(ca.vec(Z), last),
        X=ca.horzcat(Z[:NX, :], last[:NX]),
        U=Z[carried, :],
        A=Z[carried + 1 :, :],
        P=ca.horzcat(Z[NX : NX + n_p, :], last[NX : NX + n_p]),
        index_x=start + np.arange(NX),
        index_u=start[:-1, 0] + carried,
        index_a=start[:-1] + carried + 1 + np.arange(n_a),
        index_p=start + NX + np.arange(n_p),
        B=ca.horzcat(Z[NX + n_p : carried, :], last[NX + n_p :]),
        index_b=start + NX + n_p + np.arange(n_b),
    )

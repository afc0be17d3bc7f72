"""The ways of building the same NLP that benchmark 1 compares, and CasADi's JIT options."""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

from bench.plan import Plan
from pumptrack.nlp import Nlp, build_nlp
from pumptrack.problem import OcpSettings

OCP_BASELINE = "sx_vm"


@dataclass(frozen=True)
class OcpContender:
    """One way of building the same NLP."""

    label: str
    backend: str
    expand: bool
    hessian: str = "exact"
    jit_flag: str | None = None


def ocp_contenders(plan: Plan) -> dict[str, OcpContender]:
    """(a) native, exact and limited-memory Hessian; (b) SX and MX on the VM; (c) the JIT."""
    contenders = {
        "native": OcpContender("(a) native externals", "native", False),
        "native_lbfgs": OcpContender(
            "(a) native, limited-memory Hessian", "native", False, "limited-memory"
        ),
        OCP_BASELINE: OcpContender("(b) SX on CasADi's VM (expand=True)", "python", True),
        "mx_vm": OcpContender("(b) MX on CasADi's VM (expand=False)", "python", False),
    }
    for flag in plan.jit_flags:
        contenders[f"jit{flag}"] = OcpContender(
            f"(c) CasADi JIT, gcc {flag}", "python", False, jit_flag=flag
        )
    return contenders


def jit_options(flag: str | None) -> dict | None:
    """nlpsol options compiling every NLP function with gcc ``flag`` (None: no JIT).

    CasADi keeps its sources and objects: the caller's temporary folder removes them (CasADi
    would try to when the solver is freed, after the folder is gone).
    """
    if flag is None:
        return None
    return {
        "jit": True,
        "compiler": "shell",
        "jit_cleanup": False,
        "jit_options": {"compiler": "gcc", "flags": [flag], "verbose": False, "cleanup": False},
    }


def build_in(folder: str, settings: OcpSettings, c: OcpContender) -> Nlp:
    """build_nlp for a contender, from ``folder`` (CasADi's JIT writes its sources to the cwd)."""
    with contextlib.chdir(folder):
        nlp = build_nlp(
            settings,
            c.backend,
            expand=c.expand,
            solver_options=jit_options(c.jit_flag),
        )
    if nlp.backend != c.backend:
        raise RuntimeError(f"{c.label}: built on the {nlp.backend} backend")
    return nlp

"""Emit kernels as C (header + source) and as a namespace-parametrised Python module.

A :class:`Kernel` is a named list of SymPy output expressions of a few named input arrays. CSE
runs once per kernel over all of its outputs together; the C and Python text is printed from the
same CSE'd assignments. Output depends only on the inputs, never on time, dict order or hash
seeds; every file carries a banner with the generator and a hash of its inputs.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass

import sympy as sp

from pumptrack.codegen.printers import CPrinter, NamespacePrinter

PREFIX = "pt_"


@dataclass(frozen=True)
class Kernel:
    """One emitted function ``name(arg_1, ..., arg_k) -> out``.

    ``args`` names each input array and the symbols it holds, in order; ``out_index`` places
    output i at ``out[out_index[i]]`` in C (default: ``out[i]``), so that a kernel can fill part
    of a larger array such as a jet.
    """

    name: str
    doc: str
    args: tuple[tuple[str, tuple[sp.Symbol, ...]], ...]
    outputs: tuple[sp.Expr, ...]
    out_index: tuple[int, ...] | None = None

    def unknown_symbols(self) -> set[sp.Symbol]:
        """Free symbols of the outputs that no input provides (must be empty to emit)."""
        allowed = {s for _, syms in self.args for s in syms}
        return set().union(*(e.free_symbols for e in self.outputs)) - allowed


@dataclass(frozen=True)
class CseKernel:
    """A kernel after CSE: temporaries then outputs, plus operation counts."""

    kernel: Kernel
    temporaries: list[tuple[sp.Symbol, sp.Expr]]
    outputs: list[sp.Expr]
    ops_before: dict[str, int]
    ops_after: dict[str, int]

    def unknown_symbols(self) -> set[sp.Symbol]:
        """Free symbols that neither an input nor an earlier temporary provides."""
        known = {s for _, syms in self.kernel.args for s in syms}
        missing: set[sp.Symbol] = set()
        for sym, expr in self.temporaries:
            missing |= expr.free_symbols - known
            known.add(sym)
        return missing.union(*(e.free_symbols - known for e in self.outputs))


def count_ops(exprs: Sequence[sp.Expr]) -> dict[str, int]:
    """Operations by kind (ADD, MUL, SIN, ...) of a list of expressions, as SymPy counts them."""
    counts: dict[str, int] = {}
    for expr in exprs:
        visual = sp.count_ops(expr, visual=True)
        for term in sp.Add.make_args(visual):
            coeff, sym = term.as_coeff_Mul()
            if sym.is_Symbol:
                counts[sym.name] = counts.get(sym.name, 0) + int(coeff)
    counts["total"] = sum(counts.values())
    return dict(sorted(counts.items()))


def apply_cse(kernel: Kernel, count: bool = True) -> CseKernel:
    """Common-subexpression elimination over all outputs of one kernel."""
    outputs = list(kernel.outputs)
    temporaries, reduced = sp.cse(
        outputs, symbols=sp.numbered_symbols("t"), optimizations="basic", order="canonical"
    )
    empty: dict[str, int] = {}
    return CseKernel(
        kernel=kernel,
        temporaries=temporaries,
        outputs=reduced,
        ops_before=count_ops(outputs) if count else empty,
        ops_after=count_ops([e for _, e in temporaries] + reduced) if count else empty,
    )


def banner(comment: str, lines: Sequence[str]) -> str:
    """A banner in the target's comment syntax (``/*`` or ``#``)."""
    if comment == "/*":
        return "/*\n" + "".join(f" * {line}\n" for line in lines) + " */\n"
    return "".join(f"{comment} {line}\n" for line in lines)


def _named(kernel: Kernel) -> dict[sp.Symbol, sp.Symbol]:
    """Map input symbols to symbols printed as the array access, e.g. z[0]."""
    return {s: sp.Symbol(f"{arg}[{i}]") for arg, syms in kernel.args for i, s in enumerate(syms)}


def c_prototype(kernel: Kernel) -> str:
    """``void pt_name(const double *a, ..., double *out)``."""
    params = ", ".join(f"const double *{arg}" for arg, _ in kernel.args)
    return f"void {PREFIX}{kernel.name}({params}, double *out)"


def c_function(ck: CseKernel, static: bool = False) -> list[str]:
    """The C definition of one CSE'd kernel: temporaries as const locals, then the outputs."""
    printer = CPrinter()
    names = _named(ck.kernel)
    index = ck.kernel.out_index or tuple(range(len(ck.outputs)))
    used = set().union(*(e.free_symbols for e in ck.outputs + [t for _, t in ck.temporaries]))
    out = [("static " if static else "") + c_prototype(ck.kernel), "{"]
    out += [f"    (void){arg};" for arg, syms in ck.kernel.args if not used & set(syms)]
    for sym, expr in ck.temporaries:
        out.append(f"    const double {sym} = {printer.doprint(expr.xreplace(names))};")
    for i, expr in zip(index, ck.outputs, strict=True):
        out.append(f"    out[{i}] = {printer.doprint(expr.xreplace(names))};")
    out.append("}")
    return out


def python_function(ck: CseKernel) -> list[str]:
    """The Python definition ``name(args..., ns) -> list`` of one CSE'd kernel."""
    printer = NamespacePrinter()
    names = _named(ck.kernel)
    params = ", ".join(arg for arg, _ in ck.kernel.args)
    out = [f"def {ck.kernel.name}({params}, ns):", f'    """{ck.kernel.doc}"""']
    for sym, expr in ck.temporaries:
        out.append(f"    {sym} = {printer.doprint(expr.xreplace(names))}")
    items = ", ".join(printer.doprint(e.xreplace(names)) for e in ck.outputs)
    out.append(f"    return [{items}]")
    return out


def c_declarations(
    kernels: Sequence[CseKernel], listed: Sequence[CseKernel], macro: str, what: str
) -> list[str]:
    """Header lines: per kernel a comment with its doc, ``PT_N_OUT_<name>`` and its prototype;
    then the X-macro ``macro(X)`` over the ``listed`` kernels (the order of KERNELS in Python)."""
    out = []
    for ck in kernels:
        k = ck.kernel
        out.append(f"/* {k.name}: {k.doc} ({len(k.outputs)} outputs) */")
        out.append(f"#define PT_N_OUT_{k.name} {len(k.outputs)}")
        out.append(c_prototype(k) + ";")
        out.append("")
    names = " ".join(f"X({ck.kernel.name})" for ck in listed)
    out.append(f"/* X-macro over the {what} (the order of KERNELS in Python). */")
    out.append(f"#define {macro}(X) {names}")
    return out


def python_module(
    head: Sequence[str], kernels: Sequence[CseKernel], listed: Sequence[CseKernel]
) -> str:
    """A generated Python module: ``head`` (banner, docstring, ...), the kernels as functions of
    a namespace, ``KERNELS`` (the ``listed`` ones' names) and ``N_OUT``."""
    out = list(head)
    for ck in kernels:
        out += ["", *python_function(ck), ""]
    out.append("")
    out.append(f"KERNELS = {tuple(ck.kernel.name for ck in listed)!r}")
    out.append(f"N_OUT = {dict((ck.kernel.name, len(ck.outputs)) for ck in kernels)!r}")
    return "\n".join(out) + "\n"


def op_counts_json(kernels: Sequence[CseKernel], digest: str, generator: str) -> str:
    """JSON with the operation counts before and after CSE, for reports and the benchmark."""
    data = {
        "generator": generator,
        "input_hash": digest,
        "kernels": {
            ck.kernel.name: {
                "n_outputs": len(ck.outputs),
                "n_temporaries": len(ck.temporaries),
                "ops_before_cse": ck.ops_before,
                "ops_after_cse": ck.ops_after,
            }
            for ck in kernels
        },
    }
    return json.dumps(data, indent=2, sort_keys=True) + "\n"

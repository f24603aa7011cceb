"""A generated C function: arguments, CSE'd body, operation count.

``build_function`` takes SymPy expressions for the outputs in terms of the
input symbols, eliminates common subexpressions and prints the body with a
:class:`CPrinter`.  Templates render the signature and docstring from the
:class:`CFunction` it returns (see templates/common/util.jinja).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence

import sympy as sp

from .cprinter import CPrinter, Precision


@dataclass
class Arg:
    """One argument.  Inputs carry symbols, outputs carry expressions.

    A scalar argument has one entry and ``array=False``; it is passed by value
    (input) or by pointer (output).  An array argument is a fixed-size C array.
    A struct input (``struct="type_t"``) is passed by const pointer and its
    entries (symbols) are read as ``name->symbol``.
    """
    name: str
    entries: Sequence
    unit: str
    doc: str
    array: bool = False
    struct: str | None = None

    @property
    def size(self) -> int:
        return len(self.entries)


@dataclass
class CFunction:
    name: str
    summary: str
    equation: str            # paper reference, e.g. "Kimura (21)"
    inputs: list[Arg]
    outputs: list[Arg]
    body: list[str]
    ops: int
    ctype: str
    notes: list[str] = field(default_factory=list)
    # (C condition that is an error, status macro returned): checked first.
    guards: list[tuple[str, str]] = field(default_factory=list)
    status_type: str | None = None   # None: the function returns void
    ok_status: str = ""
    prelude: list[str] = field(default_factory=list)

    @property
    def return_type(self) -> str:
        return self.status_type or "void"

    def signature(self) -> str:
        parts = []
        for a in self.inputs:
            if a.struct:
                parts.append(f"const {a.struct} *{a.name}")
            else:
                parts.append(f"const {self.ctype} {a.name}[{a.size}]" if a.array else f"const {self.ctype} {a.name}")
        for a in self.outputs:
            parts.append(f"{self.ctype} {a.name}[{a.size}]" if a.array else f"{self.ctype} *{a.name}")
        return ", ".join(parts)


def _symbol_names(inputs: list[Arg]) -> dict:
    names = {}
    for a in inputs:
        for i, s in enumerate(a.entries):
            names[s] = f"{a.name}->{s}" if a.struct else (f"{a.name}[{i}]" if a.array else a.name)
    return names


def build_function(name: str, summary: str, equation: str, inputs: list[Arg], outputs: list[Arg],
                   precision: Precision, ctype: str, notes: Sequence[str] = (),
                   guards: Sequence[tuple[str, str]] = (), status: tuple[str, str] | None = None,
                   prelude: Sequence[tuple[sp.Symbol, str]] = ()) -> CFunction:
    """CSE and print the outputs of one function.  Deterministic: same input, same text.

    ``prelude`` defines local symbols by raw C expressions (e.g. a clamped
    normalized time) before the CSE'd body; ``guards`` are checked before
    anything is computed and return their status: each is ``(cond, status)``
    with ``cond`` a C condition that means an error, or a SymPy relation that
    must hold (printed as ``!(relation)``, so NaN fails it too); ``status`` is
    ``(C type, OK macro)`` for a function that returns a status.
    """
    exprs = [sp.sympify(e) for a in outputs for e in a.entries]
    allowed = {s for a in inputs for s in a.entries} | {s for s, _ in prelude}
    free = set().union(*(e.free_symbols for e in exprs)) if exprs else set()
    if not free <= allowed:
        raise ValueError(f"{name}: outputs depend on symbols that are not inputs: {sorted(map(str, free - allowed))}")
    tmps = sp.numbered_symbols("_tmp")
    replacements, reduced = sp.cse(exprs, symbols=tmps, order="canonical")
    names = _symbol_names(inputs)
    for sym, _ in prelude:
        names[sym] = str(sym)
    for t, _ in replacements:
        names[t] = str(t)
    printer = CPrinter(precision, names)
    body = [f"const {ctype} {t} = {printer.doprint(e)};" for t, e in replacements]
    k = 0
    for a in outputs:
        for i in range(a.size):
            target = f"{a.name}[{i}]" if a.array else f"*{a.name}"
            body.append(f"{target} = {printer.doprint(reduced[k])};")
            k += 1
    ops = sum(sp.count_ops(e) for _, e in replacements) + sum(sp.count_ops(e) for e in reduced)
    if guards and status is None:
        raise ValueError(f"{name}: guards need a status type")
    guards = [(c if isinstance(c, str) else f"!({printer.doprint(c)})", st) for c, st in guards]
    return CFunction(name, summary, equation, inputs, outputs, body, int(ops), ctype, list(notes),
                     guards=list(guards), status_type=status[0] if status else None,
                     ok_status=status[1] if status else "",
                     prelude=[f"const {ctype} {sym} = {c};" for sym, c in prelude])

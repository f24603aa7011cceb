"""Derived constants of a run-time parameter set: computed once by a prepare function, not per call.

With the parameters given at run time, every kernel would otherwise rebuild
products and sums of raw parameters (the determinant's constant part,
alpha + beta, the 5 % domain floor) on every call.  A :class:`DerivedSet`
is shared by the kernels of one module: ``build_function(..., derived=ds)``
replaces each maximal parameter-only part of their expressions (whole
subtrees, and the parameter-only terms of a sum or factors of a product) by
a field of the module's model struct, read as ``model->cK``.  After the
kernels are built, :meth:`DerivedSet.typedef` and
:meth:`DerivedSet.prepare_function` emit the struct and the one function
that validates a parameter set and fills it.
"""
from __future__ import annotations

from typing import Sequence

import sympy as sp

from .cprinter import CPrinter, Precision


class DerivedSet:
    def __init__(self, params: Sequence[sp.Symbol], struct: str, arg: str = "model"):
        self.params = list(params)
        self.struct = struct
        self.arg = arg
        self.fields: dict[sp.Expr, sp.Symbol] = {}
        self._pset = set(self.params)

    def _field(self, e: sp.Expr) -> sp.Expr:
        if e.is_Number:
            return e
        e = e.xreplace({s: x for x, s in self.fields.items()})   # in raw parameters
        sign = 1
        if e.could_extract_minus_sign():
            e, sign = -e, -1
        if e not in self.fields:
            self.fields[e] = sp.Symbol(f"_c{len(self.fields)}", real=True)
            self._pset.add(self.fields[e])
        return sign * self.fields[e]

    def _param_only(self, e) -> bool:
        """Only parameters and fields (which are parameter expressions themselves)."""
        return e.free_symbols <= self._pset

    def hoist(self, e: sp.Expr) -> sp.Expr:
        """``e`` with its parameter-only parts replaced by field symbols."""
        e = sp.sympify(e)
        if self._param_only(e):
            return self._field(e)
        if e.is_Atom:
            return e
        if isinstance(e, (sp.Add, sp.Mul)):
            const = [a for a in e.args if self._param_only(a)]
            rest = [self.hoist(a) for a in e.args if not self._param_only(a)]
            if const:
                rest.append(self._field(e.func(*const)))
            return e.func(*rest)
        if isinstance(e, sp.Pow) and self._param_only(e.exp):
            return sp.Pow(self.hoist(e.base), e.exp)
        return e.func(*[self.hoist(a) for a in e.args])

    def names(self) -> dict:
        return {s: f"{self.arg}->{s.name[1:]}" for s in self.fields.values()}

    def typedef(self, precision: Precision, doc: str) -> str:
        pr = CPrinter(precision)
        lines = [f"    ipc_real_t {s.name[1:]}; /**< {pr.doprint(e)} */" for e, s in self.fields.items()]
        return (f"/** {doc} */\ntypedef struct {{\n" + "\n".join(lines) + f"\n}} {self.struct};")

    def field_expressions(self) -> list[tuple[sp.Symbol, sp.Expr]]:
        return [(s, e) for e, s in self.fields.items()]

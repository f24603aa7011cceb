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

import math
import re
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

    def compensated(self, precision: Precision, read) -> tuple[list[tuple[sp.Symbol, str]], list[sp.Symbol], int]:
        """The fields evaluated in double-word arithmetic: (prelude statements, one symbol per field, op count).

        Every field is evaluated as an unevaluated pair hi + lo of the scalar type
        (double-double in double, float-float in float) by the error-free
        transformations of Dekker (1971), "A floating-point technique for extending
        the available precision": two-sum, and two-product with Veltkamp's split
        (2^27 + 1 in double, 2^12 + 1 in float).  Plain C99 operations, no fma()
        (a libm call on the host, software on the Cortex-M0+).  The pair's relative
        error is a few u^2 per operation, so its high word is the field rounded once
        to the nearest value of the type, except within about 2^-20 ulp of a
        midpoint (float; far less in double).  Plain evaluation leaves 1-3 ulp on a
        product of sums such as d11 d22 (measured: up to 3.3 u relative).

        ``read(symbol)`` is the C text of a raw parameter (``mp->M_g``).  A value
        beyond the split's range (|x| > max / (2^s + 1)) is not split: its
        products round once, as plain evaluation does (and the finite check still
        rejects an overflowing field).  Assumes IEEE arithmetic with no value-changing
        optimizations: -ffast-math would cancel the corrections to zero (plain
        rounding again), and contraction into fused multiply-adds (-ffp-contract=fast,
        not the default of -std=c99) would spoil the split by up to about an ulp.
        """
        return _DoubleWord(precision, read).fields(self.field_expressions())


class _DoubleWord:
    """Emits straight-line C for double-word evaluation of parameter expressions (see DerivedSet.compensated)."""

    def __init__(self, precision: Precision, read):
        self.p = precision
        self.read = read
        self.lines: list[tuple[sp.Symbol, str]] = []
        self.memo: dict[sp.Expr, tuple[str, str | None]] = {}
        self.splits: dict[str, tuple[str, str]] = {}
        self.n = 0
        double = precision.name == "double"
        self.splitter = precision.literal(134217729.0 if double else 4097.0)
        self.big = precision.literal(1.0e300 if double else 8.0e34)
        self.zero = precision.literal(0.0)

    def _let(self, c: str) -> str:
        sym = sp.Symbol(f"_dw{self.n}", real=True)
        self.n += 1
        self.lines.append((sym, c))
        return sym.name

    def fields(self, fields):
        out = []
        for _, e in fields:
            hi, _lo = self.value(e)
            if hi.startswith("mp->") or not hi.startswith("_dw"):
                hi = self._let(hi)      # an output must be a prelude symbol
            out.append(sp.Symbol(hi, real=True))
        # Drop what no field reads (the low word of each final value, unused splits).
        live = {s.name for s in out}
        kept = []
        for sym, c in reversed(self.lines):
            if sym.name in live:
                kept.append((sym, c))
                live |= set(re.findall(r"_dw\d+", c))
        # Arithmetic operations (binary + and - are printed with spaces around them; the split's range test is not one).
        ops = sum(len(re.findall(r"[*/]| [-+] ", c)) for _, c in kept)
        return kept[::-1], out, ops

    # error-free transformations (Dekker 1971)
    def _two_sum(self, a: str, b: str) -> tuple[str, str]:
        s = self._let(f"{a} + {b}")
        bb = self._let(f"{s} - {a}")
        return s, self._let(f"({a} - ({s} - {bb})) + ({b} - {bb})")

    def _fast_two_sum(self, a: str, b: str) -> tuple[str, str]:
        """|a| >= |b|: s + e = a + b exactly."""
        s = self._let(f"{a} + {b}")
        return s, self._let(f"{b} - ({s} - {a})")

    def _split(self, a: str) -> tuple[str, str]:
        if a in self.splits:
            return self.splits[a]
        t = self._let(f"({a} <= {self.big} && {a} >= -{self.big}) ? {self.splitter}*{a} : {self.zero}")
        hi = self._let(f"{t} - ({t} - {a})")
        self.splits[a] = hi, self._let(f"{a} - {hi}")
        return self.splits[a]

    def _two_prod(self, a: str, b: str) -> tuple[str, str]:
        p = self._let(f"{a}*{b}")
        ah, al = self._split(a)
        bh, bl = (ah, al) if b == a else self._split(b)
        return p, self._let(f"(({ah}*{bh} - {p}) + {ah}*{bl} + {al}*{bh}) + {al}*{bl}")

    # double-word operations; a value is (hi, lo) with lo None when it is exact
    def add(self, x, y):
        s, e = self._two_sum(x[0], y[0])
        if x[1] is not None and y[1] is not None:
            t, f = self._two_sum(x[1], y[1])
            s, e = self._fast_two_sum(s, self._let(f"{e} + {t}"))
            return self._fast_two_sum(s, self._let(f"{e} + {f}"))
        low = x[1] if x[1] is not None else y[1]
        if low is not None:
            e = self._let(f"{e} + {low}")
        return self._fast_two_sum(s, e)

    def mul(self, x, y):
        p, e = self._two_prod(x[0], y[0])
        terms = [f"{x[0]}*{y[1]}" if y[1] is not None else "", f"{x[1]}*{y[0]}" if x[1] is not None else ""]
        terms = [t for t in terms if t]
        if terms:
            e = self._let(f"{e} + ({' + '.join(terms)})")
        return self._fast_two_sum(p, e)

    def div(self, x, y):
        q1 = self._let(f"{x[0]}/{y[0]}")
        p, e = self._two_prod(q1, y[0])
        if y[1] is not None:
            e = self._let(f"{e} + {q1}*{y[1]}")
        r = f"({x[0]} - {p}) - {e}" + (f" + {x[1]}" if x[1] is not None else "")
        q2 = self._let(f"({r})/{y[0]}")
        return self._fast_two_sum(q1, q2)

    def value(self, e: sp.Expr):
        if e in self.memo:
            return self.memo[e]
        v = self._value(e)
        self.memo[e] = v
        return v

    def _value(self, e: sp.Expr):
        if e.is_Symbol:
            return self.read(e), None
        if e.is_Number:
            if e.is_negative:
                raise ValueError(f"derived constant with a negative number {e}: not supported")
            return self.p.literal(float(e)), None
        if isinstance(e, sp.Add):
            terms = sorted(e.args, key=sp.default_sort_key)
            acc = self.value(terms[0])
            for t in terms[1:]:
                acc = self.add(acc, self.value(t))
            return acc
        if isinstance(e, sp.Mul):
            coeff, rest = e.as_coeff_Mul()
            if coeff.is_negative:
                raise ValueError(f"derived constant with a negative coefficient {e}: not supported")
            num = [a for a in sp.Mul.make_args(rest) if not (a.is_Pow and a.exp.is_negative)]
            den = [1 / a for a in sp.Mul.make_args(rest) if a.is_Pow and a.exp.is_negative]
            acc = (self.p.literal(1.0), None)
            for k, a in enumerate(num):
                acc = self.value(a) if k == 0 else self.mul(acc, self.value(a))
            if den:
                acc = self.div(acc, self.value(sp.Mul(*den)))
            if coeff != 1:
                c = float(coeff)
                if c > 0 and math.frexp(c)[0] == 0.5:     # a power of two scales exactly
                    lit = self.p.literal(c)
                    hi = self._let(f"{lit}*{acc[0]}")
                    acc = (hi, self._let(f"{lit}*{acc[1]}") if acc[1] is not None else None)
                else:
                    acc = self.mul((self.p.literal(c), None), acc)
            return acc
        if isinstance(e, sp.Pow) and e.exp.is_Integer:
            n = int(e.exp)
            if n < 0:
                return self.div((self.p.literal(1.0), None), self.value(sp.Pow(e.base, -n)))
            b = self.value(e.base)
            acc = b
            for _ in range(n - 1):
                acc = self.mul(acc, b)
            return acc
        if e.func.__name__ == "CAbs":
            hi, lo = self.value(e.args[0])
            h = self._let(f"({hi} < {self.zero}) ? -{hi} : {hi}")
            return h, (self._let(f"({hi} < {self.zero}) ? -{lo} : {lo}") if lo is not None else None)
        raise ValueError(f"derived constant {e}: no double-word evaluation for {e.func.__name__}")

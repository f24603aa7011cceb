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
from dataclasses import dataclass
from typing import Sequence

import sympy as sp

from .cprinter import CPrinter, Precision


class DerivedSet:
    def __init__(self, params: Sequence[sp.Symbol], struct: str, arg: str = "model", prefix: str | None = None):
        self.params = list(params)
        self.struct = struct
        self.arg = arg
        self.prefix = prefix if prefix is not None else struct.split("_")[0] + "_"   # wip_model_t: wip_
        self.fields: dict[sp.Expr, sp.Symbol] = {}
        self.readers: dict[sp.Symbol, list[str]] = {}    # field -> the functions that read it
        self._pset = set(self.params)

    def note_readers(self, function: str, exprs) -> None:
        """Record that ``function`` reads the fields in ``exprs`` (build_function calls it)."""
        for e in exprs:
            for s in sorted(sp.sympify(e).free_symbols & set(self.fields.values()), key=str):
                if function not in self.readers.setdefault(s, []):
                    self.readers[s].append(function)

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

    def nan_fill(self) -> tuple[str, str]:
        """(file-scope C of a static function that sets every field of a model to NaN, the C statement
        that calls it): the prepare function's one defined state on every error return."""
        name = f"{self.struct[:-2] if self.struct.endswith('_t') else self.struct}_fill_nan"
        body = "".join(f"    {self.arg}->{s.name[1:]} = (ipc_real_t)NAN;\n" for s in self.fields.values())
        text = (f"/* Every field NaN: what the prepare function leaves on an error, so that each kernel then\n"
                f" * refuses or returns NaN, never a number from an unchecked parameter set. */\n"
                f"static void {name}({self.struct} *{self.arg})\n{{\n{body}}}")
        return text, f"{name}({self.arg});"

    def compensated(self, precision: Precision, read, labels: Sequence[tuple[sp.Expr, str, str]] = ()) -> "Compensated":
        """The fields evaluated in double-word arithmetic, through small static helpers.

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

        The C is one short block per field: a comment naming the field (its paper
        quantity where ``labels`` -- ``(expression, name, source)`` such as
        ``(d11, "d11", "Kimura (20)")`` -- expresses it, the functions that read
        it, its expression), then one call of a helper per operation
        (``wip_dw_mul_rd(mp->I_ra, _dw0)``); a subexpression that several fields
        share is computed once.  The helpers (:attr:`Compensated.helpers`, file
        scope, only those called) do the same operations in the same order as the
        straight-line code of session 9 did, so the fields are the same bit for bit.

        ``read(symbol)`` is the C text of a raw parameter (``mp->M_g``).  A value
        beyond the split's range (|x| > max / (2^s + 1)) is not split: its
        products round once, as plain evaluation does (and the finite check still
        rejects an overflowing field).  Assumes IEEE arithmetic with no value-changing
        optimizations: -ffast-math would cancel the corrections to zero (plain
        rounding), and contraction into fused multiply-adds (-ffp-contract=fast,
        not the default of -std=c99) would spoil the split by up to about an ulp.
        """
        dw = _DoubleWord(precision, read, self.prefix)
        return dw.fields(self.field_expressions(), lambda s, e: self._comment(s, e, labels, precision))

    def _comment(self, sym: sp.Symbol, e: sp.Expr, labels, precision: Precision) -> list[str]:
        """The C comment (lines) that opens a field's block in the prepare function."""
        name = sym.name[1:]
        what = describe(e, labels)
        lines = [f"/* {name} = {what}" if what else f"/* {name}"]
        for k, r in enumerate(self.readers.get(sym, [])):
            word = ("; read by " if k == 0 else ", ") + r
            if len(lines[-1]) + len(word) > 100:
                lines[-1] += "," if k else ""
                word = " *     " + word.lstrip(",; ") if k else " * read by " + r
                lines.append(word)
            else:
                lines[-1] += word
        return lines + [f" *   = {CPrinter(precision).doprint(e)} */"]


def describe(e: sp.Expr, labels: Sequence[tuple[sp.Expr, str, str]]) -> str:
    """``e`` as named quantities of the paper, e.g. "d11 d22 (Kimura (20))": a label times a monomial in
    the parameters (positive powers: "M_g g l_g d22"), one parameter over a label ("c_w/d22"), or a
    product or quotient of two labels; "" if none fits (exactly: checked by cancelling)."""
    if not labels:
        return ""

    def monomial(r) -> str | None:
        r = sp.cancel(r)
        coeff, rest = r.as_coeff_Mul()
        if not all(f.is_Symbol or (f.is_Pow and f.base.is_Symbol and f.exp.is_Integer and f.exp > 0)
                   for f in sp.Mul.make_args(rest) if f != 1):
            return None
        if not coeff.is_Rational and not coeff.is_Float:
            return None
        text = "" if rest == 1 else " ".join(
            str(f) if f.is_Symbol else f"{f.base}^{f.exp}" for f in sorted(sp.Mul.make_args(rest), key=str))
        c = "" if coeff == 1 else (f"{float(coeff):g}" if coeff.is_Float else str(coeff))
        return " ".join(t for t in (c, text) if t) or "1"

    # A monomial of degree d in the parameters doubles d times when all of them double: a numeric
    # screen at a generic point (cheap) before the exact check (cancel) of each candidate form.
    symbols = sorted(set().union(e.free_symbols, *(L.free_symbols for L, _, _ in labels)), key=str)
    point = {x: sp.Rational(7 + 3 * k, 5 + k) for k, x in enumerate(symbols)}
    double = {x: 2 * v for x, v in point.items()}

    def at(x, pt) -> float:
        x = x.replace(lambda f: f.func.__name__ == "CAbs", lambda f: sp.Abs(f.args[0]))
        return float(x.xreplace(pt))

    ve = (at(e, point), at(e, double))
    vl = [(at(L, point), at(L, double)) for L, _, _ in labels]

    def plausible(v1: float, v2: float) -> bool:
        if not v1 > 0 or not v2 > 0:
            return False
        d = math.log2(v2 / v1)
        return abs(d - round(d)) < 1e-9 and round(d) >= 0

    forms = []     # (monomial text -> description or None, e over the form, sources, its values at the points)
    for k, (L, n, src) in enumerate(labels):
        forms.append((lambda m, n=n: n if m == "1" else f"{m} {n}", e / L, [src],
                      (ve[0] / vl[k][0], ve[1] / vl[k][1])))
        forms.append((lambda m, n=n: f"{m}/{n}" if " " not in m else None, e * L, [src],
                      (ve[0] * vl[k][0], ve[1] * vl[k][1])))
    for a, (L1, n1, s1) in enumerate(labels):
        for b in range(a, len(labels)):
            L2, n2, s2 = labels[b]
            forms.append((lambda m, n1=n1, n2=n2: f"{n1} {n2}" if m == "1" else None, e / (L1 * L2), [s1, s2],
                          (ve[0] / (vl[a][0] * vl[b][0]), ve[1] / (vl[a][1] * vl[b][1]))))
    for a, (L1, n1, s1) in enumerate(labels):
        for b, (L2, n2, s2) in enumerate(labels):
            if a != b:
                forms.append((lambda m, n1=n1, n2=n2: f"{n1}/{n2}" if m == "1" else None, e * L2 / L1, [s1, s2],
                              (ve[0] * vl[b][0] / vl[a][0], ve[1] * vl[b][1] / vl[a][1])))
    for text, r, sources, values in forms:
        if not plausible(*values):
            continue
        m = monomial(r)
        if m is not None and text(m) is not None:
            srcs = []
            for src in sources:
                if src not in srcs:
                    srcs.append(src)
            return f"{text(m)} ({', '.join(srcs)})"
    return ""


@dataclass
class Compensated:
    """What DerivedSet.compensated emits for a prepare function."""
    prelude: list          # the function's first statements: C text (comments, pair locals), (symbol, C) for a field
    values: list           # one symbol per field: the local holding the field's value
    ops: int               # arithmetic operations executed (helper calls counted by their bodies)
    helpers: list          # file-scope C: the double-word type and the static helpers the prelude calls


def _count_ops(c: str) -> int:
    """Arithmetic operations of a C expression (binary + and - are printed with spaces around them;
    the split's range test is not one)."""
    return len(re.findall(r"[*/]| [-+] ", c))


def _bare(c: str) -> str:
    """``c`` without the parentheses that wrap all of it (an argument or an initializer needs none)."""
    if not c.startswith("("):
        return c
    depth = 0
    for k, ch in enumerate(c):
        depth += {"(": 1, ")": -1}.get(ch, 0)
        if depth == 0:
            return c[1:-1] if k == len(c) - 1 else c
    return c


class _DoubleWord:
    """Emits double-word evaluation of parameter expressions as calls of small static helpers
    (see DerivedSet.compensated).

    A value is ``(c, kind)``: kind "d" a local of the pair type (hi + lo), kind "r" a C expression
    of the scalar type that is exact (a parameter, a literal, a scaling by a power of two).  Each
    helper is named after its operation and its operands' kinds (``wip_dw_mul_rd``: a plain value
    times a pair), so that an operand that is exact costs no operations on a low word of zero: the
    same operations, in the same order, as the straight-line form of session 9 (bit for bit).
    """

    ORDER = ("two_sum", "fast_two_sum", "split", "two_prod",
             *(f"{op}_{a}{b}" for op in ("add", "mul", "div") for a in "dr" for b in "dr"), "scale_d", "abs_d")

    def __init__(self, precision: Precision, read, prefix: str):
        self.p = precision
        self.read = read
        self.prefix = prefix
        self.t = f"{prefix}dw_t"
        self.lines: list[str] = []
        self.defined: dict[str, int] = {}    # local -> its line
        self.memo: dict[sp.Expr, tuple[str, str]] = {}
        self.used: set[str] = set()
        self.ops = 0
        self.n = 0
        self.doc = CPrinter(precision)
        double = precision.name == "double"
        self.splitter = precision.literal(134217729.0 if double else 4097.0)
        self.big = precision.literal(1.0e300 if double else 8.0e34)
        self.zero = precision.literal(0.0)
        self.bodies: dict[str, list[str]] = {}
        self.helper_text, self.helper_calls = self._helpers()
        self.helper_ops: dict[str, int] = {}
        for name in self.ORDER:
            self._ops_of(name)

    # --- the helpers (file scope) ---------------------------------------------------------------
    def _helpers(self) -> tuple[dict[str, str], dict[str, list[str]]]:
        T, D, f = "ipc_real_t", self.t, f"{self.prefix}dw_"
        text = {
            "two_sum": ("/* a + b exactly (Knuth's two-sum: either operand may be the larger). */",
                        f"{D} {f}two_sum(const {T} a, const {T} b)",
                        [f"const {T} s = a + b;", f"const {T} bb = s - a;",
                         f"const {D} r = {{s, (a - (s - bb)) + (b - bb)}};", "return r;"]),
            "fast_two_sum": ("/* a + b exactly where |a| >= |b| (Dekker's fast two-sum). */",
                             f"{D} {f}fast_two_sum(const {T} a, const {T} b)",
                             [f"const {T} s = a + b;", f"const {D} r = {{s, b - (s - a)}};", "return r;"]),
            "split": (f"/* a = hi + lo, each half of the significand (Veltkamp's split by {self.splitter}); beyond\n"
                      f" * |a| <= {self.big} not split (hi = a, lo = 0), where the splitter would overflow. */",
                      f"{D} {f}split(const {T} a)",
                      [f"const {T} t = (a <= {self.big} && a >= -{self.big}) ? {self.splitter}*a : {self.zero};",
                       f"const {T} hi = t - (t - a);", f"const {D} r = {{hi, a - hi}};", "return r;"]),
            "two_prod": ("/* a*b exactly (Dekker's two-product; rounded as a*b beyond the split's range). */",
                         f"{D} {f}two_prod(const {T} a, const {T} b)",
                         [f"const {T} p = a*b;", f"const {D} sa = {f}split(a);", f"const {D} sb = {f}split(b);",
                          f"const {D} r = {{p, ((sa.hi*sb.hi - p) + sa.hi*sb.lo + sa.lo*sb.hi) + sa.lo*sb.lo}};",
                          "return r;"]),
            "scale_d": ("/* c x for a power of two c: exact. */",
                        f"{D} {f}scale_d(const {T} c, const {D} x)",
                        [f"const {D} r = {{c*x.hi, c*x.lo}};", "return r;"]),
            "abs_d": ("/* |x|. */",
                      f"{D} {f}abs_d(const {D} x)",
                      [f"const {D} r = {{(x.hi < {self.zero}) ? -x.hi : x.hi, (x.hi < {self.zero}) ? -x.lo : x.lo}};",
                       "return r;"]),
        }
        kinds = {"d": ("pair", D), "r": ("value", T)}
        for a in "dr":
            for b in "dr":
                xa = lambda w, k=a, v="x": (f"{v}.{w}" if k == "d" else (v if w == "hi" else None))
                xh, xl = xa("hi"), xa("lo")
                yh, yl = xa("hi", b, "y"), xa("lo", b, "y")
                sig = f"(const {kinds[a][1]} x, const {kinds[b][1]} y)"
                what = f"{kinds[a][0]} {{}} {kinds[b][0]}"
                # x + y: two-sum of the high words, then the low words (Python: session 9's _DoubleWord.add)
                if xl and yl:
                    body = [f"const {D} s = {f}two_sum({xh}, {yh});", f"const {D} t = {f}two_sum({xl}, {yl});",
                            f"const {D} u = {f}fast_two_sum(s.hi, s.lo + t.hi);",
                            f"return {f}fast_two_sum(u.hi, u.lo + t.lo);"]
                else:
                    low = xl or yl
                    body = [f"const {D} s = {f}two_sum({xh}, {yh});",
                            f"return {f}fast_two_sum(s.hi, s.lo{' + ' + low if low else ''});"]
                text[f"add_{a}{b}"] = (f"/* x + y, {what.format('+')}. */", f"{D} {f}add_{a}{b}{sig}", body)
                # x y: two-product of the high words, the cross terms into the low word
                terms = [t for t in (f"{xh}*{yl}" if yl else "", f"{xl}*{yh}" if xl else "") if t]
                body = [f"const {D} p = {f}two_prod({xh}, {yh});",
                        f"return {f}fast_two_sum(p.hi, p.lo{' + (' + ' + '.join(terms) + ')' if terms else ''});"]
                text[f"mul_{a}{b}"] = (f"/* x y, {what.format('times')}. */", f"{D} {f}mul_{a}{b}{sig}", body)
                # x / y: the quotient of the high words, corrected by the remainder x - q1 y
                body = [f"const {T} q1 = {xh}/{yh};", f"const {D} p = {f}two_prod(q1, {yh});"]
                e = "p.lo"
                if yl:
                    body.append(f"const {T} e = p.lo + q1*{yl};")
                    e = "e"
                body += [f"const {T} q2 = ((({xh} - p.hi) - {e}){' + ' + xl if xl else ''})/{yh};"
                         if xl else f"const {T} q2 = (({xh} - p.hi) - {e})/{yh};",
                         f"return {f}fast_two_sum(q1, q2);"]
                text[f"div_{a}{b}"] = (f"/* x / y, {what.format('over')}. */", f"{D} {f}div_{a}{b}{sig}", body)
        out, calls = {}, {}
        for name, (doc, sig, body) in text.items():
            out[name] = doc + f"\nstatic {sig}\n{{\n" + "".join(f"    {b}\n" for b in body) + "}"
            calls[name] = [n for b in body for n in re.findall(rf"\b{re.escape(f)}(\w+)\(", b)]
            self.bodies[name] = body
        return out, calls

    def _ops_of(self, name: str) -> int:
        if name not in self.helper_ops:
            own = sum(_count_ops(re.sub(rf"\b{self.prefix}dw_\w+\(", "(", b)) for b in self.bodies[name])
            self.helper_ops[name] = own + sum(self._ops_of(c) for c in self.helper_calls[name])
        return self.helper_ops[name]

    def helpers(self) -> list[str]:
        """The pair type and the helpers the prelude calls (and those they call), in a fixed order."""
        need, todo = set(), list(self.used)
        while todo:
            h = todo.pop()
            if h not in need:
                need.add(h)
                todo += self.helper_calls[h]
        if not need:
            return []
        typedef = (f"/* Double-word arithmetic of the prepare function's constants (Dekker 1971, \"A floating-point\n"
                   f" * technique for extending the available precision\"): a value is the unevaluated sum hi + lo of two\n"
                   f" * ipc_real_t.  Plain C99 operations, no fma(): exact only with IEEE rounding to nearest and\n"
                   f" * no value-changing optimization (not -ffast-math, not -ffp-contract=fast).  The suffix names\n"
                   f" * the operands: d a pair, r one plain value (exact: no low word to carry). */\n"
                   f"typedef struct {{\n    ipc_real_t hi;   /* the value rounded to the type */\n"
                   f"    ipc_real_t lo;   /* the rest: |lo| <= ulp(hi) / 2 */\n}} {self.t};")
        return [typedef] + [self.helper_text[h] for h in self.ORDER if h in need]

    # --- the prelude -----------------------------------------------------------------------------
    def _call(self, helper: str, args: Sequence[str], e: sp.Expr) -> tuple[str, str]:
        """A local of the pair type set by one helper call, annotated with the expression it holds."""
        self.used.add(helper)
        name = f"_dw{self.n}"
        self.n += 1
        args = [_bare(a) for a in args]
        self.ops += self.helper_ops[helper] + sum(_count_ops(a) for a in args)
        self.defined[name] = len(self.lines)
        self.lines.append(f"const {self.t} {name} = {self.prefix}dw_{helper}({', '.join(args)});"
                          f"   /* {self.doc.doprint(e)} */")
        return name, "d"

    def op(self, name: str, x, y, e: sp.Expr):
        return self._call(f"{name}_{x[1]}{y[1]}", [x[0], y[0]], e)

    def fields(self, fields, comment) -> Compensated:
        values = []
        for sym, e in fields:
            start = len(self.lines)
            self.lines += comment(sym, e)
            c, kind = self.value(e)
            if self.defined.get(c, -1) >= start:      # the block's last call: the comment above says it
                k = self.defined[c]
                self.lines[k] = self.lines[k].split("   /* ")[0]
            value = sp.Symbol(f"_{sym.name[1:]}")      # the field's value, a local of the scalar type
            rhs = f"{c}.hi" if kind == "d" else _bare(c)
            self.ops += _count_ops(rhs)
            self.lines.append((value, rhs))
            values.append(value)
        return Compensated(self.lines, values, self.ops, self.helpers())

    def _partial(self, e: sp.Expr, compute):
        """A partial sum or product of a field, shared by the fields that begin with it (M_g g of M_g g l_g):
        computed by the same operations in the same order wherever it occurs, so one local serves."""
        if e not in self.memo:
            self.memo[e] = compute()
        return self.memo[e]

    def value(self, e: sp.Expr):
        if e not in self.memo:
            self.memo[e] = self._value(e)
        return self.memo[e]

    def _value(self, e: sp.Expr):
        if e.is_Symbol:
            return self.read(e), "r"
        if e.is_Number:
            if e.is_negative:
                raise ValueError(f"derived constant with a negative number {e}: not supported")
            return self.p.literal(float(e)), "r"
        if isinstance(e, sp.Add):
            terms = sorted(e.args, key=sp.default_sort_key)
            acc = self.value(terms[0])
            for k, t in enumerate(terms[1:]):
                acc = self._partial(sp.Add(*terms[:k + 2]), lambda x=acc, t=t, s=sp.Add(*terms[:k + 2]):
                                    self.op("add", x, self.value(t), s))
            return acc
        if isinstance(e, sp.Mul):
            coeff, rest = e.as_coeff_Mul()
            if coeff.is_negative:
                raise ValueError(f"derived constant with a negative coefficient {e}: not supported")
            num = [a for a in sp.Mul.make_args(rest) if not (a.is_Pow and a.exp.is_negative)]
            den = [1 / a for a in sp.Mul.make_args(rest) if a.is_Pow and a.exp.is_negative]
            acc = (self.p.literal(1.0), "r")
            part = sp.S.One
            for k, a in enumerate(num):
                part = part * a
                acc = self.value(a) if k == 0 else self._partial(
                    part, lambda x=acc, a=a, s=part: self.op("mul", x, self.value(a), s))
            if den:
                acc = self.op("div", acc, self.value(sp.Mul(*den)), part / sp.Mul(*den))
            if coeff != 1:
                c = float(coeff)
                lit = self.p.literal(c)
                if c > 0 and math.frexp(c)[0] == 0.5:     # a power of two scales exactly
                    acc = (f"({lit}*{acc[0]})", "r") if acc[1] == "r" else self._call("scale_d", [lit, acc[0]], e)
                else:
                    acc = self.op("mul", (lit, "r"), acc, e)
            return acc
        if isinstance(e, sp.Pow) and e.exp.is_Integer:
            n = int(e.exp)
            if n < 0:
                return self.op("div", (self.p.literal(1.0), "r"), self.value(sp.Pow(e.base, -n)), e)
            b = self.value(e.base)
            acc = b
            for k in range(n - 1):
                acc = self.op("mul", acc, b, sp.Pow(e.base, k + 2))
            return acc
        if e.func.__name__ == "CAbs":
            x = self.value(e.args[0])
            if x[1] == "r":
                return f"(({x[0]} < {self.zero}) ? -{x[0]} : {x[0]})", "r"
            return self._call("abs_d", [x[0]], e)
        raise ValueError(f"derived constant {e}: no double-word evaluation for {e.func.__name__}")

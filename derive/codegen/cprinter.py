"""A C99 printer that really prints single precision when asked.

CasADi's float option only changes a typedef; here every literal carries the
scalar type's suffix, every math call its float name (``sinf``) and small
integer powers become multiplications, so a float build compiles under
``-Wdouble-promotion -Werror`` and links no double helper.
"""
from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import sympy as sp
from sympy.codegen.ast import float32, float64, real
from sympy.core.mul import _keep_coeff
from sympy.printing.c import C99CodePrinter
from sympy.printing.precedence import PRECEDENCE, precedence


@dataclass(frozen=True)
class Precision:
    name: str      # "float" or "double": also the folder name under generated/
    ctype: str     # C type of the scalar
    suffix: str    # literal suffix
    sympy_type: object

    def literal(self, value: float) -> str:
        """Shortest literal that round-trips to the nearest value of this type.  A non-finite value
        (or one beyond this type's range) has no C99 literal: ValueError, never 'inf' in the C."""
        value = float(value)
        if not math.isfinite(value) or (self.name == "float" and abs(value) > 3.4028234663852886e38):
            raise ValueError(f"constant {value!r} has no finite {self.name} literal")
        if self.name == "float":
            value = struct.unpack("f", struct.pack("f", value))[0]
            for digits in range(1, 10):
                text = f"{value:.{digits}g}"
                if struct.unpack("f", struct.pack("f", float(text)))[0] == value:
                    break
        else:
            text = repr(value)
        if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
            text += ".0"
        return text + self.suffix


PRECISIONS = {
    "double": Precision("double", "double", "", float64),
    "float": Precision("float", "float", "f", float32),
}


class CPrinter(C99CodePrinter):
    """C99 printer bound to one :class:`Precision`."""

    def __init__(self, precision: Precision, symbol_names: dict | None = None, evaluation_order: bool = False):
        super().__init__(settings={"type_aliases": {real: precision.sympy_type}})
        self.precision = precision
        self.symbol_names = symbol_names or {}
        self.evaluation_order = evaluation_order   # products as _print_Mul says (code); else SymPy's (docs)

    def _print_Symbol(self, expr):
        if expr in self.symbol_names:
            return self.symbol_names[expr]
        return super()._print_Symbol(expr)

    def _print_Mul(self, expr):
        """A product, evaluated left to right as C does: the numeric coefficient, then the compound
        factors (sums, powers, calls: values computed for this product), then the named ones
        (symbols: temporaries and inputs that other expressions read too).

        The running product then starts on a value that dies in it: on x86 (two-operand SSE)
        the coefficient multiplies it in place from memory, where ``c*x*(w)`` first needs a copy
        of the live x or c loaded into a register.  Same factors, same count of multiplications;
        only the order (and so the last-bit rounding) differs from SymPy's.  Only with
        ``evaluation_order`` (the code of build_function); docstrings keep SymPy's order.
        """
        if not self.evaluation_order:
            return super()._print_Mul(expr)
        c, e = expr.as_coeff_Mul()
        sign = ""
        if c < 0:
            expr = _keep_coeff(-c, e)
            sign = "-"
        num, den, pow_paren = [], [], []
        for item in expr.as_ordered_factors():      # numerator and denominator as SymPy's printer
            if item.is_commutative and item.is_Pow and item.exp.is_Rational and item.exp.is_negative:
                if item.exp != -1:
                    den.append(sp.Pow(item.base, -item.exp, evaluate=False))
                else:
                    if len(item.args[0].args) != 1 and isinstance(item.base, sp.Mul):
                        pow_paren.append(item)
                    den.append(sp.Pow(item.base, -item.exp))
            else:
                num.append(item)
        if num and num[0].is_Number and num[0] != 1:
            num = ([num[0]] + [f for f in num[1:] if not f.is_Symbol] + [f for f in num[1:] if f.is_Symbol])
        num = num or [sp.S.One]
        prec = precedence(expr)
        if len(num) == 1 and sign == "-":
            a_str = [self.parenthesize(num[0], 0.5 * (PRECEDENCE["Pow"] + PRECEDENCE["Mul"]))]
        else:
            a_str = [self.parenthesize(x, prec) for x in num]
        b_str = [self.parenthesize(x, prec) for x in den]
        for item in pow_paren:
            if item.base in den:
                b_str[den.index(item.base)] = "(%s)" % b_str[den.index(item.base)]
        if not den:
            return sign + "*".join(a_str)
        if len(den) == 1:
            return sign + "*".join(a_str) + "/" + b_str[0]
        return sign + "*".join(a_str) + "/(%s)" % "*".join(b_str)

    def _print_CAbs(self, expr):
        return f"fabs{self._func_suffix(real)}({self._print(expr.args[0])})"

    def _print_Float(self, expr):
        return self.precision.literal(float(expr))

    def _print_Rational(self, expr):
        return self.precision.literal(float(expr.p) / float(expr.q))

    def _print_Integer(self, expr):
        return str(int(expr))

    def _print_Pow(self, expr):
        base, exp = expr.as_base_exp()
        if exp.is_Integer and 1 <= abs(int(exp)) <= 6:
            n = abs(int(exp))
            b = self.parenthesize(base, sp.printing.precedence.PRECEDENCE["Mul"] + 1)
            prod = "*".join([b] * n)
            if int(exp) < 0:
                return f"{self.precision.literal(1.0)}/({prod})"
            return prod if n == 1 else f"({prod})"
        if exp == sp.Rational(1, 2):
            return f"{self._ns}sqrt{self._func_suffix(real)}({self._print(base)})"
        return super()._print_Pow(expr)

    def _func_suffix(self, type_):
        return "f" if self.precision.name == "float" else ""

    @property
    def _ns(self):
        return ""

    def scalar(self, value: float) -> str:
        return self.precision.literal(value)

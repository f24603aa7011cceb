"""Polynomial trajectories from boundary conditions (Kimura (22)-(27)).

``solve_polynomial`` takes a degree and a list of conditions -- a value or a
derivative at a time point, or a definite integral over an interval -- and
solves the coefficients symbolically.  It raises :class:`TrajectoryError` when
the conditions are inconsistent (no polynomial of that degree meets them) or
underdetermined (more than one does), naming the free coefficients.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

t = sp.Symbol("t", real=True)
s = sp.Symbol("s", real=True)            # normalized time t / t_f
psi_0 = sp.Symbol("psi_0", real=True)    # seated angle, measured at start
t_f = sp.Symbol("t_f", positive=True)    # stand-up time


class TrajectoryError(ValueError):
    """The boundary conditions do not fix one polynomial."""


@dataclass(frozen=True)
class At:
    """``d^order psi / dt^order (time) = value``."""
    time: sp.Expr
    order: int
    value: sp.Expr


@dataclass(frozen=True)
class Integral:
    """``integral_{start}^{end} psi dt = value``."""
    start: sp.Expr
    end: sp.Expr
    value: sp.Expr


def solve_polynomial(degree: int, conditions: list, var: sp.Symbol = t) -> sp.Expr:
    """Coefficients a_0..a_degree of sum a_i var^i meeting ``conditions``."""
    if degree < 0:
        raise TrajectoryError(f"degree must be >= 0, got {degree}")
    a = sp.symbols(f"a_0:{degree + 1}")
    poly = sum(ai * var**i for i, ai in enumerate(a))
    equations = []
    for c in conditions:
        if isinstance(c, At):
            if c.order < 0:
                raise TrajectoryError(f"derivative order must be >= 0 in {c}")
            equations.append(sp.Eq(sp.diff(poly, var, c.order).subs(var, c.time), c.value))
        elif isinstance(c, Integral):
            equations.append(sp.Eq(sp.integrate(poly, (var, c.start, c.end)), c.value))
        else:
            raise TrajectoryError(f"unknown condition {c!r}")
    A, b = sp.linear_eq_to_matrix(equations, a)
    solutions = sp.linsolve((A, b), a)
    if solutions == sp.S.EmptySet:
        raise TrajectoryError(
            f"inconsistent conditions: no polynomial of degree {degree} meets all {len(conditions)} of them")
    (sol,) = solutions
    free = sorted(set().union(*(sp.sympify(x).free_symbols for x in sol)) & set(a), key=str)
    if free:
        raise TrajectoryError(
            f"underdetermined: {len(conditions)} conditions leave {', '.join(map(str, free))} free "
            f"for degree {degree} (need {degree + 1} independent conditions)")
    return sp.expand(sum(sp.simplify(ci) * var**i for i, ci in enumerate(sol)))


def rest_to_rest(order: int) -> list:
    """psi, psi', psi'' given at t_s = 0 and t_f (Kimura Sec. 3.4): 6 conditions."""
    return [At(0, 0, psi_0), At(t_f, 0, 0), At(0, 1, 0), At(t_f, 1, 0), At(0, 2, 0), At(t_f, 2, 0)]


@lru_cache(maxsize=None)
def order5() -> sp.Expr:
    """Kimura (22): 5th-order polynomial, rest to rest."""
    return solve_polynomial(5, rest_to_rest(5))


@lru_cache(maxsize=None)
def order6() -> sp.Expr:
    """Kimura (23)-(27): 6th order with integral_0^tf psi dt = 0 ((26), the
    linearized theta_w'(t_f) = 0)."""
    return solve_polynomial(6, rest_to_rest(6) + [Integral(0, t_f, 0)])


TRAJECTORIES = {5: order5, 6: order6}


def normalized(poly_t: sp.Expr) -> sp.Expr:
    """Rewrite psi(t) as psi_0 * p(s), s = t/t_f, p in Horner form (better conditioned)."""
    p = sp.expand(poly_t.subs(t, s * t_f) / psi_0)
    if p.free_symbols - {s}:
        raise TrajectoryError(f"trajectory is not psi_0 times a polynomial in t/t_f: {p}")
    return sp.horner(sp.Poly(p, s).as_expr())

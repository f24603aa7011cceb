"""An exact stand-up: theta_w'(t_f) = 0 on the nonlinear model (issue 10 part 1).

Kimura's 6th-order trajectory (27) stops the wheels only on the linearized
constraint (24)-(26).  Here the condition (26) ``integral psi dt = 0`` is
replaced by ``integral_0^tf psi dt = lambda psi_0 t_f`` with ``lambda`` free:
the degree-6 rest-to-rest polynomials are exactly this one-parameter family,
``psi_0 (p6(s) + 140 lambda s^3 (1 - s)^3)`` (``lambda = 0`` is (27), some
other ``lambda`` is (22)).  ``lambda`` is then fixed by the true stopping
condition, the integral of the nonlinear (19) along the trajectory:

    F(lambda) = theta_w'(t_f) = integral_0^tf theta_w''(psi, psi', psi'') dt = 0.

``F`` is evaluated by an N-point Gauss-Legendre rule whose nodes are folded
into the emitted C together with its exact derivative ``dF/dlambda``, so that
``wip_controller_init`` can solve ``F = 0`` by a few Newton steps for the
``psi_0`` it actually has (see runtime_c/wip/wip_stop.c for why Newton on the
target rather than an emitted fit).  At generation time CasADi's root finder
solves the same equation (:func:`solve_lambda`), used by the report and the
tests as a second road through the derivation.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import sympy as sp

from . import kimura as m
from . import trajectory as traj

lam = sp.Symbol("lam", real=True)          # mean of psi / psi_0 over the stand-up
QUADRATURE_NODES = 20     # Gauss-Legendre: quadrature error < 1e-11 rad/s over the range (tests)
# |p6(s) + 140 lambda s^3 (1 - s)^3| <= 1 + LAMBDA_GROWTH |lambda| on [0, 1] (max of 140 s^3 (1-s)^3 is 140/64).
LAMBDA_GROWTH = 140.0 / 64.0


@lru_cache(maxsize=None)
def family() -> sp.Expr:
    """psi(t) of degree 6 with (22)'s six conditions and integral_0^tf psi dt = lambda psi_0 t_f."""
    return traj.solve_polynomial(6, traj.rest_to_rest(6) + [traj.Integral(0, traj.t_f, lam * traj.psi_0 * traj.t_f)])


@lru_cache(maxsize=None)
def family_normalized() -> tuple[sp.Expr, sp.Expr]:
    """(p6(s), b(s)) with psi = psi_0 (p6(s) + lambda b(s)), both in Horner form."""
    p = sp.expand(family().subs(traj.t, traj.s * traj.t_f) / traj.psi_0)
    p6 = p.subs(lam, 0)
    b = sp.expand(sp.diff(p, lam))
    if (p6.free_symbols | b.free_symbols) - {traj.s} or sp.expand(p - p6 - lam * b) != 0:
        raise traj.TrajectoryError(f"the stop family is not psi_0 (p6(s) + lambda b(s)): {p}")
    return sp.horner(sp.Poly(p6, traj.s).as_expr()), sp.horner(sp.Poly(b, traj.s).as_expr())


SERIES_PSI_MAX = 1.0       # rad: the series below are exact to < 1e-12 for |psi| <= this


def _series(psi: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
    """(1 - cos psi, sin psi - psi) as Taylor polynomials: no cancellation in float."""
    one_minus_cos = sum((-1) ** (k + 1) * psi ** (2 * k) / sp.factorial(2 * k) for k in range(1, 8))
    sin_minus_psi = sum((-1) ** k * psi ** (2 * k + 1) / sp.factorial(2 * k + 1) for k in range(1, 7))
    return one_minus_cos, sin_minus_psi


@lru_cache(maxsize=None)
def split_constraint() -> tuple[sp.Expr, sp.Expr, sp.Expr, sp.Symbol, sp.Symbol]:
    """Kimura (19) as A0 psi'' + G1 psi + R, with R free of cancellation.

    (19) is A(psi) psi'' + G(psi) + H(psi) psi'^2 (the c_w terms cancel).  A0 = A(0) and G1 = G'(0)
    are its linearization (24); their integrals along a rest-to-rest trajectory are exact
    (integral psi'' dt = 0, integral psi dt = lambda psi_0 t_f), so only the remainder R goes to the
    quadrature.  R is written in C = 1 - cos psi and S = sin psi - psi, in which the linear parts
    cancel symbolically: in float it is then computed to its own relative precision.
    Returns (A0, G1, R(psi, dpsi, ddpsi, C, S), C, S), parameters symbolic.
    """
    f = m.constraint_theta_w_dd()
    C, S = sp.symbols("C_psi S_psi", real=True)
    A = sp.diff(f, m.ddpsi)
    H = sp.diff(f, m.dpsi, 2) / 2
    G = f.subs({m.ddpsi: 0, m.dpsi: 0})
    if sp.simplify(f - A * m.ddpsi - H * m.dpsi**2 - G) != 0:
        raise ValueError("(19) is not A(psi) psi'' + H(psi) psi'^2 + G(psi)")
    A0 = sp.simplify(A.subs(m.psi, 0))
    G1 = sp.simplify(sp.diff(G, m.psi).subs(m.psi, 0))
    trig = {sp.cos(m.psi): 1 - C, sp.sin(m.psi): m.psi + S}
    dA = sp.factor(sp.cancel(sp.together(A.subs(trig) - A0)))
    dG = sp.factor(sp.cancel(sp.together(G.subs(trig) - G1 * m.psi)))
    R = dA * m.ddpsi + dG + H.subs(trig) * m.dpsi**2
    # The rewrite is an identity once C and S are the exact functions.
    check = sp.simplify((A0 * m.ddpsi + G1 * m.psi + R).subs({C: 1 - sp.cos(m.psi), S: sp.sin(m.psi) - m.psi}) - f)
    if check != 0:
        raise ValueError(f"split of (19) is not an identity: {check}")
    return A0, G1, R, C, S


NODE = sp.symbols("q_0 q_1 q_2 b_0 b_1 b_2", real=True)   # p6, p6', p6'', b, b', b'' at a node


def node_table(n: int = QUADRATURE_NODES) -> list[tuple[float, ...]]:
    """Per Gauss-Legendre node on [0, 1]: (weight, p6, p6', p6'', b, b', b'') (s-derivatives)."""
    p6, b = family_normalized()
    s = traj.s
    fns = [sp.lambdify(s, e) for e in (p6, sp.diff(p6, s), sp.diff(p6, s, 2), b, sp.diff(b, s), sp.diff(b, s, 2))]
    x, w = np.polynomial.legendre.leggauss(n)
    return [(wi / 2.0, *(float(f((xi + 1.0) / 2.0)) for f in fns)) for xi, wi in zip(x, w)]


@lru_cache(maxsize=8)
def _node_integrand(items: tuple) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    values = dict(items)
    A0, G1, R, C, S = split_constraint()
    q0, q1, q2, b0, b1, b2 = NODE
    psi_i = traj.psi_0 * (q0 + lam * b0)
    subs = {m.psi: psi_i, m.dpsi: traj.psi_0 * (q1 + lam * b1) / traj.t_f,
            m.ddpsi: traj.psi_0 * (q2 + lam * b2) / traj.t_f**2}
    u = sp.Dummy("u")
    c_i, s_i = (sp.horner(sp.Poly(e, u).as_expr()).subs(u, psi_i) for e in _series(u))
    Ri = R.xreplace(values).xreplace({**subs, C: c_i, S: s_i})
    return Ri, sp.diff(Ri, lam), G1.xreplace(values)


def node_integrand(values: dict) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(R, dR/dlambda) of (19)'s remainder at one node (symbols NODE), and G1 (folded)."""
    return _node_integrand(tuple(sorted(values.items(), key=lambda kv: str(kv[0]))))


def stop_residual(values: dict, n: int = QUADRATURE_NODES) -> tuple[sp.Expr, sp.Expr]:
    """F(lambda) and dF/dlambda: N-point Gauss-Legendre on (19)'s nonlinear remainder plus the
    exact integral of its linear part (G1 lambda psi_0 t_f), parameters ``values`` folded."""
    return _stop_residual(tuple(sorted(values.items(), key=lambda kv: str(kv[0]))), n)


@lru_cache(maxsize=8)
def _stop_residual(items: tuple, n: int) -> tuple[sp.Expr, sp.Expr]:
    values = dict(items)
    p6, b = family_normalized()
    s = traj.s
    A0, G1, R, C, S = split_constraint()
    R = R.xreplace(values)
    x, w = np.polynomial.legendre.leggauss(n)
    total = sp.Integer(0)
    for xi, wi in zip(x, w):
        si = sp.Float((xi + 1.0) / 2.0, 17)
        q = [sp.expand(e.subs(s, si)) for e in (p6, sp.diff(p6, s), sp.diff(p6, s, 2))]
        qb = [sp.expand(e.subs(s, si)) for e in (b, sp.diff(b, s), sp.diff(b, s, 2))]
        psi_i = traj.psi_0 * (q[0] + lam * qb[0])
        dpsi_i = traj.psi_0 * (q[1] + lam * qb[1]) / traj.t_f
        ddpsi_i = traj.psi_0 * (q[2] + lam * qb[2]) / traj.t_f**2
        u = sp.Dummy("u")
        c_i, s_i = (sp.horner(sp.Poly(e, u).as_expr()).subs(u, psi_i) for e in _series(u))
        total += sp.Float(wi / 2.0, 17) * R.xreplace({m.psi: psi_i, m.dpsi: dpsi_i, m.ddpsi: ddpsi_i, C: c_i, S: s_i})
    F = traj.t_f * total + G1.xreplace(values) * lam * traj.psi_0 * traj.t_f
    return F, sp.diff(F, lam)


def solve_lambda(plant: dict, psi_0: float, t_f: float) -> float:
    """lambda with theta_w'(t_f) = 0, by CasADi's Newton root finder on the exact integral
    of (19) (CasADi's CVODES integrator, not the quadrature the C uses)."""
    import casadi as ca
    values = m.parameter_values(plant)
    p6, b = family_normalized()
    s_sym, l_sym = ca.SX.sym("s"), ca.SX.sym("lambda")
    th = ca.SX.sym("dtheta")
    env = {"sin": ca.sin, "cos": ca.cos}

    def to_casadi(expr):
        return sp.lambdify((traj.s, lam, traj.psi_0, traj.t_f), expr, modules=[env, "math"])

    q = p6 + lam * b
    psi_e = traj.psi_0 * q
    dpsi_e = traj.psi_0 * sp.diff(q, traj.s) / traj.t_f
    ddpsi_e = traj.psi_0 * sp.diff(q, traj.s, 2) / traj.t_f**2
    ddth = m.constraint_theta_w_dd().xreplace(values).xreplace({m.psi: psi_e, m.dpsi: dpsi_e, m.ddpsi: ddpsi_e})
    rhs = to_casadi(traj.t_f * ddth)(s_sym, l_sym, psi_0, t_f)     # d theta_w' / ds
    integ = ca.integrator("stop", "cvodes", {"x": th, "p": l_sym, "t": s_sym, "ode": rhs},
                          0.0, 1.0, {"abstol": 1e-14, "reltol": 1e-12})
    g = ca.Function("g", [l_sym], [integ(x0=0, p=l_sym)["xf"]])
    # CVODES's own error (~1e-10 rad/s) sets the floor: Newton stops there; check the root.
    root = ca.rootfinder("root", "newton", g, {"abstol": 1e-9, "max_iter": 30, "error_on_fail": False})
    lam_root = float(root(0.0))
    if not abs(float(g(lam_root))) < 1e-8:
        raise ValueError(f"no stop trajectory for psi_0 = {psi_0}, t_f = {t_f}: theta_w'(t_f) = {float(g(lam_root)):.3g}")
    return lam_root

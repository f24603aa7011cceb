"""Error bounds for the single-precision build of the WIP functions.

Each generated function is a rational expression evaluated in n rounded
operations (the "Total ops" of its docstring bounds n).  Standard analysis
(Higham, *Accuracy and Stability of Numerical Algorithms*, Sec. 3.1): with
unit roundoff u = 2^-24 and gamma_n = n u / (1 - n u), a sum of products is
off by at most gamma_n times the same sum with every term in absolute
value.  For a quotient N / D the bound is gamma_n (N_abs + |N/D| D_abs)/|D|.
libm's sinf/cosf are within 1 ulp (glibc, newlib), which n absorbs.  The
inputs are rounded to float first; the reference is then evaluated in
double at those rounded inputs, so the bound covers the arithmetic only.

These bounds are the tolerances of the float tests: they are derived, not
tuned, and they fail if the generated float code loses accuracy (a
cancellation, a wrong literal, a double-to-float slip).
"""
from __future__ import annotations

import numpy as np

from .wip import EPS32, Params, inverse_dynamics_error_bound

U = EPS32 / 2


def gamma(n: int) -> float:
    return n * U / (1 - n * U)


def _abs_bias(p: Params, psi, dpsi, dth):
    s = abs(np.sin(psi))
    p1a = p.c_w * (abs(dpsi) + abs(dth)) + p.k_2 * s
    p2a = p.beta * dpsi**2 * s + p.c_w * (abs(dpsi) + abs(dth))
    return p1a, p2a


def constraint_bound(p: Params, psi, dpsi, ddpsi, value, n: int):
    c, s = np.cos(psi), np.sin(psi)
    N_abs = (p.epsilon + p.beta * abs(c)) * abs(ddpsi) + (p.k_2 + p.beta * dpsi**2) * abs(s)
    D = p.alpha + p.beta * c
    return gamma(n) * (N_abs + abs(value) * (p.alpha + p.beta * abs(c))) / abs(D)


def inverse_dynamics_bound(p: Params, psi, dpsi, dth, ddpsi, n: int):
    return inverse_dynamics_error_bound(p, psi, dpsi, dth, ddpsi, n_ops=n)


def forward_dynamics_bound(p: Params, q, dq, tau, value, n: int):
    """q'' = adj(M) (Q - P) / det M, evaluated as generated."""
    psi = q[0]
    d11, d22 = p.epsilon + p.delta, p.alpha + p.delta
    d12a = p.beta * abs(np.cos(psi)) + p.delta
    p1a, p2a = _abs_bias(p, psi, dq[0], dq[1])
    r_abs = np.array([abs(tau) + p1a, abs(tau) + p2a])
    adj_abs = np.array([[d22, d12a], [d12a, d11]])
    d12 = p.beta * np.cos(psi) - p.delta
    det = d11 * d22 - d12**2
    det_abs = d11 * d22 + d12a**2
    return gamma(n) * (adj_abs @ r_abs + np.abs(value) * det_abs) / abs(det)


def energy_bound(p: Params, q, dq, n: int):
    dpsi, dth = abs(dq[0]), abs(dq[1])
    e_abs = (p.M_g / 2 * (p.r_w**2 * dth**2 + 2 * dpsi * p.r_w * dth * p.l_g + dpsi**2 * p.l_g**2)
             + 0.5 * dpsi**2 * p.I_yy + 0.5 * (p.m_w * p.r_w**2 + p.I_wa) * dth**2
             + 0.5 * p.I_ra * p.gamma**2 * (dth + dpsi)**2 + p.M_g * p.g * p.l_g)
    return gamma(n) * e_abs


def trajectory_bound(order: int, t, psi_0, t_f, n: int):
    s = np.clip(t / t_f, 0.0, 1.0)
    c = {5: [1, 0, 0, -10, 15, -6], 6: [1, 0, 0, -80, 225, -216, 70]}[order]
    poly = np.polynomial.Polynomial(np.abs(c))
    d1 = np.polynomial.Polynomial(np.abs(np.polynomial.Polynomial(c).deriv(1).coef))
    d2 = np.polynomial.Polynomial(np.abs(np.polynomial.Polynomial(c).deriv(2).coef))
    # s = t / t_f is itself rounded: its error (u s) moves psi by |psi'| u s t_f, inside gamma_n.
    return gamma(n) * abs(psi_0) * np.array([poly(s), d1(s) / t_f, d2(s) / t_f**2])


__all__ = ["gamma", "constraint_bound", "inverse_dynamics_bound", "forward_dynamics_bound",
           "energy_bound", "trajectory_bound"]

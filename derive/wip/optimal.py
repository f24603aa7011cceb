"""Optimal stand-ups within the robot's limits (issue 10 part 2): CasADi + IPOPT.

Multiple shooting on Kimura's nonlinear model (20) (M q'' = Q - P, Q = (-tau_w, tau_w)):
state x = (psi, theta_w, psi', theta_w', tau_w), the torque a state too, its rate the
control (piecewise constant over N intervals, so the torque is piecewise linear and an
independent simulation can apply exactly the same input), RK4 with a few substeps per
interval.  Constraints at every node (the limits of derive/wip/limits.py, tightened by
MARGIN so that they also hold between the nodes):

    |tau_w| <= tau_w, |v_motor| + V_bias <= voltage, |psi'| <= gyro_rate,
    |F_t| <= mu F_n, |r_w theta_w| <= floor, psi >= psi_0 (the seat is behind the body),

from rest on the seat at psi_0 (the initial torque free: the seat holds the body until the
torque lifts it) to an exact stop upright: psi = psi' = theta_w' = 0 and tau_w = 0 at t_f,
an equilibrium.  Two problems:

- :func:`fastest`: minimize t_f;
- :func:`min_peak_torque`: for a given t_f, minimize the peak |tau_w|.

A request the limits cannot meet (IPOPT reports the problem infeasible) raises
:class:`Infeasible`.  The result's torque knots are what verify/reference/wip_limits.py
simulates independently.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from . import kimura as m
from . import limits as lim_mod

MARGIN = 0.995        # the limits at the nodes are tightened by this factor
SUBSTEPS = 4          # RK4 steps per shooting interval


class Infeasible(ValueError):
    """No stand-up meets the limits."""


@dataclass(frozen=True)
class Result:
    t_f: float
    t: np.ndarray          # node times, N + 1
    x: np.ndarray          # (N + 1, 5): psi, theta_w, psi', theta_w', tau_w at the nodes
    peaks: dict            # limits.SCHEMA keys, from the nodes
    status: str            # IPOPT's return status
    iterations: int


@lru_cache(maxsize=None)
def _model_fns(robot: lim_mod.Robot):
    """CasADi functions f(x, u) = x' and the limited quantities g(x) at a node."""
    import casadi as ca
    p = dict(robot.plant)
    mo = dict(robot.motor)
    values = m.parameter_values(p)
    Mm = m.mass_matrix().xreplace(values)
    P = m.bias_forces().xreplace(values)
    F_t, F_n = (e.xreplace(values) for e in lim_mod.contact_forces())
    env = [{"sin": ca.sin, "cos": ca.cos}, "math"]
    args = (m.psi, m.dpsi, m.dtheta_w)
    Mf = sp.lambdify(args, [Mm[0, 0], Mm[0, 1], Mm[1, 0], Mm[1, 1]], modules=env)
    Pf = sp.lambdify(args, [P[0], P[1]], modules=env)
    Ff = sp.lambdify((m.psi, m.dpsi, m.ddpsi, m.ddtheta_w), [F_t, F_n], modules=env)
    x = ca.SX.sym("x", 5)
    u = ca.SX.sym("u")
    psi, th, dpsi, dth, tau = (x[i] for i in range(5))
    Mv = Mf(psi, dpsi, dth)
    Mx = ca.vertcat(ca.horzcat(Mv[0], Mv[1]), ca.horzcat(Mv[2], Mv[3]))
    Pvec = ca.vertcat(*Pf(psi, dpsi, dth))
    ddq = ca.solve(Mx, ca.vertcat(-tau, tau) - Pvec)       # (20) solved for q''
    f = ca.Function("f", [x, u], [ca.vertcat(dpsi, dth, ddq[0], ddq[1], u)])
    ft, fn = Ff(psi, dpsi, ddq[0], ddq[1])
    v = mo["R_a"] * tau / (4 * p["gamma"] * mo["k_t"]) + mo["k_e"] * p["gamma"] * (dth - dpsi)
    g = ca.Function("g", [x], [ca.vertcat(tau, v, dpsi, ft, fn, p["r_w"] * th)])
    return f, g


def _rk4(f, x, u, h, n=SUBSTEPS):
    for _ in range(n):
        k1 = f(x, u)
        k2 = f(x + h / 2 * k1, u)
        k3 = f(x + h / 2 * k2, u)
        k4 = f(x + h * k3, u)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def _guess(robot: lim_mod.Robot, psi_0: float, t_f: float, n: int) -> np.ndarray:
    """The exact stop (limits.evaluate) at the nodes: a good start for IPOPT."""
    prof, _, _ = lim_mod.evaluate(robot, 0, psi_0, t_f)
    tn = np.linspace(0, t_f, n + 1)
    cols = [np.interp(tn, prof["t"], prof[k]) for k in ("psi", "theta_w", "dpsi", "dtheta_w", "tau_w")]
    return np.array(cols).T


def _solve(robot: lim_mod.Robot, psi_0: float, n: int, t_f: float | None, t_guess: float) -> Result:
    import casadi as ca
    f, g = _model_fns(robot)
    L = dict(robot.limits)
    mo = dict(robot.motor)
    opti = ca.Opti()
    X = opti.variable(5, n + 1)
    U = opti.variable(1, n)
    T = opti.variable() if t_f is None else t_f
    h = T / n
    for k in range(n):
        opti.subject_to(X[:, k + 1] == _rk4(f, X[:, k], U[k], h / SUBSTEPS))
    opti.subject_to(X[:, 0][0:4] == ca.DM([psi_0, 0.0, 0.0, 0.0]))
    opti.subject_to(X[0, n] == 0)
    opti.subject_to(X[2, n] == 0)
    opti.subject_to(X[3, n] == 0)
    opti.subject_to(X[4, n] == 0)
    peak = opti.variable()
    tau_cap = L["tau_w"] * MARGIN
    for k in range(n + 1):
        gk = g(X[:, k])
        tau, v, dpsi, ft, fn, travel = (gk[i] for i in range(6))
        opti.subject_to(opti.bounded(-peak, tau, peak))
        opti.subject_to(opti.bounded(-(L["voltage"] - mo["V_bias"]) * MARGIN, v, (L["voltage"] - mo["V_bias"]) * MARGIN))
        opti.subject_to(opti.bounded(-L["gyro_rate"] * MARGIN, dpsi, L["gyro_rate"] * MARGIN))
        opti.subject_to(opti.bounded(-L["mu"] * MARGIN * fn, ft, L["mu"] * MARGIN * fn))
        opti.subject_to(fn >= 0)
        opti.subject_to(opti.bounded(-L["floor"] * MARGIN, travel, L["floor"] * MARGIN))
        if k > 0:     # the seat: the body never goes back beyond it
            opti.subject_to(X[0, k] * np.sign(psi_0) <= abs(psi_0))
    opti.subject_to(peak <= tau_cap)
    reg = 1e-8 * ca.sumsqr(U) * (t_guess / n) / max(L["tau_w"], 1e-9) ** 2
    if t_f is None:
        opti.subject_to(opti.bounded(0.02, T, lim_mod.T_F_HIGH))
        opti.set_initial(T, t_guess)
        opti.minimize(T + reg)
    else:
        opti.minimize(peak + reg)
    x0 = _guess(robot, psi_0, t_guess, n)
    opti.set_initial(X, x0.T)
    opti.set_initial(peak, float(np.max(np.abs(x0[:, 4]))))
    opti.set_initial(U, np.diff(x0[:, 4]) / (t_guess / n))
    opti.solver("ipopt", {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes"},
                {"max_iter": 500, "tol": 1e-10, "constr_viol_tol": 1e-10})
    try:
        sol = opti.solve()
    except RuntimeError as e:
        stats = opti.stats()
        raise Infeasible(f"IPOPT: {stats.get('return_status', e)}") from None
    stats = sol.stats()
    Tf = float(sol.value(T)) if t_f is None else float(t_f)
    Xv = np.asarray(sol.value(X)).T
    G = np.array([np.asarray(g(Xv[k])).ravel() for k in range(n + 1)])
    pk = {"tau_w": float(np.max(np.abs(G[:, 0]))), "voltage": float(np.max(np.abs(G[:, 1])) + mo["V_bias"]),
          "gyro_rate": float(np.max(np.abs(G[:, 2]))), "mu": float(np.max(np.abs(G[:, 3]) / G[:, 4])),
          "floor": float(np.max(np.abs(G[:, 5])))}
    return Result(Tf, np.linspace(0, Tf, n + 1), Xv, pk, stats["return_status"], int(stats["iter_count"]))


def fastest(robot: lim_mod.Robot, psi_0: float, n: int = 60) -> Result:
    """The shortest stand-up from psi_0 that meets every limit and stops exactly."""
    iv = lim_mod.feasible_interval(robot, 0, psi_0)
    t_guess = iv[0] if iv else 1.0
    return _solve(robot, psi_0, n, None, t_guess)


def min_peak_torque(robot: lim_mod.Robot, psi_0: float, t_f: float, n: int | None = None) -> Result:
    """For a given t_f, the stand-up with the smallest peak |tau_w| within the limits
    (n: shooting intervals, default one per 5 ms of t_f, at least 60)."""
    n = max(60, int(round(t_f / 0.005))) if n is None else n
    return _solve(robot, psi_0, n, float(t_f), float(t_f))

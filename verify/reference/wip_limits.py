"""Independent check of the robot's limits (issue 10 part 2): numpy/scipy, never derive/.

Two uses:

- :func:`trajectory_peaks`: the peaks of a psi trajectory (22), (27) or the stop family,
  theta_w by integrating (13) + (14) = 0 (solve_ivp), the torque by (21), the floor's force
  by Newton on the whole robot (wip.ground_reaction) -- a second road to derive/wip/limits.py;
- :func:`simulate_torque`: the forward dynamics (20) driven open loop by a piecewise-linear
  torque (the optimal stand-up's knots), integrated interval by interval with tight
  tolerances, and the limits checked on a dense grid, and the stop at the end.
"""
from __future__ import annotations

import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from . import wip as R

LIMIT_KEYS = ("tau_w", "voltage", "gyro_rate", "mu", "floor")


def load_limits(path: str | Path = R.ROOT / "params" / "wip.toml") -> dict:
    with open(path, "rb") as f:
        return dict(tomllib.load(f)["limits"])


def voltage(p: R.Params, tau, dth, dpsi):
    """Peak |voltage| of the motor pair of Kimura Fig. 8: R_a tau / (4 gamma k_t) + k_e gamma (theta_w' - psi') +- V_bias."""
    return np.abs(p.R_a * tau / (4 * p.gamma * p.k_t) + p.k_e * p.gamma * (dth - dpsi)) + p.V_bias


@dataclass(frozen=True)
class Run:
    t: np.ndarray
    x: np.ndarray          # (n, 4): psi, theta_w, psi', theta_w'
    tau: np.ndarray
    peaks: dict
    final: np.ndarray      # state at t_f
    defect: float = 0.0    # multiple shooting: largest mismatch at the interval ends


def _peaks(p: R.Params, x: np.ndarray, tau: np.ndarray) -> dict:
    F_x, F_z = _ground(p, x, tau)
    ratio = np.where(F_z > 0, np.abs(F_x) / np.where(F_z > 0, F_z, 1.0), np.inf)
    return {"tau_w": float(np.max(np.abs(tau))), "voltage": float(np.max(voltage(p, tau, x[:, 3], x[:, 2]))),
            "gyro_rate": float(np.max(np.abs(x[:, 2]))), "mu": float(np.max(ratio)),
            "floor": float(np.max(np.abs(p.r_w * x[:, 1])))}


def _ground(p: R.Params, x: np.ndarray, tau: np.ndarray):
    out = np.array([R.ground_reaction(p, (xi[0], xi[1]), (xi[2], xi[3]), ti) for xi, ti in zip(x, tau)])
    return out[:, 0], out[:, 1]


def simulate_torque(p: R.Params, psi_0: float, t_knots, tau_knots, per_interval: int = 20,
                    nodes=None) -> Run:
    """From rest at psi_0, tau_w linear between the knots; state and limits on a dense grid.

    With ``nodes`` (the optimizer's states at the knots, (n + 1, >= 4)) each interval starts
    from its node instead (multiple shooting): the plant is unstable, so an open-loop run over
    a long t_f amplifies a 1e-10 difference of the integrators into 1e-4; per interval it
    does not.  Run.defect is then the largest |state - next node| at the interval ends."""
    t_knots, tau_knots = np.asarray(t_knots, float), np.asarray(tau_knots, float)
    y = np.array([psi_0, 0.0, 0.0, 0.0])
    ts, xs, taus = [0.0], [y.copy()], [tau_knots[0]]
    defect = 0.0
    for k in range(len(t_knots) - 1):
        if nodes is not None:
            y = np.asarray(nodes[k][:4], float)
        t0, t1, u0, u1 = t_knots[k], t_knots[k + 1], tau_knots[k], tau_knots[k + 1]

        def tau_at(t):
            return u0 + (u1 - u0) * (t - t0) / (t1 - t0)

        def rhs(t, z):
            dd = R.forward_dynamics(p, z[:2], z[2:], tau_at(t))
            return [z[2], z[3], dd[0], dd[1]]
        grid = np.linspace(t0, t1, per_interval + 1)[1:]
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=1e-12, atol=1e-13, t_eval=grid)
        y = sol.y[:, -1]
        if nodes is not None:
            defect = max(defect, float(np.max(np.abs(y - np.asarray(nodes[k + 1][:4], float)))))
        ts += list(sol.t)
        xs += list(sol.y.T)
        taus += [tau_at(t) for t in sol.t]
    x, tau = np.array(xs), np.array(taus)
    return Run(np.array(ts), x, tau, _peaks(p, x, tau), x[-1], defect)


def trajectory_peaks(p: R.Params, order: int, psi_0: float, t_f: float, lam: float = 0.0, n: int = 801) -> dict:
    """Peaks along (22) (order 5), (27) (order 6) or the stop family (order 0, lam), and theta_w'(t_f)."""
    def traj(t):
        return R.trajectory_exact(t, psi_0, t_f, lam) if order == 0 else R.trajectory(order, t, psi_0, t_f)

    def rhs(t, z):
        ps, dps, ddps = traj(t)
        return [z[1], R.theta_w_dd_from_eom(p, ps, dps, ddps)]
    tt = np.linspace(0.0, t_f, n)
    sol = solve_ivp(rhs, (0.0, t_f), [0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13, t_eval=tt)
    ps, dps, ddps = traj(tt)
    th, dth = sol.y
    tau = R.inverse_dynamics(p, ps, dps, dth, ddps)
    x = np.column_stack([ps, th, dps, dth])
    pk = _peaks(p, x, tau)
    pk["stop"] = float(dth[-1])
    return pk


def violations(lim: dict, pk: dict) -> dict:
    """{limit: peak / bound} over the limits exceeded."""
    return {k: pk[k] / lim[k] for k in LIMIT_KEYS if not pk[k] <= lim[k]}

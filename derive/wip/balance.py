"""Balancing after the stand-up (issue 10 part 3): LQR and a gyro-bias Kalman filter.

The upright model is the forward dynamics (20) linearized symbolically at
q = q' = 0, tau_w = 0 (state x = (psi, theta_w, psi', theta_w'), input
tau_w), discretized exactly for a zero-order hold over one control period
(matrix exponential).  Gains are computed here, at generation time, with
scipy's Riccati solvers and emitted as constants (generated wip_balance.h):

- the LQR gain K (u = -K x) of ``solve_discrete_are`` with Bryson's rule
  weights (the largest excursion each state may take while balancing);
- a steady-state Kalman filter on the model augmented with a constant gyro
  bias b (x_a = (psi, theta_w, psi', theta_w', b)), measuring the encoders'
  relative angle theta_w - psi and the gyro psi' + b.  The bias is thus
  observable while balancing (gravity links the lean to the wheel motion the
  encoders see), so neither a bias nor the gyro's rounding (a rate under half
  an LSB reads 0) can integrate into a lean the controller would hold.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.linalg import expm, solve_discrete_are

from . import kimura as m

# Bryson's rule: the excursion of each state (and of the torque) that costs one unit.
BRYSON_MAX = {"psi": 0.05, "theta_w": 0.4, "dpsi": 1.0, "dtheta_w": 8.0, "tau_w": 0.8}
# Kalman filter noise model: torque disturbance [N m] on the input, a slow gyro-bias random
# walk [rad/s per sqrt(step)], and the measurement noise (set from the sensors' LSB in `design`).
TORQUE_NOISE = 0.2
BIAS_WALK = 5e-6   # slow enough that a +-20 % model error cannot drive the bias estimate (corner test)
GYRO_NOISE_FLOOR = 0.005      # rad/s rms: white noise of a lab gyro (issue 10's example value)


def linearized_upright(values: dict) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of x' = A x + B tau_w at the upright rest, from (20) by symbolic differentiation."""
    f = m.forward_dynamics()
    x = [m.psi, m.theta_w, m.dpsi, m.dtheta_w]
    rhs = sp.Matrix([m.dpsi, m.dtheta_w, f[0], f[1]])
    at = {m.psi: 0, m.theta_w: 0, m.dpsi: 0, m.dtheta_w: 0, m.tau_w: 0}
    A = rhs.jacobian(x).subs(at).xreplace(values)
    B = rhs.jacobian([m.tau_w]).subs(at).xreplace(values)
    return np.array(A.evalf(17), dtype=float), np.array(B.evalf(17), dtype=float)


def zoh(A: np.ndarray, B: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretization for a torque held over one period."""
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n:] = A, B
    E = expm(M * h)
    return E[:n, :n], E[:n, n:]


@dataclass(frozen=True)
class Balance:
    A: np.ndarray
    B: np.ndarray
    Ad: np.ndarray
    Bd: np.ndarray
    K: np.ndarray            # (1, 4): u = -K x
    Aa: np.ndarray           # (5, 5) augmented with the gyro bias
    Ba: np.ndarray           # (5, 1)
    C: np.ndarray            # (2, 5): (theta_w - psi, psi' + b)
    L: np.ndarray            # (5, 2): current-estimate Kalman gain
    closed_loop: np.ndarray  # eigenvalues of Ad - Bd K
    observer: np.ndarray     # eigenvalues of (I - L C) Aa


def design(plant: dict, period: float, gyro_lsb: float, encoder_counts: int) -> Balance:
    values = m.parameter_values(plant)
    A, B = linearized_upright(values)
    Ad, Bd = zoh(A, B, period)
    Q = np.diag([1.0 / BRYSON_MAX[k] ** 2 for k in ("psi", "theta_w", "dpsi", "dtheta_w")])
    R = np.array([[1.0 / BRYSON_MAX["tau_w"] ** 2]])
    P = solve_discrete_are(Ad, Bd, Q, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
    Aa = np.eye(5)
    Aa[:4, :4] = Ad
    Ba = np.vstack([Bd, [[0.0]]])
    C = np.array([[-1.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 1.0]])
    # Measurement noise: uniform quantization (LSB^2 / 12) of the mean of two encoders on the
    # relative angle, and of the gyro, plus the gyro's white noise floor.
    enc_lsb = 2 * np.pi / (encoder_counts * plant["gamma"])
    Rn = np.diag([enc_lsb**2 / 12 / 2, gyro_lsb**2 / 12 + GYRO_NOISE_FLOOR**2])
    Qn = np.zeros((5, 5))
    Qn[:4, :4] = (Bd @ Bd.T) * TORQUE_NOISE**2
    Qn[4, 4] = BIAS_WALK**2
    Pn = solve_discrete_are(Aa.T, C.T, Qn, Rn)          # a priori covariance
    L = Pn @ C.T @ np.linalg.inv(C @ Pn @ C.T + Rn)
    return Balance(A, B, Ad, Bd, K, Aa, Ba, C, L, np.linalg.eigvals(Ad - Bd @ K),
                   np.linalg.eigvals((np.eye(5) - L @ C) @ Aa))


@lru_cache(maxsize=4)
def design_cached(plant_items: tuple, period: float, gyro_lsb: float, encoder_counts: int) -> Balance:
    return design(dict(plant_items), period, gyro_lsb, encoder_counts)


def defines(params, precision) -> list:
    """(name, value, doc) of wip_balance.h."""
    L_ = precision.literal
    b = design_cached(tuple(sorted(params.plant.items())), params.control["period"],
                      params.sensors["gyro_lsb"], params.sensors["encoder_counts"])
    rho = max(abs(b.closed_loop))
    rho_o = max(abs(b.observer))
    if not (rho < 1 and rho_o < 1):
        raise ValueError(f"balance design unstable: |eig| = {rho}, observer {rho_o}")
    out = []      # x_a(k+1) = Ad x_a(k) + Bd tau_w(k), x_a = (psi, theta_w, psi', theta_w', b)
    names = ("PSI", "THETA_W", "DPSI", "DTHETA_W")
    for j, n in enumerate(names):
        out.append((f"WIP_BAL_K_{n}", L_(b.K[0, j]), f"LQR gain on {n.lower()} [N m per SI unit], u = -K x"))
    xa = ("psi", "theta_w", "psi'", "theta_w'", "b")
    ys = ("encoders theta_w - psi [rad]", "gyro psi' + b [rad/s]")
    for i in range(5):
        for j in range(5):
            out.append((f"WIP_BAL_A{i}{j}", L_(b.Aa[i, j]),
                        f"Ad[{i}][{j}]: {xa[i]}(k+1) per {xa[j]}(k) [SI]"))
        out.append((f"WIP_BAL_B{i}", L_(b.Ba[i, 0]), f"Bd[{i}]: {xa[i]}(k+1) per tau_w(k) [SI per N m], zero-order hold"))
        for j in range(2):
            out.append((f"WIP_BAL_L{i}{j}", L_(b.L[i, j]), f"Kalman gain L[{i}][{j}]: {xa[i]} per {ys[j]} innovation"))
    out.append(("WIP_BAL_RHO", L_(rho), "max |eigenvalue| of Ad - Bd K (nominal closed loop, < 1)"))
    out.append(("WIP_BAL_RHO_OBSERVER", L_(rho_o), "max |eigenvalue| of (I - L C) Aa (Kalman filter, < 1)"))
    return out

"""Numeric reference of the WIP (Kimura et al.), typed from the paper.

Equations (13), (14), (19), (20), (21), (22), (27) and the energies (8)-(10)
written out by hand with numpy, plus a closed-loop simulation of the
controller of runtime_c/wip (same sensor model, same 1 ms zero-order hold)
with scipy's solve_ivp for the plant.  Does not import derive/.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[2]
EPS32 = float(np.finfo(np.float32).eps)


@dataclass(frozen=True)
class Params:
    M_g: float
    m_w: float
    l_g: float
    r_w: float
    I_yy: float
    I_wa: float
    I_ra: float
    gamma: float
    c_w: float
    g: float
    K_p: float
    K_v: float
    period: float
    tau_max: float
    psi_domain: float
    gyro_lsb: float
    encoder_counts: int
    dt_plant: float
    k_t: float
    k_e: float
    R_a: float
    V_supply: float
    V_bias: float

    # Kimura (19) shorthands
    @property
    def alpha(self):
        return (self.M_g + self.m_w) * self.r_w**2 + self.I_wa

    @property
    def beta(self):
        return self.M_g * self.r_w * self.l_g

    @property
    def delta(self):
        return self.I_ra * self.gamma**2

    @property
    def epsilon(self):
        return self.M_g * self.l_g**2 + self.I_yy

    @property
    def k_2(self):
        return self.M_g * self.g * self.l_g


def table2(d: dict) -> dict:
    """Kimura Table 2 read from the robot description of params/wip.toml (parsed here, not by
    derive/): the joint of type "wheel" carries the wheels (its child: m_w, I_wa; its radius:
    r_w); the other joint is the axle (damping c_w, gear_ratio gamma, rotor_inertia I_ra)
    carrying the body (M_g, I_yy, CoG (0, l_g))."""
    rolling = next(j for j in d["joint"] if j["type"] == "wheel")
    axle = next(j for j in d["joint"] if j is not rolling)
    bodies = {b["name"]: b for b in d["body"]}
    wheel, body = bodies[rolling["child"]], bodies[axle["child"]]
    return {"M_g": body["mass"], "m_w": wheel["mass"], "l_g": body["com"][1], "r_w": rolling["radius"],
            "I_yy": body["inertia"], "I_wa": wheel["inertia"], "I_ra": axle.get("rotor_inertia", 0.0),
            "gamma": axle["gear_ratio"], "c_w": axle.get("damping", 0.0), "g": d["robot"]["gravity"]}


def load_params(path: str | Path = ROOT / "params" / "wip.toml") -> Params:
    with open(path, "rb") as f:
        d = tomllib.load(f)
    flat = {**table2(d), **d["control"], **d["sensors"], **d["motor"], **d["simulation"]}
    return Params(**{k: flat[k] for k in Params.__dataclass_fields__})


# --- Kimura (13), (14): the equations of motion, left-hand sides -------------------
def eom_lhs(p: Params, q, dq, ddq):
    """Left sides of (13) and (14); they equal (-tau_w, tau_w)."""
    psi, _ = q
    dpsi, dth = dq
    ddpsi, ddth = ddq
    c, s = np.cos(psi), np.sin(psi)
    e13 = ((p.M_g * p.l_g**2 + p.I_yy + p.gamma**2 * p.I_ra) * ddpsi
           + (p.M_g * p.r_w * p.l_g * c - p.gamma**2 * p.I_ra) * ddth
           + p.c_w * dpsi - p.c_w * dth - p.M_g * p.g * p.l_g * s)
    e14 = ((p.M_g * p.r_w * p.l_g * c - p.gamma**2 * p.I_ra) * ddpsi
           + ((p.M_g + p.m_w) * p.r_w**2 + p.I_wa + p.I_ra * p.gamma**2) * ddth
           - p.c_w * dpsi + p.c_w * dth - p.M_g * p.r_w * p.l_g * s * dpsi**2)
    return np.array([e13, e14])


# --- Kimura (20): matrix form ----------------------------------------------------
def mass_matrix(p: Params, psi):
    d11 = p.epsilon + p.delta
    d12 = p.beta * np.cos(psi) - p.delta
    d22 = p.alpha + p.delta
    return np.array([[d11, d12], [d12, d22]])


def bias(p: Params, psi, dpsi, dth):
    p1 = p.c_w * (dpsi - dth) - p.k_2 * np.sin(psi)
    p2 = -p.beta * dpsi**2 * np.sin(psi) - p.c_w * (dpsi - dth)
    return np.array([p1, p2])


def forward_dynamics(p: Params, q, dq, tau_w):
    """q'' from (20): M q'' = (-tau_w, tau_w) - P."""
    return np.linalg.solve(mass_matrix(p, q[0]), np.array([-tau_w, tau_w]) - bias(p, q[0], dq[0], dq[1]))


# --- Kimura (19) and (21) --------------------------------------------------------
def constraint(p: Params, psi, dpsi, ddpsi):
    """(19): theta_w'' forced by psi, psi', psi''."""
    c, s = np.cos(psi), np.sin(psi)
    return (-(p.epsilon + p.beta * c) * ddpsi + (p.k_2 + p.beta * dpsi**2) * s) / (p.alpha + p.beta * c)


def inverse_dynamics(p: Params, psi, dpsi, dth, ddpsi):
    """(21): tau_w = ((d12^2 - d11 d22) psi'' + p2 d12 - p1 d22) / (d12 + d22)."""
    d11 = p.epsilon + p.delta
    d12 = p.beta * np.cos(psi) - p.delta
    d22 = p.alpha + p.delta
    p1, p2 = bias(p, psi, dpsi, dth)
    return ((d12**2 - d11 * d22) * ddpsi + p2 * d12 - p1 * d22) / (d12 + d22)


def inverse_dynamics_error_bound(p: Params, psi, dpsi, dth, ddpsi, n_ops: int = 24):
    """Forward error bound of (21) evaluated in single precision.

    Standard floating-point analysis (Higham, gamma_n = n u / (1 - n u)): a
    sum of products computed in n rounded operations is off by at most
    gamma_n times the same sum with every term taken in absolute value.
    For N / D that gives |err| <= gamma_n (N_abs + |tau| D_abs) / |D|.
    Constants folded in at generation time are rounded once more (part of n).
    """
    u = EPS32 / 2
    gam = n_ops * u / (1 - n_ops * u)
    c, s = abs(np.cos(psi)), abs(np.sin(psi))
    d11 = p.epsilon + p.delta
    d12a = p.beta * c + p.delta
    d22 = p.alpha + p.delta
    p1a = p.c_w * (abs(dpsi) + abs(dth)) + p.k_2 * s
    p2a = p.beta * dpsi**2 * s + p.c_w * (abs(dpsi) + abs(dth))
    N_abs = (d12a**2 + d11 * d22) * abs(ddpsi) + p2a * d12a + p1a * d22
    D = p.alpha + p.beta * np.cos(psi)
    D_abs = p.alpha + p.beta * c
    tau = inverse_dynamics(p, psi, dpsi, dth, ddpsi)
    return gam * (N_abs + abs(tau) * D_abs) / abs(D)


def total_energy(p: Params, q, dq):
    """(8) + (9) + (10)."""
    psi = q[0]
    dpsi, dth = dq
    T_g = p.M_g / 2 * (p.r_w**2 * dth**2 + 2 * dpsi * p.r_w * dth * p.l_g * np.cos(psi) + dpsi**2 * p.l_g**2) \
        + 0.5 * dpsi**2 * p.I_yy
    T_w = 0.5 * (p.m_w * p.r_w**2 + p.I_wa) * dth**2 + 0.5 * p.I_ra * p.gamma**2 * (dth - dpsi)**2
    U_g = p.M_g * p.g * p.l_g * np.cos(psi)
    return T_g + T_w + U_g


def ground_reaction(p: Params, q, dq, tau_w):
    """Horizontal and vertical force of the floor on the wheel, and the friction they need.

    Newton for the whole robot: F_x = M_g x_g'' + m_w x_c'', F_z = (M_g + m_w) g + M_g z_g'',
    with the CoG of (2): x_g = r_w theta_w + l_g sin psi, z_g = r_w + l_g cos psi, and q'' from
    the forward dynamics (20).  Kimura Sec. 7 names wheel slip as future work: |F_x / F_z| is the
    friction coefficient the stand-up needs.
    """
    psi, dpsi = q[0], dq[0]
    ddpsi, ddth = forward_dynamics(p, q, dq, tau_w)
    x_c_dd = p.r_w * ddth
    x_g_dd = x_c_dd + p.l_g * (ddpsi * np.cos(psi) - dpsi**2 * np.sin(psi))
    z_g_dd = -p.l_g * (ddpsi * np.sin(psi) + dpsi**2 * np.cos(psi))
    F_x = p.M_g * x_g_dd + p.m_w * x_c_dd
    F_z = (p.M_g + p.m_w) * p.g + p.M_g * z_g_dd
    return F_x, F_z


# --- Trajectories (22) and (27) -----------------------------------------------
def trajectory(order: int, t, psi_0, t_f):
    """psi, psi', psi'' of the 5th-order rest-to-rest polynomial (22) or (27); held outside [0, t_f]."""
    s = np.clip(np.asarray(t, dtype=float) / t_f, 0.0, 1.0)
    if order == 5:
        # (22) with the six rest-to-rest conditions: psi_0 (1 - 10 s^3 + 15 s^4 - 6 s^5)
        c = [1, 0, 0, -10, 15, -6]
    elif order == 6:
        # (27): psi_0 (70 s^6 - 216 s^5 + 225 s^4 - 80 s^3 + 1)
        c = [1, 0, 0, -80, 225, -216, 70]
    else:
        raise ValueError(f"order must be 5 or 6, got {order}")
    poly = np.polynomial.Polynomial(c)
    return (psi_0 * poly(s), psi_0 * poly.deriv(1)(s) / t_f, psi_0 * poly.deriv(2)(s) / t_f**2)


def trajectory_exact(t, psi_0, t_f, lam):
    """The stop family (issue 10): degree 6, (22)'s six rest-to-rest conditions and
    integral_0^tf psi dt = lam psi_0 t_f, i.e. psi_0 (p6(s) + 140 lam s^3 (1 - s)^3) with
    p6 of (27).  Typed here from those conditions, not taken from derive/."""
    s = np.clip(np.asarray(t, dtype=float) / t_f, 0.0, 1.0)
    poly = np.polynomial.Polynomial([1, 0, 0, -80, 225, -216, 70]) + \
        lam * 140 * np.polynomial.Polynomial([0, 0, 0, 1, -3, 3, -1])
    return (psi_0 * poly(s), psi_0 * poly.deriv(1)(s) / t_f, psi_0 * poly.deriv(2)(s) / t_f**2)


def theta_w_dd_from_eom(p: Params, psi, dpsi, ddpsi):
    """theta_w'' with (13) + (14) = 0 (tau_w cancels), solved from the left sides of (13)-(14)
    themselves (eom_lhs is linear in theta_w''): a road to (19) that does not use constraint()."""
    q, dq = (psi, 0.0), (dpsi, 0.0)
    at0 = eom_lhs(p, q, dq, (ddpsi, 0.0)).sum()
    at1 = eom_lhs(p, q, dq, (ddpsi, 1.0)).sum()
    return -at0 / (at1 - at0)


def stop_residual(p: Params, psi_0: float, t_f: float, lam: float) -> float:
    """theta_w'(t_f) from rest when psi follows trajectory_exact exactly: the integral of
    (13) + (14) = 0 over [0, t_f] by adaptive quadrature (scipy quad, 1e-13)."""
    import warnings

    from scipy.integrate import IntegrationWarning, quad

    def f(t):
        return theta_w_dd_from_eom(p, *trajectory_exact(t, psi_0, t_f, lam))
    with warnings.catch_warnings():      # quad reports roundoff when asked for 1e-14 absolute: expected here
        warnings.simplefilter("ignore", IntegrationWarning)
        return quad(f, 0.0, t_f, epsabs=1e-14, epsrel=1e-13, limit=200)[0]


# --- Closed loop ---------------------------------------------------------------
class Controller:
    """The controller of runtime_c/wip/wip_controller.c, step for step.

    Sensor processing: gyro rate (LSB) integrated by the trapezoid from the
    seated angle; theta_w = encoder angle / gamma + (psi - psi_seat);
    theta_w' by backward difference.  Computed torque (17)-(18) with (21),
    saturation, and the theta_w reference as the exact integral of (19)
    along the psi reference (solve_ivp, tight tolerances) -- the C uses
    Simpson's rule per step, a different road to the same numbers.
    """

    def __init__(self, p: Params, psi_seat: float, t_f: float, order: int, t_end: float):
        self.p, self.psi_seat, self.t_f, self.order = p, psi_seat, t_f, order
        self.k = 0
        self.psi = psi_seat
        self.dpsi = 0.0
        self.theta_w = 0.0
        self.dtheta_w = 0.0
        self.enc0 = (0, 0)
        self.psi_0 = psi_seat
        self._theta_ref = None
        self.t_end = t_end

    def _theta_reference(self):
        p = self.p

        def rhs(t, y):
            ps, dps, ddps = trajectory(self.order, t, self.psi_0, self.t_f)
            return [y[1], constraint(p, ps, dps, ddps)]

        # Integrate piecewise over the control grid so the polynomial's kink at t_f is a grid point.
        sol = solve_ivp(rhs, (0.0, self.t_end + 2 * p.period), [0.0, 0.0], method="DOP853",
                        rtol=1e-12, atol=1e-14, dense_output=True, max_step=p.period * 10)
        return sol.sol

    def step(self, gyro: int, encoder: tuple[int, int]):
        p, h = self.p, self.p.period
        t = self.k * h
        rate = gyro * p.gyro_lsb
        if self.k == 0:
            self.enc0 = encoder
            self.psi = self.psi_seat
        else:
            self.psi += 0.5 * h * (rate + self.dpsi)
        self.dpsi = rate
        counts = (encoder[0] - self.enc0[0]) + (encoder[1] - self.enc0[1])
        phi = counts * (0.5 * 2 * math.pi / p.encoder_counts)
        theta_w = phi / p.gamma + (self.psi - self.psi_seat)
        self.dtheta_w = 0.0 if self.k == 0 else (theta_w - self.theta_w) / h
        self.theta_w = theta_w
        if self.k == 0:
            self.psi_0 = self.psi
            self._theta_ref = self._theta_reference()
        ps, dps, ddps = trajectory(self.order, t, self.psi_0, self.t_f)
        ddpsi_star = ddps - p.K_v * (self.dpsi - dps) - p.K_p * (self.psi - ps)      # (18)
        if abs(self.psi) > p.psi_domain:
            raise RuntimeError(f"|psi| = {abs(self.psi)} left the domain of (21)")
        tau = inverse_dynamics(p, self.psi, self.dpsi, self.dtheta_w, ddpsi_star)    # (17), (21)
        tau_sat = float(np.clip(tau, -p.tau_max, p.tau_max))
        th_ref, dth_ref = self._theta_ref(t)
        self.k += 1
        return {"tau_w": tau_sat, "tau_w_unsat": tau, "dpsi_est": self.dpsi, "psi_est": self.psi, "psi_ref": ps, "dpsi_ref": dps, "ddpsi_ref": ddps,
                "theta_w_ref": th_ref, "dtheta_w_ref": dth_ref}


def sense(p: Params, x):
    """Sensor model of runtime_c/wip/wip_plant.c: rounded gyro, floored encoders."""
    gyro = int(np.clip(math.floor(x[2] / p.gyro_lsb + 0.5), -32768, 32767))
    counts = math.floor(p.gamma * (x[1] - x[0]) * (p.encoder_counts / 6.283185307179586))
    return gyro, (counts, counts)


def quantization_tolerance(p: Params, base: float, dpsi_est_a, dpsi_est_b) -> float:
    """Allowed |psi_a - psi_b| between two closed-loop runs with quantized gyros.

    Two runs that agree to ``base`` read the same gyro LSB almost always; where
    the true rate sits at a rounding boundary they can read different LSBs.
    Each such reading moves the trapezoidal psi estimate of one run by
    LSB * h (half in each of two steps) and the loop makes psi follow its
    estimate, so every disagreeing reading adds LSB * h to the tolerance.
    """
    flips = int(np.count_nonzero(np.abs(np.asarray(dpsi_est_a) - np.asarray(dpsi_est_b)) > 0.5 * p.gyro_lsb))
    return base + flips * p.gyro_lsb * p.period


def simulate(p: Params, psi_0: float, t_f: float, order: int, t_end: float,
             plant: Params | None = None, motor_lag: float = 0.0):
    """Closed loop: controller every period, torque held, plant by solve_ivp (DOP853).

    ``plant`` is the true robot (default: the controller's model ``p``);
    ``motor_lag`` > 0 adds the first-order torque lag tau_act' = (tau - tau_act)/lag
    as a fifth state (Kimura Sec. 6: the unmodelled motor time constant).
    """
    truth = plant or p
    ctl = Controller(p, psi_0, t_f, order, t_end)
    x = np.array([psi_0, 0.0, 0.0, 0.0, 0.0])     # psi, theta_w, psi', theta_w', tau_act
    steps = int(t_end / p.period + 0.5)
    rows = []
    tau_act = 0.0

    def rhs(_t, y, tau_cmd):
        tau = y[4] if motor_lag > 0 else tau_cmd
        dd = forward_dynamics(truth, y[:2], y[2:4], tau)
        return [y[2], y[3], dd[0], dd[1], (tau_cmd - y[4]) / motor_lag if motor_lag > 0 else 0.0]

    for k in range(steps + 1):
        t = k * p.period
        gyro, enc = sense(p, x)
        out = ctl.step(gyro, enc)
        rows.append({"t": t, "psi": x[0], "theta_w": x[1], "dpsi": x[2], "dtheta_w": x[3],
                     "tau_act": tau_act, "energy": total_energy(truth, x[:2], x[2:4]), **out})
        sol = solve_ivp(rhs, (t, t + p.period), x, method="DOP853", rtol=1e-12, atol=1e-13,
                        args=(out["tau_w"],))
        x = sol.y[:, -1]
        tau_act = x[4] if motor_lag > 0 else out["tau_w"]
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}

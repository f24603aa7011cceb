"""Numeric reference of the BIPED compensation core, written from the paper.

Takenaka, Matsumoto, Yoshiike, "Real-time dynamics compensation with
considering ground reaction force and moment limit for biped robot".
numpy/scipy only; it does not import derive/ (the symbolic side), so the
emitted C is checked against an independent implementation:

* zoh():       A(k), B(k) of (24) from scipy.linalg.expm of the augmented system
* plan():      phi_cyc (28), eigen-decomposition (29)-(34) with numpy.linalg.eig,
               phi_curr(k_E, j) (35) by explicit products, alpha_still (41),
               gains (43)-(44) (derived from (37), (38), (42))
* limiter_2d(): Sec. 4.4 by case analysis as the text describes it (Fig. 9)
* Stage:       one FF (Sec. 4.1-4.4) or FB (Sec. 4.5) stage, same conventions
               as runtime_c/biped/biped_comp.c (documented in docs/biped.md)
* scenario():  the synthetic two-stage run of params/biped.toml [scenario]
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.linalg import expm

ROOT = Path(__file__).resolve().parents[2]
PARAMS = ROOT / "params" / "biped.toml"
FF, FB = 0, 1


def load_params(path: Path = PARAMS) -> dict:
    """params/biped.toml; [model] full_model names the full model's description, whose
    Takenaka Sec. 2.1 constants (m_pend, h, I_wheel, C_wheel, g) and total mass (scenario.m_total)
    the reference computes itself (verify/reference/planar.py, independent of derive/)."""
    with open(path, "rb") as f:
        p = tomllib.load(f)
    full = p["model"].get("full_model")
    if full is not None:
        from . import planar
        robot = planar.Robot(Path(path).parent / full)
        c = planar.simple_constants(robot)
        p["model"] = {"m_pend": float(c["m_pend"]), "h": float(c["h"]), "I_wheel": float(c["I_wheel"]),
                      "C_wheel": float(c["C_wheel"]), "g": robot.g}
        p["scenario"]["m_total"] = float(c["m_total"])
    return p


@dataclass(frozen=True)
class Model:
    m_pend: float
    h: float
    I_wheel: float
    C_wheel: float
    g: float
    dt: float
    T_conv: float
    T_target: float
    kp_wheel: float
    kd_wheel: float
    K_M: float
    w_mu: float
    zmp_margin: float
    F_bias_current: int = 0     # 1: FF uses this cycle's non-feedthrough part instead of (14)
    fb_model: int = 0           # 1: FB with the internal model (look-ahead; docs/biped_running.md)
    stab_lqr: int = 0           # 1: both stabilization moments = -K_lqr (x_pend - x_target, x_pend', theta, theta')
    K_lqr: tuple = ()           # 2 x 4 gains of stab_lqr (lqr_gains)
    K_int: float = 0.0          # 1/s, > 0: PI on x_pend - x_target (its sum dt over unlimited cycles; docs/biped_running.md)

    @staticmethod
    def from_params(p: dict | None = None) -> "Model":
        p = p or load_params()
        mo, c, li = p["model"], p["control"], p["limits"]
        I = float(mo["I_wheel"])
        return Model(float(mo["m_pend"]), float(mo["h"]), I, float(mo["C_wheel"]), float(mo["g"]),
                     float(c["dt"]), float(c["T_conv"]), float(c["T_target"]),
                     I * c["wheel_omega"] ** 2, 2.0 * c["wheel_zeta"] * I * c["wheel_omega"],
                     float(c["K_M"]), float(li["w_mu"]), float(li["zmp_margin"]),
                     K_lqr=tuple(map(tuple, lqr_gains(p))))

    @property
    def decay(self) -> float:
        """e^{-dT/T_conv} of (42)."""
        return math.exp(-self.dt / self.T_conv)

    @property
    def lpf_a(self) -> float:
        return math.exp(-self.dt / self.T_target)


# --- (24) ---------------------------------------------------------------------
def zoh(w2: float, dt: float, gain: float = 1.0):
    """Exact ZOH of x'' = w2 x + gain u (Takenaka (3) with gain 1/(h m_pend)): A (2x2), B (2,)."""
    M = np.zeros((3, 3))
    M[0, 1] = 1.0
    M[1, 0] = w2
    M[1, 2] = gain
    E = expm(M * dt)
    return E[:2, :2], E[:2, 2]


_ZOH_CACHE: dict = {}


def pend_zoh(model: Model, ddz: float):
    """A(k), B(k) of (24) for the pendulum input M_pend (memoized: gaits repeat their z_pend'')."""
    key = (model.g, model.h, model.m_pend, model.dt, float(ddz))
    if key not in _ZOH_CACHE:
        if len(_ZOH_CACHE) > 100000:
            _ZOH_CACHE.clear()
        _ZOH_CACHE[key] = zoh((model.g + ddz) / model.h, model.dt, 1.0 / (model.h * model.m_pend))
    return _ZOH_CACHE[key]


# --- Appendix B -------------------------------------------------------------------
def phi(As: list[np.ndarray], k: int, j: int) -> np.ndarray:
    """Takenaka (26)/(28)/(35): A(k-1) A(k-2) ... A(j), identity if k <= j."""
    out = np.eye(2)
    for i in range(j, k):
        out = As[i] @ out
    return out


def eigen_cyc(phi_cyc: np.ndarray):
    """(29)-(34): lambda_p < 1 < lambda_q and Gamma_cyc^-1 = [[1, -gamma_p], [1, gamma_q]] (rows: left eigenvectors)."""
    lam, V = np.linalg.eig(phi_cyc.T)        # columns of V: left eigenvectors of phi_cyc
    if np.iscomplexobj(lam) and np.max(np.abs(np.imag(lam))) > 0:
        raise ValueError("phi_cyc has complex eigenvalues")
    lam = np.real(lam)
    V = np.real(V)
    order = np.argsort(lam)
    lam_p, lam_q = lam[order]
    vp, vq = V[:, order[0]], V[:, order[1]]
    gamma_p = -vp[1] / vp[0]
    gamma_q = vq[1] / vq[0]
    Ginv = np.array([[1.0, -gamma_p], [1.0, gamma_q]])
    return lam_p, lam_q, gamma_p, gamma_q, Ginv


@dataclass
class GaitTable:
    ddz: np.ndarray
    r: np.ndarray            # (n+1, 2): (0 1) Gamma^-1 phi(k_E, j)
    alpha_still: np.ndarray
    K_x: np.ndarray
    K_v: np.ndarray


def gait_table(model: Model, ddz, q_row: np.ndarray) -> GaitTable:
    """r(j) = (0 1) Gamma_cyc^-1 phi_curr(k_E, j) by explicit products (35), (41), (43)-(44)."""
    ddz = np.asarray(ddz, float)
    n = len(ddz)
    AB = [pend_zoh(model, d) for d in ddz]
    As = [a for a, _ in AB]
    # phi(k_E, j) built from the end: phi(k_E, j) = phi(k_E, j+1) A(j)
    r = np.zeros((n + 1, 2))
    P = np.eye(2)
    r[n] = q_row @ P
    for j in range(n - 1, -1, -1):
        P = P @ As[j]
        r[j] = q_row @ P
    alpha = np.empty(n)
    Kx = np.empty(n)
    Kv = np.empty(n)
    e = model.decay
    for k in range(n):
        B = AB[k][1]
        alpha[k] = r[k + 1][0] / r[k][0]                       # (41)
        den = r[k + 1] @ B                                      # (0 1) Gamma^-1 phi(k_E, k+1) B(k)
        c = 1.0 - alpha[k] * e
        Kx[k] = c * r[k][0] / den                               # (44) with (1 0)^T
        Kv[k] = c * r[k][1] / den                               # (44) with (0 1)^T
    return GaitTable(ddz, r, alpha, Kx, Kv)


@dataclass
class Plan:
    lam_p: float
    lam_q: float
    gamma_p: float
    gamma_q: float
    phi_cyc: np.ndarray
    curr: GaitTable
    cyc: GaitTable


def plan(model: Model, ddz_curr, ddz_cyc) -> Plan:
    As = [pend_zoh(model, d)[0] for d in ddz_cyc]
    P = phi(As, len(As), 0)                                      # (27)-(28)
    lp, lq, gp, gq, Ginv = eigen_cyc(P)
    q_row = Ginv[1]                                              # (0 1) Gamma_cyc^-1
    return Plan(lp, lq, gp, gq, P, gait_table(model, ddz_curr, q_row), gait_table(model, ddz_cyc, q_row))


# --- the FF stage's LQR stabilizer (not in the paper; docs/biped_running.md) --------------
def lqr_gains(p: dict | None = None) -> np.ndarray:
    """K (2 x 4) of u = (M_pend_stab, M_wheel_stab) = -K (x_pend - x_target, x_pend', theta_wheel,
    theta_wheel'): discrete LQR (scipy) of the pendulum (3) + flywheel (6), both held over dt (zoh by
    expm), at w2 = g/h (a periodic gait's mean), params/biped.toml [model] (from the full model) and
    [lqr]: per sample w_M (M_pend_stab + M_wheel_stab)^2 + w_F (m_pend w2 x_pend + M_pend_stab/h)^2 +
    q_x x^2 + q_theta theta^2 + r |u|^2 (the moment about the target ZMP and the force of (5))."""
    from scipy.linalg import solve_discrete_are
    p = p or load_params()
    mo, c, q = p["model"], p["control"], p["lqr"]
    m, h, g, I = (float(mo[k]) for k in ("m_pend", "h", "g", "I_wheel"))
    dt = float(c["dt"])
    w2 = g / h
    Ap, Bp = zoh(w2, dt, 1.0 / (h * m))
    Aw, Bw = zoh(0.0, dt, 1.0 / I)
    A = np.block([[Ap, np.zeros((2, 2))], [np.zeros((2, 2)), Aw]])
    B = np.zeros((4, 2))
    B[:2, 0], B[2:, 1] = Bp, Bw
    # rows: M_total, F, x, theta (cost y' W y with y = C s + D u)
    C = np.array([[0.0, 0, 0, 0], [m * w2, 0, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0]])
    D = np.array([[1.0, 1.0], [1.0 / h, 0.0], [0, 0], [0, 0]])
    W = np.diag([q["w_M"], q["w_F"], q["q_x"], q["q_theta"]])
    Q, R, N = C.T @ W @ C, D.T @ W @ D + q["r"] * np.eye(2), C.T @ W @ D
    P = solve_discrete_are(A, B, Q, R, s=N)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)


# --- Sec. 4.4 ---------------------------------------------------------------------
def limiter_2d(F_u: float, M_u: float, rg, h: float):
    """Two-dimensional limiter as Sec. 4.4 describes it.  Returns (F_ltd, M_ltd, dM_pend, dM_wheel).

    Inside: unchanged.  Else the points (F_u + t, M_u + h t) of the line of slope h
    inside the rectangle form t in [lo, hi]; if that is not empty take the one
    nearest to the input (Fig. 9 (a)); if empty take the point of the rectangle
    nearest (vertically, i.e. least flywheel change) to the line, ties broken by
    the least pendulum change (Fig. 9 (b)).
    """
    F_min, F_max, M_min, M_max = rg
    if F_min <= F_u <= F_max and M_min <= M_u <= M_max:
        return F_u, M_u, 0.0, 0.0
    lo = max(F_min - F_u, (M_min - M_u) / h)
    hi = min(F_max - F_u, (M_max - M_u) / h)
    if lo <= hi:                                   # the line meets the rectangle
        t = min(max(0.0, lo), hi)
        F, M = F_u + t, M_u + h * t
        return min(max(F, F_min), F_max), min(max(M, M_min), M_max), h * t, min(max(M, M_min), M_max) - M
    # The line misses: the rectangle lies wholly above or below it on [F_min, F_max], and
    # the vertical distance |M - M_u - h (F - F_u)| of a rectangle point to the line is least
    # at a corner: (F_max, M_min) if the line passes below the rectangle (it reaches M_min
    # only after F_max, i.e. F_max - F_u < (M_min - M_u)/h), else (F_min, M_max).
    t_a, t_b = F_min - F_u, F_max - F_u
    t = t_b if t_b < (M_min - M_u) / h else t_a
    M_line = M_u + h * t
    M = min(max(M_line, M_min), M_max)
    F = min(max(F_u + t, F_min), F_max)
    return F, M, h * t, M - M_line


def allowed_ranges(model: Model, F_z: float, x_zmp: float, sup_min: float, sup_max: float):
    """Sec. 4.2/4.4: [-w mu F_z, w mu F_z] and the moment keeping the ZMP in the polygon (M = -F_z dZMP)."""
    Fz = max(F_z, 0.0)
    mid = 0.5 * (sup_min + sup_max)
    lo = min(sup_min + model.zmp_margin, mid)
    hi = max(sup_max - model.zmp_margin, mid)
    return (-model.w_mu * Fz, model.w_mu * Fz, Fz * (x_zmp - hi), Fz * (x_zmp - lo))


def _wheel_zoh(model: Model):
    key = ("wheel", model.I_wheel, model.dt)
    if key not in _ZOH_CACHE:
        _ZOH_CACHE[key] = zoh(0.0, model.dt, 1.0 / model.I_wheel)
    return _ZOH_CACHE[key]


# --- one stage ----------------------------------------------------------------------
@dataclass
class Stage:
    model: Model
    mode: int = FF
    x: np.ndarray = field(default_factory=lambda: np.zeros(2))
    wheel: np.ndarray = field(default_factory=lambda: np.zeros(2))
    lpf: float = 0.0
    integral: float = 0.0
    F_bias_prev: float = 0.0
    F_pend_prev: float = 0.0
    x_prev: float = 0.0         # x_pend, theta_wheel of the previous cycle
    th_prev: float = 0.0
    x_err_int: float = 0.0      # K_int > 0: sum of dt (x_pend - x_target) over the past cycles
    u_prev: float = 0.0         # M_pend, M_wheel held over the previous cycle
    w_prev: float = 0.0
    plan_: Plan | None = None
    k: int = 0
    active: int = 0

    def plan(self, ddz_curr, ddz_cyc) -> Plan:
        self.plan_ = plan(self.model, ddz_curr, ddz_cyc)
        self.k, self.active = 0, 0
        return self.plan_

    def pose(self, x_body: float, theta_body: float):
        """(9) with (7): x_body + x_pend + C_wheel theta_wheel; theta_body + theta_wheel."""
        return x_body + self.x[0] + self.model.C_wheel * self.wheel[0], theta_body + self.wheel[0]

    def _held_next(self, ddz: float):
        """x_pend, theta_wheel one cycle on with last cycle's moments held: (24), (6)."""
        A, B = pend_zoh(self.model, ddz)
        Aw, Bw = _wheel_zoh(self.model)
        return (A @ self.x + B * self.u_prev)[0], (Aw @ self.wheel + Bw * self.w_prev)[0]

    def pose_next(self, ddz: float, x_body_next: float, theta_body_next: float):
        """Next cycle's modified pose with the previous moments held ((24), (6), then (9), (7))."""
        x_n, th_n = self._held_next(ddz)
        return x_body_next + x_n + self.model.C_wheel * th_n, theta_body_next + th_n

    def step(self, x_zmp, F_z, ddz, x_body, theta_body, M_full, F_full, F_min, F_max, M_min, M_max) -> dict:
        m = self.model
        tab = self.plan_.cyc if self.active else self.plan_.curr
        k = self.k
        A, B = pend_zoh(m, ddz)
        o = {}
        o["x_body_mdfd"], o["theta_body_mdfd"] = self.pose(x_body, theta_body)
        internal = self.mode == FB and m.fb_model == 1
        M_pert = F_pert = 0.0
        if internal:
            # the perturbation models' reaction on the samples k-1, k, k+1 (held), central differences:
            # pendulum m h x'' - m (g + z'') x (3), flywheel I theta'' (6); its CoG shift (7) is none
            x_n, th_n = self._held_next(ddz)
            ddx = (x_n - 2.0 * self.x[0] + self.x_prev) / m.dt ** 2
            ddth = (th_n - 2.0 * self.wheel[0] + self.th_prev) / m.dt ** 2
            F_pert = m.m_pend * ddx
            M_pert = m.m_pend * m.h * ddx - m.m_pend * (m.g + ddz) * self.x[0] + m.I_wheel * ddth
            I_new = self.integral + m.K_M * m.dt * ((M_full - M_pert) - self.integral)
        a = m.lpf_a
        u = M_full if self.mode == FF else (I_new if internal else self.integral)
        self.lpf = a * self.lpf + (1.0 - a) * u                    # Fig. 18 low-pass
        x_t = self.lpf / (m.m_pend * m.g)
        Kx, Kv = tab.K_x[k], tab.K_v[k]
        e = self.x[0] - x_t
        if m.K_int > 0.0:                                          # PI on the pendulum's offset (not in the paper)
            e = e + m.K_int * self.x_err_int
        if m.stab_lqr:                                             # one LQR state feedback for both
            K = np.asarray(m.K_lqr, float)
            M_ps, M_ws = -K @ np.array([e, self.x[1], self.wheel[0], self.wheel[1]])
        else:
            M_ps = -Kx * e - Kv * self.x[1]                        # App. B PD with (44)
            M_ws = -m.kp_wheel * self.wheel[0] - m.kd_wheel * self.wheel[1]   # Sec. 4.3 PD
        dx_int = m.dt * (self.x[0] - x_t)
        rg = (F_min, F_max, M_min, M_max) if F_z > 0 else (0.0, 0.0, 0.0, 0.0)
        if internal:                                               # exact: F_full - F_pert + F_pend(M_pend = -I)
            F_bias = F_full - F_pert + m.m_pend * (m.g + ddz) / m.h * self.x[0] - I_new / m.h
        elif m.F_bias_current and self.mode == FF:                # exact: F_full + F_pend(M_pend = -M_full)
            F_bias = F_full + m.m_pend * (m.g + ddz) / m.h * self.x[0] + (-M_full) / m.h
        else:
            F_bias = self.F_bias_prev                              # z^-1 F_bias of (14)
        F_u = M_ps / m.h + F_bias                                  # (14)
        M_u = M_ps + M_ws                                          # (19), unlimited
        F_l, M_l, dMp, dMw = limiter_2d(F_u, M_u, rg, m.h)
        M_ps_l, M_ws_l = M_ps + dMp, M_ws + dMw                    # Fig. 8 distributor
        # K_int: the sum runs over the cycles the limiter passes (conditional integration against windup)
        x_err_int_next = self.x_err_int + (dx_int if m.K_int > 0.0 and dMp == 0.0 and dMw == 0.0 else 0.0)
        M_mdfd = M_l                                               # (19)
        if self.mode == FF:
            M_pend = -M_full + M_ps_l                              # (16)
            M_err = 0.0
        else:
            M_err = M_full - M_mdfd                                # (20)
            self.integral = I_new if internal else self.integral + m.K_M * m.dt * M_err
            M_pend = -self.integral + M_ps_l
        F_pend = m.m_pend * (m.g + ddz) / m.h * self.x[0] + M_pend / m.h   # (5)
        F_mdfd = F_full + F_pend                                   # (12)
        if internal:
            F_mdfd -= F_pert
        elif self.mode == FB:
            F_mdfd -= self.F_pend_prev
        self.F_bias_prev = F_mdfd - M_ps_l / m.h                   # (13)
        self.F_pend_prev = F_pend
        q_E = tab.r[k] @ self.x                                    # (37)
        o.update(x_zmp=x_zmp, F_mdfd=F_mdfd, M_mdfd=M_mdfd, M_pend=M_pend, M_wheel=M_ws_l, F_pend=F_pend,
                 M_pend_stab=M_ps, M_wheel_stab=M_ws, M_pend_stab_ltd=M_ps_l, M_wheel_stab_ltd=M_ws_l,
                 F_total_unltd=F_u, M_total_unltd=M_u, F_total_ltd=F_l, M_total_ltd=M_l,
                 F_bias_pred=F_bias, x_target=x_t, x_pend=self.x[0], v_pend=self.x[1],
                 theta_wheel=self.wheel[0], omega_wheel=self.wheel[1], K_x=Kx, K_v=Kv,
                 alpha_still=tab.alpha_still[k], q_E=q_E, M_err=M_err, M_pert=M_pert, F_pert=F_pert,
                 limited=int(dMp != 0.0 or dMw != 0.0))
        self.x_prev, self.th_prev, self.u_prev, self.w_prev = self.x[0], self.wheel[0], M_pend, M_ws_l
        self.x_err_int = x_err_int_next
        self.x = A @ self.x + B * M_pend                           # (24)
        Aw, Bw = _wheel_zoh(m)                                     # (6), held moment
        self.wheel = Aw @ self.wheel + Bw * M_ws_l
        o["q_E_next"] = tab.r[k + 1] @ self.x
        self.k += 1
        if self.k >= len(tab.ddz):
            self.k, self.active = 0, 1
        return o


# --- synthetic scenario -------------------------------------------------------------
def step_profile(p: dict):
    """One running step: per sample (stance flag, z_pend'', F_z, x_zmp, phase in [0, 1))."""
    m, c, s = p["model"], p["control"], p["scenario"]
    dt, g = c["dt"], m["g"]
    n_st = round(s["T_stance"] / dt)
    n = n_st + round(s["T_flight"] / dt)
    T = n * dt
    out = []
    for i in range(n):
        t = (i + 0.5) * dt
        if i < n_st:
            gz = g * (T / s["T_stance"]) * (math.pi / 2) * math.sin(math.pi * t / s["T_stance"])
            ddz = gz - g
            F_z = s["m_total"] * gz
            x_zmp = s["sup_min"] + (s["sup_max"] - s["sup_min"]) * (0.3 + 0.4 * i / n_st)
            out.append((1, ddz, F_z, x_zmp, i / n))
        else:
            out.append((0, -g, 0.0, s["sup_min"] + 0.7 * (s["sup_max"] - s["sup_min"]), i / n))
    return out


def scenario_inputs(p: dict):
    """Synthetic approximate gait: per sample dict of the stage-1 inputs (see docs/biped.md)."""
    s = p["scenario"]
    dt = p["control"]["dt"]
    prof = step_profile(p)
    n = len(prof)
    rows = []
    for st in range(s["steps"]):
        for i, (stance, ddz, F_z, x_zmp, ph) in enumerate(prof):
            t = (st * n + i) * dt
            M = s["M_periodic"] * math.sin(2 * math.pi * ph)
            if stance:          # bias, step and pulse act in stance; in flight only the periodic part
                M += s["M_bias"] + (s["M_step"] if st >= s["step_at"] else 0.0)
                if st == s["pulse_at"] and i < round(0.03 / dt):
                    M += s["M_pulse"]
            F = s["F_periodic"] * math.sin(2 * math.pi * ph + 0.5)
            rows.append(dict(t=t, step=st, i=i, stance=stance, ddz=ddz, F_z=F_z, x_zmp=x_zmp,
                             x_body=1.667 * (i * dt) - 0.25, theta_body=0.02 * math.sin(2 * math.pi * ph),
                             M_full=M, F_full=F))
    return rows, [r[1] for r in prof]


def run_two_stage(p: dict, model: Model | None = None, make_stage=None) -> list[dict]:
    """FF stage on the approximate gait, FB stage on its output with a synthetic full model.

    Synthetic full model of the final gait (Sec. 4.5: backward differences make the
    perturbation a one-sample delay): M = M_full(k) + [M_pend + M_wheel of both
    stages](k-1) + nonlinear * m_pend g (x_final - x_body)^2, F likewise with F_pend.
    """
    model = model or Model.from_params(p)
    make_stage = make_stage or (lambda mode: Stage(model, mode))   # or a C stage (verify/clib/biped.py)
    s = p["scenario"]
    rows, ddz_step = scenario_inputs(p)
    ff, fb = make_stage(FF), make_stage(FB)
    prev = dict(M=0.0, F=0.0)
    out = []
    for r in rows:
        if r["i"] == 0:
            ff.plan(ddz_step, ddz_step)
            fb.plan(ddz_step, ddz_step)
        rg = allowed_ranges(model, r["F_z"], r["x_zmp"], s["sup_min"], s["sup_max"])
        o1 = ff.step(r["x_zmp"], r["F_z"], r["ddz"], r["x_body"], r["theta_body"], r["M_full"], r["F_full"], *rg)
        x_fin, _ = fb.pose(o1["x_body_mdfd"], o1["theta_body_mdfd"])
        dx = x_fin - r["x_body"]
        M_fb = r["M_full"] + prev["M"] + s["nonlinear"] * model.m_pend * model.g * dx * dx
        F_fb = r["F_full"] + prev["F"]
        o2 = fb.step(r["x_zmp"], r["F_z"], r["ddz"], o1["x_body_mdfd"], o1["theta_body_mdfd"], M_fb, F_fb, *rg)
        prev = dict(M=o1["M_pend"] + o1["M_wheel"] + o2["M_pend"] + o2["M_wheel"], F=o1["F_pend"] + o2["F_pend"])
        out.append(dict(r, F_min=rg[0], F_max=rg[1], M_min=rg[2], M_max=rg[3], M_full_fb=M_fb, F_full_fb=F_fb,
                        **{f"ff_{k}": v for k, v in o1.items()}, **{f"fb_{k}": v for k, v in o2.items()}))
    return out

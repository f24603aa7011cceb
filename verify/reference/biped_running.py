"""Numeric reference of the BIPED running loop (Takenaka Sec. 4.5, 5): full model and two stages.

numpy only (plus verify/reference/biped.py for one compensation stage); it does
not import derive/.  From the gait file alone (its header carries the robot):

* Robot, links():   seven-link kinematics written here a second time (leg IK by
                    the law of cosines in vector form), link CoMs and pitches;
* ground_reaction(): the floor's force and pitch moment about a floor point from
                    link trajectories, Newton-Euler of the whole body:
                    F = sum m_j (a_j + g e_z), M_P = sum m_j [(z_j - P_z) a_x,j -
                    (x_j - P_x)(a_z,j + g)] + I_j theta_j'' (the sign of the core's
                    M_full: M = -F_z (x_ZMP - P)); accelerations by backward
                    differences of three poses (Sec. 4.5) or central ones;
* run_loop():       beta_0, alpha_0 -> alpha_1 (FF stage on alpha_0) -> alpha_2
                    (FB stage on alpha_1 with the original target ZMP), the same
                    loop as runtime_c/biped/sim_biped.c --gait.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import biped as core

FORMAT = "invpend-codegen biped gait v1"
ROBOT_KEYS = ["m_body", "I_body", "cx_body", "c_body", "m_thigh", "I_thigh", "l_thigh", "c_thigh", "m_shank", "I_shank",
              "l_shank", "c_shank", "m_foot", "I_foot", "cx_foot", "cz_foot", "sole", "heel", "toe", "z_stand"]


def read_gait(path: str | Path):
    """(header dict, column dict) of a gait file or of a sim_biped running output (same layout)."""
    path = Path(path)
    header, names, rows = {}, None, []
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("#"):
                _header_line(header, line)
                continue
            if names is None:
                names = [c.split("[")[0] for c in line.split(",")]
                continue
            rows.append([float(v) for v in line.split(",")])
    data = np.array(rows)
    return header, {n: data[:, i] for i, n in enumerate(names)}


def read_gait_header(path: str | Path) -> dict:
    """Only the '# key = value' lines of a gait or run file (fast: stops at the column line)."""
    header = {}
    with open(path) as f:
        for line in f:
            if not line.startswith("#"):
                break
            _header_line(header, line)
    return header


def _header_line(header: dict, line: str) -> None:
    """One '# key = value' line into ``header`` (a number where it parses as one)."""
    body = line[1:].strip()
    if "=" in body:
        k, v = (x.strip() for x in body.split("=", 1))
        try:
            header[k] = float(v)
        except ValueError:
            header[k] = v


@dataclass(frozen=True)
class Robot:
    p: dict

    @staticmethod
    def from_header(h: dict) -> "Robot":
        return Robot({k: float(h[f"robot.{k}"]) for k in ROBOT_KEYS})

    def __getattr__(self, k):
        return self.p[k]

    @property
    def masses(self):
        r = self.p
        return np.array([r["m_body"], r["m_thigh"], r["m_shank"], r["m_foot"], r["m_thigh"], r["m_shank"], r["m_foot"]])

    @property
    def inertias(self):
        r = self.p
        return np.array([r["I_body"], r["I_thigh"], r["I_shank"], r["I_foot"], r["I_thigh"], r["I_shank"], r["I_foot"]])


def _unit(th):
    """World direction of a link's +z axis for pitch th: (sin th, cos th)."""
    return np.sin(th), np.cos(th)


def links(rb: Robot, body, foot0, foot1):
    """Link CoMs and pitches (7, n) in the order body, thigh0, shank0, foot0, thigh1, shank1, foot1."""
    xb, zb, tb = (np.asarray(v, float) for v in body)
    ux, uz = _unit(tb)
    X, Z, T = [xb + rb.c_body * ux + rb.cx_body * uz], [zb + rb.c_body * uz - rb.cx_body * ux], [tb]
    l1, l2 = rb.l_thigh, rb.l_shank
    for xf, zf, tf in (foot0, foot1):
        xf, zf, tf = (np.asarray(v, float) for v in (xf, zf, tf))
        dx, dz = xf - xb, zf - zb
        D = np.hypot(dx, dz)
        if np.any(D > l1 + l2):
            raise ValueError("ankle out of reach")
        # knee: the point at distance l1 from the hip and l2 from the ankle, on the forward side
        a = (l1 * l1 - l2 * l2 + D * D) / (2 * D)
        hgt = np.sqrt(np.maximum(l1 * l1 - a * a, 0.0))
        ex, ez = dx / D, dz / D                       # hip -> ankle
        nx, nz = -ez, ex                             # normal; forward for a leg pointing down (ez < 0)
        kx, kz = xb + a * ex + hgt * nx, zb + a * ez + hgt * nz
        th_t = np.arctan2(xb - kx, zb - kz)          # link +z axis points from knee to hip
        th_s = np.arctan2(kx - xf, kz - zf)
        sx, sz = _unit(th_t)
        X.append(xb - rb.c_thigh * sx)
        Z.append(zb - rb.c_thigh * sz)
        T.append(th_t)
        sx, sz = _unit(th_s)
        X.append(kx - rb.c_shank * sx)
        Z.append(kz - rb.c_shank * sz)
        T.append(th_s)
        c, s = np.cos(tf), np.sin(tf)
        X.append(xf + c * rb.cx_foot + s * rb.cz_foot)
        Z.append(zf - s * rb.cx_foot + c * rb.cz_foot)
        T.append(tf)
    return np.array(X), np.array(Z), np.array(T)


def ground_reaction(rb: Robot, X, Z, T, dt: float, g: float, P, pre=None):
    """F_x, F_z, M about (P, 0) from link trajectories (7, n), accelerations by backward
    differences a(k) = (p(k) - 2 p(k-1) + p(k-2))/dt^2 (Sec. 4.5); `pre` = (X, Z, T) of the two
    samples before the first (7, 2), default: the first sample repeated (zero velocity)."""
    if pre is None:
        pre = tuple(np.repeat(a[:, :1], 2, axis=1) for a in (X, Z, T))

    def acc(a, b):
        ap = np.concatenate([b, a], axis=1)
        return (ap[:, 2:] - 2 * ap[:, 1:-1] + ap[:, :-2]) / dt ** 2
    m, I = rb.masses[:, None], rb.inertias[:, None]
    ax, az, at = acc(X, pre[0]), acc(Z, pre[1]), acc(T, pre[2])
    F_x = (m * ax).sum(0)
    F_z = (m * (az + g)).sum(0)
    M = (m * (Z * ax - (X - P) * (az + g)) + I * at).sum(0)
    return F_x, F_z, M


def cog(rb: Robot, X, Z):
    m = rb.masses[:, None]
    return (m * X).sum(0) / m.sum(), (m * Z).sum(0) / m.sum()


def angular_momentum_about_cog(rb: Robot, X, Z, T, dt: float):
    """L = sum m_j [(z_j - z_c)(x_j' - x_c') - (x_j - x_c)(z_j' - z_c')] + I_j theta_j' (central differences)."""
    xc, zc = cog(rb, X, Z)

    def vel(a):
        return np.gradient(a, dt, axis=-1)
    m, I = rb.masses[:, None], rb.inertias[:, None]
    vx, vz, vt = vel(X), vel(Z), vel(T)
    vxc, vzc = vel(xc), vel(zc)
    return (m * ((Z - zc) * (vx - vxc) - (X - xc) * (vz - vzc)) + I * vt).sum(0)


def periodic_before(header: dict, cols: dict, body, k0: int = 0):
    """(body, foot0, foot1) poses of samples -2, -1: the steady gait before the run, i.e. the
    samples two steps later moved back by two step lengths (the run starts in the steady gait)."""
    N2 = 2 * int(header["n_step"])
    L2 = 2.0 * float(header["speed"]) * float(header["T_step"])
    idx = np.array([N2 - 2, N2 - 1])
    f0, f1 = feet(cols)
    b = (np.asarray(body[0])[idx] - L2, np.asarray(body[1])[idx], np.asarray(body[2])[idx])
    fa = (f0[0][idx] - L2, f0[1][idx], f0[2][idx])
    fb = (f1[0][idx] - L2, f1[1][idx], f1[2][idx])
    return b, fa, fb


def feet(cols):
    return ((cols["foot0_x"], cols["foot0_z"], cols["foot0_theta"]),
            (cols["foot1_x"], cols["foot1_z"], cols["foot1_theta"]))


def model_from_header(h: dict, K_M: float | None = None, **over) -> core.Model:
    """The compensation constants and gains the gait file's header gives (m_pend, h, I_wheel,
    C_wheel from the full model; T_conv, T_target, flywheel PD, K_M, w_mu, zmp_margin)."""
    I = float(h["I_wheel"])
    v = {k: float(h[k]) for k in ("T_conv", "T_target", "wheel_omega", "wheel_zeta", "K_M", "w_mu", "zmp_margin",
                                  "F_bias_current")}
    v.update(over)
    return core.Model(float(h["m_pend"]), float(h["h"]), I, float(h["C_wheel"]), float(h["g"]), float(h["dt"]),
                      v["T_conv"], v["T_target"], I * v["wheel_omega"] ** 2, 2.0 * v["wheel_zeta"] * I * v["wheel_omega"],
                      v["K_M"] if K_M is None else float(K_M), v["w_mu"], v["zmp_margin"], int(v["F_bias_current"]),
                      int(v.get("fb_model", 0)))


def ranges(model: core.Model, F_z, x_zmp, s_lo, s_hi):
    return core.allowed_ranges(model, F_z, x_zmp, s_lo, s_hi)


def run_loop(header: dict, cols: dict, n: int | None = None, K_M: float | None = None, make_stage=None, **over):
    """The two-stage loop of sim_biped --gait over the first n samples.

    FF stage (Sec. 4.1-4.4) on alpha_0 with M_full, F_full of alpha_0 (full model, backward
    differences); FB stage (Sec. 4.5) on alpha_1 = the FF output, whose full model is
    evaluated on its own modified pose (alpha_2) each cycle from the last three poses.
    Returns a dict of arrays (per sample).
    """
    rb = Robot.from_header(header)
    model = model_from_header(header, K_M, **over)
    make_stage = make_stage or (lambda mode: core.Stage(model, mode))
    dt, g = float(header["dt"]), float(header["g"])
    n = len(cols["t"]) if n is None else n
    N = int(header["n_step"])
    f0, f1 = feet(cols)
    a0 = (cols["a0_x_body"], cols["a0_z_body"], cols["a0_theta_body"])
    X, Z, T = links(rb, a0, f0, f1)
    pre = links(rb, *periodic_before(header, cols, a0))
    F0, Fz0, M0 = ground_reaction(rb, X, Z, T, dt, g, cols["x_zmp"], pre)
    ddz = cols["ddz_pend"][:N]
    ff, fb = make_stage(core.FF), make_stage(core.FB)
    hist = [tuple(a[:, i] for a in pre) for i in range(2)]   # last link poses of alpha_2
    out = {k: np.zeros(n) for k in ("a1_x_body", "a1_theta_body", "a2_x_body", "a2_theta_body",
                                    "ff_F_mdfd", "ff_M_mdfd", "fb_F_mdfd", "fb_M_mdfd", "fb_M_full",
                                    "fb_F_full", "F_min", "F_max", "M_min", "M_max", "ff_x_pend",
                                    "ff_theta_wheel", "fb_x_pend", "fb_theta_wheel", "fb_M_err")}
    for k in range(n):
        if cols["k"][k] == 0:
            ff.plan(ddz, ddz)
            fb.plan(ddz, ddz)
        rg = ranges(model, cols["F_z"][k], cols["x_zmp"][k], cols["x_sup_min"][k], cols["x_sup_max"][k])
        args = (cols["x_zmp"][k], cols["F_z"][k], cols["ddz_pend"][k])
        o1 = ff.step(*args, a0[0][k], a0[2][k], M0[k], F0[k], *rg)
        x2, t2 = fb.pose(o1["x_body_mdfd"], o1["theta_body_mdfd"])
        Xk, Zk, Tk = links(rb, (np.array([x2]), np.array([a0[1][k]]), np.array([t2])),
                           tuple(np.array([v[k]]) for v in f0), tuple(np.array([v[k]]) for v in f1))
        hist.append((Xk[:, 0], Zk[:, 0], Tk[:, 0]))
        h3 = hist[-3:]
        Xs, Zs, Ts = (np.stack([h[i] for h in h3], axis=1) for i in range(3))
        Fx, _, Mf = ground_reaction(rb, Xs[:, 2:], Zs[:, 2:], Ts[:, 2:], dt, g, cols["x_zmp"][k],
                                    (Xs[:, :2], Zs[:, :2], Ts[:, :2]))
        o2 = fb.step(*args, o1["x_body_mdfd"], o1["theta_body_mdfd"], Mf[-1], Fx[-1], *rg)
        for key, v in (("a1_x_body", o1["x_body_mdfd"]), ("a1_theta_body", o1["theta_body_mdfd"]),
                       ("a2_x_body", o2["x_body_mdfd"]), ("a2_theta_body", o2["theta_body_mdfd"]),
                       ("ff_F_mdfd", o1["F_mdfd"]), ("ff_M_mdfd", o1["M_mdfd"]), ("fb_F_mdfd", o2["F_mdfd"]),
                       ("fb_M_mdfd", o2["M_mdfd"]), ("fb_M_full", Mf[-1]), ("fb_F_full", Fx[-1]),
                       ("F_min", rg[0]), ("F_max", rg[1]), ("M_min", rg[2]), ("M_max", rg[3]),
                       ("ff_x_pend", o1["x_pend"]), ("ff_theta_wheel", o1["theta_wheel"]),
                       ("fb_x_pend", o2["x_pend"]), ("fb_theta_wheel", o2["theta_wheel"]),
                       ("fb_M_err", o2["M_err"])):
            out[key][k] = v
        if len(hist) > 3:
            hist.pop(0)
    return out


def central_reaction(rb: Robot, X, Z, T, dt: float, g: float, P):
    """F_x, F_z, M about (P, 0) at the middle samples of link trajectories (7, n + 2) by central
    differences: positions and accelerations of the same sample (n results)."""
    def acc(a):
        return (a[:, 2:] - 2 * a[:, 1:-1] + a[:, :-2]) / dt ** 2
    m, I = rb.masses[:, None], rb.inertias[:, None]
    ax, az, at = acc(X), acc(Z), acc(T)
    Xm, Zm = X[:, 1:-1], Z[:, 1:-1]
    return (m * ax).sum(0), (m * (az + g)).sum(0), (m * (Zm * ax - (Xm - P) * (az + g)) + I * at).sum(0)


def continued(header: dict, cols: dict, j: int) -> dict:
    """Sample j of the gait, also outside 0..n-1: the steady gait continued (two steps on or back,
    horizontal positions moved by two step lengths), as sim_biped_run does."""
    n, N2 = len(cols["t"]), 2 * int(header["n_step"])
    L2 = 2.0 * float(header["speed"]) * float(header["T_step"])
    jj, back = j, 0.0
    while jj < 0:
        jj, back = jj + N2, back + L2
    while jj >= n:
        jj, back = jj - N2, back - L2
    out = {k: cols[k][jj] for k in cols}
    for k in ("x_zmp", "x_sup_min", "x_sup_max", "a0_x_body", "foot0_x", "foot1_x"):
        out[k] = cols[k][jj] - back
    return out


def run_loop_lookahead(header: dict, cols: dict, n: int | None = None, K_M: float | None = None, make_stage=None,
                       ff_stab: str = "paper", fb_K_int: float | None = None, **over):
    """The loop of sim_biped_run --lookahead 1 (docs/biped_running.md) over the first n samples.

    The gait generator knows the next sample: the FF stage runs one cycle ahead on alpha_0's reaction
    by central differences (positions and accelerations of the same sample) with this cycle's
    non-feedthrough force (F_bias_current = 1); the FB stage (fb_model = 1) gets the reaction of
    alpha_2 by central differences on its poses k-1, k and k+1, the last one predicted with the
    previous cycle's moments held (Stage.pose_next on the FF stage's output of k+1).
    ff_stab: the FF stage's stabilization moments, "paper" ((43)-(44), flywheel PD) or "lqr"
    (stab_lqr = 1 with core.lqr_gains() of params/biped.toml, sim_biped_run --ff-stab lqr).
    fb_K_int: the FB stage's K_int [1/s] (PI on x_pend - x_target, sim_biped_run --fb-K-int); None: params/biped.toml
    control.fb_K_int.
    """
    if ff_stab not in ("paper", "lqr"):
        raise ValueError(f"ff_stab: {ff_stab!r}; allowed: paper, lqr")
    over = dict(over, F_bias_current=1, fb_model=1)
    rb = Robot.from_header(header)
    model = model_from_header(header, K_M, **over)
    model_ff = model
    K_int = float(core.load_params()["control"]["fb_K_int"]) if fb_K_int is None else float(fb_K_int)
    model = dataclasses.replace(model, K_int=K_int)                      # FB stage only
    if ff_stab == "lqr":
        model_ff = dataclasses.replace(model_ff, stab_lqr=1, K_lqr=tuple(map(tuple, core.lqr_gains())))
    make_stage = make_stage or (lambda mode: core.Stage(model_ff if mode == core.FF else model, mode))
    dt, g = float(header["dt"]), float(header["g"])
    n = len(cols["t"]) if n is None else n
    N = int(header["n_step"])
    ddz = cols["ddz_pend"][:N]
    rows = [continued(header, cols, j) for j in range(-1, n + 2)]          # samples -1 .. n + 1

    def link_of(r, body):
        X, Z, T = links(rb, tuple(np.array([v]) for v in body), (np.array([r["foot0_x"]]), np.array([r["foot0_z"]]),
                        np.array([r["foot0_theta"]])), (np.array([r["foot1_x"]]), np.array([r["foot1_z"]]),
                                                         np.array([r["foot1_theta"]])))
        return np.concatenate([X, Z, T], axis=1)                          # (7, 3): x, z, theta

    a0 = np.stack([link_of(r, (r["a0_x_body"], r["a0_z_body"], r["a0_theta_body"])) for r in rows], axis=2)
    F0, _, M0 = central_reaction(rb, a0[:, 0], a0[:, 1], a0[:, 2], dt, g,
                                 np.array([r["x_zmp"] for r in rows[1:-1]]))   # samples 0 .. n
    ff, fb = make_stage(core.FF), make_stage(core.FB)
    o1s, rgs = [], []
    for j in range(n + 1):                                                  # FF one cycle ahead
        r = rows[j + 1]
        if r["k"] == 0:
            ff.plan(ddz, ddz)
        rg = ranges(model, r["F_z"], r["x_zmp"], r["x_sup_min"], r["x_sup_max"])
        o1s.append(ff.step(r["x_zmp"], r["F_z"], r["ddz_pend"], r["a0_x_body"], r["a0_theta_body"], M0[j], F0[j], *rg))
        rgs.append(rg)
    prev = a0[:, :, 0]                                                      # alpha_2 = alpha_0 before the run
    out = {k: np.zeros(n) for k in ("a1_x_body", "a1_theta_body", "a2_x_body", "a2_theta_body",
                                    "ff_F_mdfd", "ff_M_mdfd", "fb_F_mdfd", "fb_M_mdfd", "fb_M_full",
                                    "fb_F_full", "F_min", "F_max", "M_min", "M_max", "ff_x_pend",
                                    "ff_theta_wheel", "fb_x_pend", "fb_theta_wheel", "fb_M_err")}
    for k in range(n):
        r, rn, o1, o1n = rows[k + 1], rows[k + 2], o1s[k], o1s[k + 1]
        if r["k"] == 0:
            fb.plan(ddz, ddz)
        x2, t2 = fb.pose(o1["x_body_mdfd"], o1["theta_body_mdfd"])
        x2n, t2n = fb.pose_next(r["ddz_pend"], o1n["x_body_mdfd"], o1n["theta_body_mdfd"])
        cur = link_of(r, (x2, r["a0_z_body"], t2))
        nxt = link_of(rn, (x2n, rn["a0_z_body"], t2n))
        L3 = np.stack([prev, cur, nxt], axis=2)
        Fx, _, Mf = central_reaction(rb, L3[:, 0], L3[:, 1], L3[:, 2], dt, g, r["x_zmp"])
        o2 = fb.step(r["x_zmp"], r["F_z"], r["ddz_pend"], o1["x_body_mdfd"], o1["theta_body_mdfd"], Mf[0], Fx[0],
                     *rgs[k])
        prev = cur
        rg = rgs[k]
        for key, v in (("a1_x_body", o1["x_body_mdfd"]), ("a1_theta_body", o1["theta_body_mdfd"]),
                       ("a2_x_body", o2["x_body_mdfd"]), ("a2_theta_body", o2["theta_body_mdfd"]),
                       ("ff_F_mdfd", o1["F_mdfd"]), ("ff_M_mdfd", o1["M_mdfd"]), ("fb_F_mdfd", o2["F_mdfd"]),
                       ("fb_M_mdfd", o2["M_mdfd"]), ("fb_M_full", Mf[0]), ("fb_F_full", Fx[0]),
                       ("F_min", rg[0]), ("F_max", rg[1]), ("M_min", rg[2]), ("M_max", rg[3]),
                       ("ff_x_pend", o1["x_pend"]), ("ff_theta_wheel", o1["theta_wheel"]),
                       ("fb_x_pend", o2["x_pend"]), ("fb_theta_wheel", o2["theta_wheel"]),
                       ("fb_M_err", o2["M_err"])):
            out[key][k] = v
    return out


def motion_reaction(header: dict, cols: dict, x_body, z_body, theta_body, central: bool = False):
    """F_x, F_z, M about the target ZMP of one motion, from its poses alone: backward differences
    (as the loop sees them; before the run the steady approximate gait alpha_0), or central ones
    (the acceleration at the sample itself, no half-sample lag; the last sample backward)."""
    rb = Robot.from_header(header)
    f0, f1 = feet(cols)
    X, Z, T = links(rb, (x_body, z_body, theta_body), f0, f1)
    a0 = (cols["a0_x_body"], cols["a0_z_body"], cols["a0_theta_body"])
    pre = links(rb, *periodic_before(header, cols, a0))
    dt, g = float(header["dt"]), float(header["g"])
    if not central:
        return ground_reaction(rb, X, Z, T, dt, g, cols["x_zmp"], pre)

    def acc(a, b):
        ap = np.concatenate([b[:, 1:], a], axis=1)          # p(-1), p(0), ..., p(n-1)
        out = np.empty_like(a)
        out[:, :-1] = (ap[:, 2:] - 2 * ap[:, 1:-1] + ap[:, :-2]) / dt ** 2
        out[:, -1] = (a[:, -1] - 2 * a[:, -2] + a[:, -3]) / dt ** 2
        return out
    m, I = rb.masses[:, None], rb.inertias[:, None]
    ax, az, at = acc(X, pre[0]), acc(Z, pre[1]), acc(T, pre[2])
    P = cols["x_zmp"]
    return ((m * ax).sum(0), (m * (az + g)).sum(0), (m * (Z * ax - (X - P) * (az + g)) + I * at).sum(0))


def rms(a) -> float:
    a = np.asarray(a, float)
    return float(math.sqrt(np.mean(a * a))) if a.size else 0.0

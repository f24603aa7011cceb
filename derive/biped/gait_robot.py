"""Seven-link sagittal full model used by the running-gait generator.

Links: torso (body), and per leg thigh, shank, foot.  Conventions (shared with
issue 7, docs/biped.md "Full model"): world x forward, z up; a pitch theta > 0
leans a link forward: a vector (a_x, a_z) in a link's frame is, in the world,
(cos th a_x + sin th a_z, -sin th a_x + cos th a_z).  Body pose (x_b, z_b,
theta_b) at the hip axis; foot pose (x_f, z_f, theta_f) at the ankle; joint
angles relative; knee > 0 bent forward, 0 fully stretched.

Every function works elementwise on numpy arrays as well as on scalars.
The numbers the generator needs from the full model (Takenaka Sec. 2.1 and
Appendix A): whole-body CoG, the pseudo angular momentum of (23), the leg
inverse kinematics, the simple-model constants m_pend, I_wheel, C_wheel.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LINKS = ("body", "thigh0", "shank0", "foot0", "thigh1", "shank1", "foot1")


@dataclass(frozen=True)
class Robot:
    m_body: float
    I_body: float
    cx_body: float
    c_body: float
    m_thigh: float
    I_thigh: float
    l_thigh: float
    c_thigh: float
    m_shank: float
    I_shank: float
    l_shank: float
    c_shank: float
    m_foot: float
    I_foot: float
    cx_foot: float
    cz_foot: float
    sole: float
    heel: float
    toe: float
    z_stand: float

    @property
    def masses(self) -> np.ndarray:
        return np.array([self.m_body, self.m_thigh, self.m_shank, self.m_foot,
                         self.m_thigh, self.m_shank, self.m_foot])

    @property
    def inertias(self) -> np.ndarray:
        return np.array([self.I_body, self.I_thigh, self.I_shank, self.I_foot,
                         self.I_thigh, self.I_shank, self.I_foot])

    @property
    def m_total(self) -> float:
        return float(self.masses.sum())


def rot(th, ax, az):
    """A link-frame vector (ax, az) in the world for a link of pitch th."""
    c, s = np.cos(th), np.sin(th)
    return c * ax + s * az, -s * ax + c * az


def robot_from_description(path) -> Robot:
    """The seven-link robot of the full-model description (issue 7, params/biped_full.toml) as the
    generator's Robot: torso CoM (x, z) in its frame, limbs hanging along -z with CoMs on the link
    axis, feet with sole/heel/toe points; both legs equal; the upright posture = its [reference]."""
    from ..mechanics.description import load
    from ..params import ParamError
    d = load(path, check_regular=False)
    b = {x.name: x for x in d.bodies}

    def need(cond, key, what):
        if not cond:
            raise ParamError(f"{d.path}: key '{key}': not a seven-link biped the gait generator handles; "
                             f"allowed: {what}")
    for n in ("torso", "thigh_0", "shank_0", "foot_0", "thigh_1", "shank_1", "foot_1"):
        need(n in b, "body", "bodies torso, thigh_0/1, shank_0/1, foot_0/1")
    for part in ("thigh", "shank", "foot"):
        b0, b1 = b[f"{part}_0"], b[f"{part}_1"]
        need((b0.mass, b0.com, b0.inertia, b0.length, b0.points) == (b1.mass, b1.com, b1.inertia, b1.length, b1.points),
             f"body.{part}_1", "both legs equal")
    for part in ("thigh", "shank"):
        need(b[f"{part}_0"].com[0] == 0.0 and b[f"{part}_0"].length, f"body.{part}_0.com",
             "limb CoMs on the link axis (x = 0) and a length")
    pts = b["foot_0"].points
    need({"sole", "heel", "toe"} <= set(pts) and pts["sole"][0] == 0.0, "body.foot_0.points",
         "sole (directly below the ankle), heel and toe points")
    ref = d.reference
    knee = ref.get("knee_0", 0.0)
    need(abs(ref.get("hip_0", 0.0) + 0.5 * knee) < 1e-12 and abs(ref.get("ankle_0", 0.0) + 0.5 * knee) < 1e-12
         and b["thigh_0"].length == b["shank_0"].length, "reference",
         "an upright reference with the ankles under the hip (hip = ankle = -knee/2, equal limbs)")
    t, sh, f = b["torso"], b["thigh_0"], b["foot_0"]
    return Robot(m_body=t.mass, I_body=t.inertia, cx_body=t.com[0], c_body=t.com[1],
                 m_thigh=sh.mass, I_thigh=sh.inertia, l_thigh=sh.length, c_thigh=-sh.com[1],
                 m_shank=b["shank_0"].mass, I_shank=b["shank_0"].inertia, l_shank=b["shank_0"].length,
                 c_shank=-b["shank_0"].com[1], m_foot=f.mass, I_foot=f.inertia, cx_foot=f.com[0],
                 cz_foot=f.com[1], sole=-pts["sole"][1], heel=pts["heel"][0], toe=pts["toe"][0],
                 z_stand=float(ref.get("z_b", 0.0)))


class Unreachable(ValueError):
    """The ankle lies beyond the leg's reach (the knee would have to overstretch)."""


def leg_ik(rb: Robot, x_hip, z_hip, th_body, x_ank, z_ank, th_foot):
    """Planar two-link leg IK: (hip, knee, ankle) joint angles, knee >= 0 (bent forward).

    Raises Unreachable if the hip-ankle distance exceeds l_thigh + l_shank.
    """
    l1, l2 = rb.l_thigh, rb.l_shank
    dx, dz = x_ank - x_hip, z_ank - z_hip
    D2 = dx * dx + dz * dz
    c_knee = (D2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    if np.any(c_knee > 1.0) or np.any(c_knee < -1.0):
        raise Unreachable(f"hip-ankle distance {np.sqrt(np.max(D2)):.4f} m outside the leg's reach")
    knee = np.arccos(c_knee)
    D = np.sqrt(D2)
    phi = np.arctan2(-dx, -dz)                          # pitch of the hip->ankle line
    cb = np.clip((l1 * l1 + D2 - l2 * l2) / (2.0 * l1 * D), -1.0, 1.0)
    th_thigh = phi - np.arccos(cb)                      # knee forward of the hip-ankle line
    th_shank = th_thigh + knee
    return th_thigh - th_body, knee, th_foot - th_shank


def links(rb: Robot, body, foot0, foot1):
    """Link CoM positions and pitches, each an array (7, ...) in LINKS order.

    body, foot0, foot1: (x, z, theta) tuples of scalars or equal-shape arrays.
    Returns (x, z, th, knees) with knees = (knee0, knee1).
    """
    xb, zb, tb = body
    xs, zs, ts, knees = [], [], [], []
    bx, bz = rot(tb, rb.cx_body, rb.c_body)
    xs.append(xb + bx)
    zs.append(zb + bz)
    ts.append(tb + 0.0 * xb)
    for xf, zf, tf in (foot0, foot1):
        hip, knee, _ = leg_ik(rb, xb, zb, tb, xf, zf, tf)
        th_t = tb + hip
        th_s = th_t + knee
        ax, az = rot(th_t, 0.0, -rb.c_thigh)
        xs.append(xb + ax)
        zs.append(zb + az)
        ts.append(th_t)
        kx, kz = rot(th_t, 0.0, -rb.l_thigh)
        ax, az = rot(th_s, 0.0, -rb.c_shank)
        xs.append(xb + kx + ax)
        zs.append(zb + kz + az)
        ts.append(th_s)
        ax, az = rot(tf, rb.cx_foot, rb.cz_foot)
        xs.append(xf + ax)
        zs.append(zf + az)
        ts.append(tf + 0.0 * xf)
        knees.append(knee)
    return np.array(xs), np.array(zs), np.array(ts), tuple(knees)


def cog(rb: Robot, x, z):
    """Whole-body CoG of link CoMs (7, ...)."""
    m = rb.masses.reshape((7,) + (1,) * (np.ndim(x) - 1))
    M = rb.m_total
    return (m * x).sum(axis=0) / M, (m * z).sum(axis=0) / M


def pseudo_angular_momentum(rb: Robot, x, th, x_cog, C_full):
    """Left side of Takenaka (23): sum_j C_j m_j (x_j - x_cog) + sum_j I_j theta_j,
    with C_j = (z_j - z_cog) fixed at its upright value."""
    sh = (7,) + (1,) * (np.ndim(x) - 1)
    m, I, C = rb.masses.reshape(sh), rb.inertias.reshape(sh), np.asarray(C_full).reshape(sh)
    return (C * m * (x - x_cog)).sum(axis=0) + (I * th).sum(axis=0)


def stand(rb: Robot):
    """The reference upright posture: feet together under the hip, flat; body upright."""
    return (0.0, rb.z_stand, 0.0), (0.0, rb.sole, 0.0), (0.0, rb.sole, 0.0)


def simple_model_constants(rb: Robot, eps: float = 1e-6) -> dict:
    """m_pend, m_foot (each foot point mass), C_wheel, I_wheel, x_offset, z_offset (Takenaka Sec. 2.1, 3.2).

    m_pend / m_total = d x_cog / d x_body at the upright posture (body translated, feet fixed);
    C_wheel: body shift per tilt keeping the whole CoG, (7);
    I_wheel: ground-reaction moment per body-tilt acceleration of that CoG-keeping tilt, (6)
             (static posture: M = sum_j m_j (z_j a_x,j - x_j a_z,j) + I_j theta_j'', with the CoG fixed);
    x_offset, z_offset: body frame minus the pendulum mass position at the upright posture, (2).
    """
    body, f0, f1 = stand(rb)

    def cg(b):
        x, z, _, _ = links(rb, b, f0, f1)
        return cog(rb, x, z)

    xb, zb, tb = body
    dxc_dx = (cg((xb + eps, zb, tb))[0] - cg((xb - eps, zb, tb))[0]) / (2 * eps)
    dxc_dth = (cg((xb, zb, tb + eps))[0] - cg((xb, zb, tb - eps))[0]) / (2 * eps)
    C_wheel = -dxc_dth / dxc_dx
    x0, z0, t0, _ = links(rb, body, f0, f1)
    xp, zp, tp, _ = links(rb, (xb + C_wheel * eps, zb, tb + eps), f0, f1)
    xm, zm, tm, _ = links(rb, (xb - C_wheel * eps, zb, tb - eps), f0, f1)
    Jx, Jz, Jt = (xp - xm) / (2 * eps), (zp - zm) / (2 * eps), (tp - tm) / (2 * eps)
    m, I = rb.masses, rb.inertias
    I_wheel = float(np.sum(m * (z0 * Jx - x0 * Jz) + I * Jt))
    m_total = rb.m_total
    m_pend = m_total * dxc_dx
    m_foot_pt = 0.5 * (m_total - m_pend)
    xc, zc = cog(rb, x0, z0)
    # pendulum mass position at the upright posture: simple-model CoG = full CoG, feet at the ankles
    x_pend = (m_total * xc - m_foot_pt * (f0[0] + f1[0])) / m_pend
    z_pend = (m_total * zc - m_foot_pt * (f0[1] + f1[1])) / m_pend
    return dict(m_total=m_total, m_pend=float(m_pend), m_foot=float(m_foot_pt), C_wheel=float(C_wheel),
                I_wheel=I_wheel, x_offset=float(xb - x_pend), z_offset=float(zb - z_pend),
                x_cog_stand=float(xc), z_cog_stand=float(zc), C_full=(z0 - zc).tolist())

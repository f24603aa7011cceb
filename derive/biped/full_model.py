"""The seven-link biped full model (Takenaka Sec. 2, 4.5, Appendix A) on the generic planar path.

The robot is params/biped_full.toml; derive/mechanics/planar.py derives its
kinematics and dynamics.  This module adds what the biped loop needs by name:

* analytic leg inverse kinematics from the body pose and a foot pose
  (knee bending forward), with a status;
* link CoM positions, the whole-body CoM (CoG);
* the ground reaction of the whole robot from q, q', q'' (Newton-Euler) and
  from three consecutive poses by backward differences over the control
  period (Takenaka Sec. 4.5: the full model is evaluated on the gait);
* the full model's side of the pseudo angular momentum, Takenaka Appendix A (23);
* the simple-model constants of Takenaka Sec. 2.1 (m_pend, I_wheel, m_sup,
  m_swg, m_total, h, C_wheel, x_offset), computed from the full model.

Conventions (fixed with the gait generator, /work/coord/HELPERS.md): world x
forward, z up; pitch > 0 leans forward; body pose (x_b, z_b, theta_b) of the
torso frame at the hip axis; foot pose (x_f, z_f, theta_f) of the ankle point
and the foot pitch, theta_f = 0 a flat sole 0.07 m below the ankle;
q = (x_b, z_b, theta_b, hip_0, knee_0, ankle_0, hip_1, knee_1, ankle_1),
joint angles relative, knee > 0 bent forward.  Ground reaction: F_x forward,
F_z up, M about the floor point P pitch-forward positive, M = (z - z_P) F_x -
(x - x_P) F_z for a force F at (x, z) -- the sign of M_pend in Takenaka (3)
and of M_full in runtime_c/biped/biped_comp.h.

Python API (numpy, SI units; the gait generator uses it): see :class:`FullModel`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import sympy as sp

from ..mechanics import description, planar
from ..params import ParamError

ROOT = Path(__file__).resolve().parents[2]
DESCRIPTION = ROOT / "params" / "biped_full.toml"
LEGS = (0, 1)
LINKS = ("torso", "thigh_0", "shank_0", "foot_0", "thigh_1", "shank_1", "foot_1")
IK_OK, IK_STRETCHED, IK_OUT_OF_REACH = 0, 1, 2
# Below this knee angle [rad] the IK reports "stretched": there the knee angle's
# sensitivity to the hip-ankle distance, D / (L1 L2 sin knee), exceeds ~2000 1/m.
KNEE_MIN = 1e-3


def leg_lengths(desc) -> tuple[float, float]:
    return desc.body("thigh_0").length, desc.body("shank_0").length


def leg_ik_exprs(body, foot, L1, L2, fn=None):
    """Takenaka's geometric mapping needs leg joints from body and foot poses: analytic IK.

    body = (x_b, z_b, theta_b), foot = (x_f, z_f, theta_f) of the ankle.  Returns
    (hip, knee, ankle, cos_knee) with cos_knee unclamped (status: |cos_knee| > 1 is
    out of reach).  The knee from atan2 of (sin, cos) * 2 L1 L2 keeps full accuracy near
    the stretched knee; out of reach the leg is stretched towards the foot (knee 0).
    ``fn`` supplies (atan2, sqrt, max, min) (SymPy by default)."""
    atan2, sqrt, fmax, fmin = fn or (sp.atan2, sp.sqrt, sp.Max, sp.Min)
    dx, dz = foot[0] - body[0], foot[1] - body[1]
    D2 = dx * dx + dz * dz
    c2 = D2 - L1 * L1 - L2 * L2                  # 2 L1 L2 cos(knee)
    s2 = sqrt(fmax(0, ((L1 + L2) ** 2 - D2)) * fmax(0, (D2 - (L1 - L2) ** 2)))  # 2 L1 L2 sin(knee)
    c2c = fmin(fmax(c2, -2 * L1 * L2), 2 * L1 * L2)
    knee = atan2(s2, c2c)
    alpha = atan2(-dx, -dz)                      # pitch of the hip-ankle line
    beta = atan2(L2 * s2, 2 * L1 * L1 * L2 + L2 * c2c)   # arg(L1 + L2 e^{i knee}), both scaled by 2 L1 L2
    th_thigh = alpha - beta
    hip = th_thigh - body[2]
    ankle = foot[2] - th_thigh - knee
    return hip, knee, ankle, c2 / (2 * L1 * L2)


def ik_status(cos_knee: float) -> int:
    if not (-1.0 <= cos_knee <= 1.0):
        return IK_OUT_OF_REACH
    return IK_STRETCHED if cos_knee > np.cos(KNEE_MIN) else IK_OK


@dataclass
class Symbolic:
    """Symbolic pieces shared by the numeric API and the C emitter."""
    pm: planar.PlanarModel
    L1: float
    L2: float
    link_coms: list          # [(x, z)] per LINKS
    link_pitch: list         # [theta] per LINKS
    cog: tuple
    feet: list               # [(x_f, z_f, theta_f)] per leg (ankle point, foot pitch)
    C_full: list             # C_j of (23): z_j - z_cog at the upright pose
    pseudo_L: sp.Expr        # Takenaka (23), full side
    xP: sp.Symbol
    zP: sp.Symbol
    ground: tuple            # (F_x, F_z, M_P) from q, q', q''


def symbolic(path: str = str(DESCRIPTION)) -> Symbolic:
    """The symbolic full model of the description at ``path`` (cached per file content)."""
    return _symbolic(str(path), Path(path).read_bytes())


@lru_cache(maxsize=4)
def _symbolic(path: str, content: bytes) -> Symbolic:
    desc = description.load(path)
    _require_biped(desc)
    pm = planar.model(desc)
    L1, L2 = leg_lengths(desc)
    coms = [pm.coms[b] for b in LINKS]
    pitch = [pm.frames[b][2] for b in LINKS]
    cog = pm.com()
    feet = [(pm.frames[f"foot_{i}"][0], pm.frames[f"foot_{i}"][1], pm.frames[f"foot_{i}"][2]) for i in LEGS]
    qref = dict(zip(pm.q, desc.q_reference()))
    zc_ref = float(cog[1].subs(qref))
    C_full = [float(c[1].subs(qref)) - zc_ref for c in coms]
    masses = [desc.body(b).mass for b in LINKS]
    inertias = [desc.body(b).inertia for b in LINKS]
    pseudo = sum(C * m * (c[0] - cog[0]) for C, m, c in zip(C_full, masses, coms)) + \
        sum(I * th for I, th in zip(inertias, pitch))
    xP, zP = sp.symbols("x_P z_P", real=True)
    ground = tuple(pm.subs_gravity(e) for e in pm.ground_reaction(xP, zP))
    return Symbolic(pm, L1, L2, coms, pitch, cog, feet, C_full, pseudo, xP, zP, ground)


def _require_biped(desc) -> None:
    """The parts the full model's API and constants name (LINKS, each foot's sole point): a
    ParamError naming the file and key instead of a KeyError deep in a derivation."""
    bodies = {b.name: b for b in desc.bodies}
    for name in LINKS:
        if name not in bodies:
            raise ParamError(f"{desc.path}: key 'body.{name}': missing; allowed: the seven-link biped's bodies "
                             + ", ".join(LINKS))
    for i in LEGS:
        if "sole" not in bodies[f"foot_{i}"].points:
            raise ParamError(f"{desc.path}: key 'body.foot_{i}.points.sole': missing; allowed: a point "
                             "[x, z] [m] in the foot's frame where the sole meets the floor below the ankle")


def backward_difference_ground(S: Symbolic, q0, q1, q2, dt, xP, zP):
    """Takenaka Sec. 4.5: ground reaction of the full model from the poses q(k-2), q(k-1), q(k)
    sampled every dt: link CoM and pitch accelerations by second backward differences,
    positions of pose k.  First order in dt (the difference is centred at k-1)."""
    g = S.pm.desc.gravity
    Fx = Fz = Mp = 0
    for b, c, th in zip(LINKS, S.link_coms, S.link_pitch):
        body = S.pm.desc.body(b)
        vals = [[e.subs(dict(zip(S.pm.q, qk))) for e in (c[0], c[1], th)] for qk in (q0, q1, q2)]
        ax, az, al = [(vals[2][i] - 2 * vals[1][i] + vals[0][i]) / dt ** 2 for i in range(3)]
        x, z = vals[2][0], vals[2][1]
        Fx += body.mass * ax
        Fz += body.mass * (az + g)
        Mp += body.mass * ((z - zP) * ax - (x - xP) * (az + g)) + body.inertia * al
    return Fx, Fz, Mp


def _body_foot_symbols():
    body = sp.symbols("x_b z_b theta_b", real=True)
    feet = [sp.symbols(f"x_f{i} z_f{i} theta_f{i}", real=True) for i in LEGS]
    return body, feet


def simple_constants(S: Symbolic) -> dict[str, float]:
    """Takenaka Sec. 2.1: the simple model's constants from the full model at the upright pose.

    With both feet held at their upright poses and the legs following by the IK:
    m_pend / m_total = d x_cog / d x_b (body shifted horizontally);
    m_sup = m_swg = (m_total - m_pend) / 2 (the rest, as the foot point masses at the ankles);
    C_wheel = d x_b / d theta_b and the matching d z_b / d theta_b keep the CoG put while the body tilts,
    I_wheel = d M / d theta_b'' along that motion = d L_cog / d theta_b' (Takenaka (6), (7));
    h = height above the sole of the pendulum mass, m_total z_cog = m_pend z_pend + m_sup z_sup + m_swg z_swg;
    x_offset = x_b - x_pend at the upright pose, (2)."""
    pm = S.pm
    desc = pm.desc
    qref = np.array(desc.q_reference())
    body, feet = _body_foot_symbols()
    subs_feet = {}
    foot_ref = []
    for i in LEGS:
        fr = [float(e.subs(dict(zip(pm.q, qref)))) for e in S.feet[i]]
        foot_ref.append(fr)
        subs_feet.update(dict(zip(feet[i], fr)))
    qb = list(body)
    for i in LEGS:
        hip, knee, ankle, _ = leg_ik_exprs(body, feet[i], S.L1, S.L2)
        qb += [hip, knee, ankle]
    qb = [e.subs(subs_feet) if hasattr(e, "subs") else e for e in qb]
    bref = {body[0]: qref[0], body[1]: qref[1], body[2]: qref[2]}
    # q(body pose) with the feet fixed; its Jacobian at the upright pose
    Jq = np.array([[float(sp.diff(e, b).subs(bref)) for b in body] for e in qb])
    # IK reproduces the reference (a check on the mapping; a mismatch is a bug, not a tolerance)
    q_back = np.array([float(e.subs(bref)) for e in qb])
    if np.max(np.abs(q_back - qref)) > 1e-12:
        raise AssertionError(f"IK does not reproduce the reference pose: {q_back - qref}")
    qs = dict(zip(pm.q, qref))
    Jc = np.array([[float(sp.diff(c, qi).subs(qs)) for qi in pm.q] for c in S.cog])   # 2 x 9
    Jcb = Jc @ Jq                                                                     # 2 x 3 (x_b, z_b, theta_b)
    m_total = pm.m_total
    m_pend = m_total * Jcb[0, 0]
    # tilt keeping the CoG: (dx_b, dz_b) from Jcb[:, :2] v = -Jcb[:, 2]
    v_xz = np.linalg.solve(Jcb[:, :2], -Jcb[:, 2])
    V = Jq @ np.array([v_xz[0], v_xz[1], 1.0])                                        # q' per theta_b'
    xc = float(S.cog[0].subs(qs))
    zc = float(S.cog[1].subs(qs))
    L = pm.angular_momentum(xc, zc)
    A = np.array([float(sp.diff(L, d).subs(qs)) for d in pm.dq])
    I_wheel = float(A @ V)
    m_foot = 0.5 * (m_total - m_pend)
    z_sole = min(float(pm.points[f"foot_{i}.sole"][1].subs(qs)) for i in LEGS)
    z_pend = (m_total * zc - m_foot * (foot_ref[0][1] + foot_ref[1][1])) / m_pend
    x_pend = (m_total * xc - m_foot * (foot_ref[0][0] + foot_ref[1][0])) / m_pend
    return {"m_total": m_total, "m_pend": m_pend, "m_pend_ratio": m_pend / m_total,
            "m_sup": m_foot, "m_swg": m_foot, "I_wheel": I_wheel, "C_wheel": float(v_xz[0]),
            "Z_wheel": float(v_xz[1]), "h": z_pend - z_sole, "x_offset": float(qref[0] - x_pend),
            "x_cog": xc, "z_cog": zc}


class FullModel:
    """Numeric API of the full model (numpy float64, SI units).

    q: (9,) in the order above; dq, ddq likewise; body = (x_b, z_b, theta_b);
    foot = (x_f, z_f, theta_f) of the ankle.

      cog(q) -> (x_cog, z_cog) [m]                           whole-body CoM
      link_coms(q) -> (7, 2) [m]                             CoM of torso, thigh_0, shank_0, foot_0, thigh_1, ...
      link_pitch(q) -> (7,) [rad]                            absolute pitch of the same links
      feet(q) -> (2, 3)                                      foot poses of leg 0 and leg 1
      points(q, name) -> (2,) [m]                            a named point, e.g. "foot_0.toe"
      leg_ik(body, foot) -> (hip, knee, ankle), status       IK_OK / IK_STRETCHED / IK_OUT_OF_REACH
      pose(body, foot0, foot1) -> q, (status0, status1)
      pseudo_angular_momentum(q) -> [kg m^2 rad]            Takenaka (23), full side (no C_st)
      ground_reaction(q, dq, ddq, x_P, z_P=0) -> (F_x, F_z, M_P) [N, N, N m]
      ground_reaction_bd(q0, q1, q2, dt, x_P, z_P=0)        the same from poses k-2, k-1, k (Sec. 4.5)
      M(q), h(q, dq), inverse_dynamics(q, dq, ddq), forward_dynamics(q, dq, u), energy(q, dq)
      constants: dict of simple_constants() (Takenaka Sec. 2.1); C_full: C_j of (23); q_ref
    """

    def __init__(self, path: str | Path = DESCRIPTION):
        S = symbolic(str(path))
        self.S = S
        pm = S.pm
        self.desc = pm.desc
        self.q_ref = np.array(self.desc.q_reference())
        self.C_full = np.array(S.C_full)
        self.L1, self.L2 = S.L1, S.L2
        Q = [pm.q]
        lam = lambda args, e: sp.lambdify(args, e, modules="numpy", cse=True)
        self._cog = lam(Q, list(S.cog))
        self._coms = lam(Q, [list(c) for c in S.link_coms])
        self._pitch = lam(Q, S.link_pitch)
        self._feet = lam(Q, [list(f) for f in S.feet])
        self._points = {k: lam(Q, list(v)) for k, v in pm.points.items()}
        self._pseudo = lam(Q, S.pseudo_L)
        self._ground = lam([pm.q, pm.dq, pm.ddq, S.xP, S.zP], list(S.ground))
        nm = planar.numeric(self.desc)
        self.M, self.h, self.energy = nm.M, nm.h, nm.energy
        self.inverse_dynamics, self.forward_dynamics = nm.inverse_dynamics, nm.forward_dynamics
        self.numeric = nm
        self.constants = simple_constants(S)
        self.masses = np.array([self.desc.body(b).mass for b in LINKS])
        self.inertias = np.array([self.desc.body(b).inertia for b in LINKS])

    def cog(self, q):
        return np.array(self._cog(list(q)), dtype=float)

    def link_coms(self, q):
        return np.array(self._coms(list(q)), dtype=float)

    def link_pitch(self, q):
        return np.array(self._pitch(list(q)), dtype=float)

    def feet(self, q):
        return np.array(self._feet(list(q)), dtype=float)

    def points(self, q, name):
        return np.array(self._points[name](list(q)), dtype=float)

    def pseudo_angular_momentum(self, q):
        return float(self._pseudo(list(q)))

    def leg_ik(self, body, foot):
        fn = (np.arctan2, np.sqrt, max, min)
        hip, knee, ankle, c = leg_ik_exprs([float(v) for v in body], [float(v) for v in foot],
                                           self.L1, self.L2, fn)
        return np.array([hip, knee, ankle]), ik_status(c)

    def pose(self, body, foot0, foot1):
        a0, s0 = self.leg_ik(body, foot0)
        a1, s1 = self.leg_ik(body, foot1)
        return np.concatenate([np.asarray(body, float), a0, a1]), (s0, s1)

    def ground_reaction(self, q, dq, ddq, x_P, z_P=0.0):
        return np.array(self._ground(list(q), list(dq), list(ddq), x_P, z_P), dtype=float)

    def ground_reaction_bd(self, q0, q1, q2, dt, x_P, z_P=0.0):
        """Takenaka Sec. 4.5 backward differences; q0 = q(k-2), q1 = q(k-1), q2 = q(k)."""
        c = [self.link_coms(qk) for qk in (q0, q1, q2)]
        th = [self.link_pitch(qk) for qk in (q0, q1, q2)]
        a = (c[2] - 2 * c[1] + c[0]) / dt ** 2
        al = (th[2] - 2 * th[1] + th[0]) / dt ** 2
        g = self.desc.gravity
        m = self.masses
        Fx = float(m @ a[:, 0])
        Fz = float(m @ (a[:, 1] + g))
        Mp = float(m @ ((c[2][:, 1] - z_P) * a[:, 0] - (c[2][:, 0] - x_P) * (a[:, 1] + g)) + self.inertias @ al)
        return np.array([Fx, Fz, Mp])


@lru_cache(maxsize=2)
def full_model(path: str = str(DESCRIPTION)) -> FullModel:
    """The full model of ``path`` (built once; ~10 s of SymPy for the default biped)."""
    return FullModel(path)

"""Independent numeric reference of planar multibody robots (numpy only; never imports derive/).

Reads a description file (the TOML of params/, e.g. params/biped_full.toml)
itself and computes everything from the link geometry by a different road
than the symbolic derivation: recursive propagation of pose, velocity and
acceleration along the tree (planar rigid-body kinematics, including the
Coriolis term of prismatic joints), Jacobians as the velocities of unit
coordinate rates, the mass matrix from the Jacobians, and inverse dynamics by
the principle of virtual work (d'Alembert): Q = sum_b J_b^T (m_b (a_b + g e_z),
I_b alpha_b) + rotors + damping.  The biped extras (leg IK by the law of
cosines and acos, backward-difference ground reaction, Takenaka (23)) are
written again from the same geometry.

Convention: pitch theta > 0 leans forward; a frame vector a is R(theta) a =
(cos th a_x + sin th a_z, -sin th a_x + cos th a_z) in the world; for a
rotation rate w a point r about the frame origin moves with w perp(r),
perp(r) = (r_z, -r_x).
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
BIPED_FULL = ROOT / "params" / "biped_full.toml"


def R(th, a):
    c, s = math.cos(th), math.sin(th)
    return np.array([c * a[0] + s * a[1], -s * a[0] + c * a[1]])


def perp(r):
    return np.array([r[1], -r[0]])


@dataclass
class State:
    p: np.ndarray
    th: float
    v: np.ndarray
    w: float
    a: np.ndarray
    al: float

    def moved(self, r):
        """The same rigid frame's point at offset r (world vector from the origin)."""
        return (self.p + r, self.v + self.w * perp(r), self.a + self.al * perp(r) - self.w ** 2 * r)


class Robot:
    def __init__(self, path: str | Path):
        with open(path, "rb") as f:
            data = tomllib.load(f)
        self.g = float(data["robot"]["gravity"])
        self.bodies = {}
        for b in data["body"]:
            pts = {k: np.array(v, float) for k, v in b.get("points", {}).items()}
            if "length" in b:
                pts["distal"] = np.array([0.0, -b["length"]])
            self.bodies[b["name"]] = dict(m=float(b["mass"]), c=np.array(b["com"], float), I=float(b["inertia"]),
                                          points=pts)
        self.joints = []
        self.coords = []
        for j in data["joint"]:
            types = j["type"] if isinstance(j["type"], list) else [j["type"]]
            qs = j["q"] if isinstance(j["q"], list) else [j["q"]]
            o = j.get("origin", [0.0, 0.0])
            o = self.bodies[j["parent"]]["points"][o] if isinstance(o, str) else np.array(o, float)
            damp = j.get("damping", [0.0] * len(types))
            damp = damp if isinstance(damp, list) else [damp]
            self.joints.append(dict(parent=j["parent"], child=j["child"], types=types, qs=qs, o=o,
                                    r=j.get("radius"), damp=damp, n=j.get("gear_ratio"),
                                    Ir=float(j.get("rotor_inertia", 0.0)), absolute=bool(j.get("absolute", False))))
            self.coords += qs
        self.n = len(self.coords)
        self.actuated = [self.coords.index(a["q"]) for a in data.get("actuator", [])]
        self.gain = []
        for a in data.get("actuator", []):
            j = next(j for j in self.joints if a["q"] in j["qs"])
            self.gain.append(float(j["n"] or 1.0))
        ref = data.get("reference", {})
        self.q_ref = np.array([float(ref.get(c, 0.0)) for c in self.coords])
        self.m_total = sum(b["m"] for b in self.bodies.values())

    # --- recursive kinematics -------------------------------------------------------
    def propagate(self, q, dq, ddq):
        """Body-frame states (pose, velocity, acceleration) of every body."""
        q, dq, ddq = (np.asarray(x, float) for x in (q, dq, ddq))
        z2 = np.zeros(2)
        states = {"world": State(z2, 0.0, z2, 0.0, z2, 0.0)}
        pending = list(self.joints)
        while pending:                       # parents before children, whatever the file order
            for j in list(pending):
                if j["parent"] not in states:
                    continue
                par = states[j["parent"]]
                p, v, a = par.moved(R(par.th, j["o"]))
                th, w, al = par.th, par.w, par.al
                for t, c in zip(j["types"], j["qs"]):
                    i = self.coords.index(c)
                    if t == "revolute" and j["absolute"]:     # q is the world pitch
                        th, w, al = q[i], dq[i], ddq[i]
                    elif t == "revolute":
                        th, w, al = th + q[i], w + dq[i], al + ddq[i]
                    elif t in ("prismatic_x", "prismatic_z"):
                        e = R(th, (1.0, 0.0) if t == "prismatic_x" else (0.0, 1.0))
                        d = q[i] * e
                        a = a + al * perp(d) - w ** 2 * d + 2 * w * dq[i] * perp(e) + ddq[i] * e
                        v = v + w * perp(d) + dq[i] * e
                        p = p + d
                    elif t == "wheel":
                        ex = np.array([1.0, 0.0])
                        p, v, a = p + j["r"] * q[i] * ex, v + j["r"] * dq[i] * ex, a + j["r"] * ddq[i] * ex
                        th, w, al = th + q[i], w + dq[i], al + ddq[i]
                states[j["child"]] = State(p, th, v, w, a, al)
                pending.remove(j)
        del states["world"]
        return states

    def com_states(self, q, dq=None, ddq=None):
        """{body: (p_c, v_c, a_c, theta, w, alpha)}."""
        z = np.zeros(self.n)
        st = self.propagate(q, z if dq is None else dq, z if ddq is None else ddq)
        out = {}
        for name, s in st.items():
            pc, vc, ac = s.moved(R(s.th, self.bodies[name]["c"]))
            out[name] = (pc, vc, ac, s.th, s.w, s.al)
        return out

    def point(self, q, name):
        body, pt = name.split(".")
        s = self.propagate(q, np.zeros(self.n), np.zeros(self.n))[body]
        return s.p + R(s.th, self.bodies[body]["points"][pt])

    def frames(self, q):
        st = self.propagate(q, np.zeros(self.n), np.zeros(self.n))
        return {k: np.array([s.p[0], s.p[1], s.th]) for k, s in st.items()}

    def jacobians(self, q):
        """{body: (Jc (2, n), Jth (n,))} as CoM velocities of unit coordinate rates."""
        cols = [self.com_states(q, np.eye(self.n)[k]) for k in range(self.n)]
        return {b: (np.array([c[b][1] for c in cols]).T, np.array([c[b][4] for c in cols])) for b in self.bodies}

    def relative(self, j, q):
        """A joint's relative angle/coordinate: its Jacobian row (n,). An absolute revolute
        joint's is e_i - (parent pitch Jacobian); any other joint's is e_i."""
        i = self.coords.index(j["qs"][0])
        e = np.eye(self.n)[i]
        if j["absolute"] and j["parent"] != "world":
            e = e - self.jacobians(q)[j["parent"]][1]
        return e

    # --- dynamics -----------------------------------------------------------------------
    def mass_matrix(self, q):
        M = np.zeros((self.n, self.n))
        for b, (Jc, Jt) in self.jacobians(q).items():
            M += self.bodies[b]["m"] * Jc.T @ Jc + self.bodies[b]["I"] * np.outer(Jt, Jt)
        for j in self.joints:
            if j["n"] is not None:
                e = self.relative(j, q)
                M += j["Ir"] * j["n"] ** 2 * np.outer(e, e)
        return M

    def inverse_dynamics(self, q, dq, ddq):
        """Q = sum J^T (m (a + g e_z), I alpha) + rotor + damping (virtual work)."""
        cs = self.com_states(q, dq, ddq)
        J = self.jacobians(q)
        Q = np.zeros(self.n)
        for b, (pc, vc, ac, th, w, al) in cs.items():
            Jc, Jt = J[b]
            Q += Jc.T @ (self.bodies[b]["m"] * (ac + np.array([0.0, self.g]))) + Jt * self.bodies[b]["I"] * al
        for j in self.joints:
            if j["absolute"]:
                e = self.relative(j, q)
                Q += e * (j["damp"][0] * (e @ dq))
            else:
                for c, cd in zip(j["qs"], j["damp"]):
                    i = self.coords.index(c)
                    Q[i] += cd * dq[i]
            if j["n"] is not None:
                e = self.relative(j, q)
                Q += e * (j["Ir"] * j["n"] ** 2 * (e @ ddq))   # the relative Jacobian is constant
        return Q

    def bias(self, q, dq):
        return self.inverse_dynamics(q, dq, np.zeros(self.n))

    def actuation(self, u, q=None):
        """B u: on the actuated coordinate, or on an absolute joint's relative angle (virtual work)."""
        Q = np.zeros(self.n)
        for i, k, u_k in zip(self.actuated, self.gain, u):
            j = next(j for j in self.joints if self.coords[i] in j["qs"])
            Q += k * u_k * (self.relative(j, self.q_ref if q is None else q) if j["absolute"] else np.eye(self.n)[i])
        return Q

    def forward_dynamics(self, q, dq, u=()):
        u = list(u) + [0.0] * (len(self.actuated) - len(u))
        return np.linalg.solve(self.mass_matrix(q), self.actuation(u, q) - self.bias(q, dq))

    def energy(self, q, dq):
        T = U = 0.0
        for b, (pc, vc, ac, th, w, al) in self.com_states(q, dq).items():
            T += 0.5 * (self.bodies[b]["m"] * vc @ vc + self.bodies[b]["I"] * w * w)
            U += self.bodies[b]["m"] * self.g * pc[1]
        for j in self.joints:
            if j["n"] is not None:
                T += 0.5 * j["Ir"] * j["n"] ** 2 * (self.relative(j, q) @ dq) ** 2
        return T, U

    def cog(self, q):
        cs = self.com_states(q)
        return sum(self.bodies[b]["m"] * cs[b][0] for b in cs) / self.m_total

    def momentum(self, q, dq, P):
        cs = self.com_states(q, dq)
        p = sum(self.bodies[b]["m"] * cs[b][1] for b in cs)
        L = sum(self.bodies[b]["m"] * ((cs[b][0][1] - P[1]) * cs[b][1][0] - (cs[b][0][0] - P[0]) * cs[b][1][1])
                + self.bodies[b]["I"] * cs[b][4] for b in cs)
        return np.array([p[0], p[1], L])

    def ground_reaction(self, q, dq, ddq, P):
        """(F_x, F_z, M_P) the floor exerts: rate of momentum minus gravity (Newton-Euler)."""
        F = np.zeros(2)
        M = 0.0
        for b, (pc, vc, ac, th, w, al) in self.com_states(q, dq, ddq).items():
            m = self.bodies[b]["m"]
            f = m * (ac + np.array([0.0, self.g]))
            F += f
            M += (pc[1] - P[1]) * f[0] - (pc[0] - P[0]) * f[1] + self.bodies[b]["I"] * al
        return np.array([F[0], F[1], M])


# --- the seven-link biped's extras -------------------------------------------------------
LINKS = ("torso", "thigh_0", "shank_0", "foot_0", "thigh_1", "shank_1", "foot_1")


def leg_ik(body, foot, L1, L2):
    """Law of cosines: knee = pi - acos((L1^2 + L2^2 - D^2)/(2 L1 L2)), bent forward;
    None if the foot is out of reach."""
    d = np.asarray(foot[:2], float) - np.asarray(body[:2], float)
    D = math.hypot(*d)
    cos_inner = (L1 ** 2 + L2 ** 2 - D ** 2) / (2 * L1 * L2)
    if not -1.0 <= cos_inner <= 1.0:
        return None
    knee = math.pi - math.acos(cos_inner)
    # thigh direction: the hip-ankle line turned back by the triangle's angle at the hip
    cos_hip = (L1 ** 2 + D ** 2 - L2 ** 2) / (2 * L1 * D)
    line = math.atan2(-d[0], -d[1])
    th_thigh = line - math.acos(max(-1.0, min(1.0, cos_hip)))
    return np.array([th_thigh - body[2], knee, foot[2] - th_thigh - knee])


def ground_reaction_bd(robot: Robot, q0, q1, q2, dt, P):
    """Takenaka Sec. 4.5: CoM/pitch accelerations by second backward differences."""
    c = [robot.com_states(qk) for qk in (q0, q1, q2)]
    F = np.zeros(2)
    M = 0.0
    for b in robot.bodies:
        m, I = robot.bodies[b]["m"], robot.bodies[b]["I"]
        a = (c[2][b][0] - 2 * c[1][b][0] + c[0][b][0]) / dt ** 2
        al = (c[2][b][3] - 2 * c[1][b][3] + c[0][b][3]) / dt ** 2
        f = m * (a + np.array([0.0, robot.g]))
        F += f
        M += (c[2][b][0][1] - P[1]) * f[0] - (c[2][b][0][0] - P[0]) * f[1] + I * al
    return np.array([F[0], F[1], M])


def pseudo_angular_momentum(robot: Robot, q):
    """Takenaka Appendix A (23), full side: sum C_j m_j (x_j - x_cog) + sum I_j theta_j,
    C_j = z_j - z_cog at the reference (upright) pose."""
    cr = robot.com_states(robot.q_ref)
    zc = robot.cog(robot.q_ref)[1]
    cs = robot.com_states(q)
    xc = robot.cog(q)[0]
    return sum((cr[b][0][1] - zc) * robot.bodies[b]["m"] * (cs[b][0][0] - xc) + robot.bodies[b]["I"] * cs[b][3]
               for b in LINKS)


def frame_jacobians(robot: Robot, q):
    """{body: (3, n)} rates (x', z', theta') of each body frame per unit coordinate rate."""
    cols = [robot.propagate(q, np.eye(robot.n)[k], np.zeros(robot.n)) for k in range(robot.n)]
    return {b: np.array([[c[b].v[0], c[b].v[1], c[b].w] for c in cols]).T for b in robot.bodies}


def simple_constants(robot: Robot):
    """Takenaka Sec. 2.1 at the reference (upright) pose, feet held: the legs' rates follow
    from the feet's frame Jacobians (J_foot q' = 0), the rest from the CoM Jacobians.
    m_pend = m_total d x_cog/d x_b; the CoG-keeping tilt (d x_b, d z_b) per d theta_b gives
    C_wheel and, as its angular momentum about the CoG per theta_b', I_wheel; h and x_offset
    from m_total c = m_pend p_pend + m_sup p_sup + m_swg p_swg with the foot masses at the ankles."""
    q = robot.q_ref
    Jf = frame_jacobians(robot, q)
    Jfeet = np.vstack([Jf["foot_0"], Jf["foot_1"]])          # 6 x 9
    legs = np.linalg.solve(Jfeet[:, 3:], -Jfeet[:, :3])       # 6 x 3: leg rates per body rate
    V = np.vstack([np.eye(3), legs])                          # 9 x 3
    J = robot.jacobians(q)
    Jcog = sum(robot.bodies[b]["m"] * J[b][0] for b in robot.bodies) / robot.m_total   # 2 x 9
    Jcb = Jcog @ V
    m_pend = robot.m_total * Jcb[0, 0]
    v = np.linalg.solve(Jcb[:, :2], -Jcb[:, 2])
    tilt = V @ np.array([v[0], v[1], 1.0])
    c = robot.cog(q)
    I_wheel = robot.momentum(q, tilt, c)[2]
    fr = robot.frames(q)
    feet = [fr["foot_0"], fr["foot_1"]]
    m_foot = 0.5 * (robot.m_total - m_pend)
    z_pend = (robot.m_total * c[1] - m_foot * (feet[0][1] + feet[1][1])) / m_pend
    x_pend = (robot.m_total * c[0] - m_foot * (feet[0][0] + feet[1][0])) / m_pend
    z_sole = robot.point(q, "foot_0.sole")[1]
    return {"m_total": robot.m_total, "m_pend": m_pend, "m_sup": m_foot, "m_swg": m_foot, "I_wheel": I_wheel,
            "C_wheel": v[0], "h": z_pend - z_sole, "x_offset": q[0] - x_pend}

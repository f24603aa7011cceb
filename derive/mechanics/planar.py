"""Planar multibody dynamics from a description (derive/mechanics/description.py).

Everything follows from the link geometry by SymPy, in one pass:

* forward kinematics: the pose (x, z, theta) of every body frame, its CoM and
  named points, as functions of the generalized coordinates q;
* the Lagrangian: kinetic energy T (bodies plus rotors as Kimura (7)),
  potential U, Rayleigh dissipation D;
* Euler-Lagrange, written in Kane's form (the same equations, cheaper to get):
  M(q) = sum_b m_b Jc_b^T Jc_b + I_b Jth_b^T Jth_b + n^2 I_rotor e e^T,
  h(q, q') = sum_b m_b Jc_b^T (Jc_b' q') + dU/dq + dD/dq'   (Coriolis, gravity, damping),
  so that  M q'' + h = B u  (B the actuator map);
* inverse dynamics Q = M q'' + h, forward dynamics q'' = M^-1 (B u - h),
  total energy T + U, the linearization A = df/dx, B = df/du of
  x' = f(x, u) = (q', q''), whole-body mass, CoM, linear momentum and angular
  momentum about a point, and -- for a floating base -- the ground reaction
  (the total force and moment the floor exerts) from Newton-Euler on the
  whole body:
      F_x = sum m_b x_b'',  F_z = sum m_b (z_b'' + g),
      M_P = sum m_b [(z_b - z_P) x_b'' - (x_b - x_P)(z_b'' + g)] + I_b theta_b''.
  M_P is about the floor point P = (x_P, z_P), positive in the pitch-forward
  sense (M = (z - z_P) F_x - (x - x_P) F_z for a force F at (x, z)), the sign
  of Takenaka's M_pend in (3): the floor's force at the ZMP p gives M = -F_z (p - x_P).

Why not sympy.physics.mechanics: in the plane every pose is three scalars and
every Jacobian is a plain derivative, so the mass matrix above is exact and
needs no frames, dyadics or vector algebra; LagrangesMethod/KanesMethod on the
9-DoF biped build much larger unsimplified expressions (mass matrix and
forcing entangled, minutes of SymPy) and give no whole-body ground reaction.
The derivation here is ~100 lines, takes a few seconds for the biped, and the
independent reference (verify/reference/planar.py) checks it numerically.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import sympy as sp

from .description import Description


def rotate(th, a):
    """A vector a = (a_x, a_z) of a frame of pitch th, in the world (pitch > 0 leans forward)."""
    c, s = sp.cos(th), sp.sin(th)
    return (c * a[0] + s * a[1], -s * a[0] + c * a[1])


@dataclass
class PlanarModel:
    desc: Description
    q: list            # generalized coordinates (symbols, description order)
    dq: list
    ddq: list
    u: list            # actuator inputs
    g: sp.Symbol       # gravity symbol (value desc.gravity)
    frames: dict       # body -> (x, z, theta) of the body frame
    coms: dict         # body -> (x, z) of the CoM
    points: dict       # "body.point" -> (x, z)
    M: sp.Matrix
    h_velocity: sp.Matrix  # Coriolis and centrifugal
    h_gravity: sp.Matrix
    h_damping: sp.Matrix
    B: sp.Matrix
    T: sp.Expr
    U: sp.Expr
    D: sp.Expr
    com_acc: dict      # body -> (x'', z'') in terms of q, q', q''
    theta_acc: dict    # body -> theta''
    mass: dict         # body -> mass (a number, or a symbol in run-time parameter mode)
    inertia: dict      # body -> pitch inertia
    params: list       # run-time parameter mode: [(symbol, value, unit, doc)], else []
    # the geometry as built (numbers, or the parameter symbols): joint -> origin (x, z) in the
    # parent frame and wheel radius (None), body -> CoM in its frame; for derive/mechanics/recursive.py
    origins: dict = None
    radii: dict = None
    com_offsets: dict = None
    M_rotor: sp.Matrix = None   # the rotors' part of M (Kimura (7)): M_rotor q'' adds to the bodies' Newton-Euler

    @property
    def n(self) -> int:
        return len(self.q)

    @property
    def h(self) -> sp.Matrix:
        return self.h_velocity + self.h_gravity + self.h_damping

    @property
    def runtime(self) -> bool:
        return bool(self.params)

    @property
    def gravity_subs(self) -> dict:
        """{g: value} when the parameters are folded in; nothing in run-time parameter mode."""
        return {} if self.runtime else {self.g: self.desc.gravity}

    def subs_gravity(self, e):
        return e.subs(self.gravity_subs) if hasattr(e, "subs") else e

    # --- whole body -----------------------------------------------------------------
    @property
    def m_total(self):
        return sum(self.mass[b.name] for b in self.desc.bodies)

    def com(self):
        """Whole-body CoM (x, z) [m]."""
        m = self.m_total
        xs = sum(self.mass[b.name] * self.coms[b.name][0] for b in self.desc.bodies) / m
        zs = sum(self.mass[b.name] * self.coms[b.name][1] for b in self.desc.bodies) / m
        return xs, zs

    def com_velocity(self, body):
        return tuple(sum(sp.diff(c, qi) * dqi for qi, dqi in zip(self.q, self.dq)) for c in self.coms[body])

    def theta_rate(self, body):
        return sum(sp.diff(self.frames[body][2], qi) * dqi for qi, dqi in zip(self.q, self.dq))

    def linear_momentum(self):
        """(p_x, p_z) [kg m/s]."""
        vs = [(self.mass[b.name], self.com_velocity(b.name)) for b in self.desc.bodies]
        return sum(m * v[0] for m, v in vs), sum(m * v[1] for m, v in vs)

    def angular_momentum(self, xP, zP):
        """Angular momentum about the fixed point (xP, zP) [kg m^2/s], pitch-forward positive
        (rotors excluded: Kimura (7) counts only their spin relative to the parent)."""
        L = 0
        for b in self.desc.bodies:
            x, z = self.coms[b.name]
            vx, vz = self.com_velocity(b.name)
            L += self.mass[b.name] * ((z - zP) * vx - (x - xP) * vz) + self.inertia[b.name] * self.theta_rate(b.name)
        return L

    def ground_reaction(self, xP, zP):
        """(F_x, F_z, M_P) the floor exerts, from q, q', q'' (Newton-Euler on the whole body)."""
        Fx = Fz = Mp = 0
        for b in self.desc.bodies:
            x, z = self.coms[b.name]
            ax, az = self.com_acc[b.name]
            m = self.mass[b.name]
            Fx += m * ax
            Fz += m * (az + self.g)
            Mp += m * ((z - zP) * ax - (x - xP) * (az + self.g)) + self.inertia[b.name] * self.theta_acc[b.name]
        return Fx, Fz, Mp

    def inverse_dynamics(self) -> sp.Matrix:
        """Generalized forces Q = M q'' + h [N m or N]."""
        return self.M * sp.Matrix(self.ddq) + self.h

    def energy(self):
        return self.T + self.U


def build(desc: Description, runtime: bool = False) -> PlanarModel:
    """Derive the model of ``desc`` (no simplify(): expressions stay as built; emitters CSE them).

    ``runtime``: every physical parameter becomes a symbol (recorded in ``params`` with its
    value, unit and meaning) instead of a number, for C that takes them at run time."""
    params = []

    def P(name, value, unit, doc):
        if not runtime:
            return value
        sym = sp.Symbol(name, real=True)
        params.append((sym, float(value), unit, doc))
        return sym
    q = sp.symbols(desc.coords, real=True)
    q = list(q) if isinstance(q, (list, tuple)) else [q]
    dq = [sp.Symbol(f"d{c}", real=True) for c in desc.coords]
    ddq = [sp.Symbol(f"dd{c}", real=True) for c in desc.coords]
    qmap = dict(zip(desc.coords, q))
    g = sp.Symbol("g", positive=True)
    if runtime:
        params.append((g, desc.gravity, "m/s^2", "gravity"))
    mass, inertia, com, pts = {}, {}, {}, {}
    for b in desc.bodies:
        mass[b.name] = P(f"{b.name}_mass", b.mass, "kg", f"mass of {b.name}")
        inertia[b.name] = P(f"{b.name}_inertia", b.inertia, "kg m^2", f"pitch inertia of {b.name} about its CoM")
        com[b.name] = (P(f"{b.name}_com_x", b.com[0], "m", f"CoM of {b.name}, x in its frame"),
                       P(f"{b.name}_com_z", b.com[1], "m", f"CoM of {b.name}, z in its frame"))
        pts[b.name] = {}
        for pn, pv in b.points.items():
            if not runtime:
                pts[b.name][pn] = pv
            elif pn == "distal" and b.length is not None:
                pts[b.name][pn] = (0, -P(f"{b.name}_length", b.length, "m", f"length of {b.name}"))
            else:
                pts[b.name][pn] = (P(f"{b.name}_{pn}_x", pv[0], "m", f"point {pn} of {b.name}, x"),
                                   P(f"{b.name}_{pn}_z", pv[1], "m", f"point {pn} of {b.name}, z"))

    frames = {"world": (sp.Integer(0), sp.Integer(0), sp.Integer(0))}
    origins, radii = {}, {}
    for j in desc.joints:
        x, z, th = frames[j.parent]
        if runtime and j.origin_point is not None:
            origin = pts[j.parent][j.origin_point]
        elif runtime:
            origin = (P(f"{j.name}_origin_x", j.origin[0], "m", f"joint {j.name} in its parent frame, x"),
                      P(f"{j.name}_origin_z", j.origin[1], "m", f"joint {j.name} in its parent frame, z"))
        else:
            origin = j.origin
        origins[j.name] = origin
        ox, oz = rotate(th, origin)
        x, z = x + ox, z + oz
        for t, c in zip(j.types, j.coords):
            qc = qmap[c]
            if t == "revolute":
                th = qc if j.absolute else th + qc
            elif t == "prismatic_x":
                dx, dz = rotate(th, (qc, 0))
                x, z = x + dx, z + dz
            elif t == "prismatic_z":
                dx, dz = rotate(th, (0, qc))
                x, z = x + dx, z + dz
            elif t == "wheel":      # rolling without slip on z = 0: travel r q, pitch q
                radii[j.name] = P(f"{j.name}_radius", j.radius, "m", f"wheel radius of {j.name}")
                x, th = x + radii[j.name] * qc, th + qc
        frames[j.child] = (x, z, th)
    del frames["world"]

    def at(body, a):
        x, z, th = frames[body]
        ax, az = rotate(th, a)
        return (x + ax, z + az)

    coms = {b.name: at(b.name, com[b.name]) for b in desc.bodies}
    points = {f"{b.name}.{p}": at(b.name, v) for b in desc.bodies for p, v in pts[b.name].items()}

    n = len(q)
    dqv = sp.Matrix(dq)
    M = sp.zeros(n, n)
    hv = sp.zeros(n, 1)
    hg = sp.zeros(n, 1)
    T = U = 0
    com_acc, theta_acc = {}, {}
    for b in desc.bodies:
        c = sp.Matrix(coms[b.name])
        Jc = c.jacobian(q)
        Jt = sp.Matrix([frames[b.name][2]]).jacobian(q)
        vc = Jc * dqv
        wt = (Jt * dqv)[0]
        bias_c = vc.jacobian(q) * dqv          # Jc' q'
        bias_t = (sp.Matrix([wt]).jacobian(q) * dqv)[0]
        mb, Ib = mass[b.name], inertia[b.name]
        M += mb * Jc.T * Jc + Ib * Jt.T * Jt
        hv += mb * Jc.T * bias_c + Ib * Jt.T * bias_t
        hg += mb * g * Jc[1, :].T
        T += sp.Rational(1, 2) * (mb * (vc.T * vc)[0] + Ib * wt ** 2)
        U += mb * g * c[1]
        acc = Jc * sp.Matrix(ddq) + bias_c
        com_acc[b.name] = (acc[0], acc[1])
        theta_acc[b.name] = (Jt * sp.Matrix(ddq))[0] + bias_t
    D = 0
    hd = sp.zeros(n, 1)
    M_rotor = sp.zeros(n, n)
    gear = {}
    # an absolute revolute joint's relative angle and its Jacobian (else the coordinate itself)
    rel_rate = {}
    for j in desc.joints:
        if j.absolute:
            i = desc.coords.index(j.coords[0])
            parent_pitch = frames[j.parent][2] if j.parent != "world" else 0
            J = sp.Matrix([q[i] - parent_pitch]).jacobian(q)
            rel_rate[j.coords[0]] = (J, (J * dqv)[0])
    for j in desc.joints:
        if j.absolute:
            i = desc.coords.index(j.coords[0])
            J, w = rel_rate[j.coords[0]]
            cd = j.damping[0]
            if runtime:
                cd = P(f"{j.name}_damping", cd, "N m s/rad", f"viscous damping of {j.name}")
            elif cd:
                cd = sp.Float(cd)
            if cd:
                D += sp.Rational(1, 2) * cd * w ** 2
                hd += cd * w * J.T
            if j.gear_ratio is not None:
                n_g = P(f"{j.name}_gear_ratio", j.gear_ratio, "-", f"transmission ratio of {j.name}") \
                    if runtime else sp.Float(j.gear_ratio)
                gear[j.coords[0]] = n_g
                Ir = (P(f"{j.name}_rotor_inertia", j.rotor_inertia, "kg m^2", f"rotor inertia of {j.name}, Kimura (7)")
                      if runtime else sp.Float(j.rotor_inertia)) * n_g ** 2
                M += Ir * J.T * J                                 # Kimura (7) on the relative angle
                M_rotor += Ir * J.T * J
                T += sp.Rational(1, 2) * Ir * w ** 2
            continue
        for k, (c, cd) in enumerate(zip(j.coords, j.damping)):
            i = desc.coords.index(c)
            if runtime:
                cd = P(f"{j.name}_damping" + (f"_{k}" if len(j.coords) > 1 else ""), cd,
                       "N m s/rad or N s/m", f"viscous damping of {c}")
            elif cd:
                cd = sp.Float(cd)
            D += sp.Rational(1, 2) * cd * dq[i] ** 2 if cd else 0
            hd[i] += cd * dq[i] if cd else 0
        if j.gear_ratio is not None and (j.rotor_inertia or runtime):
            i = desc.coords.index(j.coords[0])
            if runtime:
                gear[j.coords[0]] = P(f"{j.name}_gear_ratio", j.gear_ratio, "-", f"transmission ratio of {j.name}")
                Ir = P(f"{j.name}_rotor_inertia", j.rotor_inertia, "kg m^2",
                       f"rotor inertia of {j.name}, Kimura (7)") * gear[j.coords[0]] ** 2
            else:
                Ir = sp.Float(j.rotor_inertia) * sp.Float(j.gear_ratio) ** 2
            M[i, i] += Ir                                    # Kimura (7)
            M_rotor[i, i] += Ir
            T += sp.Rational(1, 2) * Ir * dq[i] ** 2
        elif j.gear_ratio is not None and runtime:
            gear[j.coords[0]] = P(f"{j.name}_gear_ratio", j.gear_ratio, "-", f"transmission ratio of {j.name}")
    u = [sp.Symbol(f"u_{a.name}", real=True) for a in desc.actuators]
    B = sp.zeros(n, len(u))
    for k, a in enumerate(desc.actuators):
        gain = gear.get(a.coord, 1) if runtime else sp.Float(a.gain)
        if a.coord in rel_rate:          # torque on the child about the joint: virtual work on the relative angle
            B[:, k] = gain * rel_rate[a.coord][0].T
        else:
            B[desc.coords.index(a.coord), k] = gain
    return PlanarModel(desc, q, dq, ddq, u, g, frames, coms, points, M, hv, hg, hd, B, T, U, D,
                       com_acc, theta_acc, mass, inertia, params, origins, radii, com, M_rotor)


_CACHE: dict = {}


def model(desc: Description, runtime: bool = False) -> PlanarModel:
    """The derived model of ``desc``, built once per description (and parameter mode)."""
    key = (repr(desc), runtime)
    if key not in _CACHE:
        _CACHE[key] = build(desc, runtime)
    return _CACHE[key]


@dataclass
class NumericModel:
    """Lambdified M, h, ID, FD, energy, linearization of a PlanarModel (numpy, SI units)."""
    pm: PlanarModel
    M: callable      # M(q) -> (n, n)
    h: callable      # h(q, dq) -> (n,)
    Bm: np.ndarray   # (n, nu)
    energy: callable  # (T + U)(q, dq)
    dID_dq: callable   # d(M ddq + h)/dq (q, dq, ddq) -> (n, n)
    dID_ddq: callable  # d h / d dq (q, dq) -> (n, n)
    dissipation: callable  # 2 D (q, dq) = power lost to damping

    def inverse_dynamics(self, q, dq, ddq):
        return self.M(q) @ np.asarray(ddq, float) + self.h(q, dq)

    def forward_dynamics(self, q, dq, u=None):
        u = np.zeros(self.Bm.shape[1]) if u is None else np.asarray(u, float)
        return np.linalg.solve(self.M(q), self.Bm @ u - self.h(q, dq))

    def linearization(self, q, dq, u=None):
        """A = df/dx, B = df/du of x = (q, q'), x' = (q', M^-1 (B u - h)), at (q, q', u)."""
        n = self.Bm.shape[0]
        ddq = self.forward_dynamics(q, dq, u)
        Minv = np.linalg.inv(self.M(q))
        A = np.zeros((2 * n, 2 * n))
        A[:n, n:] = np.eye(n)
        A[n:, :n] = -Minv @ self.dID_dq(q, dq, ddq)
        A[n:, n:] = -Minv @ self.dID_ddq(q, dq)
        Bl = np.zeros((2 * n, self.Bm.shape[1]))
        Bl[n:] = Minv @ self.Bm
        return A, Bl


def _lam(args, expr, shape=None):
    f = sp.lambdify(args, expr, modules="numpy", cse=True)
    if shape is None:
        return lambda *a: float(f(*a))
    return lambda *a: np.array(f(*a), dtype=float).reshape(shape)


_NUMERIC: dict = {}


def numeric(desc: Description) -> NumericModel:
    key = repr(desc)
    if key in _NUMERIC:
        return _NUMERIC[key]
    pm = model(desc)
    n = pm.n
    gv = {pm.g: desc.gravity}
    Q, DQ, DDQ = pm.q, pm.dq, pm.ddq
    fM = _lam([Q], pm.M, (n, n))
    h = pm.h.subs(gv)
    fh = _lam([Q, DQ], h, (n,))
    idexpr = (pm.M * sp.Matrix(DDQ) + h)
    nm = NumericModel(pm, fM, fh, np.array(pm.B.tolist(), dtype=float),
                      _lam([Q, DQ], pm.energy().subs(gv)),
                      _lam([Q, DQ, DDQ], idexpr.jacobian(Q), (n, n)),
                      _lam([Q, DQ], h.jacobian(DQ), (n, n)),
                      _lam([Q, DQ], 2 * pm.D))
    _NUMERIC[key] = nm
    return nm


def mass_matrix_numeric(desc: Description, q) -> np.ndarray:
    """M at q from the mass matrix alone (used by the description check)."""
    pm = model(desc)
    return np.array(sp.lambdify([pm.q], pm.M, modules="numpy")(list(q)), dtype=float).reshape(pm.n, pm.n)

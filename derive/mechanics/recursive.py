"""Recursive planar kinematics as named intermediates, parent to child (for the emitters).

planar.py gives every pose, CoM and acceleration as one expanded expression
of q, q', q'' (right for the Jacobians and the mass matrix).  Evaluated as
such, a link deep in the chain repeats the work of its parents: the CoM
acceleration of a foot is a sum over every joint above it.  Here the same
quantities are chained link by link, each one a named symbol defined from its
parent's (recursive forward kinematics, the forward pass of Newton-Euler):

  theta_b = theta_parent + q_j            (absolute pitch; = q_j for an absolute joint)
  w_b = w_parent + q_j',  alpha_b = alpha_parent + q_j''
  (c_b, s_b) = (cos theta_b, sin theta_b)
  r = R(theta) a = (c a_x + s a_z, -s a_x + c a_z)       a frame vector in the world
  p = p_o + r,  p'' = p_o'' + alpha (r_z, -r_x) - w^2 (r_x, r_z)
                                          (d r / d theta = (r_z, -r_x) in the pitch-forward sense)

A prismatic coordinate along a frame axis e adds q e to p and
q'' e + 2 q' w e_perp + q (alpha e_perp - w^2 e) to p''; a wheel rolling on z = 0
adds r q to x and r q'' to x''.  Two choices make the sums of the ground
reaction cheap: positions are taken relative to a point P from the root on (the
world origin sits at -P), and the root accelerates upward at g (the equivalence
principle), so every p'' already is p'' + g e_z.

Ground reaction from these (Newton-Euler on the whole body, as planar.py's):
  F_x = sum m x_c'',  F_z = sum m (z_c'' + g),
  M_P = sum m [(z_c - z_P)(x_c'') - (x_c - x_P)(z_c'' + g)] + I theta''.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp

from .planar import PlanarModel

ZERO = sp.Integer(0)
ONE = sp.Integer(1)


@dataclass
class Frame:
    """One body frame: pitch and its (cos, sin), rate, acceleration; origin position and acceleration."""
    th: sp.Expr
    c: sp.Expr
    s: sp.Expr
    w: sp.Expr
    al: sp.Expr
    pos: tuple
    acc: tuple

    def world(self, a):
        """A frame vector a = (a_x, a_z) in the world."""
        return (self.c * a[0] + self.s * a[1], -self.s * a[0] + self.c * a[1])


@dataclass
class Chain:
    """Named intermediates (symbol, expression), in dependency order, and every body's frame and CoM."""
    defs: list = field(default_factory=list)
    frames: dict = field(default_factory=dict)
    com_pos: dict = field(default_factory=dict)
    com_acc: dict = field(default_factory=dict)
    # coordinate -> ("prismatic", e) | ("revolute", p) | ("wheel", r, p): the world axis e it moves along,
    # or the point p it rotates about (a wheel also travels r per radian); for the backward pass
    axes: dict = field(default_factory=dict)

    def name(self, label: str, e):
        """A symbol for ``e`` (numbers and plain symbols stay as they are)."""
        e = sp.sympify(e)
        if e.is_Number or e.is_Symbol:
            return e
        s = sp.Symbol(f"_k_{label}", real=True)
        self.defs.append((s, e))
        return s


def _moved(ch: Chain, label: str, old, new):
    """``new`` named, unless it is ``old`` (a prismatic axis with no component here)."""
    new = sp.sympify(new)
    return old if new == old else ch.name(label, new)


def _point(ch: Chain, f: Frame, a, label: str):
    """Position and acceleration of the frame vector a of frame f, named."""
    rx, rz = f.world(a)
    rx, rz = ch.name(f"rx_{label}", rx), ch.name(f"rz_{label}", rz)
    pos = tuple(ch.name(f"{k}_{label}", p + r) for k, p, r in (("x", f.pos[0], rx), ("z", f.pos[1], rz)))
    w2 = f.w ** 2
    acc = (ch.name(f"ax_{label}", f.acc[0] + f.al * rz - w2 * rx),
           ch.name(f"az_{label}", f.acc[1] - f.al * rx - w2 * rz))
    return pos, acc


def chain(pm: PlanarModel, origin=(ZERO, ZERO), gravity: bool = True, root_relative: bool = False) -> Chain:
    """Recursive kinematics of ``pm`` with the world origin at ``origin`` (e.g. (-x_P, -z_P): positions
    relative to P) and, with ``gravity``, the world accelerating upward at g (accelerations + g e_z).
    ``root_relative``: positions from the root body's frame origin instead (for what does not depend
    on where the robot is: no cancellation of large moments far from the world origin)."""
    ch = Chain()
    g = pm.subs_gravity(pm.g) if gravity else ZERO
    world = Frame(ZERO, ONE, ZERO, ZERO, ZERO, tuple(sp.sympify(o) for o in origin), (ZERO, g))
    frames = {"world": world}
    qmap = dict(zip(pm.desc.coords, zip(pm.q, pm.dq, pm.ddq)))
    for j in pm.desc.joints:
        f = frames[j.parent]
        b = j.child
        if not all(sp.sympify(v).is_zero for v in pm.origins[j.name]):
            pos, acc = _point(ch, f, pm.origins[j.name], f"o_{b}")
        else:
            pos, acc = f.pos, f.acc
        th, c, s, w, al = f.th, f.c, f.s, f.w, f.al
        for t, coord in zip(j.types, j.coords):
            qc, dqc, ddqc = qmap[coord]
            if t in ("revolute", "wheel"):
                if t == "wheel":       # rolling without slip on z = 0 (a wheel on the world, as planar.py)
                    r = pm.radii[j.name]
                    pos = (ch.name(f"x_w_{b}", pos[0] + r * qc), pos[1])
                    acc = (ch.name(f"ax_w_{b}", acc[0] + r * ddqc), acc[1])
                    ch.axes[coord] = ("wheel", r, pos)
                else:
                    ch.axes[coord] = ("revolute", pos)
                if j.absolute:
                    th, w, al = qc, dqc, ddqc
                else:
                    th, w, al = (ch.name(f"{k}_{b}", v) for k, v in (("th", th + qc), ("w", w + dqc),
                                                                      ("al", al + ddqc)))
                c, s = ch.name(f"c_{b}", sp.cos(th)), ch.name(f"s_{b}", sp.sin(th))
            else:                      # prismatic along the current frame's x or z axis
                e = (c, -s) if t == "prismatic_x" else (s, c)
                ep = (e[1], -e[0])     # d e / d theta
                ch.axes[coord] = ("prismatic", e)
                pos = tuple(_moved(ch, f"{k}_{coord}", p, p + qc * ei) for k, p, ei in zip("xz", pos, e))
                acc = tuple(_moved(ch, f"a{k}_{coord}", a, a + ddqc * ei + 2 * dqc * w * epi + qc * (al * epi - w ** 2 * ei))
                            for k, a, ei, epi in zip("xz", acc, e, ep))
        if root_relative and j.parent == "world" and len(frames) == 1:
            for coord in j.coords:
                ax = ch.axes[coord]
                if ax[0] != "prismatic":
                    ch.axes[coord] = (*ax[:-1], (ax[-1][0] - pos[0], ax[-1][1] - pos[1]))
            pos = (ZERO, ZERO)
        frames[b] = Frame(th, c, s, w, al, pos, acc)
    del frames["world"]
    ch.frames = frames
    for bd in pm.desc.bodies:
        ch.com_pos[bd.name], ch.com_acc[bd.name] = _point(ch, frames[bd.name], pm.com_offsets[bd.name], bd.name)
    return ch


def ground_reaction(pm: PlanarModel, xP, zP):
    """(intermediates, (F_x, F_z, M_P)) of the ground reaction (same quantity as PlanarModel.ground_reaction)."""
    ch = chain(pm, origin=(-xP, -zP))
    Fx = Fz = Mp = 0
    for bd in pm.desc.bodies:
        x, z = ch.com_pos[bd.name]
        ax, az = ch.com_acc[bd.name]
        m = pm.mass[bd.name]
        Fx += m * ax
        Fz += m * az
        Mp += m * (z * ax - x * az) + pm.inertia[bd.name] * ch.frames[bd.name].al
    return ch.defs, (Fx, Fz, Mp)


def inverse_dynamics(pm: PlanarModel):
    """(intermediates, Q) with Q = M q'' + h, by recursive Newton-Euler (same quantity as
    PlanarModel.inverse_dynamics, gravity folded as there).

    Forward pass: the chain above, the root accelerating upward at g.  Backward pass, child to parent:
    the wrench (F_x, F_z, N) of a subtree, F = sum m c'' and N = sum m (z_c x_c'' - x_c z_c'') + I theta''
    about the world origin; a coordinate's generalized force is its virtual work, sum m c'' . dc/dq +
    I theta'' dtheta/dq over the subtree it moves:
      prismatic along e:      Q = e . F
      revolute about p:       Q = N - z_p F_x + x_p F_z
      wheel (travel r):       Q = r F_x + N - z_p F_x + x_p F_z
    A joint with an absolute pitch does not turn with its parent: its subtree passes up only its force,
    applied at the joint point (N -> z_p F_x - x_p F_z).  The rotors (Kimura (7): M_rotor q'') and the
    viscous damping h_damping are added as planar.py derives them.  Positions and moments are taken
    from the root body's frame origin (Q does not depend on the point; this one keeps N small)."""
    ch = chain(pm, root_relative=True)
    W = {}
    for bd in pm.desc.bodies:
        x, z = ch.com_pos[bd.name]
        ax, az = ch.com_acc[bd.name]
        m = pm.mass[bd.name]
        W[bd.name] = [m * ax, m * az, m * (z * ax - x * az) + pm.inertia[bd.name] * ch.frames[bd.name].al]
    Q = {}
    for j in reversed(pm.desc.joints):
        Fx, Fz, N = (ch.name(f"{k}_{j.child}", e) for k, e in zip(("Fx", "Fz", "N"), W[j.child]))
        for coord in j.coords:
            ax = ch.axes[coord]
            if ax[0] == "prismatic":
                Q[coord] = ax[1][0] * Fx + ax[1][1] * Fz
            else:
                p = ax[-1]
                Q[coord] = N - p[1] * Fx + p[0] * Fz + (ax[1] * Fx if ax[0] == "wheel" else 0)
        if j.parent == "world":
            continue
        if j.absolute:
            p = ch.axes[j.coords[0]][1]
            N = p[1] * Fx - p[0] * Fz
        W[j.parent] = [a + b for a, b in zip(W[j.parent], (Fx, Fz, N))]
    extra = pm.M_rotor * sp.Matrix(pm.ddq) + pm.subs_gravity(pm.h_damping)
    return ch.defs, [Q[c] + extra[i] for i, c in enumerate(pm.desc.coords)]


def used(defs, outputs):
    """The intermediates that ``outputs`` need (in their order): the mass matrix needs no rates."""
    need = set().union(*(sp.sympify(e).free_symbols for e in outputs))
    keep = []
    for s, e in reversed(defs):
        if s in need:
            keep.append((s, e))
            need |= e.free_symbols
    return keep[::-1]


def _cross(a, v):
    """a x' v = a_z v_x - a_x v_z: the pitch-forward moment of v applied at a."""
    return a[1] * v[0] - a[0] * v[1]


def mass_matrix(pm: PlanarModel):
    """(intermediates, M) with M the mass matrix of planar.py, by composite rigid bodies.

    Coordinate j moves the subtree S_j of its joint's child with the velocity field
    v_j(c) = t_j + w_j R90(c - p_j) per unit q_j' (t_j: the prismatic axis e, a wheel's (r, 0), else 0;
    w_j = 1 for a revolute or wheel about p_j, else 0; R90(a) = (a_z, -a_x)).  With the composite
    mass m, first moment C = sum m (c - p_j) and rotational inertia K = sum m |c - p_j|^2 + I of S_j
    about p_j (built child to parent, each link's |r|^2 a constant of its geometry):
      P_j = m t_j + w_j R90(C)                      (momentum per unit q_j')
      L_j(p) = C x' t_j + w_j K + (p_j - p) x' P_j  (angular momentum about p, a x' v = a_z v_x - a_x v_z)
      M_ij = t_i . P_j + w_i L_j(p_i)               (i above j; 0 on different branches)
    A joint with an absolute pitch does not turn with its parent: above it its subtree counts as a
    point mass at the joint, and a coordinate above sees it only translate (L_j(p_i) -> (p_k - p_i) x' P_j).
    The rotors' M_rotor (Kimura (7)) is added."""
    ch = chain(pm, gravity=False, root_relative=True)
    joints = list(pm.desc.joints)
    by_child = {j.child: j for j in joints}
    child_joints = {b.name: [j for j in joints if j.parent == b.name] for b in pm.desc.bodies}

    def sq(v):
        return sp.sympify(v[0]) ** 2 + sp.sympify(v[1]) ** 2

    comp = {}     # joint -> (m, C, K) of its child's subtree about the child frame origin
    for j in reversed(joints):
        b = j.child
        o = ch.frames[b].pos
        a = pm.com_offsets[b]
        r = ch.com_pos[b][0] - o[0], ch.com_pos[b][1] - o[1]
        m = pm.mass[b]
        C = [m * r[0], m * r[1]]
        K = m * (sp.sympify(a[0]) ** 2 + sp.sympify(a[1]) ** 2) + pm.inertia[b]
        for l in child_joints[b]:
            ml, Cl, Kl = comp[l.name]
            ol = ch.frames[l.child].pos
            d = (ol[0] - o[0], ol[1] - o[1])
            pure = all(t == "revolute" for t in l.types)
            d2 = sq(pm.origins[l.name]) if pure else sq(d)
            if l.absolute:                 # a point mass at the joint, seen from here
                C = [C[0] + ml * d[0], C[1] + ml * d[1]]
                K = K + ml * d2
            else:
                C = [C[0] + Cl[0] + ml * d[0], C[1] + Cl[1] + ml * d[1]]
                K = K + Kl + 2 * (d[0] * Cl[0] + d[1] * Cl[1]) + ml * d2
            m = m + ml
        m = ch.name(f"m_{b}", m)
        C = [ch.name(f"Cx_{b}", C[0]), ch.name(f"Cz_{b}", C[1])]
        K = ch.name(f"K_{b}", K)
        comp[j.name] = (m, C, K)

    # per coordinate: t, w, p, P, L(p_j), and the joints above it (for the ancestor test and the cuts)
    info = {}
    for j in joints:
        m, C, K = comp[j.name]
        o = ch.frames[j.child].pos
        for coord in j.coords:
            ax = ch.axes[coord]
            if ax[0] == "prismatic":
                t, w, p = ax[1], 0, o
            elif ax[0] == "wheel":
                t, w, p = (ax[1], ZERO), 1, ax[2]
            else:
                t, w, p = (ZERO, ZERO), 1, ax[1]
            s = (o[0] - p[0], o[1] - p[1])
            Cp = [C[0] + m * s[0], C[1] + m * s[1]]
            Kp = K + 2 * (s[0] * C[0] + s[1] * C[1]) + m * sq(s) if w else 0
            P = [ch.name(f"Px_{coord}", m * t[0] + w * Cp[1]), ch.name(f"Pz_{coord}", m * t[1] - w * Cp[0])]
            L = ch.name(f"L_{coord}", _cross(Cp, t) + w * Kp)
            info[coord] = (j, t, w, p, P, L)

    def path(j):
        """Joints from j up to the root, j first."""
        out = []
        while j is not None:
            out.append(j)
            j = by_child.get(j.parent)
        return out

    coords = pm.desc.coords
    n = len(coords)
    M = sp.zeros(n, n)
    for a in range(n):
        for bidx in range(n):
            ji, ti, wi, pi, _, _ = info[coords[a]]
            jj, tj, wj, pj, Pj, Lj = info[coords[bidx]]
            up = path(jj)
            if ji not in up:
                continue
            if ji is jj and jj.coords.index(coords[a]) > jj.coords.index(coords[bidx]):
                continue
            cut = [k for k in up[:up.index(ji)] if k.absolute]
            if cut:                        # the highest absolute joint between them: S_j only translates
                pk = ch.axes[cut[-1].coords[0]][1]
                Lip = _cross((pk[0] - pi[0], pk[1] - pi[1]), Pj)
            else:
                Lip = Lj + _cross((pj[0] - pi[0], pj[1] - pi[1]), Pj)
            M[a, bidx] = M[bidx, a] = ti[0] * Pj[0] + ti[1] * Pj[1] + wi * Lip
    M = M + pm.M_rotor
    return used(ch.defs, list(M)), M

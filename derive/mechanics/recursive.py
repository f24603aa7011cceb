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
reaction cheap: positions are taken from the root frame's origin o (the hip), and
the root accelerates upward at g (the equivalence principle), so every p'' already
is p'' + g e_z.

Ground reaction from these (Newton-Euler on the whole body, as planar.py's):
  F_x = sum m x_c'',  F_z = sum m (z_c'' + g),
  M_P = sum m [(z_c - z_o)(x_c'') - (x_c - x_o)(z_c'' + g)] + I theta''
        + (z_o - z_P) F_x - (x_o - x_P) F_z.
Derivatives of inverse dynamics (id_jacobians) in closed form from the same chain.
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
    vel: tuple = (ZERO, ZERO)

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
    com_vel: dict = field(default_factory=dict)
    # coordinate -> ("prismatic", e) | ("revolute", p) | ("wheel", r, p): the world axis e it moves along,
    # or the point p it rotates about (a wheel also travels r per radian); for the backward pass
    axes: dict = field(default_factory=dict)
    root_pos: tuple = (ZERO, ZERO)   # root_relative: where the root frame's origin is (from the origin)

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
    """Position, acceleration and velocity of the frame vector a of frame f, named (the emitters keep
    what a function uses: see used())."""
    rx, rz = f.world(a)
    rx, rz = ch.name(f"rx_{label}", rx), ch.name(f"rz_{label}", rz)
    pos = tuple(ch.name(f"{k}_{label}", p + r) for k, p, r in (("x", f.pos[0], rx), ("z", f.pos[1], rz)))
    w2 = f.w ** 2
    acc = (ch.name(f"ax_{label}", f.acc[0] + f.al * rz - w2 * rx),
           ch.name(f"az_{label}", f.acc[1] - f.al * rx - w2 * rz))
    vel = (ch.name(f"vx_{label}", f.vel[0] + f.w * rz), ch.name(f"vz_{label}", f.vel[1] - f.w * rx))
    return pos, acc, vel


def chain(pm: PlanarModel, origin=(ZERO, ZERO), gravity: bool = True, root_relative: bool = False) -> Chain:
    """Recursive kinematics of ``pm`` with the world origin at ``origin`` (e.g. (-x_P, -z_P): positions
    relative to P) and, with ``gravity``, the world accelerating upward at g (accelerations + g e_z).
    ``root_relative``: positions from the root body's frame origin instead (for what does not depend
    on where the robot is: no cancellation of large moments far from the world origin)."""
    ch = Chain()
    g = pm.subs_gravity(pm.g) if gravity else ZERO
    world = Frame(ZERO, ONE, ZERO, ZERO, ZERO, tuple(sp.sympify(o) for o in origin), (ZERO, g), (ZERO, ZERO))
    frames = {"world": world}
    qmap = dict(zip(pm.desc.coords, zip(pm.q, pm.dq, pm.ddq)))
    for j in pm.desc.joints:
        f = frames[j.parent]
        b = j.child
        if not all(sp.sympify(v).is_zero for v in pm.origins[j.name]):
            pos, acc, vel = _point(ch, f, pm.origins[j.name], f"o_{b}")
        else:
            pos, acc, vel = f.pos, f.acc, f.vel
        th, c, s, w, al = f.th, f.c, f.s, f.w, f.al
        for t, coord in zip(j.types, j.coords):
            qc, dqc, ddqc = qmap[coord]
            if t in ("revolute", "wheel"):
                if t == "wheel":       # rolling without slip on z = 0 (a wheel on the world, as planar.py)
                    r = pm.radii[j.name]
                    pos = (ch.name(f"x_w_{b}", pos[0] + r * qc), pos[1])
                    acc = (ch.name(f"ax_w_{b}", acc[0] + r * ddqc), acc[1])
                    vel = (ch.name(f"vx_w_{b}", vel[0] + r * dqc), vel[1])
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
                vel = tuple(_moved(ch, f"v{k}_{coord}", v, v + dqc * ei + qc * w * epi)
                            for k, v, ei, epi in zip("xz", vel, e, ep))
        if root_relative and j.parent == "world" and len(frames) == 1:
            for coord in j.coords:
                ax = ch.axes[coord]
                if ax[0] != "prismatic":
                    ch.axes[coord] = (*ax[:-1], (ax[-1][0] - pos[0], ax[-1][1] - pos[1]))
            ch.root_pos = pos
            pos = (ZERO, ZERO)
        frames[b] = Frame(th, c, s, w, al, pos, acc, vel)
    del frames["world"]
    ch.frames = frames
    for bd in pm.desc.bodies:
        ch.com_pos[bd.name], ch.com_acc[bd.name], ch.com_vel[bd.name] = _point(
            ch, frames[bd.name], pm.com_offsets[bd.name], bd.name)
    return ch


def ground_reaction(pm: PlanarModel, xP, zP):
    """(intermediates, (F_x, F_z, M_P)) of the ground reaction (same quantity as PlanarModel.ground_reaction).

    The moment is taken about the root frame's origin (the hip), with positions from it, and moved to P
    once: M_P = N_o + (o - P) x' F.  Summed about P instead, every link's z x'' - x z'' is a difference
    of products of the hip's height above P with accelerations near g, and one such rounding in float
    (times the torso's mass) was 1.7e-7 of the output at the bench's swing point; about the hip only
    the final move is at that scale (4.6e-8 there; the same statistics on random states)."""
    ch = chain(pm, origin=(-xP, -zP), root_relative=True)
    Fx = Fz = N = 0
    for bd in pm.desc.bodies:
        x, z = ch.com_pos[bd.name]
        ax, az = ch.com_acc[bd.name]
        m = pm.mass[bd.name]
        Fx += m * ax
        Fz += m * az
        N += m * (z * ax - x * az) + pm.inertia[bd.name] * ch.frames[bd.name].al
    Fx, Fz = ch.name("Fx", Fx), ch.name("Fz", Fz)
    Mp = N + ch.root_pos[1] * Fx - ch.root_pos[0] * Fz       # the moment about the root, moved to P once
    return used(ch.defs, [Fx, Fz, Mp]), (Fx, Fz, Mp)


def inverse_dynamics(pm: PlanarModel, relative_root: bool = False):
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
    from the root body's frame origin (Q does not depend on the point; this one keeps N small).

    ``relative_root``: the chain carries the accelerations relative to a root that translates along the
    world axes (a floating base, a cart: _root_translation), each CoM adds the root's (x'', z'' + g)
    once, and the root's own rows take e . (sum m c''_rel + m_total (x'', z'' + g)).  Carried through
    the chain, g + z'' is rounded at every link at its own scale and the F_z row sums these roundings
    times the masses; in float over 5000 states of the biped (mean / 99th percentile of the error
    relative to the largest |Q|) 6.3e-8 / 2.5e-7 -> 4.4e-8 / 2.2e-7, the expanded form's 4.4e-8 / 2.3e-7,
    at the same instructions (607 -> 602 double, 595 -> 602 float).  Not taken for the bias (q'' = 0):
    there it costs 414 -> 481 instructions (double) for 4.9e-8 -> 2.1e-8."""
    if relative_root:
        ch = chain(pm, gravity=False, root_relative=True)
        a0, slide = _root_translation(pm)
        ch.defs = [(s, e.xreplace(slide)) for s, e in ch.defs]
    else:
        ch = chain(pm, root_relative=True)
    W = {}
    Frel = [ZERO, ZERO]
    for bd in pm.desc.bodies:
        x, z = ch.com_pos[bd.name]
        ax, az = ch.com_acc[bd.name]
        m = pm.mass[bd.name]
        if relative_root:
            ax, az = (sp.sympify(a).xreplace(slide) for a in (ax, az))
            Frel = [Frel[0] + m * ax, Frel[1] + m * az]
            ax, az = ch.name(f"Ax_{bd.name}", ax + a0[0]), ch.name(f"Az_{bd.name}", az + a0[1])
        W[bd.name] = [m * ax, m * az, m * (z * ax - x * az) + pm.inertia[bd.name] * ch.frames[bd.name].al]
    Q = {}
    for j in reversed(pm.desc.joints):
        Fx, Fz, N = (ch.name(f"{k}_{j.child}", e) for k, e in zip(("Fx", "Fz", "N"), W[j.child]))
        for coord in j.coords:
            ax = ch.axes[coord]
            if ax[0] == "prismatic":
                if relative_root and j.parent == "world":
                    Q[coord] = sum(e * (f + pm.m_total * a) for e, f, a in zip(ax[1], Frel, a0))
                else:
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
    Q = [Q[c] + extra[i] for i, c in enumerate(pm.desc.coords)]
    return used(ch.defs, Q), Q


def _root_translation(pm: PlanarModel):
    """(a_0, slide): the acceleration (x'', z'' + g) of a root that only translates along the world axes
    before it turns (a floating base, a cart), and the substitution {its q'': 0} that leaves in a chain
    without gravity only the accelerations relative to it; (0, g) and {} for other roots (a wheel)."""
    a0, slide = [ZERO, pm.subs_gravity(pm.g)], {}
    roots = [j for j in pm.desc.joints if j.parent == "world"]
    if len(roots) == 1:
        for t, c in zip(roots[0].types, roots[0].coords):
            if not t.startswith("prismatic"):
                break
            dd = pm.ddq[pm.desc.coords.index(c)]
            slide[dd] = ZERO
            a0[0 if t == "prismatic_x" else 1] += dd
    return a0, slide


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


def kinematics(pm: PlanarModel, points: dict):
    """(intermediates, frames, coms, points, cog) from the chain: the pose (x, z, theta) of every body frame,
    every CoM, the named ``points`` {"body.point": frame vector} and the whole-body CoM."""
    ch = chain(pm, gravity=False)
    frames = [e for b in pm.desc.bodies for e in (*ch.frames[b.name].pos, ch.frames[b.name].th)]
    coms = [e for b in pm.desc.bodies for e in ch.com_pos[b.name]]
    pts = []
    for key, a in points.items():
        body = key.split(".")[0]
        pts += list(_point(ch, ch.frames[body], a, key.replace(".", "_"))[0])
    m = pm.m_total
    cog = [sum(pm.mass[b.name] * ch.com_pos[b.name][k] for b in pm.desc.bodies) / m for k in (0, 1)]
    return used(ch.defs, frames + coms + pts + cog), frames, coms, pts, cog


def energy(pm: PlanarModel):
    """(intermediates, (T, U)): T = sum (m |c'|^2 + I theta'^2) / 2 + q'^T M_rotor q' / 2 (Kimura (7)),
    U = sum m g z_c -- planar.py's T and U, from the chain's CoM velocities and rates."""
    ch = chain(pm, gravity=False)
    dq = sp.Matrix(pm.dq)
    T = sum(pm.mass[b.name] * (ch.com_vel[b.name][0] ** 2 + ch.com_vel[b.name][1] ** 2)
            + pm.inertia[b.name] * ch.frames[b.name].w ** 2 for b in pm.desc.bodies) / 2 \
        + (dq.T * pm.M_rotor * dq)[0] / 2
    U = pm.subs_gravity(pm.g) * sum(pm.mass[b.name] * ch.com_pos[b.name][1] for b in pm.desc.bodies)
    return used(ch.defs, [T, U]), (T, U)


def momentum(pm: PlanarModel, xP, zP):
    """(intermediates, (p_x, p_z, L_P)): sum m c', sum m (c - P) x c' + I theta' (planar.py's; rotors
    excluded as there), positions relative to P from the root on."""
    ch = chain(pm, origin=(-xP, -zP), gravity=False)
    px = sum(pm.mass[b.name] * ch.com_vel[b.name][0] for b in pm.desc.bodies)
    pz = sum(pm.mass[b.name] * ch.com_vel[b.name][1] for b in pm.desc.bodies)
    L = sum(pm.mass[b.name] * _cross(ch.com_pos[b.name], ch.com_vel[b.name])
            + pm.inertia[b.name] * ch.frames[b.name].w for b in pm.desc.bodies)
    return used(ch.defs, [px, pz, L]), (px, pz, L)


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1]


def _analytic(pm: PlanarModel) -> bool:
    """Whether id_jacobians' closed forms apply: revolute joints (relative, or on a non-turning parent) and
    prismatic ones along world axes (above every revolute: a floating base, a cart)."""
    for j in pm.desc.joints:
        turning = j.parent != "world" and not _world_fixed(pm, j.parent)
        for i, t in enumerate(j.types):
            if t == "wheel" or (t == "revolute" and (i != len(j.types) - 1 or (j.absolute and turning))):
                return False
            if t.startswith("prismatic") and (turning or "revolute" in j.types[:i]):
                return False
    return True


def _world_fixed(pm: PlanarModel, body: str) -> bool:
    """Whether ``body`` never turns: every joint from it to the world is prismatic."""
    by_child = {j.child: j for j in pm.desc.joints}
    while body != "world":
        j = by_child[body]
        if any(not t.startswith("prismatic") for t in j.types):
            return False
        body = j.parent
    return True


def id_jacobians(pm: PlanarModel):
    """(intermediates, Dq, Ddq): Dq = d(M q'' + h)/dq and Ddq = dh/dq' (= d(M q'' + h)/dq'), row-major,
    by the planar closed forms of the derivatives of recursive Newton-Euler (the analytic RNEA derivatives
    of Carpentier & Mansard 2018 in the plane).

    With Q_j = sum_{S_j} m (c - p_j) x' c'' + I theta''  (revolute j about p_j, a x' v = a_z v_x - a_x v_z)
    and Q_j = e_j . sum_{S_j} m c''  (prismatic j along the world axis e_j), c'' including g as in
    inverse_dynamics: a change dq_k of a revolute coordinate turns its subtree S_k rigidly about p_k,
    so c - p_k and c'' - p_k'' turn with it (the plane's rotations commute) and p_k'' does not;
    a change dq_k' adds 2 R90(c' - p_k') to every c'' of S_k (Coriolis; R90(a) = (a_z, -a_x)).
    As R90(a) x' b = -a . b and a x' R90(b) = a . b, every entry is a dot product of subtree sums:
      S_j in S_k:   dQ_j/dq_k = -C_j . a_k                    dQ_j/dq_k' = 2 (H_j - C_j . v_k)
      S_k in S_j:   dQ_j/dq_k = (p_k - p_j) . G_k - C_k . a_k  dQ_j/dq_k' = 2 (H_k - C_k . v_k + (p_k - p_j) . Pi_k)
      prismatic j:  dQ_j/dq_k = e_j . R90(G_k)                dQ_j/dq_k' = 2 e_j . R90(Pi_k)
    with, over S_k, C_k = sum m (c - p_k), G_k = sum m (c'' - a_k), H_k = sum m (c - p_k) . c',
    Pi_k = sum m (c' - v_k); a_k, v_k the acceleration and velocity of p_k; 0 between branches.  A
    prismatic coordinate translates its subtree and changes no acceleration: its columns are 0.  The
    rotors' M_rotor q'' and the damping are differentiated as planar.py derives them.  Other trees
    (a wheel, an absolute joint on a turning parent) are differentiated in forward mode instead."""
    if not _analytic(pm):
        return _id_jacobians_forward(pm)
    ch = chain(pm, root_relative=True)
    # velocities relative to the translating base: every entry has c' only as c' - v_k or Pi_k
    slide = {pm.dq[i]: ZERO for i, c in enumerate(pm.desc.coords) if ch.axes[c][0] == "prismatic"}
    ch.defs = [(s, e.xreplace(slide)) for s, e in ch.defs]
    joints = list(pm.desc.joints)
    kids = {b.name: [j for j in joints if j.parent == b.name] for b in pm.desc.bodies}

    def mul(m, x):
        return x if m == 1 else m * x

    known = {e: s for s, e in ch.defs}     # a frame vector the chain already named

    def vec(v):
        return tuple(known.get(sp.sympify(e), sp.sympify(e)) for e in v)

    def rel(f, r):
        """Acceleration and velocity of the frame vector r of frame f relative to f's origin."""
        w2 = f.w ** 2
        return (f.al * r[1] - w2 * r[0], -f.al * r[0] - w2 * r[1]), (f.w * r[1], -f.w * r[0])

    # sums of each body's subtree about its frame origin p (no cancellation of what the parents add:
    # gravity and the parents' motion drop out of G, the position from the root out of C):
    # m, C = sum m (c - p), G = sum m (c'' - p''), Pi = sum m (c' - p'), K = sum m (c - p) . (c' - p')
    sub = {}
    for j in reversed(joints):
        b = j.child
        f = ch.frames[b]
        m = pm.mass[b]
        r = vec(f.world(pm.com_offsets[b]))
        ra, rv = rel(f, r)
        C = [mul(m, r[0]), mul(m, r[1])]
        G = [mul(m, ra[0]), mul(m, ra[1])]
        Pi = [mul(m, rv[0]), mul(m, rv[1])]
        K = ZERO                             # r . R90(r) = 0
        for l in kids[b]:
            ml, Cl, Gl, Pil, Kl = sub[l.child]
            fl = ch.frames[l.child]
            if all(t == "revolute" for t in l.types):
                d = vec(f.world(pm.origins[l.name]))
                da, dv = rel(f, d)
            else:                            # a prismatic joint on a non-turning parent
                d = tuple(x - y for x, y in zip(fl.pos, f.pos))
                da = tuple(x - y for x, y in zip(fl.acc, f.acc))
                dv = tuple(x - y for x, y in zip(fl.vel, f.vel))
            C = [C[i] + Cl[i] + mul(ml, d[i]) for i in (0, 1)]
            G = [G[i] + Gl[i] + mul(ml, da[i]) for i in (0, 1)]
            Pi = [Pi[i] + Pil[i] + mul(ml, dv[i]) for i in (0, 1)]
            K = K + Kl + _dot(Cl, dv) + _dot(d, Pil) + mul(ml, _dot(d, dv))
            m = m + ml
        sub[b] = [m, [ch.name(f"Cx_{b}", C[0]), ch.name(f"Cz_{b}", C[1])],
                  [ch.name(f"Gx_{b}", G[0]), ch.name(f"Gz_{b}", G[1])],
                  [ch.name(f"Pix_{b}", Pi[0]), ch.name(f"Piz_{b}", Pi[1])], ch.name(f"K_{b}", K)]
    by_child = {j.child: j for j in joints}

    def below(b, top):
        """Whether body b is in the subtree of body top."""
        while b != "world":
            if b == top:
                return True
            b = by_child[b].parent
        return False

    rev = {}       # revolute coordinate -> its body, pivot p and the sums of its subtree (docstring)
    for j in joints:
        coord, b = j.coords[-1], j.child
        if j.types[-1] != "revolute":
            continue
        f = ch.frames[b]
        p, a_k = f.pos, f.acc
        v_k = [sp.sympify(e).xreplace(slide) for e in f.vel]
        m, C, G, Pi, K = sub[b]
        Pi2 = [ch.name(f"Pi2x_{coord}", 2 * Pi[0]), ch.name(f"Pi2z_{coord}", 2 * Pi[1])]
        K2 = ch.name(f"K2_{coord}", 2 * K)
        v2 = [ch.name(f"v2x_{coord}", 2 * v_k[0]), ch.name(f"v2z_{coord}", 2 * v_k[1])]
        kappa = ch.name(f"kappa_{coord}", K2 + _dot(C, v2))             # 2 sum m (c - p) . c'
        beta = ch.name(f"beta_{coord}", _dot(p, G) - _dot(C, a_k))      # dQ_j/dq_k = beta - p_j . G
        gamma = ch.name(f"gamma_{coord}", K2 + _dot(p, Pi2))             # dQ_j/dq_k' = gamma - p_j . Pi2
        rev[coord] = dict(body=b, p=p, C=C, G=G, Pi2=Pi2, H2=kappa, a=a_k, v2=v2, beta=beta, gamma=gamma)
    n = pm.n
    coords = pm.desc.coords
    Dq = [[ZERO] * n for _ in range(n)]
    Ddq = [[ZERO] * n for _ in range(n)]
    where = {c: (j, i) for j in joints for i, c in enumerate(j.coords)}
    for r, cj in enumerate(coords):
        for col, ck in enumerate(coords):
            if ck not in rev:
                continue                    # a translation: no acceleration changes
            k = rev[ck]
            jt, i = where[cj]
            bj, bk = jt.child, k["body"]
            if cj in rev:
                jj = rev[cj]
                if below(bj, bk):           # S_j in S_k
                    Dq[r][col] = -_dot(jj["C"], k["a"])
                    Ddq[r][col] = jj["H2"] - _dot(jj["C"], k["v2"])
                elif below(bk, bj):         # S_k inside S_j
                    Dq[r][col] = k["beta"] - _dot(jj["p"], k["G"])
                    Ddq[r][col] = k["gamma"] - _dot(jj["p"], k["Pi2"])
            elif below(bk, bj):             # prismatic j above revolute k: e_j . R90(.)
                x = jt.types[i] == "prismatic_x"
                Dq[r][col] = k["G"][1] if x else -k["G"][0]
                Ddq[r][col] = k["Pi2"][1] if x else -k["Pi2"][0]
    extra = pm.M_rotor * sp.Matrix(pm.ddq) + pm.subs_gravity(pm.h_damping)
    Dq = [Dq[i][c] + sp.diff(extra[i], pm.q[c]) for i in range(n) for c in range(n)]
    Ddq = [Ddq[i][c] + sp.diff(extra[i], pm.dq[c]) for i in range(n) for c in range(n)]
    return used(ch.defs, Dq + Ddq), Dq, Ddq


def _id_jacobians_forward(pm: PlanarModel):
    """id_jacobians for any tree (wheels, absolute joints, prismatic joints in a turning frame): forward-mode
    differentiation of inverse_dynamics' intermediates, link by link; each intermediate's derivative
    along q_k or q_k' is named once, from its operands' (zero where q_k does not reach)."""
    defs, Q = inverse_dynamics(pm)
    trig = {e: s for s, e in defs if isinstance(e, (sp.cos, sp.sin))}
    vars_ = list(pm.q) + list(pm.dq)
    D = {}
    out = list(defs)               # then the derivatives (d cos needs the sin defined after it)
    seen = {}

    def deriv(e, v):
        tot = ZERO
        for f in sorted(e.free_symbols, key=str):
            df = ONE if f == v else D.get((f, v), ZERO)
            if df != 0:
                tot += sp.diff(e, f).xreplace(trig) * df
        return tot

    for s, e in defs:
        for v in vars_:
            d = deriv(e, v)
            if d != 0:
                if not (d.is_Number or d.is_Symbol):
                    if d in seen:
                        d = seen[d]
                    else:
                        sym = sp.Symbol(f"_d{v}{s}", real=True)
                        out.append((sym, d))
                        seen[d] = d = sym
                D[(s, v)] = d
    n = pm.n
    J = [[deriv(sp.sympify(o), v) for v in vars_] for o in Q]
    Dq = [J[i][k] for i in range(n) for k in range(n)]
    Ddq = [J[i][n + k] for i in range(n) for k in range(n)]
    return used(out, Dq + Ddq), Dq, Ddq

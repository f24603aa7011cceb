"""WIP dynamics of Kimura et al. Sec. 2-3, by two roads.

Nothing here is typed from the equations of motion.

* The emitted road (what derive/wip/emit.py prints as C): the robot
  description of params/wip.toml through the generic planar path
  (derive/mechanics/planar.py) gives M(q), h(q, q'), B of M q'' + h = B u;
  :func:`general_form` renames them to Kimura's symbols, (20) is that M, h,
  (19) and (21) follow by eliminating tau_w, and the forward dynamics,
  generalized forces and total energy come from the same M, h, T, U.
* The paper's road: the Lagrangian (1)-(11) by Euler-Lagrange (12), giving
  (13)-(14) (:func:`lagrangian`, :func:`euler_lagrange`); verify/tests checks
  it against the equations printed in the paper and against the emitted road.

Coordinates q = (psi, theta_w): psi body inclination (positive leans
forward), theta_w absolute wheel angle, x_c = r_w theta_w.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import sympy as sp

ROOT = Path(__file__).resolve().parents[2]

t = sp.Symbol("t", real=True)

# Table 2 parameters, as symbols; wip_params folds numbers in later.
M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g = sp.symbols(
    "M_g m_w l_g r_w I_yy I_wa I_ra gamma c_w g", positive=True)
PARAMETERS = (M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g)

# State and input as plain symbols (what the emitted functions take).
psi, theta_w = sp.symbols("psi theta_w", real=True)
dpsi, dtheta_w = sp.symbols("dpsi dtheta_w", real=True)
ddpsi, ddtheta_w = sp.symbols("ddpsi ddtheta_w", real=True)
tau_w = sp.Symbol("tau_w", real=True)
q = sp.Matrix([psi, theta_w])
dq = sp.Matrix([dpsi, dtheta_w])
ddq = sp.Matrix([ddpsi, ddtheta_w])

# Kimura (19)-(20) shorthands.
alpha = (M_g + m_w) * r_w**2 + I_wa
beta = M_g * r_w * l_g
delta = I_ra * gamma**2
epsilon = M_g * l_g**2 + I_yy
k_2 = M_g * g * l_g


def body_transform(psi_t, x_c):
    """Kimura (1): homogeneous transform world -> body frame."""
    c, s = sp.cos(psi_t), sp.sin(psi_t)
    return sp.Matrix([[c, 0, s, x_c], [0, 1, 0, 0], [-s, 0, c, r_w], [0, 0, 0, 1]])


@dataclass(frozen=True)
class Lagrangian:
    T_g: sp.Expr   # (8)
    T_w: sp.Expr   # (9) = (5) + (6) + (7)
    U_g: sp.Expr   # (10)
    D: sp.Expr     # (11)

    @property
    def L(self):
        return self.T_g + self.T_w - self.U_g


def _time_functions():
    psi_f = sp.Function("psi")(t)
    theta_f = sp.Function("theta_w")(t)
    return psi_f, theta_f


def _to_symbols(expr, psi_f, theta_f):
    """Replace psi(t), theta_w(t) and their derivatives by plain symbols."""
    subs = {
        psi_f.diff(t, 2): ddpsi, theta_f.diff(t, 2): ddtheta_w,
        psi_f.diff(t): dpsi, theta_f.diff(t): dtheta_w,
        psi_f: psi, theta_f: theta_w,
    }
    return expr.subs(subs)


def _lagrangian_t():
    """Kimura (1)-(11) with psi, theta_w as functions of time."""
    psi_f, theta_f = _time_functions()
    x_c = r_w * theta_f
    P_g = (body_transform(psi_f, x_c) * sp.Matrix([0, 0, l_g, 1]))[:3, :]   # (2)
    V_g = P_g.diff(t)                                                      # (3)
    Omega_g = sp.Matrix([0, psi_f.diff(t), 0])                             # (4)
    I_g = sp.diag(0, I_yy, 0)       # only the pitch inertia matters in the plane
    E_TM = sp.Rational(1, 2) * m_w * r_w**2 * theta_f.diff(t)**2            # (5)
    E_RA = sp.Rational(1, 2) * I_wa * theta_f.diff(t)**2                    # (6)
    E_RR = sp.Rational(1, 2) * I_ra * gamma**2 * (theta_f.diff(t) - psi_f.diff(t))**2  # (7)
    T_g = sp.Rational(1, 2) * M_g * (V_g.T * V_g)[0] + sp.Rational(1, 2) * (Omega_g.T * I_g * Omega_g)[0]  # (8)
    T_w = E_TM + E_RA + E_RR                                               # (9)
    U_g = M_g * g * P_g[2] - M_g * g * r_w   # (10): height of CoG above the axle
    D = sp.Rational(1, 2) * c_w * (theta_f.diff(t) - psi_f.diff(t))**2      # (11)
    return Lagrangian(T_g, T_w, U_g, D), psi_f, theta_f


@lru_cache(maxsize=None)
def lagrangian() -> Lagrangian:
    """Kimura (5)-(11) in plain symbols (psi, theta_w, dpsi, dtheta_w)."""
    lag, psi_f, theta_f = _lagrangian_t()
    return Lagrangian(*(sp.simplify(_to_symbols(e, psi_f, theta_f)) for e in
                        (lag.T_g, lag.T_w, lag.U_g, lag.D)))


@lru_cache(maxsize=None)
def euler_lagrange() -> sp.Matrix:
    """Kimura (12): d/dt dL/dq' - dL/dq + dD/dq' for q = (psi, theta_w).

    Equals the generalized forces Q = (-tau_w, tau_w) (the motor acts between
    body and wheel); the two rows are Kimura (13) and (14).
    """
    lag, psi_f, theta_f = _lagrangian_t()
    rows = []
    for qi in (psi_f, theta_f):
        dqi = qi.diff(t)
        row = (lag.L.diff(dqi).diff(t) - lag.L.diff(qi) + lag.D.diff(dqi))
        rows.append(sp.expand(sp.simplify(_to_symbols(row, psi_f, theta_f))))
    return sp.Matrix(rows)


GENERALIZED_FORCE = sp.Matrix([-tau_w, tau_w])


@lru_cache(maxsize=None)
def mass_matrix_lagrange() -> sp.Matrix:
    """Kimura (20) by the paper's road: [[d11, d12], [d21, d22]] = d(EL)/d(q'')."""
    return sp.simplify(euler_lagrange().jacobian(ddq))


@lru_cache(maxsize=None)
def bias_forces_lagrange() -> sp.Matrix:
    """Kimura (20) by the paper's road: (p1, p2) = EL with q'' = 0."""
    return sp.simplify(euler_lagrange().subs({ddpsi: 0, ddtheta_w: 0}))


def parameter_values(plant: dict[str, float]) -> dict:
    """Map the symbols of Table 2 to the numbers of params/wip.toml (WipParams.plant)."""
    return {sym: sp.Float(plant[str(sym)], 17) for sym in PARAMETERS}


# --- the emitted road: the robot description through the generic planar path ------------------
@lru_cache(maxsize=None)
def _default_robot():
    from . import params
    return params.load(ROOT / "params" / "wip.toml")


def per_robot(fn):
    """Memoize a form of the emitted road per robot structure.  ``robot`` is a
    derive.wip.params.WipParams (default: params/wip.toml).  Its description is checked
    to be Kimura's robot (params.kimura_robot), so the symbolic forms depend only on the
    names of its parts (WipParams.roles), never on its numbers."""
    memo: dict = {}

    @functools.wraps(fn)
    def wrapper(robot=None):
        r = robot if robot is not None else _default_robot()
        if r.roles not in memo:
            memo[r.roles] = fn(r)
        return memo[r.roles]
    return wrapper


def canonical(e) -> sp.Expr:
    """The normal form of the emitted entries of M and h: expanded in the parameters, rates,
    sin psi and cos psi, with sin^2 + cos^2 = 1 applied.  The generic path builds M from
    the CoM Jacobians (l_g^2 sin^2 psi + l_g^2 cos^2 psi ...) and h with grouped
    damping c_w (psi' - theta_w'); the normal form removes both, so that the C (after the
    emitter's CSE) is as short as Kimura's printed (20)."""
    return sp.expand(sp.trigsimp(sp.expand(e)))


def _names(roles) -> dict:
    """Kimura's symbol for each run-time parameter of planar.build (named <part>_<what>).

    The zeros are what params.kimura_robot enforces (wheels' CoG on the axle, body CoG on
    its axis, the axle r_w above the floor, no rolling damping, the body pivoting on the axle)."""
    w, b, r, a = roles.wheel, roles.body, roles.rolling, roles.axle
    return {f"{w}_mass": m_w, f"{w}_inertia": I_wa, f"{w}_com_x": 0, f"{w}_com_z": 0,
            f"{b}_mass": M_g, f"{b}_inertia": I_yy, f"{b}_com_x": 0, f"{b}_com_z": l_g,
            f"{r}_origin_x": 0, f"{r}_origin_z": r_w, f"{r}_radius": r_w, f"{r}_damping": 0,
            f"{a}_origin_x": 0, f"{a}_origin_z": 0, f"{a}_damping": c_w, f"{a}_gear_ratio": gamma,
            f"{a}_rotor_inertia": I_ra, "g": g}


@dataclass(frozen=True)
class GeneralForm:
    """M q'' + h = B u of the description in Kimura's symbols and order q = (psi, theta_w);
    u the motor torque on the body at the motor shaft (the gear multiplies it; the wheel gets
    tau_w = -gamma u).  M, h in the normal form :func:`canonical`; T, U, z_axle as built."""
    M: sp.Matrix
    h: sp.Matrix
    B: sp.Matrix
    T: sp.Expr          # kinetic energy (bodies and rotors, Kimura (5)-(9))
    U: sp.Expr          # potential energy, zero at the floor
    m_total: sp.Expr    # M_g + m_w
    z_axle: sp.Expr     # height of the axle (the wheel frame) above the floor


@per_robot
def general_form(robot) -> GeneralForm:
    """The WIP's description (params/wip.toml [[body]], [[joint]], [[actuator]]) through
    derive/mechanics/planar.py, its parameters renamed to Kimura Table 2's symbols."""
    from ..mechanics import planar
    pm = planar.build(robot.description, runtime=True)
    names = _names(robot.roles)
    sub = {s: names[str(s)] for s, _, _, _ in pm.params if str(s) in names}
    iw, ip = pm.desc.coords.index("theta_w"), pm.desc.coords.index("psi")
    sub.update({pm.q[iw]: theta_w, pm.q[ip]: psi, pm.dq[iw]: dtheta_w, pm.dq[ip]: dpsi})
    order = [ip, iw]
    M = sp.Matrix(2, 2, lambda i, j: canonical(pm.M[order[i], order[j]].xreplace(sub)))
    h = sp.Matrix([canonical(pm.h[order[i]].xreplace(sub)) for i in range(2)])
    B = sp.Matrix([pm.B[order[i], 0].xreplace(sub) for i in range(2)])
    T, U = pm.T.xreplace(sub), pm.U.xreplace(sub)
    known = set(PARAMETERS) | {psi, theta_w, dpsi, dtheta_w}
    for e in (*M, *h, *B, T, U):
        assert e.free_symbols <= known, e.free_symbols - known
    z_axle = pm.frames[robot.roles.wheel][1].xreplace(sub)
    return GeneralForm(M, h, B, T, U, pm.m_total.xreplace(sub), z_axle)


@per_robot
def mass_matrix(robot) -> sp.Matrix:
    """Kimura (20): [[d11, d12], [d21, d22]], the generic M."""
    return general_form(robot).M


@per_robot
def bias_forces(robot) -> sp.Matrix:
    """Kimura (20): (p1, p2), the generic h (Coriolis, gravity, axle viscosity)."""
    return general_form(robot).h


@per_robot
def generalized_force(robot) -> sp.Matrix:
    """B u with u = -tau_w / gamma: (-tau_w, tau_w), the motor between body and wheel (15)."""
    B = general_form(robot).B
    return sp.Matrix([sp.simplify(b * -tau_w / B[0]) for b in B])


@per_robot
def generalized_forces(robot) -> sp.Matrix:
    """Q = M q'' + h (the left sides of (13)-(14)), expanded."""
    Mm, P = mass_matrix(robot), bias_forces(robot)
    return sp.Matrix([sp.expand(e) for e in Mm * ddq + P])


@per_robot
def constraint_theta_w_dd(robot) -> sp.Expr:
    """Kimura (19): theta_w'' from psi, psi', psi'' by eliminating tau_w.

    w^T B = 0 for w = (1, -B_1/B_2) = (1, 1) (the motor acts between body and wheel):
    w^T (M q'' + h) = 0, i.e. adding (13) and (14) cancels tau_w,
    (d11 + d21) psi'' + (d12 + d22) theta_w'' + p1 + p2 = 0.
    """
    Mm, P, B = mass_matrix(robot), bias_forces(robot), general_form(robot).B
    w = (sp.Integer(1), sp.simplify(-B[0] / B[1]))
    assert w[1] == 1
    return -((w[0] * Mm[0, 0] + w[1] * Mm[1, 0]) * ddpsi + w[0] * P[0] + w[1] * P[1]) / \
        (w[0] * Mm[0, 1] + w[1] * Mm[1, 1])


@per_robot
def inverse_dynamics_general(robot) -> sp.Expr:
    """Kimura (21) by elimination: solve M q'' + h = B u for (u, theta_w'') at a given psi''
    and return tau_w = -gamma u (the torque on the wheel)."""
    Mg, h, B = mass_matrix(robot), bias_forces(robot), general_form(robot).B
    u, ddth = sp.symbols("u ddth", real=True)
    sol = sp.solve(list(Mg * sp.Matrix([ddpsi, ddth]) + h - B * u), [u, ddth], dict=True)[0]
    return -B[0] * sol[u]


@per_robot
def inverse_dynamics(robot) -> sp.Expr:
    """Kimura (21): tau_w from psi, psi', theta_w', psi'' (theta_w'' eliminated from (20)).

    Row 2 of (20) gives theta_w'' = (tau_w - p2 - d21 psi'') / d22; put into
    row 1 and solve for tau_w: the paper's structure over d11, d12, d22, p1, p2
    (fewer operations), checked to be what the elimination gives.
    """
    Mm, P = mass_matrix(robot), bias_forces(robot)
    d11, d12, d22 = Mm[0, 0], Mm[0, 1], Mm[1, 1]
    structured = ((d12**2 - d11 * d22) * ddpsi + P[1] * d12 - P[0] * d22) / (d12 + d22)
    assert sp.simplify(inverse_dynamics_general(robot) - structured) == 0
    return structured


def inverse_dynamics_denominator(robot=None) -> sp.Expr:
    """d12 + d22 = alpha + beta cos(psi): where (19) and (21) are singular."""
    Mm = mass_matrix(robot)
    return sp.simplify(Mm[0, 1] + Mm[1, 1])


@per_robot
def forward_dynamics(robot) -> sp.Matrix:
    """q'' = M(q)^-1 (Q - P(q, q')) for a given tau_w (Kimura (20) solved for q'')."""
    Mm, P = mass_matrix(robot), bias_forces(robot)
    det = sp.simplify(Mm.det())
    adj = Mm.adjugate()
    return sp.Matrix([sp.simplify(e / det) for e in adj * (generalized_force(robot) - P)])


@per_robot
def total_energy(robot) -> sp.Expr:
    """T + U with U zero at the axle height, as Kimura (10): T_g + T_w + U_g of (8)-(10)."""
    G = general_form(robot)
    return sp.simplify(G.T) + sp.simplify(G.U - g * G.m_total * G.z_axle)

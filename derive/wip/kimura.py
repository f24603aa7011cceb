"""WIP dynamics by Euler-Lagrange, from the kinematics of Kimura et al. Sec. 2.

Nothing here is typed from the equations of motion: (13)-(14) come out of
the Lagrangian (1)-(11) by (12); verify/tests checks they equal the paper's.
Coordinates q = (psi, theta_w): psi body inclination (positive leans
forward), theta_w absolute wheel angle, x_c = r_w theta_w.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import sympy as sp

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
def mass_matrix() -> sp.Matrix:
    """Kimura (20): [[d11, d12], [d21, d22]] = d(EL)/d(q'')."""
    return sp.simplify(euler_lagrange().jacobian(ddq))


@lru_cache(maxsize=None)
def bias_forces() -> sp.Matrix:
    """Kimura (20): (p1, p2) = EL with q'' = 0."""
    return sp.simplify(euler_lagrange().subs({ddpsi: 0, ddtheta_w: 0}))


@lru_cache(maxsize=None)
def constraint_theta_w_dd() -> sp.Expr:
    """Kimura (19): theta_w'' from psi, psi', psi'' by eliminating tau_w.

    Adding (13) and (14) cancels tau_w:
    (d11 + d21) psi'' + (d12 + d22) theta_w'' + p1 + p2 = 0.
    """
    Mm, P = mass_matrix(), bias_forces()
    return -((Mm[0, 0] + Mm[1, 0]) * ddpsi + P[0] + P[1]) / (Mm[0, 1] + Mm[1, 1])


@lru_cache(maxsize=None)
def inverse_dynamics() -> sp.Expr:
    """Kimura (21): tau_w from psi, psi', theta_w', psi'' (theta_w'' eliminated from (20)).

    Row 2 of (20) gives theta_w'' = (tau_w - p2 - d21 psi'') / d22; put into
    row 1 and solve for tau_w.
    """
    Mm, P = mass_matrix(), bias_forces()
    sol = sp.solve(sp.Eq(Mm[0, 0] * ddpsi + Mm[0, 1] * (tau_w - P[1] - Mm[1, 0] * ddpsi) / Mm[1, 1] + P[0],
                         -tau_w), tau_w)[0]
    d11, d12, d22 = Mm[0, 0], Mm[0, 1], Mm[1, 1]
    structured = ((d12**2 - d11 * d22) * ddpsi + P[1] * d12 - P[0] * d22) / (d12 + d22)
    # Keep the paper's structure for emission (fewer operations), but only if
    # it is what the elimination gives.
    assert sp.simplify(sol - structured) == 0
    return structured


def inverse_dynamics_denominator() -> sp.Expr:
    """d12 + d22 = alpha + beta cos(psi): where (19) and (21) are singular."""
    Mm = mass_matrix()
    return sp.simplify(Mm[0, 1] + Mm[1, 1])


@lru_cache(maxsize=None)
def forward_dynamics() -> sp.Matrix:
    """q'' = M(q)^-1 (Q - P(q, q')) for a given tau_w (Kimura (20) solved for q'')."""
    Mm, P = mass_matrix(), bias_forces()
    det = sp.simplify(Mm.det())
    adj = Mm.adjugate()
    return sp.Matrix([sp.simplify(e / det) for e in adj * (GENERALIZED_FORCE - P)])


@lru_cache(maxsize=None)
def total_energy() -> sp.Expr:
    """T + U: T_g + T_w + U_g of Kimura (8)-(10)."""
    lag = lagrangian()
    return sp.simplify(lag.T_g + lag.T_w + lag.U_g)


def parameter_values(plant: dict[str, float]) -> dict:
    """Map the symbols of Table 2 to the numbers of params/wip.toml [plant]."""
    return {sym: sp.Float(plant[str(sym)], 17) for sym in PARAMETERS}


# --- the same robot through the generic planar path (derive/mechanics) -------------------------
def multibody_description(plant: dict[str, float] | None = None, path: str = "params/wip.toml [plant]"):
    """The WIP as a planar multibody description, built from the [plant] table (not typed twice):
    a wheel (m_w, I_wa) rolling on the floor (coordinate theta_w), the body (M_g, I_yy, CoG l_g
    above the axle) on the axle with its absolute pitch psi, the motor between them
    (gear gamma, rotors I_ra as Kimura (7), axle viscosity c_w as (11)).  ``plant=None``
    uses placeholder numbers (only the symbolic form is wanted)."""
    from pathlib import Path
    from ..mechanics import description
    pl = plant or {str(s): 1.0 for s in PARAMETERS}
    data = {
        "robot": {"name": "wip_multibody", "gravity": pl["g"]},
        "body": [{"name": "wheel", "mass": pl["m_w"], "com": [0.0, 0.0], "inertia": pl["I_wa"]},
                 {"name": "body", "mass": pl["M_g"], "com": [0.0, pl["l_g"]], "inertia": pl["I_yy"]}],
        "joint": [{"name": "rolling", "parent": "world", "child": "wheel", "type": "wheel", "q": "theta_w",
                   "origin": [0.0, pl["r_w"]], "radius": pl["r_w"]},
                  {"name": "axle", "parent": "wheel", "child": "body", "type": "revolute", "q": "psi",
                   "absolute": True, "damping": pl["c_w"], "gear_ratio": pl["gamma"],
                   "rotor_inertia": pl["I_ra"]}],
        "actuator": [{"name": "motor", "q": "psi"}],
    }
    return description.parse(Path(path), data)


@lru_cache(maxsize=None)
def general_form():
    """(M, h, B) of the generic path in Kimura's symbols and order q = (psi, theta_w):
    M q'' + h = B u, u the motor torque on the body (u = -tau_w / gamma at the motor shaft:
    the gear multiplies it, and tau_w is the torque on the wheel)."""
    from ..mechanics import planar
    pm = planar.build(multibody_description(), runtime=True)
    names = {"wheel_mass": m_w, "wheel_inertia": I_wa, "wheel_com_x": 0, "wheel_com_z": 0,
             "body_mass": M_g, "body_inertia": I_yy, "body_com_x": 0, "body_com_z": l_g,
             "rolling_origin_x": 0, "rolling_origin_z": r_w, "rolling_radius": r_w, "rolling_damping": 0,
             "axle_origin_x": 0, "axle_origin_z": 0, "axle_damping": c_w, "axle_gear_ratio": gamma,
             "axle_rotor_inertia": I_ra, "g": g}
    sub = {s: names[str(s)] for s, _, _, _ in pm.params}
    sub.update({pm.q[0]: theta_w, pm.q[1]: psi, pm.dq[0]: dtheta_w, pm.dq[1]: dpsi})
    order = [1, 0]     # description order (theta_w, psi) -> Kimura's (psi, theta_w)
    M = sp.Matrix(2, 2, lambda i, j: pm.M[order[i], order[j]].subs(sub))
    h = sp.Matrix([pm.h[order[i]].subs(sub) for i in range(2)])
    B = sp.Matrix([pm.B[order[i], 0].subs(sub) for i in range(2)])
    return M, h, B


@lru_cache(maxsize=None)
def constraint_theta_w_dd_general() -> sp.Expr:
    """Kimura (19) from the generic M, h: eliminate tau_w by adding the rows, whose input
    columns cancel (B = gamma (1, -1): the motor acts between body and wheel)."""
    Mg, h, B = general_form()
    assert sp.simplify(B[0] + B[1]) == 0
    return sp.simplify(-((Mg[0, 0] + Mg[1, 0]) * ddpsi + h[0] + h[1]) / (Mg[0, 1] + Mg[1, 1]))


@lru_cache(maxsize=None)
def inverse_dynamics_general() -> sp.Expr:
    """Kimura (21) from the generic M, h: solve M q'' + h = B u for (u, theta_w'') at given psi''
    and return tau_w = -gamma u (the torque on the wheel)."""
    Mg, h, B = general_form()
    u, ddth = sp.symbols("u ddth", real=True)
    eqs = list(Mg * sp.Matrix([ddpsi, ddth]) + h - B * u)
    sol = sp.solve(eqs, [u, ddth], dict=True)[0]
    return sp.simplify(-B[0] * sol[u])

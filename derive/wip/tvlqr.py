"""theta_w feedback during the stand-up (issue 10 part 3): a gain-scheduled LQR.

The paper's stand-up feeds back psi only: (17)-(18) put psi''* = psi''_d - K_v e' - K_p e
into the inverse dynamics (21), and theta_w follows (19) open loop, so any model error
(Kimura Sec. 6; our mismatch study: c_w x3) drifts the wheels.  Here the computed-torque
loop stays (21) but its psi''* comes from an LQR on the full error
e = (psi - psi_d, theta_w - theta_w,d, psi' - psi'_d, theta_w' - theta_w',d):

    psi''* = psi''_d - K(psi_d) e.

Under (21) the robot is, on the nominal model, the chain psi'' = psi''* with theta_w''
given by the constraint (19) -- in which the axle friction c_w cancels.  Linearized
symbolically at a frozen lean psi_s (at rest, psi''* = 0), discretized for the control
period (zero-order hold), it gives one discrete LQR per psi_s (scipy
``solve_discrete_are``), computed here at generation time for a table of psi_s and
emitted (wip_tvlqr.h); the controller interpolates the gains at the reference psi_d(t),
so the gain varies along the stand-up, and at psi_d = 0 (after t_f) it is the upright
design that holds theta_w where the plan ends.  The gains do not depend on psi_0 or
t_f: one table serves every stand-up the controller accepts.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.linalg import solve_discrete_are

from . import kimura as m
from .balance import zoh

# Bryson's rule: the error of each state (and the psi''* correction) that costs one unit.  The
# psi loop ends up about as stiff as the paper's (K_p = 400 1/s^2, K_v = 40 1/s).
BRYSON_MAX = {"psi": 0.004, "theta_w": 0.03, "dpsi": 0.3, "dtheta_w": 3.0, "v": 1.0}
PSI_MAX = 0.6          # rad: the table covers |psi_s| <= this (clamped beyond)
NODES = 25


def linearized(values: dict, psi_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the computed-torque plant x' = A x + B v at rest at psi_s, x = (psi, theta_w, psi',
    theta_w'), v = psi''*: psi'' = v and theta_w'' = (19)(psi, psi', v), differentiated symbolically."""
    f19 = m.constraint_theta_w_dd().xreplace(values)
    at = {m.psi: psi_s, m.dpsi: 0, m.ddpsi: 0}
    d = [float(sp.diff(f19, v).subs(at)) for v in (m.psi, m.dpsi, m.ddpsi)]
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [d[0], 0, d[1], 0]], dtype=float)
    B = np.array([[0], [0], [1], [d[2]]], dtype=float)
    return A, B


@dataclass(frozen=True)
class Schedule:
    psi: np.ndarray        # (NODES,) scheduling nodes
    K: np.ndarray          # (NODES, 4): psi''* = psi''_d - K e
    rho: np.ndarray        # (NODES,) max |eig(Ad - Bd K)| per node (< 1)


def design(plant: dict, period: float) -> Schedule:
    values = m.parameter_values(plant)
    Q = np.diag([1.0 / BRYSON_MAX[k] ** 2 for k in ("psi", "theta_w", "dpsi", "dtheta_w")])
    R = np.array([[1.0 / BRYSON_MAX["v"] ** 2]])
    nodes = np.linspace(-PSI_MAX, PSI_MAX, NODES)
    Ks, rhos = [], []
    for ps in nodes:
        Ad, Bd = zoh(*linearized(values, float(ps)), period)
        P = solve_discrete_are(Ad, Bd, Q, R)
        K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)
        Ks.append(K[0])
        rhos.append(max(abs(np.linalg.eigvals(Ad - Bd @ K))))
    return Schedule(nodes, np.array(Ks), np.array(rhos))


@lru_cache(maxsize=4)
def design_cached(plant_items: tuple, period: float) -> Schedule:
    return design(dict(plant_items), period)


def defines(params, precision) -> list:
    """(name, value, doc) of wip_tvlqr.h."""
    L_ = precision.literal
    sch = design_cached(tuple(sorted(params.plant.items())), params.control["period"])
    if not np.all(sch.rho < 1):
        raise ValueError(f"gain schedule unstable at a node: max |eig| = {max(sch.rho)}")
    # a row holds the node itself, then its gains: five entries (a row of four doubles, 32 bytes, would be
    # indexed by a shift SH-2 does not have)
    rows = ", ".join("{ " + ", ".join(L_(v) for v in (ps, *K)) + " }" for ps, K in zip(sch.psi, sch.K))
    return [
        ("WIP_TVLQR_NODES", str(NODES), "nodes of the gain table, psi_s = -PSI_MAX + k STEP"),
        ("WIP_TVLQR_PSI_MAX", L_(PSI_MAX), "largest |psi_s| of the table [rad] (clamped beyond)"),
        ("WIP_TVLQR_STEP", L_(2 * PSI_MAX / (NODES - 1)), "node spacing [rad]"),
        ("WIP_TVLQR_GAINS", "{ " + rows + " }",
         "per node: psi_s [rad], then K on the (psi, theta_w, psi', theta_w') errors [1/s^2, 1/s^2, 1/s, 1/s]: "
         "psi''* = psi''_d - K e"),
        ("WIP_TVLQR_RHO", L_(float(max(sch.rho))), "max over the nodes of max |eig(Ad - Bd K)| (< 1)"),
    ]

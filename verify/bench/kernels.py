"""The functions of the peer benchmark: symbolic outputs, inputs, reference.

Every tool gets the same SymPy expressions (derive/wip/kimura.py,
derive/biped/takenaka.py) except PyDy, which derives the WIP itself with
sympy.physics.mechanics (tools.py).  A kernel has the C interface

    void bench_kernel(const real *p, const real *x, real *y)

``p``: the prepared parameters (run-time mode; ignored when folded), ``x``
the state (``inputs``), ``y`` the outputs.  The reference is mpmath at 40
digits from the papers' formulas written out here (Kimura (19)-(21), a
high-precision numerical Jacobian, the ZOH of Takenaka (24) as an mpmath
matrix exponential), not from the expressions the tools print.  The biped
full model's ground reaction (kernel gr) is checked against the independent
numpy reference verify/reference/planar.py (double precision: its errors are
agreement to about 1e-15, not distance to the exact value).
"""
from __future__ import annotations

import math
from pathlib import Path
from dataclasses import dataclass, field
from functools import lru_cache

import mpmath
import numpy as np
import sympy as sp

from derive.biped import takenaka as T
from derive.wip import kimura as K
from derive.wip import params as wip_params
from derive.biped import params as biped_params
ROOT = Path(__file__).resolve().parents[2]

N_RANDOM = 1000
DPS = 40


@dataclass
class Kernel:
    name: str                 # short id: fd, id, ab, zoh
    title: str
    inputs: list              # symbols, in the order of x[]
    n_out: int
    modes: tuple              # "folded" and/or "runtime", or ("args",)
    params: list = field(default_factory=list)    # run-time parameter symbols, order of p[]
    ours: dict = field(default_factory=dict)      # mode -> (header dir file, C call)
    # mode -> (file, C call) of the unchecked core that generated/ also ships (tool ours-unchecked)
    core: dict = field(default_factory=dict)

    def expressions(self, mode: str) -> list:
        return _expressions(self.name, mode)


def plant() -> dict:
    return wip_params.load(ROOT / "params" / "wip.toml").plant


def wip_values() -> dict:
    return K.parameter_values(plant())


@lru_cache(maxsize=None)
def _wip_symbolic(name: str):
    if name == "fd":
        return list(K.forward_dynamics())
    if name == "id":
        return [K.inverse_dynamics()]
    if name == "ab":
        f = list(K.forward_dynamics())
        x = [K.psi, K.theta_w, K.dpsi, K.dtheta_w]
        rhs = [K.dpsi, K.dtheta_w] + f
        A = [sp.diff(r, v) for r in rhs for v in x]
        B = [sp.diff(r, K.tau_w) for r in rhs]
        return A + B
    raise KeyError(name)


@lru_cache(maxsize=None)
def _expressions(name: str, mode: str) -> list:
    if name == "zoh":
        return zoh_piecewise()
    if name == "gr":
        return list(_biped_full().ground)
    exprs = _wip_symbolic(name)
    if mode == "folded":
        vals = wip_values()
        return [sp.sympify(e).xreplace(vals) for e in exprs]
    return exprs


def zoh_piecewise() -> list:
    """Takenaka (24): the three forms of derive/biped/takenaka.py joined by a Piecewise on z = w2 dt^2."""
    ihm = sp.Symbol("inv_hm", positive=True)
    forms = {k: T.zoh_pendulum_exprs(k, ihm) for k in ("series", "hyperbolic", "trigonometric")}
    zz = T.w2 * T.dt ** 2
    out = []
    for i in range(6):
        pick = [(forms[k][0] + forms[k][1])[i] for k in ("series", "hyperbolic", "trigonometric")]
        out.append(sp.Piecewise((pick[0], sp.Abs(zz) <= T.Z_SERIES), (pick[1], zz > 0), (pick[2], True)))
    return out


def _biped_full():
    """The symbolic full model of params/biped_full.toml (derive/biped/full_model.py): its ground reaction
    (F_x, F_z, M_P) from q, q', q'', P, parameters folded, as generated/ emits it."""
    from derive.biped import full_model
    return full_model.symbolic(str(ROOT / "params" / "biped_full.toml"))


def _gr_inputs() -> list:
    S = _biped_full()
    return list(S.pm.q) + list(S.pm.dq) + list(S.pm.ddq) + [S.xP, S.zP]


WIP_STATE = [K.psi, K.theta_w, K.dpsi, K.dtheta_w, K.tau_w]
KERNELS = [
    Kernel("fd", "WIP forward dynamics (20)", WIP_STATE, 2, ("folded", "runtime"), list(K.PARAMETERS),
           {"folded": ("wip_dynamics", "wip_forward_dynamics(x, x + 2, x[4], y)"),
            "runtime": ("wip_dynamics_params", "wip_forward_dynamics_params(P, x, x + 2, x[4], y)")}),
    Kernel("id", "WIP inverse dynamics (21)", [K.psi, K.dpsi, K.dtheta_w, K.ddpsi], 1, ("folded", "runtime"),
           list(K.PARAMETERS),
           {"folded": ("wip_dynamics", "(void)wip_inverse_dynamics(x[0], x[1], x[2], x[3], y)"),
            "runtime": ("wip_dynamics_params", "(void)wip_inverse_dynamics_params(P, x[0], x[1], x[2], x[3], y)")},
           {"folded": ("wip_dynamics", "wip_inverse_dynamics_unchecked(x[0], x[1], x[2], x[3], y)")}),
    Kernel("ab", "WIP state-space Jacobians A, B", WIP_STATE, 20, ("folded", "runtime"), list(K.PARAMETERS),
           {"folded": ("wip_dynamics", "wip_linearization(x, x + 2, x[4], y, y + 16)"),
            "runtime": ("wip_dynamics_params", "wip_linearization_params(P, x, x + 2, x[4], y, y + 16)")}),
    Kernel("zoh", "BIPED pendulum exact discrete A, B (24)", [T.w2, T.dt, sp.Symbol("inv_hm", positive=True)], 6,
           ("args",), [], {"args": ("biped_kernels", "biped_zoh(x[0], x[1], x[2], y, y + 4)")}),
    Kernel("gr", "biped full model: ground reaction (F_x, F_z, M_P) from q, q', q''", _gr_inputs(), 3,
           ("folded",), [],
           {"folded": ("biped_full", "biped_full_ground_reaction(x, x + 9, x + 18, x[27], x[28], y)")}),
]
BY_NAME = {k.name: k for k in KERNELS}


# --- States --------------------------------------------------------------------------
def psi_domain() -> float:
    return wip_params.load(ROOT / "params" / "wip.toml").control["psi_domain"]


def biped_consts() -> tuple[float, float]:
    p = biped_params.load(ROOT / "params" / "biped.toml")
    return p.control["dt"], 1.0 / (p.model["h"] * p.model["m_pend"])


def states(name: str, n: int = N_RANDOM, seed: int = 11) -> tuple[np.ndarray, np.ndarray]:
    """(random states, special points) as rows of x[]."""
    rng = np.random.default_rng(seed)
    if name == "zoh":
        dt, ihm = biped_consts()
        w2 = rng.uniform(-5.0, 40.0, n)   # (g + z'')/h of walking and running: flight is w2 = 0
        rand = np.column_stack([w2, np.full(n, dt), np.full(n, ihm)])
        zs = T.Z_SERIES / dt ** 2
        sp_w2 = [0.0, 1e-300, -1e-300, 1e-12, -1e-12, zs, -zs, zs * (1 + 1e-12), -zs * (1 + 1e-12), 1e5, -1e5]
        special = np.array([[w, dt, ihm] for w in sp_w2])
        return rand, special
    if name == "gr":
        # Around the upright reference pose: base within 0.2 m / 0.4 rad, joints +-0.8 rad, rates
        # +-3 /s, accelerations +-30 /s^2, P within 0.3 m of the hip's ground point.
        ref = np.array([0.0, 0.66, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        qs = ref + np.column_stack([rng.uniform(-0.2, 0.2, (n, 2)), rng.uniform(-0.4, 0.4, (n, 1)),
                                    rng.uniform(-0.8, 0.8, (n, 6))])
        rand = np.column_stack([qs, rng.uniform(-3, 3, (n, 9)), rng.uniform(-30, 30, (n, 9)),
                                qs[:, 0] + rng.uniform(-0.3, 0.3, n), np.zeros(n)])
        still = np.concatenate([ref, np.zeros(18), [0.0, 0.0]])
        swing = np.concatenate([ref + 0.5, np.full(9, 2.0), np.full(9, -20.0), [0.1, 0.0]])
        special = np.array([still, swing, -swing])
        return rand, special
    dom = psi_domain()
    psi = rng.uniform(-dom, dom, n)
    if name == "id":
        rand = np.column_stack([psi, rng.uniform(-10, 10, n), rng.uniform(-60, 60, n), rng.uniform(-200, 200, n)])
        special = np.array([[p, dp, 0.0, a] for p in (0.0, dom, -dom) for dp in (0.0, 10.0) for a in (0.0, 200.0)])
        return rand, special
    rand = np.column_stack([psi, rng.uniform(-50, 50, n), rng.uniform(-10, 10, n), rng.uniform(-60, 60, n),
                            rng.uniform(-5, 5, n)])
    special = np.array([[p, 0.0, dp, 0.0, t] for p in (0.0, dom, -dom, math.pi / 2) for dp in (0.0, 10.0)
                        for t in (0.0, 5.0)])
    return rand, special


# --- mpmath reference ----------------------------------------------------------------
def _wip_terms(P, psi, dpsi, dth):
    mp = mpmath.mpf
    M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g = (mp(P[str(s)]) for s in K.PARAMETERS)
    alpha = (M_g + m_w) * r_w ** 2 + I_wa          # Kimura (19)-(20) shorthands
    beta = M_g * r_w * l_g
    delta = I_ra * gamma ** 2
    epsilon = M_g * l_g ** 2 + I_yy
    k_2 = M_g * g * l_g
    c, s = mpmath.cos(psi), mpmath.sin(psi)
    d11, d12, d22 = epsilon + delta, beta * c - delta, alpha + delta
    p1 = c_w * (dpsi - dth) - k_2 * s
    p2 = -beta * s * dpsi ** 2 - c_w * (dpsi - dth)
    return d11, d12, d22, p1, p2


def _fd(P, x):
    psi, _, dpsi, dth, tau = x
    d11, d12, d22, p1, p2 = _wip_terms(P, psi, dpsi, dth)
    r1, r2 = -tau - p1, tau - p2
    det = d11 * d22 - d12 ** 2
    return [(d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det]


def reference(name: str, x) -> list:
    """Outputs at one state, mpmath with DPS digits, as floats."""
    with mpmath.workdps(DPS):
        x = [mpmath.mpf(float(v)) for v in x]
        P = plant()
        if name == "fd":
            y = _fd(P, x)
        elif name == "id":
            psi, dpsi, dth, ddpsi = x
            d11, d12, d22, p1, p2 = _wip_terms(P, psi, dpsi, dth)
            y = [((d12 ** 2 - d11 * d22) * ddpsi + p2 * d12 - p1 * d22) / (d12 + d22)]   # Kimura (21)
        elif name == "ab":
            A = [[0] * 4 for _ in range(4)]
            A[0][2] = A[1][3] = 1
            for j in range(4):
                for i in range(2):
                    A[2 + i][j] = mpmath.diff(lambda v: _fd(P, x[:j] + [v] + x[j + 1:4] + [x[4]])[i], x[j])
            Bv = [0, 0] + [mpmath.diff(lambda u: _fd(P, x[:4] + [u])[i], x[4]) for i in range(2)]
            y = [A[i][j] for i in range(4) for j in range(4)] + Bv
        elif name == "gr":
            # The independent numpy reference (verify/reference/planar.py, recursive Newton-Euler from
            # the TOML): double precision, not 40 digits; it never imports derive/.
            robot = _planar_robot()
            xs = np.array([float(v) for v in x])
            return [float(v) for v in robot.ground_reaction(xs[:9], xs[9:18], xs[18:27], xs[27:29])]
        elif name == "zoh":
            w2, dt, ihm = x
            Mx = mpmath.matrix([[0, 1, 0], [w2, 0, ihm], [0, 0, 0]]) * dt   # Takenaka (3), ZOH by (24)
            E = mpmath.expm(Mx)
            y = [E[0, 0], E[0, 1], E[1, 0], E[1, 1], E[0, 2], E[1, 2]]
        else:
            raise KeyError(name)
        return [float(v) for v in y]


@lru_cache(maxsize=1)
def _planar_robot():
    from verify.reference import planar
    return planar.Robot(ROOT / "params" / "biped_full.toml")


def error(y, ref) -> float:
    """Largest error over the outputs, relative to the largest |output| of that state."""
    y, ref = np.asarray(y, float), np.asarray(ref, float)
    if not np.all(np.isfinite(y)):
        return math.inf
    scale = max(np.max(np.abs(ref)), 1e-300)
    return float(np.max(np.abs(y - ref)) / scale)

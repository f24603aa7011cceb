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
# The seeds of the random states: the first is the table's set (and the instruction counts'); the
# accuracy columns also run the same tools over the others (see docs/bench_accuracy.md).
SEEDS = tuple(range(11, 21))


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
    # how many of SEEDS the accuracy columns use (gr, zoh: 1; their references, a numpy model and an mpmath
    # matrix exponential, cost ~1-3 ms a state, and zoh is within 1 ulp everywhere)
    n_seeds: int = len(SEEDS)

    def expressions(self, mode: str) -> list:
        return _expressions(self.name, mode)


@lru_cache(maxsize=1)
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
           ("args",), [], {"args": ("biped_kernels", "biped_zoh(x[0], x[1], x[2], y, y + 4)")},
           n_seeds=1),
    Kernel("gr", "biped full model: ground reaction (F_x, F_z, M_P) from q, q', q''", _gr_inputs(), 3,
           ("folded",), [],
           {"folded": ("biped_full", "biped_full_ground_reaction(x, x + 9, x + 18, x[27], x[28], y)")},
           n_seeds=1),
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
def _wip_terms(P, psi, dpsi, dth, m=mpmath):
    """Kimura (19)-(20): the mass matrix entries and the bias terms.  ``P`` the parameter values in the
    order of K.PARAMETERS, of the number type of the state; ``m`` provides cos, sin (mpmath or numpy)."""
    M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g = P
    alpha = (M_g + m_w) * r_w ** 2 + I_wa          # Kimura (19)-(20) shorthands
    beta = M_g * r_w * l_g
    delta = I_ra * gamma ** 2
    epsilon = M_g * l_g ** 2 + I_yy
    k_2 = M_g * g * l_g
    c, s = m.cos(psi), m.sin(psi)
    d11, d12, d22 = epsilon + delta, beta * c - delta, alpha + delta
    p1 = c_w * (dpsi - dth) - k_2 * s
    p2 = -beta * s * dpsi ** 2 - c_w * (dpsi - dth)
    return d11, d12, d22, p1, p2


def _fd(P, x, m=mpmath):
    """Kimura (20) solved for (psi'', theta_w'') by Cramer's rule."""
    psi, _, dpsi, dth, tau = x
    d11, d12, d22, p1, p2 = _wip_terms(P, psi, dpsi, dth, m)
    r1, r2 = -tau - p1, tau - p2
    det = d11 * d22 - d12 ** 2
    return [(d22 * r1 - d12 * r2) / det, (d11 * r2 - d12 * r1) / det]


def _id(P, x, m=mpmath):
    """Kimura (21): tau_w from psi, psi', theta_w', psi''."""
    psi, dpsi, dth, ddpsi = x
    d11, d12, d22, p1, p2 = _wip_terms(P, psi, dpsi, dth, m)
    return [((d12 ** 2 - d11 * d22) * ddpsi + p2 * d12 - p1 * d22) / (d12 + d22)]


COMPLEX_STEP = 1e-30


def _ab(P, x, m=mpmath, h=COMPLEX_STEP):
    """The state-space Jacobians of (20): A = d(q', f)/d(q, q'), B = d(q', f)/d tau_w, row-major A then B.
    The derivatives of f by the complex step, Im f(x + i h e_j) / h: exact to O(h^2) relative, no
    cancellation, so at 40 digits every digit of a double or float output is right.  ``x`` real (mpf or
    numpy float arrays)."""
    A = [[0] * 4 for _ in range(4)]
    A[0][2] = A[1][3] = 1
    jac = []
    for j in range(5):
        xj = list(x)
        xj[j] = xj[j] + 1j * h if m is not mpmath else mpmath.mpc(xj[j], h)
        jac.append([v.imag / h for v in _fd(P, xj, m)])
    for j in range(4):
        for i in range(2):
            A[2 + i][j] = jac[j][i]
    zero = 0 * x[0]
    A = [[v if not isinstance(v, int) else v + zero for v in row] for row in A]
    return [A[i][j] for i in range(4) for j in range(4)] + [zero, zero, jac[4][0], jac[4][1]]


def _zoh(w2, dt, ihm):
    """Takenaka (24): the ZOH of the pendulum (3) as an mpmath matrix exponential."""
    Mx = mpmath.matrix([[0, 1, 0], [w2, 0, ihm], [0, 0, 0]]) * dt
    E = mpmath.expm(Mx)
    return [E[0, 0], E[0, 1], E[1, 0], E[1, 1], E[0, 2], E[1, 2]]


@lru_cache(maxsize=1)
def _plant_values() -> tuple:
    P = plant()
    return tuple(P[str(s)] for s in K.PARAMETERS)


def reference(name: str, x) -> list:
    """Outputs at one state, mpmath with DPS digits, as floats (cached: every tool is checked at the same
    states, and the float inputs of the float builds are their own states)."""
    return list(_reference(name, tuple(float(v) for v in x)))


@lru_cache(maxsize=None)
def _reference(name: str, x: tuple) -> tuple:
    if name == "gr":
        # The independent numpy reference (verify/reference/planar.py, recursive Newton-Euler from
        # the TOML): double precision, not 40 digits; it never imports derive/.
        robot = _planar_robot()
        xs = np.array(x)
        return tuple(float(v) for v in robot.ground_reaction(xs[:9], xs[9:18], xs[18:27], xs[27:29]))
    with mpmath.workdps(DPS):
        xm = [mpmath.mpf(v) for v in x]
        P = [mpmath.mpf(v) for v in _plant_values()]
        if name == "fd":
            y = _fd(P, xm)
        elif name == "id":
            y = _id(P, xm)
        elif name == "ab":
            y = _ab(P, xm)
        elif name == "zoh":
            y = _zoh(*xm)
        else:
            raise KeyError(name)
        return tuple(float(v) for v in y)


# --- Condition: the error no evaluation order can avoid ------------------------------------
UNIT_ROUNDOFF = {"double": 2.0 ** -53, "float": 2.0 ** -24}
_STEP = 1e-20      # complex step, relative to the value stepped
_DIFF = 1e-5       # central difference, relative (ab's second derivatives, gr)


def _complex_step(f, args: list, n_out: int) -> np.ndarray:
    """sum over the arguments a of |a df/da| (rows: states, columns: outputs), by the complex step
    a (1 + i h): Im f / h = a df/da, exact to O(h^2) in double, with no cancellation."""
    S = np.zeros((len(args[0]), n_out))
    for i in range(len(args)):
        a = [np.asarray(v, complex) for v in args]
        a[i] = a[i] * (1 + 1j * _STEP)
        S += np.abs(np.column_stack([np.imag(v) / _STEP + 0 * a[0].real for v in f(a)]))
    return S


def _central(f, args: list, n_out: int) -> np.ndarray:
    """sum over the arguments a of |a df/da| by central differences a (1 +- d) (for f not analytic in
    complex arguments, or already a complex-step derivative): a few digits, enough for a condition."""
    S = np.zeros((len(args[0]), n_out))
    for i in range(len(args)):
        up = [np.asarray(v, float) for v in args]
        dn = [np.asarray(v, float) for v in args]
        up[i], dn[i] = up[i] * (1 + _DIFF), dn[i] * (1 - _DIFF)
        S += np.abs((np.column_stack(list(f(up))) - np.column_stack(list(f(dn)))) / (2 * _DIFF))
    return S


def _zoh_series(w2, dt, ihm, terms: int = 40):
    """Takenaka (24) in closed form through the entire functions of z = w2 dt^2: C = cosh sqrt z,
    S = sinh sqrt z / sqrt z, D = (cosh sqrt z - 1) / z as their power series (|z| <= 50 here),
    analytic in every argument, so the complex step applies.  Only the condition uses it."""
    z = w2 * dt ** 2
    if np.max(np.abs(z)) > 50:
        raise ValueError("zoh condition: |w2 dt^2| > 50 is outside the series used for the condition")
    C = S = D = 0 * z
    term = 1 + 0 * z           # z^k / (2k)!
    for k in range(terms):
        C = C + term
        S = S + term / (2 * k + 1)
        D = D + term / ((2 * k + 1) * (2 * k + 2))
        term = term * z / ((2 * k + 1) * (2 * k + 2))
    return [C, dt * S, w2 * dt * S, C, ihm * dt ** 2 * D, ihm * dt * S]


def sensitivity(name: str, xs: np.ndarray) -> np.ndarray:
    """Per state (rows) and output (columns): sum_i |x_i df/dx_i| + sum_p |p df/dp|, over the inputs x
    and, for the WIP, the ten parameters of params/wip.toml (folded into the code, so rounded in float
    builds too).  Divided by |f| it is the componentwise condition number kappa: any evaluation that
    rounds its inputs and parameters once (a backward-stable one) errs by up to about u kappa |f|.
    From the reference formulas above, in double (a condition needs a few digits, not 40)."""
    xs = np.asarray(xs, float)
    cols = [xs[:, j] for j in range(xs.shape[1])]
    k = BY_NAME[name]
    if name == "zoh":
        return _complex_step(lambda a: _zoh_series(*a), cols, k.n_out)
    if name == "gr":
        robot = _planar_robot()
        f = lambda a: [np.array([robot.ground_reaction(*_gr_split(row)) for row in np.column_stack(a)])[:, j]
                       for j in range(k.n_out)]
        return _central(f, cols, k.n_out)
    P = [np.full(len(xs), v) for v in _plant_values()]
    n_x = len(cols)
    if name in ("fd", "id"):
        f = _fd if name == "fd" else _id
        return _complex_step(lambda a: f(a[n_x:], a[:n_x], np), cols + P, k.n_out)
    if name == "ab":
        return _central(lambda a: _ab(a[n_x:], a[:n_x], np), cols + P, k.n_out)
    raise KeyError(name)


_SENS_MEMO: dict = {}


def sensitivity_memo(name: str, xs: np.ndarray) -> np.ndarray:
    """:func:`sensitivity` computed once per set of states (every tool is checked at the same ones)."""
    xs = np.ascontiguousarray(xs, float)
    key = (name, xs.shape, xs.tobytes())
    if key not in _SENS_MEMO:
        _SENS_MEMO[key] = sensitivity(name, xs)
    return _SENS_MEMO[key]


def _gr_split(row):
    return row[:9], row[9:18], row[18:27], row[27:29]


@lru_cache(maxsize=1)
def _planar_robot():
    from verify.reference import planar
    return planar.Robot(ROOT / "params" / "biped_full.toml")


def error(y, ref) -> float:
    """Largest error over the outputs, relative to the largest |output| of that state (issue 11's
    "largest error against a high-precision reference": column err random / err special)."""
    y, ref = np.asarray(y, float), np.asarray(ref, float)
    if not np.all(np.isfinite(y)):
        return math.inf
    scale = max(np.max(np.abs(ref)), 1e-300)
    return float(np.max(np.abs(y - ref)) / scale)


def scaled_error(y, ref, sens, u: float) -> float:
    """Largest error over the outputs in units of the unavoidable one: max_j |y_j - ref_j| /
    (u (sens_j + |ref_j|)), sens from :func:`sensitivity`, u the unit roundoff of the precision (the
    + |ref_j|: the output's own rounding).  About 1 for an evaluation that rounds its inputs and
    parameters and then computes exactly; the number of roundings that act on the large terms, for a
    real one.  Independent of how close the state is to a zero of an output."""
    y, ref, sens = np.asarray(y, float), np.asarray(ref, float), np.asarray(sens, float)
    if not np.all(np.isfinite(y)):
        return math.inf
    d = np.abs(y - ref)
    scale = u * (sens + np.abs(ref))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(d == 0, 0.0, d / scale)
    return float(np.max(r))

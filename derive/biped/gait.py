"""Running-gait generator on the simple model of Takenaka Fig. 2, and the geometric mapping.

    python -m derive.biped.gait [--params params/biped_gait.toml] [--biped params/biped.toml] --out DIR

writes DIR/<run>.csv for every [[run]] of the gait parameters (the gait file,
read by runtime_c/biped/sim_biped.c; format in docs/biped_running.md).

What a run is (Takenaka Sec. 2.1, Fig. 1 (a)):
* foot trajectories: the support foot flat on the floor through the stance;
  a foot in the air moves by a minimum-jerk polynomial from one footprint to
  the next but one (2 L ahead), lifted by a (s (1 - s))^3 bump in height and
  pitch (toe down), all with zero velocity and acceleration at lift-off and
  touch-down;
* target ZMP: moves linearly from zmp_start to zmp_end (relative to the support
  ankle) over the stance; in flight it is held at the next touch-down value
  (in flight the moment is the same about every point);
* whole-CoG height z_cog: in stance z_cog'' = -g + A sin(pi t / T_s), with A
  such that the vertical impulse of a step equals m g T; in flight
  z_cog'' = -g (a parabola, F_z = 0); periodic with the given mean height;
* z_pend'' from the vertical model (1);
* horizontal pendulum x_pend and flywheel theta_wheel: the steady (periodic)
  gait of the paper's ref. [6] ("定常歩容"): solved over one step with cyclic
  boundary conditions (x_pend(k + N) = x_pend(k) + L, theta_wheel(k + N) =
  theta_wheel(k)) as a quadratic program: the simple model's ground-reaction
  moment about the target ZMP is 0 every sample, its horizontal force within
  +-w mu F_z (= 0 in flight), least flywheel motion.  Repeating it gives a
  run that starts and ends in the steady gait and cannot diverge: the
  divergent component is exactly that of the periodic solution (we use the
  cyclic boundary condition of ref. [6], not the App. B gains, here).
* mapping (Fig. 1 (a2)): beta_0 by (2) (theta_body = theta_wheel, x_body =
  x_pend + x_offset, z_body = z_pend + z_offset); alpha_0 by constraints 1
  (whole-CoG height), 2 (whole-CoG horizontal) and 3 solved for (x_body,
  z_body, theta_body) by Newton's method (finite-difference Jacobian)
  warm-started from the previous sample.  Constraint 3 is either the paper's
  pseudo angular momentum, Appendix A (23) ("pseudo"; map_alpha0, always
  computed: the gait file's p0_* motion), (23) with one periodic correction of
  the angular momentum ("approximate", App. A's approximate relation; the
  paper's chain, run6, run9), or, beyond the paper, ours ("centroidal",
  map_alpha0_am; run6_centroidal, run9_centroidal): the full model's discrete
  angular momentum about its CoG equals the simple model's plus a constant, periodic over the step, (23)
  on average -- then alpha_0's full-model reaction by central differences is
  the simple model's (docs/biped_gait.md).  "pseudo" runs (run6_pseudo, run9_pseudo: the paper-pure
  chain) have their own gait values: a [[run]] may override RUN_GAIT_KEYS of [gait] (run_params).

The robot is issue 7's full model (derive/biped/gait_kinematics.py evaluates
derive/biped/full_model.py's expressions on arrays); the simple-model constants
are full_model.simple_constants.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.optimize import lsq_linear

from ..params import Key, ParamError, check_table, check_value, nonnegative, positive, read_toml
from .gait_kinematics import ROBOT_KEYS, GaitModel, gait_model, point_mass_am, robot_constants
GAIT_SCHEMA = {
    "z_hip_mean": positive("m", "mean hip height target (sets the mean whole-CoG height)"),
    "swing_height": nonnegative("m", "swing ankle lift at mid-swing"),
    "swing_pitch": Key("rad", "swing foot pitch at mid-swing", minimum=-1.0, maximum=1.0),
    "swing_warp": Key("-", "time warp s + a s (1 - s) of the swing (a > 0: fast lift-off)", minimum=0.0,
                      maximum=0.95),
    "zmp_start": Key("m", "target ZMP at touch-down, relative to the ankle", minimum=-1.0, maximum=1.0),
    "zmp_end": Key("m", "target ZMP at lift-off, relative to the ankle", minimum=-1.0, maximum=1.0),
    "w_mu": positive("-", "w mu of the simple model's force limit", maximum=2.0),
    "wheel_weight": nonnegative("rad^-2", "weight of theta_wheel^2"),
    "wheel_smooth": nonnegative("-", "weight of the flywheel's second difference"),
    "knee_min": nonnegative("rad", "least knee bend allowed"),
    "constraint3": Key("", "constraint 3 of the mapping: 'approximate' ((23) + one periodic angular-momentum "
                       "correction), 'pseudo' (Takenaka (23)) or 'centroidal' (beyond the paper: the full model's "
                       "angular momentum about the CoG = the simple model's)", kind="str"),
}
CONSTRAINT3 = ("approximate", "pseudo", "centroidal")
# gait keys a [[run]] may override (the body height and the swing differ per speed)
RUN_GAIT_KEYS = ("z_hip_mean", "swing_height", "swing_pitch", "swing_warp", "zmp_start", "zmp_end")
RUN_SCHEMA = {
    "name": Key("", "run name (file name)", kind="str"),
    "speed_kmh": positive("km/h", "running speed", maximum=40.0),
    "T_step": positive("s", "step period (stance + flight)", maximum=2.0),
    "T_flight": positive("s", "flight time", maximum=1.0),
    "steps": Key("-", "steps in the run", kind="int", minimum=10, maximum=1000),
}


@dataclass(frozen=True)
class Run:
    name: str
    speed_kmh: float
    T_step: float
    T_flight: float
    steps: int
    constraint3: str = ""       # this run's constraint 3 ("": gait.constraint3)
    gait: tuple = ()            # this run's overrides of RUN_GAIT_KEYS, ((key, value), ...)


@dataclass(frozen=True)
class GaitParams:
    path: Path
    full: Path          # the full-model description (issue 7)
    robot: dict         # its numbers the gait header carries (gait_kinematics.robot_constants)
    gait: dict
    runs: tuple[Run, ...]
    dt: float
    g: float


def load(path: str | Path = "params/biped_gait.toml", biped: str | Path = "params/biped.toml",
         full: str | Path = "params/biped_full.toml") -> GaitParams:
    """Read and check the gait parameters; ParamError (one line naming file and key) on bad input.
    The robot is the full model's description (issue 7)."""
    path, biped = Path(path), Path(biped)
    data = read_toml(path)
    for name in data:
        if name not in ("gait", "run"):
            raise ParamError(f"{path}: key '{name}': unknown section; allowed: gait, run")
    for sec in ("gait", "run"):
        if sec not in data:
            raise ParamError(f"{path}: key '{sec}': missing section")
    from ..mechanics.description import load as load_description
    desc = load_description(full, check_regular=False)
    robot = robot_constants(desc)
    gait = check_table(path, "gait", data["gait"], GAIT_SCHEMA)
    if gait["constraint3"] not in CONSTRAINT3:
        raise ParamError(f"{path}: key 'gait.constraint3': value {gait['constraint3']!r} is not allowed; "
                         f"allowed: {', '.join(map(repr, CONSTRAINT3))}")
    bp = read_toml(biped)
    try:
        dt = float(bp["control"]["dt"])
    except (KeyError, TypeError, ValueError):
        raise ParamError(f"{biped}: key 'control.dt': missing; needed by the gait") from None
    g = float(desc.gravity)
    if not isinstance(data["run"], list) or not data["run"]:
        raise ParamError(f"{path}: key 'run': value {data['run']!r} has the wrong type; allowed: [[run]] tables")
    runs, names = [], set()
    for i, r in enumerate(data["run"]):
        r = dict(r) if isinstance(r, dict) else r
        c3 = r.pop("constraint3", "") if isinstance(r, dict) else ""
        if c3 != "" and c3 not in CONSTRAINT3:
            raise ParamError(f"{path}: key 'run[{i}].constraint3': value {c3!r} is not allowed; "
                             f"allowed: {', '.join(map(repr, CONSTRAINT3))} (optional; default gait.constraint3)")
        over = {}
        if isinstance(r, dict):
            for key in RUN_GAIT_KEYS:
                if key in r:
                    over[key] = check_value(path, f"run[{i}].{key}", GAIT_SCHEMA[key], r.pop(key))
        c = check_table(path, f"run[{i}]", r, RUN_SCHEMA)
        for key in ("T_step", "T_flight"):
            ratio = c[key] / dt
            if abs(ratio - round(ratio)) > 1e-9:
                raise ParamError(f"{path}: key 'run[{i}].{key}': value {c[key]!r} is not allowed; "
                                 f"allowed: a whole multiple of control.dt = {dt:g} [s]")
        if c["T_flight"] >= c["T_step"]:
            raise ParamError(f"{path}: key 'run[{i}].T_flight': value {c['T_flight']!r} is out of range; "
                             f"allowed: < T_step = {c['T_step']:g} [s]")
        if not c["name"].isidentifier() or c["name"] in names:
            raise ParamError(f"{path}: key 'run[{i}].name': value {c['name']!r} is not allowed; "
                             "allowed: a unique identifier")
        names.add(c["name"])
        runs.append(Run(**c, constraint3=c3, gait=tuple(over.items())))
    for prefix, gt in [("gait", gait)] + [(f"run[{i}]", {**gait, **dict(r.gait)}) for i, r in enumerate(runs)]:
        if not gt["zmp_start"] < gt["zmp_end"] or gt["zmp_start"] < robot["heel"] or gt["zmp_end"] > robot["toe"]:
            raise ParamError(f"{path}: key '{prefix}.zmp_end': value {gt['zmp_end']!r} is out of range; "
                             f"allowed: zmp_start < zmp_end, both within [robot.heel, robot.toe] [m]")
    return GaitParams(path, Path(full), robot, gait, tuple(runs), dt, g)


def run_params(p: GaitParams, run: Run) -> GaitParams:
    """The gait parameters of one run: [gait] with the run's overrides (RUN_GAIT_KEYS)."""
    return replace(p, gait={**p.gait, **dict(run.gait)}) if run.gait else p


def model(p: GaitParams) -> GaitModel:
    """The full model of the gait's robot, vectorized (derive/biped/gait_kinematics.py)."""
    return gait_model(str(p.full))


# --- foot and CoG trajectories -------------------------------------------------------------------
def _min_jerk(s):
    return s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)


def _bump(s):
    """64 (s (1 - s))^3: 1 at s = 1/2, zero value, slope and curvature at 0 and 1."""
    return 64.0 * (s * (1.0 - s)) ** 3


@dataclass(frozen=True)
class Timing:
    dt: float
    T: float        # step period
    T_s: float      # stance
    T_f: float      # flight
    L: float        # step length
    N: int          # samples per step
    N_s: int


def timing(p: GaitParams, run: Run) -> Timing:
    v = run.speed_kmh / 3.6
    N = round(run.T_step / p.dt)
    N_f = round(run.T_flight / p.dt)
    return Timing(p.dt, N * p.dt, (N - N_f) * p.dt, N_f * p.dt, v * N * p.dt, N, N - N_f)


def foot(p: GaitParams, tm: Timing, leg: int, t):
    """Leg `leg`'s ankle (x, z, theta) at times t (array): leg 0 lands at t = 0 on x = 0, leg 1 at T on x = L."""
    t = np.asarray(t, float)
    tau_all = t - leg * tm.T
    n = np.floor(tau_all / (2.0 * tm.T))
    tau = tau_all - 2.0 * tm.T * n
    x_land = leg * tm.L + 2.0 * tm.L * n
    air = tau > tm.T_s
    s = np.clip((tau - tm.T_s) / (2.0 * tm.T - tm.T_s), 0.0, 1.0)
    sole = p.robot["sole"]
    # time warp s + a s (1 - s): the foot leaves faster than it lands (the trailing leg must not
    # stay behind the hip after lift-off); zero velocity and acceleration at both ends are kept
    a = p.gait["swing_warp"]
    sw = s + a * s * (1.0 - s)
    x = np.where(air, x_land + 2.0 * tm.L * _min_jerk(sw), x_land)
    z = np.where(air, sole + p.gait["swing_height"] * _bump(sw), sole)
    th = np.where(air, p.gait["swing_pitch"] * _bump(sw), 0.0)
    return x, z, th


def cog_height(p: GaitParams, tm: Timing, z_mean: float, t):
    """Whole-CoG height z_cog(t) and z_cog''(t): half-sine stance, parabolic flight, periodic with period T."""
    g = p.g
    A = g * tm.T * math.pi / (2.0 * tm.T_s)            # impulse of a step = m g T
    v0 = -0.5 * g * tm.T_f                              # touch-down vertical velocity (symmetric flight)
    w = math.pi / tm.T_s

    def raw(tau):
        st = tau <= tm.T_s
        zs = v0 * tau - 0.5 * g * tau ** 2 + (A / w) * (tau - np.sin(w * tau) / w)
        ddzs = -g + A * np.sin(w * np.minimum(tau, tm.T_s))
        zlo = v0 * tm.T_s - 0.5 * g * tm.T_s ** 2 + (A / w) * tm.T_s
        tf = tau - tm.T_s
        zf = zlo + (-v0) * tf - 0.5 * g * tf ** 2
        return np.where(st, zs, zf), np.where(st, ddzs, -g)

    grid = (np.arange(2000) + 0.5) * tm.T / 2000
    offset = z_mean - float(np.mean(raw(grid)[0]))
    tau = np.mod(np.asarray(t, float), tm.T)
    z, ddz = raw(tau)
    return z + offset, ddz


# --- the steady step of the simple model ----------------------------------------------------------
def simple_step(p: GaitParams, run: Run, consts: dict) -> dict:
    """One steady step of the simple model (Fig. 2), samples k = 0..N-1 at t = k dt (support ankle at x = 0)."""
    p = run_params(p, run)
    tm = timing(p, run)
    N, dt, g = tm.N, tm.dt, p.g
    m_t, m_p, m_f, I_w = consts["m_total"], consts["m_pend"], consts["m_foot"], consts["I_wheel"]
    k_ext = np.arange(-1, N + 1)
    t_ext = k_ext * dt
    fa = foot(p, tm, 0, t_ext)              # support foot of this step (leg 0 in step 0)
    fb = foot(p, tm, 1, t_ext)              # the other foot (lands at T at x = L)
    z_mean = consts["z_cog_stand"] - (p.robot["z_stand"] - p.gait["z_hip_mean"])
    z_cog_ext, ddz_cog_ext = cog_height(p, tm, z_mean, t_ext)
    sl = slice(1, N + 1)

    def d2(a):
        return (a[2:] - 2.0 * a[1:-1] + a[:-2]) / dt ** 2

    x_f = np.stack([fa[0], fb[0]])
    z_f = np.stack([fa[1], fb[1]])
    z_p_ext = (m_t * z_cog_ext - m_f * z_f.sum(axis=0)) / m_p           # vertical model (1), positions
    ddz_f = np.stack([d2(z_f[0]), d2(z_f[1])])
    # z_cog'' by the second difference of the sampled z_cog (as the full model's reaction is computed from
    # poses), exactly -g in flight (there z_cog is a parabola): at touch-down and lift-off the jump of the
    # stance profile's third derivative makes the difference exceed the analytic -g by dt A w / 6
    # (F_z about 15 N instead of 0 at 9 km/h)
    tau = t_ext[sl]
    flight = (tau > tm.T_s + 1e-9 * dt) & (tau < tm.T - 1e-9 * dt)   # the three samples on the parabola
    ddz_cog = np.where(flight, -g, d2(z_cog_ext))
    ddz_p = (m_t * ddz_cog - m_f * ddz_f.sum(axis=0)) / m_p               # (1)
    F_z = m_t * (g + ddz_cog)
    F_z = np.where(F_z > 1e-9 * m_t * g, F_z, 0.0)
    t = t_ext[sl]
    in_stance = t <= tm.T_s + 1e-12
    s = np.clip(t / tm.T_s, 0.0, 1.0)
    x_zmp = np.where(in_stance, p.gait["zmp_start"] + (p.gait["zmp_end"] - p.gait["zmp_start"]) * s,
                     tm.L + p.gait["zmp_start"])
    z_p = z_p_ext[sl]
    ddx_f = np.stack([d2(x_f[0]), d2(x_f[1])])
    # feet terms of the moment about (x_zmp, 0) and of the horizontal force
    M_feet = sum(m_f * (z_f[i][sl] * ddx_f[i] - (x_f[i][sl] - x_zmp) * (ddz_f[i] + g)) for i in range(2))
    F_feet = m_f * ddx_f.sum(axis=0)
    # cyclic second difference with the translation x(k + N) = x(k) + L
    D = -2.0 * np.eye(N) + np.eye(N, k=1) + np.eye(N, k=-1)
    D[0, -1] = D[-1, 0] = 1.0
    D /= dt ** 2
    off = np.zeros(N)
    off[0], off[-1] = -tm.L / dt ** 2, tm.L / dt ** 2
    wz = ddz_p + g
    # M = Mx x + Mt th + M0 ; F = Fx x + F0
    Mx = m_p * (z_p[:, None] * D) - np.diag(m_p * wz)
    M0 = m_p * z_p * off + m_p * wz * x_zmp + M_feet
    Mt = I_w * D
    Fx = m_p * D
    F0 = m_p * off + F_feet
    air = F_z <= 0.0
    Aeq = np.vstack([np.hstack([Mx, Mt]), np.hstack([Fx[air], np.zeros((air.sum(), N))])])
    beq = -np.concatenate([M0, F0[air]])
    # The stance forces are the free variables: with the moment equations (all samples) and F = 0 where
    # F_z = 0, fixing F on the stance samples fixes (x_pend, theta_wheel) (a square system), so the
    # quadratic program becomes a bounded least-squares problem in F (|F| <= w mu F_z).
    st = ~air
    # A constant flywheel angle changes no force: its mean is one more free variable (last column).
    n_st = int(st.sum())
    S_mat = np.vstack([Aeq, np.hstack([Fx[st], np.zeros((n_st, N))]),
                       np.hstack([np.zeros(N), np.full(N, 1.0 / N)])])
    rhs0 = np.concatenate([beq, -F0[st], [0.0]])
    E = np.zeros((2 * N + 1, n_st + 1))
    E[len(beq):, :] = np.eye(n_st + 1)
    sol, _, rank, _ = np.linalg.lstsq(S_mat, np.column_stack([rhs0, E]), rcond=None)
    if rank < 2 * N:
        raise RuntimeError(f"run '{run.name}': the steady-gait equations are singular (rank {rank} < {2 * N})")
    v_a, V_f = sol[:, 0], sol[:, 1:]
    Dth = np.hstack([np.zeros((N, N)), D * dt ** 2])
    Sel = np.hstack([np.zeros((N, N)), np.eye(N)])
    W = np.vstack([math.sqrt(p.gait["wheel_weight"]) * Sel, math.sqrt(p.gait["wheel_smooth"]) * Dth])
    # The stance forces are not all free: the equations without the mean row have one left null
    # vector u (periodic momentum: the horizontal impulse of a step is 0); u^T rhs = 0 is one
    # equality on F, kept by a heavily weighted row.
    S0 = S_mat[:-1]
    u = np.linalg.svd(S0)[0][:, -1]
    c_f = u @ E[:-1]
    d_f = -(u @ rhs0[:-1])
    scale = 1e6 * np.linalg.norm(W @ V_f, 2) / np.linalg.norm(c_f)
    lim = p.gait["w_mu"] * F_z
    A_ls = np.vstack([W @ V_f, scale * c_f])
    b_ls = np.concatenate([-(W @ v_a), [scale * d_f]])
    res = lsq_linear(A_ls, b_ls, bounds=(np.append(-lim[st], -np.inf), np.append(lim[st], np.inf)),
                     method="bvls", tol=1e-14)
    v = v_a + V_f @ res.x
    x_p, th_w = v[:N], v[N:]
    F_x = Fx @ x_p + F0
    M = Mx @ x_p + Mt @ th_w + M0
    excess = np.max(np.abs(F_x[st]) - lim[st]) if st.any() else 0.0
    if excess > 1e-6 * m_t * g:
        raise ParamError(f"{p.path}: run '{run.name}': no steady gait keeps the simple model's horizontal "
                         f"force within +-w mu F_z (excess {excess:.3g} N); allowed: a slower run, a longer "
                         "stance or a larger gait.w_mu")
    x_cog = (m_p * x_p + m_f * (x_f[0][sl] + x_f[1][sl])) / m_t
    return dict(t=t, x_zmp=x_zmp, F_z=F_z, F_x=F_x, M=M, ddz_pend=ddz_p, z_pend=z_p, x_pend=x_p,
                theta_wheel=th_w, z_cog=z_cog_ext[sl], ddz_cog=ddz_cog, x_cog=x_cog, timing=tm,
                qp_status=int(res.status), qp_iterations=int(res.nit), rank=int(rank), force_excess=float(max(excess, 0.0)))


# --- the run and the geometric mapping ------------------------------------------------------------
def _pam_simple(consts, x_p, x_f0, x_f1, x_cog, th_w):
    """Right side of Takenaka (23) without C_st: sum_i C_i m_i (x_i - x_cog) + I_wheel theta_wheel."""
    C_p, C_f = consts["C_pend"], consts["C_foot"]
    return (C_p * consts["m_pend"] * (x_p - x_cog) + C_f * consts["m_foot"] * (x_f0 - x_cog + x_f1 - x_cog)
            + consts["I_wheel"] * th_w)


def constants(p: GaitParams) -> dict:
    """Simple-model constants (Takenaka Sec. 2.1, 3.2) -- full_model.simple_constants, the numbers of the
    generated biped_full_constants.h -- plus what (23) needs: the upright posture's C_pend, C_foot
    (z_i - z_cog of the pendulum and foot masses) and C_st (both sides of (23) agree upright)."""
    M = model(p)
    fc = M.constants
    q = M.q_ref
    m_t, m_p = fc["m_total"], fc["m_pend"]
    m_f = fc["m_sup"]
    sole = p.robot["sole"]
    body, fr = (q[0], q[1], q[2]), (q[0], sole, 0.0)
    ln = M.links(body, fr, fr)
    if np.max(np.abs(ln.q - q)) > 1e-12:
        raise AssertionError("the IK does not reproduce the full model's reference posture")
    xc, zc = float(ln.xc), float(ln.zc)
    x_pend = (m_t * xc - 2.0 * m_f * fr[0]) / m_p
    z_pend = (m_t * zc - 2.0 * m_f * fr[1]) / m_p
    c = dict(m_total=m_t, m_pend=float(m_p), m_foot=float(m_f), I_wheel=float(fc["I_wheel"]),
             C_wheel=float(fc["C_wheel"]), Z_wheel=float(fc["Z_wheel"]), h_upright=float(fc["h"]),
             x_offset=float(q[0] - x_pend),
             z_offset=float(q[1] - z_pend), x_cog_stand=xc, z_cog_stand=zc, C_full=M.C_full)
    c["C_pend"] = z_pend - zc
    c["C_foot"] = sole - zc
    lhs = float(M.pseudo_angular_momentum(ln.q))
    rhs = _pam_simple(c, x_pend, fr[0], fr[0], xc, 0.0)
    c["C_st"] = float(lhs - rhs)                        # (23): both sides agree at the upright posture
    return c


def residuals(p: GaitParams, consts: dict, body, f0, f1, z_cog, x_cog, pam_target):
    """Constraints 1, 2, 3 (Takenaka Sec. 2.1, App. A (23)) of one sample: full minus simple; and the knees."""
    M = model(p)
    ln = M.links(body, f0, f1)
    pam = M.pseudo_angular_momentum(ln.q)
    return np.array([ln.zc - z_cog, ln.xc - x_cog, pam - pam_target]), ln


def build_run(p: GaitParams, run: Run, consts: dict | None = None) -> dict:
    """The whole run: the steady step of the simple model repeated `steps` times, mapped to beta_0 (2)
    and alpha_0 (constraints 1-3).  The mapping is solved on one step (samples 0..N) and repeated: the
    simple model's step is periodic, and so is the mapping's solution (constraint 3 of ours by its
    periodic boundary condition, the others sample by sample)."""
    consts = consts or constants(p)
    p = run_params(p, run)
    M = model(p)
    one = simple_step(p, run, consts)
    tm = one["timing"]
    N, S = tm.N, run.steps
    k_all = np.arange(N * S)
    t = k_all * tm.dt
    step = k_all // N
    shift = step * tm.L
    rep = lambda a: np.tile(a, S)                         # noqa: E731
    feet = [foot(p, tm, leg, t) for leg in (0, 1)]
    x_p = rep(one["x_pend"]) + shift
    z_p = rep(one["z_pend"])
    th_w = rep(one["theta_wheel"])
    x_cog = rep(one["x_cog"]) + shift
    z_cog = rep(one["z_cog"])
    x_zmp = rep(one["x_zmp"]) + shift
    F_z = rep(one["F_z"])
    support = step % 2
    x_sup = np.where(support == 0, feet[0][0], feet[1][0])
    # support polygon: the support ankle's footprint (in flight the next support's, unused: ranges [0, 0])
    x_next = (step + 1) * tm.L
    stance = F_z > 0.0
    x_ank = np.where(stance | (np.mod(t, tm.T) <= tm.T_s), x_sup, x_next)
    b0 = np.stack([x_p + consts["x_offset"], z_p + consts["z_offset"], th_w])        # (2)
    pam_target = _pam_simple(consts, x_p, feet[0][0], feet[1][0], x_cog, th_w) + consts["C_st"]

    # one step and the first sample of the next one (samples 0..N)
    t1 = np.arange(N + 1) * tm.dt
    feet1 = [foot(p, tm, leg, t1) for leg in (0, 1)]
    x_cog1 = np.append(one["x_cog"], one["x_cog"][0] + tm.L)
    z_cog1 = np.append(one["z_cog"], one["z_cog"][0])
    pam1 = np.append(pam_target[:N], pam_target[0] + 0.0)
    try:
        # alpha_0 with constraint 3 = (23): the paper's mapping, kept as p0_* in the gait file
        plain, it_p, res_p, parts = map_alpha0(p, consts, run, b0[:, :1], feet1, z_cog1, x_cog1, pam1)
        info = dict(newton_iterations_plain=int(it_p.max()), newton_residual_plain=float(res_p.max()))
        mode = run.constraint3 or p.gait["constraint3"]
        if mode == "pseudo":
            # the paper's mapping: alpha_0 = the (23) motion; the file's newton_residual column holds
            # constraints 1, 2 [m], the header's newton_residual_am_max (23)'s [kg m^2]
            a1, iters, resid = plain, it_p, parts["residual_cog"]
            info.update(newton_residual_am=float(parts["residual_pam"][:N].max()))
        elif mode == "approximate":
            # (23) plus D(t), the periodic double integral of the angular-momentum rate about the CoG that
            # (23) leaves out (the full model's on the (23) alpha_0 minus the simple model's), one pass:
            # an approximate relation in the sense of App. A's last paragraph (issue 8's first mapping)
            tiled = np.tile(plain[:, :N], S)
            tiled[0] += shift
            D = am_correction(p, consts, tm, tiled, feet, x_p, z_p, th_w, x_cog, z_cog)
            if np.max(np.abs(D[N:2 * N] - D[:N])) > 1e-9 * max(1.0, np.max(np.abs(D))):
                raise MappingError("the angular-momentum correction is not periodic over one step")
            a1, iters, resid, _ = map_alpha0(p, consts, run, plain[:, :1], feet1, z_cog1, x_cog1,
                                             pam1 - np.append(D[:N], D[0]))
            info.update(approximate=True)
        else:                               # "centroidal"
            x_pend1 = np.append(one["x_pend"], one["x_pend"][0] + tm.L)
            z_pend1 = np.append(one["z_pend"], one["z_pend"][0])
            th_w1 = np.append(one["theta_wheel"], one["theta_wheel"][0])
            a1, iters, resid, am = map_alpha0_am(p, consts, run, plain, feet1, z_cog1, x_cog1, x_pend1, z_pend1,
                                                 th_w1, pam1)
            info.update(am)
    except MappingError as e:
        raise ParamError(f"{p.path}: run '{run.name}': {e}; allowed: a gait the legs reach (gait.z_hip_mean "
                         "lower, or a shorter stance)") from None
    a0 = np.tile(a1[:, :N], S)
    a0[0] += shift
    a0_plain = np.tile(plain[:, :N], S)
    a0_plain[0] += shift
    iters, resid = rep(iters[:N]), rep(resid[:N])

    # beta_0 and both alpha_0 must be reachable with a bent knee
    knee_min = np.inf
    for name, mo in (("beta_0", b0), ("alpha_0", a0), ("alpha_0 by (23)", a0_plain)):
        ln = M.links(tuple(mo), tuple(feet[0]), tuple(feet[1]))
        if not ln.reachable:
            raise ParamError(f"{p.path}: run '{run.name}': {name} leaves the legs' reach; allowed: a gait the legs "
                             "reach (gait.z_hip_mean lower, or a shorter stance)")
        if name == "beta_0":
            knee_min_b0 = float(np.min(ln.knees))
        else:
            knee_min = min(knee_min, float(np.min(ln.knees)))
        if name == "alpha_0":
            pam_a0 = M.pseudo_angular_momentum(ln.q)
    if min(knee_min, knee_min_b0) < p.gait["knee_min"]:
        raise ParamError(f"{p.path}: run '{run.name}': the knee stretches to {min(knee_min, knee_min_b0):.3f} rad; "
                         f"allowed: >= gait.knee_min = {p.gait['knee_min']:g} (shorter stance or lower hip)")
    return dict(run=run, timing=tm, consts=consts, one=one, t=t, step=step, k=k_all % N, support=support,
                stance=stance.astype(int), x_zmp=x_zmp, F_z=F_z, ddz_pend=rep(one["ddz_pend"]),
                x_sup_min=x_ank + p.robot["heel"], x_sup_max=x_ank + p.robot["toe"], x_cog=x_cog, z_cog=z_cog,
                x_pend=x_p, z_pend=z_p, theta_wheel=th_w, beta0=b0, alpha0=a0, feet=feet,
                newton_iterations=iters, newton_residual=resid, knee_min=float(knee_min),
                knee_min_beta0=knee_min_b0, pam_target=pam_target, am_correction=pam_a0 - pam_target,
                alpha0_plain=a0_plain, mapping=info)


_EPS = 1e-7
_STEPS = np.hstack([np.zeros((3, 1)), _EPS * np.eye(3), -_EPS * np.eye(3)])          # (3, 7)


def _newton(res, guess, tol, what, k):
    """Newton's method on the three constraints of one sample; res(b) -> (R (3, 7), links) at the pose
    b[:, 0] and its six central-difference displacements (one vectorized evaluation).  Returns
    (pose, iterations, residual (3,), links)."""
    q = np.array(guess, float)
    for it in range(0, 21):
        R, ln = res(tuple(q[:, None] + _STEPS))
        r = R[:, 0]
        if np.all(np.abs(r) < tol):
            return q, it, r, ln
        J = (R[:, 1:4] - R[:, 4:7]) / (2 * _EPS)
        q = q - np.linalg.solve(J, r)
    raise MappingError(f"{what} did not converge at sample {k} (|r| = {np.max(np.abs(r)):.3g})")


class MappingError(ValueError):
    """The mapping has no solution the legs reach (reported as a ParamError naming the run)."""


def map_alpha0(p: GaitParams, consts: dict, run: Run, start, feet, z_cog, x_cog, pam_target):
    """Constraints 1-3 with constraint 3 = Takenaka (23), per sample by Newton's method (central-difference
    Jacobian), warm-started from the previous sample's solution (the first from start[:, 0]); returns
    (alpha_0 (3, n), iterations, max |residual| of the three, info: least knee angle, the residuals of
    constraints 1, 2 [m] and of (23) [kg m^2] per sample)."""
    M = model(p)
    n = len(z_cog)
    a0 = np.empty((3, n))
    iters = np.zeros(n, int)
    resid = np.zeros(n)
    r_cog, r_pam = np.zeros(n), np.zeros(n)
    knee_min = np.inf
    guess = np.array(start[:, 0], float)
    for k in range(n):
        f0 = tuple(f[k] for f in feet[0])
        f1 = tuple(f[k] for f in feet[1])

        def res(b, k=k, f0=f0, f1=f1):
            ln = M.links(b, f0, f1)
            return np.array([ln.zc - z_cog[k], ln.xc - x_cog[k], M.pseudo_angular_momentum(ln.q) - pam_target[k]]), ln
        q, it, r, ln = _newton(res, guess, (1e-11, 1e-11, 1e-11), "the mapping (23)", k)
        if not np.all(np.abs(ln.cos_knee[:, 0]) <= 1.0):
            raise MappingError(f"alpha_0 by (23) leaves the legs' reach at sample {k}")
        a0[:, k] = q
        iters[k] = it
        resid[k] = float(np.max(np.abs(r)))
        r_cog[k], r_pam[k] = max(abs(r[0]), abs(r[1])), abs(r[2])
        guess = q
        knee_min = min(knee_min, float(np.min(ln.knees[:, 0])))
    return a0, iters, resid, dict(knee_min=float(knee_min), residual_cog=r_cog, residual_pam=r_pam)


def simple_am(consts: dict, x_pend, z_pend, feet, x_cog, z_cog, theta_wheel, dt: float):
    """The simple model's (Fig. 2) discrete angular momentum about its CoG between consecutive samples
    (n - 1,): pendulum mass, the two foot masses at the ankles, flywheel (gait_kinematics.point_mass_am)."""
    xs = np.stack([x_pend, feet[0][0], feet[1][0]])
    zs = np.stack([z_pend, feet[0][1], feet[1][1]])
    ms = [consts["m_pend"], consts["m_foot"], consts["m_foot"]]
    return point_mass_am(ms, xs[:, :-1], zs[:, :-1], xs[:, 1:], zs[:, 1:], x_cog[:-1], z_cog[:-1], x_cog[1:],
                         z_cog[1:], consts["I_wheel"], theta_wheel[:-1], theta_wheel[1:], dt)


def map_alpha0_am(p: GaitParams, consts: dict, run: Run, start, feet, z_cog, x_cog, x_pend, z_pend, theta_wheel,
                  pam_target):
    """alpha_0 by constraints 1, 2 and constraint 3 of ours ("centroidal", beyond the paper), on one steady
    step (samples 0..N; N is the first of the next step):

    constraint 3 (ours): H_full(k - 1/2) = H_smpl(k - 1/2) + c, the full model's discrete angular momentum
    about its CoG (gait_kinematics.GaitModel.centroidal_am) equals the simple model's (simple_am) up to a
    constant c.  With constraints 1 and 2 (the same CoG) the full model's ground-reaction moment by central
    differences then equals the simple model's about every floor point, sample by sample: what Appendix A
    wants of (23) (the full model's angular momentum about the CoG that of the simple model), without its
    approximation.  It fixes theta_b's rate, so theta_b(0) and c are free: periodicity fixes one,
    theta_b(N) = theta_b(0), and (23) on average the other: the mean over the step of (23)'s residual is 0
    (the paper's relation sets the level, ours the motion).

    Per sample: Newton's method on the three constraints given the previous sample, warm-started from it;
    around it: Newton's method on (theta_b(0), c) with a finite-difference Jacobian (shooting), started
    from the (23) solution ``start`` (3, N + 1).  Returns (alpha_0 (3, N + 1), iterations, max |residual|
    of constraints 1, 2 [m], info: shooting iterations and residuals, c, max constraint-3 residual)."""
    M = model(p)
    dt = p.dt
    n = len(z_cog)
    H_s = simple_am(consts, x_pend, z_pend, feet, x_cog, z_cog, theta_wheel, dt)
    tol = (1e-11, 1e-11, 1e-10)            # m, m, kg m^2/s

    def sweep(theta0, c):
        b = np.empty((3, n))
        iters = np.zeros(n, int)
        rc = np.zeros(n)
        ra = 0.0
        guess = np.array(start[:, 0], float)
        prev = None
        for k in range(n):
            f0 = tuple(f[k] for f in feet[0])
            f1 = tuple(f[k] for f in feet[1])

            def res(bb, k=k, f0=f0, f1=f1, prev=prev):
                ln = M.links(bb, f0, f1)
                r3 = bb[2] - theta0 if prev is None else M.centroidal_am(prev, ln, dt) - H_s[k - 1] - c
                return np.array([ln.zc - z_cog[k], ln.xc - x_cog[k], r3]), ln
            q, it, r, ln = _newton(res, guess, tol, "the mapping (angular momentum)", k)
            if not np.all(np.abs(ln.cos_knee[:, 0]) <= 1.0):
                raise MappingError(f"alpha_0 leaves the legs' reach at sample {k}")
            b[:, k], iters[k], rc[k] = q, it, max(abs(r[0]), abs(r[1]))
            if prev is not None:
                ra = max(ra, abs(r[2]))
            prev = M.links(tuple(q[:, None]), tuple(np.atleast_1d(v) for v in f0), tuple(np.atleast_1d(v) for v in f1))
            guess = q
        ln = M.links(tuple(b[:, :-1]), tuple(f[:-1] for f in feet[0]), tuple(f[:-1] for f in feet[1]))
        e = np.array([b[2, -1] - b[2, 0], np.mean(M.pseudo_angular_momentum(ln.q) - pam_target[:-1])])
        return e, b, iters, rc, ra
    v = np.array([start[2, 0], 0.0])
    h = 1e-6
    for outer in range(12):
        e, b, iters, rc, ra = sweep(*v)
        if np.all(np.abs(e) < 1e-10):
            break
        J = np.column_stack([(sweep(*(v + h * d))[0] - e) / h for d in np.eye(2)])
        v = v - np.linalg.solve(J, e)
    else:
        raise MappingError(f"the periodic mapping (angular momentum) did not converge "
                           f"(theta_b(N) - theta_b(0) = {e[0]:.3g} rad, mean (23) residual {e[1]:.3g})")
    info = dict(shooting_iterations=outer, periodic_residual=float(abs(e[0])), pam_mean_residual=float(abs(e[1])),
                am_offset=float(v[1]), newton_residual_am=float(ra))
    return b, iters, rc, info


def _cyclic_d2(n: int, dt: float) -> np.ndarray:
    D = -2.0 * np.eye(n) + np.eye(n, k=1) + np.eye(n, k=-1)
    D[0, -1] = D[-1, 0] = 1.0
    return D / dt ** 2


def am_correction(p: GaitParams, consts: dict, tm: Timing, a0, feet, x_p, z_p, th_w, x_cog, z_cog):
    """Constraint 3 "approximate" (ours, issue 8's first mapping): the target of (23) less D(t), D'' = R_full -
    R_smpl, periodic over two steps, zero mean; R = (angular-momentum rate about the CoG) - (pseudo angular
    momentum (23))'' of each model, the full model's on alpha_0 ``a0`` (central differences on the steady
    steps 2 and 3, then repeated over the run)."""
    M, dt, N2 = model(p), tm.dt, 2 * tm.N
    seg = slice(2 * tm.N - 1, 4 * tm.N + 1)             # two steady steps and one sample either side
    ln = M.links(tuple(a[seg] for a in a0), tuple(f[seg] for f in feet[0]), tuple(f[seg] for f in feet[1]))
    x, z, th, xc, zc = ln.x, ln.z, ln.th, ln.xc, ln.zc

    def d2(a):
        return (a[..., 2:] - 2 * a[..., 1:-1] + a[..., :-2]) / dt ** 2
    m, I = M.masses[:, None], M.inertias[:, None]
    mid = (slice(None), slice(1, -1))
    rate_full = (m * ((z[mid] - zc[1:-1]) * (d2(x) - d2(xc)) - (x[mid] - xc[1:-1]) * (d2(z) - d2(zc)))
                 + I * d2(th)).sum(0)
    pam_full = M.pseudo_angular_momentum(ln.q)
    R_full = rate_full - d2(pam_full)
    # simple model: pendulum and the two foot point masses, flywheel
    xs = np.stack([x_p[seg], feet[0][0][seg], feet[1][0][seg]])
    zs = np.stack([z_p[seg], feet[0][1][seg], feet[1][1][seg]])
    ms = np.array([consts["m_pend"], consts["m_foot"], consts["m_foot"]])[:, None]
    xcs, zcs = x_cog[seg], z_cog[seg]
    rate_s = (ms * ((zs[mid] - zcs[1:-1]) * (d2(xs) - d2(xcs)) - (xs[mid] - xcs[1:-1]) * (d2(zs) - d2(zcs)))).sum(0) \
        + consts["I_wheel"] * d2(th_w[seg])
    pam_s = _pam_simple(consts, x_p[seg], feet[0][0][seg], feet[1][0][seg], xcs, th_w[seg])
    R_s = rate_s - d2(pam_s)
    r = R_full - R_s
    r = r - r.mean()
    A = np.vstack([_cyclic_d2(N2, dt), np.full(N2, 1.0 / N2)])
    D = np.linalg.lstsq(A, np.append(r, 0.0), rcond=None)[0]
    return np.resize(D, len(z_cog))


# --- the gait file --------------------------------------------------------------------------------
COLUMNS = [
    ("t", "s"), ("step", "-"), ("k", "-"), ("support", "-"), ("stance", "-"), ("x_zmp", "m"), ("F_z", "N"),
    ("ddz_pend", "m/s^2"), ("x_sup_min", "m"), ("x_sup_max", "m"), ("x_cog", "m"), ("z_cog", "m"),
    ("x_pend_smpl", "m"), ("z_pend_smpl", "m"), ("theta_wheel_smpl", "rad"),
    ("b0_x_body", "m"), ("b0_z_body", "m"), ("b0_theta_body", "rad"),
    ("a0_x_body", "m"), ("a0_z_body", "m"), ("a0_theta_body", "rad"),
    ("p0_x_body", "m"), ("p0_z_body", "m"), ("p0_theta_body", "rad"),
    ("foot0_x", "m"), ("foot0_z", "m"), ("foot0_theta", "rad"),
    ("foot1_x", "m"), ("foot1_z", "m"), ("foot1_theta", "rad"),
    ("newton_iterations", "-"), ("newton_residual", "m"), ("am_correction", "kg m^2"),
]
# The compensation gains (params/biped.toml) travel with the gait, so that the file is all a loop needs.
GAIN_KEYS = [("T_conv", "control"), ("T_target", "control"), ("wheel_omega", "control"), ("wheel_zeta", "control"),
             ("K_M", "control"), ("w_mu", "limits"), ("zmp_margin", "limits")]
HEADER_KEYS = ["dt", "g", "speed", "T_step", "T_flight", "n_step", "steps", "m_total", "m_pend", "h",
               "I_wheel", "C_wheel", *[k for k, _ in GAIN_KEYS], "F_bias_current",
               *[f"robot.{k}" for k in ROBOT_KEYS]]
# Further header keys, not read by sim_biped_run (it ignores keys it does not know): Z_wheel (the z_b
# part of the CoG-keeping body tilt of I_wheel, C_wheel), h_upright (the full model's h).
EXTRA_KEYS = ["Z_wheel", "h_upright"]
# and the mapping's figures: constraint3_am (1: "centroidal", ours), constraint3_approx (1: (23) + the
# periodic correction; both 0: (23)), Newton's iterations and
# residuals per sample (max over the run; constraints 1, 2 in m, 3 in kg m^2/s), the shooting's
# iterations and residuals (theta_b(N) - theta_b(0) [rad], mean (23) residual [kg m^2]), c = am_offset
# [kg m^2/s], and Newton's iterations and residual of the (23) mapping (p0_*)
MAPPING_KEYS = ["constraint3_am", "constraint3_approx", "newton_iterations_max", "newton_residual_cog_max",
                "newton_residual_am_max",
                "shooting_iterations", "periodic_residual", "pam_mean_residual", "am_offset",
                "newton_iterations_plain_max", "newton_residual_plain_max"]
FORMAT = "invpend-codegen biped gait v1"


def gait_rows(g: dict) -> np.ndarray:
    f0, f1 = g["feet"]
    cols = [g["t"], g["step"], g["k"], g["support"], g["stance"], g["x_zmp"], g["F_z"], g["ddz_pend"],
            g["x_sup_min"], g["x_sup_max"], g["x_cog"], g["z_cog"], g["x_pend"], g["z_pend"], g["theta_wheel"],
            *g["beta0"], *g["alpha0"], *g["alpha0_plain"], *f0, *f1, g["newton_iterations"], g["newton_residual"],
            g["am_correction"]]
    return np.column_stack(cols)


def header_values(p: GaitParams, g: dict, gains: dict) -> dict:
    tm, c, run = g["timing"], g["consts"], g["run"]
    vals = dict(dt=tm.dt, g=p.g, speed=run.speed_kmh / 3.6, T_step=tm.T, T_flight=tm.T_f, n_step=tm.N,
                steps=run.steps, m_total=c["m_total"], m_pend=c["m_pend"], h=float(np.mean(g["one"]["z_pend"])),
                I_wheel=c["I_wheel"], C_wheel=c["C_wheel"], F_bias_current=0.0, Z_wheel=c["Z_wheel"],
                h_upright=c["h_upright"], **gains)
    mp = g["mapping"]
    vals.update(constraint3_am=float("am_offset" in mp), constraint3_approx=float("approximate" in mp),
                newton_iterations_max=int(g["newton_iterations"].max()),
                newton_residual_cog_max=float(g["newton_residual"].max()),
                newton_residual_am_max=mp.get("newton_residual_am", 0.0),
                shooting_iterations=mp.get("shooting_iterations", 0), periodic_residual=mp.get("periodic_residual", 0.0),
                pam_mean_residual=mp.get("pam_mean_residual", 0.0), am_offset=mp.get("am_offset", 0.0),
                newton_iterations_plain_max=mp["newton_iterations_plain"],
                newton_residual_plain_max=mp["newton_residual_plain"])
    vals.update({f"robot.{k}": p.robot[k] for k in ROBOT_KEYS})
    return vals


def gains_of(biped: Path) -> dict:
    bp = read_toml(biped)
    return {k: float(bp[sec][k]) for k, sec in GAIN_KEYS}


def write_gait(path: Path, p: GaitParams, g: dict, gains: dict) -> None:
    """The gait file: '# key = value' header lines, one 'name[unit]' column line, one row per sample."""
    vals = header_values(p, g, gains)
    lines = [f"# {FORMAT}", f"# run = {g['run'].name}"]
    lines += [f"# {k} = {float(vals[k])!r}" for k in HEADER_KEYS + EXTRA_KEYS + MAPPING_KEYS]
    lines.append(",".join(f"{n}[{u}]" for n, u in COLUMNS))
    for row in gait_rows(g):
        lines.append(",".join(repr(float(v)) for v in row))
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text("\n".join(lines) + "\n")
    tmp.replace(path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive.biped.gait", description=__doc__.splitlines()[0])
    ap.add_argument("--params", type=Path, default=Path("params/biped_gait.toml"))
    ap.add_argument("--biped", type=Path, default=Path("params/biped.toml"))
    ap.add_argument("--full", type=Path, default=Path("params/biped_full.toml"), help="full-model description")
    ap.add_argument("--out", type=Path, required=True, help="folder of the gait files")
    ap.add_argument("--run", action="append", help="only these runs")
    args = ap.parse_args(argv)
    try:
        p = load(args.params, args.biped, args.full)
        gains = gains_of(args.biped)
        consts = constants(p)
        built = [build_run(p, run, consts) for run in p.runs if not args.run or run.name in args.run]
        for g in built:                     # all runs built before any file is written
            run = g["run"]
            write_gait(args.out / f"{run.name}.csv", p, g, gains)
            print(f"gait {run.name}: {run.speed_kmh:g} km/h, {g['timing'].N} samples/step x {run.steps}, "
                  f"L = {g['timing'].L:.3f} m, knee >= {min(g['knee_min'], g['knee_min_beta0']):.3f} rad, "
                  f"Newton <= {g['newton_iterations'].max()} it, |r| <= {g['newton_residual'].max():.1e} m"
                  + (f", {g['mapping']['newton_residual_am']:.1e} kg m^2/s; shooting "
                     f"{g['mapping']['shooting_iterations']} it, c = {g['mapping']['am_offset']:.4f} kg m^2/s"
                     if "am_offset" in g["mapping"] else ""))
    except (ParamError, KeyError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())

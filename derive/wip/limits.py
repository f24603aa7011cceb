"""The robot's limits (issue 10 part 2; Kimura Sec. 7's future work).

A stand-up trajectory psi(t) fixes everything else through the model:
theta_w'' by the constraint (19), theta_w' and theta_w by integrating it
from rest, the wheel torque by the inverse dynamics (21), the motor voltage
by the double-motor drive of Fig. 8, and the floor's force on the wheel by
Newton for the whole robot (:func:`contact_forces`, derived here from the
CoG position of Kimura (2)).  :func:`profile` evaluates all of them along a
trajectory and :func:`violations` compares their peaks with ``[limits]`` of
params/wip.toml:

    |tau_w| <= limits.tau_w                 wheel torque, both wheels [N m]
    |v_motor| <= limits.voltage             each motor, V_bias included [V]
    |psi'| <= limits.gyro_rate              the gyro's measurable rate [rad/s]
    |F_t| <= limits.mu F_n, F_n > 0         floor friction (no slip, no lift-off)
    |r_w theta_w| <= limits.floor           free floor from the seat [m]

Feasible stand-up times form an interval per seated angle: a short t_f needs
torque and friction, a long one travels far (the wheels accelerate for as
long as the body leans).  :func:`feasible_interval` finds it; the emitted
table (wip_limits.h) lets ``wip_controller_init_config`` reject a request the
robot cannot fly, and :func:`check_cases` rejects a ``[[case]]`` at
generation time with the limit that binds and by how much.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp

from . import exact_stop
from . import kimura as m
from . import trajectory as traj
from ..params import ParamError, positive

SCHEMA = {
    "tau_w": positive("N m", "peak wheel torque (both wheels) a stand-up may plan; <= control.tau_max"),
    "voltage": positive("V", "peak |motor voltage| a stand-up may plan (V_bias included); <= motor.V_supply"),
    "gyro_rate": positive("rad/s", "largest body rate the gyro measures; <= 32767 sensors.gyro_lsb"),
    "mu": positive("-", "floor friction coefficient: the wheel slips beyond |F_t| = mu F_n"),
    "floor": positive("m", "free floor from the seat, forward and backward: |r_w theta_w| <= floor"),
}
NAMES = {"tau_w": "wheel torque", "voltage": "motor voltage", "gyro_rate": "gyro rate",
         "mu": "friction |F_t|/F_n", "floor": "floor distance"}
UNITS = {k: v.unit for k, v in SCHEMA.items()}
CODES = {"tau_w": 1, "voltage": 2, "gyro_rate": 4, "mu": 8, "floor": 16}   # WIP_LIMIT_BIND_* bits

# The feasible t_f interval is searched over [T_F_LOW, T_F_HIGH] s; the emitted table covers
# |psi_0| <= TABLE_PSI_MAX in TABLE_NODES equal steps (beyond it a request is rejected).
T_F_LOW, T_F_HIGH = 0.05, 60.0
TABLE_PSI_MAX = 0.6
TABLE_NODES = 25
SAMPLES = 401          # points of a profile over [0, t_f]
T_F_REL_TOL = 5e-4     # bisection of the interval's ends
TABLE_MARGIN = 2e-3    # the emitted t_min is raised, t_max lowered, by this (relative)


def check_section(path, limits: dict, control: dict, motor: dict, sensors: dict) -> None:
    """Limits may not exceed what the hardware model allows."""
    caps = {"tau_w": (control["tau_max"], "control.tau_max"), "voltage": (motor["V_supply"], "motor.V_supply"),
            "gyro_rate": (32767 * sensors["gyro_lsb"], "32767 sensors.gyro_lsb")}
    for k, (cap, what) in caps.items():
        if limits[k] > cap:
            raise ParamError(f"{path}: key 'limits.{k}': value {limits[k]!r} is out of range; "
                             f"allowed: <= {what} = {cap:g} [{UNITS[k]}]")


@lru_cache(maxsize=None)
def contact_forces() -> tuple[sp.Expr, sp.Expr]:
    """(F_t, F_n): the floor's horizontal and vertical force on the robot, in (q, q', q'').

    Newton for the whole robot: the horizontal momentum changes by F_t only, the vertical one by
    F_n - (M_g + m_w) g.  CoG of the body, Kimura (2): body_transform applied to (0, 0, l_g);
    the wheel centre at x_c = r_w theta_w (rolling without slip).
    """
    tt = sp.Symbol("t", real=True)
    psi_f, th_f = sp.Function("psi")(tt), sp.Function("theta_w")(tt)
    x_c = m.r_w * th_f
    cog = m.body_transform(psi_f, x_c) * sp.Matrix([0, 0, m.l_g, 1])
    x_g, z_g = cog[0], cog[2]
    F_t = m.M_g * sp.diff(x_g, tt, 2) + m.m_w * sp.diff(x_c, tt, 2)
    F_n = (m.M_g + m.m_w) * m.g + m.M_g * sp.diff(z_g, tt, 2)
    subs = {sp.diff(psi_f, tt, 2): m.ddpsi, sp.diff(th_f, tt, 2): m.ddtheta_w,
            sp.diff(psi_f, tt): m.dpsi, sp.diff(th_f, tt): m.dtheta_w, psi_f: m.psi, th_f: m.theta_w}
    return sp.simplify(F_t.subs(subs)), sp.simplify(F_n.subs(subs))


@lru_cache(maxsize=None)
def _symbolic_fns():
    args = (m.psi, m.dpsi, m.ddpsi, m.dtheta_w, m.ddtheta_w, *m.PARAMETERS)
    F_t, F_n = contact_forces()
    return (sp.lambdify(args, m.constraint_theta_w_dd(), "numpy"),
            sp.lambdify(args, m.inverse_dynamics(), "numpy"),
            sp.lambdify(args, F_t, "numpy"), sp.lambdify(args, F_n, "numpy"))


@lru_cache(maxsize=None)
def _shape(order: int):
    """Normalized psi / psi_0 in s and its two s-derivatives, numpy (order 5, 6; 0: the stop family in lam)."""
    if order == 0:
        p6, b = exact_stop.family_normalized()
        e = p6 + exact_stop.lam * b
    else:
        e = traj.normalized(traj.TRAJECTORIES[order]())
    return tuple(sp.lambdify((traj.s, exact_stop.lam), sp.diff(e, traj.s, k), "numpy") for k in range(3))


@dataclass(frozen=True)
class Robot:
    """What a limits check needs of params/wip.toml."""
    plant: tuple        # sorted items of WipParams.plant (Kimura Table 2)
    motor: tuple        # sorted items of [motor]
    limits: tuple       # sorted items of [limits]

    @staticmethod
    def of(params) -> "Robot":
        return Robot(tuple(sorted(params.plant.items())), tuple(sorted(params.motor.items())),
                     tuple(sorted(params.limits.items())))


def _cumulative(y: np.ndarray, dt: float) -> np.ndarray:
    """Cumulative integral from 0 (trapezoid with the end-slope correction: O(h^4) for smooth y)."""
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * dt * (y[1:] + y[:-1]))
    dy = np.gradient(y, dt, edge_order=2)
    out[1:] -= dt**2 / 12.0 * (dy[1:] - dy[0])
    return out


def profile(robot: Robot, order: int, psi_0: float, t_f: float, lam: float = 0.0, n: int = SAMPLES) -> dict:
    """Every limited quantity along a trajectory over [0, t_f] (order 5: (22), 6: (27), 0: the stop
    family with ``lam``), from rest at psi_0: arrays t, psi, dpsi, ddpsi, ddtheta_w (19), dtheta_w,
    theta_w, tau_w (21), voltage (Fig. 8, peak of the motor pair), F_t, F_n."""
    p = dict(robot.plant)
    mo = dict(robot.motor)
    pv = [p[str(sym)] for sym in m.PARAMETERS]
    c19, id21, ft, fn = _symbolic_fns()
    s = np.linspace(0.0, 1.0, n)
    t = s * t_f
    shape = _shape(order)
    psi = psi_0 * shape[0](s, lam) * np.ones_like(s)
    dpsi = psi_0 * shape[1](s, lam) / t_f * np.ones_like(s)
    ddpsi = psi_0 * shape[2](s, lam) / t_f**2 * np.ones_like(s)
    zero = np.zeros_like(s)
    ddth = c19(psi, dpsi, ddpsi, zero, zero, *pv)
    dt = t_f / (n - 1)
    dth = _cumulative(ddth, dt)
    th = _cumulative(dth, dt)
    tau = id21(psi, dpsi, ddpsi, dth, zero, *pv)
    speed = p["gamma"] * (dth - dpsi)                   # motor shaft relative to the body
    v = mo["R_a"] * tau / (4.0 * p["gamma"] * mo["k_t"]) + mo["k_e"] * speed
    return {"t": t, "psi": psi, "dpsi": dpsi, "ddpsi": ddpsi, "ddtheta_w": ddth, "dtheta_w": dth, "theta_w": th,
            "tau_w": tau, "voltage": np.abs(v) + mo["V_bias"],
            "F_t": ft(psi, dpsi, ddpsi, dth, ddth, *pv), "F_n": fn(psi, dpsi, ddpsi, dth, ddth, *pv)}


def peaks(robot: Robot, prof: dict) -> dict:
    """Peak of each limited quantity (keys of SCHEMA; mu: the friction ratio |F_t| / F_n, inf on lift-off)."""
    p = dict(robot.plant)
    F_n = prof["F_n"]
    ratio = np.where(F_n > 0, np.abs(prof["F_t"]) / np.where(F_n > 0, F_n, 1.0), np.inf)
    return {"tau_w": float(np.max(np.abs(prof["tau_w"]))), "voltage": float(np.max(prof["voltage"])),
            "gyro_rate": float(np.max(np.abs(prof["dpsi"]))), "mu": float(np.max(ratio)),
            "floor": float(np.max(np.abs(p["r_w"] * prof["theta_w"])))}


def violations(robot: Robot, pk: dict) -> dict:
    """{limit: peak / bound} of every limit a trajectory's peaks exceed."""
    lim = dict(robot.limits)
    return {k: pk[k] / lim[k] for k in SCHEMA if not pk[k] <= lim[k]}


def stop_lambda(robot: Robot, psi_0: float, t_f: float) -> float:
    """lambda of the exact stop (theta_w'(t_f) = 0), by Newton on the same Gauss-Legendre residual the
    C solves (exact_stop), here in numpy: the emitted table must describe the trajectory the target flies."""
    p = dict(robot.plant)
    pv = [p[str(sym)] for sym in m.PARAMETERS]
    c19 = _symbolic_fns()[0]
    x, w = np.polynomial.legendre.leggauss(exact_stop.QUADRATURE_NODES)
    s, w = (x + 1.0) / 2.0, w / 2.0
    shape = _shape(0)
    zero = np.zeros_like(s)

    def F(lam):
        psi = psi_0 * shape[0](s, lam)
        return t_f * float(np.sum(w * c19(psi, psi_0 * shape[1](s, lam) / t_f, psi_0 * shape[2](s, lam) / t_f**2,
                                          zero, zero, *pv)))
    lam = 0.0
    for _ in range(30):
        f0 = F(lam)
        d = (F(lam + 1e-6) - F(lam - 1e-6)) / 2e-6
        step = f0 / d
        lam -= step
        if abs(step) < 1e-13:
            break
    if not (abs(F(lam)) < 1e-9 and np.isfinite(lam)):
        raise ValueError(f"no stop trajectory for psi_0 = {psi_0}, t_f = {t_f}")
    return lam


def evaluate(robot: Robot, order: int, psi_0: float, t_f: float) -> tuple[dict, dict, float]:
    """(profile, peaks, lambda) of a request; order 0 is the exact stop."""
    lam = stop_lambda(robot, psi_0, t_f) if order == 0 else 0.0
    prof = profile(robot, order, psi_0, t_f, lam)
    return prof, peaks(robot, prof), lam


def _feasible(robot: Robot, order: int, psi_0: float, t_f: float) -> bool:
    try:
        return not violations(robot, evaluate(robot, order, psi_0, t_f)[1])
    except ValueError:
        return False


@lru_cache(maxsize=None)
def feasible_interval(robot: Robot, order: int, psi_0: float) -> tuple[float, float] | None:
    """[t_min, t_max] of the stand-up times that meet every limit from psi_0 (None: none in
    [T_F_LOW, T_F_HIGH]).  A geometric scan finds the feasible run of times, bisection its ends."""
    grid = np.geomspace(T_F_LOW, T_F_HIGH, 33)
    ok = np.array([_feasible(robot, order, psi_0, float(t)) for t in grid])
    if not ok.any():
        return None
    runs, i = [], 0
    while i < len(ok):                          # contiguous runs of feasible scan points
        if ok[i]:
            j = i
            while j + 1 < len(ok) and ok[j + 1]:
                j += 1
            runs.append((i, j))
            i = j + 1
        else:
            i += 1
    if len(runs) != 1:
        raise ValueError(f"limits: the feasible stand-up times from psi_0 = {psi_0} are not one interval")
    i, j = runs[0]

    def edge(good: float, bad: float) -> float:
        while abs(bad - good) > T_F_REL_TOL * good:
            mid = np.sqrt(good * bad)
            good, bad = (mid, bad) if _feasible(robot, order, psi_0, float(mid)) else (good, mid)
        return float(good)
    lo = float(grid[i]) if i == 0 else edge(float(grid[i]), float(grid[i - 1]))
    hi = float(grid[j]) if j == len(grid) - 1 else edge(float(grid[j]), float(grid[j + 1]))
    return lo, hi


def binding(robot: Robot, order: int, psi_0: float, t_f: float) -> dict:
    """{limit: peak / bound} violated at (psi_0, t_f); empty when the request is feasible."""
    try:
        return violations(robot, evaluate(robot, order, psi_0, t_f)[1])
    except ValueError:
        return {"stop": float("inf")}


TRAJECTORY_NAMES = {5: "order 5 (22)", 6: "order 6 (27)", 0: "exact stop"}


def describe_violation(robot: Robot, order: int, psi_0: float, t_f: float, viol: dict) -> str:
    """'limits.mu = 0.3: needs 0.81 (2.7 times)' for the worst violation, and what t_f is allowed."""
    lim = dict(robot.limits)
    if "stop" in viol:
        what = "no exact stop trajectory exists"
    else:
        k = max(viol, key=viol.get)
        need = viol[k] * lim[k]
        unit = "" if UNITS[k] == "-" else " " + UNITS[k]
        what = (f"{NAMES[k]} limits.{k} = {lim[k]:g}{unit} is exceeded: the {TRAJECTORY_NAMES[order]} "
                f"needs {need:.4g}{unit}, by {need - lim[k]:.3g}{unit} ({100 * (viol[k] - 1):.0f} %)")
    iv = feasible_interval(robot, order, psi_0)
    allowed = (f"{iv[0]:.3f} <= t_f <= {iv[1]:.3f} [s]" if iv else
               f"no t_f in [{T_F_LOW:g}, {T_F_HIGH:g}] s from this psi_0 with these limits")
    return f"{what}; allowed: {allowed}"


def check_cases(params) -> None:
    """Every [[case]] must be flyable by the exact stand-up (the trajectory the state machine
    flies) within [limits]: else a one-line ParamError naming the binding limit and by how much."""
    robot = Robot.of(params)
    for i, c in enumerate(params.cases):
        viol = binding(robot, 0, c["psi_0"], c["t_f"])
        if viol:
            raise ParamError(f"{params.path}: key 'case[{i}].t_f': value {c['t_f']!r} is not allowed "
                             f"(psi_0 = {c['psi_0']:g} rad): "
                             + describe_violation(robot, 0, c["psi_0"], c["t_f"], viol))


@lru_cache(maxsize=None)
def table(robot: Robot, order: int) -> list[tuple[float, float, float]]:
    """(|psi_0|, t_min, t_max) per node of the emitted table; t_min > t_max: no t_f is feasible.

    Feasibility is symmetric in the sign of psi_0 (the model is); checked here per node from the
    negative side (the seat of the paper's robot).  The C takes, for |psi_0| between two nodes, the
    upper node's interval: conservative where t_min grows and t_max shrinks with |psi_0|, which is
    checked here (ValueError otherwise).
    """
    rows = []
    for k in range(TABLE_NODES):
        a = TABLE_PSI_MAX * k / (TABLE_NODES - 1)
        iv = feasible_interval(robot, order, -a) if a > 0 else (0.0, T_F_HIGH)
        rows.append((a, *(iv if iv else (np.inf, 0.0))))
    for (a0, lo0, hi0), (a1, lo1, hi1) in zip(rows, rows[1:]):
        if lo1 < lo0 * (1 - 1e-3) or hi1 > hi0 * (1 + 1e-3):
            raise ValueError(f"limits table of order {order} is not monotone between |psi_0| = {a0:g} and {a1:g}")
    return rows


def _binding_bits(robot: Robot, order: int, psi_0: float, t_f: float) -> int:
    viol = binding(robot, order, psi_0, t_f)
    return sum(CODES.get(k, 0) for k in viol) or CODES_RANGE


CODES_RANGE = 32     # WIP_LIMIT_BIND_RANGE: outside the table, or no exact stop


@lru_cache(maxsize=None)
def table_bits(robot: Robot, order: int) -> list[tuple[int, int]]:
    """Per node: the WIP_LIMIT_BIND_* bits of what binds just below t_min and just above t_max
    (both the limits violated at every scanned t_f when none is feasible)."""
    out = []
    for a, lo, hi in table(robot, order):
        if a == 0:
            out.append((0, 0))
        elif lo > hi:
            grid = np.geomspace(T_F_LOW, T_F_HIGH, 9)
            sets = [set(binding(robot, order, -a, float(t))) for t in grid]
            common = set.intersection(*sets) or set.union(*sets)
            bits = sum(CODES.get(k, 0) for k in common) or CODES_RANGE
            out.append((bits, bits))
        else:
            low = _binding_bits(robot, order, -a, lo * (1 - 10 * T_F_REL_TOL)) if lo > T_F_LOW else 0
            high = _binding_bits(robot, order, -a, hi * (1 + 10 * T_F_REL_TOL)) if hi < T_F_HIGH else 0
            out.append((low, high))
    return out


def defines(params, precision) -> list:
    """(name, value, doc) of wip_limits.h: the limits, the realism values and the feasibility tables."""
    L_ = precision.literal
    robot = Robot.of(params)
    out = [("WIP_ERR_LIMIT", "5", "wip_controller_init_config: the request exceeds the robot's limits")]
    for k, key in SCHEMA.items():
        out.append((f"WIP_LIMIT_{k.upper()}", L_(params.limits[k]), f"limits.{k} [{key.unit}], {key.doc}"))
    for k, v in CODES.items():
        out.append((f"WIP_LIMIT_BIND_{k.upper()}", str(v), f"bit: {NAMES[k]} (limits.{k}) binds"))
    out.append(("WIP_LIMIT_BIND_RANGE", str(CODES_RANGE), "bit: |psi_0| beyond the table, or no exact stop"))
    out.append(("WIP_LIMIT_NODES", str(TABLE_NODES), "nodes of the feasibility tables, |psi_0| = k WIP_LIMIT_PSI_STEP"))
    out.append(("WIP_LIMIT_PSI_MAX", L_(TABLE_PSI_MAX), "largest |psi_0| of the tables [rad]"))
    out.append(("WIP_LIMIT_PSI_STEP", L_(TABLE_PSI_MAX / (TABLE_NODES - 1)), "node spacing [rad]"))
    huge = L_(1e30)
    for order, name in ((5, "ORDER5"), (6, "ORDER6"), (0, "EXACT")):
        rows = table(robot, order)
        cells = []
        for _, lo, hi in rows:
            if lo > hi:
                cells.append("{ " + huge + ", " + L_(0.0) + " }")
            else:
                cells.append("{ " + L_(lo * (1 + TABLE_MARGIN)) + ", " +
                             (huge if hi >= T_F_HIGH else L_(hi * (1 - TABLE_MARGIN))) + " }")
        out.append((f"WIP_LIMIT_T_{name}", "{ " + ", ".join(cells) + " }",
                    f"per node: feasible t_f in [t_min, t_max] [s] ({TRAJECTORY_NAMES[order]}); t_min > t_max: none"))
        bits = table_bits(robot, order)
        out.append((f"WIP_LIMIT_BIND_{name}_TABLE", "{ " + ", ".join(f"{{ {a}, {b} }}" for a, b in bits) + " }",
                    "per node: WIP_LIMIT_BIND_* bits binding below t_min and above t_max"))
    r = params.realism
    for k in ("motor_lag", "motor_lag_spread", "gyro_bias", "gyro_noise", "param_spread", "slip_max"):
        from .params import SCHEMA as WIP_SCHEMA
        key = WIP_SCHEMA["realism"][k]
        out.append((f"WIP_REALISM_{k.upper()}", L_(r[k]), f"realism.{k} [{key.unit}], {key.doc}"))
    return out

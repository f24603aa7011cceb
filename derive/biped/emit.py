"""Emit the BIPED compensation kernels (Takenaka et al.) as C: generated/<precision>/biped/.

Files per precision:
  biped_params.h    params/biped.toml as constants (model, control, limits),
                    derived constants (decay of (42), low-pass coefficient,
                    flywheel PD gains), status codes
  biped_scenario.h  the synthetic scenario of params/biped.toml [scenario]
  biped_kernels.h/.c the derived functions, each carrying its paper equation:
    biped_zoh_series / _hyperbolic / _trigonometric, biped_zoh   A(k), B(k) of (24)
    biped_pend_accel (3), biped_pend_force (5)
    biped_wheel_step (6) discretized, biped_wheel_stab (Sec. 4.3 PD), biped_wheel_shift (7)
    biped_matmul2 (26)/(28), biped_row_step (35)/(37), biped_cyc_eigen (29)-(34)
    biped_gains (41), (43)-(44)
    biped_limiter_2d (Sec. 4.4, Fig. 9), biped_allowed_ranges (Sec. 4.2/4.4)
    biped_target_lpf (App. B, Fig. 18)
The model constants and gains are arguments (the loop takes them from its
configuration, biped_comp_init); params/biped.toml gives the defaults as the
BIPED_* constants of biped_params.h.
"""
from __future__ import annotations

import math
from pathlib import Path

import sympy as sp

from . import takenaka as m
from .params import BipedParams, load
from ..codegen import PRECISIONS, Arg, EmittedFile, Precision, build_function

CT = "ipc_real_t"


def constants(p: BipedParams) -> dict[str, float]:
    mo, c = p.model, p.control
    I = mo["I_wheel"]
    return {
        "decay": math.exp(-c["dt"] / c["T_conv"]),
        "lpf_a": math.exp(-c["dt"] / c["T_target"]),
        "kp_wheel": I * c["wheel_omega"] ** 2,
        "kd_wheel": 2.0 * c["wheel_zeta"] * I * c["wheel_omega"],
    }


_LQR_CACHE: dict = {}
LQR_STATES = ("(x_pend - x_target) [N m/m]", "x_pend' [N m s/m]", "theta_wheel [N m/rad]", "theta_wheel' [N m s/rad]")


def lqr_gains(p: BipedParams):
    """The FF stage's LQR gains of [lqr] on [model]'s constants (takenaka.lqr_ff_gains): K (2 x 4)."""
    key = (tuple(sorted(p.model.items())), p.control["dt"], tuple(sorted(p.lqr.items())))
    if key not in _LQR_CACHE:
        K, _ = m.lqr_ff_gains(dict(p.model, dt=p.control["dt"]), p.lqr)
        _LQR_CACHE[key] = [[float(v) for v in row] for row in K]
    return _LQR_CACHE[key]


# Contracts of the void kernels for every input (issue 9): they return no
# status, so each header states its domain, what comes out outside it, and who
# checks.  Outside the domain a kernel still writes only its outputs and never
# traps; the loop (runtime_c/biped/biped_comp.c) validates before and after.
_OUTSIDE = "Outside: outputs unspecified (NaN, inf or finite); no other effect."
CONTRACTS = {
    "biped_zoh_series": ["Domain: w2 finite, |inv_hm| <= 1e6, dt > 0 finite, |w2 dt^2| <= BIPED_Z_SERIES: A, B finite.", _OUTSIDE],
    "biped_zoh_hyperbolic": ["Domain: w2 > 0, dt > 0, |inv_hm| <= 1e6, w2 dt^2 <= 100: A, B finite",
                             "(beyond, cosh overflows: inf in float from w2 dt^2 ~ 7.8e3).", _OUTSIDE],
    "biped_zoh_trigonometric": ["Domain: w2 < 0, dt > 0, |inv_hm| <= 1e6: A, B finite.", _OUTSIDE],
    "biped_zoh_series_entries": ["Domain: w2 finite, dt > 0 finite, |w2 dt^2| <= BIPED_Z_SERIES: finite.", _OUTSIDE],
    "biped_zoh_hyperbolic_entries": ["Domain: w2 > 0, dt > 0, w2 dt^2 <= 100: finite.", _OUTSIDE],
    "biped_zoh_trigonometric_entries": ["Domain: w2 < 0, dt > 0: finite.", _OUTSIDE],
    "biped_pend_accel": ["Domain: finite inputs, m_pend > 0, h > 0: finite unless the result overflows.", _OUTSIDE],
    "biped_pend_force": ["Domain: finite inputs, m_pend > 0, h > 0: finite unless the result overflows.", _OUTSIDE],
    "biped_wheel_step": ["Domain: finite inputs, I_wheel > 0, dt > 0: finite unless the result overflows.", _OUTSIDE],
    "biped_wheel_stab": ["Domain: finite inputs: finite unless the result overflows; 0 at rest.", _OUTSIDE],
    "biped_wheel_shift": ["Domain: finite inputs: finite unless the result overflows.", _OUTSIDE],
    "biped_matmul2": ["Domain: finite inputs: finite unless the result overflows.", _OUTSIDE],
    "biped_row_step": ["Domain: finite inputs: finite unless the result overflows.", _OUTSIDE],
    "biped_cyc_eigen": ["Domain: finite phi: disc finite; lambda_pq, gamma_pq meaningful only for disc > 0",
                        "(else NaN possible) and may be non-finite for a degenerate phi: the caller",
                        "checks disc, lambda_p < 1 < lambda_q and finiteness (biped_comp_plan does).", _OUTSIDE],
    "biped_gains": ["Domain: finite inputs with r_k1 B != 0 and r_k (1 0)^T != 0: finite; else a",
                    "division by zero gives inf/NaN: biped_comp_plan checks every gain.", _OUTSIDE],
    "biped_limiter_2d": ["Domain: F_unltd, M_unltd finite, h > 0 finite; per range min <= max, no NaN,",
                         "min < +inf, max > -inf (min = -inf, max = +inf: no limit, Sec. 4.1-4.2): out finite",
                         "and inside the rectangle.  Outside: unspecified, and it cannot tell: fmin/fmax",
                         "drop a NaN, so a NaN range end acts as no limit and a NaN input may come out",
                         "finite.  biped_comp_step rejects such ranges (BIPED_ERR_ARGUMENT) before the",
                         "call and checks every result after it."],
    "biped_allowed_ranges": ["Domain: finite inputs, sup_min <= sup_max, w_mu >= 0, margin >= 0: finite,",
                             "F_min <= 0 <= F_max, M_min <= M_max.  Outside: a NaN F_z is taken as flight",
                             "(fmax(0, NaN) = 0 gives [0, 0] x [0, 0]); other NaN or inf inputs give NaN or",
                             "inf ranges.  Check F_z before; biped_comp_step rejects NaN ranges."],
    "biped_target_lpf": ["Domain: finite y, u and a in [0, 1]: y_next between y and u (to rounding).", _OUTSIDE],
}


def kernel_functions(p: BipedParams, precision: Precision) -> list:
    fns = _kernel_functions(p, precision)
    for fn in fns:
        fn.notes = list(fn.notes) + CONTRACTS[fn.name]   # KeyError: a kernel without a stated contract
    return fns


def _kernel_functions(p: BipedParams, precision: Precision) -> list:
    """The kernels, with the model constants and gains as arguments (runtime configuration;
    params/biped.toml supplies the defaults through biped_params.h)."""
    inv_hm = sp.Symbol("inv_hm", positive=True)
    w2a = Arg("w2", [m.w2], "1/s^2", "(g + z_pend'')/h")
    dta = Arg("dt", [m.dt], "s", "sampling period, > 0")
    ihma = Arg("inv_hm", [inv_hm], "1/(kg m)", "1/(h m_pend)")
    mpa = Arg("m_pend", [m.m_pend], "kg", "pendulum mass")
    ha = Arg("h", [m.h], "m", "pendulum height")
    ga = Arg("g", [m.g], "m/s^2", "gravity")
    fns = []
    for kind, eq, note in (
            ("series", "Takenaka (24), Taylor series in z = w2 dt^2",
             f"For |w2 dt^2| <= {m.Z_SERIES:g} (incl. w2 = 0, flight); terms to z^{m.SERIES_ORDER}, "
             "truncation < 2.5e-17 relative."),
            ("hyperbolic", "Takenaka (24), exact form for w2 > 0",
             "Half angle h = sinh(x/2): cosh x = 1 + 2h^2, sinh x = 2h sqrt(1 + h^2), no cancellation, "
             "one sinh.  Needs w2 > 0."),
            ("trigonometric", "Takenaka (24), exact form for w2 < 0",
             "Half angle: cos x = 1 - 2 sin^2(x/2), sin x = 2 sin(x/2) cos(x/2), no cancellation.  "
             "Needs w2 < 0.")):
        A, B = m.zoh_pendulum_exprs(kind, inv_hm)
        fns.append(build_function(
            f"biped_zoh_{kind}", "Zero-order-hold A(k), B(k) of the pendulum (3), input M_pend.", eq,
            [w2a, dta, ihma],
            [Arg("A", A, "-, s, 1/s, -", "state transition, row-major", array=True),
             Arg("B", B, "m/(N m), 1/(N m s)", "input matrix for M_pend", array=True)],
            precision, CT, notes=[note]))
        # The three distinct entries at unit gain, for biped_zoh: A = [C, S, w2 S, C], B = [Bx, S] inv_hm.
        # The dispatcher's branches then merge three values, not six, and it forms the products after
        # the merge, as the hand floor does (own instructions per call, gcc -O2: 57 -> 54 double,
        # 55 -> 54 float; hand 55).
        A1, B1 = m.zoh_pendulum_exprs(kind, sp.Integer(1))
        fns.append(build_function(
            f"biped_zoh_{kind}_entries", "The distinct entries C, S, Bx of (24) at unit gain "
            "(A = [C, S, w2 S, C], B = [Bx, S] inv_hm), as biped_zoh assembles them.", eq,
            [w2a, dta],
            [Arg("C", [A1[0]], "-", "A[0] = A[3]"), Arg("S", [A1[1]], "s", "A[1]"),
             Arg("Bx", [B1[0]], "s^2", "B[0] / inv_hm")],
            precision, CT, notes=[note]))
    xa = Arg("x_pend", [m.x_pend], "m", "pendulum position")
    zda = Arg("ddz_pend", [m.ddz_pend], "m/s^2", "pendulum vertical acceleration z_pend''")
    Ma = Arg("M_pend", [m.M_pend], "N m", "pendulum moment")
    fns.append(build_function("biped_pend_accel", "Horizontal acceleration of the compensating pendulum.",
                              "Takenaka (3)", [xa, zda, Ma, mpa, ha, ga],
                              [Arg("ddx_pend", [m.pendulum_accel()], "m/s^2", "x_pend''")], precision, CT))
    fns.append(build_function("biped_pend_force", "Horizontal ground reaction of the compensating pendulum.",
                              "Takenaka (5), from (3)-(4)", [xa, zda, Ma, mpa, ha, ga],
                              [Arg("F_pend", [m.pendulum_force()], "N", "F_pend")], precision, CT))
    tha = Arg("wheel", [m.theta_w, m.omega_w], "rad, rad/s", "(theta_wheel, theta_wheel')", array=True)
    fns.append(build_function(
        "biped_wheel_step", "One period of the flywheel under a held moment.",
        "Takenaka (6), zero-order hold",
        [tha, Arg("M_wheel", [m.M_wheel], "N m", "flywheel moment"),
         Arg("I_wheel", [m.I_wheel], "kg m^2", "flywheel inertia"), dta],
        [Arg("wheel_next", m.wheel_zoh(), "rad, rad/s", "state one period later", array=True)], precision, CT))
    kp, kd = sp.symbols("kp_wheel kd_wheel", real=True)
    fns.append(build_function(
        "biped_wheel_stab", "Flywheel stabilization moment M_wheel_stab: PD driving theta_wheel to 0.",
        "Takenaka Sec. 4.3",
        [tha, Arg("kp_wheel", [kp], "N m/rad", "PD position gain (default I_wheel omega^2)"),
         Arg("kd_wheel", [kd], "N m s/rad", "PD rate gain (default 2 zeta I_wheel omega)")],
        [Arg("M_wheel_stab", [-kp * m.theta_w - kd * m.omega_w], "N m", "M_wheel_stab")], precision, CT))
    fns.append(build_function(
        "biped_wheel_shift", "Body shift that keeps the CoG when the body tilts by theta_wheel.", "Takenaka (7)",
        [Arg("theta_wheel", [m.theta_w], "rad", "flywheel angle"),
         Arg("C_wheel", [m.C_wheel], "m/rad", "shift per tilt")],
        [Arg("x_wheel", [m.wheel_shift()], "m", "x_wheel")], precision, CT))
    P = sp.symbols("P0:4", real=True)
    Am = sp.symbols("A0:4", real=True)
    Pa = Arg("P", list(P), "-", "left factor, row-major", array=True)
    Aa = Arg("A", list(Am), "-", "A(j), row-major", array=True)
    fns.append(build_function("biped_matmul2", "2x2 product P A (one factor of a transition product).",
                              "Takenaka (26)/(28)", [Pa, Aa],
                              [Arg("PA", m.matrix_product(P, Am), "-", "P A, row-major", array=True)],
                              precision, CT))
    rn = sp.symbols("rn0:2", real=True)
    fns.append(build_function(
        "biped_row_step", "Backward recursion r(j) = r(j+1) A(j), r(k) = (0 1) Gamma_cyc^-1 phi_curr(k_E, k).",
        "Takenaka (35)/(37)", [Arg("r_next", list(rn), "-, s", "r(j+1)", array=True), Aa],
        [Arg("r", m.row_step(rn, Am), "-, s", "r(j)", array=True)], precision, CT))
    ph = sp.symbols("phi0:4", real=True)
    lp, lq, gp, gq, disc = m.cyc_eigen(ph)
    fns.append(build_function(
        "biped_cyc_eigen", "Eigen-decomposition of phi_cyc(k_E, 0): lambda_p, lambda_q and Gamma_cyc^-1.",
        "Takenaka (29)-(34)", [Arg("phi", list(ph), "-", "phi_cyc(k_E, 0), row-major", array=True)],
        [Arg("lambda_pq", [lp, lq], "-", "(lambda_p, lambda_q)", array=True),
         Arg("gamma_pq", [gp, gq], "s", "(gamma_p, gamma_q) of (30)", array=True),
         Arg("disc", [disc], "-", "(a - d)^2 + 4 b c: real eigenvalues iff > 0")],
        precision, CT, notes=["Rows of Gamma_cyc^-1 = [[1, -gamma_p], [1, gamma_q]] are left eigenvectors;",
                              "the divergent component is q = x_pend + gamma_q x_pend'."]))
    rk = sp.symbols("rk0:2", real=True)
    rk1 = sp.symbols("rl0:2", real=True)
    Bs = sp.symbols("B0:2", real=True)
    decay = sp.Symbol("decay", positive=True)
    alpha, Kx, Kv = m.gains(rk, rk1, Bs, decay)
    fns.append(build_function(
        "biped_gains", "Pendulum stabilization gains of one sample.",
        "Takenaka (41), (43)-(44) (derived; printed (44) garbled)",
        [Arg("r_k", list(rk), "-, s", "r(k) = (0 1) Gamma^-1 phi_curr(k_E, k)", array=True),
         Arg("r_k1", list(rk1), "-, s", "r(k+1)", array=True),
         Arg("B", list(Bs), "m/(N m), 1/(N m s)", "B_curr(k)", array=True),
         Arg("decay", [decay], "-", "e^(-dT/T_conv) of (42)")],
        [Arg("alpha_still", [alpha], "-", "alpha_still(k) (41)"),
         Arg("K_x", [Kx], "N m/m", "position gain of (44)"),
         Arg("K_v", [Kv], "N m s/m", "velocity gain of (44)")],
        precision, CT, notes=["M_pend_stab = -K_x (x_pend - x_target) - K_v x_pend' makes",
                              "q_{k+1}^E = alpha_still(k) e^(-dT/T_conv) q_k^E (42)."]))
    Fu, Mu = sp.symbols("F_unltd M_unltd", real=True)
    rg = sp.symbols("rg0:4", real=True)
    outs = m.limiter_2d(Fu, Mu, *rg, m.h)
    rga = Arg("range", list(rg), "N, N, N m, N m", "(F_min, F_max, M_min, M_max), min <= max", array=True)
    fns.append(build_function(
        "biped_limiter_2d", "Two-dimensional limiter with priorities: inside, then min |dM_wheel|, then min |dM_pend|.",
        "Takenaka Sec. 4.4, Fig. 9", [Arg("F_unltd", [Fu], "N", "F_total^unltd (14)"),
                                      Arg("M_unltd", [Mu], "N m", "M_total^unltd (19)"), rga, ha],
        [Arg("out", list(outs), "N, N m, N m, N m",
             "(F_total^ltd, M_total^ltd, dM_pend, dM_wheel): moment changes of pendulum and flywheel", array=True)],
        precision, CT, notes=["Moves along the line of slope h (pendulum moment only) to the nearest point",
                              "of the rectangle; if that line misses it, changes the flywheel moment as",
                              "little as possible.  Closed form: see derive/biped/takenaka.py limiter_2d."]))
    Fz, xz, smin, smax = sp.symbols("F_z x_zmp sup_min sup_max", real=True)
    wmu, marg = sp.symbols("w_mu margin", nonnegative=True)
    ranges = m.allowed_ranges(Fz, xz, smin, smax, wmu, marg)
    fns.append(build_function(
        "biped_allowed_ranges", "Allowed ranges of the horizontal force and of the moment about the target ZMP.",
        "Takenaka Sec. 4.2 and 4.4",
        [Arg("F_z", [Fz], "N", "vertical ground reaction of the target gait"),
         Arg("x_zmp", [xz], "m", "target ZMP"),
         Arg("sup_min", [smin], "m", "rear end of the support polygon"),
         Arg("sup_max", [smax], "m", "front end of the support polygon"),
         Arg("w_mu", [wmu], "-", "w mu of the force limit (default BIPED_W_MU)"),
         Arg("margin", [marg], "m", "ZMP margin inside the polygon (default BIPED_ZMP_MARGIN)")],
        [Arg("range", list(ranges), "N, N, N m, N m", "(F_min, F_max, M_min, M_max)", array=True)],
        precision, CT, notes=["Force: +-w mu F_z; moment: ZMP kept `margin` inside the polygon (M = -F_z dZMP, from (3));",
                              "F_z <= 0 (flight) gives exactly [0, 0] x [0, 0]."]))
    y, u, a = sp.symbols("y u a", real=True)
    fns.append(build_function(
        "biped_target_lpf", "First-order low-pass (exact discretization) of the target-position input.",
        "Takenaka Appendix B, Fig. 18",
        [Arg("y", [y], "N m", "filter state"), Arg("u", [u], "N m", "input"),
         Arg("a", [a], "-", "exp(-dt/T_target)")],
        [Arg("y_next", [y + (1 - a) * (u - y)], "N m", "new state")], precision, CT,
        notes=["y <- y + (1 - a)(u - y); x_pend^target = y / (m_pend g)."]))
    return fns


def _one_line(fns: list) -> list:
    """Print each statement on one line (SymPy prints Piecewise ternaries over several)."""
    for fn in fns:
        fn.body = [" ".join(line.split()) for line in fn.body]
    return fns


def _lit(precision: Precision):
    def L(v):
        text = precision.literal(v)
        return f"({text})" if text.startswith("-") else text
    return L


def params_defines(p: BipedParams, precision: Precision) -> list:
    L = _lit(precision)
    mo, c, li = p.model, p.control, p.limits
    k = constants(p)
    return [
        ("BIPED_OK", "0", "success"),
        ("BIPED_ERR_ARGUMENT", "1", "bad argument (null pointer, gait length out of range, NaN)"),
        ("BIPED_ERR_PLAN", "2", "phi_cyc has no real eigenvalues lambda_p < 1 < lambda_q (29)"),
        ("BIPED_ERR_DIVERGED", "3", "request not met: state beyond its bounds or a non-finite result; latched"),
        ("BIPED_MAX_STEPS", f"{c['max_steps']}", "control.max_steps: capacity of a planned gait"),
        *[(f"BIPED_{n.upper()}", L(mo[n]), f"{n}, Takenaka Sec. 3, from the full model (Sec. 2.1, model.full_model)")
          for n in mo],
        ("BIPED_DT", L(c["dt"]), "control.dt [s]"),
        ("BIPED_T_CONV", L(c["T_conv"]), "control.T_conv [s], (42)"),
        ("BIPED_T_TARGET", L(c["T_target"]), "control.T_target [s], Fig. 18 low-pass"),
        ("BIPED_DECAY", L(k["decay"]), "exp(-dt/T_conv) of (42)"),
        ("BIPED_LPF_A", L(k["lpf_a"]), "exp(-dt/T_target), Fig. 18 low-pass"),
        ("BIPED_K_M", L(c["K_M"]), "control.K_M [1/s], Sec. 4.5"),
        ("BIPED_FB_K_INT", L(c["fb_K_int"]),
         "control.fb_K_int [1/s]: the look-ahead loop's FB stage, cfg.K_int (PI on x_pend - x_target; not in the paper)"),
        ("BIPED_KP_WHEEL", L(k["kp_wheel"]), "flywheel PD, I_wheel omega^2 [N m/rad]"),
        ("BIPED_KD_WHEEL", L(k["kd_wheel"]), "flywheel PD, 2 zeta I_wheel omega [N m s/rad]"),
        ("BIPED_W_MU", L(li["w_mu"]), "limits.w_mu, Sec. 4.2"),
        ("BIPED_ZMP_MARGIN", L(li["zmp_margin"]), "limits.zmp_margin [m]"),
        ("BIPED_X_PEND_MAX", L(li["x_pend_max"]), "limits.x_pend_max [m], bound of |x_pend|"),
        ("BIPED_THETA_WHEEL_MAX", L(li["theta_wheel_max"]), "limits.theta_wheel_max [rad], bound of |theta_wheel|"),
        ("BIPED_Z_SERIES", L(m.Z_SERIES), "|w2 dt^2| up to which (24) uses the series"),
        ("BIPED_LQR_FF_LOOKAHEAD", f"{p.lqr['ff_lookahead']}",
         "lqr.ff_lookahead: 1 if the look-ahead loop's FF stage uses the LQR gains (sim_biped_run)"),
        *[(f"BIPED_LQR_K{i}{j}", L(K[i][j]),
           f"FF-stage LQR gain, {('M_pend_stab', 'M_wheel_stab')[i]} per "
           f"{LQR_STATES[j]} "
           "(derive/biped/takenaka.py lqr_ff_gains, [lqr] weights)")
          for K in [lqr_gains(p)] for i in range(2) for j in range(4)],
    ]


def scenario_defines(p: BipedParams, precision: Precision) -> list:
    L = _lit(precision)
    out = []
    for n, v in p.scenario.items():
        val = f"{v}" if isinstance(v, int) else L(v)
        out.append((f"BIPED_SCN_{n.upper()}", val, f"scenario.{n}"))
    return out


def files(p: BipedParams, precision: Precision) -> list[EmittedFile]:
    common = {"precision": precision, "source": "derive/biped/takenaka.py"}
    fns = _one_line(kernel_functions(p, precision))
    d = f"{precision.name}/biped"
    return [
        EmittedFile(f"{d}/biped_params.h", "common/module.h.jinja",
                    {**common, "source": "derive/biped/emit.py", "guard": "BIPED_PARAMS_H", "includes": [],
                     "functions": [], "defines": params_defines(p, precision),
                     "description": "Parameters of params/biped.toml as constants, derived constants, status codes."}),
        EmittedFile(f"{d}/biped_scenario.h", "common/module.h.jinja",
                    {**common, "source": "derive/biped/emit.py", "guard": "BIPED_SCENARIO_H", "includes": [],
                     "functions": [], "defines": scenario_defines(p, precision),
                     "description": "The synthetic scenario of params/biped.toml [scenario] (sim_biped)."}),
        EmittedFile(f"{d}/biped_kernels.h", "biped/kernels.h.jinja",
                    {**common, "guard": "BIPED_KERNELS_H", "includes": ["biped_params.h"], "functions": fns,
                     "description": "BIPED compensation kernels, Takenaka et al. Sec. 3-4 and Appendix B."}),
        EmittedFile(f"{d}/biped_kernels.c", "biped/kernels.c.jinja",
                    {**common, "header": "biped_kernels.h", "functions": fns}),
    ]


def generate_files(params_dir: Path):
    """(EmittedFile, params path) pairs for both precisions (derive/generate.py)."""
    path = Path(params_dir) / "biped.toml"
    p = load(path)
    for precision in PRECISIONS.values():
        for f in files(p, precision):
            yield f, path

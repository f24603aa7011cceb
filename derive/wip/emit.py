"""Emit the WIP functions (Kimura et al.) as C: generated/<precision>/wip/.

Functions, each carrying its paper equation:
  wip_forward_dynamics     q'' = M^-1 (Q - P), from (20)
  wip_inverse_dynamics     tau_w of (21), domain-checked
  wip_constraint           theta_w'' of (19), domain-checked
  wip_generalized_forces   (15)/(20): Q = M q'' + P, for identity checks
  wip_mass_matrix          M(q) of (20)
  wip_total_energy         T + U of (8)-(10)
  wip_trajectory_order5/6  psi, psi', psi'' of (22) and (27)
Physical parameters are folded in as constants (the firmware case).  The
same dynamics are also emitted with the parameters as a run-time struct
(wip_dynamics_params.[ch], functions suffixed _params): for parameter
identification and tuning on the target without regenerating.
"""
from __future__ import annotations

import math

import sympy as sp

from . import balance, exact_stop, limits, tvlqr
from . import trajectory as traj
from . import kimura as m
from ..codegen.structure import forward_derivatives, solve_linear
from ..codegen.derived import DerivedSet
from ..codegen import Arg, CAbs, CPrinter, EmittedFile, Precision, build_function
from ..codegen.cfunction import checked
from ..params import ParamError
from .params import PLANT, PLANT_SOURCES, WipParams

STATUS = "int"
OK = "WIP_OK"
NUMERIC = "WIP_ERR_NUMERIC"   # an output would be NaN or inf
DENOMINATOR_MARGIN = 0.05   # of its upright value: keep (19)/(21) well conditioned


def check_domain(params: WipParams) -> None:
    """The |psi| limit must keep alpha + beta cos(psi) (Kimura (21)) away from 0."""
    p = params.plant
    alpha = (p["M_g"] + p["m_w"]) * p["r_w"] ** 2 + p["I_wa"]
    beta = p["M_g"] * p["r_w"] * p["l_g"]
    limit = params.control["psi_domain"]
    floor = DENOMINATOR_MARGIN * (alpha + beta)
    if alpha + beta * math.cos(limit) < floor:
        c = (floor - alpha) / beta
        allowed = math.acos(c) if -1.0 <= c <= 1.0 else math.pi
        raise ParamError(
            f"{params.path}: key 'control.psi_domain': value {limit!r} is out of range; allowed: "
            f"<= {allowed:.4f} [rad] (alpha + beta cos psi of (21) must stay >= {DENOMINATOR_MARGIN:g} "
            f"of its upright value)")


def run_time_domain(robot=None) -> sp.Rel:
    """alpha + beta cos(psi) >= margin (alpha + |beta|), for parameters given at run time.

    The margin is relative to the largest |alpha + beta cos psi| over psi, so
    that it is positive (and a zero denominator fails) for any parameter set
    with alpha + |beta| > 0, also where l_g < 0 makes alpha + beta small or
    negative; a zero struct leaves 0 >= 0, whose NaN output the finite check
    catches.
    """
    alpha, beta = denominator_split(robot)
    return sp.GreaterThan(alpha + beta * sp.cos(m.psi), DENOMINATOR_MARGIN * (alpha + CAbs(beta)))


def denominator_split(robot=None) -> tuple[sp.Expr, sp.Expr]:
    """(alpha, beta) of the denominator d12 + d22 = alpha + beta cos(psi) of (19) and (21).

    The run-time domain guard and the body of (21) both use alpha + beta cos(psi)
    in this one form, so that the emitter's CSE computes it once.
    """
    den = m.inverse_dynamics_denominator(robot)
    c = sp.cos(m.psi)
    beta = den.expand().coeff(c)
    alpha = sp.simplify(den.expand() - beta * c)
    assert sp.simplify(alpha + beta * c - den) == 0 and not alpha.has(m.psi)
    return alpha, beta


def prepare_function(precision: Precision, derived: DerivedSet):
    """wip_model_prepare: validate a run-time parameter set once and compute its derived constants.

    The one validation function of the run-time struct: every field finite
    and inside the bounds of Kimura Table 2 (derive/wip/params.py PLANT, what
    derive.generate rejects in the file's description), and every derived
    constant finite; then the fields of wip_model_t (products and sums of
    Kimura (19)-(20), the domain floor of (21)) that the _params kernels read.
    On error every field of the model is NaN: each kernel then refuses or
    returns NaN, never a number from an unchecked robot.
    """
    zero = precision.literal(0.0)
    schema = PLANT
    conds = []
    for sym in m.PARAMETERS:
        key = schema[str(sym)]
        f = f"mp->{sym}"
        op = ">" if key.exclusive_min else ">="
        c = f"{f} {op} {precision.literal(key.minimum)}" if key.minimum is not None else ""
        if key.maximum is not None:
            c += f" && {f} <= {precision.literal(key.maximum)}"
        conds.append(f"({c}) && ({f} - {f} == {zero})" if c else f"({f} - {f} == {zero})")
    struct = Arg("mp", list(m.PARAMETERS), "SI", "physical parameters (Kimura Table 2)", struct="wip_model_params_t")
    fields = derived.field_expressions()
    # Each constant in double-word arithmetic, rounded once (DerivedSet.compensated): once per set, free per call.
    # Its comment names the constant as a quantity of the paper where one of these expresses it.
    Mm = m.mass_matrix()
    labels = [(Mm[0, 0], "d11", "Kimura (20)"), (Mm[1, 1], "d22", "Kimura (20)"),
              (m.alpha, "alpha", "Kimura (21)"), (m.beta, "beta", "Kimura (21)"),
              (m.alpha + CAbs(m.beta), "(alpha + |beta|)", "the domain of (19), (21)")]
    dw = derived.compensated(precision, lambda sym: f"mp->{sym}", labels)
    fill, fill_call = derived.nan_fill()       # both error returns: every field NaN
    out = Arg("model", dw.values, "SI", "derived constants for the _params kernels",
              struct="wip_model_t", fields=[s.name[1:] for s, _ in fields])
    fn = build_function(
        "wip_model_prepare", "Check a run-time parameter set once and compute the constants the _params kernels use.",
        "Kimura Table 2 (the robot description of params/wip.toml), (19)-(21)", [struct], [out], precision, "ipc_real_t",
        notes=["Call once per parameter set (not per step).  Rejects what the generator rejects in",
               "params/wip.toml: a field that is NaN, infinite or outside its range; and a set whose",
               "derived constants overflow.  On error every field of *model is NaN.",
               "Accuracy: every field is evaluated in double-word arithmetic (Dekker's error-free",
               "two-sum and two-product, plain operations, no fma) and rounded once to the nearest",
               "value of the type of its expression's exact value in the given parameters (1 ulp",
               "off only within about 2^-20 ulp of a midpoint); a value beyond 1e300 (double) or",
               "8e34 (float) is not split and rounds as plain code does.  Needs IEEE arithmetic",
               "without -ffast-math (which would cancel the corrections: plain rounding).  Ranges:",
               *[f"  {k}: {v.allowed()}" for k, v in schema.items()]],
        guards=[("!(" + " && ".join(conds) + ")", "WIP_ERR_ARGUMENT", "a field is out of range or not finite")],
        status=(STATUS, OK), finite_status="WIP_ERR_ARGUMENT", prelude=dw.prelude, helpers=dw.helpers + [fill],
        on_error=[fill_call], error_outputs="every field of *model is then NaN")
    fn.ops += dw.ops     # the prelude is raw C, which build_function does not count
    return fn


def state_jacobians(robot=None) -> tuple[list, list]:
    """A = df/dx (4x4, row-major), B = df/dtau_w (4) of x' = f(x, tau_w), x = (psi, theta_w, psi', theta_w').

    f = (q', M^-1 (Q - P)): the forward dynamics of (20), differentiated
    symbolically (the linearization of an LQR balancing controller, at any
    state, not only upright).
    """
    x = [m.psi, m.theta_w, m.dpsi, m.dtheta_w]
    rhs = [m.dpsi, m.dtheta_w, *m.forward_dynamics(robot)]
    A = [sp.diff(r, v) for r in rhs for v in x]
    B = [sp.diff(r, m.tau_w) for r in rhs]
    return A, B


def structured_dynamics(values: dict, robot=None) -> dict:
    """Forward dynamics, (21) and the Jacobians over named intermediates (derive/codegen/structure.py).

    The entries of M(q) and P(q, q') of (20) stay named, q'' = adj(M) (Q - P) / det M
    reuses them (det from d11, d12, d22, not from sin^2; one reciprocal), (21)
    is written over d12, p1, p2, and A, B differentiate through the same
    intermediates.  Each is checked against the flat derivation of kimura.py.  M, P and
    Q = (-tau_w, tau_w) are the generic path's (kimura.general_form of ``robot``'s description).
    Returns {name: (intermediates, outputs)}.
    """
    Mm = m.mass_matrix(robot).xreplace(values)
    P = m.bias_forces(robot).xreplace(values)
    x = [m.psi, m.theta_w, m.dpsi, m.dtheta_w]
    fd_defs, fd = solve_linear(Mm, list(m.generalized_force(robot) - P), prefix="_m", variables=x + [m.tau_w])
    d12, den, visc = sp.symbols("_d12 _den _v", real=True)
    d11, d22 = Mm[0, 0], Mm[1, 1]
    alpha, beta = denominator_split(robot)
    # The force that acts equal and opposite on psi and theta_w (the axle viscosity of (11)) comes
    # out of the fraction of (21): p1 = a + v, p2 = b - v give p2 d12 - p1 d22 = b d12 - a d22 - v (d12 + d22),
    # and d12 + d22 is the denominator, so tau_w = (...) / den - v: no v times d12 and d22 over den
    # (fewer operations, and the O(v) term no longer goes through the division).
    v, a, b = shared_opposite(P[0], P[1])
    # d12 + d22 as alpha + beta cos(psi), the form of the run-time domain guard: one CSE'd value.
    # a and b stay unnamed (for the WIP: -k_2 sin psi and -beta sin psi psi'^2), so that the factors
    # they share (sin psi) come out of b d12 - a d22 (common_factors): one product fewer.
    id_defs = [(d12, Mm[0, 1]), (visc, v), (den, (alpha + beta * sp.cos(m.psi)).xreplace(values))]
    tau = ((d12**2 - d11 * d22) * m.ddpsi + b * d12 - a * d22) / den - visc     # Kimura (21)
    beta_v = sp.sympify(beta).xreplace(values)
    if values and beta_v.is_Number and beta_v != 0:
        # Folded: the fraction of (21) is homogeneous of degree 2 in beta (d12 = beta cos psi - delta,
        # b ~ beta, den = alpha + beta cos psi).  Over beta^2, d12 / beta is cos psi plus a constant (no
        # product), the beta of b cancels, and den / beta^2 costs the one product beta cos psi cost: one
        # operation fewer in the source, the same instructions, and one rounding fewer (no beta cos psi)
        # before the cancellation of d12^2 - d11 d22 (docs/bench_accuracy.md, "Kimura (21) over beta^2").
        # Divided symbolically, then folded: no 1.0 * cos psi.  Run-time parameters keep (21) as it is:
        # over beta^2 its constants no longer collect and the domain guard no longer shares den.
        Ms = m.mass_matrix(robot)
        _, a_s, b_s = shared_opposite(*m.bias_forces(robot))
        fold = lambda e_: sp.expand(e_).xreplace(values)   # noqa: E731
        e = sp.Symbol("_e", real=True)
        id_defs = [(e, fold(Ms[0, 1] / beta)), (visc, v), (den, fold((alpha + beta * sp.cos(m.psi)) / beta**2))]
        tau = (((e**2 - fold(Ms[0, 0] * Ms[1, 1] / beta**2)) * m.ddpsi + fold(b_s / beta) * e
                - fold(a_s * Ms[1, 1] / beta**2)) / den - visc)                   # Kimura (21) over beta^2
    flat = ((Mm[0, 1]**2 - d11 * d22) * m.ddpsi + P[1] * Mm[0, 1] - P[0] * d22) / (Mm[0, 1] + d22)
    gap = tau.xreplace(dict(id_defs)) - flat
    # gap identically 0 (no axle viscosity, c_w = 0: v = 0) or 0 at every probe point
    assert gap == 0 or (gap.free_symbols and all(abs(complex(gap.xreplace(pt)).real)
                                                 <= 1e-9 * (1 + abs(complex(flat.xreplace(pt)).real))
                                                 for pt in _probe_points(gap.free_symbols)))
    ab_defs, jac = forward_derivatives(fd_defs, fd, x + [m.tau_w], prefix="_j")
    A = [0, 0, 1, 0, 0, 0, 0, 1] + [jac[i][j] for i in range(2) for j in range(4)]
    B = [0, 0, jac[0][4], jac[1][4]]
    return {"fd": (fd_defs, fd), "id": (id_defs, [tau]), "ab": (fd_defs + ab_defs, A + B)}


def _probe_points(symbols, n: int = 3) -> list[dict]:
    """A few fixed points (every symbol in 0.3..1.7) at which to check an identity numerically."""
    syms = sorted(symbols, key=str)
    return [{x: sp.Float(0.3 + ((7 * k + 3 * i) % 11) * 0.14) for i, x in enumerate(syms)} for k in range(n)]


def shared_opposite(p1: sp.Expr, p2: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(v, a, b) with p1 = a + v and p2 = b - v: v = the terms of p1 whose negatives are terms of p2.

    A joint force between two coordinates (viscosity, a spring across the joint) enters their
    generalized forces with opposite signs; naming it once keeps it out of combinations that
    cancel it again (Kimura (21)).
    """
    t1 = sp.Add.make_args(sp.expand(p1))
    t2 = set(sp.Add.make_args(sp.expand(-p2)))
    v = sp.Add(*[t for t in t1 if t in t2])
    return sp.factor_terms(v), sp.expand(p1) - v, sp.expand(p2) + v


def _fold(expr, values):
    return sp.sympify(expr).xreplace(values)


PARAM_DOCS = {
    "M_g": ("kg", "body mass"), "m_w": ("kg", "mass of both wheels"), "l_g": ("m", "axle to body CoG"),
    "r_w": ("m", "wheel radius"), "I_yy": ("kg m^2", "body pitch inertia about its CoG"),
    "I_wa": ("kg m^2", "both wheels about the axle"), "I_ra": ("kg m^2", "all motor rotors"),
    "gamma": ("-", "gear reduction ratio"), "c_w": ("N m s/rad", "axle viscosity"), "g": ("m/s^2", "gravity"),
}


def params_struct() -> str:
    fields = "\n".join(f"    ipc_real_t {s}; /**< {PARAM_DOCS[str(s)][1]} [{PARAM_DOCS[str(s)][0]}] */"
                       for s in m.PARAMETERS)
    init = ", ".join(f"WIP_{str(s).upper()}" for s in m.PARAMETERS)
    return ("/** Physical parameters of Kimura Table 2, given at run time. */\n"
            f"typedef struct {{\n{fields}\n}} wip_model_params_t;\n\n"
            "/** Initializer with the values of params/wip.toml. */\n"
            f"#define WIP_MODEL_PARAMS_DEFAULT {{ {init} }}")


def dynamics_functions(params: WipParams, precision: Precision, folded: bool = True,
                       derived: DerivedSet | None = None) -> list:
    """The dynamics functions; ``folded=False`` keeps the parameters symbolic: the kernels then read
    the derived constants of ``derived`` (a wip_model_t filled once by wip_model_prepare)."""
    ct = "ipc_real_t"
    values = m.parameter_values(params.plant) if folded else {}
    pr = CPrinter(precision)
    domain = params.control["psi_domain"]
    suffix = "" if folded else "_params"
    extra = [] if folded else [Arg("model", list(m.PARAMETERS), "SI",
                                   "constants of a parameter set, from wip_model_prepare", struct="wip_model_t")]
    if folded:
        guard = [(f"!({pr.doprint(sp.Abs(m.psi))} <= WIP_PSI_DOMAIN)", "WIP_ERR_DOMAIN")]
        domain_note = [f"Valid for |psi| <= WIP_PSI_DOMAIN = {domain:g} rad, where the denominator",
                       "alpha + beta cos(psi) stays away from zero."]
    else:
        guard = [(run_time_domain(params), "WIP_ERR_DOMAIN")]
        domain_note = [f"Valid where alpha + beta cos(psi) >= {DENOMINATOR_MARGIN:g} (alpha + |beta|), checked",
                       "at run time for the given parameters (|beta|: a zero denominator fails it",
                       "whatever the sign of l_g); the model comes from wip_model_prepare (once)."]
    st = (STATUS, OK)
    qa = Arg("q", [m.psi, m.theta_w], "rad", "(psi, theta_w): body inclination from vertical (> 0 leans "
             "forward), absolute wheel angle (> 0 rolls forward, axle at x = r_w theta_w)", array=True)
    dqa = Arg("dq", [m.dpsi, m.dtheta_w], "rad/s", "(psi', theta_w')", array=True)
    Mm = m.mass_matrix(params)       # the generic path's M of the description (kimura.general_form)
    sd = structured_dynamics(values, params)

    def bf(*args, **kw):
        return build_function(*args, derived=derived, **kw)
    fns = [
        bf(
            "wip_forward_dynamics" + suffix, "Forward dynamics q'' = M(q)^-1 (Q - P(q, q')), Q = (-tau_w, tau_w).",
            "Kimura (13)-(14) in the matrix form (20), solved for q''",
            extra + [qa, dqa, Arg("tau_w", [m.tau_w], "N m", "motor torque on the wheel, > 0 drives it forward (body gets -tau_w)")],
            [Arg("ddq", sd["fd"][1], "rad/s^2", "(psi'', theta_w'')", array=True)],
            precision, ct, notes=["M(q) is positive definite for every psi: no domain limit."],
            intermediates=sd["fd"][0]),
        *inverse_dynamics_functions(bf, suffix, extra, sd["id"], precision, guard, domain_note, folded),
        bf(
            "wip_constraint" + suffix, "Trajectory constraint: theta_w'' that a psi motion forces (tau_w eliminated).",
            "Kimura (19)",
            extra + [Arg("psi", [m.psi], "rad", "body inclination from vertical, > 0 leans forward"), Arg("dpsi", [m.dpsi], "rad/s", "psi'"),
             Arg("ddpsi", [m.ddpsi], "rad/s^2", "psi''")],
            [Arg("ddtheta_w", [_fold(m.constraint_theta_w_dd(params), values)], "rad/s^2", "theta_w''")],
            precision, ct, guards=guard, status=st, finite_status=NUMERIC,
            notes=["Same denominator alpha + beta cos(psi) as (21), same domain."]),
        bf(
            "wip_linearization" + suffix, "State-space Jacobians A = df/dx, B = df/dtau_w of x' = f(x, tau_w) at a state.",
            "Kimura (20) solved for q'' (as wip_forward_dynamics), differentiated",
            extra + [qa, dqa, Arg("tau_w", [m.tau_w], "N m", "motor torque on the wheel, > 0 drives it forward (body gets -tau_w)")],
            [Arg("A", sd["ab"][1][:16], "- upper right, 1/s^2 lower left, 1/s lower right; 0 upper left",
                 "df/dx, row-major, x = (psi, theta_w, psi', theta_w'), f = x'", array=True),
             Arg("B", sd["ab"][1][16:], "1/(kg m^2): rad/s^2 per N m", "df/dtau_w (rows of psi', theta_w': 0)",
                 array=True)],
            precision, ct, notes=["Defined for every psi (M(q) is positive definite)."],
            intermediates=sd["ab"][0]),
        bf(
            "wip_generalized_forces" + suffix, "Generalized forces Q = M(q) q'' + P(q, q') (left side of (13)-(14)).",
            "Kimura (15)/(20)",
            extra + [qa, dqa, Arg("ddq", [m.ddpsi, m.ddtheta_w], "rad/s^2", "(psi'', theta_w'')", array=True)],
            [Arg("Q", [_fold(e, values) for e in m.generalized_forces(params)], "N m", "(Q_psi, Q_theta_w) = (-tau_w, tau_w)",
                 array=True)],
            precision, ct),
        bf(
            "wip_mass_matrix" + suffix, "Mass matrix M(q), row-major [d11 d12; d21 d22].", "Kimura (20)",
            extra + [qa], [Arg("M", [_fold(Mm[i, j], values) for i in range(2) for j in range(2)], "kg m^2",
                       "mass matrix, row-major", array=True)],
            precision, ct),
        bf(
            "wip_total_energy" + suffix, "Total energy T + U = T_g + T_w + U_g.", "Kimura (8)-(10)",
            extra + [qa, dqa], [Arg("energy", [_fold(m.total_energy(params), values)], "J", "kinetic plus potential energy")],
            precision, ct),
    ]
    return fns


def inverse_dynamics_functions(bf, suffix, extra, structured, precision, guard, domain_note, folded) -> list:
    """Kimura (21): wip_inverse_dynamics (checked) and, folded, the unchecked core it calls.

    Folded, the domain test is on psi alone (before anything is computed), so the arithmetic goes into
    wip_inverse_dynamics_unchecked, public for a caller that validated its state itself (firmware
    that clamps or checks |psi| once per step), and wip_inverse_dynamics is the same with the
    domain test and the finite check around it.  Run-time, the test needs the denominator of the
    body: one function.
    """
    ct = "ipc_real_t"
    summary = "Inverse dynamics for computed-torque control: tau_w from psi'' (theta_w'' eliminated)."
    ins = extra + [Arg("psi", [m.psi], "rad", "body inclination from vertical, > 0 leans forward"), Arg("dpsi", [m.dpsi], "rad/s", "psi'"),
                   Arg("dtheta_w", [m.dtheta_w], "rad/s", "theta_w'"),
                   Arg("ddpsi", [m.ddpsi], "rad/s^2", "desired psi'' (q''* of (18))")]
    out = [Arg("tau_w", structured[1], "N m", "motor torque on the wheel, > 0 drives it forward (body gets -tau_w)")]
    if not folded:
        return [bf("wip_inverse_dynamics" + suffix, summary, "Kimura (21)", ins, out, precision, ct, guards=guard,
                   status=(STATUS, OK), notes=domain_note, finite_status=NUMERIC, intermediates=structured[0])]
    core = bf("wip_inverse_dynamics_unchecked", summary + "  No checks.", "Kimura (21)", ins, out, precision, ct,
              notes=["UNCHECKED: no domain test and no finite check.  Only for a state the caller has",
                     "validated: |psi| <= WIP_PSI_DOMAIN (else the denominator alpha + beta cos(psi) may be",
                     "near 0 and tau_w huge, inf or NaN) and finite inputs.  wip_inverse_dynamics is this",
                     "with both checks; both are IPC_INLINE, so the checks are the only difference in cost."],
              intermediates=structured[0])
    return [core, checked(core, "wip_inverse_dynamics", summary, precision, guard, (STATUS, OK), NUMERIC,
                          notes=[*domain_note, "The arithmetic is wip_inverse_dynamics_unchecked's."])]


def trajectory_functions(precision: Precision) -> list:
    ct = "ipc_real_t"
    one, zero = precision.literal(1.0), precision.literal(0.0)
    tt = sp.Symbol("t", real=True)
    clamp = f"(t <= {zero}) ? {zero} : ((t >= t_f) ? {one} : t / t_f)"
    fns = []
    eqs = {5: "Kimura (22), solved for psi, psi', psi'' given at 0 and t_f",
           6: "Kimura (23)-(27): (22)'s conditions plus integral_0^tf psi dt = 0 (26)"}
    for order, make in traj.TRAJECTORIES.items():
        p = traj.normalized(make())
        dp, ddp = sp.diff(p, traj.s), sp.diff(p, traj.s, 2)
        outs = [traj.psi_0 * p, traj.psi_0 * sp.horner(dp) / traj.t_f,
                traj.psi_0 * sp.horner(ddp) / traj.t_f**2]
        fns.append(build_function(
            f"wip_trajectory_order{order}",
            f"Stand-up reference of order {order}: psi(t), psi'(t), psi''(t), held at the ends.",
            eqs[order],
            [Arg("t", [tt], "s", "time since the start of the stand-up"),
             Arg("psi_0", [traj.psi_0], "rad", "seated angle measured at the start (< 0 leans back; Kimura: -0.349)"),
             Arg("t_f", [traj.t_f], "s", "stand-up time, > 0")],
            [Arg("psi", outs, "rad, rad/s, rad/s^2", "(psi, psi', psi'')", array=True)],
            precision, ct, guards=[("!(t_f > " + zero + ") || isnan(t)", "WIP_ERR_ARGUMENT")],
            status=(STATUS, OK), prelude=[(traj.s, clamp)], finite_status=NUMERIC,
            notes=["s = t / t_f clamped to [0, 1]: psi_0 before the start, upright after t_f.",
                   "A t_f so small that psi'' overflows, or a non-finite psi_0, gives WIP_ERR_NUMERIC."]))
    return fns


def exact_stop_functions(params: WipParams, precision: Precision) -> list:
    """The stop family psi_0 (p6 + lambda b) and its residual theta_w'(t_f) (issue 10, exact stand-up)."""
    ct = "ipc_real_t"
    one, zero = precision.literal(1.0), precision.literal(0.0)
    tt = sp.Symbol("t", real=True)
    p6, b = exact_stop.family_normalized()
    lam, s, psi_0, t_f = exact_stop.lam, traj.s, traj.psi_0, traj.t_f
    q = p6 + lam * b
    outs = [psi_0 * q, psi_0 * sp.horner(sp.expand(sp.diff(q, s))) / t_f,
            psi_0 * sp.horner(sp.expand(sp.diff(q, s, 2))) / t_f**2]
    lam_arg = Arg("lam", [lam], "-", "lambda: mean of psi / psi_0 over the stand-up (0: Kimura (27))")
    common_in = [Arg("psi_0", [psi_0], "rad", "seated angle at the start (< 0 leans back; Kimura: -0.349)"), Arg("t_f", [t_f], "s", "stand-up time, > 0")]
    R, dR, _ = exact_stop.node_integrand(m.parameter_values(params.plant))
    return [
        build_function(
            "wip_trajectory_exact",
            "Stand-up reference of the stop family: psi_0 (p6(s) + lambda b(s)), psi, psi', psi'', held at the ends.",
            "Kimura (23) with (26) replaced by integral_0^tf psi dt = lambda psi_0 t_f (exact stop: lambda from wip_stop_solve)",
            [Arg("t", [tt], "s", "time since the start of the stand-up"), *common_in, lam_arg],
            [Arg("psi", outs, "rad, rad/s, rad/s^2", "(psi, psi', psi'')", array=True)],
            precision, ct, guards=[("!(t_f > " + zero + ") || isnan(t) || !isfinite(lam)", "WIP_ERR_ARGUMENT")],
            status=(STATUS, OK), prelude=[(traj.s, f"(t <= {zero}) ? {zero} : ((t >= t_f) ? {one} : t / t_f)")],
            finite_status=NUMERIC,
            notes=["s = t / t_f clamped to [0, 1]; b(s) = 140 s^3 (1 - s)^3, so lambda = 0 is (27).",
                   "A t_f so small that psi'' overflows, or a non-finite psi_0, gives WIP_ERR_NUMERIC."]),
        build_function(
            "wip_stop_integrand",
            "Nonlinear remainder of (19) at one quadrature node of the stop family, and its derivative in lambda.",
            "Kimura (19) minus its linearization (24), written in 1 - cos psi and sin psi - psi (no cancellation)",
            [*common_in, lam_arg,
             Arg("node", list(exact_stop.NODE), "-", "p6, p6', p6'', b, b', b'' at the node (WIP_STOP_NODE_TABLE)",
                 array=True)],
            [Arg("R", [R, dR], "rad/s^2", "(remainder, d remainder / d lambda)", array=True)],
            precision, ct,
            notes=["Called by wip_stop_residual (runtime_c/wip/wip_stop.c) for each node; valid for",
                   f"|psi| <= {exact_stop.SERIES_PSI_MAX:g} rad at the node (series of 1 - cos, sin - psi); no libm call."]),
    ]


def exact_stop_defines(params: WipParams, precision: Precision) -> list:
    """Quadrature nodes of wip_stop_residual, the linear coefficient G1 of (19) and the domain."""
    L = precision.literal
    _, _, G1 = exact_stop.node_integrand(m.parameter_values(params.plant))
    rows = ", ".join("{ " + ", ".join(L(v) for v in row) + " }" for row in exact_stop.node_table())
    psi_max = min(params.control["psi_domain"], exact_stop.SERIES_PSI_MAX)
    return [
        ("WIP_STOP_NODES", str(exact_stop.QUADRATURE_NODES), "Gauss-Legendre nodes of wip_stop_residual"),
        ("WIP_STOP_NODE_TABLE", "{ " + rows + " }",
         "per node: weight on [0, 1], p6, p6', p6'', b, b', b'' (s-derivatives)"),
        ("WIP_STOP_G1", L(float(G1)), "G'(0) of (19): theta_w'' = A0 psi'' + G1 psi + remainder [1/s^2]"),
        ("WIP_STOP_LAMBDA_GROWTH", L(exact_stop.LAMBDA_GROWTH), "|psi| <= |psi_0| (1 + this |lambda|) on the family"),
        ("WIP_STOP_PSI_MAX", L(psi_max), "largest |psi| of a stop trajectory [rad] (domain and series)"),
    ]


def params_defines(params: WipParams, precision: Precision) -> list:
    L = precision.literal
    c, s, mo, p = params.control, params.sensors, params.motor, params.plant
    return [
        ("WIP_OK", "0", "success"),
        ("WIP_ERR_DOMAIN", "1", "|psi| beyond WIP_PSI_DOMAIN (_params: alpha + beta cos psi below its floor): "
                                "(19)/(21) not evaluated"),
        ("WIP_ERR_ARGUMENT", "2", "bad argument (t_f <= 0, NaN time, unknown order; wip_model_prepare: a "
                                  "parameter set out of range, model NaN)"),
        ("WIP_ERR_NUMERIC", "3", "non-finite result (outputs unwritten); the controller latches it, motors off"),
        *[(f"WIP_{k.upper()}", L(v), f"{k} [{PLANT[k].unit}], Kimura Table 2 ({params.roles.key(*PLANT_SOURCES[k])})")
          for k, v in p.items()],
        ("WIP_K_P", L(c["K_p"]), "control.K_p [1/s^2], Kimura (18)"),
        ("WIP_K_V", L(c["K_v"]), "control.K_v [1/s], Kimura (18)"),
        ("WIP_PERIOD", L(c["period"]), "control.period [s]"),
        ("WIP_TAU_MAX", L(c["tau_max"]), "control.tau_max [N m], both wheels"),
        ("WIP_PSI_DOMAIN", L(c["psi_domain"]), "control.psi_domain [rad], domain of (19)/(21)"),
        ("WIP_GYRO_LSB", L(s["gyro_lsb"]), "sensors.gyro_lsb [rad/s per LSB]"),
        ("WIP_ENCODER_COUNTS", f"{s['encoder_counts']}L", "sensors.encoder_counts [counts/rev]"),
        ("WIP_K_T", L(mo["k_t"]), "motor.k_t [N m/A]"),
        ("WIP_K_E", L(mo["k_e"]), "motor.k_e [V s/rad]"),
        ("WIP_R_A", L(mo["R_a"]), "motor.R_a [ohm]"),
        ("WIP_V_SUPPLY", L(mo["V_supply"]), "motor.V_supply [V]"),
        ("WIP_V_BIAS", L(mo["V_bias"]), "motor.V_bias [V], alpha of Fig. 8"),
        ("WIP_DT_PLANT", L(params.simulation["dt_plant"]), "simulation.dt_plant [s]"),
        ("WIP_PLANT_SUBSTEPS", str(round(c["period"] / params.simulation["dt_plant"])),
         "plant RK4 steps per control period"),
    ]


def files(params: WipParams, precision: Precision) -> list[EmittedFile]:
    check_domain(params)
    limits.check_cases(params)
    common = {"precision": precision, "source": "derive/wip/kimura.py"}
    dyn = dynamics_functions(params, precision)
    ds = DerivedSet(m.PARAMETERS, "wip_model_t")
    dyn_rt = dynamics_functions(params, precision, folded=False, derived=ds)
    dyn_rt = [prepare_function(precision, ds)] + dyn_rt
    trj = trajectory_functions(precision)
    stop = exact_stop_functions(params, precision)
    d = f"{precision.name}/wip"
    return [
        EmittedFile(f"{d}/wip_params.h", "common/module.h.jinja",
                    {**common, "guard": "WIP_PARAMS_H", "includes": [], "functions": [],
                     "description": "Parameters of params/wip.toml as constants, and status codes.",
                     "defines": params_defines(params, precision)}),
        EmittedFile(f"{d}/wip_dynamics.h", "common/module.h.jinja",
                    {**common, "guard": "WIP_DYNAMICS_H", "includes": ["wip_params.h"], "functions": dyn,
                     "description": "WIP dynamics, Kimura et al. Sec. 2-3 (parameters folded in).",
                     "defines": []}),
        EmittedFile(f"{d}/wip_dynamics.c", "common/module.c.jinja",
                    {**common, "header": "wip_dynamics.h", "functions": dyn}),
        EmittedFile(f"{d}/wip_dynamics_params.h", "common/module.h.jinja",
                    {**common, "guard": "WIP_DYNAMICS_PARAMS_H", "includes": ["wip_params.h"], "functions": dyn_rt,
                     "description": "WIP dynamics with the physical parameters given at run time (not folded).",
                     "defines": [], "typedefs": [params_struct(), ds.typedef(
                         precision, "Constants of one parameter set (fields: the expressions in the raw "
                         "parameters), filled by wip_model_prepare; read by the _params kernels.")]}),
        EmittedFile(f"{d}/wip_dynamics_params.c", "common/module.c.jinja",
                    {**common, "header": "wip_dynamics_params.h", "functions": dyn_rt}),
        EmittedFile(f"{d}/wip_trajectory.h", "common/module.h.jinja",
                    {**common, "source": "derive/wip/trajectory.py", "guard": "WIP_TRAJECTORY_H",
                     "includes": ["wip_params.h"], "functions": trj,
                     "description": "Stand-up trajectories, Kimura et al. Sec. 3.4-4.2.", "defines": []}),
        EmittedFile(f"{d}/wip_trajectory.c", "common/module.c.jinja",
                    {**common, "source": "derive/wip/trajectory.py", "header": "wip_trajectory.h", "functions": trj}),
        EmittedFile(f"{d}/wip_balance.h", "common/module.h.jinja",
                    {**common, "source": "derive/wip/balance.py", "guard": "WIP_BALANCE_H",
                     "includes": ["wip_params.h"], "functions": [],
                     "description": "Balancing (issue 10): LQR gain and Kalman filter (with gyro bias) of the upright "
                                    "model, discretized for the control period; x = (psi, theta_w, psi', theta_w', b), b the "
                                    "gyro bias [rad/s]: x(k+1) = Ad x(k) + Bd tau_w(k) (WIP_BAL_Aij, WIP_BAL_Bi); Kalman "
                                    "gain WIP_BAL_Lij on the measurements y = (encoders theta_w - psi [rad], gyro psi' + b "
                                    "[rad/s]).",
                     "defines": balance.defines(params, precision)}),
        EmittedFile(f"{d}/wip_limits.h", "common/module.h.jinja",
                    {**common, "source": "derive/wip/limits.py", "guard": "WIP_LIMITS_H",
                     "includes": ["wip_params.h"], "functions": [],
                     "description": "The robot's limits (params/wip.toml [limits]), what stand-up times meet them "
                                    "per seated angle, and the plant's realism values [realism] (issue 10).",
                     "defines": limits.defines(params, precision)}),
        EmittedFile(f"{d}/wip_tvlqr.h", "common/module.h.jinja",
                    {**common, "source": "derive/wip/tvlqr.py", "guard": "WIP_TVLQR_H",
                     "includes": ["wip_params.h"], "functions": [],
                     "description": "theta_w feedback during the stand-up (issue 10): LQR gains of the computed-torque "
                                    "plant scheduled on the reference psi; psi''* = psi''_d - K(psi_d) e.",
                     "defines": tvlqr.defines(params, precision)}),
        EmittedFile(f"{d}/wip_exact.h", "common/module.h.jinja",
                    {**common, "source": "derive/wip/exact_stop.py", "guard": "WIP_EXACT_H",
                     "includes": ["wip_params.h"], "functions": stop,
                     "description": "Exact stand-up: the stop family of trajectories and the integrand of its theta_w'(t_f) (issue 10).",
                     "defines": exact_stop_defines(params, precision)}),
        EmittedFile(f"{d}/wip_exact.c", "common/module.c.jinja",
                    {**common, "source": "derive/wip/exact_stop.py", "header": "wip_exact.h", "functions": stop}),
    ]

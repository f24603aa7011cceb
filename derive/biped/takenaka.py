"""Symbolic derivation of the BIPED compensation kernels (Takenaka et al.).

Everything the emitted C computes is derived here with SymPy and checked
symbolically where a closed form is chosen by hand:

* Perturbation models: inverted pendulum (3)-(5), flywheel (6)-(7).
* Exact zero-order-hold discretization A(k), B(k) of (24) for
  w2 = (g + z_pend'')/h, in three forms that together are accurate and
  finite for every w2: the hyperbolic form (w2 > 0), the trigonometric form
  (w2 < 0) -- both derived from the matrix exponential and rewritten with
  half-angle identities so that (cosh - 1) and (1 - cos) lose no digits --
  and a Taylor series in z = w2 dt^2 for |z| <= Z_SERIES (covers w2 = 0,
  the flight phase z_pend'' = -g).
* Appendix B: backward recursion of the row vector
  r(j) = (0 1) Gamma_cyc^-1 phi_curr(k_E, j) (35)/(37), the eigen-
  decomposition (29)-(34) of phi_cyc, alpha_still (41) and the gains of
  (43)-(44), derived below from (37), (38) and (42) (the printed (44) is
  garbled).
* The two-dimensional limiter of Sec. 4.4 as a closed form of Min/Max.
"""
from __future__ import annotations

import sympy as sp

# --- symbols --------------------------------------------------------------------
w2, dt, t = sp.symbols("w2 dt t", real=True)
w = sp.Symbol("w", positive=True)          # sqrt(w2) for w2 > 0, sqrt(-w2) for w2 < 0
z = sp.Symbol("z", real=True)              # w2 dt^2
m_pend, h, g, I_wheel, C_wheel = sp.symbols("m_pend h g I_wheel C_wheel", positive=True)
x_pend, v_pend, a_pend, M_pend, ddz_pend = sp.symbols("x_pend v_pend a_pend M_pend ddz_pend", real=True)
theta_w, omega_w, M_wheel = sp.symbols("theta_wheel omega_wheel M_wheel", real=True)

# The series covers |w2 dt^2| <= Z_SERIES (w2 = 0, flight, and every w2 of walking at dt = 5 ms, w2 up
# to 40 1/s^2); above it the half-angle closed forms have no cancellation.  A small Z_SERIES keeps the
# series short: the first dropped term is z^4/8! <= 2.5e-17 relative (< 1/4 ulp of double) at |z| = 1e-3.
Z_SERIES = 1e-3     # |w2 dt^2| at or below which the series is used
SERIES_ORDER = 3    # highest power of z kept


# --- perturbation models (Sec. 3) -----------------------------------------------
def pendulum_accel():
    """Takenaka (3): x_pend'' = (g + z_pend'')/h x_pend + M_pend/(h m_pend)."""
    return (g + ddz_pend) / h * x_pend + M_pend / (h * m_pend)


def pendulum_force():
    """Takenaka (5), from (3)-(4): F_pend = m_pend (g + z_pend'')/h x_pend + M_pend/h."""
    f = m_pend * (g + ddz_pend) / h * x_pend + M_pend / h
    assert sp.simplify(f - m_pend * pendulum_accel()) == 0      # (4) F = m x''
    return f


def wheel_accel():
    """Takenaka (6): theta_wheel'' = M_wheel / I_wheel."""
    return M_wheel / I_wheel


def wheel_shift():
    """Takenaka (7): x_wheel = C_wheel theta_wheel."""
    return C_wheel * theta_w


# --- exact discretization (24) --------------------------------------------------
def _zoh(Ac, Bc):
    """A = exp(Ac dt), B = int_0^dt exp(Ac s) ds Bc, from SymPy's matrix exponential."""
    s = sp.Symbol("s", nonnegative=True)
    Phi = (Ac * s).exp()
    A = Phi.subs(s, dt)
    B = (Phi * Bc).applyfunc(lambda e: sp.integrate(e, (s, 0, dt)))
    return A, B


def zoh_unit_closed_forms():
    """(A, b) for a unit-gain input (x'' = w2 x + u), w2 > 0 and w2 < 0, as written in C.

    A = [[C, S], [w2 S, C]], b = (Bx, S) with, for w2 > 0, x = w dt:
    C = cosh x = 1 + 2 sinh^2(x/2), S = sinh(x)/w = 2 sinh(x/2) cosh(x/2)/w,
    Bx = (cosh x - 1)/w2 = 2 sinh^2(x/2)/w2; for w2 < 0: C = cos x = 1 - 2 sin^2(x/2),
    S = sin(x)/w = 2 sin(x/2) cos(x/2)/w, Bx = 2 sin^2(x/2)/w^2.
    Each is checked against the matrix exponential.
    """
    forms = {}
    for sign, (C, S, Bx) in {
        # Half angles only: one sinh (its cosh is sqrt(1 + sinh^2) in C) or one sin/cos pair.
        +1: (1 + 2 * sp.sinh(w * dt / 2) ** 2, 2 * sp.sinh(w * dt / 2) * sp.cosh(w * dt / 2) / w,
             2 * sp.sinh(w * dt / 2) ** 2 / w ** 2),
        -1: (1 - 2 * sp.sin(w * dt / 2) ** 2, 2 * sp.sin(w * dt / 2) * sp.cos(w * dt / 2) / w,
             2 * sp.sin(w * dt / 2) ** 2 / w ** 2),
    }.items():
        Ac = sp.Matrix([[0, 1], [sign * w ** 2, 0]])
        A_ref, B_ref = _zoh(Ac, sp.Matrix([0, 1]))
        A = sp.Matrix([[C, S], [sign * w ** 2 * S, C]])
        b = sp.Matrix([Bx, S])
        for e in list(A - A_ref) + list(b - B_ref):
            e = sp.simplify(e.rewrite(sp.exp))
            if e != 0:
                raise AssertionError(f"closed form of (24) does not match the matrix exponential: {e}")
        forms[sign] = (A, b)
    return forms


def zoh_unit_series(order: int = SERIES_ORDER):
    """Taylor series of C, S, Bx in z = w2 dt^2 (valid for every sign of w2).

    C = sum z^n/(2n)!, S = dt sum z^n/(2n+1)!, Bx = dt^2 sum z^n/(2n+2)!,
    obtained as series of the w2 > 0 closed form with w = sqrt(z)/dt and
    checked against the explicit coefficients.
    """
    x = sp.sqrt(z)
    exprs = [sp.cosh(x), sp.sinh(x) / x, (sp.cosh(x) - 1) / z]
    polys = []
    for e, off in zip(exprs, (0, 1, 2)):
        p = sp.series(e, z, 0, order + 1).removeO()
        explicit = sum(z ** n / sp.factorial(2 * n + off) for n in range(order + 1))
        assert sp.expand(p - explicit) == 0
        polys.append(sp.horner(sp.Poly(p, z).as_expr(), wrt=z))
    C, S1, B1 = polys
    return C, dt * S1, dt ** 2 * B1


def zoh_pendulum_exprs(kind: str, gain=None):
    """A (row-major, 4) and B (2) of (24) for the pendulum input M_pend: b * gain, gain = 1/(h m_pend).

    kind: "series" (in w2 and dt), "hyperbolic" or "trigonometric" (in w2 and dt,
    w = sqrt(|w2|) written out).
    """
    if kind == "series":
        C, S, Bx = zoh_unit_series()
        zz = w2 * dt ** 2
        C, S, Bx = (e.subs(z, zz) for e in (C, S, Bx))
        A = [C, S, w2 * S, C]
        b = [Bx, S]
    else:
        sign = +1 if kind == "hyperbolic" else -1
        A_, b_ = zoh_unit_closed_forms()[sign]
        root = sp.sqrt(sign * w2)
        A = [e.subs(w, root) for e in A_]
        b = [e.subs(w, root) for e in b_]
        if sign > 0:   # cosh(x/2) = sqrt(1 + sinh(x/2)^2) for real x: one sinh call, no cosh
            half = sp.sinh(root * dt / 2)
            A = [e.subs(sp.cosh(root * dt / 2), sp.sqrt(1 + half ** 2)) for e in A]
            b = [e.subs(sp.cosh(root * dt / 2), sp.sqrt(1 + half ** 2)) for e in b]
        A[2] = w2 * b[1]   # sign w^2 = w2: use the input itself, not sqrt(|w2|)^2
        b[0] = 2 * (sp.sinh(root * dt / 2) if sign > 0 else sp.sin(root * dt / 2)) ** 2 / (sign * w2)
    gain = 1 / (h * m_pend) if gain is None else gain
    return A, [e * gain for e in b]


def wheel_zoh():
    """(6) discretized exactly (zero-order hold): theta(k+1), omega(k+1) from theta, omega, M_wheel."""
    A, b = _zoh(sp.Matrix([[0, 1], [0, 0]]), sp.Matrix([0, 1 / I_wheel]))
    nxt = A * sp.Matrix([theta_w, omega_w]) + b * M_wheel
    return [sp.simplify(e) for e in nxt]


# --- Appendix B -----------------------------------------------------------------
def row_step(r_next, A):
    """Backward recursion of (35)/(37): r(j) = r(j+1) A(j), r(k_E) = (0 1) Gamma_cyc^-1 = (1, gamma_q)."""
    M = sp.Matrix(2, 2, list(A))
    out = sp.Matrix([list(r_next)]) * M
    return list(out)


def matrix_product(P, A):
    """phi <- P A: one factor of the product (26)/(28) (A(k-1) ... A(j) built from the right)."""
    return list(sp.Matrix(2, 2, list(P)) * sp.Matrix(2, 2, list(A)))


def cyc_eigen(phi):
    """Takenaka (29)-(34): eigenvalues lambda_p < lambda_q of phi_cyc and Gamma_cyc^-1 = [[1, -gamma_p], [1, gamma_q]].

    The rows of Gamma_cyc^-1 are left eigenvectors, (1, gamma) phi = lambda (1, gamma),
    i.e. a + gamma c = lambda and b + gamma d = lambda gamma.  With
    D = sqrt((a - d)^2 + 4 b c), lambda = (a + d -+ D)/2, and of the two equal
    expressions for gamma the one without cancellation is used:
    gamma_q = 2 b / ((a - d) + D) if a >= d else ((d - a) + D) / (2 c),
    gamma_p = 2 b / ((d - a) + D) if d >= a else ((a - d) + D) / (2 c)  (with the sign of (30)).
    """
    a, b, c, d = phi
    D = sp.sqrt((a - d) ** 2 + 4 * b * c)
    lam_p = (a + d - D) / 2
    lam_q = (a + d + D) / 2
    gq = sp.Piecewise((2 * b / ((a - d) + D), a >= d), ((d - a + D) / (2 * c), True))
    gp = sp.Piecewise((2 * b / ((d - a) + D), d >= a), ((a - d + D) / (2 * c), True))
    # symbolic check of the left-eigenvector identities on the generic branch
    for lam, gam in ((lam_q, (d - a + D) / (2 * c)), (lam_p, -(a - d + D) / (2 * c))):
        assert sp.simplify(a + gam * c - lam) == 0
        assert sp.simplify(sp.expand(b + gam * d - lam * gam)) == 0 or \
            sp.simplify((b + gam * d - lam * gam).subs(D ** 2, (a - d) ** 2 + 4 * b * c)) == 0
    return lam_p, lam_q, gp, gq, D ** 2


def gains(r_k, r_k1, B, decay):
    """alpha_still (41), and K_x, K_v of (43)-(44), derived from (37), (38) and (42).

    With r(j) = (0 1) Gamma_cyc^-1 phi_curr(k_E, j), (37) gives q_k^E = r(k) x(k)
    and (38) q_{k+1}^E = r(k) x(k) + r(k+1) B(k) M_pend.  (39)-(40) give
    alpha_still(k) = r(k+1) (1 0)^T / r(k) (1 0)^T  (41).  Asking
    q_{k+1}^E = alpha_still(k) e^{-dT/T_conv} q_k^E  (42) and solving for M_pend:
    M_pend = -(1 - alpha_still e^{-dT/T_conv}) r(k) x(k) / (r(k+1) B(k))  (43),
    i.e. M_pend = -K_x x_pend - K_v x_pend' with
    K_x = (1 - alpha_still e^{-dT/T_conv}) r(k) (1 0)^T / (r(k+1) B(k)),
    K_v = (1 - alpha_still e^{-dT/T_conv}) r(k) (0 1)^T / (r(k+1) B(k))  (44, corrected).
    """
    alpha = r_k1[0] / r_k[0]
    den = r_k1[0] * B[0] + r_k1[1] * B[1]
    c = 1 - alpha * decay
    Kx, Kv = c * r_k[0] / den, c * r_k[1] / den
    # check (42) symbolically: q(k+1) with M = -Kx x - Kv v equals alpha decay q(k)
    xs, vs = sp.symbols("xs vs", real=True)
    M = -Kx * xs - Kv * vs
    q_k = r_k[0] * xs + r_k[1] * vs
    q_k1 = q_k + den * M
    assert sp.simplify(q_k1 - alpha * decay * q_k) == 0
    return alpha, Kx, Kv


def limiter_2d(F_u, M_u, F_min, F_max, M_min, M_max, hh):
    """Takenaka Sec. 4.4 (Fig. 9): the two-dimensional limiter in closed form.

    A change dM_pend of the pendulum moment moves (F, M) by (dM_pend/h, dM_pend)
    ((14), (19)): along the line of slope h.  A change dM_wheel moves M only.
    Write the output as (F_u + t, M_u + h t + e) (dM_pend = h t, dM_wheel = e).
    Priorities: 1) inside [F_min, F_max] x [M_min, M_max]; 2) |e| minimal;
    3) |t| minimal.  t must lie in [a, b] = [F_min - F_u, F_max - F_u]; e can
    be 0 iff t lies in T0 = [(M_min - M_u)/h, (M_max - M_u)/h].  The minimizers
    of |e| over [a, b] are [lo, hi] = [a, b] clipped to T0 when they overlap
    (Fig. 9 (a)), else the end of [a, b] nearest to T0 (Fig. 9 (b)); both cases
    are lo = min(max(T0lo, a), b), hi = max(min(T0hi, b), a).  Then
    t = clamp(0, lo, hi) and e follows from clipping M.  An input inside the
    rectangle gives t = 0, e = 0 exactly; F_min = F_max = M_min = M_max = 0
    gives exactly (0, 0).
    """
    a = F_min - F_u
    b = F_max - F_u
    t0lo = (M_min - M_u) / hh
    t0hi = (M_max - M_u) / hh
    lo = sp.Min(sp.Max(t0lo, a), b)
    hi = sp.Max(sp.Min(t0hi, b), a)
    tt = sp.Max(lo, sp.Min(0, hi))
    M_line = M_u + hh * tt
    M_ltd = sp.Max(M_min, sp.Min(M_max, M_line))
    F_ltd = sp.Max(F_min, sp.Min(F_max, F_u + tt))
    return F_ltd, M_ltd, hh * tt, M_ltd - M_line


def allowed_ranges(F_z, x_zmp, s_min, s_max, w_mu, margin):
    """Allowed ranges of Sec. 4.2/4.4 from the vertical reaction F_z.

    Force: [-w mu F_z, w mu F_z].  Moment about the target ZMP: the pendulum
    relation (3) with a ZMP shift p gives M = -F_z p, so keeping the ZMP in the
    support polygon shrunk by `margin`, [s_min + margin, s_max - margin]
    (collapsed to its midpoint if too short), gives
    [F_z (x_zmp - s_hi), F_z (x_zmp - s_lo)].  F_z <= 0 (flight) gives [0, 0].
    """
    Fz = sp.Max(F_z, 0)
    mid = (s_min + s_max) / 2
    lo = sp.Min(s_min + margin, mid)
    hi = sp.Max(s_max - margin, mid)
    return -w_mu * Fz, w_mu * Fz, Fz * (x_zmp - hi), Fz * (x_zmp - lo)


# --- FF-stage stabilizer by discrete LQR (not in the paper; docs/biped_running.md) -------------------
M_ps, M_ws = sp.symbols("M_pend_stab M_wheel_stab", real=True)


def lqr_outputs():
    """The weighted outputs of the combined perturbation model as y = C s + D u, s = (x_pend - x_target,
    x_pend', theta_wheel, theta_wheel'), u = (M_pend_stab, M_wheel_stab):
    the total stabilization moment about the target ZMP, M_pend_stab + M_wheel_stab ((11), (19): the
    pendulum's moment about the ZMP is its M_pend (3), the flywheel's I_wheel theta'' = M_wheel (6)),
    the stabilization's horizontal force m_pend w2 x_pend + M_pend_stab / h ((5) with w2 = (g + z'')/h),
    and the four states.  Returns (names, C, D) with C, D SymPy matrices in w2, m_pend, h."""
    s = sp.Matrix([x_pend, v_pend, theta_w, omega_w])
    u = sp.Matrix([M_ps, M_ws])
    F = pendulum_force().subs({M_pend: M_ps}).subs(g + ddz_pend, w2 * h)
    y = sp.Matrix([M_ps + M_ws, sp.expand(F), x_pend, v_pend, theta_w, omega_w])
    assert sp.simplify(F - (m_pend * w2 * x_pend + M_ps / h)) == 0
    return ["M_total", "F_stab", "x", "v", "theta", "omega"], y.jacobian(s), y.jacobian(u)


def lqr_ff_model(values: dict):
    """(A, B) of the combined perturbation model for one sample at w2 = g/h: the pendulum (24)
    (zoh_pendulum_exprs, input M_pend_stab with gain 1/(h m_pend)) and the flywheel (6) (wheel_zoh),
    as floats from values = {m_pend, h, g, I_wheel, dt}."""
    import numpy as np
    sub = {m_pend: values["m_pend"], h: values["h"], g: values["g"], I_wheel: values["I_wheel"], dt: values["dt"]}
    sub[w2] = values["g"] / values["h"]
    Ap, Bp = zoh_pendulum_exprs("hyperbolic")
    A = np.zeros((4, 4))
    B = np.zeros((4, 2))
    A[:2, :2] = np.array([float(sp.N(e.subs(sub), 30)) for e in Ap]).reshape(2, 2)
    B[:2, 0] = [float(sp.N(e.subs(sub), 30)) for e in Bp]
    wn = wheel_zoh()
    for i, e in enumerate(wn):
        A[2 + i, 2] = float(sp.N(sp.diff(e, theta_w).subs(sub), 30))
        A[2 + i, 3] = float(sp.N(sp.diff(e, omega_w).subs(sub), 30))
        B[2 + i, 1] = float(sp.N(sp.diff(e, M_wheel).subs(sub), 30))
    return A, B


def lqr_ff_gains(values: dict, weights: dict):
    """Discrete LQR gains K (2 x 4) of the FF stage's stabilizer: u = -K s with s, u of lqr_outputs,
    minimizing sum_k y' W y + r |u|^2 with W = diag(w_M, w_F, q_x, 0, q_theta, 0) on the model of
    lqr_ff_model (scipy.linalg.solve_discrete_are with the cross term).  The periodic gait's w2 varies
    (0 in flight, up to ~3 g/h in stance); its mean is g/h because z_pend'' has mean 0 over a period.
    Returns (K, closed-loop eigenvalues)."""
    import numpy as np
    from scipy.linalg import solve_discrete_are
    A, B = lqr_ff_model(values)
    _, C, D = lqr_outputs()
    sub = {m_pend: values["m_pend"], h: values["h"], w2: values["g"] / values["h"]}
    Cn = np.array(C.subs(sub).evalf(30), dtype=float)
    Dn = np.array(D.subs(sub).evalf(30), dtype=float)
    W = np.diag([weights["w_M"], weights["w_F"], weights["q_x"], 0.0, weights["q_theta"], 0.0])
    Q = Cn.T @ W @ Cn
    R = Dn.T @ W @ Dn + weights["r"] * np.eye(2)
    N = Cn.T @ W @ Dn
    P = solve_discrete_are(A, B, Q, R, s=N)
    K = np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)
    eig = np.linalg.eigvals(A - B @ K)
    if not np.all(np.abs(eig) < 1.0):
        raise ValueError(f"LQR closed loop not stable: |eig| = {np.abs(eig)}")
    return K, eig

"""A(k), B(k) of Takenaka (24): the emitted C against scipy.linalg.expm, det A = 1,
both sides of w2 = 0 (flight), and lambda_p lambda_q = 1 of (29)."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

from verify.reference import biped as R
from verify.clib.biped import CStage, zoh
from verify.tests.conftest import build_target

W2 = sorted({*np.linspace(-50.0, 200.0, 501).tolist(), 0.0, 1e-12, -1e-12, 1e-300, -1e-300, 1e-6, -1e-6})
DTS = [0.001, 0.005, 0.01, 0.05, 0.2]         # |w2 dt^2| from 0 to 8: all three branches of biped_zoh
REL_DOUBLE = 1e-12
REL_FLOAT = 2e-6                              # a few float ulps (6e-8) times the sinh/cosh condition at |z| <= 8


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


def exact(w2, dt, gain):
    M = np.zeros((3, 3))
    M[0, 1], M[1, 0], M[1, 2] = 1.0, w2, gain
    E = expm(M * dt)
    return E[:2, :2].ravel(), E[:2, 2]


def relerr(got, ref):
    """Largest entrywise relative error (an exact zero must come out exactly zero)."""
    got, ref = np.asarray(got, float), np.asarray(ref, float)
    err = np.abs(got - ref)
    return float(np.max(np.where(ref == 0, np.where(err == 0, 0.0, np.inf), err / np.abs(np.where(ref == 0, 1, ref)))))


@pytest.mark.parametrize("precision,tol", [("double", REL_DOUBLE), ("float", REL_FLOAT)])
def test_zoh_matches_expm(precision, tol):
    m = R.Model.from_params()
    gain = 1.0 / (m.h * m.m_pend)
    worst = 0.0
    for dt in DTS:
        for w2 in W2:
            A, B = zoh(precision, w2, dt)
            assert all(math.isfinite(v) for v in A + B), (w2, dt)
            if precision == "float":        # the exact result for the inputs the float build received
                w2, dt = float(np.float32(w2)), float(np.float32(dt))
            Ae, Be = exact(w2, dt, gain)
            e = max(relerr(A, Ae), relerr(B, Be))   # entrywise: A[2] = w2 S vanishes with w2
            worst = max(worst, e)
            assert e <= tol, f"{precision} w2={w2} dt={dt}: rel err {e:.3g}"
    print(f"max relative |A,B - expm| ({precision}): {worst:.3g}")


@pytest.mark.parametrize("precision,tol", [("double", 4e-15), ("float", 2e-6)])
def test_det_A_is_one(precision, tol):
    for dt in DTS:
        for w2 in W2:
            A, _ = zoh(precision, w2, dt)
            det = A[0] * A[3] - A[1] * A[2]
            # det = C^2 - w2 S^2 loses digits when C is large: bound by C^2 eps
            assert abs(det - 1.0) <= tol * max(1.0, A[0] * A[0]), (w2, dt, det)


def test_flight_is_free_motion_exactly():
    """w2 = 0 (z_pend'' = -g): A = [[1, dt], [0, 1]], B = (dt^2/2, dt)/(h m) to rounding."""
    m = R.Model.from_params()
    for dt in DTS:
        A, B = zoh("double", 0.0, dt)
        assert A == [1.0, dt, 0.0, 1.0]
        assert B == pytest.approx([dt * dt / 2 / (m.h * m.m_pend), dt / (m.h * m.m_pend)], rel=1e-15)


def test_continuous_across_zero_and_branch_switch():
    """Series and closed forms agree where biped_zoh switches (|w2 dt^2| = 1) and around w2 = 0."""
    dt = 0.05
    for z in (1.0 - 1e-12, 1.0 + 1e-12, -1.0 + 1e-12, -1.0 - 1e-12):
        a, b = zoh("double", z / dt ** 2, dt)
        a2, b2 = zoh("double", z / dt ** 2 * (1 + 2e-12), dt)
        assert np.allclose(a, a2, rtol=1e-11, atol=0) and np.allclose(b, b2, rtol=1e-11, atol=0)
    lo, hi = zoh("double", -1e-12, dt), zoh("double", 1e-12, dt)
    assert np.allclose(lo[0], hi[0], rtol=1e-14) and np.allclose(lo[1], hi[1], rtol=1e-14)


def test_symbolic_closed_forms_are_the_matrix_exponential():
    from derive.biped import takenaka as m
    m.zoh_unit_closed_forms()       # raises if a closed form differs from exp(Ac t)
    C, S, Bx = m.zoh_unit_series()
    import sympy as sp
    import mpmath
    for z0 in (0.3 * m.Z_SERIES, -0.7 * m.Z_SERIES, m.Z_SERIES):   # the series' own range
        val = {m.z: z0, m.dt: 1.0}
        x = mpmath.sqrt(abs(mpmath.mpf(z0)))
        ref = (mpmath.cosh(x), mpmath.sinh(x) / x, (mpmath.cosh(x) - 1) / z0) if z0 > 0 else \
              (mpmath.cos(x), mpmath.sin(x) / x, (mpmath.cos(x) - 1) / z0)
        ref = [float(v) for v in ref]
        got = [float(sp.N(e.subs(val), 30)) for e in (C, S, Bx)]
        assert got == pytest.approx(ref, rel=1e-16)


@pytest.mark.parametrize("precision,tol", [("double", 1e-12), ("float", 1e-4)])
def test_lambda_product_is_one_periodic_gait_with_flight(precision, tol):
    """(29): det A(k) = 1, so lambda_p lambda_q = 1 for a periodic z_pend'' with flight phases."""
    p = R.load_params()
    prof = R.step_profile(p)
    ddz = [x[1] for x in prof]
    assert any(x[0] == 0 for x in prof) and any(x[0] == 1 for x in prof)
    s = CStage(precision, 0)
    assert s.plan(ddz, ddz) == 0
    lp, lq = s.st.lambda_p, s.st.lambda_q
    assert lp < 1.0 < lq
    assert abs(lp * lq - 1.0) <= tol
    ref = R.plan(R.Model.from_params(p), ddz, ddz)
    assert abs(ref.lam_p * ref.lam_q - 1.0) <= 1e-12
    assert lq == pytest.approx(ref.lam_q, rel=1e-12 if precision == "double" else 1e-4)
    assert s.st.gamma_q == pytest.approx(ref.gamma_q, rel=1e-12 if precision == "double" else 1e-4)
    # (33)-(34): Gamma^-1 phi Gamma is diagonal with (lambda_p, lambda_q)
    Ginv = np.array([[1.0, -ref.gamma_p], [1.0, ref.gamma_q]])
    L = Ginv @ ref.phi_cyc @ np.linalg.inv(Ginv)
    assert np.allclose(L, np.diag([ref.lam_p, ref.lam_q]), atol=1e-12 * ref.lam_q)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_dispatcher_assembles_the_forms(precision):
    """biped_zoh assembles A, B from its form's entries (biped_zoh_<form>_entries: A = [C, S, w2 S, C],
    B = [Bx, S] inv_hm): equal to the public form biped_zoh_<form> to a few ulp (the same values,
    products rounded in another order), on every branch."""
    from derive.biped.takenaka import Z_SERIES
    from verify.clib.biped import load
    ffi, lib = load(precision)
    real = np.float64 if precision == "double" else np.float32
    eps = float(np.finfo(real).eps)
    inv_hm = 0.37                                             # any gain: B is linear in it
    seen = set()
    for dt in DTS:
        for w2 in W2:
            z = (real(dt) * real(dt)) * real(w2)              # as biped_zoh computes it
            form = "series" if abs(z) <= real(Z_SERIES) else "hyperbolic" if z > 0 else "trigonometric"
            seen.add(form)
            A, B = zoh(precision, w2, dt, inv_hm)
            A2, B2 = ffi.new("ipc_real_t[4]"), ffi.new("ipc_real_t[2]")
            getattr(lib, f"biped_zoh_{form}")(w2, dt, inv_hm, A2, B2)
            got, ref = np.array(A + B), np.array(list(A2) + list(B2))
            assert np.all(np.abs(got - ref) <= 4 * eps * np.abs(ref)), (precision, form, w2, dt, got, ref)
    assert seen == {"series", "hyperbolic", "trigonometric"}

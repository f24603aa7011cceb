"""The two-dimensional limiter of Takenaka Sec. 4.4 (Fig. 9) and the allowed
ranges of Sec. 4.2/4.4: property tests (hypothesis) of the emitted C against
a brute-force search and the reference, exact zeros for F_z = 0."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from verify.reference import biped as R
from verify.clib.biped import limiter, load
from verify.tests.conftest import build_target

H = R.Model.from_params().h
finite = st.floats(min_value=-2000.0, max_value=2000.0, allow_nan=False, allow_infinity=False)
width = st.floats(min_value=0.0, max_value=800.0, allow_nan=False)


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


def rect(f0, fw, m0, mw):
    return (f0, f0 + fw, m0, m0 + mw)


def brute_force(F_u, M_u, rg, h, n=4001):
    """Lexicographic min of (|dM_wheel|, |dM_pend|) over a dense grid of pendulum changes t.

    A candidate output is (F_u + t, clip(M_u + h t)) with t such that F_u + t is
    in [F_min, F_max]; its flywheel change is the clipping, its pendulum change h t.
    """
    F_min, F_max, M_min, M_max = rg
    ts = np.unique(np.r_[np.linspace(F_min - F_u, F_max - F_u, n), 0.0 if F_min <= F_u <= F_max else F_min - F_u,
                         np.clip([(M_min - M_u) / h, (M_max - M_u) / h], F_min - F_u, F_max - F_u)])
    line = M_u + h * ts
    e = np.abs(np.clip(line, M_min, M_max) - line)
    best_e = e.min()
    ok = e <= best_e + 1e-9 * (1 + abs(M_u) + h * np.abs(ts).max())
    best_t = np.abs(ts[ok]).min()
    return best_e, h * best_t


@settings(max_examples=400, deadline=None)
@given(finite, finite, finite, width, finite, width)
def test_output_in_rectangle_and_minimal(F_u, M_u, f0, fw, m0, mw):
    rg = rect(f0, fw, m0, mw)
    F, M, dMp, dMw = limiter("double", F_u, M_u, rg)
    # condition 1: inside the allowed rectangle
    assert rg[0] <= F <= rg[1] and rg[2] <= M <= rg[3]
    # the output is the input moved by the two moment changes (Fig. 8 distributor)
    assert F == pytest.approx(F_u + dMp / H, abs=1e-9 * (1 + abs(F_u) + abs(dMp)))
    assert M == pytest.approx(M_u + dMp + dMw, abs=1e-9 * (1 + abs(M_u) + abs(dMp) + abs(dMw)))
    # conditions 2 and 3 against the brute force
    be, bp = brute_force(F_u, M_u, rg, H)
    scale = 1e-6 * (1 + abs(F_u) + abs(M_u) + abs(f0) + fw + abs(m0) + mw) * H
    assert abs(dMw) <= be + scale, (abs(dMw), be)
    assert abs(dMp) <= bp + 4 * H * (fw + 1) / 4000 + scale, (abs(dMp), bp)
    # the reference's case analysis (Fig. 9 (a)/(b)) gives the same point
    ref = R.limiter_2d(F_u, M_u, rg, H)
    assert np.allclose([F, M, dMp, dMw], ref, rtol=1e-12, atol=1e-9)


@settings(max_examples=300, deadline=None)
@given(finite, width, finite, width, st.floats(0.0, 1.0), st.floats(0.0, 1.0))
def test_inside_passes_unchanged(f0, fw, m0, mw, a, b):
    rg = rect(f0, fw, m0, mw)
    F_u = min(max(rg[0] + a * fw, rg[0]), rg[1])
    M_u = min(max(rg[2] + b * mw, rg[2]), rg[3])
    for precision in ("double", "float"):
        if precision == "float":
            F_u, M_u = float(np.float32(F_u)), float(np.float32(M_u))
            rg32 = tuple(float(np.float32(v)) for v in rg)
            if not (rg32[0] <= F_u <= rg32[1] and rg32[2] <= M_u <= rg32[3]):
                continue
            rg_ = rg32
        else:
            rg_ = rg
        F, M, dMp, dMw = limiter(precision, F_u, M_u, rg_)
        assert (F, M, dMp, dMw) == (F_u, M_u, 0.0, 0.0)


@settings(max_examples=300, deadline=None)
@given(finite, finite, finite, st.floats(-0.2, 0.3))
def test_flight_gives_exact_zero(F_u, M_u, x_zmp, dummy):
    """F_z = 0: the ranges are [0, 0] and the limiter returns exactly (0, 0)."""
    ffi, lib = load("double")
    rg = ffi.new("ipc_real_t[4]")
    for F_z in (0.0, -0.0, -5.0):
        lib.biped_allowed_ranges(F_z, x_zmp * 1e-3, -0.08, 0.14, 0.3, 0.02, rg)
        assert list(rg) == [0.0, 0.0, 0.0, 0.0]
        for precision in ("double", "float"):
            F, M, _, _ = limiter(precision, F_u, M_u, list(rg))
            assert F == 0.0 and M == 0.0


def test_line_misses_rectangle_changes_flywheel_least():
    """Fig. 9 (b): the line of slope h through the input misses the rectangle."""
    rg = (-10.0, 10.0, -5.0, 5.0)
    F_u, M_u = 0.0, 200.0        # line M = 200 + h t never reaches |M| <= 5 for |t| <= 10
    F, M, dMp, dMw = limiter("double", F_u, M_u, rg)
    assert (F, M) == (-10.0, 5.0)          # corner nearest to the line
    assert dMp == pytest.approx(-10.0 * H) and dMw == pytest.approx(5.0 - (200.0 - 10.0 * H))


def test_line_meets_rectangle_changes_pendulum_only():
    """Fig. 9 (a): move along the line of slope h to the nearest boundary point; flywheel unchanged."""
    rg = (-100.0, 100.0, -5.0, 5.0)
    F, M, dMp, dMw = limiter("double", 20.0, 30.0, rg)
    # M_u + h ((M_max - M_u)/h) may round one ulp above M_max (it did for h = 0.8578 from the
    # full model, not for h = 0.8): the flywheel change is then that ulp, not exactly 0.
    assert abs(dMw) <= 4 * np.finfo(float).eps * 30.0
    assert M == pytest.approx(5.0) and F == pytest.approx(20.0 - 25.0 / H)


def test_allowed_ranges_formula():
    """Sec. 4.2: +-w mu F_z; Sec. 4.4: the ZMP stays in the polygon shrunk by the margin (M = -F_z dZMP)."""
    m = R.Model.from_params()
    ffi, lib = load("double")
    rg = ffi.new("ipc_real_t[4]")
    F_z, x_zmp = 800.0, 0.03
    lib.biped_allowed_ranges(F_z, x_zmp, -0.08, 0.14, m.w_mu, m.zmp_margin, rg)
    assert list(rg) == pytest.approx(list(R.allowed_ranges(m, F_z, x_zmp, -0.08, 0.14)), rel=1e-15)
    assert rg[1] == pytest.approx(m.w_mu * F_z) and rg[0] == -rg[1]
    # ZMP = x_zmp - M/F_z at the moment bounds lands on the shrunk polygon
    assert x_zmp - rg[2] / F_z == pytest.approx(0.14 - m.zmp_margin)
    assert x_zmp - rg[3] / F_z == pytest.approx(-0.08 + m.zmp_margin)
    assert rg[2] <= 0.0 <= rg[3]

"""The small emitted kernels one by one: (3)-(5), (6)-(7), (29)-(34), (41)-(44),
the target low-pass, the limiter in float; and the scenario program builds
warning-free under gcc and clang."""
import math
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy.linalg import expm

from verify.reference import biped as R
from verify.clib.biped import limiter, load
from verify.tests.conftest import ROOT, build_target

M = R.Model.from_params()


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


def out1(ffi):
    return ffi.new("ipc_real_t *")


def test_pendulum_force_is_mass_times_acceleration():
    """(4): F_pend = m_pend x_pend'' with x_pend'' from (3) and F_pend from (5)."""
    ffi, lib = load("double")
    a, f = out1(ffi), out1(ffi)
    rng = np.random.default_rng(0)
    for x, dz, Mp in rng.normal(size=(200, 3)) * [0.1, 10.0, 50.0]:
        lib.biped_pend_accel(x, dz, Mp, M.m_pend, M.h, M.g, a)
        lib.biped_pend_force(x, dz, Mp, M.m_pend, M.h, M.g, f)
        assert a[0] == pytest.approx((M.g + dz) / M.h * x + Mp / (M.h * M.m_pend), rel=1e-14, abs=1e-14)
        assert f[0] == pytest.approx(M.m_pend * a[0], rel=1e-13, abs=1e-12)


def test_flywheel_step_is_exact_and_pd_gains():
    """(6) with a held moment vs expm; Sec. 4.3 PD gains I omega^2, 2 zeta I omega; (7) shift."""
    ffi, lib = load("double")
    p = R.load_params()["control"]
    # zero-order hold of theta'' = M / I by the matrix exponential of the augmented system
    aug = np.zeros((3, 3))
    aug[0, 1], aug[1, 2] = 1.0, 1.0 / M.I_wheel
    E = expm(aug * M.dt)
    A, B = E[:2, :2], E[:2, 2]
    w, nxt, Mw, xw = ffi.new("ipc_real_t[2]"), ffi.new("ipc_real_t[2]"), out1(ffi), out1(ffi)
    for th, om, mom in ((0.1, -0.3, 5.0), (-0.02, 1.0, -40.0)):
        w[0], w[1] = th, om
        lib.biped_wheel_step(w, mom, M.I_wheel, M.dt, nxt)
        assert list(nxt) == pytest.approx(list(A @ [th, om] + B * mom), rel=1e-14)
        kp = M.I_wheel * p["wheel_omega"] ** 2
        kd = 2 * p["wheel_zeta"] * M.I_wheel * p["wheel_omega"]
        lib.biped_wheel_stab(w, kp, kd, Mw)
        assert Mw[0] == pytest.approx(-kp * th - kd * om, rel=1e-14)
        lib.biped_wheel_shift(th, M.C_wheel, xw)
        assert xw[0] == pytest.approx(M.C_wheel * th, rel=1e-15)        # (7)
    # the closed flywheel loop is stable in discrete time
    Acl = A - np.outer(B, [M.kp_wheel, M.kd_wheel])
    assert np.max(np.abs(np.linalg.eigvals(Acl))) < 1.0


@pytest.mark.parametrize("seed", range(5))
def test_cyc_eigen_against_numpy(seed):
    """(29)-(34) for products of random A(k): both branches of the gamma formulas."""
    ffi, lib = load("double")
    rng = np.random.default_rng(seed)
    P = np.eye(2)
    for _ in range(int(rng.integers(5, 80))):
        P = R.zoh(rng.uniform(-5, 40), 0.005 * rng.uniform(0.5, 3))[0] @ P
    if seed % 2:
        P = P.T.copy() * 1.0
        P = np.array([[P[1, 1], P[0, 1]], [P[1, 0], P[0, 0]]])   # swap the diagonal: the other branch
    phi = ffi.new("ipc_real_t[4]", list(P.ravel()))
    lam, gam, disc = ffi.new("ipc_real_t[2]"), ffi.new("ipc_real_t[2]"), out1(ffi)
    lib.biped_cyc_eigen(phi, lam, gam, disc)
    lp, lq, gp, gq, Ginv = R.eigen_cyc(P)
    assert disc[0] > 0
    assert [lam[0], lam[1]] == pytest.approx([lp, lq], rel=1e-12)
    assert [gam[0], gam[1]] == pytest.approx([gp, gq], rel=1e-10)
    G = np.array([[1.0, -gam[0]], [1.0, gam[1]]])
    assert np.allclose(G @ P @ np.linalg.inv(G), np.diag([lam[0], lam[1]]), atol=1e-10 * lq)


def test_gains_give_the_designed_decay():
    """(41)-(44): q(k+1) = r(k) x + r(k+1) B M with M = -K_x x - K_v v equals alpha e^{-dT/T_conv} q(k)."""
    ffi, lib = load("double")
    rng = np.random.default_rng(1)
    a, kx, kv = out1(ffi), out1(ffi), out1(ffi)
    for _ in range(100):
        rk, rk1 = rng.uniform(0.5, 3, 2), rng.uniform(0.5, 3, 2)
        B = rng.uniform(1e-7, 1e-4, 2)
        lib.biped_gains(ffi.new("ipc_real_t[2]", list(rk)), ffi.new("ipc_real_t[2]", list(rk1)),
                        ffi.new("ipc_real_t[2]", list(B)), M.decay, a, kx, kv)
        assert a[0] == pytest.approx(rk1[0] / rk[0], rel=1e-15)
        x = rng.normal(size=2)
        q0 = rk @ x
        q1 = q0 + (rk1 @ B) * (-kx[0] * x[0] - kv[0] * x[1])
        assert q1 == pytest.approx(a[0] * M.decay * q0, rel=1e-9, abs=1e-12)


def test_target_lowpass_step_response():
    ffi, lib = load("double")
    y = out1(ffi)
    y[0] = 0.0
    n = round(M.T_target / M.dt)
    for _ in range(n):
        lib.biped_target_lpf(y[0], 1.0, M.lpf_a, y)
    assert y[0] == pytest.approx(1 - math.exp(-1.0), rel=1e-12)


finite = st.floats(min_value=-2000.0, max_value=2000.0, allow_nan=False)
width = st.floats(min_value=0.0, max_value=800.0, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(finite, finite, finite, width, finite, width)
def test_float_limiter_stays_in_rectangle(F_u, M_u, f0, fw, m0, mw):
    f32 = lambda v: float(np.float32(v))  # noqa: E731
    rg = [f32(f0), f32(f0 + fw), f32(m0), f32(m0 + mw)]
    F, Mo, dMp, dMw = limiter("float", f32(F_u), f32(M_u), rg)
    assert rg[0] <= F <= rg[1] and rg[2] <= Mo <= rg[3]
    ref = R.limiter_2d(f32(F_u), f32(M_u), rg, M.h)
    scale = 1e-5 * (1 + abs(F_u) + abs(M_u) + abs(f0) + fw + abs(m0) + mw)
    assert np.allclose([F, Mo, dMp, dMw], ref, atol=scale * 10)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("precision", ["double", "float"])
def test_scenario_program_builds_warning_free(tmp_path, compiler, precision):
    if shutil.which(compiler) is None:
        pytest.skip(f"{compiler} not installed")
    flags = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wshadow", "-Wdouble-promotion", "-Werror", "-O2"]
    inc = [f"-I{ROOT}/generated/{precision}", f"-I{ROOT}/generated/{precision}/biped", f"-I{ROOT}/runtime_c/biped",
           f"-I{ROOT}/runtime_c/common"]
    srcs = [f"{ROOT}/generated/{precision}/biped/biped_kernels.c", f"{ROOT}/runtime_c/biped/biped_comp.c",
            f"{ROOT}/runtime_c/biped/sim_biped.c", f"{ROOT}/runtime_c/common/cli_parse.c"]
    exe = tmp_path / "sim_biped"
    r = subprocess.run([compiler, *flags, *inc, *srcs, "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = tmp_path / "run.csv"
    subprocess.run([str(exe), "--out", str(out)], check=True)
    lines = out.read_text().splitlines()
    assert len(lines) == 1 + R.load_params()["scenario"]["steps"] * len(R.step_profile(R.load_params()))

"""Appendix B and Sec. 4.1: gain tables from the backward recursion equal the
explicit products (35), unlimited FF gives M_mdfd = M_pend_stab (11) exactly,
and the divergent component decays by alpha_still(k) e^{-dT/T_conv} (42)."""
import math

import numpy as np
import pytest

from verify.reference import biped as R
from verify.clib.biped import CStage
from verify.tests.conftest import build_target

INF = float("inf")


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


@pytest.fixture(scope="module")
def gait():
    p = R.load_params()
    prof = R.step_profile(p)
    return p, R.Model.from_params(p), prof, [x[1] for x in prof]


def perturbed(ddz, seed):
    """A current gait that differs from the periodic one (different z_pend'' and length)."""
    rng = np.random.default_rng(seed)
    n = len(ddz) + int(rng.integers(-10, 10))
    src = np.interp(np.linspace(0, len(ddz) - 1, n), np.arange(len(ddz)), ddz)
    g = 9.81
    return list(np.where(src > -g, (src + g) * rng.uniform(0.8, 1.2) - g, -g))


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_tables_equal_explicit_products(gait, seed):
    """r(j) = (0 1) Gamma^-1 phi_curr(k_E, j) by O(1)-per-sample recursion (C) = explicit products (reference)."""
    p, m, prof, ddz = gait
    curr = perturbed(ddz, seed)
    s = CStage("double", 0)
    assert s.plan(curr, ddz) == 0
    ref = R.plan(m, curr, ddz)
    n = len(curr)
    r_c = np.array([[s.st.curr.r[j][0], s.st.curr.r[j][1]] for j in range(n + 1)])
    assert np.allclose(r_c, ref.curr.r, rtol=1e-12, atol=0)
    for name in ("alpha_still", "K_x", "K_v"):
        c = np.array([getattr(s.st.curr, name)[j] for j in range(n)])
        assert np.allclose(c, getattr(ref.curr, name), rtol=1e-11, atol=0), name
    # the periodic gait's table ends on (1, gamma_q) and starts on lambda_q (1, gamma_q) phi... (37)
    assert s.st.cyc.r[len(ddz)][0] == 1.0 and s.st.cyc.r[len(ddz)][1] == s.st.gamma_q
    assert s.st.cyc.r[0][0] == pytest.approx(s.st.lambda_q, rel=1e-12)
    assert s.st.cyc.r[0][1] == pytest.approx(s.st.lambda_q * s.st.gamma_q, rel=1e-12)


def run_unlimited(precision, gait, x0, v0, n_steps=4, M_full=0.0, seed=0):
    p, m, prof, ddz = gait
    s = CStage(precision, 0)
    s.st.x_pend, s.st.v_pend = x0, v0
    curr = perturbed(ddz, seed)
    assert s.plan(curr, ddz) == 0
    rows = []
    for k in range(n_steps * len(ddz)):
        active = s.st.active
        dz = curr[s.st.k] if not active else ddz[s.st.k]
        o = s.step(0.03, 1000.0, dz, 0.0, 0.0, M_full, 0.0, -INF, INF, -INF, INF)
        assert o["status"] == 0
        o["active"] = active
        rows.append(o)
    return rows, m


@pytest.mark.parametrize("precision", ["double", "float"])
def test_unlimited_ff_mdfd_equals_pend_stab_exactly(precision, gait):
    """(11): without limits M_mdfd = M_pend_stab, bit for bit; the flywheel stays at 0."""
    rows, _ = run_unlimited(precision, gait, 0.02, -0.05, M_full=7.5)
    for o in rows:
        assert o["M_mdfd"] == o["M_pend_stab"]
        assert o["limited"] == 0 and o["theta_wheel"] == 0.0 and o["M_wheel"] == 0.0
        expect = -7.5 + o["M_pend_stab"]                          # (8), in the build's arithmetic
        if precision == "float":
            expect = float(np.float32(-7.5) + np.float32(o["M_pend_stab"]))
        assert o["M_pend"] == expect


@pytest.mark.parametrize("precision,tol", [("double", 1e-10), ("float", 2e-3)])
def test_divergent_component_decays_by_design(precision, tol, gait):
    """(42): q_{k+1}^E / q_k^E = alpha_still(k) e^{-dT/T_conv} every cycle (M_full = 0, target 0)."""
    rows, m = run_unlimited(precision, gait, 0.05, 0.1, n_steps=8)
    decay = math.exp(-m.dt / m.T_conv)
    worst = 0.0
    for o in rows:
        if abs(o["q_E"]) < 1e-9:
            continue
        ratio = o["q_E_next"] / o["q_E"]
        e = abs(ratio - o["alpha_still"] * decay) / (o["alpha_still"] * decay)
        worst = max(worst, e)
        assert e <= tol, (ratio, o["alpha_still"] * decay)
    print(f"decay ratio max rel err ({precision}): {worst:.3g}")
    # and the pendulum is brought to rest: |x| + T |x'| shrinks gait after gait
    n = len(gait[3])
    size = [abs(o["x_pend"]) + m.T_conv * abs(o["v_pend"]) for o in rows[::n]]
    assert all(b < 0.8 * a for a, b in zip(size[1:], size[2:])), size
    assert size[-1] < 0.01 * size[0]


def test_decay_matches_reference_stage(gait):
    """The C stage and the reference stage give the same q^E sequence (double, 1e-12)."""
    p, m, prof, ddz = gait
    rows, _ = run_unlimited("double", gait, 0.05, 0.1, n_steps=2, seed=3)
    ref = R.Stage(m, R.FF)
    ref.x = np.array([0.05, 0.1])
    curr = perturbed(ddz, 3)
    ref.plan(curr, ddz)
    for o in rows:
        dz = curr[ref.k] if not ref.active else ddz[ref.k]
        r = ref.step(0.03, 1000.0, dz, 0.0, 0.0, 0.0, 0.0, -INF, INF, -INF, INF)
        for key in ("q_E", "q_E_next", "M_pend_stab", "x_pend", "v_pend"):
            assert r[key] == pytest.approx(o[key], rel=1e-12, abs=1e-15), key


def test_target_position_removes_the_bias(gait):
    """Fig. 18: with a constant M_full the target LPF(M_full)/(m g) removes most of the bias of M_mdfd."""
    p, m, prof, ddz = gait
    s = CStage("double", 0)
    n = len(ddz)
    Mb = 10.0
    means = []
    for st in range(60):
        assert s.plan(ddz, ddz) == 0
        acc = 0.0
        for i in range(n):
            o = s.step(0.03, 1000.0, ddz[i], 0.0, 0.0, Mb, 0.0, -INF, INF, -INF, INF)
            acc += o["M_mdfd"]
        means.append(acc / n)
    assert abs(means[0]) > 0.5 * Mb               # at first M_mdfd carries the bias
    assert abs(means[-1]) < 0.15 * Mb             # then the target takes most of it
    assert abs(means[-1] - means[-2]) < 1e-6      # periodic steady state
    assert o["x_target"] == pytest.approx(Mb / (m.m_pend * m.g), rel=1e-6)

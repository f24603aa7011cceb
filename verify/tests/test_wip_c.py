"""The generated C (through build/<precision>/libwip.so) against the reference.

Double: 1e-12 relative on 10,000 random in-domain states.  Float: within the
derived bounds of verify/reference/wip_float_bounds.py, using each function's own
"Total ops" from its generated docstring.  Plus the error statuses and the
physics identities (M symmetric positive definite, d Q / d q'' = M).
"""
import math
import re

import numpy as np
import pytest

from verify.reference import wip_float_bounds as fb
from verify.reference import wip as R
from verify.tests.conftest import ROOT, build_target
from verify.clib.wip import STATUS, WipLib

N_STATES = 10_000
REL_DOUBLE = 1e-12


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


@pytest.fixture(scope="module")
def dlib():
    return WipLib("double", build_target("build/double/libwip.so"))


def total_ops(precision, function):
    text = ""
    for f in (ROOT / "generated" / precision / "wip").glob("*.h"):
        text += f.read_text()
    m = re.search(r"Total ops: (\d+)\s*\*/\s*\w+ " + function + r"\(", text)
    assert m, f"no op count for {function}"
    return int(m.group(1))


def random_states(p, n=N_STATES, seed=1):
    rng = np.random.default_rng(seed)
    psi = rng.uniform(-p.psi_domain, p.psi_domain, n)
    th = rng.uniform(-50, 50, n)
    dpsi = rng.uniform(-10, 10, n)
    dth = rng.uniform(-60, 60, n)
    ddpsi = rng.uniform(-200, 200, n)
    ddth = rng.uniform(-500, 500, n)
    tau = rng.uniform(-5, 5, n)
    return psi, th, dpsi, dth, ddpsi, ddth, tau


def f32(x):
    return float(np.float32(x))


def check(lib, got, ref, bound_double_scale, bound_float):
    """Double: 1e-12 relative to the magnitude of the terms; float: the derived bound."""
    if lib.precision == "double":
        assert abs(got - ref) <= REL_DOUBLE * bound_double_scale, (got, ref)
    else:
        assert abs(got - ref) <= bound_float, (got, ref, bound_float)


def test_inverse_dynamics_matches_reference(lib, wip_params):
    p = wip_params
    n_ops = total_ops(lib.precision, "wip_inverse_dynamics")
    worst = 0.0
    for psi, _, dpsi, dth, ddpsi, _, _ in zip(*random_states(p)):
        if lib.precision == "float":
            psi, dpsi, dth, ddpsi = map(f32, (psi, dpsi, dth, ddpsi))
        st, tau = lib.inverse_dynamics(psi, dpsi, dth, ddpsi)
        assert st == STATUS["WIP_OK"]
        ref = R.inverse_dynamics(p, psi, dpsi, dth, ddpsi)
        scale = R.inverse_dynamics_error_bound(p, psi, dpsi, dth, ddpsi, n_ops=1) / fb.gamma(1)
        bound = fb.inverse_dynamics_bound(p, psi, dpsi, dth, ddpsi, n_ops)
        check(lib, tau, ref, scale, bound)
        worst = max(worst, abs(tau - ref) / (scale if lib.precision == "double" else bound))
    print(f"{lib.precision}: worst error / allowed = {worst:.3g}")


def test_constraint_matches_reference(lib, wip_params):
    p = wip_params
    n_ops = total_ops(lib.precision, "wip_constraint")
    for psi, _, dpsi, _, ddpsi, _, _ in zip(*random_states(p, seed=2)):
        if lib.precision == "float":
            psi, dpsi, ddpsi = map(f32, (psi, dpsi, ddpsi))
        st, dd = lib.constraint(psi, dpsi, ddpsi)
        assert st == STATUS["WIP_OK"]
        ref = R.constraint(p, psi, dpsi, ddpsi)
        scale = fb.constraint_bound(p, psi, dpsi, ddpsi, ref, 1) / fb.gamma(1)
        check(lib, dd, ref, scale, fb.constraint_bound(p, psi, dpsi, ddpsi, ref, n_ops))


def test_forward_dynamics_matches_reference(lib, wip_params):
    p = wip_params
    n_ops = total_ops(lib.precision, "wip_forward_dynamics")
    for psi, th, dpsi, dth, _, _, tau in zip(*random_states(p, seed=3)):
        if lib.precision == "float":
            psi, th, dpsi, dth, tau = map(f32, (psi, th, dpsi, dth, tau))
        got = lib.forward_dynamics([psi, th], [dpsi, dth], tau)
        ref = R.forward_dynamics(p, [psi, th], [dpsi, dth], tau)
        scale = fb.forward_dynamics_bound(p, [psi, th], [dpsi, dth], tau, ref, 1) / fb.gamma(1)
        bound = fb.forward_dynamics_bound(p, [psi, th], [dpsi, dth], tau, ref, n_ops)
        for i in range(2):
            check(lib, got[i], ref[i], scale[i], bound[i])


def test_energy_and_generalized_forces_match_reference(lib, wip_params):
    p = wip_params
    n_e = total_ops(lib.precision, "wip_total_energy")
    for psi, th, dpsi, dth, ddpsi, ddth, _ in zip(*random_states(p, n=3000, seed=4)):
        if lib.precision == "float":
            psi, th, dpsi, dth, ddpsi, ddth = map(f32, (psi, th, dpsi, dth, ddpsi, ddth))
        e = lib.total_energy([psi, th], [dpsi, dth])
        ref = R.total_energy(p, [psi, th], [dpsi, dth])
        check(lib, e, ref, fb.energy_bound(p, [psi, th], [dpsi, dth], 1) / fb.gamma(1),
              fb.energy_bound(p, [psi, th], [dpsi, dth], n_e))
        Q = lib.generalized_forces([psi, th], [dpsi, dth], [ddpsi, ddth])
        Qr = R.eom_lhs(p, [psi, th], [dpsi, dth], [ddpsi, ddth])
        scale = np.abs(R.mass_matrix(p, psi)) @ np.abs([ddpsi, ddth]) + np.array(
            fb._abs_bias(p, psi, dpsi, dth))
        for i in range(2):
            check(lib, Q[i], Qr[i], scale[i], fb.gamma(total_ops(lib.precision, "wip_generalized_forces")) * scale[i])


@pytest.mark.parametrize("order", [5, 6])
def test_trajectories_match_reference(lib, order):
    rng = np.random.default_rng(order)
    n_ops = total_ops(lib.precision, f"wip_trajectory_order{order}")
    for _ in range(N_STATES):
        t_f = rng.uniform(0.1, 3.0)
        t = rng.uniform(-0.2 * t_f, 1.2 * t_f)
        psi_0 = rng.uniform(-1.0, 1.0)
        if lib.precision == "float":
            t, t_f, psi_0 = map(f32, (t, t_f, psi_0))
        st, got = lib.trajectory(order, t, psi_0, t_f)
        assert st == STATUS["WIP_OK"]
        ref = R.trajectory(order, t, psi_0, t_f)
        scale = fb.trajectory_bound(order, t, psi_0, t_f, 1) / fb.gamma(1)
        # The float s = t / t_f is rounded once more than in the reference: allow it (u |psi^(k+1)| t).
        extra = fb.U * abs(t) * np.abs(np.array(R.trajectory(order, t, psi_0, t_f)[1:] + (0.0,)))
        for i in range(3):
            check(lib, got[i], ref[i], scale[i] + 1e-300,
                  fb.trajectory_bound(order, t, psi_0, t_f, n_ops)[i] + 4 * extra[i] + 1e-300)


def test_out_of_domain_returns_error_status(lib, wip_params):
    p = wip_params
    rng = np.random.default_rng(7)
    for psi in list(rng.uniform(p.psi_domain * 1.0001, 3.0, 500)) + [math.pi, 2 * math.pi / 3, 1e30]:
        for sgn in (1, -1):
            st, _ = lib.inverse_dynamics(sgn * psi, 0.1, 0.2, 0.3)
            assert st == STATUS["WIP_ERR_DOMAIN"]
            st, _ = lib.constraint(sgn * psi, 0.1, 0.3)
            assert st == STATUS["WIP_ERR_DOMAIN"]
    st, _ = lib.inverse_dynamics(float("nan"), 0.0, 0.0, 0.0)
    assert st == STATUS["WIP_ERR_DOMAIN"]
    st, _ = lib.trajectory(6, 0.1, -0.3, 0.0)
    assert st == STATUS["WIP_ERR_ARGUMENT"]
    st, _ = lib.trajectory(5, float("nan"), -0.3, 0.5)
    assert st == STATUS["WIP_ERR_ARGUMENT"]


def test_inside_domain_denominator_never_vanishes(wip_params):
    """The configured |psi| limit keeps alpha + beta cos psi above 5 % of its upright value;
    without the limit it would reach 0 at 120 deg for these parameters (PAPERS.md)."""
    p = wip_params
    psi = np.linspace(-p.psi_domain, p.psi_domain, 10001)
    D = p.alpha + p.beta * np.cos(psi)
    assert D.min() >= 0.05 * (p.alpha + p.beta)
    assert math.degrees(math.acos(-p.alpha / p.beta)) == pytest.approx(120.0, abs=0.5)


def test_mass_matrix_symmetric_positive_definite(dlib, wip_params):
    for psi in np.linspace(-math.pi, math.pi, 721):
        M = np.array(dlib.mass_matrix([psi, 0.0]))
        assert M[0, 1] == M[1, 0]
        assert np.all(np.linalg.eigvalsh(M) > 0)
        assert np.allclose(M, R.mass_matrix(wip_params, psi), rtol=1e-14, atol=0)


def test_dQ_dqdd_equals_mass_matrix(dlib, wip_params):
    """Q is affine in q'': unit steps in q'' give the columns of M exactly (to rounding)."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        q = [rng.uniform(-1.5, 1.5), rng.uniform(-5, 5)]
        dq = list(rng.uniform(-5, 5, 2))
        ddq = list(rng.uniform(-50, 50, 2))
        M = np.array(dlib.mass_matrix(q))
        Q0 = np.array(dlib.generalized_forces(q, dq, ddq))
        for j in range(2):
            step = list(ddq)
            step[j] += 1.0
            col = np.array(dlib.generalized_forces(q, dq, step)) - Q0
            assert np.allclose(col, M[:, j], rtol=1e-9, atol=1e-12)


def test_forward_and_inverse_dynamics_are_inverse(dlib):
    rng = np.random.default_rng(12)
    for _ in range(1000):
        psi, dpsi, dth, ddpsi = rng.uniform(-1.4, 1.4), *rng.uniform(-5, 5, 2), rng.uniform(-100, 100)
        st, tau = dlib.inverse_dynamics(psi, dpsi, dth, ddpsi)
        assert st == 0
        qdd = dlib.forward_dynamics([psi, 0.0], [dpsi, dth], tau)
        assert qdd[0] == pytest.approx(ddpsi, rel=1e-10, abs=1e-10)
        st, ddth = dlib.constraint(psi, dpsi, ddpsi)
        assert qdd[1] == pytest.approx(ddth, rel=1e-10, abs=1e-10)


@pytest.mark.parametrize("tau, speed", [(1.2, 0.0), (-0.7, 150.0), (0.0, -300.0), (2.0, 40.0)])
def test_double_motor_output(lib, wip_params, tau, speed):
    """Kimura Fig. 8: the pair of motors differs by 2 alpha and together gives tau_w / (2 gamma) per wheel."""
    p = wip_params
    v = lib.double_motor(tau, speed)
    tol = 1e-12 if lib.precision == "double" else 1e-5
    assert v[0] == v[2] and v[1] == v[3]                     # both wheels alike (planar model)
    assert v[0] - v[1] == pytest.approx(2 * p.V_bias, abs=tol)
    # Motor currents from the voltages with back-EMF, summed through the gears: the wheel torque.
    i_a = (v[0] - p.k_e * speed) / p.R_a
    i_b = (v[1] - p.k_e * speed) / p.R_a
    assert 2 * p.gamma * p.k_t * (i_a + i_b) == pytest.approx(tau, abs=tol * 100)


def test_double_motor_clamps_to_supply(lib, wip_params):
    v = lib.double_motor(50.0, 2000.0)
    assert all(abs(x) <= wip_params.V_supply for x in v)
    assert v[0] == pytest.approx(wip_params.V_supply)

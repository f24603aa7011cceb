"""Parameter folding is one switch: the folded functions (constants) and the
_params functions (parameters at run time) compute the same dynamics.

Folded vs run-time with the default parameters: equal to rounding.  Run-time
with perturbed parameters (identification, tuning) vs the reference with the
same parameters: 1e-12 relative to the magnitude of the terms.
"""
import dataclasses

import numpy as np
import pytest

from verify.reference import wip_float_bounds as fb
from verify.reference import wip as R
from verify.tests.conftest import build_target
from verify.clib.wip import STATUS, WipLib


@pytest.fixture(scope="module")
def lib():
    return WipLib("double", build_target("build/double/libwip.so"))


def test_folded_equals_runtime_parameters(lib, wip_params):
    mp = lib.model_params(wip_params)
    rng = np.random.default_rng(21)
    for _ in range(2000):
        psi, th = rng.uniform(-1.4, 1.4), rng.uniform(-10, 10)
        dpsi, dth, ddpsi, tau = rng.uniform(-8, 8), rng.uniform(-40, 40), rng.uniform(-100, 100), rng.uniform(-3, 3)
        a, b = lib.inverse_dynamics(psi, dpsi, dth, ddpsi), lib.inverse_dynamics_params(mp, psi, dpsi, dth, ddpsi)
        assert a[0] == b[0] == STATUS["WIP_OK"]
        scale = R.inverse_dynamics_error_bound(wip_params, psi, dpsi, dth, ddpsi, n_ops=1) / fb.gamma(1)
        assert abs(a[1] - b[1]) <= 1e-13 * scale
        fa = lib.forward_dynamics([psi, th], [dpsi, dth], tau)
        fbv = lib.forward_dynamics_params(mp, [psi, th], [dpsi, dth], tau)
        assert np.allclose(fa, fbv, rtol=1e-12, atol=1e-12)
        assert lib.total_energy([psi, th], [dpsi, dth]) == pytest.approx(
            lib.total_energy_params(mp, [psi, th], [dpsi, dth]), rel=1e-13)


def test_runtime_parameters_match_reference_for_other_robots(lib, wip_params):
    rng = np.random.default_rng(22)
    for _ in range(200):
        scale = {k: rng.uniform(0.5, 2.0) for k in ("M_g", "m_w", "l_g", "r_w", "I_yy", "I_wa", "I_ra", "c_w")}
        p = dataclasses.replace(wip_params, **{k: getattr(wip_params, k) * v for k, v in scale.items()})
        mp = lib.model_params(p)
        for _ in range(20):
            psi, th = rng.uniform(-1.0, 1.0), rng.uniform(-10, 10)
            dpsi, dth, ddpsi, tau = rng.uniform(-8, 8), rng.uniform(-40, 40), rng.uniform(-100, 100), rng.uniform(-3, 3)
            st, tau_id = lib.inverse_dynamics_params(mp, psi, dpsi, dth, ddpsi)
            if p.alpha + p.beta * np.cos(psi) < 0.05 * (p.alpha + p.beta):
                assert st == STATUS["WIP_ERR_DOMAIN"]
                continue
            assert st == STATUS["WIP_OK"]
            ref = R.inverse_dynamics(p, psi, dpsi, dth, ddpsi)
            mag = R.inverse_dynamics_error_bound(p, psi, dpsi, dth, ddpsi, n_ops=1) / fb.gamma(1)
            assert abs(tau_id - ref) <= 1e-12 * mag
            st, ddth = lib.constraint_params(mp, psi, dpsi, ddpsi)
            assert st == STATUS["WIP_OK"]
            ddth_ref = R.constraint(p, psi, dpsi, ddpsi)
            mag = fb.constraint_bound(p, psi, dpsi, ddpsi, ddth_ref, 1) / fb.gamma(1)
            assert abs(ddth - ddth_ref) <= 1e-12 * mag
            qdd = lib.forward_dynamics_params(mp, [psi, th], [dpsi, dth], tau)
            qr = R.forward_dynamics(p, [psi, th], [dpsi, dth], tau)
            mag = fb.forward_dynamics_bound(p, [psi, th], [dpsi, dth], tau, qr, 1) / fb.gamma(1)
            assert np.all(np.abs(np.array(qdd) - qr) <= 1e-12 * mag)
            M = np.array(lib.mass_matrix_params(mp, [psi, th]))
            assert np.allclose(M, R.mass_matrix(p, psi), rtol=1e-13, atol=0)
            assert np.all(np.linalg.eigvalsh(M) > 0)


def test_runtime_domain_check_follows_the_parameters(lib, wip_params):
    """A heavy body high above a light wheel: the singularity of (21) moves inward,
    and the run-time check moves with it."""
    p = dataclasses.replace(wip_params, l_g=0.3, m_w=0.1, I_wa=1e-4)
    mp = lib.model_params(p)
    psi_sing = np.arccos(-p.alpha / p.beta)
    for psi in np.linspace(0, np.pi, 400):
        st, tau = lib.inverse_dynamics_params(mp, psi, 0.0, 0.0, 0.0)
        inside = p.alpha + p.beta * np.cos(psi) >= 0.05 * (p.alpha + p.beta)
        assert st == (STATUS["WIP_OK"] if inside else STATUS["WIP_ERR_DOMAIN"])
        assert np.isfinite(tau) or st != STATUS["WIP_OK"]
    assert psi_sing < np.radians(100)

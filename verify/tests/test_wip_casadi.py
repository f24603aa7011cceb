"""A third road: CasADi's automatic differentiation of the Lagrangian (5)-(11)
gives the equations of motion (12) numerically, without SymPy and without
the paper's (13)-(14); the generated C must agree.

EL (12) written with AD: d/dt dL/dq' = (d2L/dq'2) q'' + (d2L/dq' dq) q', so
Q = M q'' + (d2L/dq' dq) q' - dL/dq + dD/dq'.
"""
import casadi as ca
import numpy as np
import pytest

from verify.tests.conftest import build_target
from verify.clib.wip import WipLib


@pytest.fixture(scope="module")
def lib():
    return WipLib("double", build_target("build/double/libwip.so"))


def lagrangian_eom(p):
    q, dq, ddq = ca.SX.sym("q", 2), ca.SX.sym("dq", 2), ca.SX.sym("ddq", 2)
    psi, dpsi, dth = q[0], dq[0], dq[1]
    # Kimura (2)-(3): CoG position and velocity; x_c = r_w theta_w
    vx = p.r_w * dth + dpsi * p.l_g * ca.cos(psi)
    vz = -dpsi * p.l_g * ca.sin(psi)
    T_g = 0.5 * p.M_g * (vx**2 + vz**2) + 0.5 * p.I_yy * dpsi**2                        # (8)
    T_w = 0.5 * (p.m_w * p.r_w**2 + p.I_wa) * dth**2 + 0.5 * p.I_ra * p.gamma**2 * (dth - dpsi)**2  # (9)
    U_g = p.M_g * p.g * p.l_g * ca.cos(psi)                                              # (10)
    D = 0.5 * p.c_w * (dth - dpsi)**2                                                    # (11)
    L = T_g + T_w - U_g
    dL_ddq = ca.gradient(L, dq)
    Q = (ca.jacobian(dL_ddq, dq) @ ddq + ca.jacobian(dL_ddq, q) @ dq
         - ca.gradient(L, q) + ca.gradient(D, dq))                                      # (12)
    M = ca.hessian(L, dq)[0]
    return ca.Function("eom", [q, dq, ddq], [Q, M, T_g + T_w + U_g])


def test_generated_dynamics_equal_casadi_euler_lagrange(lib, wip_params):
    eom = lagrangian_eom(wip_params)
    rng = np.random.default_rng(31)
    for _ in range(2000):
        q = [rng.uniform(-1.5, 1.5), rng.uniform(-10, 10)]
        dq = list(rng.uniform(-10, 10, 2))
        ddq = list(rng.uniform(-100, 100, 2))
        Q, M, E = (np.array(x).ravel() for x in eom(q, dq, ddq))
        scale = 1.0 + np.abs(Q).max()
        assert np.allclose(lib.generalized_forces(q, dq, ddq), Q, rtol=0, atol=1e-12 * scale)
        assert np.allclose(np.array(lib.mass_matrix(q)).ravel(), M, rtol=1e-13, atol=1e-16)
        assert lib.total_energy(q, dq) == pytest.approx(float(E[0]), rel=1e-13)

"""The symbolic derivation reproduces Kimura (13), (14), (19), (21), (22), (27).

The paper's equations are typed here; derive/ obtains them from the
Lagrangian by Euler-Lagrange, so equality is a real check.
"""
import pytest
import sympy as sp

from derive.wip import trajectory as tr
from derive.wip import kimura as m

cpsi, spsi = sp.cos(m.psi), sp.sin(m.psi)
P = m  # parameter symbols live on the module


def test_equations_of_motion_equal_kimura_13_14():
    el = m.euler_lagrange()
    e13 = ((P.M_g * P.l_g**2 + P.I_yy + P.gamma**2 * P.I_ra) * m.ddpsi
           + (P.M_g * P.r_w * P.l_g * cpsi - P.gamma**2 * P.I_ra) * m.ddtheta_w
           + P.c_w * m.dpsi - P.c_w * m.dtheta_w - P.M_g * P.g * P.l_g * spsi)
    e14 = ((P.M_g * P.r_w * P.l_g * cpsi - P.gamma**2 * P.I_ra) * m.ddpsi
           + ((P.M_g + P.m_w) * P.r_w**2 + P.I_wa + P.I_ra * P.gamma**2) * m.ddtheta_w
           - P.c_w * m.dpsi + P.c_w * m.dtheta_w - P.M_g * P.r_w * P.l_g * spsi * m.dpsi**2)
    assert sp.simplify(el[0] - e13) == 0
    assert sp.simplify(el[1] - e14) == 0
    assert m.GENERALIZED_FORCE == sp.Matrix([-m.tau_w, m.tau_w])


def test_lagrangian_terms_equal_kimura_8_to_11():
    lag = m.lagrangian()
    T_g = P.M_g / 2 * (P.r_w**2 * m.dtheta_w**2 + 2 * m.dpsi * P.r_w * m.dtheta_w * P.l_g * cpsi
                       + m.dpsi**2 * P.l_g**2) + m.dpsi**2 * P.I_yy / 2
    T_w = (P.m_w * P.r_w**2 + P.I_wa) * m.dtheta_w**2 / 2 + P.I_ra * P.gamma**2 * (m.dtheta_w - m.dpsi)**2 / 2
    assert sp.simplify(lag.T_g - T_g) == 0
    assert sp.simplify(lag.T_w - T_w) == 0
    assert sp.simplify(lag.U_g - P.M_g * P.g * P.l_g * cpsi) == 0
    assert sp.simplify(lag.D - P.c_w * (m.dtheta_w - m.dpsi)**2 / 2) == 0


def test_constraint_equals_kimura_19_and_delta_cancels():
    expected = (-(m.epsilon + m.beta * cpsi) / (m.alpha + m.beta * cpsi) * m.ddpsi
                + (m.k_2 + m.beta * m.dpsi**2) * spsi / (m.alpha + m.beta * cpsi))
    got = m.constraint_theta_w_dd()
    assert sp.simplify(got - expected) == 0
    assert P.I_ra not in got.free_symbols and P.gamma not in got.free_symbols


def test_inverse_dynamics_equals_kimura_21():
    d11, d12, d22 = m.epsilon + m.delta, m.beta * cpsi - m.delta, m.alpha + m.delta
    p1 = P.c_w * (m.dpsi - m.dtheta_w) - m.k_2 * spsi
    p2 = -m.beta * m.dpsi**2 * spsi - P.c_w * (m.dpsi - m.dtheta_w)
    expected = (d12**2 - d11 * d22) / (d12 + d22) * m.ddpsi + (p2 * d12 - p1 * d22) / (d12 + d22)
    assert sp.simplify(m.inverse_dynamics() - expected) == 0
    # The matrix form (20) from the derivation has the paper's entries.
    assert sp.simplify(m.mass_matrix() - sp.Matrix([[d11, d12], [d12, d22]])) == sp.zeros(2, 2)
    assert sp.simplify(m.bias_forces() - sp.Matrix([p1, p2])) == sp.zeros(2, 1)
    assert sp.simplify(m.inverse_dynamics_denominator() - (m.alpha + m.beta * cpsi)) == 0


def test_inverse_dynamics_is_consistent_with_forward_dynamics():
    """tau from (21) fed to the forward dynamics gives back psi''."""
    tau = m.inverse_dynamics()
    qdd = m.forward_dynamics().subs(m.tau_w, tau)
    assert sp.simplify(qdd[0] - m.ddpsi) == 0
    assert sp.simplify(qdd[1] - m.constraint_theta_w_dd()) == 0


def test_fifth_order_trajectory_kimura_22():
    s = tr.t / tr.t_f
    assert sp.simplify(tr.order5() - tr.psi_0 * (1 - 10 * s**3 + 15 * s**4 - 6 * s**5)) == 0


def test_sixth_order_trajectory_equals_kimura_27_exactly():
    t, psi_0, t_f = tr.t, tr.psi_0, tr.t_f
    expected = (70 * psi_0 / t_f**6 * t**6 - 216 * psi_0 / t_f**5 * t**5 + 225 * psi_0 / t_f**4 * t**4
                - 80 * psi_0 / t_f**3 * t**3 + psi_0)
    assert sp.expand(tr.order6() - expected) == 0
    assert sp.integrate(tr.order6(), (t, 0, t_f)) == 0


def test_solver_reports_inconsistent_conditions():
    with pytest.raises(tr.TrajectoryError, match="inconsistent"):
        tr.solve_polynomial(4, tr.rest_to_rest(4))
    with pytest.raises(tr.TrajectoryError, match="inconsistent"):
        tr.solve_polynomial(3, [tr.At(0, 0, 1), tr.At(0, 0, 2), tr.At(1, 0, 0), tr.At(1, 1, 0)])


def test_solver_reports_underdetermined_conditions():
    with pytest.raises(tr.TrajectoryError, match="underdetermined.*a_6"):
        tr.solve_polynomial(6, tr.rest_to_rest(6))


def test_solver_general_use_cubic_with_integral():
    """A cubic through 0 at both ends with unit area: 6 t (1 - t) / T^3 scaled."""
    T = sp.Symbol("T", positive=True)
    p = tr.solve_polynomial(2, [tr.At(0, 0, 0), tr.At(T, 0, 0), tr.Integral(0, T, 1)])
    assert sp.simplify(p - 6 * tr.t * (T - tr.t) / T**3) == 0

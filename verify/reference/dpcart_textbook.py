"""The double inverted pendulum on a cart, equations of motion written by hand (numpy only).

Textbook Lagrangian mechanics (e.g. Spong, Hutchinson, Vidyasagar, "Robot
Modeling and Control", Sec. 6.3-6.4, or any treatment of the double pendulum
on a cart), in absolute link angles phi_1, phi_2 (pitch, > 0 leaning
forward, links pointing up from their pivots), then mapped to the
description's relative coordinates q = (x, theta_1, theta_2) with
phi_1 = theta_1, phi_2 = theta_1 + theta_2.  Parameters are those of
params/dpcart.toml, typed here again on purpose (a second road).

CoM positions: p_1 = (x + l_1 sin phi_1, l_1 cos phi_1),
p_2 = (x + L_1 sin phi_1 + l_2 sin phi_2, L_1 cos phi_1 + l_2 cos phi_2).
T = 1/2 (m_c + m_1 + m_2) x'^2 + (m_1 l_1 + m_2 L_1) cos phi_1 x' phi_1'
    + m_2 l_2 cos phi_2 x' phi_2' + 1/2 (m_1 l_1^2 + I_1 + m_2 L_1^2) phi_1'^2
    + m_2 L_1 l_2 cos(phi_1 - phi_2) phi_1' phi_2' + 1/2 (m_2 l_2^2 + I_2) phi_2'^2
    + 1/2 n^2 I_rotor theta_1'^2                                  (rotor, Kimura (7))
U = g ((m_1 l_1 + m_2 L_1) cos phi_1 + m_2 l_2 cos phi_2)
D = 1/2 (c_x x'^2 + c_1 theta_1'^2 + c_2 theta_2'^2)
Inputs: the cart force F on x, the motor torque u on theta_1 through the gear n.
"""
from __future__ import annotations

import math

import numpy as np

m_c, m_1, m_2 = 1.5, 0.5, 0.3
l_1, L_1, I_1 = 0.25, 0.5, 0.0104
l_2, I_2 = 0.2, 0.004
I_cart = 0.01          # the cart does not rotate: its inertia never enters
n_gear, I_rotor = 10.0, 2e-5
c_x, c_1, c_2 = 0.5, 0.002, 0.001
g = 9.81

J = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 1.0, 1.0]])   # d(x, phi_1, phi_2)/d(x, theta_1, theta_2)


def _abs(q):
    return q[0], q[1], q[1] + q[2]


def mass_matrix_abs(phi1, phi2):
    a = m_1 * l_1 + m_2 * L_1
    return np.array([
        [m_c + m_1 + m_2, a * math.cos(phi1), m_2 * l_2 * math.cos(phi2)],
        [a * math.cos(phi1), m_1 * l_1 ** 2 + I_1 + m_2 * L_1 ** 2, m_2 * L_1 * l_2 * math.cos(phi1 - phi2)],
        [m_2 * l_2 * math.cos(phi2), m_2 * L_1 * l_2 * math.cos(phi1 - phi2), m_2 * l_2 ** 2 + I_2]])


def bias_abs(phi1, phi2, dphi1, dphi2):
    """Coriolis/centrifugal and gravity in absolute coordinates (no damping)."""
    a = m_1 * l_1 + m_2 * L_1
    s12 = math.sin(phi1 - phi2)
    return np.array([
        -a * math.sin(phi1) * dphi1 ** 2 - m_2 * l_2 * math.sin(phi2) * dphi2 ** 2,
        m_2 * L_1 * l_2 * s12 * dphi2 ** 2 - a * g * math.sin(phi1),
        -m_2 * L_1 * l_2 * s12 * dphi1 ** 2 - m_2 * l_2 * g * math.sin(phi2)])


def mass_matrix(q):
    _, p1, p2 = _abs(q)
    M = J.T @ mass_matrix_abs(p1, p2) @ J
    M[1, 1] += n_gear ** 2 * I_rotor
    return M


def bias(q, dq):
    _, p1, p2 = _abs(q)
    d = J @ np.asarray(dq, float)
    return J.T @ bias_abs(p1, p2, d[1], d[2]) + np.array([c_x, c_1, c_2]) * np.asarray(dq, float)


def actuation(u):
    return np.array([u[0], n_gear * u[1], 0.0])


def forward_dynamics(q, dq, u=(0.0, 0.0)):
    return np.linalg.solve(mass_matrix(q), actuation(u) - bias(q, dq))


def energy(q, dq):
    dq = np.asarray(dq, float)
    T = 0.5 * dq @ mass_matrix(q) @ dq
    _, p1, p2 = _abs(q)
    U = g * ((m_1 * l_1 + m_2 * L_1) * math.cos(p1) + m_2 * l_2 * math.cos(p2))
    return T, U


def dissipation_power(dq):
    """2 D: the power the dampers take out."""
    return c_x * dq[0] ** 2 + c_1 * dq[1] ** 2 + c_2 * dq[2] ** 2

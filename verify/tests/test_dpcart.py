"""The third robot, params/dpcart.toml (a double inverted pendulum on a cart, with damping,
a geared motor with rotor inertia, two actuators), added with a description file only:
its generated C against the textbook equations written by hand
(verify/reference/dpcart_textbook.py) and the generic reference, and the physics
identities (energy balance with damping, M = d tau / d q'', virtual work)."""
from __future__ import annotations

import numpy as np
import pytest

from verify.clib import planar as cplanar
from verify.reference import dpcart_textbook as tb
from verify.reference import planar as ref

REL = {"double": 1e-12, "float": 3e-5}   # float: as for the biped (test_biped_full.py), shorter chains


def lib(precision):
    return cplanar.load("dpcart", precision, ("dpcart.h",))


def rel_err(c, r):
    c, r = np.asarray(c, float).ravel(), np.asarray(r, float).ravel()
    return np.max(np.abs(c - r)) / max(np.max(np.abs(r)), 1e-300)


def states(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.normal(0, 1.0, 3), rng.normal(0, 2.0, 3), rng.normal(0, 5.0, 3), rng.normal(0, 3.0, 2)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_equals_textbook(precision):
    L = lib(precision)
    R = ref.Robot(ref.ROOT / "params" / "dpcart.toml")
    worst = {}

    def rec(k, c, r):
        worst[k] = max(worst.get(k, 0.0), rel_err(c, r))

    for q, dq, ddq, u in states(300):
        if precision == "float":
            q, dq, ddq, u = (np.float32(x).astype(float) for x in (q, dq, ddq, u))
        rec("mass_matrix", L.call("dpcart_mass_matrix", q)[0], tb.mass_matrix(q))
        rec("bias", L.call("dpcart_bias", q, dq)[0], tb.bias(q, dq))
        rec("inverse_dynamics", L.call("dpcart_inverse_dynamics", q, dq, ddq)[0],
            tb.mass_matrix(q) @ ddq + tb.bias(q, dq))
        rec("actuation", L.call("dpcart_actuation", u)[0], tb.actuation(u))
        dd, st = L.call("dpcart_forward_dynamics", q, dq, u)
        assert st == 0
        rec("forward_dynamics", dd, tb.forward_dynamics(q, dq, u))
        rec("energy", L.call("dpcart_energy", q, dq)[0], tb.energy(q, dq))
        # and the generic reference (recursive kinematics) on the same description
        rec("generic_reference_M", L.call("dpcart_mass_matrix", q)[0], R.mass_matrix(q))
        rec("generic_reference_ID", L.call("dpcart_inverse_dynamics", q, dq, ddq)[0], R.inverse_dynamics(q, dq, ddq))
    print(precision, {k: f"{v:.2e}" for k, v in worst.items()})
    for k, v in worst.items():
        assert v < REL[precision], (k, v)


def test_mass_matrix_spd_and_equal_to_dtau_dddq():
    L = lib("double")
    for q, dq, _, _ in states(30, seed=1):
        M = L.call("dpcart_mass_matrix", q)[0].reshape(3, 3)
        assert np.max(np.abs(M - M.T)) <= 1e-15 * np.max(np.abs(M)) and np.linalg.eigvalsh(M).min() > 0
        t0 = L.call("dpcart_inverse_dynamics", q, dq, np.zeros(3))[0]
        D = np.array([L.call("dpcart_inverse_dynamics", q, dq, e)[0] - t0 for e in np.eye(3)]).T
        assert np.max(np.abs(D - M)) < 1e-14 * np.max(np.abs(M))


def test_static_torques_equal_gravity_by_virtual_work():
    L = lib("double")
    for q, _, _, _ in states(20, seed=2):
        Q = L.call("dpcart_inverse_dynamics", q, np.zeros(3), np.zeros(3))[0]
        eps = 1e-6
        dU = np.array([(tb.energy(q + eps * e, np.zeros(3))[1] - tb.energy(q - eps * e, np.zeros(3))[1]) / (2 * eps)
                       for e in np.eye(3)])
        assert np.max(np.abs(Q - dU)) < 1e-8, (Q, dU)


def test_energy_decays_by_the_dissipation():
    """Zero input, damping > 0: E(t) - E(0) = -int 2 D dt (energy leaves only through the dampers),
    and E decreases monotonically."""
    L = lib("double")
    x = np.array([0.0, 0.3, -0.5, 0.5, 1.0, -2.0])

    def f(y):
        dd, st = L.call("dpcart_forward_dynamics", y[:3], y[3:], np.zeros(2))
        assert st == 0
        return np.concatenate([y[3:], dd])

    E = lambda y: sum(L.call("dpcart_energy", y[:3], y[3:])[0])
    dt = 1e-3
    E0, lost, prev = E(x), 0.0, E(x)
    for _ in range(2000):
        k1 = f(x)
        k2 = f(x + 0.5 * dt * k1)
        k3 = f(x + 0.5 * dt * k2)
        k4 = f(x + dt * k3)
        x1 = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        P0, P1 = tb.dissipation_power(x[3:]), tb.dissipation_power(x1[3:])
        Pm = tb.dissipation_power((x[3:] + x1[3:]) / 2 + dt / 8 * (k1[3:] - f(x1)[3:]))   # Simpson midpoint (Hermite)
        lost += dt / 6 * (P0 + 4 * Pm + P1)
        x = x1
        e = E(x)
        assert e <= prev + 1e-9
        prev = e
    print("energy", E0, E(x), "lost to damping", lost, "balance residual", E(x) - E0 + lost)
    assert E0 - E(x) > 0.05 * abs(E0)                      # it really decays
    assert abs(E(x) - E0 + lost) < 1e-7 * abs(E0)


def test_linearization_equals_textbook_differences():
    L = lib("double")
    q, dq, u = np.array([0.1, 0.2, -0.3]), np.array([0.5, -1.0, 2.0]), np.array([1.0, -0.2])
    A, B, st = L.call("dpcart_linearize", q, dq, u)
    assert st == 0
    A, B = A.reshape(6, 6), B.reshape(6, 2)
    f = lambda y, uu: np.concatenate([y[3:], tb.forward_dynamics(y[:3], y[3:], uu)])
    y = np.concatenate([q, dq])
    eps = 1e-6
    An = np.array([(f(y + eps * e, u) - f(y - eps * e, u)) / (2 * eps) for e in np.eye(6)]).T
    Bn = np.array([(f(y, u + eps * e) - f(y, u - eps * e)) / (2 * eps) for e in np.eye(2)]).T
    assert np.max(np.abs(A - An)) < 1e-7 * np.max(np.abs(An))
    assert np.max(np.abs(B - Bn)) < 1e-7 * np.max(np.abs(Bn))
    # upright equilibrium: the textbook's linear model has an unstable pole (inverted pendulum)
    A0, _, _ = L.call("dpcart_linearize", np.zeros(3), np.zeros(3), np.zeros(2))
    assert np.max(np.linalg.eigvals(A0.reshape(6, 6)).real) > 1.0

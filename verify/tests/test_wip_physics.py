"""Physics identities along simulated motion of the generated plant.

Power balance of Kimura's model: d(T + U)/dt = tau_w (theta_w' - psi')
- c_w (theta_w' - psi')^2.  Integrated over each RK4 step with Simpson's
rule on sub-samples, the energy change must equal the work to the
integration error (RK4 at 1e-5 s: ~1e-12 J over the run).
"""
import numpy as np
import pytest

from verify.tests.conftest import build_target
from verify.clib.wip import WipLib


@pytest.fixture(scope="module")
def lib():
    return WipLib("double", build_target("build/double/libwip.so"))


def power(p, x, tau):
    rel = x[3] - x[2]
    return tau * rel - p.c_w * rel**2


@pytest.mark.parametrize("case", ["free_fall", "driven"])
def test_power_balance(lib, wip_params, case):
    p = wip_params
    x = [-0.3, 0.0, 0.0, 0.0]
    dt = 1e-5
    rng = np.random.default_rng(5)
    e0 = lib.total_energy(x[:2], x[2:])
    work = 0.0
    e_scale = abs(e0)
    tau = 0.0
    for k in range(2000):                      # 0.02 s per block, 10 blocks
        if case == "driven" and k % 200 == 0:  # a new torque level every block
            tau = float(rng.uniform(-1.5, 1.5))
        # Simpson over one step of length dt, with half-step samples from two RK4 half-steps.
        xm = lib.rk4(x, tau, dt / 2)
        x1 = lib.rk4(x, tau, dt)
        work += dt / 6 * (power(p, x, tau) + 4 * power(p, xm, tau) + power(p, x1, tau))
        x = x1
        if abs(x[0]) > 1.4:
            break
    e1 = lib.total_energy(x[:2], x[2:])
    assert abs((e1 - e0) - work) <= 1e-9 * e_scale, (e1 - e0, work)
    if case == "free_fall":
        # Falling forward from -0.3 rad with viscosity only: energy can only decrease.
        assert work <= 0 and e1 <= e0


def test_energy_is_conserved_without_dissipation_and_torque(lib, wip_params):
    """With tau = 0, the only loss is c_w: the loss equals the dissipated work exactly."""
    p = wip_params
    x = [0.2, 0.0, 0.5, -1.0]
    dt = 1e-4
    e0 = lib.total_energy(x[:2], x[2:])
    diss = 0.0
    for _ in range(3000):
        xm = lib.rk4(x, 0.0, dt / 2)
        x1 = lib.rk4(x, 0.0, dt)
        diss += dt / 6 * (power(p, x, 0.0) + 4 * power(p, xm, 0.0) + power(p, x1, 0.0))
        x = x1
        if abs(x[0]) > 1.4:
            break
    e1 = lib.total_energy(x[:2], x[2:])
    assert diss < 0
    assert abs((e1 - e0) - diss) <= 1e-8 * abs(e0)


def test_ground_reaction_is_the_rate_of_momentum(lib, wip_params):
    """The report's friction demand: F_x, F_z of verify.reference.wip.ground_reaction equal
    the rates of the whole robot's momentum along a motion of the generated plant."""
    from verify.reference import wip as R
    p = wip_params

    def momentum(x):
        psi, _, dpsi, dth = x
        px = p.M_g * (p.r_w * dth + p.l_g * dpsi * np.cos(psi)) + p.m_w * p.r_w * dth
        pz = -p.M_g * p.l_g * dpsi * np.sin(psi)
        return np.array([px, pz])

    rng = np.random.default_rng(8)
    for _ in range(50):
        x = [rng.uniform(-0.8, 0.8), 0.0, rng.uniform(-3, 3), rng.uniform(-20, 20)]
        tau = float(rng.uniform(-2, 2))
        h = 1e-5
        rate = (momentum(lib.rk4(x, tau, h)) - momentum(lib.rk4(x, tau, -h))) / (2 * h)
        Fx, Fz = R.ground_reaction(p, x[:2], x[2:], tau)
        assert Fx == pytest.approx(rate[0], rel=1e-6, abs=1e-6)
        # vertical: floor force minus weight is the rate of vertical momentum
        assert Fz - (p.M_g + p.m_w) * p.g == pytest.approx(rate[1], rel=1e-6, abs=1e-6)
    Fx, Fz = R.ground_reaction(p, [0.0, 0.0], [0.0, 0.0], 0.0)
    assert Fx == 0.0 and Fz == pytest.approx((p.M_g + p.m_w) * p.g)

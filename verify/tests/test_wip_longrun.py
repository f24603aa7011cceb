"""Issue 9 items 1-3: a controller that runs for months.

- the step counter near 2^32: no restart of the stand-up, the look-ahead does
  not wrap, outputs bit-identical to the same state at a small step count;
- wheel rates from per-step integer count differences: after 100 km of
  wheel travel (counters wrapped several times) the float wheel-rate error is
  that of the encoder's quantization, as at the start;
- wip_double_motor: every input, NaN and inf included, gives finite voltages
  within the supply; non-finite requests give motors off (0 V).
The real >= 1e8-step run is in `make bench` (verify/wip_longrun.py).
"""
import math

import numpy as np
import pytest

from verify.clib.wip import WipLib
from verify.tests.conftest import build_target
from verify.reference import wip as R

PRECISIONS = ["double", "float"]
UINT32_MAX = 2**32 - 1


@pytest.fixture(scope="module", params=PRECISIONS)
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def wrap32(c: int) -> int:
    return (c + 2**31) % 2**32 - 2**31


def step(lib, ctl, gyro=0, enc=(0, 0)):
    s = lib.ffi.new("wip_sensors_t *")
    s.gyro, s.encoder[0], s.encoder[1] = gyro, wrap32(enc[0]), wrap32(enc[1])
    out = lib.ffi.new("wip_output_t *")
    st = lib.lib.wip_controller_step(ctl, s, out)
    return st, out


def snapshot(out):
    return (out.status, out.tau_w, out.tau_w_unsat, tuple(out.voltage), tuple(out.psi_ref))


def copy_ctl(lib, ctl):
    c = lib.ffi.new("wip_controller_t *")
    lib.ffi.memmove(c, ctl, lib.ffi.sizeof("wip_controller_t"))
    return c


@pytest.mark.parametrize("order", [5, 6])
def test_step_counter_through_2_to_32(lib, order):
    """Past t_f, a state whose counter sits just below 2^32 steps on exactly like
    the same state at step 3000: no reset of psi, no restarted stand-up."""
    ctl = lib.ffi.new("wip_controller_t *")
    assert lib.lib.wip_controller_init(ctl, -0.3, 0.5, order) == 0
    x = [-0.3, 0.0, 0.0, 0.0]
    for k in range(1000):            # the stand-up on the nominal plant: the robot is upright
        gyro, enc = R.sense(R.load_params(), np.array(x))
        st, out = step(lib, ctl, gyro, enc)
        for _ in range(10):
            x = lib.rk4(x, out.tau_w, 1e-4)
    assert abs(x[0]) < 0.01 and abs(ctl.psi) < 0.01
    far = copy_ctl(lib, ctl)
    far.k = UINT32_MAX - 20
    outs_near, outs_far = [], []
    for k in range(60):
        gyro, enc = (k % 7) - 3, (5 * k, 5 * k + 1)
        outs_near.append(snapshot(step(lib, ctl, gyro, enc)[1]))
        outs_far.append(snapshot(step(lib, far, gyro, enc)[1]))
        assert far.psi == ctl.psi and far.theta_w == ctl.theta_w
    assert outs_near == outs_far
    assert far.k == UINT32_MAX                    # saturated, not wrapped
    assert all(o[0] == 0 for o in outs_far)
    assert all(o[4] == (0.0, 0.0, 0.0) for o in outs_far)       # upright reference held
    assert abs(far.psi) < 0.01                    # psi not reset to the seat


def test_init_rejects_endless_stand_up(lib):
    ctl = lib.ffi.new("wip_controller_t *")
    for t_f in (float("inf"), 1e9, 61.0):
        assert lib.lib.wip_controller_init(ctl, -0.3, t_f, 6) == 2
    assert lib.lib.wip_controller_init(ctl, -0.3, 60.0, 6) == 0


def counts_of(theta_rel: float, p) -> int:
    """Motor-shaft counts of a relative angle gamma * (theta_w - psi), like the plant's sensor model."""
    return math.floor(theta_rel * p.gamma * p.encoder_counts / (2 * math.pi))


@pytest.mark.parametrize("travel_km", [0.0, 100.0])
def test_wheel_rate_after_100_km(lib, wip_params, travel_km):
    """Driving at 20 rad/s (1 m/s) with psi = 0: the wheel-rate estimate is off by
    at most one encoder count per step (2 pi / (counts gamma h) / 2 for the mean of
    two encoders read alike: 0.105 rad/s) plus rounding, after 100 km as at 0 km.
    The counters (int32) have wrapped ~4 times by then; the count total is exact."""
    p = wip_params
    ctl = lib.ffi.new("wip_controller_t *")
    assert lib.lib.wip_controller_init(ctl, 0.0, 0.5, 6) == 0
    theta0 = travel_km * 1e3 / p.r_w          # wheel angle already travelled [rad]
    rate, h = 20.0, p.period
    c0 = counts_of(theta0, p)
    step(lib, ctl, 0, (c0, c0))                # first step: the count origin
    ctl.wheel_counts = 2 * c0                  # as if counted since power-on, 100 km ago
    errs = []
    for k in range(1, 400):
        c = counts_of(theta0 + rate * k * h, p)
        step(lib, ctl, 0, (c, c))
        errs.append(ctl.dtheta_w - rate)
        assert ctl.wheel_counts == 2 * c       # exact integer position
    lsb_rate = 2 * math.pi / (p.encoder_counts * p.gamma * h)
    err = max(abs(e) for e in errs)
    assert err <= lsb_rate * (1 + 1e-5), f"wheel-rate error {err:.4g} rad/s after {travel_km} km"
    assert abs(np.mean(errs)) < 0.01           # no bias either


@pytest.mark.parametrize("tau", [float("nan"), float("inf"), -float("inf"), 0.0, 1.0, -1e30, 1e30, 5e-324])
@pytest.mark.parametrize("speed", [float("nan"), float("inf"), -float("inf"), 0.0, 300.0, -1e30, 1e300])
def test_double_motor_defined_for_every_input(lib, wip_params, tau, speed):
    v = lib.double_motor(tau, speed)
    assert all(math.isfinite(x) and abs(x) <= wip_params.V_supply for x in v), v
    if not (math.isfinite(tau) and math.isfinite(speed)):
        assert v == [0.0, 0.0, 0.0, 0.0]

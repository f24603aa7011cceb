"""The controller API itself (runtime_c/wip/wip_controller.c) through the host library:
bad init latches a defined, motors-off state; encoder counters may wrap."""
import pytest

from verify.tests.conftest import build_target
from verify.clib.wip import STATUS, WipLib

PRECISIONS = ["double", "float"]


@pytest.fixture(scope="module", params=PRECISIONS)
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def step(lib, ctl, gyro=0, enc=(0, 0)):
    s = lib.ffi.new("wip_sensors_t *")
    s.gyro, s.encoder[0], s.encoder[1] = gyro, enc[0], enc[1]
    out = lib.ffi.new("wip_output_t *")
    st = lib.lib.wip_controller_step(ctl, s, out)
    return st, out


@pytest.mark.parametrize("args", [(-0.3, 1e-30, 6), (-0.3, 0.0, 6), (-0.3, float("nan"), 6), (-0.3, 0.5, 4),
                                  (2.0, 0.5, 6), (float("nan"), 0.5, 5)])
def test_bad_init_latches_motors_off(lib, args):
    ctl = lib.ffi.new("wip_controller_t *")
    ctl.status = 0
    assert lib.lib.wip_controller_init(ctl, *args) == STATUS["WIP_ERR_ARGUMENT"]
    for k in range(5):
        st, out = step(lib, ctl, gyro=100 * k, enc=(37 * k, 37 * k))
        assert st == STATUS["WIP_ERR_ARGUMENT"]
        assert out.tau_w == 0 and all(out.voltage[i] == 0 for i in range(4))
    # a good init brings it back
    assert lib.lib.wip_controller_init(ctl, -0.3, 0.5, 6) == STATUS["WIP_OK"]
    st, out = step(lib, ctl)
    assert st == STATUS["WIP_OK"] and out.tau_w != 0


def test_encoder_counter_wrap_is_harmless(lib):
    """Counts near INT32_MAX that wrap to INT32_MIN: the same theta_w' as without the wrap."""
    runs = []
    for start in (0, 2**31 - 50):
        ctl = lib.ffi.new("wip_controller_t *")
        assert lib.lib.wip_controller_init(ctl, -0.3, 0.5, 6) == 0
        rates = []
        for k in range(100):
            c = (start + 3 * k + 2**31) % 2**32 - 2**31     # int32 with wrap-around
            step(lib, ctl, gyro=0, enc=(c, c))
            rates.append(ctl.dtheta_w)
        runs.append(rates)
    assert runs[0] == runs[1]
    assert abs(runs[0][-1]) < 1.0

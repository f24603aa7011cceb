"""Issue 10 part 3: the controller's state machine, the balancing LQR and its estimator.

Every transition (SITTING -> STANDING_UP -> BALANCING, each fault -> FAULT,
FAULT latched until init) through the host library with crafted sensor
readings or the nominal plant; the balancing loop's stability from the gains
emitted in wip_balance.h against a linearization of the reference model
(verify/reference, finite differences, not derive/) on the nominal robot and
on the +-20 % corners; push rejection, gyro bias and rounding on compiled
sim_wip runs.
"""
import itertools
import re
import subprocess

import numpy as np
import pytest
from scipy.linalg import expm

from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.tests.conftest import ROOT, build_target
from verify.wip_runs import read_run

SITTING, STANDING_UP, BALANCING, FAULT = 0, 1, 2, 3
F_PSI, F_GYRO, F_ENCODER, F_STUCK, F_NONFINITE, F_SATURATION = 1, 2, 4, 8, 16, 32
ERR_FAULT = 8


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def wrap32(c):
    return (int(c) + 2**31) % 2**32 - 2**31


def make(lib, psi_seat=-0.349, t_f=0.5, trajectory=0, seat=0.2):
    ctl = lib.ffi.new("wip_controller_t *")
    cfg = lib.ffi.new("wip_controller_config_t *", {"psi_seat": psi_seat, "t_f": t_f, "trajectory": trajectory,
                                                    "machine": 1, "seat_time": seat})
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0
    assert ctl.state == SITTING
    return ctl


def step(lib, ctl, gyro=0, enc=(0, 0)):
    s = lib.ffi.new("wip_sensors_t *")
    s.gyro, s.encoder[0], s.encoder[1] = gyro, wrap32(enc[0]), wrap32(enc[1])
    out = lib.ffi.new("wip_output_t *")
    st = lib.lib.wip_controller_step(ctl, s, out)
    return st, out


def motors_off(out):
    return out.tau_w == 0 and all(out.voltage[i] == 0 for i in range(4))


def sit(lib, ctl, gyro=0, n=200):
    for _ in range(n):
        st, out = step(lib, ctl, gyro)
        assert motors_off(out)
    return st


def closed_loop(lib, ctl, x, steps, sensor=None):
    """Step the controller on the nominal plant (RK4, 10 substeps); sensor(x, k) may alter readings."""
    p = R.load_params()
    for k in range(steps):
        gyro, enc = R.sense(p, np.array(x))
        if sensor:
            gyro, enc = sensor(x, k, gyro, enc)
        st, out = step(lib, ctl, gyro, enc)
        for _ in range(10):
            x = lib.rk4(x, out.tau_w, 1e-4)
    return x, st, out


def test_sitting_estimates_bias_then_stands_up(lib):
    ctl = make(lib)
    sit(lib, ctl, gyro=5, n=199)
    assert ctl.state == SITTING
    step(lib, ctl, gyro=5)
    assert ctl.state == STANDING_UP and ctl.gyro_bias == pytest.approx(0.005, rel=1e-6)
    st, out = step(lib, ctl, gyro=5)
    assert st == 0 and out.tau_w != 0          # the stand-up drives


def test_implausible_seat_bias_faults(lib):
    ctl = make(lib)
    sit(lib, ctl, gyro=150, n=200)
    assert ctl.state == FAULT and ctl.fault == F_GYRO and ctl.status == ERR_FAULT


@pytest.mark.parametrize("state", [SITTING, STANDING_UP])
def test_gyro_jump_faults(lib, state):
    ctl = make(lib)
    if state == STANDING_UP:
        sit(lib, ctl)
        step(lib, ctl)
    assert ctl.state == state
    step(lib, ctl, gyro=0)
    st, out = step(lib, ctl, gyro=1500)        # 1.5 rad/s in 1 ms
    assert st == ERR_FAULT and ctl.state == FAULT and ctl.fault & F_GYRO and motors_off(out)


def test_encoder_jump_faults(lib):
    ctl = make(lib)
    sit(lib, ctl, n=10)
    st, out = step(lib, ctl, enc=(0, 5000))
    assert st == ERR_FAULT and ctl.fault == F_ENCODER and motors_off(out)


def test_encoder_wrap_is_not_a_jump(lib):
    ctl = make(lib)
    for k in range(50):
        st, _ = step(lib, ctl, enc=(2**31 - 100 + 7 * k, 2**31 - 100 + 7 * k))
    assert st == 0 and ctl.state == SITTING


def test_saturation_held_too_long_faults(lib):
    """Frozen sensors during the stand-up: the psi error grows, the torque saturates for > 200 steps."""
    ctl = make(lib, t_f=1.5, trajectory=6)
    sit(lib, ctl)
    for k in range(1500):
        st, out = step(lib, ctl)
        if st != 0:
            break
    assert ctl.state == FAULT and ctl.fault == F_SATURATION and motors_off(out)


def test_psi_beyond_domain_faults(lib):
    ctl = make(lib)
    sit(lib, ctl)
    for k in range(3000):                       # 0.9 rad/s forever: psi leaves the domain of (21)
        st, out = step(lib, ctl, gyro=900)
        if st != 0:
            break
    assert ctl.state == FAULT and ctl.fault & (F_PSI | F_SATURATION) and motors_off(out)


@pytest.fixture(scope="module")
def balancing(lib):
    """A real stand-up on the nominal plant into BALANCING; returns (ctl, plant state)."""
    ctl = make(lib, seat=0.05)
    x = [-0.349, 0.0, 0.0, 0.0]
    gyro, enc = R.sense(R.load_params(), np.array(x))
    for _ in range(50):                            # on the seat: the plant rests, motors off
        st, out = step(lib, ctl, gyro, enc)
        assert motors_off(out)
    x, st, out = closed_loop(lib, ctl, x, 520)
    assert st == 0 and ctl.state == BALANCING
    return ctl, x


def copy(lib, ctl):
    c = lib.ffi.new("wip_controller_t *")
    lib.ffi.memmove(c, ctl, lib.ffi.sizeof("wip_controller_t"))
    return c


def test_balancing_holds_and_stays(lib, balancing):
    ctl0, x = balancing
    ctl = copy(lib, ctl0)
    th_end = x[1]
    x, st, out = closed_loop(lib, ctl, x, 2000)
    assert st == 0 and ctl.state == BALANCING
    assert abs(x[0]) < 0.005 and abs(x[3]) < 0.1 and abs(x[1] - th_end) < 0.05


def test_stuck_gyro_while_balancing_faults(lib, balancing):
    ctl0, x = balancing
    ctl = copy(lib, ctl0)
    x = [x[0], x[1], x[2] + 0.5, x[3]]             # a push the stuck gyro does not see
    x, st, out = closed_loop(lib, ctl, x, 1000, sensor=lambda x, k, g, e: (0, e))
    assert ctl.state == FAULT and ctl.fault & F_STUCK and motors_off(out)


def test_nonfinite_estimate_faults(lib, balancing):
    ctl0, x = balancing
    ctl = copy(lib, ctl0)
    ctl.xhat[3] = float("nan")
    st, out = step(lib, ctl, ctl.gyro_prev, (ctl.encoder_prev[0], ctl.encoder_prev[1]))
    assert st == ERR_FAULT and ctl.fault & F_NONFINITE and motors_off(out)


def test_balancing_psi_limit_faults(lib, balancing):
    ctl0, _ = balancing
    ctl = copy(lib, ctl0)
    ctl.xhat[0] = 0.6
    st, out = step(lib, ctl, ctl.gyro_prev, (ctl.encoder_prev[0], ctl.encoder_prev[1]))
    assert st == ERR_FAULT and ctl.fault & F_PSI and motors_off(out)


def test_fault_is_latched_until_init(lib):
    ctl = make(lib)
    step(lib, ctl, gyro=0)
    step(lib, ctl, gyro=2000)
    assert ctl.state == FAULT
    for k in range(100):                           # calm sensors do not clear it
        st, out = step(lib, ctl)
        assert st == ERR_FAULT and motors_off(out) and ctl.state == FAULT
    cfg = lib.ffi.new("wip_controller_config_t *", {"psi_seat": -0.3, "t_f": 0.5, "trajectory": 0,
                                                    "machine": 1, "seat_time": 0.1})
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0 and ctl.state == SITTING and ctl.fault == 0
    cfg.seat_time = 0.0                            # a seat time out of range: rejected, motors off
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 2
    st, out = step(lib, ctl)
    assert st == 2 and motors_off(out)


# --- the balancing loop: stability from the emitted gains, on the reference model ---------------------

def emitted_balance(precision="double"):
    text = (ROOT / "generated" / precision / "wip" / "wip_balance.h").read_text()
    d = {m.group(1): float(m.group(2).rstrip("f")) for m in re.finditer(r"#define WIP_BAL_(\w+) (\S+)", text)}
    K = np.array([[d["K_PSI"], d["K_THETA_W"], d["K_DPSI"], d["K_DTHETA_W"]]])
    Aa = np.array([[d[f"A{i}{j}"] for j in range(5)] for i in range(5)])
    Ba = np.array([[d[f"B{i}"]] for i in range(5)])
    L = np.array([[d[f"L{i}{j}"] for j in range(2)] for i in range(5)])
    return K, Aa, Ba, L


def reference_discrete(p, h):
    """Ad, Bd of the true robot p: the reference forward dynamics (20) linearized by central
    differences at the upright rest and discretized for a zero-order hold."""
    def f(x, u):
        dd = R.forward_dynamics(p, x[:2], x[2:], u)
        return np.array([x[2], x[3], dd[0], dd[1]])
    eps = 1e-6
    A = np.column_stack([(f(np.eye(4)[i] * eps, 0) - f(-np.eye(4)[i] * eps, 0)) / (2 * eps) for i in range(4)])
    B = ((f(np.zeros(4), eps) - f(np.zeros(4), -eps)) / (2 * eps)).reshape(4, 1)
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4:] = A, B
    E = expm(M * h)
    return E[:4, :4], E[:4, 4:]


def loop_matrix(p, h):
    """z = (x_true, x_predicted) -> next z for the C's loop: update, u = -K xhat, predict."""
    K, Aa, Ba, L = emitted_balance()
    Ad, Bd = reference_discrete(p, h)
    C = np.array([[-1.0, 1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0, 1.0]])
    Ka = np.hstack([K, [[0.0]]])
    # xhat = (I - L C) xbar + L C_t x ;  u = -Ka xhat
    H = np.hstack([L @ C[:, :4], np.eye(5) - L @ C])            # xhat = H z
    U = -Ka @ H
    top = np.hstack([Ad, np.zeros((4, 5))]) + Bd @ U
    bottom = Aa @ H + Ba @ U
    return np.vstack([top, bottom])


def test_lqr_stable_on_nominal_and_corners():
    import dataclasses
    p = R.load_params()
    # the slowest mode is the Kalman filter's gyro bias (time constant ~1 s): 0.9990
    rho_nominal = max(abs(np.linalg.eigvals(loop_matrix(p, p.period))))
    assert rho_nominal < 0.9995
    K, Aa, Ba, _ = emitted_balance()
    state_rho = max(abs(np.linalg.eigvals(Aa[:4, :4] - Ba[:4] @ K)))
    assert state_rho < 0.999       # LQR with the true state: 0.9762 (x2), 0.9968 (x2)
    worst = 0.0
    names = ("M_g", "m_w", "l_g", "I_yy", "c_w")
    for signs in itertools.product((0.8, 1.2), repeat=len(names)):
        q = dataclasses.replace(p, **{n: getattr(p, n) * s for n, s in zip(names, signs)})
        worst = max(worst, max(abs(np.linalg.eigvals(loop_matrix(q, p.period)))))
    assert worst < 0.9995, f"max |eig| over the +-20 % corners {worst}"


def run_sim(precision, tmp_path, *args):
    exe = build_target(f"build/{precision}/sim_wip")
    out = tmp_path / "run.csv"
    subprocess.run([str(exe), *args, "--out", str(out)], check=True)
    return read_run(out)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_full_sequence_balances_5_s_with_gyro_bias_and_noise(precision, tmp_path):
    """Seat 0.5 s, exact stand-up 0.5 s, balance 5 s on a robot whose gyro has a 0.01 rad/s bias
    and 0.005 rad/s white noise: no held lean, theta_w stays where the stand-up ended."""
    d = run_sim(precision, tmp_path, "--machine", "1", "--order", "exact", "--t-end", "6.0",
                "--gyro-bias", "0.01", "--gyro-noise", "0.005", "--seed", "7")
    st = d["state"].astype(int)
    assert set(np.unique(st)) == {SITTING, STANDING_UP, BALANCING} and np.all(d["status"] == 0)
    k0 = int(np.argmax(st == BALANCING))
    assert d["t"][-1] - d["t"][k0] >= 5.0 - 1e-9
    assert np.max(np.abs(d["theta_w"][k0:] - d["theta_w"][k0])) < 0.1      # 5 mm
    assert abs(d["dtheta_w"][-1]) < 0.1 and abs(d["psi"][-1]) < 0.005
    # the paper's controller on the same robot: the bias becomes a held lean, the wheels run away
    p = run_sim(precision, tmp_path, "--order", "6", "--t-end", "5.5", "--gyro-bias", "0.01")
    assert abs(p["dtheta_w"][-1]) > 1.0


@pytest.mark.parametrize("precision", ["double", "float"])
def test_push_is_rejected(precision, tmp_path):
    d = run_sim(precision, tmp_path, "--machine", "1", "--order", "exact", "--t-end", "6.0", "--push", "2.5,0.5")
    st = d["state"].astype(int)
    k0 = int(np.argmax(st == BALANCING))
    kp = int(np.argmin(np.abs(d["t"] - 2.6)))
    assert np.all(d["status"] == 0) and st[-1] == BALANCING
    assert np.max(np.abs(d["psi"][kp:])) > 0.02                 # the push did something
    assert abs(d["psi"][-1]) < 0.005 and abs(d["dtheta_w"][-1]) < 0.1
    assert abs(d["theta_w"][-1] - d["theta_w"][k0]) < 0.1        # back where it stood (5 mm)


@pytest.mark.skipif(any(__import__("shutil").which(t) is None for t in ("arm-none-eabi-gcc", "qemu-system-arm")),
                    reason="not installed: arm-none-eabi-gcc, qemu-system-arm (see .ci/run)")
def test_state_machine_on_the_emulated_mcus():
    """Seat, exact stand-up and 5 s of balancing on QEMU (M4F and M0+, float): every state is
    visited, the robot ends balancing upright, and a step of each state is counted."""
    from verify.firmware.machine_steps import parse
    build_target("build/firmware/machine.md")
    for target in ("m4f", "m0p"):
        r = parse(ROOT / "build" / "firmware" / "machine" / f"{target}_float.txt")
        assert set(r["states"]) == {SITTING, STANDING_UP, BALANCING}
        assert len(r["states"][BALANCING]) == 5000
        e = r["end"]
        assert e["state"] == BALANCING and e["status"] == 0 and abs(e["psi"]) < 0.01 and abs(e["drift"]) < 0.1
        assert r["init"] > 0

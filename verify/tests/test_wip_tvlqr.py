"""theta_w feedback during the stand-up (issue 10): the gain schedule of derive/wip/tvlqr.py,
emitted in wip_tvlqr.h, in the controller (cfg.tvlqr), and the plant's wheel slip.

The mismatch study's robot with c_w x3 loses 334 mm of theta_w with the paper's psi-only
feedback (experiment case); the goal is under 30 mm."""
import re
import subprocess

import numpy as np
import pytest
from scipy.linalg import expm, solve_discrete_are

from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.tests.conftest import ROOT, build_target
from verify.wip_runs import read_run

EXACT = 0


def emitted_gains(precision="double"):
    text = (ROOT / "generated" / precision / "wip" / "wip_tvlqr.h").read_text()
    body = re.search(r"#define WIP_TVLQR_GAINS \{(.*)\} /\*", text).group(1)
    rows = np.array([float(x.rstrip("f")) for x in re.findall(r"[-+0-9.e]+f?", body)]).reshape(-1, 5)
    psi_max = float(re.search(r"#define WIP_TVLQR_PSI_MAX ([-+0-9.e]+)f?", text).group(1).rstrip("f"))
    assert np.allclose(rows[:, 0], np.linspace(-psi_max, psi_max, len(rows)))
    return rows[:, 0], rows[:, 1:]


def reference_design(p, psi_s, Q, R_):
    """The computed-torque plant linearized by central differences of the reference (13)+(14) = 0."""
    def f(psi, dpsi, ddpsi):
        return R.theta_w_dd_from_eom(p, psi, dpsi, ddpsi)
    h = 1e-6
    d_psi = (f(psi_s + h, 0, 0) - f(psi_s - h, 0, 0)) / (2 * h)
    d_dpsi = (f(psi_s, h, 0) - f(psi_s, -h, 0)) / (2 * h)
    d_v = (f(psi_s, 0, h) - f(psi_s, 0, -h)) / (2 * h)
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0], [d_psi, 0, d_dpsi, 0]])
    B = np.array([[0], [0], [1], [d_v]])
    M = np.zeros((5, 5))
    M[:4, :4], M[:4, 4:] = A, B
    E = expm(M * p.period)
    Ad, Bd = E[:4, :4], E[:4, 4:]
    P = solve_discrete_are(Ad, Bd, Q, R_)
    return Ad, Bd, np.linalg.solve(R_ + Bd.T @ P @ Bd, Bd.T @ P @ Ad)


def test_emitted_gains_equal_an_independent_design_and_are_stable():
    from derive.wip.tvlqr import BRYSON_MAX    # the weights are a design choice; the model is the reference's
    p = R.load_params()
    Q = np.diag([1 / BRYSON_MAX[k] ** 2 for k in ("psi", "theta_w", "dpsi", "dtheta_w")])
    R_ = np.array([[1 / BRYSON_MAX["v"] ** 2]])
    nodes, K = emitted_gains()
    for ps, k in zip(nodes[::4], K[::4]):
        Ad, Bd, Kr = reference_design(p, ps, Q, R_)
        assert np.allclose(k, Kr[0], rtol=1e-5), ps
        assert max(abs(np.linalg.eigvals(Ad - Bd @ k[None, :]))) < 1
    # the psi loop is at least as stiff as the paper's (18): K_p = 400, K_v = 40
    mid = K[len(K) // 2]
    assert mid[0] > p.K_p and mid[2] > p.K_v and mid[1] > 0 and mid[3] > 0


def run(args, tmp_path, name="run.csv"):
    exe = build_target("build/double/sim_wip")
    out = tmp_path / name
    subprocess.run([str(exe), *args, "--out", str(out)], check=True, capture_output=True)
    return read_run(out)


EXPERIMENT = ["--psi0", "-0.253", "--tf", "1.5", "--t-end", "3.0"]


@pytest.mark.parametrize("robot", [["--scale", "c_w=3.0"],
                                   ["--scale", "M_g=1.1", "--scale", "l_g=1.1", "--scale", "I_yy=1.2",
                                    "--scale", "c_w=3.0", "--motor-lag", "0.01"]])
def test_theta_w_tracks_under_model_error(tmp_path, robot):
    p = R.load_params()
    paper = run(EXPERIMENT + ["--order", "6"] + robot, tmp_path, "paper.csv")
    ours = run(EXPERIMENT + ["--order", "exact", "--tvlqr", "1"] + robot, tmp_path, "ours.csv")
    err_paper = p.r_w * np.max(np.abs(paper["theta_w"] - paper["theta_w_ref"]))
    err_ours = p.r_w * np.max(np.abs(ours["theta_w"] - ours["theta_w_ref"]))
    assert err_paper > 0.3                       # the mismatch study's 334 mm (c_w x3)
    assert err_ours < 0.03                       # issue 10's goal
    assert abs(ours["dtheta_w"][-1]) < 0.01 and abs(ours["psi"][-1]) < 1e-3      # and it stands still


def test_psi_only_stays_the_default(tmp_path):
    """Without tvlqr the controller is the paper's: the same run with the flag 0 is bit for bit the same."""
    a = run(EXPERIMENT + ["--order", "exact"], tmp_path, "a.csv")
    b = run(EXPERIMENT + ["--order", "exact", "--tvlqr", "0"], tmp_path, "b.csv")
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_tvlqr_needs_the_exact_trajectory():
    lib = WipLib("double")
    ctl = lib.ffi.new("wip_controller_t *")
    cfg = lib.ffi.new("wip_controller_config_t *", {"psi_seat": -0.3, "t_f": 1.0, "trajectory": 6, "tvlqr": 1})
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 2 and ctl.tvlqr == 0
    cfg.trajectory = EXACT
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0 and ctl.tvlqr == 1


def test_slip_model(tmp_path):
    """A floor that grips more than the stand-up needs changes nothing, bit for bit; below the 0.40
    the fast case needs (derive/wip/limits.py) the wheel slides, more the less it grips."""
    base = run(["--order", "6", "--gyro-noise", "0"], tmp_path, "base.csv")
    grip = run(["--order", "6", "--mu", "5.0"], tmp_path, "grip.csv")
    for k in ("psi", "theta_w", "dpsi", "dtheta_w", "tau_w"):
        assert np.array_equal(base[k], grip[k]), k
    assert np.all(grip["slip"] == 0)
    slips = [np.max(np.abs(run(["--order", "6", "--mu", str(mu)], tmp_path, f"mu{mu}.csv")["slip"]))
             for mu in (0.42, 0.39, 0.37)]
    assert slips[0] == 0 and 0 < slips[1] < slips[2]
    assert slips[2] > 0.005

"""A robot that is not the controller's model (Kimura Sec. 6).

The paper's experiment tracked psi well and theta_w poorly and names
parameter identification error and the unmodelled motor time constant.
sim_wip --scale / --motor-lag runs the nominal controller on such a robot
(runtime_c/wip/wip_plant_model.c, the _params dynamics); the reference
simulates the same with solve_ivp.  Asserted: C = reference, and the
paper's finding -- parameter error spoils theta_w while psi still tracks;
the motor lag mostly costs psi tracking.
"""
import dataclasses

import numpy as np
import pytest

from verify.reference import wip as R
from verify.tests.conftest import ROOT, build_target
from verify.wip_runs import CASES, MISMATCH, at, mismatch_path, read_run, run_path


def run(name):
    path = mismatch_path(name)
    build_target(str(path.relative_to(ROOT)))
    return read_run(path)


def theta_err(r, p):
    return p.r_w * np.max(np.abs(r["theta_w"] - r["theta_w_ref"]))


def psi_err(r):
    return np.max(np.abs(r["psi"] - r["psi_ref"]))


@pytest.mark.parametrize("name", ["params", "lag", "all"])
def test_mismatched_plant_matches_reference(wip_params, name):
    p = wip_params
    scales, lag, _, case = MISMATCH[name]
    truth = dataclasses.replace(p, **{k: getattr(p, k) * f for k, f in scales.items()})
    v = CASES[case]
    ref = R.simulate(p, v["psi_0"], v["t_f"], 6, v["t_end"], plant=truth, motor_lag=lag)
    c = run(name)
    tol = R.quantization_tolerance(p, 1e-6, c["dpsi_est"], ref["dpsi_est"])
    assert np.max(np.abs(c["psi"] - ref["psi"])) < tol
    # the acting torque: lagged behind the command when there is a lag, equal otherwise
    if lag > 0:
        assert np.max(np.abs(c["tau_act"] - c["tau_w"])) > 1e-3
    else:
        assert np.array_equal(c["tau_act"][1:], c["tau_w"][:-1])


def test_parameter_error_spoils_theta_w_but_not_psi(wip_params):
    p = wip_params
    nominal = read_run(build_target(str(run_path("double", "experiment", 6).relative_to(ROOT))))
    wrong = run("params")
    assert theta_err(wrong, p) > 5 * theta_err(nominal, p)
    assert psi_err(wrong) < 0.01
    k = at(wrong, CASES["experiment"]["t_f"])
    assert abs(wrong["psi"][k]) < 0.01


def test_motor_lag_costs_psi_tracking_more_than_theta_w(wip_params):
    p = wip_params
    nominal = read_run(build_target(str(run_path("double", "experiment", 6).relative_to(ROOT))))
    lag = run("lag")
    assert psi_err(lag) > 3 * psi_err(nominal)
    assert theta_err(lag, p) < 2 * theta_err(nominal, p)


def test_scale_option_rejects_unknown_names(tmp_path):
    import subprocess
    sim = build_target("build/double/sim_wip")
    r = subprocess.run([str(sim), "--scale", "mass=2", "--out", str(tmp_path / "x.csv")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--scale NAME=FACTOR" in r.stderr
    assert not (tmp_path / "x.csv").exists()

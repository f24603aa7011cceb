"""Compiled closed loop (sim_wip) against the Python reference, and the paper's results.

Double: |psi_C - psi_ref| < 1e-6 rad over the whole run (RK4 at 0.1 ms vs
DOP853 at 1e-12 agree to ~1e-10).  Float: 1e-4 rad.  Why 1e-4: the
controller's gyro integral psi += h (w_k + w_k-1)/2 is an open integrator
in float; each addition rounds psi (|psi| <= 0.35 rad) by at most
u |psi| = 2e-8 rad, so N = 3000 steps accumulate at most 6e-5 rad in the
worst (all-same-sign) case; the closed loop makes the true psi follow that
estimate (the error dynamics from torque rounding are damped by the poles
at -20 1/s and contribute ~1e-7): 6e-5 + margin = 1e-4.

On top of either: the gyro is quantized (LSB 1e-3 rad/s).  Where the true
rate sits at a rounding boundary (e.g. the slow drift of psi while
balancing, inside the gyro's dead zone) two runs that agree to 1e-8 can
read different LSBs; each such reading moves one run's psi estimate by
LSB * h, exactly.  The tests count those readings (dpsi_est differs by an
LSB) and add LSB * h for each: R.quantization_tolerance.  And below one LSB
the gyro reads 0 while psi may drift (the dead zone): the controller cannot
see that drift, and float rounding is enough to make two runs drift apart
there, by at most LSB/2 each, times t.  So in float the estimate psi_est is
held to the tolerance above, the true psi to that plus gyro_lsb * t.
"""
import numpy as np
import pytest

from verify.reference import wip as R
from verify.tests.conftest import build_target
from verify.wip_runs import CASES, ORDERS, at, read_run, run_path

TOL_PSI = {"double": 1e-6, "float": 1e-4}
PAPER_CASES = ("simulation", "experiment")     # Kimura's; params/wip.toml may add others


@pytest.fixture(scope="module")
def reference_runs(wip_params):
    return {(c, o): R.simulate(wip_params, v["psi_0"], v["t_f"], o, v["t_end"])
            for c, v in CASES.items() for o in ORDERS}


def compiled(precision, case, order):
    path = run_path(precision, case, order)
    build_target(str(path.relative_to(path.parents[3])))
    return read_run(path)


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("order", ORDERS)
def test_compiled_simulation_matches_reference(reference_runs, precision, case, order):
    c = compiled(precision, case, order)
    r = reference_runs[(case, order)]
    assert len(c["t"]) == len(r["t"])
    assert np.allclose(c["t"], r["t"], atol=1e-12)
    p = R.load_params()
    err = np.abs(c["psi"] - r["psi"])
    if precision == "double":
        # The figure, fixed: gyro readings that differ near a rounding
        # boundary occur (up to 42 here) but their effects cancel in these runs.
        assert np.max(err) < TOL_PSI["double"], f"max |psi_C - psi_ref| = {np.max(err):.3g} rad"
    else:
        tol = R.quantization_tolerance(p, TOL_PSI[precision], c["dpsi_est"], r["dpsi_est"])
        err_est = np.max(np.abs(c["psi_est"] - r["psi_est"]))
        assert err_est < tol, f"max |psi_est C - psi_est ref| = {err_est:.3g} rad, allowed {tol:.3g}"
        dead_zone = p.gyro_lsb * c["t"]
        assert np.all(err < tol + dead_zone), f"max |psi_C - psi_ref| = {np.max(err):.3g} rad, allowed {tol:.3g} (+ lsb t)"
        # Disagreeing gyro readings stay rare events, not the rule.
        assert (tol - TOL_PSI[precision]) / (p.gyro_lsb * p.period) < 0.2 * len(c["t"])
    # The theta_w reference: Simpson in C vs solve_ivp in Python.  In float it
    # is another open integrator: each of its N steps rounds theta_w_ref and
    # its rate once per addition (u |value|), so N u (|theta|max + h |theta'|max)
    # twice over (two additions per step) bounds the accumulation.
    if precision == "double":
        tol_ref = 1e-8
    else:
        n = len(c["t"])
        tol_ref = 2 * n * R.EPS32 / 2 * (np.max(np.abs(r["theta_w_ref"])) + 1e-3 * np.max(np.abs(r["dtheta_w_ref"]))) \
            + n * 1e-3 * n * R.EPS32 / 2 * np.max(np.abs(r["dtheta_w_ref"]))
    assert np.max(np.abs(c["theta_w_ref"] - r["theta_w_ref"])) < tol_ref
    assert np.all(c["status"] == 0)


def test_comparison_detects_a_one_percent_gain_error(reference_runs, wip_params):
    """The 1e-6 rad comparison is sharp: a controller with K_v off by 1 % (here in the
    reference) is told apart from the compiled one by far more than the tolerance."""
    import dataclasses
    v = CASES["simulation"]
    wrong = R.simulate(dataclasses.replace(wip_params, K_v=wip_params.K_v * 1.01), v["psi_0"], v["t_f"], 6,
                       v["t_end"])
    c = compiled("double", "simulation", 6)
    assert np.max(np.abs(c["psi"] - wrong["psi"])) > 5 * TOL_PSI["double"]
    assert np.max(np.abs(c["psi"] - reference_runs[("simulation", 6)]["psi"])) < TOL_PSI["double"]


@pytest.mark.parametrize("precision", ["double", "float"])
@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("order", ORDERS)
def test_psi_reaches_upright_at_t_f(precision, case, order):
    c = compiled(precision, case, order)
    k = at(c, CASES[case]["t_f"])
    assert abs(c["psi"][k]) < 0.01, f"psi(t_f) = {c['psi'][k]:.4g} rad"
    assert np.max(np.abs(c["psi"][k:])) < 0.01
    assert np.max(np.abs(c["psi"] - c["psi_ref"])) < 0.03       # tracking all along
    assert np.max(np.abs(c["tau_w"])) < R.load_params().tau_max
    if case in PAPER_CASES:
        assert np.max(np.abs(c["tau_w"])) < 2.0                 # PAPERS.md: under 2 N m


@pytest.mark.parametrize("case", list(CASES))
def test_sixth_order_stops_the_wheels(case):
    """Fig. 6: with (22) the wheels keep turning after t_f; (27) cuts |theta_w'(t_f)| > 50x."""
    t_f = CASES[case]["t_f"]
    c5, c6 = compiled("double", case, 5), compiled("double", case, 6)
    w5, w6 = c5["dtheta_w"][at(c5, t_f)], c6["dtheta_w"][at(c6, t_f)]
    assert abs(w5) > 1.0
    # the wheels keep turning: theta_w keeps changing long after t_f
    k_end = len(c5["t"]) - 1
    assert abs(c5["theta_w"][k_end] - c5["theta_w"][at(c5, t_f)]) > 0.5 * abs(w5) * (c5["t"][k_end] - t_f)
    assert abs(w5) / abs(w6) > 50, f"theta_w'(t_f): order 5 {w5:.4g}, order 6 {w6:.4g} rad/s"


def test_simulation_case_matches_papers_md_figures():
    """PAPERS.md (continuous-time check): theta_w'(t_f) ~ -11.7 (5th) and ~ -0.16 rad/s (6th)."""
    c5, c6 = compiled("double", "simulation", 5), compiled("double", "simulation", 6)
    assert c5["dtheta_w"][at(c5, 0.5)] == pytest.approx(-11.7, abs=0.6)
    assert c6["dtheta_w"][at(c6, 0.5)] == pytest.approx(-0.16, abs=0.05)

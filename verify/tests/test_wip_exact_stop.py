"""Issue 10 part 1: the exact stand-up stops the wheels on the nonlinear model.

The C solves lambda (wip_stop_solve: Newton on the generated quadrature of
(19)); the reference integrates (13) + (14) = 0 along the same family by
adaptive quadrature (verify/reference/wip.py, no derive/ import) and must find
|theta_w'(t_f)| <= 1e-6 rad/s over the whole range psi_0 in [-0.40, -0.15] rad,
t_f in [0.4, 2.0] s, in both precisions.  CasADi's root finder (generation
time, CVODES) is a third road to lambda.
"""
import numpy as np
import pytest

from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.tests.conftest import build_target
from verify.wip_runs import at, read_run

PSI0_GRID = np.linspace(-0.40, -0.15, 6)
TF_GRID = [0.4, 0.7, 1.0, 1.5, 2.0]


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def solve(lib, psi_0, t_f):
    lam, res = lib.ffi.new("ipc_real_t *"), lib.ffi.new("ipc_real_t *")
    st = lib.lib.wip_stop_solve(psi_0, t_f, lam, res)
    return st, lam[0], res[0]


def test_stops_over_the_whole_range(lib, wip_params):
    worst = 0.0
    for psi_0 in PSI0_GRID:
        for t_f in TF_GRID:
            st, lam, res = solve(lib, psi_0, t_f)
            assert st == 0, (psi_0, t_f)
            true_res = R.stop_residual(wip_params, psi_0, t_f, lam)
            worst = max(worst, abs(true_res))
            assert abs(true_res) <= 1e-6, f"theta_w'(t_f) = {true_res:.3g} rad/s at psi_0 {psi_0}, t_f {t_f}"
            # and order 6 (lambda = 0) does not stop: the residual the family removes
            assert abs(R.stop_residual(wip_params, psi_0, t_f, 0.0)) > 0.01
    print(f"{lib.precision}: worst |theta_w'(t_f)| = {worst:.3g} rad/s")


def test_generated_residual_matches_reference(lib, wip_params):
    """wip_stop_residual (20-node Gauss-Legendre on the split (19)) against adaptive quadrature of
    (13)+(14), at lambda values away from the root too; derivative against a central difference."""
    tol = 1e-11 if lib.precision == "double" else 2e-6
    for psi_0, t_f, lam in [(-0.349, 0.5, 0.0), (-0.40, 0.4, -0.02), (-0.15, 2.0, 0.01), (-0.253, 1.5, -0.005)]:
        F = lib.ffi.new("ipc_real_t[2]")
        assert lib.lib.wip_stop_residual(psi_0, t_f, lam, F) == 0
        assert F[0] == pytest.approx(R.stop_residual(wip_params, psi_0, t_f, lam), abs=tol)
        d = (R.stop_residual(wip_params, psi_0, t_f, lam + 1e-5) - R.stop_residual(wip_params, psi_0, t_f, lam - 1e-5)) / 2e-5
        assert F[1] == pytest.approx(d, rel=1e-5)
    # the order-6 residual of the simulation case: PAPERS.md's -0.16 rad/s
    F = lib.ffi.new("ipc_real_t[2]")
    lib.lib.wip_stop_residual(-0.349, 0.5, 0.0, F)
    assert F[0] == pytest.approx(-0.1625, abs=1e-3)


def test_casadi_root_agrees(wip_params):
    from derive.wip import exact_stop, params as P
    plant = P.load(R.ROOT / "params" / "wip.toml").plant
    lib = WipLib("double", build_target("build/double/libwip.so"))
    for psi_0, t_f in [(-0.349, 0.5), (-0.253, 1.5), (-0.40, 2.0)]:
        assert solve(lib, psi_0, t_f)[1] == pytest.approx(exact_stop.solve_lambda(plant, psi_0, t_f), abs=1e-9)


@pytest.mark.parametrize("args,status", [((float("nan"), 0.5), 2), ((-0.3, float("inf")), 2), ((-0.3, 0.0), 2),
                                         ((-1.45, 0.5), 2), ((-0.95, 0.5), 1)])
def test_solve_rejects_bad_requests(lib, args, status):
    st, _, _ = solve(lib, *args)
    assert st == status


def test_controller_uses_the_exact_trajectory(lib):
    cfg = lib.ffi.new("wip_controller_config_t *", {"psi_seat": -0.349, "t_f": 0.5, "trajectory": 0})
    ctl = lib.ffi.new("wip_controller_t *")
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0
    assert ctl.lambda_ if hasattr(ctl, "lambda_") else ctl.__getattribute__("lambda") != 0
    assert abs(ctl.stop_residual) <= 1e-6
    cfg.psi_seat = -1.2              # no stop trajectory within the domain: rejected, motors off
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 2
    assert lib.lib.wip_controller_init_config(ctl, lib.ffi.NULL) == 2


@pytest.mark.parametrize("precision", ["double", "float"])
def test_sim_wip_exact_stops_far_better_than_order_6(precision, tmp_path):
    """Closed loop, 1 ms, quantized sensors, simulation case: the true theta_w'(t_f) is
    8x smaller than order 6's -0.186 rad/s, and the wheels stay put after t_f."""
    import subprocess
    exe = build_target(f"build/{precision}/sim_wip")
    out = {}
    for order in ("6", "exact"):
        path = tmp_path / f"{order}.csv"
        subprocess.run([str(exe), "--order", order, "--out", str(path)], check=True)
        out[order] = read_run(path)
    k = at(out["6"], 0.5)
    w6, we = out["6"]["dtheta_w"][k], out["exact"]["dtheta_w"][k]
    assert w6 == pytest.approx(-0.186, abs=0.01)
    assert abs(we) < 0.03, f"exact: theta_w'(t_f) = {we:.4g} rad/s"
    drift = abs(out["exact"]["theta_w"][-1] - out["exact"]["theta_w"][k])
    assert drift < 0.01 and drift < 0.1 * abs(out["6"]["theta_w"][-1] - out["6"]["theta_w"][k])

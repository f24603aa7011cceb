"""The robot's limits (issue 10 part 2): the checks of derive/wip/limits.py against the
independent reference, the emitted feasibility table in the C (wip_controller_limits,
wip_controller_init_config with check_limits), and the CasADi/IPOPT optimal stand-up
verified by an independent simulation.  (Rejected [[case]]s at generation time:
test_wip_params.py.)"""
import re

import numpy as np
import pytest

from derive.wip import limits as L
from derive.wip import optimal as O
from derive.wip import params as wp
from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.reference import wip_limits as RL
from verify.tests.conftest import ROOT

ERR_LIMIT = 5
EXACT = 0


@pytest.fixture(scope="module")
def robot():
    return L.Robot.of(wp.load(ROOT / "params" / "wip.toml"))


@pytest.fixture(scope="module")
def ref():
    return R.load_params(), RL.load_limits()


def test_contact_forces_equal_newton_of_the_reference(ref):
    """F_t, F_n derived from the CoG of Kimura (2) equal the reference's ground reaction."""
    import sympy as sp
    from derive.wip import kimura as m
    p, _ = ref
    F_t, F_n = L.contact_forces()
    rng = np.random.default_rng(3)
    values = {s: getattr(p, str(s)) for s in m.PARAMETERS}
    for _ in range(5):
        psi, dpsi, dth, tau = rng.uniform(-1, 1, 4) * (0.8, 3.0, 10.0, 2.0)
        dd = R.forward_dynamics(p, (psi, 0.0), (dpsi, dth), tau)
        at = {**values, m.psi: psi, m.dpsi: dpsi, m.dtheta_w: dth, m.ddpsi: dd[0], m.ddtheta_w: dd[1]}
        fx, fz = R.ground_reaction(p, (psi, 0.0), (dpsi, dth), tau)
        assert float(sp.N(F_t.xreplace(at))) == pytest.approx(fx, rel=1e-12, abs=1e-12)
        assert float(sp.N(F_n.xreplace(at))) == pytest.approx(fz, rel=1e-12)


@pytest.mark.parametrize("order", [5, 6, EXACT])
@pytest.mark.parametrize("psi_0,t_f", [(-0.349, 0.5), (-0.253, 1.5), (-0.40, 0.4)])
def test_trajectory_peaks_equal_the_reference(robot, ref, order, psi_0, t_f):
    p, _ = ref
    _, pk, lam = L.evaluate(robot, order, psi_0, t_f)
    rk = RL.trajectory_peaks(p, order, psi_0, t_f, lam)
    for k in RL.LIMIT_KEYS:
        assert pk[k] == pytest.approx(rk[k], rel=2e-4), k
    if order == EXACT:
        assert abs(rk["stop"]) < 1e-8          # the exact stop stops


def test_paper_fast_case_needs_friction_040(robot):
    """Issue 10: the fast case (27) needs about 0.40; mu = 0.3 slips."""
    _, pk, _ = L.evaluate(robot, 6, -0.349, 0.5)
    assert 0.38 < pk["mu"] < 0.42
    low = L.Robot(robot.plant, robot.motor, tuple(sorted({**dict(robot.limits), "mu": 0.3}.items())))
    assert set(L.binding(low, 6, -0.349, 0.5)) == {"mu"}


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param)


def _emitted_table(precision: str, name: str) -> np.ndarray:
    text = (ROOT / "generated" / precision / "wip" / "wip_limits.h").read_text()
    body = re.search(rf"#define WIP_LIMIT_T_{name} \{{(.*)\}} /\*", text).group(1)
    return np.array([float(x.rstrip("f")) for x in re.findall(r"[-+0-9.e]+f?", body)]).reshape(-1, 2)


@pytest.mark.parametrize("order,name", [(5, "ORDER5"), (6, "ORDER6"), (EXACT, "EXACT")])
def test_c_limits_check_is_conservative_and_tight(lib, ref, order, name):
    """What the C accepts meets every limit on the reference; what it rejects just below t_min
    does not; between two nodes the upper node's interval is used."""
    p, lim = ref
    table = _emitted_table(lib.precision, name)
    binding = lib.ffi.new("int *")
    rng = np.random.default_rng(10 + order)
    for _ in range(6):
        psi_0 = -rng.uniform(0.05, L.TABLE_PSI_MAX)
        k = int(np.ceil(abs(psi_0) / (L.TABLE_PSI_MAX / (L.TABLE_NODES - 1))))
        lo, hi = table[k]
        if lo > hi:
            assert lib.lib.wip_controller_limits(psi_0, 1.0, order, binding) == ERR_LIMIT and binding[0] != 0
            continue
        for t_f in (lo * 1.001, min(hi, 60.0) * 0.999, np.sqrt(lo * min(hi, 60.0))):
            assert lib.lib.wip_controller_limits(psi_0, t_f, order, binding) == 0 and binding[0] == 0
            lam = L.stop_lambda(L.Robot.of(wp.load(ROOT / "params" / "wip.toml")), psi_0, t_f) if order == EXACT else 0.0
            assert not RL.violations(lim, RL.trajectory_peaks(p, order, psi_0, t_f, lam)), (psi_0, t_f)
        assert lib.lib.wip_controller_limits(psi_0, lo * 0.98, order, binding) == ERR_LIMIT
        assert binding[0] & 31
    # at a node, just below its t_min is infeasible on the reference (the table is tight)
    node = 14
    psi_0 = -node * L.TABLE_PSI_MAX / (L.TABLE_NODES - 1)
    lo = table[node][0] / (1 + L.TABLE_MARGIN)
    lam = L.stop_lambda(L.Robot.of(wp.load(ROOT / "params" / "wip.toml")), psi_0, lo * 0.99) if order == EXACT else 0.0
    assert RL.violations(lim, RL.trajectory_peaks(p, order, psi_0, lo * 0.99, lam))


def test_c_limits_rejects_out_of_range(lib):
    b = lib.ffi.new("int *")
    assert lib.lib.wip_controller_limits(-0.7, 1.0, EXACT, b) == ERR_LIMIT and b[0] == 32
    assert lib.lib.wip_controller_limits(float("nan"), 1.0, EXACT, b) == ERR_LIMIT and b[0] == 32
    assert lib.lib.wip_controller_limits(-0.3, float("nan"), EXACT, b) == 2
    assert lib.lib.wip_controller_limits(-0.3, 1.0, 7, b) == 2
    assert lib.lib.wip_controller_limits(0.0, 0.01, 6, lib.ffi.NULL) == 0       # nothing to stand up


def test_init_config_rejects_a_request_beyond_the_limits(lib):
    """t_f = 0.2 s from -0.349 rad: WIP_ERR_LIMIT, motors off, the binding limit named;
    without check_limits (the paper's controller) the same request is accepted."""
    ctl = lib.ffi.new("wip_controller_t *")
    cfg = lib.ffi.new("wip_controller_config_t *", {"psi_seat": -0.349, "t_f": 0.2, "trajectory": EXACT,
                                                     "machine": 1, "seat_time": 0.5, "check_limits": 1})
    assert lib.lib.wip_controller_init_config(ctl, cfg) == ERR_LIMIT
    assert ctl.status == ERR_LIMIT and ctl.state == 3 and ctl.limit_binding & 1     # the torque binds first
    sensors = lib.ffi.new("wip_sensors_t *")
    out = lib.ffi.new("wip_output_t *")
    assert lib.lib.wip_controller_step(ctl, sensors, out) == ERR_LIMIT and out.voltage[0] == 0 and out.tau_w == 0
    cfg.t_f = 0.5
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0 and ctl.limit_binding == 0
    cfg.t_f, cfg.check_limits = 0.2, 0
    assert lib.lib.wip_controller_init_config(ctl, cfg) == 0


def test_optimal_fastest_meets_every_limit_and_stops_on_an_independent_simulation(robot, ref):
    """A small problem (30 intervals, about a second): faster than the exact family allows."""
    p, lim = ref
    res = O.fastest(robot, -0.349, n=30)
    t_min_exact = L.feasible_interval(robot, EXACT, -0.349)[0]
    assert res.t_f < 0.9 * t_min_exact
    run = RL.simulate_torque(p, -0.349, res.t, res.x[:, 4])
    assert not RL.violations(lim, run.peaks), run.peaks
    assert np.max(np.abs(run.final[[0, 2, 3]])) < 1e-5       # upright, at rest: stopped
    assert abs(res.x[-1, 4]) < 1e-9                         # with zero torque: an equilibrium
    # a limit binds at the optimum (else it could be faster)
    assert max(run.peaks[k] / lim[k] for k in RL.LIMIT_KEYS) > 0.98


def test_optimal_least_peak_torque_beats_the_exact_stop(robot, ref):
    p, lim = ref
    res = O.min_peak_torque(robot, -0.349, 0.5, n=30)
    run = RL.simulate_torque(p, -0.349, res.t, res.x[:, 4])
    assert not RL.violations(lim, run.peaks)
    assert np.max(np.abs(run.final[[0, 2, 3]])) < 1e-5
    assert run.peaks["tau_w"] < 0.8 * L.evaluate(robot, EXACT, -0.349, 0.5)[1]["tau_w"]


def test_optimal_infeasible_request_is_reported(robot):
    low = L.Robot(robot.plant, robot.motor, tuple(sorted({**dict(robot.limits), "mu": 0.3}.items())))
    with pytest.raises(O.Infeasible):
        O.min_peak_torque(low, -0.349, 0.2, n=20)

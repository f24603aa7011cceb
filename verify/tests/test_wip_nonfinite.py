"""Issue 9 item 5: no generated WIP kernel returns OK with a non-finite output.

Each case is one that returned WIP_OK with inf or NaN before the emitter's
guards (derive/codegen/cfunction.py: finite check of the outputs, the
run-time domain test relative to alpha + |beta|) and the run-time parameter
check (wip_model_params_check).  On every error the output must stay unwritten.
"""
import math

import numpy as np
import pytest

from verify.clib.wip import STATUS, WipLib
from verify.reference import wip as R
from verify.tests.conftest import build_target

OK, DOMAIN, ARG, NUM = (STATUS[k] for k in ("WIP_OK", "WIP_ERR_DOMAIN", "WIP_ERR_ARGUMENT", "WIP_ERR_NUMERIC"))
NAN, INF = float("nan"), float("inf")
SENTINEL = 12345.0
FIELDS = ("M_g", "m_w", "l_g", "r_w", "I_yy", "I_wa", "I_ra", "gamma", "c_w", "g")


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def call(lib, name, *args, n=1):
    """Status and the output buffer, pre-filled with a sentinel (unwritten on error)."""
    o = lib.ffi.new(f"ipc_real_t[{n}]", [SENTINEL] * n)
    st = getattr(lib.lib, name)(*args, o)
    return st, list(o)


def assert_error_unwritten(st, out, status):
    assert st == status, (st, out)
    assert out == [SENTINEL] * len(out)


def assert_never_ok_nonfinite(st, out):
    assert st != OK or all(math.isfinite(v) for v in out), (st, out)
    if st != OK:
        assert out == [SENTINEL] * len(out)


@pytest.mark.parametrize("dpsi, dth", [(NAN, 0.2), (0.1, INF), (0.1, -INF), (INF, 0.0), (0.0, NAN)])
def test_dynamics_non_finite_rates(lib, dpsi, dth):
    st, out = call(lib, "wip_inverse_dynamics", 0.1, dpsi, dth, 1.0)
    assert_error_unwritten(st, out, NUM)
    if math.isfinite(dpsi):
        return
    st, out = call(lib, "wip_constraint", 0.1, dpsi, 1.0)
    assert_error_unwritten(st, out, NUM)


def test_float_overflowing_rate(lib):
    """dpsi = 1e20 is finite, dpsi^2 overflows float: NUMERIC there, a finite torque in double."""
    st, out = call(lib, "wip_inverse_dynamics", 0.1, 1e20, 0.0, 1.0)
    st2, out2 = call(lib, "wip_constraint", 0.1, 1e20, 1.0)
    if lib.precision == "float":
        assert_error_unwritten(st, out, NUM)
        assert_error_unwritten(st2, out2, NUM)
    else:
        assert st == OK and math.isfinite(out[0]) and st2 == OK and math.isfinite(out2[0])


@pytest.mark.parametrize("order", [5, 6])
def test_trajectory_tiny_t_f_and_bad_psi_0(lib, order):
    name = f"wip_trajectory_order{order}"
    tiny = 1e-170 if lib.precision == "double" else 1e-30
    if lib.precision == "float":
        tiny = float(np.float32(tiny))   # a positive normal/denormal float, t_f^2 underflows
    for t in (0.0, 0.5 * tiny, tiny, 1.0):
        st, out = call(lib, name, t, -0.3, tiny, n=3)
        assert_never_ok_nonfinite(st, out)
    st, out = call(lib, name, 2 * tiny, -0.3, tiny, n=3)
    assert_error_unwritten(st, out, NUM)          # t >= t_f: psi'' = psi_0 * 0 / 0
    for psi_0 in (NAN, INF, -INF):
        for t in (-1.0, 0.2, 0.7):
            st, out = call(lib, name, t, psi_0, 0.5, n=3)
            assert_error_unwritten(st, out, NUM)
    # An ordinary call is still an ordinary result (accuracy: test_wip_c.py):
    st, out = call(lib, name, 0.3, -0.3, 1.0, n=3)
    assert st == OK and out == pytest.approx(list(R.trajectory(order, 0.3, -0.3, 1.0)), rel=1e-4)


def _prepared(lib, **over):
    st, model = lib.prepare(lib.raw_params(R.load_params(), **over))
    return st, model


def _never_ok_nonfinite(lib, model):
    for psi in (0.0, math.pi / 3, 0.3, -1.0):
        st, out = call(lib, "wip_inverse_dynamics_params", model, psi, 0.1, 0.2, 0.3)
        assert_never_ok_nonfinite(st, out)
        st, out = call(lib, "wip_constraint_params", model, psi, 0.1, 0.3)
        assert_never_ok_nonfinite(st, out)


@pytest.mark.parametrize("case", ["zero", "l_g_negative", "I_yy_nan"])
def test_params_kernels_hostile_struct(lib, case):
    """wip_model_prepare rejects the set and leaves a NaN model that no kernel turns into OK."""
    if case == "zero":
        st, model = lib.prepare(lib.ffi.new("wip_model_params_t *"))
    elif case == "l_g_negative":
        st, model = _prepared(lib, l_g=-0.12)
    else:
        st, model = _prepared(lib, I_yy=NAN)
    assert st == ARG
    n = lib.ffi.sizeof("wip_model_t") // lib.ffi.sizeof("ipc_real_t")
    assert all(math.isnan(v) for v in lib.ffi.cast("ipc_real_t *", model)[0:n])
    _never_ok_nonfinite(lib, model)
    for psi in (0.0, math.pi / 3):
        o = lib.ffi.new("ipc_real_t[2]")
        lib.lib.wip_forward_dynamics_params(model, lib.arr([psi, 0.0]), lib.arr([0.1, 0.2]), 0.3, o)
        assert math.isnan(o[0]) and math.isnan(o[1])        # a void kernel: NaN, never a plausible number


def test_unprepared_zero_model_never_ok(lib):
    """A zeroed wip_model_t that never went through wip_model_prepare: 0 >= 0 passes the domain test,
    the 0/0 result is caught by the finite check."""
    model = lib.ffi.new("wip_model_t *")
    st, out = call(lib, "wip_inverse_dynamics_params", model, 0.3, 0.1, 0.2, 0.3)
    assert_error_unwritten(st, out, NUM)
    _never_ok_nonfinite(lib, model)


def test_run_time_domain_floor_uses_abs_beta():
    """With l_g = -0.12, alpha + beta cos(pi/3) = 0 for these parameters, and alpha + beta < 0: the old
    test (>= 5 % of alpha + beta) accepted that zero denominator; the floor 5 % (alpha + |beta|) does not."""
    from derive.wip import emit, kimura as m
    p = R.load_params()
    beta = p.M_g * p.r_w * -0.12
    assert abs(p.alpha + beta * math.cos(math.pi / 3)) < 1e-12 * p.alpha and p.alpha + beta < 0
    vals = {s: getattr(p, str(s)) for s in m.PARAMETERS}
    vals[m.l_g] = -0.12
    rel = emit.run_time_domain()
    lhs = float(rel.lhs.subs(vals).subs(m.psi, math.pi / 3))
    rhs = float(rel.rhs.subs(vals).replace(lambda e: isinstance(e, emit.CAbs), lambda e: abs(e.args[0])))
    assert abs(lhs) < 1e-12 and rhs > 0.01 * p.alpha and not lhs >= rhs


def test_prepare_accepts_the_file_and_rejects_each_bad_field(lib):
    assert _prepared(lib)[0] == OK
    zero_ok = {"I_ra", "c_w"}    # nonnegative in derive/wip/params.py SCHEMA
    for name in FIELDS:
        for bad in (NAN, INF, -INF, -1.0, 0.0):
            if bad == 0.0 and name in zero_ok:
                assert _prepared(lib, **{name: 0.0})[0] == OK
                continue
            assert _prepared(lib, **{name: bad})[0] == ARG, (name, bad)
    big = 1e200 if lib.precision == "double" else 1e30
    assert _prepared(lib, M_g=big, l_g=big)[0] == ARG   # derived constants overflow


def test_valid_params_kernels_unchanged(lib):
    """The guards do not change an in-domain result: run-time and folded kernels agree."""
    mp = lib.model_params(R.load_params())
    rng = np.random.default_rng(3)
    for _ in range(200):
        psi, dpsi, dth, ddpsi = rng.uniform(-1.0, 1.0), rng.uniform(-5, 5), rng.uniform(-20, 20), rng.uniform(-50, 50)
        st1, a = call(lib, "wip_inverse_dynamics_params", mp, psi, dpsi, dth, ddpsi)
        st2, b = call(lib, "wip_inverse_dynamics", psi, dpsi, dth, ddpsi)
        assert st1 == st2 == OK
        tol = 1e-12 if lib.precision == "double" else 1e-4
        assert a[0] == pytest.approx(b[0], rel=tol, abs=tol)


@pytest.mark.parametrize("name, n_args", [("wip_inverse_dynamics_params", 3), ("wip_constraint_params", 2)])
def test_params_joined_branch_keeps_the_status_order(lib, name, n_args):
    """The run-time domain test and the finite check share one branch on the hot path
    (cfunction.late_branches: !(den + _nf >= floor)); the status is chosen after it as before:
    WIP_ERR_DOMAIN where the denominator is below its floor (also with a NaN or infinite rate, also
    for a NaN psi), WIP_ERR_NUMERIC only inside the domain, WIP_OK otherwise."""
    mp = lib.model_params(R.load_params())
    p = R.load_params()
    beta = p.M_g * p.r_w * p.l_g
    edge = math.acos((0.05 * (p.alpha + abs(beta)) - p.alpha) / beta)   # alpha + beta cos(edge) = the floor
    outside = [NAN, INF, -INF, edge + 0.05, -(edge + 0.05), math.pi]
    for rate in (0.1, NAN, INF):
        for psi in outside:
            st, out = call(lib, name, mp, psi, *([rate] * n_args))
            assert_error_unwritten(st, out, DOMAIN)
        st, out = call(lib, name, mp, 0.3, *([rate] * n_args))
        if math.isfinite(rate):
            assert st == OK and math.isfinite(out[0])
        else:
            assert_error_unwritten(st, out, NUM)

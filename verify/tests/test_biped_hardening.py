"""biped_comp under hostile use (issue 9 item 4): never BIPED_OK with a diverging
or non-finite state; an infeasible request latches BIPED_ERR_DIVERGED before
anything leaves its bounds; non-finite ranges are rejected; a bad init latches
a defined state; the results do not depend on what the state memory held
before init."""
import math
import random

import numpy as np
import pytest

from verify.clib.biped import CStage, OUTPUT_REAL, load
from verify.reference import biped as R
from verify.tests.conftest import build_target

INF = float("inf")
NAN = float("nan")
OK, ERR_ARGUMENT, ERR_PLAN, ERR_DIVERGED = 0, 1, 2, 3
PRECISIONS = ("double", "float")


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in PRECISIONS:
        build_target(f"build/{p}/libbiped.so")


def gait():
    return [x[1] for x in R.step_profile(R.load_params())]


def state_bytes(stage):
    return bytes(stage.ffi.buffer(stage.st))


def fields(ffi, obj):
    """Every named field of a cffi struct, recursively (padding bytes left out)."""
    if not isinstance(obj, ffi.CData):
        return "nan" if obj != obj else obj
    t = ffi.typeof(obj)
    if t.kind == "struct":
        return tuple(fields(ffi, getattr(obj, name)) for name, _ in t.fields)
    if t.kind == "array":
        return tuple(fields(ffi, x) for x in obj)
    v = float(obj)
    return "nan" if v != v else v


def all_zero(o):
    return all(o[k] == 0.0 for k in OUTPUT_REAL) and o["limited"] == 0


def run_constant(stage, ddz, n_cycles, **inputs):
    """Step the stage with constant inputs over the gait's z_pend'' (repeating)."""
    base = dict(x_zmp=0.0, F_z=500.0, x_body=0.0, theta_body=0.0, M_full=0.0, F_full=0.0,
                F_min=-150.0, F_max=150.0, M_min=50.0, M_max=60.0)
    base.update(inputs)
    outs = []
    for i in range(n_cycles):
        args = {**base, "ddz": ddz[i % len(ddz)]}
        outs.append(stage.step(*(args[k] for k in ("x_zmp", "F_z", "ddz", "x_body", "theta_body", "M_full",
                                                   "F_full", "F_min", "F_max", "M_min", "M_max"))))
    return outs


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("mode", [0, 1])
def test_infeasible_moment_range_latches_diverged_before_the_bound(precision, mode):
    """The issue's case: default config, scenario gait, F_z = 500, force range
    [-150, 150], moment range [50, 60] (target ZMP outside the allowed band).
    Before the fix: status OK, |x_pend| > 1e3 m after 355 FB steps, then inf.
    Now (default parameters): latched at cycle 42 (FB) / 141 (FF), |x_pend| < 0.5 m."""
    ddz = gait()
    st = CStage(precision, mode)
    assert st.plan(ddz, ddz) == OK
    x_max, th_max = st.cfg.x_pend_max, st.cfg.theta_wheel_max
    outs = run_constant(st, ddz, 3000)
    status = [o["status"] for o in outs]
    assert ERR_DIVERGED in status
    first = status.index(ERR_DIVERGED)
    print(f"{precision} mode {mode}: BIPED_ERR_DIVERGED latched at cycle {first}, "
          f"last |x_pend| {abs(outs[first - 1]['x_pend']):.3g} m, |theta_wheel| {abs(outs[first - 1]['theta_wheel']):.3g}")
    assert first > 10
    assert all(s == OK for s in status[:first])
    for o in outs[:first]:
        assert all(math.isfinite(o[k]) for k in OUTPUT_REAL)
        assert abs(o["x_pend"]) <= x_max and abs(o["theta_wheel"]) <= th_max
    # latched: every later step returns the error with all outputs 0, the state frozen
    assert all(s == ERR_DIVERGED for s in status[first:])
    assert all(all_zero(o) for o in outs[first:])
    frozen = state_bytes(st)
    run_constant(st, ddz, 10, M_min=-60.0, M_max=60.0)   # a feasible request does not clear it
    assert state_bytes(st) == frozen
    assert st.plan(ddz, ddz) == ERR_DIVERGED
    assert abs(st.st.x_pend) <= x_max and abs(st.st.theta_wheel) <= th_max
    assert st.st.fault == ERR_DIVERGED
    # only init clears it
    assert st.lib.biped_comp_init(st.st, mode, st.cfg) == OK
    assert st.plan(ddz, ddz) == OK
    assert run_constant(st, ddz, 1, M_min=-60.0, M_max=60.0)[0]["status"] == OK


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("rng_", [(INF, INF), (-INF, -INF), (NAN, 1.0), (1.0, NAN), (1.0, 0.0), (NAN, NAN)])
@pytest.mark.parametrize("which", ["F", "M"])
def test_non_finite_or_empty_ranges_are_rejected_and_change_nothing(precision, rng_, which):
    ddz = gait()
    st = CStage(precision, 0)
    assert st.plan(ddz, ddz) == OK
    run_constant(st, ddz, 5, M_min=-60.0, M_max=60.0)
    before = state_bytes(st)
    kw = {f"{which}_min": rng_[0], f"{which}_max": rng_[1]}
    if which == "F":
        kw.update(M_min=-60.0, M_max=60.0)
    o = run_constant(st, ddz, 1, **kw)[0]
    assert o["status"] == ERR_ARGUMENT
    assert all_zero(o)
    assert state_bytes(st) == before
    assert st.st.fault == OK           # an argument error is not latched
    assert run_constant(st, ddz, 1, M_min=-60.0, M_max=60.0)[0]["status"] == OK


@pytest.mark.parametrize("precision", PRECISIONS)
def test_half_infinite_and_infinite_ranges_still_work(precision):
    """Sec. 4.1 / 4.2 are the infinite ranges: -inf for a min, +inf for a max stays allowed."""
    ddz = gait()
    for rg in [(-INF, INF, -INF, INF), (-INF, 100.0, -50.0, INF), (-100.0, INF, -INF, 50.0)]:
        st = CStage(precision, 0)
        assert st.plan(ddz, ddz) == OK
        outs = run_constant(st, ddz, 400, M_full=5.0, F_min=rg[0], F_max=rg[1], M_min=rg[2], M_max=rg[3])
        assert all(o["status"] == OK for o in outs), rg
        assert all(math.isfinite(o[k]) for o in outs for k in OUTPUT_REAL)


@pytest.mark.parametrize("precision", PRECISIONS)
def test_inputs_outside_the_domain_are_rejected(precision):
    ddz = gait()
    st = CStage(precision, 1)
    assert st.plan(ddz, ddz) == OK
    before = state_bytes(st)
    zmax_ddz = 100.0 * st.cfg.h / st.cfg.dt ** 2   # |z| = BIPED_COMP_Z_MAX
    for key, bad in [("x_zmp", NAN), ("F_z", INF), ("x_body", -INF), ("M_full", NAN), ("F_full", INF),
                     ("theta_body", NAN), ("ddz", 2.0 * zmax_ddz), ("ddz", NAN)]:
        args = dict(zip(["x_zmp", "F_z", "ddz", "x_body", "theta_body", "M_full", "F_full",
                         "F_min", "F_max", "M_min", "M_max"], [0.0, 500.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                                              -150.0, 150.0, -60.0, 60.0]))
        args[key] = bad
        o = st.step(*args.values())
        assert o["status"] == ERR_ARGUMENT, (key, bad)
        assert all_zero(o)
        assert state_bytes(st) == before
    # the plan's samples have the same domain; a rejected plan keeps the previous one
    assert st.plan([0.0, NAN], ddz) == ERR_ARGUMENT
    assert st.plan(ddz, [2.0 * zmax_ddz]) == ERR_ARGUMENT
    assert state_bytes(st) == before


@pytest.mark.parametrize("precision", PRECISIONS)
def test_bad_init_latches_a_defined_state(precision):
    """A bad configuration used to leave *st untouched, so a later plan read an
    uninitialized configuration.  Now init writes every field and latches the
    error; the same whatever the memory held before (valgrind: test_fuzz)."""
    ffi, lib = load(precision)
    cfg = ffi.new("biped_comp_config_t *")
    ddz = gait()
    a = ffi.new("ipc_real_t[]", ddz)
    images = []
    for fill in (0x00, 0xFF, 0x7F):
        st = ffi.new("biped_comp_t *")
        ffi.memmove(st, bytes([fill]) * ffi.sizeof("biped_comp_t"), ffi.sizeof("biped_comp_t"))
        lib.biped_comp_default_config(cfg)
        cfg.h = NAN
        assert lib.biped_comp_init(st, 0, cfg) == ERR_ARGUMENT
        assert st.fault == ERR_ARGUMENT and st.planned == 0
        assert lib.biped_comp_plan(st, a, len(ddz), a, len(ddz)) == ERR_ARGUMENT
        out = ffi.new("biped_comp_output_t *")
        inp = ffi.new("biped_comp_input_t *")
        inp.F_z, inp.F_min, inp.F_max, inp.M_min, inp.M_max = 500.0, -1.0, 1.0, -1.0, 1.0
        assert lib.biped_comp_step(st, inp, out) == ERR_ARGUMENT
        assert out.status == ERR_ARGUMENT and out.x_body_mdfd == 0.0
        images.append(fields(ffi, st[0]))
    assert images[0] == images[1] == images[2]
    for bad in [dict(mode=7), dict(m_pend=0.0), dict(dt=-1.0), dict(x_pend_max=0.0), dict(theta_wheel_max=INF),
                dict(K_M=-1.0), dict(F_bias_current=2), dict(C_wheel=NAN), dict(h=1e-300, m_pend=1e-300)]:
        st = ffi.new("biped_comp_t *")
        lib.biped_comp_default_config(cfg)
        mode = bad.pop("mode", 0)
        for k, v in bad.items():
            setattr(cfg, k, v)
        if precision == "float" and bad.get("h") == 1e-300:
            continue   # 1e-300 is 0 in float: covered by m_pend = 0
        assert lib.biped_comp_init(st, mode, cfg) == ERR_ARGUMENT, bad
        assert st.fault == ERR_ARGUMENT


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("mode", [0, 1])
def test_results_do_not_depend_on_memory_before_init(precision, mode):
    ffi, lib = load(precision)
    ddz = gait()
    rnd = random.Random(5)
    runs = []
    for fill in ("zero", "random", "nan"):
        st = CStage(precision, mode)
        raw = {"zero": bytes(ffi.sizeof("biped_comp_t")),
               "random": bytes(rnd.getrandbits(8) for _ in range(ffi.sizeof("biped_comp_t"))),
               "nan": (b"\xff" * ffi.sizeof("biped_comp_t"))}[fill]
        ffi.memmove(st.st, raw, len(raw))
        assert lib.biped_comp_init(st.st, mode, st.cfg) == OK
        assert st.plan(ddz[:30], ddz) == OK
        outs = run_constant(st, ddz, 300, M_full=3.0, M_min=-60.0, M_max=60.0)
        runs.append([tuple(o[k] for k in OUTPUT_REAL) + (o["status"],) for o in outs])
    assert runs[0] == runs[1] == runs[2]


@pytest.mark.parametrize("precision", PRECISIONS)
@pytest.mark.parametrize("mode", [0, 1])
def test_random_moderate_inputs_never_ok_with_a_bad_state(precision, mode):
    """Random moderate inputs (the issue: they diverged too, with OK): every OK
    cycle finite and inside the bounds; a divergence latches and stays latched."""
    rng = np.random.default_rng(11 + mode)
    ddz = gait()
    latched = 0
    for trial in range(6):
        st = CStage(precision, mode)
        assert st.plan(ddz, ddz) == OK
        x_max, th_max = st.cfg.x_pend_max, st.cfg.theta_wheel_max
        seen = False
        for i in range(1500):
            F_z = rng.uniform(0.0, 1000.0)
            fl = rng.uniform(-200, 100)
            ml = rng.uniform(-80, 40)
            o = st.step(rng.uniform(-0.1, 0.1), F_z, ddz[i % len(ddz)], rng.normal(0, 0.1), rng.normal(0, 0.05),
                        rng.normal(0, 30.0), rng.normal(0, 30.0), fl, fl + rng.uniform(0, 300),
                        ml, ml + rng.uniform(0, 120))
            if o["status"] == OK:
                assert not seen
                assert all(math.isfinite(o[k]) for k in OUTPUT_REAL)
                assert abs(st.st.x_pend) <= x_max and abs(st.st.theta_wheel) <= th_max
                assert abs(st.st.v_pend) <= x_max / st.cfg.dt
            else:
                assert o["status"] == ERR_DIVERGED
                assert all_zero(o)
                seen = True
        latched += seen
    print(f"{precision} mode {mode}: {latched} of 6 random runs latched BIPED_ERR_DIVERGED")

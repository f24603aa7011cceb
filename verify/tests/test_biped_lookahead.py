"""The compensation core's look-ahead API (issue 8, docs/biped_running.md): biped_comp_pose_next and the
FB stage's internal model (cfg.fb_model = 1), on synthetic inputs.

The synthetic full model is what the look-ahead loop gives the FB stage: the reaction by central
differences on the modified poses k-1, k and k+1 (the last one from biped_comp_pose_next), i.e. a
dynamics error D plus the perturbation models' own reaction on those poses (here 5 % off, plus a
nonlinear term, so that the stage has a model error to live with)."""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from verify.clib.biped import CStage
from verify.reference import biped as R
from verify.tests.conftest import build_target
from verify.tests.test_biped_loop import compare, random_run

INF = float("inf")
# The internal model's reaction divides second differences of positions by dt^2 = 2.5e-5 s^2: the
# rounding of a position (double 1e-17 m, float 2e-9 m on |x_pend| ~ 0.03 m) becomes 1e-11 N m / 4e-3 N
# (measured 5.7e-12 / 2.6e-3 of the signals' largest values).
REL_DOUBLE, REL_FLOAT = 1e-10, 1e-2


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


def split(model, pose, x_body, th_body):
    """x_pend, theta_wheel of a modified pose (inverse of (9), (7))."""
    th = pose[1] - th_body
    return pose[0] - x_body - model.C_wheel * th, th


def drive_internal(stages, model, rng, gaits, cyc, gain=1.05, nonlinear=0.5, inf_ranges=False):
    """Both stages (FB, fb_model = 1) on the same random inputs, each closed around its own synthetic
    central-difference full model."""
    M_walk = F_walk = 0.0
    prev = [(0.0, 0.0) for _ in stages]
    outs = tuple([] for _ in stages)
    walks = []
    dt2 = model.dt ** 2
    for ddz in gaits:
        for s in stages:
            rc = s.plan(ddz, cyc)
            assert not isinstance(rc, int) or rc == 0
        for dz in ddz:
            M_walk = 0.98 * M_walk + rng.normal(0, 1.0) + (10.0 if rng.random() < 0.01 else 0.0)
            F_walk = 0.95 * F_walk + rng.normal(0, 2.0)
            F_z = 54.0 * (model.g + dz)
            xz = rng.uniform(-0.05, 0.1)
            rg = (-INF, INF, -INF, INF) if inf_ranges or rng.random() < 0.05 else \
                R.allowed_ranges(model, F_z, xz, -0.08, 0.14)
            x_body, th_body = rng.normal(0, 0.1), rng.normal(0, 0.05)
            walks.append(M_walk)
            for j, s in enumerate(stages):
                x, th = split(model, s.pose(x_body, th_body), x_body, th_body)
                xn, thn = split(model, s.pose_next(dz, x_body, th_body), x_body, th_body)
                ddx = (xn - 2 * x + prev[j][0]) / dt2
                ddth = (thn - 2 * th + prev[j][1]) / dt2
                M = M_walk + gain * (model.m_pend * model.h * ddx - model.m_pend * (model.g + dz) * x
                                     + model.I_wheel * ddth) + nonlinear * model.m_pend * model.g * x * x
                F = F_walk + gain * model.m_pend * ddx
                outs[j].append(s.step(xz, F_z, dz, x_body, th_body, M, F, *rg))
                prev[j] = (x, th)
    return outs, np.array(walks)


def setup(fb_model=1, **over):
    model = dataclasses.replace(R.Model.from_params(), fb_model=fb_model, **over)
    cyc = [x[1] for x in R.step_profile(R.load_params())]
    return model, cyc


@pytest.mark.parametrize("precision,tol", [("double", REL_DOUBLE), ("float", REL_FLOAT)])
def test_internal_model_c_equals_reference(precision, tol):
    """C stage = reference stage with fb_model = 1 over ~4000 random cycles (gaits with flight, random
    ranges), closed around the synthetic look-ahead full model; pose_next included (it builds the input)."""
    model, cyc = setup()
    rng, gaits = random_run(11, n_gaits=80)
    (oc, orf), _ = drive_internal((CStage(precision, R.FB, fb_model=1), R.Stage(model, R.FB)), model, rng, gaits, cyc)
    assert len(oc) > 2000 and all(o["status"] == 0 for o in oc)
    assert all(abs(o["x_pend"]) < 0.5 for o in orf)
    worst, key = compare(oc, orf)
    print(f"C ({precision}) vs reference, fb_model = 1: max rel diff {worst:.3g} ({key}) over {len(oc)} cycles")
    assert worst <= tol, (key, worst)


def test_internal_model_removes_exactly_its_own_share():
    """With the stage's own models exact (gain 1, no nonlinear term) the full model minus M_pert is the
    dynamics error every cycle, and with K_M = 1/dt the stage feeds exactly -D + M_pend_stab^ltd to its
    pendulum (16): nothing of its own motion is fed back a cycle late."""
    model, cyc = setup()
    assert model.K_M * model.dt == pytest.approx(1.0)
    rng, gaits = random_run(5, n_gaits=20)
    (oc,), D = drive_internal((CStage("double", R.FB, fb_model=1),), model, rng, gaits, cyc, gain=1.0, nonlinear=0.0)
    M_full = np.array([o["M_err"] + o["M_mdfd"] for o in oc])
    M_pert = np.array([o["M_pert"] for o in oc])
    assert np.max(np.abs(M_full - M_pert - D)) < 1e-9 * max(1.0, np.max(np.abs(D)))
    fed = np.array([o["M_pend"] - o["M_pend_stab_ltd"] for o in oc])
    assert np.max(np.abs(fed + D)) < 1e-9 * max(1.0, np.max(np.abs(D)))
    assert np.max(np.abs(M_pert)) > 1.0                          # the stage's own share is not negligible


def test_pose_next_is_the_next_pose_with_the_moments_held():
    """biped_comp_pose_next = the pose the next cycle has if this cycle's moments equal the last ones: the
    actual next pose differs by exactly B (M_pend - M_pend_prev) (24) and dt^2/(2 I) (M_wheel - M_wheel_prev) (6)."""
    model, cyc = setup()
    s = CStage("double", R.FB, fb_model=1)
    rng, gaits = random_run(3, n_gaits=6)
    last = (0.0, 0.0)
    n = 0
    for ddz in gaits:
        s.plan(ddz, cyc)
        for dz in ddz:
            xb, tb = rng.normal(0, 0.1), rng.normal(0, 0.05)
            pn = s.pose_next(dz, xb, tb)
            F_z = 54.0 * (model.g + dz)
            o = s.step(0.02, F_z, dz, xb, tb, rng.normal(0, 5.0), rng.normal(0, 5.0),
                       *R.allowed_ranges(model, F_z, 0.02, -0.08, 0.14))
            assert o["status"] == 0
            p1 = s.pose(xb, tb)
            _, B = R.pend_zoh(model, dz)
            dth = model.dt ** 2 / (2 * model.I_wheel) * (o["M_wheel"] - last[1])
            dx = B[0] * (o["M_pend"] - last[0]) + model.C_wheel * dth
            assert p1[0] - pn[0] == pytest.approx(dx, abs=1e-12) and p1[1] - pn[1] == pytest.approx(dth, abs=1e-13)
            last = (o["M_pend"], o["M_wheel"])
            n += 1
    assert n > 100


def test_pose_next_domain_and_ff_ignores_fb_model():
    """pose_next writes nothing for a z_pend'' outside the domain or after a failed init; fb_model outside
    {0, 1} is rejected; the FF stage and the paper's FB stage (fb_model = 0) report M_pert = F_pert = 0 and
    FF with fb_model = 1 is bit for bit FF with 0."""
    s = CStage("double", R.FB, fb_model=1)
    s.plan([0.0] * 10, [0.0] * 10)
    x = s.ffi.new("double *", -7.0)
    t = s.ffi.new("double *", -7.0)
    s.lib.biped_comp_pose_next(s.st, float("nan"), 0.0, 0.0, x, t)
    s.lib.biped_comp_pose_next(s.st, 1e12, 0.0, 0.0, x, t)
    assert x[0] == -7.0 and t[0] == -7.0
    s.lib.biped_comp_pose_next(s.st, 0.0, 0.1, 0.2, x, t)
    assert (x[0], t[0]) == (0.1, 0.2)                         # at rest: the input pose
    for bad in (2, -1):
        with pytest.raises(ValueError):
            CStage("double", R.FB, fb_model=bad)
    cfg = s.ffi.new("biped_comp_config_t *")                  # a failed init: nothing written
    s.lib.biped_comp_default_config(cfg)
    cfg.fb_model = 3
    assert s.lib.biped_comp_init(s.st, R.FB, cfg) != 0
    s.lib.biped_comp_pose_next(s.st, 0.0, 0.1, 0.2, x, t)
    assert (x[0], t[0]) == (0.1, 0.2) and x[0] == 0.1          # unchanged from before
    x[0] = -7.0
    s.lib.biped_comp_pose_next(s.st, 0.0, 0.1, 0.2, x, t)
    assert x[0] == -7.0
    rng, gaits = random_run(2, n_gaits=5)
    model, cyc = setup(fb_model=0)
    outs = []
    for fbm in (0, 1):
        st = CStage("double", R.FF, fb_model=fbm)
        o = []
        r = np.random.default_rng(4)
        for ddz in gaits:
            st.plan(ddz, cyc)
            for dz in ddz:
                F_z = 54.0 * (model.g + dz)
                o.append(st.step(0.02, F_z, dz, r.normal(0, 0.1), 0.0, r.normal(0, 5), r.normal(0, 5),
                                 *R.allowed_ranges(model, F_z, 0.02, -0.08, 0.14)))
        outs.append(o)
    assert outs[0] == outs[1]
    assert all(o["M_pert"] == 0.0 and o["F_pert"] == 0.0 for o in outs[0])


# --- the FF stage's LQR stabilizer (cfg.stab_lqr = 1, params/biped.toml [lqr]) ------------------------------
def _emitted_lqr(precision="double"):
    import re
    from verify.tests.conftest import ROOT
    text = (ROOT / "generated" / precision / "biped" / "biped_params.h").read_text()
    K = np.zeros((2, 4))
    for i in range(2):
        for j in range(4):
            m = re.search(rf"#define BIPED_LQR_K{i}{j} \(?(-?[0-9.e+-]+)\)?", text)
            K[i, j] = float(m.group(1))
    return K


def test_lqr_gains_two_roads_and_stable_on_a_periodic_gait():
    """The LQR gains: derive/biped/takenaka.py (SymPy's (24), (6) and outputs, scipy DARE) = the
    reference's (expm, its own outputs) = the emitted BIPED_LQR_K*; the default configuration carries them
    with stab_lqr = 0.  Closed loop stable on the design model and on the scenario's periodic gait (the
    pendulum's w2 varies with z_pend'': flight uncontrolled, the limiter's [0, 0] takes the state-dependent
    part; the product of the per-sample closed-loop matrices over a period has spectral radius < 1)."""
    from derive.biped import emit, params as P
    from verify.tests.conftest import ROOT
    Kd = np.array(emit.lqr_gains(P.load(ROOT / "params" / "biped.toml")))
    Kr = R.lqr_gains()
    assert np.max(np.abs(Kd - Kr)) < 1e-9 * np.max(np.abs(Kr))
    assert np.max(np.abs(_emitted_lqr() - Kr)) < 1e-7 * np.max(np.abs(Kr))
    cfg = CStage("double").cfg
    assert cfg.stab_lqr == 0 and [cfg.K_lqr[i] for i in range(8)] == list(_emitted_lqr().ravel())
    model = R.Model.from_params()
    prof = R.step_profile(R.load_params())
    Aw, Bw = R.zoh(0.0, model.dt, 1.0 / model.I_wheel)
    Phi = np.eye(4)
    for stance, ddz, *_ in prof:
        Ap, Bp = R.pend_zoh(model, ddz)
        A = np.block([[Ap, np.zeros((2, 2))], [np.zeros((2, 2)), Aw]])
        B = np.zeros((4, 2))
        B[:2, 0], B[2:, 1] = Bp, Bw
        Phi = (A - B @ Kr if stance else A) @ Phi
    rho = max(abs(np.linalg.eigvals(Phi)))
    print(f"LQR closed loop over one scenario step: spectral radius {rho:.3g}")
    assert rho < 0.9


@pytest.mark.parametrize("precision,tol", [("double", 1e-10), ("float", 1e-4)])
def test_lqr_stage_c_equals_reference(precision, tol):
    """FF stage with stab_lqr = 1: C = reference over ~4000 random cycles (gaits with flight, random ranges,
    this cycle's force bias as the look-ahead loop uses it); both stabilization moments are -K_lqr s."""
    from verify.tests.test_biped_loop import drive
    model, cyc = setup(fb_model=0, F_bias_current=1, stab_lqr=1)
    assert len(model.K_lqr) == 2
    rng, gaits = random_run(13, n_gaits=80)
    oc, orf = drive(CStage(precision, R.FF, F_bias_current=1, stab_lqr=1), R.Stage(model, R.FF), rng, gaits, cyc,
                    model)
    assert len(oc) > 2000 and all(o["status"] == 0 for o in oc)
    worst, key = compare(oc, orf)
    print(f"C ({precision}) vs reference, stab_lqr = 1: max rel diff {worst:.3g} ({key}) over {len(oc)} cycles")
    assert worst <= tol, (key, worst)
    K = np.asarray(model.K_lqr)
    o = orf[100]
    s = np.array([o["x_pend"] - o["x_target"], o["v_pend"], o["theta_wheel"], o["omega_wheel"]])
    assert np.allclose([o["M_pend_stab"], o["M_wheel_stab"]], -K @ s, rtol=1e-12, atol=1e-9)


def test_lqr_configuration_is_checked():
    """stab_lqr outside {0, 1} or a non-finite K_lqr is BIPED_ERR_ARGUMENT at init."""
    for over in ({"stab_lqr": 2}, {"stab_lqr": -1}, {"stab_lqr": 1, "K_lqr": [float("nan")] + [0.0] * 7},
                 {"K_lqr": [0.0] * 7 + [float("inf")]}):
        with pytest.raises(ValueError):
            CStage("double", R.FF, **over)
    CStage("double", R.FF, stab_lqr=1, K_lqr=[0.0] * 8)


def run_scenario_lookahead(p: dict, K_int: float) -> list[dict]:
    """The reference's run of sim_biped --lookahead [--fb-K-int K_int] (runtime_c/biped/sim_biped.c; the loop
    make firmware-run runs on the emulated MCU): R.run_two_stage's scenario with the look-ahead loop's
    configuration, FF stage with the LQR (lqr.ff_lookahead) and this cycle's force bias, FB stage with the
    internal model and the PI K_int, closed around the look-ahead loop's synthetic full model: the error
    M_full, the FF stage's moments of this cycle, the FB stage's own perturbation models on its poses k-1, k
    and the held k+1 (5 % off) and the nonlinear term."""
    base, _ = setup(fb_model=0)
    ff_model = dataclasses.replace(base, F_bias_current=1, stab_lqr=int(p["lqr"]["ff_lookahead"]))
    fb_model = dataclasses.replace(base, fb_model=1, K_int=K_int)
    s, m = p["scenario"], base
    rows, ddz_step = R.scenario_inputs(p)
    ff, fb = R.Stage(ff_model, R.FF), R.Stage(fb_model, R.FB)
    prev = (0.0, 0.0)
    out = []
    for r in rows:
        if r["i"] == 0:
            ff.plan(ddz_step, ddz_step)
            fb.plan(ddz_step, ddz_step)
        rg = R.allowed_ranges(m, r["F_z"], r["x_zmp"], s["sup_min"], s["sup_max"])
        o1 = ff.step(r["x_zmp"], r["F_z"], r["ddz"], r["x_body"], r["theta_body"], r["M_full"], r["F_full"], *rg)
        x_fin, _ = fb.pose(o1["x_body_mdfd"], o1["theta_body_mdfd"])
        dx = x_fin - r["x_body"]
        xb, thb = o1["x_body_mdfd"], o1["theta_body_mdfd"]
        xn, thn = split(m, fb.pose_next(r["ddz"], xb, thb), xb, thb)
        x_c, th_c = fb.x[0], fb.wheel[0]
        ddx = (xn - 2.0 * x_c + prev[0]) / m.dt ** 2
        ddth = (thn - 2.0 * th_c + prev[1]) / m.dt ** 2
        prev = (x_c, th_c)
        M_fb = r["M_full"] + o1["M_pend"] + o1["M_wheel"] + s["nonlinear"] * m.m_pend * m.g * dx * dx \
            + 1.05 * (m.m_pend * m.h * ddx - m.m_pend * (m.g + r["ddz"]) * x_c + m.I_wheel * ddth)
        F_fb = r["F_full"] + o1["F_pend"] + 1.05 * m.m_pend * ddx
        o2 = fb.step(r["x_zmp"], r["F_z"], r["ddz"], xb, thb, M_fb, F_fb, *rg)
        out.append(dict(r, F_min=rg[0], F_max=rg[1], M_min=rg[2], M_max=rg[3], M_full_fb=M_fb, F_full_fb=F_fb,
                        **{f"ff_{k}": v for k, v in o1.items()}, **{f"fb_{k}": v for k, v in o2.items()}))
    return out


@pytest.mark.parametrize("precision,tol", [("double", REL_DOUBLE), ("float", REL_FLOAT)])
def test_scenario_program_lookahead_equals_reference(precision, tol):
    """sim_biped --lookahead (make's build/runs/<p>/biped_scenario_lookahead.csv, the program make
    firmware-run runs on the emulated MCU) runs the look-ahead loop's configuration, FB PI included: every
    column equals the reference's closed-loop run with K_int = control.fb_K_int, relative to the column's
    scale; the PI is really used (the reference with K_int = 0 moves the FB stage's moments by more than
    1 N m) and the run stays bounded."""
    import csv
    p = R.load_params()
    K_int = float(p["control"]["fb_K_int"])
    assert K_int > 0
    rows = list(csv.DictReader(open(build_target(f"build/runs/{precision}/biped_scenario_lookahead.csv"))))
    ref = run_scenario_lookahead(p, K_int)
    assert len(rows) == len(ref) > 2000
    worst, key = 0.0, ""
    for k in rows[0]:
        c = np.array([float(r[k]) for r in rows])
        r = np.array([float(o[k]) for o in ref])
        e = float(np.abs(c - r).max() / max(1.0, np.abs(r).max()))
        worst, key = max((worst, key), (e, k))
    print(f"sim_biped --lookahead ({precision}) vs reference: max rel diff {worst:.3g} ({key})")
    assert worst <= tol, (key, worst)
    fb_M = np.array([o["fb_M_pend"] for o in ref])
    assert np.max(np.abs(fb_M - np.array([o["fb_M_pend"] for o in run_scenario_lookahead(p, 0.0)]))) > 1.0
    assert max(abs(o["fb_x_pend"]) for o in ref) < 0.1 and max(abs(o["fb_theta_wheel"]) for o in ref) < 0.1


def test_scenario_program_fb_K_int_option(tmp_path):
    """sim_biped --fb-K-int: 0 gives the look-ahead loop without the PI (FF stage bit for bit the same, FB stage
    other); a negative, non-finite or non-numeric value exits 2 with a one-line error."""
    import subprocess
    exe = build_target("build/double/sim_biped")
    out, out0 = tmp_path / "la.csv", tmp_path / "la0.csv"
    subprocess.run([str(exe), "--lookahead", "--out", str(out)], check=True)
    subprocess.run([str(exe), "--lookahead", "--fb-K-int", "0", "--out", str(out0)], check=True)
    d, d0 = (np.genfromtxt(o, delimiter=",", names=True) for o in (out, out0))
    assert np.array_equal(d["ff_M_pend"], d0["ff_M_pend"]) and not np.array_equal(d["fb_M_pend"], d0["fb_M_pend"])
    for bad in ("-1", "nan", "inf", "1x", ""):
        r = subprocess.run([str(exe), "--lookahead", "--fb-K-int", bad, "--out", str(tmp_path / "x.csv")],
                           capture_output=True, text=True)
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1 and "--fb-K-int" in r.stderr, (bad, r)
        assert not (tmp_path / "x.csv").exists()


# --- the FB stage's PI on the pendulum's offset (cfg.K_int, params/biped.toml control.fb_K_int) ----------------
@pytest.mark.parametrize("precision,tol", [("double", REL_DOUBLE), ("float", REL_FLOAT)])
def test_pendulum_integral_c_equals_reference(precision, tol):
    """FB stage (fb_model = 1) with K_int = 1 1/s (the look-ahead loop's): C = reference over ~4000 random
    cycles closed around the synthetic look-ahead full model (5 % off, nonlinear), which the stage survives
    (conditional integration: no windup against the random ranges and the flights); the integral is really
    used (M_pend_stab differs from the same run with K_int = 0 by more than 1 N m)."""
    model, cyc = setup(K_int=1.0)
    rng, gaits = random_run(13, n_gaits=80)
    (oc, orf), _ = drive_internal((CStage(precision, R.FB, fb_model=1, K_int=1.0), R.Stage(model, R.FB)), model, rng,
                                  gaits, cyc)
    assert len(oc) > 2000 and all(o["status"] == 0 for o in oc)
    assert all(abs(o["x_pend"]) < 0.5 for o in orf)
    worst, key = compare(oc, orf)
    print(f"C ({precision}) vs reference, K_int = 1: max rel diff {worst:.3g} ({key}) over {len(oc)} cycles")
    assert worst <= tol, (key, worst)
    rng, gaits = random_run(13, n_gaits=80)
    (o0,), _ = drive_internal((R.Stage(dataclasses.replace(model, K_int=0.0), R.FB),), model, rng, gaits, cyc)
    assert max(abs(a["M_pend_stab"] - b["M_pend_stab"]) for a, b in zip(orf, o0)) > 1.0


@pytest.mark.parametrize("precision,tol", [("double", 1e-10), ("float", 1e-4)])
def test_pendulum_integral_with_lqr_c_equals_reference(precision, tol):
    """K_int with stab_lqr = 1 (the same error x_pend - x_target + K_int X in both rows of K_lqr), FF stage: C =
    reference over ~4000 random cycles."""
    from verify.tests.test_biped_loop import drive
    model, cyc = setup(fb_model=0, F_bias_current=1, stab_lqr=1, K_int=1.0)
    rng, gaits = random_run(13, n_gaits=80)
    oc, orf = drive(CStage(precision, R.FF, F_bias_current=1, stab_lqr=1, K_int=1.0), R.Stage(model, R.FF), rng,
                    gaits, cyc, model)
    assert len(oc) > 2000 and all(o["status"] == 0 for o in oc)
    worst, key = compare(oc, orf)
    assert worst <= tol, (key, worst)


def test_pendulum_integral_configuration_is_checked():
    """K_int negative or not finite is BIPED_ERR_ARGUMENT at init; the default is 0 (off), and 0 is bit for bit
    the stage without it."""
    from verify.clib.biped import default_config
    assert default_config("double")["K_int"] == 0.0
    for bad in (-1.0, float("nan"), INF):
        with pytest.raises(ValueError):
            CStage("double", R.FB, fb_model=1, K_int=bad)
    model, cyc = setup()
    outs = []
    for cfg in ({}, {"K_int": 0.0}):
        rng, gaits = random_run(17, n_gaits=10)
        (o,), _ = drive_internal((CStage("double", R.FB, fb_model=1, **cfg),), model, rng, gaits, cyc)
        outs.append(o)
    assert outs[0] == outs[1]

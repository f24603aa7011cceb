"""The compensation loop in C over many running steps (stance and flight):
bounded states that return after step, pulse and periodic disturbances in
M_full; FB with a synthetic full model drives M_err to 0; the emitted C
equals the numpy reference over long random runs."""
import math

import numpy as np
import pytest

from verify.reference import biped as R
from verify.clib.biped import CStage
from verify.tests.conftest import build_target

INF = float("inf")
REL_DOUBLE = 1e-12
# Float: eps = 6e-8; the gains reach ~1e4 N m/m and the tables r(j) carry lambda_q ~ 3
# per gait, so one single-precision cycle differs from double by ~1e-6 of the signal
# scale; the loop is stable, so the difference does not grow (measured 4.4e-6 FF,
# 4.3e-6 FB, relative to each signal's largest value, over ~5000 random cycles).
REL_FLOAT = 1e-4


@pytest.fixture(scope="module", autouse=True)
def libs():
    for p in ("double", "float"):
        build_target(f"build/{p}/libbiped.so")


@pytest.fixture(scope="module")
def scenario():
    p = R.load_params()
    out = R.run_two_stage(p, make_stage=lambda mode: CStage("double", mode))
    n = len(R.step_profile(p))
    return p, out, n


def col(out, key, n=None):
    v = np.array([o[key] for o in out])
    return v.reshape(-1, n) if n else v


def test_bounded_and_within_limits(scenario):
    p, out, n = scenario
    for pre in ("ff_", "fb_"):
        for key in ("x_pend", "v_pend", "theta_wheel", "omega_wheel", "M_mdfd", "F_mdfd"):
            assert np.all(np.isfinite(col(out, pre + key)))
        assert np.abs(col(out, pre + "x_pend")).max() < 0.15
        assert np.abs(col(out, pre + "theta_wheel")).max() < 0.15
        M, F = col(out, pre + "M_mdfd"), col(out, pre + "F_total_ltd")
        assert np.all((col(out, "M_min") <= M) & (M <= col(out, "M_max")))
        assert np.all((col(out, "F_min") <= F) & (F <= col(out, "F_max")))
        flight = col(out, "stance") == 0
        assert flight.any() and np.all(M[flight] == 0.0) and np.all(F[flight] == 0.0)


@pytest.mark.parametrize("pre", ["ff_", "fb_"])
def test_returns_after_step_pulse_and_periodic(scenario, pre):
    """States sampled at each step's start: periodic before the step, a new periodic orbit
    after it, and back on that orbit some steps after the pulse."""
    p, out, n = scenario
    s = p["scenario"]
    x = col(out, pre + "x_pend", n)[:, 0]
    th = col(out, pre + "theta_wheel", n)[:, 0]
    a, b, last = s["step_at"], s["pulse_at"], s["steps"] - 1
    assert a >= 16 and b >= a + 16 and last >= b + 16
    for v in (x, th):
        kick_step = np.abs(v[a:a + 10] - v[a - 1]).max()
        kick_pulse = np.abs(v[b + 1:b + 5] - v[b - 1]).max()
        assert kick_step > 1e-3 and kick_pulse > 1e-3          # the disturbances do move the states
        # periodic bias alone: a periodic orbit
        assert abs(v[a - 1] - v[a - 2]) < 0.02 * kick_step
        # the step moves the orbit, which settles again before the pulse
        assert abs(v[b - 1] - v[b - 2]) < 0.02 * kick_step
        # after the pulse the states come back to the orbit of before the pulse
        assert abs(v[last] - v[b - 1]) < 0.05 * kick_pulse
        assert abs(v[last] - v[b - 1]) < abs(v[b + 8] - v[b - 1])


def test_stages_reduce_the_moment_bias(scenario):
    """FF then FB: the bias of the ground-reaction moment of the final gait is far below M_full's."""
    p, out, n = scenario
    last = slice(len(out) - 5 * n, len(out))
    m_full = col(out, "M_full")[last].mean()
    m_final = col(out, "M_full_fb")[last].mean()       # synthetic full model of the final gait
    assert abs(m_final) < 0.1 * abs(m_full)


def fb_run(ddz, stance, n_steps, D, kappa=0.5):
    """FB stage alone against a synthetic full model: D + one-sample-delayed perturbation + kappa m g x^2."""
    m = R.Model.from_params()
    s = CStage("double", R.FB)
    prev = 0.0
    errs = []
    for st in range(n_steps):
        assert s.plan(ddz, ddz) == 0
        for i, dz in enumerate(ddz):
            F_z = 54.0 * (m.g + dz)
            rg = R.allowed_ranges(m, F_z, 0.03, -0.08, 0.14)
            x_fin, _ = s.pose(0.0, 0.0)
            M = D(st) + prev + kappa * m.m_pend * m.g * x_fin * x_fin
            o = s.step(0.03, F_z, dz, 0.0, 0.0, M, 0.0, *rg)
            assert o["status"] == 0
            prev = o["M_pend"] + o["M_wheel"]
            errs.append(o["M_err"])
    return np.array(errs).reshape(n_steps, len(ddz))


def test_fb_drives_moment_error_to_zero_walking():
    e = fb_run([0.0] * 68, None, 30, lambda st: 10.0 if st >= 3 else 2.0)
    assert np.abs(e[3]).max() > 5.0               # the step shows up in M_err
    assert np.abs(e[-1]).max() < 1e-6             # and is driven to zero


def test_fb_integral_zeroes_mean_error_running():
    """With flight phases M_mdfd jumps between stance and flight, so M_err has a
    zero-mean transient each step; the integral drives its mean to 0."""
    p = R.load_params()
    ddz = [x[1] for x in R.step_profile(p)]
    e = fb_run(ddz, None, 40, lambda st: 10.0 if st >= 3 else 2.0)
    assert abs(e[3].mean()) > 0.05
    assert abs(e[-1].mean()) < 1e-6


def random_run(seed, n_gaits=80):
    """Random gaits (stance/flight lengths, z_pend'' amplitude) and random inputs."""
    rng = np.random.default_rng(seed)
    g = 9.81
    gaits = []
    for _ in range(n_gaits):
        n_st, n_fl = int(rng.integers(30, 70)), int(rng.integers(0, 30))
        T = (n_st + n_fl) * 0.005
        amp = rng.uniform(0.7, 1.3)
        ddz = [g * amp * (T / (n_st * 0.005)) * math.pi / 2 * math.sin(math.pi * (i + 0.5) / n_st) - g
               for i in range(n_st)] + [-g] * n_fl
        gaits.append(ddz)
    return rng, gaits


def drive(stage_c, stage_r, rng, gaits, cyc, model):
    """Feed both stages the same random inputs.  FB: M_full, F_full come from a synthetic
    full model closed around each stage (random error + its own one-sample-delayed
    perturbation + nonlinear term of its own pose), so each FB loop is the closed loop it
    is meant for (an FB stage fed an M_full that ignores its output integrates forever)."""
    M_walk, F_walk = 0.0, 0.0
    stages = (stage_c, stage_r)
    prev = [(0.0, 0.0), (0.0, 0.0)]
    outs = ([], [])
    for ddz in gaits:
        assert stage_c.plan(ddz, cyc) == 0
        stage_r.plan(ddz, cyc)
        for dz in ddz:
            # within what the ranges can absorb: larger errors with the tight ranges of
            # short stances make the limited pendulum unstabilizable (it is with infinite ranges)
            M_walk = 0.98 * M_walk + rng.normal(0, 1.0) + (10.0 if rng.random() < 0.01 else 0.0)
            F_walk = 0.95 * F_walk + rng.normal(0, 2.0)
            F_z = 54.0 * (model.g + dz)
            xz = rng.uniform(-0.05, 0.1)
            rg = R.allowed_ranges(model, F_z, xz, -0.08, 0.14) if rng.random() > 0.05 else (-INF, INF, -INF, INF)
            x_body, th_body = rng.normal(0, 0.1), rng.normal(0, 0.05)
            for j, stg in enumerate(stages):
                M_in, F_in = M_walk, F_walk
                if stage_r.mode == R.FB:
                    x_fin, _ = stg.pose(x_body, th_body)
                    M_in = M_walk + prev[j][0] + 0.5 * model.m_pend * model.g * (x_fin - x_body) ** 2
                    F_in = F_walk + prev[j][1]
                o = stg.step(xz, F_z, dz, x_body, th_body, M_in, F_in, *rg)
                prev[j] = (o["M_pend"] + o["M_wheel"], o["F_pend"])
                outs[j].append(o)
    return outs


def compare(outs_c, outs_r):
    worst = 0.0
    wkey = ""
    for key in outs_r[0]:
        if key in ("limited",):
            continue
        c = np.array([o[key] for o in outs_c], float)
        r = np.array([o[key] for o in outs_r], float)
        scale = max(1.0, np.abs(r).max())
        e = np.abs(c - r).max() / scale
        if e > worst:
            worst, wkey = e, key
    return worst, wkey


@pytest.mark.parametrize("mode", [R.FF, R.FB])
@pytest.mark.parametrize("precision,tol", [("double", REL_DOUBLE), ("float", REL_FLOAT)])
def test_c_equals_reference_long_random_runs(mode, precision, tol):
    model = R.Model.from_params()
    p = R.load_params()
    cyc = [x[1] for x in R.step_profile(p)]
    rng, gaits = random_run(100 + mode)
    outs_c, outs_r = drive(CStage(precision, mode), R.Stage(model, mode), rng, gaits, cyc, model)
    assert len(outs_c) > 2000
    assert all(o["status"] == 0 for o in outs_c)
    assert all(abs(o["x_pend"]) < 1.0 for o in outs_r)        # a bounded run, not two diverging ones
    worst, key = compare(outs_c, outs_r)
    print(f"C ({precision}) vs reference, mode {mode}: max rel diff {worst:.3g} ({key}) over {len(outs_c)} cycles")
    assert worst <= tol, (key, worst)


def test_scenario_csv_of_make_equals_reference():
    """The compiled scenario that `make` runs (sim_biped) equals the reference's run."""
    import csv
    path = build_target("build/runs/double/biped_scenario.csv")
    rows = list(csv.DictReader(open(path)))
    ref = R.run_two_stage(R.load_params())
    assert len(rows) == len(ref)
    for key in rows[0]:
        c = np.array([float(r[key]) for r in rows])
        r = np.array([float(o[key]) for o in ref])
        assert np.abs(c - r).max() <= REL_DOUBLE * max(1.0, np.abs(r).max()), key


def test_bad_inputs_are_rejected():
    s = CStage("double", R.FF)
    o = s.step(0.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1, 1, -1, 1)
    assert o["status"] != 0                        # not planned yet
    assert s.plan([0.0] * 10, [0.0] * 10) == 0
    assert s.plan([float("nan")] * 10, [0.0] * 10) != 0
    assert s.plan([0.0] * 10, [0.0] * 10) == 0
    assert s.step(0.0, 100.0, 0.0, 0.0, 0.0, float("nan"), 0.0, -1, 1, -1, 1)["status"] != 0
    assert s.step(0.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1, -1, -1, 1)["status"] != 0   # F_min > F_max
    assert s.plan([-2 * 9.81 - 30.0] * 10, [-2 * 9.81 - 30.0] * 10) != 0   # w2 < 0 all along: no lambda_q > 1


@pytest.mark.parametrize("mode", [R.FF, R.FB])
def test_runtime_configuration(mode):
    """Model constants and gains given at init (not the params/biped.toml defaults) are used:
    the C stage equals the reference built with the same values."""
    import dataclasses
    over = dict(m_pend=32.0, h=0.9, I_wheel=2.2, C_wheel=-0.2, T_conv=0.35, T_target=0.8,
                kp_wheel=150.0, kd_wheel=40.0, K_M=150.0)
    model = dataclasses.replace(R.Model.from_params(), **over)
    p = R.load_params()
    cyc = [x[1] for x in R.step_profile(p)]
    rng, gaits = random_run(7, n_gaits=20)
    outs_c, outs_r = drive(CStage("double", mode, **over), R.Stage(model, mode), rng, gaits, cyc, model)
    worst, key = compare(outs_c, outs_r)
    assert worst <= REL_DOUBLE, (key, worst)
    default_c, _ = drive(CStage("double", mode), R.Stage(model, mode), *random_run(7, n_gaits=20), cyc, model)
    assert compare(default_c, outs_r)[0] > 1e-3          # the configuration does change the result


@pytest.mark.parametrize("field,value", [("m_pend", 0.0), ("h", -1.0), ("dt", float("nan")),
                                         ("T_conv", 0.0), ("K_M", -1.0), ("C_wheel", float("inf"))])
def test_bad_configuration_is_rejected(field, value):
    with pytest.raises(ValueError):
        CStage("double", R.FF, **{field: value})


def test_exact_force_bias_keeps_F_mdfd_in_range():
    """(14) predicts F_mdfd's non-feedthrough part by last cycle's: M_full jumps (touch-down,
    lift-off, the pulse) then push F_mdfd (12) out of the range for a cycle.  With
    F_bias_current = 1 the FF stage uses this cycle's part (it knows it) and F_mdfd itself
    stays in the range, in flight exactly 0 up to rounding; C equals the reference."""
    import dataclasses
    p = R.load_params()
    paper = R.run_two_stage(p, make_stage=lambda mode: CStage("double", mode))
    exact = R.run_two_stage(p, make_stage=lambda mode: CStage("double", mode, F_bias_current=int(mode == R.FF)))

    def violation(out):
        F, lo, hi = col(out, "ff_F_mdfd"), col(out, "F_min"), col(out, "F_max")
        return np.maximum(np.maximum(F - hi, lo - F), 0.0)

    assert violation(paper).max() > 10.0                          # the paper's one-cycle prediction misses
    assert violation(exact).max() <= 1e-9 * 400
    flight = col(exact, "stance") == 0
    assert np.abs(col(exact, "ff_F_mdfd")[flight]).max() <= 1e-9
    model = dataclasses.replace(R.Model.from_params(p), F_bias_current=1)
    ref = R.run_two_stage(p, model=model)
    ff_keys = [k for k in ref[0] if k.startswith("ff_")]
    for k in ff_keys:
        assert np.abs(col(exact, k) - col(ref, k)).max() <= REL_DOUBLE * max(1.0, np.abs(col(ref, k)).max()), k

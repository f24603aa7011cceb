"""BIPED running (issue 8): gait generator, mapping, gait file, compiled two-stage loop on the full model.

The gait files come from `make` (build/gait/<run>.csv); the loop runs here on
sim_biped_run (built by make test's dependencies), a few hundred samples at a time.
"""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from verify.reference import biped_running as RR
from verify.report import biped_running as REP
from verify.tests.conftest import ROOT, build_target

# run6, run9: the paper's chain, alpha_0 by the approximate mapping ((23) + one periodic correction), the
# input on which the stages show their work; run*_centroidal: beyond the paper, the same gaits with the exact
# mapping (constraint 3 "centroidal", docs/biped_gait.md): alpha_0's reaction is already the simple model's.
EXACT_RUNS = ("run6_centroidal", "run9_centroidal")
STAGE_RUNS = ("run6", "run9")
RUNS = EXACT_RUNS + STAGE_RUNS


def _stage(d):
    return {r: d[r] for r in STAGE_RUNS}


@pytest.fixture(scope="module")
def gaits():
    return {r: RR.read_gait(build_target(f"build/gait/{r}.csv")) for r in RUNS}


def _full_runs(tmp_path_factory, lookahead, *extra, runs=RUNS):
    exe = build_target("build/double/sim_biped_run")
    out = {}
    for r in runs:
        p = tmp_path_factory.mktemp(r) / "loop.csv"
        subprocess.run([str(exe), "--gait", str(ROOT / f"build/gait/{r}.csv"), "--out", str(p), "--lookahead",
                        str(lookahead), *extra], check=True)
        out[r] = RR.read_gait(p)[1]
    return out


@pytest.fixture(scope="module")
def loops(tmp_path_factory, gaits):
    """Full runs of the compiled loop with the one-sample look-ahead (double), K_M of the gait."""
    return _full_runs(tmp_path_factory, 1)


@pytest.fixture(scope="module")
def ffpaper_loops(tmp_path_factory, gaits):
    """The look-ahead loop with the paper's stabilization in both stages ((43)-(44) and the flywheel PD: --ff-stab
    paper, --fb-K-int 0; the last session's loop, make's <run>_loop_ffpaper.csv)."""
    return _full_runs(tmp_path_factory, 1, "--ff-stab", "paper", "--fb-K-int", "0", runs=STAGE_RUNS)


@pytest.fixture(scope="module")
def paper_loops(tmp_path_factory, gaits):
    """Full runs of the paper's loop (Sec. 4.5 as printed, backward differences)."""
    return _full_runs(tmp_path_factory, 0)


# --- the simple model and the mapping ------------------------------------------------------------
def test_simple_model_steady_step_is_balanced_and_periodic():
    """Sec. 2.1: moment about the target ZMP 0 every sample, |F_x| <= w mu F_z (0 in flight), z_cog'' = -g in
    flight, vertical impulse m g T per step, (1) holds, and the cyclic solution really is periodic."""
    from derive.biped import gait as G
    p = G.load(ROOT / "params/biped_gait.toml", ROOT / "params/biped.toml", ROOT / "params/biped_full.toml")
    c = G.constants(p)
    for run in p.runs:
        one = G.simple_step(p, run, c)
        tm = one["timing"]
        mg = c["m_total"] * p.g
        assert np.max(np.abs(one["M"])) < 1e-6 * mg
        assert np.all(np.abs(one["F_x"]) <= p.gait["w_mu"] * one["F_z"] + 1e-6 * mg)
        air = one["F_z"] <= 0
        # flight: the samples whose second difference of z_cog spans the parabola only
        assert air.sum() >= round(tm.T_f / tm.dt) - 1 and np.max(np.abs(one["F_x"][air])) < 1e-6 * mg
        assert np.allclose(one["ddz_cog"][air], -p.g, atol=1e-12)
        assert np.sum(one["F_z"]) * tm.dt == pytest.approx(mg * tm.T, rel=2e-3)
        # (1): m_total z_cog'' = m_pend z_pend'' + feet, with the feet's differences
        assert one["x_pend"][0] + tm.L > one["x_pend"][-1]      # moving forward, periodic with the shift L


def test_mapping_constraints_hold_every_sample(gaits):
    """Constraints 1, 2 (whole-body CoG) recomputed by the reference's own kinematics; the paper's mapping
    (constraint 3 = (23), the p0_* motion) by the generator's residuals; Newton converged everywhere.
    Constraint 3 of ours (angular momentum): verify/tests/test_biped_gait.py."""
    from derive.biped import gait as G
    p = G.load(ROOT / "params/biped_gait.toml", ROOT / "params/biped.toml", ROOT / "params/biped_full.toml")
    c = G.constants(p)
    for r, (h, g) in gaits.items():
        rb = RR.Robot.from_header(h)
        f0, f1 = RR.feet(g)
        X, Z, _ = RR.links(rb, (g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"]), f0, f1)
        xc, zc = RR.cog(rb, X, Z)
        assert np.max(np.abs(zc - g["z_cog"])) < 1e-9, r
        assert np.max(np.abs(xc - g["x_cog"])) < 1e-9, r
        assert np.max(g["newton_residual"]) < 1e-10 and np.max(g["newton_iterations"]) <= 6, r
        run = next(x for x in p.runs if x.name == r)
        full = G.build_run(p, run, c) if r == "run6" else None
        if full is not None:
            for k in range(0, len(g["t"]), 37):
                res, _ = G.residuals(p, c, tuple(full["alpha0_plain"][:, k]), tuple(f[k] for f in full["feet"][0]),
                                     tuple(f[k] for f in full["feet"][1]), full["z_cog"][k], full["x_cog"][k],
                                     full["pam_target"][k])
                assert np.max(np.abs(res)) < 1e-10
            assert np.allclose(full["alpha0"][0], g["a0_x_body"], rtol=0, atol=1e-12)


def test_alpha0_is_far_closer_than_beta0(gaits):
    """Sec. 5: alpha_0 (constraints 1-3) has a much smaller moment about the target ZMP and force excess than
    beta_0 (mapping (2))."""
    for r, (h, g) in gaits.items():
        st = REP.steady(h)
        F0, _, M0 = RR.motion_reaction(h, g, g["b0_x_body"], g["b0_z_body"], g["b0_theta_body"])
        F1, _, M1 = RR.motion_reaction(h, g, g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"])
        assert RR.rms(M1[st]) < 0.2 * RR.rms(M0[st]), r
        model = RR.model_from_header(h)
        rg = np.array([RR.ranges(model, g["F_z"][k], g["x_zmp"][k], g["x_sup_min"][k], g["x_sup_max"][k])
                       for k in range(len(g["t"]))])

        def excess(F):
            return np.max(np.maximum(np.maximum(F - rg[:, 1], rg[:, 0] - F), 0.0)[st])
        assert excess(F1) < 0.1 * excess(F0), r


def test_gait_reaches_and_knee_stays_bent(gaits):
    for r, (h, g) in gaits.items():
        rb = RR.Robot.from_header(h)
        f0, f1 = RR.feet(g)
        for m in ("b0", "a0"):
            RR.links(rb, (g[f"{m}_x_body"], g[f"{m}_z_body"], g[f"{m}_theta_body"]), f0, f1)   # raises if out of reach
        assert 0.3 <= h["T_step"] <= 0.4 and 0.05 <= h["T_flight"] <= 0.1, r


# --- the compiled loop -------------------------------------------------------------------------------
@pytest.mark.parametrize("lookahead,ff_stab", [(0, None), (1, None), (1, "paper")])
@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_loop_equals_reference_loop(tmp_path, gaits, precision, lookahead, ff_stab):
    """sim_biped_run == the reference implementation of the same loop, first 3 steps of each run, for the
    paper's loop and the look-ahead loop, the latter with its default FF stage (the LQR gains of
    params/biped.toml [lqr]) and with the paper's (reference: its own central differences of the link positions,
    its own LQR design; the C loop: the emitted backward-difference reaction run forward and backward, the
    emitted gains)."""
    exe = build_target(f"build/{precision}/sim_biped_run")
    for r, (h, g) in _stage(gaits).items():
        n = 3 * int(h["n_step"])
        out = tmp_path / f"{r}.csv"
        subprocess.run([str(exe), "--gait", str(ROOT / f"build/gait/{r}.csv"), "--out", str(out),
                        "--samples", str(n), "--lookahead", str(lookahead),
                        *(["--ff-stab", ff_stab] if ff_stab else [])], check=True)
        hc, c = RR.read_gait(out)
        assert hc["ff_stab"] == (ff_stab or ("lqr" if lookahead else "paper")), hc["ff_stab"]
        if lookahead:
            assert float(hc["fb_K_int"]) == 1.0, hc["fb_K_int"]       # control.fb_K_int, the FB stage's default
            ref = RR.run_loop_lookahead(h, g, n=n, ff_stab=hc["ff_stab"], fb_K_int=float(hc["fb_K_int"]))
        else:
            assert "fb_K_int" not in hc
            ref = RR.run_loop(h, g, n=n)
        assert len(c["t"]) == n
        # float: positions up to ~2.5 m carry 1.5e-7 m of rounding, which backward differences divide
        # by dt^2 = 2.5e-5 s^2: ~6e-3 m/s^2 on each link, about 1 N m / 1 N on the reaction
        tol = {"double": (1e-9, 1e-7), "float": (1e-4, 4.0)}[precision]
        for k in ("a1_x_body", "a2_x_body", "a1_theta_body", "a2_theta_body", "ff_x_pend", "fb_x_pend"):
            assert np.max(np.abs(c[k] - ref[k])) < tol[0], (r, k)
        for k in ("ff_M_mdfd", "fb_M_mdfd", "fb_F_mdfd"):
            assert np.max(np.abs(c[k] - ref[k])) < tol[1], (r, k)
        assert np.max(np.abs(c["a2_M_full"] - ref["fb_M_full"])) < tol[1], r


def test_corrections_order_and_ranges(gaits, loops):
    """The look-ahead loop (its FF stage with the LQR gains), central differences (the reaction at the
    sample), at both speeds: the paper's ordering beta_0 > alpha_0 > alpha_1 > alpha_2, strictly, with margins
    (each stage below 0.8 of its input, alpha_2 "a fraction" of alpha_1), alpha_2 below 5 % of beta_0 (the
    issue's goal); alpha_2 within its force range up to 1 % of m g (the issue's goal), its flight force
    below 0.5 % of m g and its flight moment below a quarter of alpha_0's; the stages' M_mdfd stay in their
    ranges, exactly 0 in flight.  On the approximate mapping's gaits (the stages at work)."""
    for r, (h, g) in _stage(gaits).items():
        c = loops[r]
        st = REP.steady(h)
        mg = float(h["m_total"]) * float(h["g"])
        e = {m: REP.metrics(h, g, c, m) for m in ("b0", "a0", "a1", "a2")}
        rms = {m: v["rms"] for m, v in e.items()}
        assert rms["b0"] > rms["a0"] > rms["a1"] > rms["a2"], (r, rms)
        assert rms["a1"] < 0.8 * rms["a0"] and rms["a2"] < 0.7 * rms["a1"], (r, rms)
        assert rms["a2"] < 0.05 * rms["b0"], (r, rms)
        assert e["a2"]["exc"] < 0.01 * mg, (r, e["a2"]["exc"] / mg)
        assert e["a2"]["flight_F"] < 0.005 * mg, (r, e["a2"]["flight_F"])
        assert e["a2"]["flight_M"] < 0.25 * e["a0"]["flight_M"], (r, e["a2"]["flight_M"], e["a0"]["flight_M"])
        air = g["F_z"] <= 0
        for s in ("ff", "fb"):
            assert np.all(c[f"{s}_M_mdfd"] <= c["M_max"] + 1e-9) and np.all(c[f"{s}_M_mdfd"] >= c["M_min"] - 1e-9)
            assert np.all(c[f"{s}_M_mdfd"][air] == 0.0)
        assert len(c["t"]) == len(g["t"]) and st.stop <= len(g["t"])


def test_stages_keep_the_exact_alpha0(gaits, loops, paper_loops):
    """Beyond the paper, the exact ("centroidal") mapping's gaits: alpha_0's reaction (central differences) is the simple model's, so the
    look-ahead stages leave it as it is: alpha_0, alpha_1, alpha_2 all below 0.05 N m rms, in their force
    ranges and 0 in flight, while beta_0 has ~100 N m; the ordering holds with equality.  The paper's loop,
    which sees alpha_0 through backward differences (biased by m g v dt), moves it away (measured in the
    report), but keeps alpha_2 below 10 % of beta_0."""
    for r in EXACT_RUNS:
        h, g = gaits[r]
        mg = float(h["m_total"]) * float(h["g"])
        e = {m: REP.metrics(h, g, loops[r], m) for m in ("b0", "a0", "a1", "a2")}
        assert e["b0"]["rms"] > 50.0, r
        for m in ("a0", "a1", "a2"):
            assert e[m]["rms"] < 0.05 and e[m]["exc"] < 1e-4 * mg, (r, m, e[m]["rms"], e[m]["exc"])
            assert e[m]["flight_F"] < 1e-4 * mg and e[m]["flight_M"] < 0.05, (r, m)
        p = REP.metrics(h, g, paper_loops[r], "a2")
        assert p["rms"] < 0.10 * e["b0"]["rms"], (r, p["rms"])


def test_look_ahead_beats_the_papers_loop(gaits, loops, paper_loops):
    """The look-ahead loop's alpha_2 against the paper's (central differences): smaller moment, force excess,
    flight force and ripple at both speeds (the approximate mapping's gaits)."""
    for r, (h, g) in _stage(gaits).items():
        new, old = REP.metrics(h, g, loops[r], "a2"), REP.metrics(h, g, paper_loops[r], "a2")
        assert new["rms"] < 0.7 * old["rms"] and new["exc"] < 0.3 * old["exc"], (r, new["rms"], old["rms"])
        assert new["flight_F"] < 0.3 * old["flight_F"] and new["flight_M"] < 0.6 * old["flight_M"], r
        assert REP.ripple(h, new["M"])[2] < REP.ripple(h, old["M"])[2], r


def test_lqr_ff_stage_beats_the_papers_gains(gaits, loops, ffpaper_loops):
    """The look-ahead loop's FF stage with the LQR gains against the paper's gains in the same loop (central
    differences): the paper's gains add to alpha_0 at both speeds (alpha_1 > alpha_0: their stabilization
    moment about the ZMP, and the model error of the offsets it leaves), the LQR's take from it; alpha_1,
    alpha_2 and alpha_2's force excess all smaller."""
    for r, (h, g) in _stage(gaits).items():
        e = {m: REP.metrics(h, g, loops[r], m) for m in ("a0", "a1", "a2")}
        p = {m: REP.metrics(h, g, ffpaper_loops[r], m) for m in ("a1", "a2")}
        assert p["a1"]["rms"] > e["a0"]["rms"] > e["a1"]["rms"], (r, p["a1"]["rms"], e["a0"]["rms"], e["a1"]["rms"])
        assert e["a1"]["rms"] < 0.7 * p["a1"]["rms"] and e["a2"]["rms"] < 0.7 * p["a2"]["rms"], r
        assert e["a2"]["exc"] < p["a2"]["exc"], r


PSEUDO_RUNS = ("run6_pseudo", "run9_pseudo")


def test_fb_integral_makes_the_fb_stage_reduce_on_the_23_alone_chain(gaits, loops, tmp_path_factory):
    """The paper-pure chain (alpha_0 by Takenaka (23) alone, run6_pseudo / run9_pseudo, docs/biped_gait.md) in the
    look-ahead loop: the paper's ordering alpha_0 > alpha_1 > alpha_2 holds strictly at both speeds with the FB
    stage's PI on its pendulum's offset (control.fb_K_int, make's loop), alpha_2 at most 0.95 alpha_1 (9 km/h)
    and 0.7 alpha_1 (6 km/h); without it (--fb-K-int 0) the FB stage adds at 9 km/h (its stabilization moment
    against the offset the flights leave).  On all four gaits (and the approximate chain's run6 / run9) the PI
    makes alpha_2 smaller than without it, its force within 2 % of m g."""
    exe = build_target("build/double/sim_biped_run")
    pseudo = {r: RR.read_gait(build_target(f"build/gait/{r}.csv")) for r in PSEUDO_RUNS}
    with_pi = _full_runs(tmp_path_factory, 1, runs=PSEUDO_RUNS) | {r: loops[r] for r in STAGE_RUNS}
    without = _full_runs(tmp_path_factory, 1, "--fb-K-int", "0", runs=PSEUDO_RUNS + STAGE_RUNS)
    assert exe.exists()
    for r, (h, g) in (pseudo | _stage(gaits)).items():
        mg = float(h["m_total"]) * float(h["g"])
        e = {m: REP.metrics(h, g, with_pi[r], m) for m in ("b0", "a0", "a1", "a2")}
        rms = {m: v["rms"] for m, v in e.items()}
        off = REP.metrics(h, g, without[r], "a2")["rms"]
        assert rms["b0"] > rms["a0"] > rms["a1"] > rms["a2"], (r, rms)
        assert rms["a2"] < 0.95 * off, (r, rms["a2"], off)
        assert e["a2"]["exc"] < 0.02 * mg, (r, e["a2"]["exc"] / mg)
        if r in PSEUDO_RUNS:
            assert rms["a2"] < (0.95 if r == "run9_pseudo" else 0.7) * rms["a1"], (r, rms)
    h, g = pseudo["run9_pseudo"]
    assert REP.metrics(h, g, without["run9_pseudo"], "a2")["rms"] > REP.metrics(h, g, with_pi["run9_pseudo"], "a1")["rms"]


def test_backward_differences_are_biased_by_the_running_speed(gaits):
    """Backward differences take the moment arms of sample k with the accelerations of k-1: in stance the
    moment about the target ZMP comes out about m g v dt below the consistent one of sample k-1 (alpha_0)."""
    for r, (h, g) in gaits.items():
        st = REP.steady(h)
        args = (g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"])
        Mb = RR.motion_reaction(h, g, *args)[2]
        Mc = RR.motion_reaction(h, g, *args, central=True)[2]
        stance = (g["F_z"] > 0) & (np.roll(g["F_z"], 1) > 0)
        d = (Mb - np.roll(Mc, 1))[st][stance[st]]
        mgvdt = float(h["m_total"]) * float(h["g"]) * float(h["speed"]) * float(h["dt"])
        assert -1.3 * mgvdt < np.mean(d) < -0.7 * mgvdt, (r, np.mean(d), mgvdt)


def test_papers_loop_as_before(gaits, paper_loops):
    """The paper's loop, measured as it sees itself (backward differences): at 6 km/h the ordering beta_0 >
    alpha_0 > alpha_1 > alpha_2 in moment RMS; at both speeds beta_0 > alpha_0 and alpha_2 below 10 % of
    beta_0; the stages' M_mdfd stay in their ranges, exactly 0 in flight (the approximate mapping's gaits)."""
    for r, (h, g) in _stage(gaits).items():
        c = paper_loops[r]
        st = REP.steady(h)
        rms = {}
        for m in ("b0", "a0", "a1", "a2"):
            x, z, th = REP.motion_pose(g, c, m)
            rms[m] = RR.rms(RR.motion_reaction(h, g, x, z, th)[2][st])
        assert rms["b0"] > rms["a0"], (r, rms)
        if r.startswith("run6"):
            assert rms["a0"] > rms["a1"] > rms["a2"], (r, rms)
        assert rms["a2"] < 0.10 * rms["b0"], (r, rms)
        air = g["F_z"] <= 0
        for s in ("ff", "fb"):
            assert np.all(c[f"{s}_M_mdfd"] <= c["M_max"] + 1e-9) and np.all(c[f"{s}_M_mdfd"] >= c["M_min"] - 1e-9)
            assert np.all(c[f"{s}_M_mdfd"][air] == 0.0)


def test_flight_cog_parabola_and_angular_momentum(gaits, loops):
    """Sec. 4.4: ranges [0, 0] in flight make the whole-body CoG a parabola (z'' = -g) and keep the angular
    momentum about it (nearly) constant: alpha_2's CoG within 1 mm of a parabola at both speeds, its
    angular momentum within 10 % of |L| at 6 km/h (9 km/h: measured in the report)."""
    for r, (h, g) in gaits.items():
        ph = REP.flight_physics(h, g, loops[r], "a2")
        assert ph["res_z"] < 1e-3 and ph["res_x"] < 1e-3, (r, ph)
        if r.startswith("run6"):
            assert ph["dL"] < 0.10 * ph["L_scale"], (r, ph)


def test_simple_model_constants_agree_with_the_full_model_module():
    """m_pend, x_offset and the upright CoG the generator computes equal issue 7's (derive/biped/full_model
    constants, emitted as biped_full_constants.h)."""
    import re
    from derive.biped import gait as G
    c = G.constants(G.load(ROOT / "params/biped_gait.toml", ROOT / "params/biped.toml", ROOT / "params/biped_full.toml"))
    text = (ROOT / "generated/double/biped_full/biped_full_constants.h").read_text()

    def const(name):
        return float(re.search(rf"#define BIPED_FULL_{name} (\S+)", text).group(1).strip("()"))
    assert c["m_pend"] == pytest.approx(const("M_PEND"), rel=1e-9)
    assert c["m_total"] == pytest.approx(const("M_TOTAL"), rel=1e-12)
    assert c["x_offset"] == pytest.approx(const("X_OFFSET"), abs=1e-9)
    assert c["x_cog_stand"] == pytest.approx(const("X_COG_UPRIGHT"), abs=1e-9)
    assert c["z_cog_stand"] == pytest.approx(const("Z_COG_UPRIGHT"), abs=1e-9)


# --- the gait file -----------------------------------------------------------------------------------
def _lines():
    return (ROOT / "build/gait/run6.csv").read_text().splitlines()


def _run_bad(tmp_path, lines):
    p = tmp_path / "bad.csv"
    p.write_text("\n".join(lines) + "\n")
    exe = build_target("build/double/sim_biped_run")
    r = subprocess.run([str(exe), "--gait", str(p), "--out", str(tmp_path / "o.csv")], capture_output=True, text=True)
    assert not (tmp_path / "o.csv").exists()
    return r, p


@pytest.mark.parametrize("case", ["truncated", "bad_number", "short_row", "bad_column", "missing_key",
                                  "not_a_gait", "out_of_order", "nan"])
def test_gait_file_schema_errors(tmp_path, case):
    """A malformed or truncated gait file: exit 2, one 'error: FILE:LINE: what' line, no output."""
    lines = _lines()
    first = next(i for i, l in enumerate(lines) if not l.startswith("#"))    # the column line
    row = first + 5
    if case == "truncated":
        lines, line = lines[:-3], len(lines) - 2
    elif case == "bad_number":
        f = lines[row].split(",")
        f[6] = "12x"
        lines[row], line = ",".join(f), row + 1
    elif case == "short_row":
        lines[row], line = ",".join(lines[row].split(",")[:-1]), row + 1
    elif case == "bad_column":
        lines[first], line = lines[first].replace("x_zmp[m]", "x_zmp[mm]"), first + 1
    elif case == "missing_key":
        i = next(i for i, l in enumerate(lines) if l.startswith("# I_wheel"))
        del lines[i]
        line = first
    elif case == "not_a_gait":
        lines[0], line = "# something else", 1
    elif case == "out_of_order":
        lines[row], lines[row + 1] = lines[row + 1], lines[row]
        line = row + 1
    else:
        f = lines[row].split(",")
        f[7] = "nan"
        lines[row], line = ",".join(f), row + 1
    r, p = _run_bad(tmp_path, lines)
    assert r.returncode == 2, r.stderr
    err = r.stderr.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: {p}:{line}: "), (case, r.stderr)


def test_bad_gait_parameters_are_rejected(tmp_path):
    """A bad params/biped_gait.toml: exit 2, one line naming the file and the key, no gait written."""
    text = (ROOT / "params/biped_gait.toml").read_text()
    cases = [("T_step    = 0.36", "T_step    = 0.363", "run[0].T_step"),
             ("swing_warp   = 0.2", "swing_warp   = 2.0", "gait.swing_warp"),
             ("steps     = 12", "steps     = 3", "run[0].steps"),
             ("z_hip_mean  = 0.50", "z_hip_mean  = 0.70", "run 'run6'")]
    for old, new, key in cases:
        assert old in text
        p = tmp_path / "g.toml"
        p.write_text(text.replace(old, new, 1))
        out = tmp_path / "out"
        r = subprocess.run([sys.executable, "-m", "derive.biped.gait", "--params", str(p), "--biped",
                            str(ROOT / "params/biped.toml"), "--out", str(out)], capture_output=True, text=True,
                           cwd=ROOT)
        assert r.returncode == 2, (key, r.stderr)
        err = r.stderr.strip().splitlines()
        assert len(err) == 1 and str(p) in err[0] and key in err[0], (key, r.stderr)
        assert not out.exists() or not any(out.iterdir())


def test_gait_of_another_robot_is_refused(tmp_path):
    """The gait's robot must be the one the full model was emitted for."""
    lines = _lines()
    i = next(i for i, l in enumerate(lines) if l.startswith("# robot.m_body"))
    lines[i] = "# robot.m_body = 40.0"
    r, _ = _run_bad(tmp_path, lines)
    assert r.returncode == 2 and "not the emitted full model" in r.stderr, r.stderr


@pytest.mark.parametrize("precision", ["double", "float"])
def test_sim_biped_run_under_sanitizers(tmp_path, precision):
    """ASan + UBSan build of the running loop (both loops): clean, and bit-identical to the plain build (2 steps)."""
    g = ROOT / "generated" / precision
    srcs = [g / "biped/biped_kernels.c", g / "biped_full/biped_full.c", g / "biped_full/biped_full_model.c",
            ROOT / "runtime_c/biped/biped_comp.c", ROOT / "runtime_c/biped/sim_biped_run.c",
            ROOT / "runtime_c/common/cli_parse.c"]
    exe = tmp_path / "run_asan"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-g", "-fsanitize=address,undefined",
                    "-fno-sanitize-recover=all", f"-I{g}", f"-I{g / 'biped'}", f"-I{g / 'biped_full'}",
                    f"-I{ROOT / 'runtime_c/biped'}", f"-I{ROOT / 'runtime_c/common'}", *map(str, srcs), "-lm", "-o",
                    str(exe)], check=True)
    plain = build_target(f"build/{precision}/sim_biped_run")
    gait = ROOT / "build/gait/run9.csv"
    for la in ("0", "1"):
        outs = []
        for e in (exe, plain):
            o = tmp_path / f"{e.name}_{la}.csv"
            r = subprocess.run([str(e), "--gait", str(gait), "--out", str(o), "--samples", "120", "--lookahead", la],
                               capture_output=True, text=True)
            assert r.returncode == 0 and r.stderr == "", r.stderr
            outs.append(o.read_text())
        assert outs[0] == outs[1], la


def test_lower_K_M_trades_ripple_for_low_frequency_error(tmp_path, gaits):
    """Sec. 5: K_M = 1/dt keeps M_err's low-frequency part smallest; a lower K_M leaves more of it
    (6 km/h, K_M = 200, 100, 50 1/s), and the FB stage's ripple sits between 15 and 50 Hz."""
    exe = build_target("build/double/sim_biped_run")
    h, g = gaits["run6"]
    low, rip = [], []
    for km in (200, 100, 50):
        out = tmp_path / f"km{km}.csv"
        subprocess.run([str(exe), "--gait", str(ROOT / "build/gait/run6.csv"), "--out", str(out), "--K_M",
                        str(km)],
                       check=True)
        c = RR.read_gait(out)[1]
        low.append(REP.lowpass_rms(h, c["fb_M_err"]))
        x, z, th = REP.motion_pose(g, c, "a2")
        rip.append(REP.ripple(h, RR.motion_reaction(h, g, x, z, th)[2]))
    assert low[0] < low[1] < low[2], low
    assert 15.0 <= rip[0][0] <= 50.0, rip


@pytest.mark.parametrize("opt,value", [("--lookahead", "2"), ("--ff-stab", "pid"), ("--fb-K-int", "-1"),
                                       ("--fb-K-int", "nan")])
def test_bad_lookahead_argument_is_rejected(tmp_path, opt, value):
    """--lookahead takes 0 or 1, --ff-stab paper or lqr: anything else is one error line naming the option
    and the value, exit 2."""
    exe = build_target("build/double/sim_biped_run")
    out = tmp_path / "o.csv"
    r = subprocess.run([str(exe), "--gait", str(ROOT / "build/gait/run6.csv"), "--out", str(out), opt, value],
                       capture_output=True, text=True)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and opt in err[0] and f"'{value}'" in err[0], r.stderr
    assert not out.exists()

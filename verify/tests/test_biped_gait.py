"""BIPED running gait (issue 8, gait side): the generator's model is issue 7's full model, the gait header's
constants are the generated ones, and the mapping's constraints hold on the gait file.

The gait files come from `make` (build/gait/<run>.csv).  Constraint checks recompute everything from the
file's poses with the independent reference kinematics (verify/reference/biped_running.py, no derive/).
"""
from __future__ import annotations

import re

import numpy as np
import pytest

from verify.reference import biped_running as RR
from verify.tests.conftest import ROOT, build_target

RUNS = ("run6_centroidal", "run9_centroidal")     # constraint 3 "centroidal" (beyond the paper)


@pytest.fixture(scope="module")
def gaits():
    return {r: RR.read_gait(build_target(f"build/gait/{r}.csv")) for r in RUNS}


def _define(path, name):
    text = (ROOT / path).read_text()
    return float(re.search(rf"#define {name} (\S+)", text).group(1).strip("()"))


def test_gait_header_constants_are_the_generated_full_model_constants(gaits):
    """One set of simple-model constants (Takenaka Sec. 2.1), derived once from the full model: the gait
    header's m_pend, I_wheel, C_wheel (and Z_wheel, h_upright) are biped_full_constants.h's and
    biped_params.h's; only h differs by name and meaning: the run's mean pendulum height."""
    full = "generated/double/biped_full/biped_full_constants.h"
    simple = "generated/double/biped/biped_params.h"
    for r, (h, g) in gaits.items():
        assert h["m_pend"] == pytest.approx(_define(full, "BIPED_FULL_M_PEND"), rel=1e-12), r
        assert h["m_total"] == pytest.approx(_define(full, "BIPED_FULL_M_TOTAL"), rel=1e-12), r
        for key, name in (("I_wheel", "I_WHEEL"), ("C_wheel", "C_WHEEL"), ("Z_wheel", "Z_WHEEL"), ("h_upright", "H_PEND")):
            assert h[key] == pytest.approx(_define(full, f"BIPED_FULL_{name}"), rel=1e-9), (r, key)
        for key, name in (("I_wheel", "BIPED_I_WHEEL"), ("C_wheel", "BIPED_C_WHEEL"), ("m_pend", "BIPED_M_PEND")):
            assert h[key] == pytest.approx(_define(simple, name), rel=1e-9), (r, key)
        # h of the gait: the mean height of the pendulum mass over the run (the simple model's own column)
        assert h["h"] == pytest.approx(float(np.mean(g["z_pend_smpl"])), rel=1e-12), r
        assert h["h"] < h["h_upright"] - 0.1, r


def test_gait_robot_is_the_full_model_description(gaits):
    """The robot.* header keys (what the reference rebuilds the robot from) are params/biped_full.toml's,
    and the reference's kinematics of the upright reference pose gives the full model's upright CoG."""
    from derive.mechanics.description import load
    d = load(ROOT / "params/biped_full.toml", check_regular=False)
    h, _ = gaits["run6_centroidal"]
    assert h["robot.m_body"] == d.body("torso").mass and h["robot.l_thigh"] == d.body("thigh_0").length
    assert h["robot.sole"] == -d.body("foot_0").points["sole"][1]
    rb = RR.Robot.from_header(h)
    zb = h["robot.z_stand"]
    X, Z, _ = RR.links(rb, (np.array([0.0]), np.array([zb]), np.array([0.0])),
                       (np.array([0.0]), np.array([rb.sole]), np.array([0.0])),
                       (np.array([0.0]), np.array([rb.sole]), np.array([0.0])))
    xc, zc = RR.cog(rb, X, Z)
    assert xc[0] == pytest.approx(_define("generated/double/biped_full/biped_full_constants.h",
                                          "BIPED_FULL_X_COG_UPRIGHT"), abs=1e-12)
    assert zc[0] == pytest.approx(_define("generated/double/biped_full/biped_full_constants.h",
                                          "BIPED_FULL_Z_COG_UPRIGHT"), abs=1e-12)


def test_gait_kinematics_is_the_full_model():
    """derive/biped/gait_kinematics.py evaluates full_model's expressions: the same q, CoG, link CoMs and
    (23) as full_model.FullModel at random poses, vectorized."""
    from derive.biped import full_model as fm
    from derive.biped.gait_kinematics import gait_model
    M = gait_model()
    F = fm.full_model()
    rng = np.random.default_rng(3)
    n = 5
    body = (rng.uniform(-0.1, 0.1, n), rng.uniform(0.55, 0.62, n), rng.uniform(-0.3, 0.3, n))
    f0 = (rng.uniform(-0.2, 0.0, n), rng.uniform(0.07, 0.1, n), rng.uniform(-0.2, 0.2, n))
    f1 = (rng.uniform(0.0, 0.2, n), rng.uniform(0.07, 0.2, n), rng.uniform(-0.2, 0.2, n))
    ln = M.links(body, f0, f1)
    pam = M.pseudo_angular_momentum(ln.q)
    for k in range(n):
        q, st = F.pose([b[k] for b in body], [f[k] for f in f0], [f[k] for f in f1])
        assert st == (fm.IK_OK, fm.IK_OK)
        assert np.allclose(ln.q[:, k], q, atol=1e-13)
        assert np.allclose([ln.xc[k], ln.zc[k]], F.cog(q), atol=1e-13)
        assert np.allclose(np.stack([ln.x[:, k], ln.z[:, k]], 1), F.link_coms(q), atol=1e-13)
        assert np.allclose(ln.th[:, k], F.link_pitch(q), atol=1e-13)
        assert pam[k] == pytest.approx(F.pseudo_angular_momentum(q), abs=1e-13)


def _centroidal_am(rb, X, Z, T, dt):
    """Discrete angular momentum about the CoG between consecutive samples (written here from the
    definition: sum m (rz_k rx_k+1 - rx_k rz_k+1) / dt + I (th_k+1 - th_k) / dt)."""
    m = np.asarray(rb.masses, float)[:, None] if X.ndim == 2 else np.asarray(rb.masses, float)
    xc, zc = (m * X).sum(0) / m.sum(), (m * Z).sum(0) / m.sum()
    rx, rz = X - xc, Z - zc
    I = np.asarray(rb.inertias, float)[:, None]
    return ((m * (rz[:, :-1] * rx[:, 1:] - rx[:, :-1] * rz[:, 1:])).sum(0) + (I * (T[:, 1:] - T[:, :-1])).sum(0)) / dt


def test_mapping_constraint3_angular_momentum_every_sample(gaits):
    """Constraint 3 "centroidal" (ours, beyond the paper; derive/biped/gait.py map_alpha0_am): alpha_0's discrete angular momentum about its
    CoG is the simple model's plus one constant, between every two samples of the run (across the steps);
    recomputed from the file's poses by the reference kinematics, the simple model from its own columns
    (pendulum, foot masses at the ankles, flywheel)."""
    for r, (h, g) in gaits.items():
        assert h["constraint3_am"] == 1.0, r
        rb = RR.Robot.from_header(h)
        f0, f1 = RR.feet(g)
        dt = h["dt"]
        X, Z, T = RR.links(rb, (g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"]), f0, f1)
        H_full = _centroidal_am(rb, X, Z, T, dt)
        m_f = 0.5 * (h["m_total"] - h["m_pend"])
        Xs = np.stack([g["x_pend_smpl"], f0[0], f1[0]])
        Zs = np.stack([g["z_pend_smpl"], f0[1], f1[1]])
        ms = np.array([h["m_pend"], m_f, m_f])
        xc, zc = (ms[:, None] * Xs).sum(0) / h["m_total"], (ms[:, None] * Zs).sum(0) / h["m_total"]
        assert np.max(np.abs(xc - g["x_cog"])) < 1e-12 and np.max(np.abs(zc - g["z_cog"])) < 1e-12, r
        rx, rz = Xs - xc, Zs - zc
        H_s = ((ms[:, None] * (rz[:, :-1] * rx[:, 1:] - rx[:, :-1] * rz[:, 1:])).sum(0)
               + h["I_wheel"] * np.diff(g["theta_wheel_smpl"])) / dt
        d = H_full - H_s
        assert np.max(np.abs(d - h["am_offset"])) < 1e-8, (r, np.max(np.abs(d - h["am_offset"])))
        assert np.max(np.abs(H_full)) > 1.0, r                  # a real angular momentum, not a trivial 0
        # the per-sample Newton and the shooting: converged, few iterations
        assert h["newton_iterations_max"] <= 6 and h["newton_residual_am_max"] < 1e-9, r
        assert h["shooting_iterations"] <= 6 and h["periodic_residual"] < 1e-9, r
        # the level: (23) holds on average over each step (am_correction = (23) full side - its target)
        N = int(h["n_step"])
        assert np.max(np.abs(g["am_correction"].reshape(-1, N).mean(1))) < 1e-9, r
        assert np.max(np.abs(g["am_correction"])) > 1e-3, r      # but not sample by sample: ours is not (23)


def test_alpha0_reaction_is_the_simple_models_by_central_differences(gaits):
    """With constraints 1-3 (ours) the full model's ground reaction of alpha_0 (central second differences of
    its poses, reference kinematics) is the simple model's: F_z = the gait's F_z, F_x within +-w mu F_z, the
    moment about the target ZMP 0, in stance and in flight (F = M = 0)."""
    for r, (h, g) in gaits.items():
        F_x, F_z, M = RR.motion_reaction(h, g, g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"], central=True)
        n = len(g["t"]) - 1                                   # the last sample is a backward difference
        mg = h["m_total"] * h["g"]
        assert np.max(np.abs(F_z[:n] - g["F_z"][:n])) < 1e-6 * mg, r
        assert np.max(np.abs(M[:n])) < 1e-6 * mg, (r, np.max(np.abs(M[:n])))
        assert np.all(np.abs(F_x[:n]) <= h["w_mu"] * g["F_z"][:n] + 1e-6 * mg), r
        air = g["F_z"][:n] <= 0
        assert air.sum() >= (round(h["T_flight"] / h["dt"]) - 1) * (h["steps"] - 1), r
        assert np.max(np.abs(F_x[:n][air])) < 1e-6 * mg and np.max(np.abs(F_z[:n][air])) < 1e-6 * mg, r
        # the paper's (23) alone leaves a moment of tens of N m (what ours removes)
        _, _, Mp = RR.motion_reaction(h, g, g["p0_x_body"], g["p0_z_body"], g["p0_theta_body"], central=True)
        assert RR.rms(Mp[:n]) > 10.0, r


def test_bad_constraint3_is_rejected(tmp_path):
    """gait.constraint3 names one of the two mappings; anything else: exit 2, one line naming file and key."""
    import subprocess
    import sys
    text = (ROOT / "params/biped_gait.toml").read_text()
    old = 'constraint3 = "approximate"'
    assert old in text
    p = tmp_path / "g.toml"
    p.write_text(text.replace(old, 'constraint3 = "exact"', 1))
    r = subprocess.run([sys.executable, "-m", "derive.biped.gait", "--params", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(p) in err[0] and "gait.constraint3" in err[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_approximate_mapping_runs_leave_the_stages_work():
    """run6, run9 (the paper's chain): constraint 3 = (23) + one periodic correction: alpha_0's moment (central
    differences) lies between ours (0) and (23)'s alone, a few N m rms: the input for the stages' figures."""
    for r in ("run6", "run9"):
        h, g = RR.read_gait(build_target(f"build/gait/{r}.csv"))
        assert h["constraint3_approx"] == 1.0 and h["constraint3_am"] == 0.0, r
        n = len(g["t"]) - 1
        m = {k: RR.rms(RR.motion_reaction(h, g, g[f"{k}_x_body"], g[f"{k}_z_body"], g[f"{k}_theta_body"],
                                          central=True)[2][:n]) for k in ("a0", "p0")}
        assert 1.0 < m["a0"] < 10.0 and m["p0"] > 3.0 * m["a0"], (r, m)


# --- the paper's own mapping, (23) alone (constraint3 = "pseudo"): run6_pseudo, run9_pseudo ----------
PSEUDO_RUNS = ("run6_pseudo", "run9_pseudo")


def _pseudo_am_23(rb, h, g, body):
    """Both sides of Takenaka (23) per sample, from the file alone (reference kinematics): the full side
    sum_j C_j m_j (x_j - x_cog) + I_j theta_j of the motion ``body``, the simple side sum_i C_i m_i (x_i -
    x_cog) + I_wheel theta_wheel + C_st of the simple model's columns; C_j, C_i the heights above the CoG in
    the upright posture (body at robot.z_stand over both ankles, flat soles), C_st both sides equal there."""
    m, I = rb.masses, rb.inertias
    m_p, m_t = h["m_pend"], h["m_total"]
    m_f = 0.5 * (m_t - m_p)
    one = np.array([0.0])
    Xu, Zu, Tu = RR.links(rb, (one, one + h["robot.z_stand"], one), (one, one + rb.sole, one), (one, one + rb.sole, one))
    xcu, zcu = RR.cog(rb, Xu, Zu)
    C = Zu[:, 0] - zcu[0]
    x_pu, z_pu = m_t * xcu[0] / m_p, (m_t * zcu[0] - 2 * m_f * rb.sole) / m_p
    C_p, C_f = z_pu - zcu[0], rb.sole - zcu[0]
    C_st = float((C * m * (Xu[:, 0] - xcu[0]) + I * Tu[:, 0]).sum()) - (C_p * m_p * (x_pu - xcu[0]) - 2 * C_f * m_f * xcu[0])
    f0, f1 = RR.feet(g)
    X, Z, T = RR.links(rb, body, f0, f1)
    xc, _ = RR.cog(rb, X, Z)
    full = (C[:, None] * m[:, None] * (X - xc) + I[:, None] * T).sum(0)
    xs = g["x_cog"]
    simple = (C_p * m_p * (g["x_pend_smpl"] - xs) + C_f * m_f * (f0[0] - xs + f1[0] - xs)
              + h["I_wheel"] * g["theta_wheel_smpl"] + C_st)
    return full, simple


@pytest.fixture(scope="module")
def pseudo_gaits():
    return {r: RR.read_gait(build_target(f"build/gait/{r}.csv")) for r in PSEUDO_RUNS}


def test_pseudo_mapping_constraints_1_to_3_every_sample(pseudo_gaits):
    """constraint3 = "pseudo" (the paper's mapping, Takenaka Sec. 2.1 and App. A (23), no correction): alpha_0's
    whole-body CoG is the simple model's (constraints 1, 2) and (23) holds, every sample of the run, recomputed
    from the file's poses by the reference kinematics; alpha_0 is the file's (23) motion p0_*; Newton's
    iterations and residuals per sample (header) are small.  The same (23) check fails on the "approximate"
    alpha_0 of run6 (a real test) and holds on its p0_* motion."""
    for r, (h, g) in pseudo_gaits.items():
        assert h["constraint3_am"] == 0.0 and h["constraint3_approx"] == 0.0, r
        for c in ("x_body", "z_body", "theta_body"):
            assert np.array_equal(g[f"a0_{c}"], g[f"p0_{c}"]), (r, c)
        rb = RR.Robot.from_header(h)
        f0, f1 = RR.feet(g)
        body = (g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"])
        X, Z, _ = RR.links(rb, body, f0, f1)
        xc, zc = RR.cog(rb, X, Z)
        assert np.max(np.abs(zc - g["z_cog"])) < 1e-10 and np.max(np.abs(xc - g["x_cog"])) < 1e-10, r
        full, simple = _pseudo_am_23(rb, h, g, body)
        assert np.max(np.abs(full - simple)) < 1e-9, (r, np.max(np.abs(full - simple)))
        assert np.ptp(full) > 0.05, r                          # (23)'s sides move: not a trivial 0 = 0
        assert h["newton_iterations_max"] <= 6 and h["newton_residual_cog_max"] < 1e-12, r
        assert h["newton_residual_am_max"] < 1e-10 and np.max(g["newton_residual"]) < 1e-12, r
    h, g = RR.read_gait(build_target("build/gait/run6.csv"))
    rb = RR.Robot.from_header(h)
    full, simple = _pseudo_am_23(rb, h, g, (g["a0_x_body"], g["a0_z_body"], g["a0_theta_body"]))
    assert np.max(np.abs(full - simple)) > 1e-3
    full, simple = _pseudo_am_23(rb, h, g, (g["p0_x_body"], g["p0_z_body"], g["p0_theta_body"]))
    assert np.max(np.abs(full - simple)) < 1e-9


def _knees(rb, body, g):
    """Both legs' knee bend [rad] per sample (reference geometry: pi minus the knee's inner angle); inf
    where an ankle is out of reach is impossible: the distance is checked first."""
    out = []
    for f in RR.feet(g):
        D = np.hypot(f[0] - body[0], f[1] - body[1])
        assert np.all(D < rb.l_thigh + rb.l_shank)
        c = (rb.l_thigh ** 2 + rb.l_shank ** 2 - D ** 2) / (2 * rb.l_thigh * rb.l_shank)
        out.append(np.pi - np.arccos(np.clip(c, -1.0, 1.0)))
    return np.array(out)


def test_pseudo_runs_legs_reach_with_bent_knees_in_all_loops(pseudo_gaits):
    """The paper's chain on (23) alone: beta_0, alpha_0 (gait) and alpha_1, alpha_2 of the compiled loops
    (make's build/runs/double/<run>_loop.csv: look-ahead with the FF stage's LQR; _loop_ffpaper.csv: with its
    paper's gains; _loop_paper.csv: the paper's loop) keep both ankles in reach with the knee bent at least
    gait.knee_min, every sample; the loops ran the whole run (no IK failure)."""
    knee_min = 0.15                                             # params/biped_gait.toml gait.knee_min
    assert "knee_min    = 0.15" in (ROOT / "params/biped_gait.toml").read_text()
    for r, (h, g) in pseudo_gaits.items():
        rb = RR.Robot.from_header(h)
        least = {}
        for m in ("b0", "a0"):
            least[m] = float(_knees(rb, (g[f"{m}_x_body"], g[f"{m}_z_body"]), g).min())
        for loop in ("", "_ffpaper", "_paper"):
            hr, run = RR.read_gait(build_target(f"build/runs/double/{r}_loop{loop}.csv"))
            assert int(hr["samples"]) == len(g["t"]) == len(run["t"]), (r, loop)
            for m in ("a1", "a2"):
                least[f"{m}{loop}"] = float(_knees(rb, (run[f"{m}_x_body"], run[f"{m}_z_body"]), run).min())
        assert min(least.values()) >= knee_min, (r, least)


def test_pseudo_runs_are_steady_from_start_to_end(pseudo_gaits):
    """At least 10 steps, every step the same steady step moved by one step length (the run starts and
    ends in the periodic gait); the run's own gait values (params/biped_gait.toml [[run]] overrides) are
    the ones used: swing lift 0.06 m, a symmetric swing."""
    for r, (h, g) in pseudo_gaits.items():
        N, S = int(h["n_step"]), int(h["steps"])
        L = h["speed"] * h["T_step"]
        assert S >= 10 and len(g["t"]) == N * S, r
        for c in ("a0_x_body", "b0_x_body", "x_cog", "x_zmp", "x_pend_smpl"):
            d = g[c][N:] - g[c][:-N]
            assert np.max(np.abs(d - L)) < 1e-9, (r, c)
        for c in ("a0_z_body", "a0_theta_body", "theta_wheel_smpl", "F_z"):
            assert np.max(np.abs(g[c][N:] - g[c][:-N])) < 1e-9, (r, c)
        assert np.max(g["foot0_z"]) - h["robot.sole"] == pytest.approx(0.06, abs=1e-3), r


def test_run_gait_override_is_checked(tmp_path):
    """A [[run]]'s override of a gait key is checked like the [gait] key: out of range -> exit 2, one line
    naming the file and run[i].key, nothing written; the override changes only its run."""
    import subprocess
    import sys
    from derive.biped import gait as G
    text = (ROOT / "params/biped_gait.toml").read_text()
    old = 'swing_warp   = 0.0'
    assert old in text
    p = tmp_path / "g.toml"
    p.write_text(text.replace(old, 'swing_warp   = 1.5', 1))
    r = subprocess.run([sys.executable, "-m", "derive.biped.gait", "--params", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(p) in err[0] and ".swing_warp" in err[0] and "run[" in err[0], r.stderr
    assert not (tmp_path / "o").exists()
    gp = G.load(ROOT / "params/biped_gait.toml", ROOT / "params/biped.toml", ROOT / "params/biped_full.toml")
    runs = {r.name: r for r in gp.runs}
    assert G.run_params(gp, runs["run6"]).gait == gp.gait
    assert G.run_params(gp, runs["run6_pseudo"]).gait["swing_warp"] == 0.0 != gp.gait["swing_warp"]

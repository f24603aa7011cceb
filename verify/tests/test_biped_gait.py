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

RUNS = ("run6", "run9")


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
    h, _ = gaits["run6"]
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
    """Constraint 3 (ours, derive/biped/gait.py map_alpha0_am): alpha_0's discrete angular momentum about its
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
    old = 'constraint3 = "angular_momentum"'
    assert old in text
    p = tmp_path / "g.toml"
    p.write_text(text.replace(old, 'constraint3 = "exact"', 1))
    r = subprocess.run([sys.executable, "-m", "derive.biped.gait", "--params", str(p), "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT)
    err = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(err) == 1 and str(p) in err[0] and "gait.constraint3" in err[0], r.stderr
    assert not (tmp_path / "o").exists()


def test_approximate_mapping_runs_leave_the_stages_work():
    """run*_approx: the same gaits with constraint 3 = (23) + one periodic correction: alpha_0's moment (central
    differences) lies between ours (0) and (23)'s alone, a few N m rms: the input for the stages' figures."""
    for r in ("run6_approx", "run9_approx"):
        h, g = RR.read_gait(build_target(f"build/gait/{r}.csv"))
        assert h["constraint3_approx"] == 1.0 and h["constraint3_am"] == 0.0, r
        n = len(g["t"]) - 1
        m = {k: RR.rms(RR.motion_reaction(h, g, g[f"{k}_x_body"], g[f"{k}_z_body"], g[f"{k}_theta_body"],
                                          central=True)[2][:n]) for k in ("a0", "p0")}
        assert 1.0 < m["a0"] < 10.0 and m["p0"] > 3.0 * m["a0"], (r, m)

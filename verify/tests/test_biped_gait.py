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

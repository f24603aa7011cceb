"""Leg IK of the biped full model (derive/biped/full_model.py, Python side):
forward kinematics of the IK solution reproduces the foot pose over the reachable set;
unreachable and stretched poses return their status with defined (finite) outputs."""
from __future__ import annotations

import numpy as np
import pytest

from derive.biped import full_model as fm


@pytest.fixture(scope="module")
def F():
    return fm.full_model()


def test_fk_of_ik_reproduces_foot_pose(F):
    rng = np.random.default_rng(7)
    worst = 0.0
    n = 0
    for _ in range(400):
        body = np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.3, 0.8), rng.uniform(-0.6, 0.6)])
        # a foot within reach: distance in (|L1-L2|, L1+L2) with a knee of at least 2 KNEE_MIN
        D = rng.uniform(0.05, 0.6 * np.cos(fm.KNEE_MIN))
        ang = rng.uniform(-1.2, 1.2)
        foot = np.array([body[0] - D * np.sin(ang), body[1] - D * np.cos(ang), rng.uniform(-0.8, 0.8)])
        q, st = F.pose(body, foot, foot)
        assert st == (fm.IK_OK, fm.IK_OK)
        assert q[4] > 0 and q[7] > 0          # knee bent forward
        for f in F.feet(q):
            worst = max(worst, np.max(np.abs(f - foot)))
        n += 1
    assert worst < 1e-12, worst


def test_out_of_reach_and_stretched_status(F):
    body = np.array([0.0, 0.7, 0.1])
    far = np.array([0.1, 0.7 - 0.65, 0.0])
    (hip, knee, ankle), st = F.leg_ik(body, far)
    assert st == fm.IK_OUT_OF_REACH
    assert np.all(np.isfinite([hip, knee, ankle])) and knee == 0.0
    # the stretched leg points at the foot, and the foot pitch is still met
    th_thigh = body[2] + hip
    assert np.arctan2(-(far[0] - body[0]), -(far[1] - body[1])) == pytest.approx(th_thigh, abs=1e-15)
    assert th_thigh + knee + ankle == pytest.approx(far[2], abs=1e-15)
    just = np.array([0.0, 0.7 - 0.6 * np.cos(0.2 * fm.KNEE_MIN), 0.0])
    (_, knee, _), st = F.leg_ik(np.array([0.0, 0.7, 0.0]), just)
    assert st == fm.IK_STRETCHED and 0 < knee < fm.KNEE_MIN


def test_reference_pose_is_upright_and_flat(F):
    q = F.q_ref
    feet = F.feet(q)
    assert np.allclose(feet[:, 0], 0.0, atol=1e-15) and np.allclose(feet[:, 2], 0.0, atol=1e-15)
    for i in (0, 1):
        assert F.points(q, f"foot_{i}.sole")[1] == pytest.approx(0.0, abs=1e-14)

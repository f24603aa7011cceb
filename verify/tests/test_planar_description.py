"""Bad robot descriptions: one-line error naming file, key, value and what is allowed,
exit 2, generated/ untouched (derive/mechanics/description.py through derive/generate.py)."""
from __future__ import annotations

import pytest

from verify.tests.conftest import ROOT, assert_generation_rejected

GOOD = (ROOT / "params" / "biped_full.toml").read_text()

CASES = {
    "not a tree (two joints place one body)": (
        lambda s: s.replace('child  = "thigh_1"', 'child  = "thigh_0"'), "joint.hip_1.child", "is not a tree"),
    "not a tree (a loop)": (
        lambda s: s.replace('parent = "world"', 'parent = "foot_0"'), "joint.base.parent", "is not a tree"),
    "unknown parent body": (
        lambda s: s.replace('parent = "thigh_0"', 'parent = "thigh_9"'), "joint.knee_0.parent", "names no body"),
    "unknown child body": (
        lambda s: s.replace('child  = "foot_1"', 'child  = "foot_7"'), "joint.ankle_1.child", "names no body"),
    "unknown joint type": (
        lambda s: s.replace('type   = "revolute"\nq      = "knee_0"', 'type   = "ball"\nq      = "knee_0"'),
        "joint.knee_0.type", "unknown joint type"),
    "zero mass": (lambda s: s.replace("mass    = 33.0", "mass    = 0.0"), "body.torso.mass", "out of range"),
    "negative inertia": (lambda s: s.replace("inertia = 0.025", "inertia = -0.025", 1), "body.shank_0.inertia",
                         "out of range"),
    "zero length": (lambda s: s.replace("length  = 0.30                  # m, hip to knee", "length  = 0.0"),
                    "body.thigh_0.length", "out of range"),
    "unknown key": (lambda s: s.replace("inertia = 1.25", "inertia = 1.25\ninertial = 2"), "body.torso.inertial",
                    "unknown key"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_bad_description_rejected(tmp_path, case):
    edit, key, reason = CASES[case]
    text = edit(GOOD)
    assert text != GOOD
    assert_generation_rejected(tmp_path, {"biped_full.toml": text}, "biped_full.toml", key, reason, ("biped_full",))


def test_singular_mass_matrix_rejected(tmp_path):
    """A floating base whose pitch moves nothing: a torso of one point mass with inertia
    but a prismatic joint stacked twice along x makes two coordinates move the same way."""
    text = GOOD.replace('type   = ["prismatic_x", "prismatic_z", "revolute"]\nq      = ["x_b", "z_b", "theta_b"]',
                        'type   = ["prismatic_x", "prismatic_x", "revolute"]\nq      = ["x_b", "z_b", "theta_b"]')
    assert text != GOOD
    assert_generation_rejected(tmp_path, {"biped_full.toml": text}, "biped_full.toml", "reference",
                               "singular mass matrix", ("biped_full",))

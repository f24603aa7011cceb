"""Bad parameter files: one-line error naming file and key, exit 2, output untouched."""
import subprocess
import sys

import pytest

from verify.tests.conftest import ROOT, assert_generation_rejected

GOOD = (ROOT / "params" / "wip.toml").read_text()

BAD = {
    "missing key": (lambda s: s.replace("mass    = 3.6           # kg, M_g\n", ""), "body.body.mass", "missing"),
    "unknown key": (lambda s: s.replace('name    = "body"', 'name    = "body"\nmass_typo = 3.0', 1),
                    "body.body.mass_typo", "unknown key"),
    "negative mass": (lambda s: s.replace("mass    = 3.6 ", "mass    = -3.6 "), "body.body.mass", "out of range"),
    "zero wheel mass": (lambda s: s.replace("mass    = 0.48", "mass    = 0.0"), "body.wheel.mass", "out of range"),
    "zero length": (lambda s: s.replace("com     = [0.0, 0.12]", "com     = [0.0, 0]"), "body.body.com",
                    "not on the body axis above the axle"),
    "NaN": (lambda s: s.replace("radius  = 0.05 ", "radius  = nan "), "joint.rolling.radius", "not finite"),
    "wrong type": (lambda s: s.replace("inertia = 0.03 ", 'inertia = "heavy" '), "body.body.inertia", "wrong type"),
    # Kimura's robot and nothing else (derive/wip/params.py kimura_robot)
    "no Table 2 section any more": (lambda s: s.replace("[robot]", "[plant]\nM_g = 3.6\n\n[robot]"), "plant",
                                    "unknown section"),
    "CoG off the body axis": (lambda s: s.replace("com     = [0.0, 0.12]", "com     = [0.01, 0.12]"),
                              "body.body.com", "not on the body axis above the axle"),
    "wheels' CoG off the axle": (lambda s: s.replace("com     = [0.0, 0.0] ", "com     = [0.0, 0.01] "),
                                 "body.wheel.com", "not on the axle"),
    "axle not at the wheel radius": (lambda s: s.replace("origin  = [0.0, 0.05]", "origin  = [0.0, 0.06]"),
                                     "joint.rolling.origin", "not the axle height"),
    "relative body angle": (lambda s: s.replace("absolute = true", "absolute = false"), "joint.axle.absolute",
                            "not allowed here"),
    "no transmission": (lambda s: s.replace("gear_ratio    = 30.0", "").replace("rotor_inertia = 4e-6 ", ""),
                        "joint.axle.gear_ratio", "missing"),
    "zero gear ratio": (lambda s: s.replace("gear_ratio    = 30.0", "gear_ratio    = 0.0"), "joint.axle.gear_ratio",
                        "out of range"),
    "negative viscosity": (lambda s: s.replace("damping = 0.01 ", "damping = -0.01 "), "joint.axle.damping",
                           "out of range"),
    "rolling damping": (lambda s: s.replace('q       = "theta_w"', 'q       = "theta_w"\ndamping = 0.1'),
                        "joint.rolling.damping", "not allowed here"),
    "renamed coordinate": (lambda s: s.replace('q       = "psi" ', 'q       = "phi" ').replace('q    = "psi"', 'q    = "phi"'),
                           "joint.axle.q", "not Kimura's coordinate"),
    "no wheel joint": (lambda s: s.replace('type    = "wheel"', 'type    = "prismatic_x"').replace(
                           "radius  = 0.05 ", "").replace("origin  = [0.0, 0.05]", ""), "joint", "has no wheel joint"),
    "a third body": (lambda s: s.replace("[[joint]]", '[[body]]\nname = "mast"\nmass = 0.1\ncom = [0.0, 0.1]\n'
                                         'inertia = 1e-4\n\n[[joint]]\nname = "mast_joint"\nparent = "body"\n'
                                         'child = "mast"\ntype = "revolute"\nq = "phi"\n\n[[joint]]', 1),
                     "body", "has 3 bodies"),
    "motor on the wheel": (lambda s: s.replace('q    = "psi"', 'q    = "theta_w"'), "actuator", "not Kimura's motor"),
    "body on the world": (lambda s: s.replace('parent  = "wheel"', 'parent  = "world"'), "joint.axle.type",
                          "not Kimura's axle"),
    "joint naming no body": (lambda s: s.replace('child   = "body"', 'child   = "torso"'), "joint.axle.child",
                             "names no body"),
    "unknown joint type": (lambda s: s.replace('type    = "revolute"', 'type    = "hinge"'), "joint.axle.type",
                           "unknown joint type"),
    "not a tree": (lambda s: s.replace('parent  = "wheel"', 'parent  = "body"'), "joint.axle.parent",
                   "not a tree"),
    "bool as number": (lambda s: s.replace("K_p        = 400.0", "K_p        = true"), "control.K_p", "wrong type"),
    "domain past the singularity": (lambda s: s.replace("psi_domain = 1.5", "psi_domain = 2.2"),
                                    "control.psi_domain", "out of range"),
    "unknown section": (lambda s: s + "\n[extra]\nx = 1\n", "extra", "unknown section"),
    "not TOML": (lambda s: s.replace("[robot]", "[robot"), None, "not valid TOML"),
    "mismatch of an unknown parameter": (lambda s: s.replace("scale     = { I_yy = 1.2 }", "scale     = { J_yy = 1.2 }"),
                                         "mismatch[1].scale.J_yy", "unknown key"),
    "mismatch factor not positive": (lambda s: s.replace("scale     = { c_w = 3.0 }", "scale     = { c_w = -3.0 }"),
                                     "mismatch[2].scale.c_w", "out of range"),
    "mismatch of an unknown case": (lambda s: s.replace('case      = "experiment"    #', 'case      = "lab"    #'),
                                    "mismatch[0].case", "not allowed"),
    "seated angle outside the domain": (lambda s: s.replace("psi_domain = 1.5", "psi_domain = 0.3"),
                                        "case[0].psi_0", "out of range"),
    "limit beyond the hardware": (lambda s: s.replace("tau_w     = 3.0", "tau_w     = 5.0"), "limits.tau_w", "out of range"),
    "friction not positive": (lambda s: s.replace("mu        = 0.6", "mu        = 0.0"), "limits.mu", "out of range"),
    "missing realism key": (lambda s: s.replace("gyro_noise       = 0.005", ""), "realism.gyro_noise", "missing"),
    # issue 10: a stand-up the robot cannot fly: the binding limit and by how much, in the one line
    "stand-up beyond the friction limit": (
        lambda s: s.replace("mu        = 0.6", "mu        = 0.3").replace("t_f   = 0.5 ", "t_f   = 0.2 "),
        "case[0].t_f", "friction |F_t|/F_n limits.mu = 0.3 is exceeded: the exact stop needs 2.1"),
    "stand-up beyond the floor": (lambda s: s.replace("floor     = 1.0", "floor     = 0.2"), "case[1].t_f",
                                  "floor distance limits.floor = 0.2 m is exceeded"),
    "duplicate case name": (lambda s: s.replace('name  = "experiment"', 'name  = "simulation"'),
                            "case[1].name", "not allowed"),
}


@pytest.mark.parametrize("name", list(BAD))
def test_bad_parameter_file_is_rejected(tmp_path, name):
    mutate, key, reason = BAD[name]
    text = mutate(GOOD)
    assert text != GOOD
    assert_generation_rejected(tmp_path, {"wip.toml": text}, "wip.toml", key, reason, ("wip",))


def test_good_file_generates(tmp_path):
    r = subprocess.run([sys.executable, "-m", "derive.generate", "--params", str(ROOT / "params"),
                        "--out", str(tmp_path), "--module", "wip"], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    files = sorted(f.relative_to(tmp_path) for f in tmp_path.rglob("*") if f.is_file())
    assert len(files) == 24      # 12 files per precision
    for f in files:              # byte for byte what is committed
        assert (tmp_path / f).read_bytes() == (ROOT / "generated" / f).read_bytes(), f


def test_make_fragment_follows_the_cases(tmp_path):
    """A [[case]] added to the file becomes a run of `make` (build/wip_cases.mk)."""
    params = tmp_path / "wip.toml"
    params.write_text(GOOD + '\n[[case]]\nname = "steep"\npsi_0 = -0.4\nt_f = 0.7\nt_end = 1.0\n')
    out = tmp_path / "cases.mk"
    r = subprocess.run([sys.executable, "-m", "derive.wip.params", str(params), str(out)], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    text = out.read_text()
    assert "WIP_CASES := simulation experiment steep" in text
    assert "case_args_steep := --psi0 -0.4 --tf 0.7 --t-end 1.0" in text
    assert "mismatch_args_all := --scale M_g=1.1 --scale l_g=1.1 --scale I_yy=1.2 --scale c_w=3.0 --motor-lag 0.01" in text

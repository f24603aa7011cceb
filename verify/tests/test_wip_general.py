"""The WIP through the generic planar path: derive/wip/kimura.py builds its multibody
description from the [plant] table (wheel rolling without slip, body on the axle with its
absolute pitch psi, motor with gear and rotors as Kimura (7), axle viscosity (11)) and the
generic M, h equal Kimura's (20) exactly; (19) and (21) obtained from them by eliminating
tau_w equal the forms the emitted C uses (so the emitted WIP functions are unchanged)."""
from __future__ import annotations

import sympy as sp

from derive.wip import kimura as k


def test_generic_mass_matrix_and_bias_equal_kimura_20():
    M, h, B = k.general_form()
    assert sp.simplify(M - k.mass_matrix()) == sp.zeros(2, 2)
    assert sp.simplify(h - k.bias_forces()) == sp.zeros(2, 1)
    # the motor acts between body and wheel: generalized force (-tau_w, tau_w) with tau_w = -gamma u
    u = sp.Symbol("u")
    assert sp.simplify(B * u - k.GENERALIZED_FORCE.subs(k.tau_w, -k.gamma * u)) == sp.zeros(2, 1)


def test_kimura_19_and_21_from_the_generic_path():
    assert sp.simplify(k.constraint_theta_w_dd_general() - k.constraint_theta_w_dd()) == 0
    assert sp.simplify(k.inverse_dynamics_general() - k.inverse_dynamics()) == 0


def test_description_from_plant_is_a_valid_robot():
    """With the numbers of params/wip.toml the description passes the generic checks (a tree,
    positive masses) and its numeric M equals Kimura's (20) with those numbers."""
    import numpy as np
    from derive.mechanics import planar
    from derive.wip import params as wip_params
    from verify.tests.conftest import ROOT
    plant = wip_params.load(ROOT / "params" / "wip.toml").plant
    d = k.multibody_description(plant)
    nm = planar.numeric(d)
    vals = k.parameter_values(plant)
    for psi in (-0.8, 0.0, 0.3, 1.2):
        M = nm.M([0.7, psi])[::-1, ::-1]            # description order (theta_w, psi)
        Mk = np.array(k.mass_matrix().subs(vals).subs(k.psi, psi).evalf(), dtype=float)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        assert np.max(np.abs(M - Mk)) < 1e-14 * np.max(np.abs(Mk))


def test_independent_reference_of_the_wip_description(tmp_path):
    """The same description as a TOML file, through the independent reference
    (verify/reference/planar.py, absolute joints on the relative angle): M, h and the
    actuator map equal Kimura's (20) and Q = (-tau_w, tau_w) with the numbers of params/wip.toml."""
    import numpy as np
    from derive.wip import params as wip_params
    from verify.reference import planar as ref
    from verify.tests.conftest import ROOT
    pl = wip_params.load(ROOT / "params" / "wip.toml").plant
    (tmp_path / "wip_multibody.toml").write_text(f"""
[robot]
name = "wip_multibody"
gravity = {pl['g']!r}
[[body]]
name = "wheel"
mass = {pl['m_w']!r}
com = [0.0, 0.0]
inertia = {pl['I_wa']!r}
[[body]]
name = "body"
mass = {pl['M_g']!r}
com = [0.0, {pl['l_g']!r}]
inertia = {pl['I_yy']!r}
[[joint]]
name = "rolling"
parent = "world"
child = "wheel"
type = "wheel"
q = "theta_w"
origin = [0.0, {pl['r_w']!r}]
radius = {pl['r_w']!r}
[[joint]]
name = "axle"
parent = "wheel"
child = "body"
type = "revolute"
q = "psi"
absolute = true
damping = {pl['c_w']!r}
gear_ratio = {pl['gamma']!r}
rotor_inertia = {pl['I_ra']!r}
[[actuator]]
name = "motor"
q = "psi"
""")
    R = ref.Robot(tmp_path / "wip_multibody.toml")
    vals = k.parameter_values(pl)
    Mk = k.mass_matrix().subs(vals)
    Pk = k.bias_forces().subs(vals)
    rng = np.random.default_rng(12)
    for _ in range(20):
        th, ps, dth, dps = rng.normal(0, 1, 4)
        q, dq = np.array([th, ps]), np.array([dth, dps])          # reference order (theta_w, psi)
        sub = {k.psi: ps, k.theta_w: th, k.dpsi: dps, k.dtheta_w: dth}
        M = np.array(Mk.subs(sub).evalf(), dtype=float)[::-1, ::-1]
        P = np.array(Pk.subs(sub).evalf(), dtype=float).ravel()[::-1]
        assert np.max(np.abs(R.mass_matrix(q) - M)) < 1e-14 * np.max(np.abs(M))
        assert np.max(np.abs(R.bias(q, dq) - P)) < 1e-13 * max(np.max(np.abs(P)), 1.0)
        tau_w = rng.normal()
        u = -tau_w / pl["gamma"]
        assert np.allclose(R.actuation([u], q), [tau_w, -tau_w], rtol=1e-15, atol=1e-15)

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

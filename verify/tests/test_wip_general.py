"""The WIP through the generic planar path: params/wip.toml describes the robot as
[[body]]/[[joint]] tables (wheels rolling without slip, the body on the axle with its
absolute pitch psi, motor with gear and rotors as Kimura (7), axle viscosity (11));
derive/wip/params.py reads Kimura's Table 2 from it in one place; the generic M, h
equal Kimura's (20) by the Lagrangian road exactly, and (19), (21), the forward
dynamics, generalized forces and energy that derive/wip/emit.py prints come from them."""
from __future__ import annotations

import numpy as np
import sympy as sp

from derive.wip import kimura as k
from derive.wip import params as wip_params
from verify.tests.conftest import ROOT

WIP_TOML = ROOT / "params" / "wip.toml"


def test_generic_mass_matrix_and_bias_equal_kimura_20_by_the_lagrangian():
    G = k.general_form()
    assert sp.simplify(G.M - k.mass_matrix_lagrange()) == sp.zeros(2, 2)
    assert sp.simplify(G.h - k.bias_forces_lagrange()) == sp.zeros(2, 1)
    # the motor acts between body and wheel: generalized force (-tau_w, tau_w) with tau_w = -gamma u
    u = sp.Symbol("u")
    assert sp.simplify(G.B * u - k.GENERALIZED_FORCE.subs(k.tau_w, -k.gamma * u)) == sp.zeros(2, 1)
    assert k.generalized_force() == k.GENERALIZED_FORCE


def test_emitted_forms_equal_the_lagrangian_road():
    """Generalized forces = Kimura (13)-(14) of Euler-Lagrange; energy = (8)-(10) with U zero at the axle."""
    assert sp.simplify(k.generalized_forces() - k.euler_lagrange()) == sp.zeros(2, 1)
    lag = k.lagrangian()
    assert sp.simplify(k.total_energy() - (lag.T_g + lag.T_w + lag.U_g)) == 0


def test_kimura_21_by_elimination_from_the_generic_path():
    assert sp.simplify(k.inverse_dynamics_general() - k.inverse_dynamics()) == 0


def test_table2_from_the_description_in_one_place():
    """WipParams.plant comes from the [[body]]/[[joint]] tables (derive/wip/params.py kimura_robot),
    and the independent reference (verify/reference/wip.py table2, its own TOML parsing) reads the
    same numbers."""
    import tomllib
    from verify.reference import wip as ref
    p = wip_params.load(WIP_TOML)
    assert list(p.plant) == [str(s) for s in k.PARAMETERS]
    with open(WIP_TOML, "rb") as f:
        assert ref.table2(tomllib.load(f)) == p.plant
    assert p.plant["l_g"] == p.description.body(p.roles.body).com[1]
    assert p.plant["gamma"] == next(j for j in p.description.joints if j.name == p.roles.axle).gear_ratio


def test_description_numbers_give_kimura_20():
    """The file's description, numerically through the generic path: M equals Kimura's (20)."""
    from derive.mechanics import planar
    p = wip_params.load(WIP_TOML)
    nm = planar.numeric(p.description)
    vals = k.parameter_values(p.plant)
    for psi in (-0.8, 0.0, 0.3, 1.2):
        M = nm.M([0.7, psi])[::-1, ::-1]            # description order (theta_w, psi)
        Mk = np.array(k.mass_matrix_lagrange().subs(vals).subs(k.psi, psi).evalf(), dtype=float)
        assert np.all(np.linalg.eigvalsh(M) > 0)
        assert np.max(np.abs(M - Mk)) < 1e-14 * np.max(np.abs(Mk))


def test_independent_reference_of_the_wip_description():
    """params/wip.toml itself through the independent planar reference (verify/reference/planar.py,
    absolute joints on the relative angle): M, h and the actuator map equal Kimura's (20) and
    Q = (-tau_w, tau_w) of the paper's formulas (verify/reference/wip.py)."""
    from verify.reference import planar as ref
    from verify.reference import wip as wref
    R = ref.Robot(WIP_TOML)
    p = wref.load_params(WIP_TOML)
    assert R.coords == ["theta_w", "psi"]
    rng = np.random.default_rng(12)
    for _ in range(20):
        th, ps, dth, dps = rng.normal(0, 1, 4)
        q, dq = np.array([th, ps]), np.array([dth, dps])          # reference order (theta_w, psi)
        M = wref.mass_matrix(p, ps)[::-1, ::-1]
        P = wref.bias(p, ps, dps, dth)[::-1]
        assert np.max(np.abs(R.mass_matrix(q) - M)) < 1e-14 * np.max(np.abs(M))
        assert np.max(np.abs(R.bias(q, dq) - P)) < 1e-13 * max(np.max(np.abs(P)), 1.0)
        tau_w = rng.normal()
        u = -tau_w / p.gamma
        assert np.allclose(R.actuation([u], q), [tau_w, -tau_w], rtol=1e-15, atol=1e-15)


def test_changed_description_changes_table2_on_both_roads(tmp_path):
    """Edit the description (body mass, CoG height, wheel radius and axle height, gear): derive/
    (kimura_robot) and the independent reference (table2) both read the new numbers."""
    import tomllib
    from verify.reference import wip as ref
    text = WIP_TOML.read_text()
    for a, b in (("mass    = 3.6 ", "mass    = 3.9 "), ("com     = [0.0, 0.12]", "com     = [0.0, 0.135]"),
                 ("radius  = 0.05 ", "radius  = 0.06 "), ("origin  = [0.0, 0.05]", "origin  = [0.0, 0.06]"),
                 ("gear_ratio    = 30.0", "gear_ratio    = 25.0")):
        assert text.count(a) == 1, a
        text = text.replace(a, b)
    f = tmp_path / "wip.toml"
    f.write_text(text)
    p = wip_params.load(f)
    assert (p.plant["M_g"], p.plant["l_g"], p.plant["r_w"], p.plant["gamma"]) == (3.9, 0.135, 0.06, 25.0)
    assert ref.table2(tomllib.loads(text)) == p.plant

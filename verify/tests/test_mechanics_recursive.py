"""The recursive kinematics of derive/mechanics/recursive.py (link by link, named intermediates)
against the expanded expressions of derive/mechanics/planar.py: the same poses, CoM positions and
accelerations for every robot (wheel + absolute joint: the WIP; prismatic cart: dpcart; floating
base: biped_full), and the same ground reaction, folded and with run-time parameters."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive.mechanics import description, planar, recursive
from derive.wip import params as wip_params

ROOT = Path(__file__).resolve().parents[2]


def _desc(name):
    if name == "wip":
        return wip_params.load(ROOT / "params" / "wip.toml").description
    return description.load(ROOT / "params" / f"{name}.toml")


def _evaluate(defs, values):
    """Numeric values of the chain's intermediates, in order."""
    vals = dict(values)
    for s, e in defs:
        vals[s] = sp.Float(float(e.xreplace(vals)), 30)
    return vals


def _state(pm, rng):
    return {**dict(zip(pm.q, rng.normal(0, 0.7, pm.n))), **dict(zip(pm.dq, rng.normal(0, 2, pm.n))),
            **dict(zip(pm.ddq, rng.normal(0, 10, pm.n)))}


def _num(e, vals):
    return float(sp.sympify(e).xreplace(vals))


@pytest.mark.parametrize("robot", ["wip", "dpcart", "biped_full"])
def test_chain_equals_expanded_kinematics(robot):
    pm = planar.model(_desc(robot))
    ch = recursive.chain(pm, gravity=False)
    rng = np.random.default_rng(3)
    for _ in range(5):
        st = _state(pm, rng)
        vals = _evaluate(ch.defs, st)
        for b in pm.desc.bodies:
            f = ch.frames[b.name]
            x, z, th = pm.frames[b.name]
            assert _num(f.th, vals) == pytest.approx(_num(th, st), abs=1e-12)
            assert _num(f.c, vals) == pytest.approx(np.cos(_num(th, st)), abs=1e-12)
            assert _num(f.w, vals) == pytest.approx(_num(pm.theta_rate(b.name), st), abs=1e-12)
            assert _num(f.al, vals) == pytest.approx(_num(pm.theta_acc[b.name], st), abs=1e-11)
            assert [_num(e, vals) for e in f.pos] == pytest.approx([_num(x, st), _num(z, st)], abs=1e-12)
            assert [_num(e, vals) for e in ch.com_pos[b.name]] == pytest.approx(
                [_num(e, st) for e in pm.coms[b.name]], abs=1e-12)
            assert [_num(e, vals) for e in ch.com_acc[b.name]] == pytest.approx(
                [_num(e, st) for e in pm.com_acc[b.name]], abs=1e-10)


def test_gravity_and_origin_shift_the_root():
    """origin = (-x_P, -z_P) gives positions relative to P; gravity adds g to every z''."""
    pm = planar.model(_desc("biped_full"))
    xP, zP = sp.symbols("x_P z_P", real=True)
    ch = recursive.chain(pm, origin=(-xP, -zP))
    st = {**_state(pm, np.random.default_rng(5)), xP: 0.3, zP: -0.1}
    vals = _evaluate(ch.defs, st)
    for b in pm.desc.bodies:
        x, z = (_num(e, st) for e in pm.coms[b.name])
        ax, az = (_num(e, st) for e in pm.com_acc[b.name])
        assert [_num(e, vals) for e in ch.com_pos[b.name]] == pytest.approx([x - 0.3, z + 0.1], abs=1e-12)
        assert [_num(e, vals) for e in ch.com_acc[b.name]] == pytest.approx([ax, az + 9.81], abs=1e-10)


@pytest.mark.parametrize("runtime", [False, True])
def test_ground_reaction_equals_expanded(runtime):
    pm = planar.model(_desc("biped_full"), runtime)
    xP, zP = sp.symbols("x_P z_P", real=True)
    defs, out = recursive.ground_reaction(pm, xP, zP)
    ref = pm.ground_reaction(xP, zP)
    prm = {s: v for s, v, _, _ in pm.params}
    rng = np.random.default_rng(7)
    for _ in range(5):
        st = {**_state(pm, rng), xP: rng.normal(), zP: rng.normal(0, 0.1), **prm}
        if not runtime:
            st[pm.g] = pm.desc.gravity
        vals = _evaluate(defs, st)
        got = [_num(e, vals) for e in out]
        want = [_num(e, st) for e in ref]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("robot,runtime", [("wip", False), ("wip", True), ("dpcart", False),
                                           ("dpcart", True), ("biped_full", False), ("biped_full", True)])
def test_inverse_dynamics_equals_euler_lagrange(robot, runtime):
    """Recursive Newton-Euler against M q'' + h of the Lagrangian (rotors and damping included)."""
    pm = planar.model(_desc(robot), runtime)
    defs, Q = recursive.inverse_dynamics(pm)
    ref = pm.inverse_dynamics()
    prm = {s: v for s, v, _, _ in pm.params}
    rng = np.random.default_rng(11)
    for _ in range(4):
        st = {**_state(pm, rng), **prm, pm.g: pm.desc.gravity}
        vals = _evaluate(defs, st)
        got = [_num(e, vals) for e in Q]
        want = [_num(e, st) for e in ref]
        assert got == pytest.approx(want, rel=1e-11, abs=1e-9)


@pytest.mark.parametrize("robot,runtime", [("wip", False), ("wip", True), ("dpcart", False),
                                           ("dpcart", True), ("biped_full", False), ("biped_full", True)])
def test_mass_matrix_equals_lagrangian(robot, runtime):
    """Composite rigid bodies against sum m Jc^T Jc + I Jt^T Jt (+ rotors) of planar.py."""
    pm = planar.model(_desc(robot), runtime)
    defs, M = recursive.mass_matrix(pm)
    prm = {s: v for s, v, _, _ in pm.params}
    rng = np.random.default_rng(13)
    for _ in range(4):
        st = {**_state(pm, rng), **prm}
        vals = _evaluate(defs, st)
        got = np.array([[_num(e, vals) for e in row] for row in M.tolist()])
        want = np.array([[_num(e, st) for e in row] for row in pm.M.tolist()])
        assert got == pytest.approx(want, rel=1e-11, abs=1e-11)

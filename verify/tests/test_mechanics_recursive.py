"""The recursive kinematics of derive/mechanics/recursive.py (link by link, named intermediates)
against the expanded expressions of derive/mechanics/planar.py: the same poses, CoM positions and
accelerations for every robot (wheel + absolute joint: the WIP; prismatic cart: dpcart; floating
base: biped_full), and the same ground reaction, folded and with run-time parameters."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from derive.mechanics import description, planar, recursive, sparse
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
    """Recursive Newton-Euler against M q'' + h of the Lagrangian (rotors and damping included), with g
    through the chain and with the accelerations relative to the root (relative_root)."""
    pm = planar.model(_desc(robot), runtime)
    ref = pm.inverse_dynamics()
    prm = {s: v for s, v, _, _ in pm.params}
    for relative_root in (False, True):
        defs, Q = recursive.inverse_dynamics(pm, relative_root=relative_root)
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


@pytest.mark.parametrize("robot,runtime", [("wip", False), ("dpcart", True), ("biped_full", False),
                                           ("biped_full", True)])
def test_kinematics_energy_momentum_equal_expanded(robot, runtime):
    pm = planar.model(_desc(robot), runtime)
    xP, zP = sp.symbols("x_P z_P", real=True)
    kdefs, frames, coms, pts, cog = recursive.kinematics(pm, pm.point_offsets)
    edefs, TU = recursive.energy(pm)
    mdefs, mom = recursive.momentum(pm, xP, zP)
    bodies = [b.name for b in pm.desc.bodies]
    want_k = ([e for b in bodies for e in pm.frames[b]] + [e for b in bodies for e in pm.coms[b]]
              + [e for v in pm.points.values() for e in v] + list(pm.com()))
    want_e = [pm.T, pm.U]
    want_m = [*pm.linear_momentum(), pm.angular_momentum(xP, zP)]
    prm = {s: v for s, v, _, _ in pm.params}
    rng = np.random.default_rng(17)
    for _ in range(4):
        st = {**_state(pm, rng), **prm, pm.g: pm.desc.gravity, xP: rng.normal(), zP: rng.normal(0, 0.1)}
        for defs, got, want in ((kdefs, frames + coms + pts + cog, want_k), (edefs, TU, want_e),
                                (mdefs, mom, want_m)):
            vals = _evaluate(defs, st)
            assert [_num(e, vals) for e in got] == pytest.approx([_num(e, st) for e in want], rel=1e-11, abs=1e-11)


@pytest.mark.parametrize("robot", ["wip", "dpcart", "biped_full"])
def test_tree_factor_solves_mass_matrix(robot):
    """M = L^T D L with the tree's sparsity (derive/mechanics/sparse.py, the forward dynamics' solver):
    M x = b solved as numpy does, and the pattern is the tree's (no entry between branches)."""
    pm = planar.model(_desc(robot))
    parent = sparse.coordinate_parents(pm.desc)
    assert all(p < i for i, p in enumerate(parent))
    n = pm.n
    Ms = [[sp.Symbol(f"M_{i}_{j}") for j in range(n)] for i in range(n)]
    fdefs, D, R, L = sparse.factor(parent, Ms)
    bs = sp.symbols(f"b0:{n}")
    sdefs, x = sparse.solve(parent, R, L, bs)
    rng = np.random.default_rng(19)
    fM = sp.lambdify([pm.q], pm.M, "numpy")
    for _ in range(3):
        M = np.array(fM(rng.normal(0, 0.7, n)), dtype=float)
        for i in range(n):          # only ancestor pairs are non-zero in a tree
            for j in range(i):
                if j not in sparse.ancestors(parent, i):
                    assert M[i, j] == 0.0
        b = rng.normal(size=n)
        st = {**{Ms[i][j]: M[i, j] for i in range(n) for j in range(n)}, **dict(zip(bs, b))}
        vals = _evaluate(fdefs + sdefs, st)
        assert all(_num(d, vals) > 0 for d in D)
        assert [_num(e, vals) for e in x] == pytest.approx(list(np.linalg.solve(M, b)), rel=1e-10, abs=1e-12)


def test_coordinate_parents_of_the_biped_and_a_misordered_file():
    pm = planar.model(_desc("biped_full"))
    assert sparse.coordinate_parents(pm.desc) == [-1, 0, 1, 2, 3, 4, 2, 6, 7]
    assert sparse.pattern([-1, 0, 0]) == [(1, 0), (2, 0)]
    # a dense chain stays exact for any order
    M = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.2], [0.5, 0.2, 2.0]])
    parent = [-1, 0, 1]
    Ms = [[sp.Float(v) for v in row] for row in M]
    fdefs, D, R, L = sparse.factor(parent, Ms)
    sdefs, x = sparse.solve(parent, R, L, [1.0, 2.0, 3.0])
    vals = _evaluate(fdefs + sdefs, {})
    assert [_num(e, vals) for e in x] == pytest.approx(list(np.linalg.solve(M, [1.0, 2.0, 3.0])), rel=1e-12)

"""<robot>_id_jacobians (derive/mechanics/recursive.id_jacobians: closed-form derivatives of recursive
Newton-Euler) of the emitted C against the independent reference (verify/reference/planar.py, which
never imports derive/): its inverse dynamics differentiated numerically, and physics identities of the
Euler-Lagrange equations that the reference's own mass matrix gives:
  d(M q'' + h)/dq'' = M (the C's inverse dynamics against the reference's M),
  dh/dq' + (dh/dq')^T = 2 M' + 2 C_d  (M' = sum_k dM/dq_k q_k': Christoffel symbols; C_d the damping,
                                       = dh/dq' at q' = 0),
  at rest (q' = q'' = 0) d h/dq is the Hessian of U: symmetric;
and the derivation itself against the expanded Jacobians of planar.py for every robot (the WIP's wheel
and absolute joint take the forward-mode path)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from verify.clib import planar as cplanar
from verify.reference import planar as ref

ROOT = Path(__file__).resolve().parents[2]
ROBOTS = {"biped_full": ("biped_full_constants.h", "biped_full.h", "biped_full_model.h"),
          "dpcart": ("dpcart.h",)}
REL = {"double": 1e-8, "float": 3e-5}     # double: the central differences' own error; float as test_biped_full


def _lib(robot, precision):
    return cplanar.load(robot, precision, ROBOTS[robot])


def _states(R, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield R.q_ref + rng.normal(0, 0.5, R.n), rng.normal(0, 2.0, R.n), rng.normal(0, 10.0, R.n)


def _central(f, x, eps):
    """Central differences with one Richardson step (error O(eps^4))."""
    cols = []
    for e in np.eye(len(x)):
        d1 = (f(x + eps * e) - f(x - eps * e)) / (2 * eps)
        d2 = (f(x + 2 * eps * e) - f(x - 2 * eps * e)) / (4 * eps)
        cols.append((4 * d1 - d2) / 3)
    return np.array(cols).T


def _jac(L, robot, n, q, dq, ddq):
    Dq, Ddq = L.call(f"{robot}_id_jacobians", q, dq, ddq)[:2]
    return np.asarray(Dq, float).reshape(n, n), np.asarray(Ddq, float).reshape(n, n)


def _rel(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("robot", sorted(ROBOTS))
@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_equals_reference_differences(robot, precision):
    R = ref.Robot(ROOT / "params" / f"{robot}.toml")
    L = _lib(robot, precision)
    worst = 0.0
    for q, dq, ddq in _states(R, 20, 3):
        if precision == "float":         # the reference at the inputs the float C sees
            q, dq, ddq = (np.float32(v).astype(float) for v in (q, dq, ddq))
        Dq, Ddq = _jac(L, robot, R.n, q, dq, ddq)
        rq = _central(lambda x: R.inverse_dynamics(x, dq, ddq), q, 1e-4)
        rd = _central(lambda x: R.inverse_dynamics(q, x, ddq), dq, 1e-4)
        worst = max(worst, _rel(Dq, rq), _rel(Ddq, rd))
    print(robot, precision, "worst relative to the largest entry", worst)
    assert worst < REL[precision]


@pytest.mark.parametrize("robot", sorted(ROBOTS))
def test_physics_identities(robot):
    R = ref.Robot(ROOT / "params" / f"{robot}.toml")
    L = _lib(robot, "double")
    zero = np.zeros(R.n)
    for q, dq, ddq in _states(R, 10, 5):
        # d tau / d q'' = M: the C's inverse dynamics is affine in q'', its slope the reference's M
        Q0 = np.asarray(L.call(f"{robot}_inverse_dynamics", q, dq, zero)[0])
        Mc = np.array([np.asarray(L.call(f"{robot}_inverse_dynamics", q, dq, e)[0]) - Q0 for e in np.eye(R.n)]).T
        M = R.mass_matrix(q)
        assert _rel(Mc, M) < 1e-12
        # dh/dq' + (dh/dq')^T = 2 M' + 2 C_d
        _, Ddq = _jac(L, robot, R.n, q, dq, ddq)
        _, Cd = _jac(L, robot, R.n, q, zero, ddq)
        eps = 1e-5
        Mdot = (R.mass_matrix(q + eps * dq) - R.mass_matrix(q - eps * dq)) / (2 * eps)
        assert _rel(Ddq + Ddq.T - 2 * Cd, 2 * Mdot) < 1e-8
        assert np.max(np.abs(Cd - Cd.T)) == 0.0
        # at rest dh/dq = d^2 U / dq^2: symmetric; and it is the reference's gravity stiffness
        Dq0, _ = _jac(L, robot, R.n, q, zero, zero)
        assert np.max(np.abs(Dq0 - Dq0.T)) < 1e-12 * np.max(np.abs(Dq0))
        assert _rel(Dq0, _central(lambda x: R.inverse_dynamics(x, zero, zero), q, 1e-4)) < 1e-8


def _desc(name):
    from derive.mechanics import description
    from derive.wip import params as wip_params
    if name == "wip":
        return wip_params.load(ROOT / "params" / "wip.toml").description
    return description.load(ROOT / "params" / f"{name}.toml")


@pytest.mark.parametrize("robot,runtime", [("wip", False), ("wip", True), ("dpcart", False),
                                           ("dpcart", True), ("biped_full", False), ("biped_full", True)])
def test_derivation_equals_expanded_jacobians(robot, runtime):
    """recursive.id_jacobians (closed forms; forward mode for the WIP) against the Jacobians of the
    expanded M q'' + h of planar.py, with rotors and damping."""
    from derive.mechanics import planar, recursive
    pm = planar.model(_desc(robot), runtime)
    assert recursive._analytic(pm) == (robot != "wip")
    defs, Dq, Ddq = recursive.id_jacobians(pm)
    idx = pm.inverse_dynamics()
    want_e = list(idx.jacobian(pm.q)) + list(idx.jacobian(pm.dq))
    prm = {s: v for s, v, _, _ in pm.params}
    rng = np.random.default_rng(7)
    for _ in range(3):
        st = {**dict(zip(pm.q, rng.normal(0, 0.7, pm.n))), **dict(zip(pm.dq, rng.normal(0, 2, pm.n))),
              **dict(zip(pm.ddq, rng.normal(0, 10, pm.n))), **prm, pm.g: pm.desc.gravity}
        vals = dict(st)
        for s, e in defs:
            vals[s] = sp.Float(float(e.xreplace(vals)), 30)
        got = np.array([float(sp.sympify(e).xreplace(vals)) for e in Dq + Ddq])
        want = np.array([float(sp.sympify(e).xreplace(st)) for e in want_e])
        assert np.max(np.abs(got - want)) < 1e-12 * np.max(np.abs(want))

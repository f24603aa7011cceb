"""wip_linearization(_params): A = df/dx, B = df/dtau_w of x' = (q', M^-1 (Q - P)) against the reference.

The reference side is verify/reference/wip.forward_dynamics differentiated by
central differences (numpy, independent of derive/); plus the emitter's
structured forms (derive/codegen/structure.py) against the flat derivation.
"""
import math
import random

import numpy as np
import pytest
import sympy as sp

from verify.clib.wip import WipLib
from verify.reference import wip as R
from verify.tests.conftest import build_target


@pytest.fixture(scope="module", params=["double", "float"])
def lib(request):
    return WipLib(request.param, build_target(f"build/{request.param}/libwip.so"))


def reference_jacobians(p, x, tau, h=1e-6):
    def f(x_, tau_):
        dd = R.forward_dynamics(p, x_[:2], x_[2:], tau_)
        return np.array([x_[2], x_[3], dd[0], dd[1]])
    A = np.zeros((4, 4))
    for j in range(4):
        e = np.zeros(4)
        e[j] = h * max(1.0, abs(x[j]))
        A[:, j] = (f(x + e, tau) - f(x - e, tau)) / (2 * e[j])
    B = (f(x, tau + h) - f(x, tau - h)) / (2 * h)
    return A, B


def call(lib, model, x, tau):
    A, B = lib.ffi.new("ipc_real_t[16]"), lib.ffi.new("ipc_real_t[4]")
    q, dq = lib.arr(x[:2]), lib.arr(x[2:])
    if model is None:
        lib.lib.wip_linearization(q, dq, tau, A, B)
    else:
        lib.lib.wip_linearization_params(model, q, dq, tau, A, B)
    return np.array(list(A)).reshape(4, 4), np.array(list(B))


def test_linearization_matches_central_differences(lib, wip_params):
    p = wip_params
    model = lib.model_params(p)
    rng = np.random.default_rng(5)
    tol = 1e-6 if lib.precision == "double" else 2e-4
    for _ in range(300):
        x = np.array([rng.uniform(-1.5, 1.5), rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-30, 30)])
        tau = rng.uniform(-3, 3)
        if lib.precision == "float":
            x, tau = x.astype(np.float32).astype(float), float(np.float32(tau))
        Ar, Br = reference_jacobians(p, x, tau)
        scale = max(np.max(np.abs(Ar)), 1.0)
        for m in (None, model):
            A, B = call(lib, m, x, tau)
            assert np.max(np.abs(A - Ar)) <= tol * scale, (x, tau, A - Ar)
            assert np.max(np.abs(B - Br)) <= tol * np.max(np.abs(Br))
    A, B = call(lib, None, np.zeros(4), 0.0)
    assert A[0, 2] == A[1, 3] == 1.0 and A[0, 0] == A[2, 1] == A[3, 1] == 0.0 and B[0] == B[1] == 0.0


def test_structured_forms_equal_the_flat_derivation():
    """The emitter's intermediates (adjugate solve, (21) over d12/p1/p2, chain-rule Jacobians) give the
    same functions as kimura.forward_dynamics / inverse_dynamics and their symbolic Jacobian."""
    from derive.codegen.structure import topological
    from derive.wip import emit as E, kimura as m
    st = E.structured_dynamics({})
    A, B = E.state_jacobians()
    flat = {"fd": list(m.forward_dynamics()), "id": [m.inverse_dynamics()], "ab": A + B}
    rnd = random.Random(3)
    for _ in range(3):
        vals = {s: rnd.uniform(0.5, 2.0) for s in m.PARAMETERS}
        vals.update({m.psi: rnd.uniform(-1.5, 1.5), m.theta_w: 0.1, m.dpsi: rnd.uniform(-3, 3),
                     m.dtheta_w: rnd.uniform(-3, 3), m.tau_w: 0.4, m.ddpsi: 2.0})
        for name, (defs, outs) in st.items():
            sub = dict(vals)
            for s, e in topological(defs, outs):
                sub[s] = sp.sympify(e).xreplace(sub).evalf(30)
            for o, f in zip(outs, flat[name]):
                a = complex(sp.sympify(o).xreplace(sub).evalf(30)).real
                b = complex(sp.sympify(f).xreplace(vals).evalf(30)).real
                assert math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-14), (name, a, b)


def test_factor_numeric_collects_shared_coefficients():
    from derive.codegen.structure import factor_numeric
    a, b, c, d = sp.symbols("a b c d", real=True)
    flat = sp.Float(0.01) * a - sp.Float(0.01) * b + sp.Float(0.5) * c + 3 * d
    defs, (e,) = factor_numeric([flat])
    assert len(defs) == 1
    g, group = defs[0]
    assert sp.simplify(e.xreplace({g: group}) - flat) == 0
    assert sp.count_ops(e) + sp.count_ops(group) < sp.count_ops(flat)

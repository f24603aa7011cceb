"""The folded 2x2 solve of derive/codegen/structure.solve_linear: its form, its values, and the accuracy of
the emitted wip_forward_dynamics / wip_linearization (docs/bench_accuracy.md).

The accuracy test compiles generated/ (what ships) and SymPy's ccode of the same functions, and checks
issue 11's goal on err/(u kappa) (median over the seeds 11-20 of each seed's max, kernels.scaled_error):
ours within peers.ACCURACY_TOLERANCE of the better of SymPy with and without cse(), in double and float.
The form before (theta_w'' by Cramer over 0.001230336 - d12^2 and a reciprocal, psi'' by back
substitution through d11) fails it: fd 0.94 / 0.93 against SymPy's 0.81 / 0.78, ab 1.11 / 1.08 against
0.98 / 0.91.
"""
import random

import pytest
import sympy as sp

from derive.codegen.structure import solve_linear, topological

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def _wip_folded():
    from derive.wip import kimura as m
    from derive.wip import params as WP
    p = WP.load(ROOT / "params" / "wip.toml")
    values = m.parameter_values(p.plant)
    M = m.mass_matrix(p).xreplace(values)
    b = list((m.generalized_force(p) - m.bias_forces(p)).xreplace(values))
    return m, M, b, [m.psi, m.theta_w, m.dpsi, m.dtheta_w, m.tau_w]


def _values(defs, outs, point):
    sub = dict(point)
    for s, e in topological(defs, outs):
        sub[s] = sp.sympify(e).xreplace(sub).evalf(30)
    return [complex(sp.sympify(o).xreplace(sub).evalf(30)).real for o in outs]


def test_folded_wip_solve_form_and_values():
    m, M, b, x = _wip_folded()
    defs, outs = solve_linear(M, b, prefix="_m", variables=x)
    table = dict(defs)
    det = table[sp.Symbol("_mdet", real=True)]
    # No cancellation in the determinant: every term >= 0 for |psi| <= pi/2 (0.000750816 + 0.00015552 cos
    # psi + (0.0216 sin psi)^2), where 0.001230336 - d12^2 cancels up to 1.36 x.
    assert all(t.as_coeff_Mul()[0] > 0 for t in sp.Add.make_args(det)), det
    # psi'' (the larger diagonal entry d11) by one division by it, theta_w'' by back substitution.
    assert outs[0] == sp.Symbol("_mx0", real=True)
    assert sp.Pow(sp.Symbol("_mdet", real=True), -1) in sp.Mul.make_args(table[outs[0]])
    assert not any(isinstance(e, sp.Pow) and e.exp == -1 for e in table.values())    # no reciprocal
    flat = M.LUsolve(sp.Matrix(b))
    rnd = random.Random(7)
    for _ in range(5):
        pt = {m.psi: rnd.uniform(-3, 3), m.theta_w: 0.3, m.dpsi: rnd.uniform(-10, 10),
              m.dtheta_w: rnd.uniform(-50, 50), m.tau_w: rnd.uniform(-5, 5)}
        got = _values(defs, outs, pt)
        want = [float(f.xreplace(pt).evalf(30)) for f in flat]
        assert got == pytest.approx(want, rel=1e-12, abs=1e-12)


def test_folded_solve_other_matrix_uses_its_larger_diagonal():
    """A made-up folded system (the second diagonal entry larger, no force acting opposite on the rows):
    Cramer for x_1, back substitution for x_0, and the same values as a direct solve."""
    q, w, u = sp.symbols("q w u", real=True)
    c01 = sp.Float(0.5) * sp.cos(q) + sp.Float(0.2)
    M = sp.Matrix([[sp.Float(1.0), c01], [c01, sp.Float(3.0)]])
    b = [sp.Float(2.0) * sp.sin(q) + u, sp.Float(0.7) * w ** 2 * sp.sin(q)]
    defs, outs = solve_linear(M, b, prefix="_t", variables=[q, w, u])
    assert outs[1] == sp.Symbol("_tx1", real=True)
    flat = M.LUsolve(sp.Matrix(b))
    for pt in ({q: 0.4, w: 2.0, u: -1.0}, {q: 2.9, w: -0.3, u: 0.5}):
        assert _values(defs, outs, pt) == pytest.approx([float(f.xreplace(pt)) for f in flat], rel=1e-12)


def test_run_time_parameter_solve_keeps_the_reciprocal_form():
    """Symbolic parameters (the run-time mode): the form is unchanged (one reciprocal of the named det)."""
    from derive.wip import kimura as m
    M = m.mass_matrix()
    b = list(m.generalized_force() - m.bias_forces())
    defs, _ = solve_linear(M, b, prefix="_m", variables=[m.psi, m.theta_w, m.dpsi, m.dtheta_w, m.tau_w])
    assert sp.Symbol("_minv", real=True) in dict(defs)


@pytest.mark.parametrize("kernel", ["fd", "ab"])
def test_emitted_folded_fd_ab_as_accurate_as_sympy(kernel, tmp_path):
    pytest.importorskip("mpmath")
    from verify.bench import peers
    res = peers.run(tools=["ours", "sympy", "sympy+cse"], kernels=[kernel], modes=["folded"],
                    accuracy_only=True, work=tmp_path, generated=ROOT / "generated", log=lambda msg: None)
    for prec in ("double", "float"):
        by = {r.tool: r for r in res if r.precision == prec}
        assert all(r.ok for r in by.values()), [(t, r.reason) for t, r in by.items()]
        best = min(by["sympy"].scaled_random, by["sympy+cse"].scaled_random)
        ours = by["ours"].scaled_random
        assert ours <= peers.ACCURACY_TOLERANCE * best, (kernel, prec, ours, best)

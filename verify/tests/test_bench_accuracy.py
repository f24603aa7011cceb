"""The bench's accuracy measures (verify/bench/kernels.py): the condition of each kernel and the
condition-scaled error, against mpmath's own numerical derivatives (fast; `make bench` is the real run)."""
import math

import numpy as np
import pytest

mpmath = pytest.importorskip("mpmath")
from verify.bench import kernels as KN  # noqa: E402


def _sum_x_df_dx(f, args, n_out):
    """sum_i |a_i df_j/da_i| by mpmath.diff at 30 digits: the slow, obvious way."""
    with mpmath.workdps(30):
        a = [mpmath.mpf(float(v)) for v in args]
        tot = np.zeros(n_out)
        for i in range(len(a)):
            for j in range(n_out):
                g = lambda v: f(a[:i] + [v] + a[i + 1:])[j]   # noqa: E731
                tot[j] += abs(float(a[i] * mpmath.diff(g, a[i])))
        return tot


@pytest.mark.parametrize("name", ["id", "fd"])
def test_wip_sensitivity_is_the_sum_over_inputs_and_parameters(name):
    f = KN._id if name == "id" else KN._fd
    rand, _ = KN.states(name, 2)
    S = KN.sensitivity(name, rand)
    n_x = rand.shape[1]
    for x, s in zip(rand, S):
        want = _sum_x_df_dx(lambda a: f(a[n_x:], a[:n_x]), list(x) + list(KN._plant_values()), len(s))
        assert np.allclose(s, want, rtol=1e-9), (name, s, want)


def test_ab_sensitivity_and_complex_step_reference():
    x = KN.states("ab", 1)[0][0]
    S = KN.sensitivity("ab", x[None, :])[0]
    P = list(KN._plant_values())
    want = _sum_x_df_dx(lambda a: KN._ab(a[5:], a[:5]), list(x) + P, 20)
    assert np.allclose(S, want, rtol=1e-6)
    # The complex-step Jacobian of the reference equals mpmath's numerical one to ~30 digits.
    with mpmath.workdps(KN.DPS):
        xm, Pm = [mpmath.mpf(v) for v in x], [mpmath.mpf(v) for v in P]
        A = KN._ab(Pm, xm)
        for j in range(4):
            d = mpmath.diff(lambda v: KN._fd(Pm, xm[:j] + [v] + xm[j + 1:])[1], xm[j])
            assert abs(A[12 + j] - d) <= mpmath.mpf(10) ** -28 * (1 + abs(d))


def test_zoh_sensitivity_matches_the_matrix_exponential():
    xs = np.array([[20.0, 0.005, 3.0], [-5.0, 0.005, 3.0], [1e5, 0.005, 3.0], [0.0, 0.005, 3.0]])
    S = KN.sensitivity("zoh", xs)
    for x, s in zip(xs, S):
        assert np.allclose(s, _sum_x_df_dx(lambda a: KN._zoh(*a), x, 6), rtol=1e-9)
    # E00 = cosh(sqrt(w2) dt): at w2 = 0 it is 1 and depends on nothing to first order.
    assert S[3, 0] == 0.0 and S[3, 1] == pytest.approx(0.005)   # E01 = dt S(z): kappa 1 in dt


def test_scaled_error_counts_units_of_the_unavoidable_error():
    u = KN.UNIT_ROUNDOFF["double"]
    ref = np.array([1.0, 0.0, 2.0])
    sens = np.array([3.0, 0.0, 0.0])
    assert KN.scaled_error(ref, ref, sens, u) == 0.0                          # exact (0/0 counts as 0)
    assert KN.scaled_error([1 + 8 * u, 0.0, 2.0], ref, sens, u) == pytest.approx(2.0)   # 8u / (u (3 + 1))
    assert KN.scaled_error([1.0, 1e-300, 2.0], ref, sens, u) == math.inf      # a constant 0 that is not
    assert KN.scaled_error([math.nan, 0.0, 2.0], ref, sens, u) == math.inf
    # Near a zero the relative error blows up, the scaled one does not: f = a - b, a = b (1 + 1e-12).
    b = 1.0
    a = b * (1 + 1e-12)
    exact, computed = a - b, (a - b) * (1 + 1e-4)      # the error of rounding a and b: ~u (|a| + |b|)
    assert KN.error([computed], [exact]) == pytest.approx(1e-4)
    assert KN.scaled_error([computed], [exact], [abs(a) + abs(b)], u) < 1.0

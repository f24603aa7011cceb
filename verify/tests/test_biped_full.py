"""The seven-link biped full model in C (generated/<precision>/biped_full/) against the
independent reference (verify/reference/planar.py), physics identities, leg IK, the
backward-difference ground reaction of Takenaka Sec. 4.5, Takenaka (23), and the
Sec. 2.1 simple-model constants."""
from __future__ import annotations

import numpy as np
import pytest

from verify.clib import planar as cplanar
from verify.reference import planar as ref

# Float: inputs are rounded to float (relative 6e-8), then a few hundred
# operations of CSE'd trigonometric chains; the error is that of the rounded
# inputs propagated plus accumulated rounding, measured ~1e-6 of the output's
# scale.  Bound: 3e-5 of the scale (500 eps_float).
REL = {"double": 1e-12, "float": 3e-5}
N_RANDOM = 200


@pytest.fixture(scope="module")
def R():
    return ref.Robot(ref.BIPED_FULL)


def lib(precision):
    return cplanar.biped_full(precision)


def states(R, n, seed=1):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = R.q_ref + rng.normal(0.0, 0.4, R.n)
        q[0] = rng.uniform(-1, 1)
        yield q, rng.normal(0.0, 2.0, R.n), rng.normal(0.0, 10.0, R.n), rng.uniform(-0.5, 0.5)


def rel_err(c, r):
    c, r = np.asarray(c, float).ravel(), np.asarray(r, float).ravel()
    return np.max(np.abs(c - r)) / max(np.max(np.abs(r)), 1e-300)


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_equals_reference(R, precision):
    L = lib(precision)
    worst = {}

    def rec(name, c, r):
        worst[name] = max(worst.get(name, 0.0), rel_err(c, r))

    for q, dq, ddq, xP in states(R, N_RANDOM):
        if precision == "float":      # compare with the reference at the float-rounded inputs
            q, dq, ddq, xP = (np.float32(x).astype(float) for x in (q, dq, ddq, xP))
        rec("mass_matrix", L.call("biped_full_mass_matrix", q)[0], R.mass_matrix(q))
        rec("bias", L.call("biped_full_bias", q, dq)[0], R.bias(q, dq))
        rec("inverse_dynamics", L.call("biped_full_inverse_dynamics", q, dq, ddq)[0], R.inverse_dynamics(q, dq, ddq))
        u = ddq[3:] * 5.0
        dd, st = L.call("biped_full_forward_dynamics", q, dq, u)
        assert st == 0
        rec("forward_dynamics", dd, R.forward_dynamics(q, dq, u))
        rec("energy", L.call("biped_full_energy", q, dq)[0], R.energy(q, dq))
        rec("ground_reaction", L.call("biped_full_ground_reaction", q, dq, ddq, xP, 0.0)[0],
            R.ground_reaction(q, dq, ddq, (xP, 0.0)))
        rec("momentum", L.call("biped_full_momentum", q, dq, xP, 0.1)[0], R.momentum(q, dq, (xP, 0.1)))
        fr = R.frames(q)
        rec("frames", L.call("biped_full_frames", q)[0], np.concatenate([fr[b] for b in ref.LINKS]))
        cs = R.com_states(q)
        rec("coms", L.call("biped_full_coms", q)[0], np.concatenate([cs[b][0] for b in ref.LINKS]))
        rec("cog", L.call("biped_full_cog", q)[0], R.cog(q))
        rec("feet", L.call("biped_full_feet", q)[0], np.concatenate([fr["foot_0"], fr["foot_1"]]))
        rec("pseudo_angular_momentum", L.call("biped_full_pseudo_angular_momentum", q)[0],
            ref.pseudo_angular_momentum(R, q))
        names = ["foot_0.heel", "foot_0.sole", "foot_0.toe", "foot_1.heel", "foot_1.sole", "foot_1.toe",
                 "shank_0.distal", "shank_1.distal", "thigh_0.distal", "thigh_1.distal"]
        pts = L.call("biped_full_points", q)[0].reshape(-1, 2)
        assert pts.shape[0] == len(names)
        header = (cplanar.ROOT / "generated" / precision / "biped_full" / "biped_full.h").read_text()
        order = header.split("@param[out] points[")[1].split("(x, z) of ")[1].split(" [m]")[0].split(", ")
        rec("points", pts, np.array([R.point(q, n) for n in order]))
    print(precision, {k: f"{v:.2e}" for k, v in worst.items()})
    for k, v in worst.items():
        assert v < REL[precision], (k, v)


def test_backward_difference_c_equals_reference(R):
    L = lib("double")
    for q, dq, ddq, xP in states(R, 50, seed=3):
        dt = 0.005
        q0, q1 = q - 2 * dt * dq, q - dt * dq + 0.5 * dt * dt * ddq
        c = L.call("biped_full_ground_reaction_bd", q0, q1, q, dt, xP, 0.0)[0]
        r = ref.ground_reaction_bd(R, q0, q1, q, dt, (xP, 0.0))
        assert rel_err(c, r) < 1e-9      # second differences over dt^2 amplify rounding by ~1/dt^2 ~ 4e4


def test_mass_matrix_spd_and_equal_to_dtau_dddq(R):
    L = lib("double")
    worst = 0.0
    for q, dq, ddq, _ in states(R, 50, seed=4):
        M = L.call("biped_full_mass_matrix", q)[0].reshape(9, 9)
        assert np.max(np.abs(M - M.T)) <= 1e-14 * np.max(np.abs(M))
        assert np.linalg.eigvalsh(M).min() > 0
        tau0 = L.call("biped_full_inverse_dynamics", q, dq, np.zeros(9))[0]
        for k in range(9):        # the inverse dynamics is affine in q'': column k is d tau / d q''_k
            e = np.eye(9)[k]
            col = L.call("biped_full_inverse_dynamics", q, dq, e)[0] - tau0
            worst = max(worst, np.max(np.abs(col - M[:, k])) / np.max(np.abs(M)))
    assert worst < 1e-12, worst


def rk4(f, x, dt):
    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def test_energy_conserved_in_free_flight(R):
    """No damping in the biped: a zero-input forward simulation (free floating) keeps T + U."""
    L = lib("double")
    rng = np.random.default_rng(5)
    x = np.concatenate([R.q_ref + rng.normal(0, 0.2, 9), rng.normal(0, 1.0, 9)])

    def f(x):
        dd, st = L.call("biped_full_forward_dynamics", x[:9], x[9:], np.zeros(6))
        assert st == 0
        return np.concatenate([x[9:], dd])

    E0 = sum(L.call("biped_full_energy", x[:9], x[9:])[0])
    drift = []
    for dt in (2e-3, 1e-3):
        y = x.copy()
        for _ in range(int(0.2 / dt)):
            y = rk4(f, y, dt)
        drift.append(abs(sum(L.call("biped_full_energy", y[:9], y[9:])[0]) - E0) / abs(E0))
    assert drift[1] < 1e-7, drift
    assert drift[1] < drift[0] / 8 or drift[1] < 1e-12    # RK4: the residual is integration error


def test_standing_still_and_ballistic(R):
    L = lib("double")
    g, m = R.g, R.m_total
    rng = np.random.default_rng(6)
    for _ in range(20):
        q = R.q_ref + rng.normal(0, 0.3, 9)
        c = L.call("biped_full_cog", q)[0]
        F = L.call("biped_full_ground_reaction", q, np.zeros(9), np.zeros(9), c[0], 0.0)[0]
        assert abs(F[0]) < 1e-12 and abs(F[1] - m * g) < 1e-11 and abs(F[2]) < 1e-11, F
        # rigid ballistic motion: joints locked, CoG on a parabola, constant pitch rate w
        w = rng.normal(0, 2)
        dq = np.zeros(9)
        dq[2] = w
        dq[:2] = rng.normal(0, 1, 2)
        r = np.asarray(c) - q[:2]            # CoG relative to the base (rigid body)
        ddq = np.zeros(9)
        ddq[:2] = np.array([0.0, -g]) + w * w * r     # base = CoG - r(theta): its acceleration
        F = L.call("biped_full_ground_reaction", q, dq, ddq, rng.normal(), rng.normal())[0]
        assert np.max(np.abs(F)) < 1e-10, F
        # and any zero-input (free-floating) motion demands no ground reaction either
        dq = rng.normal(0, 1.5, 9)
        dd, _ = L.call("biped_full_forward_dynamics", q, dq, np.zeros(6))
        F = L.call("biped_full_ground_reaction", q, dq, dd, 0.3, 0.0)[0]
        assert np.max(np.abs(F)) < 1e-9, F


def test_static_torques_equal_gravity_by_virtual_work(R):
    """Q(q, 0, 0) = dU/dq, U from the reference's CoM heights by central differences."""
    L = lib("double")
    rng = np.random.default_rng(8)
    for _ in range(10):
        q = R.q_ref + rng.normal(0, 0.3, 9)
        Q = L.call("biped_full_inverse_dynamics", q, np.zeros(9), np.zeros(9))[0]
        eps = 1e-6
        dU = np.array([(R.energy(q + eps * e, np.zeros(9))[1] - R.energy(q - eps * e, np.zeros(9))[1]) / (2 * eps)
                       for e in np.eye(9)])
        assert np.max(np.abs(Q - dU)) < 1e-6 * np.max(np.abs(dU)), (Q, dU)


def test_backward_difference_converges_to_analytic_first_order(R):
    """Takenaka Sec. 4.5: backward differences of a smooth gait approach the analytic
    ground reaction as dt -> 0 with order 1 (the second difference is centred at k-1)."""
    L = lib("double")
    rng = np.random.default_rng(9)
    amp, om, ph = rng.uniform(0.05, 0.2, 9), rng.uniform(2, 8, 9), rng.uniform(0, 6, 9)
    qf = lambda t: R.q_ref + amp * np.sin(om * t + ph)
    t = 0.3
    dq = amp * om * np.cos(om * t + ph)
    ddq = -amp * om ** 2 * np.sin(om * t + ph)
    exact = L.call("biped_full_ground_reaction", qf(t), dq, ddq, 0.05, 0.0)[0]
    errs = []
    dts = [4e-3, 2e-3, 1e-3, 5e-4]
    for dt in dts:
        bd = L.call("biped_full_ground_reaction_bd", qf(t - 2 * dt), qf(t - dt), qf(t), dt, 0.05, 0.0)[0]
        errs.append(np.max(np.abs(bd - exact)))
    orders = [np.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]
    print("BD errors", errs, "orders", orders)
    assert all(0.9 < p < 1.1 for p in orders), orders
    assert errs[-1] < 1e-2 * np.max(np.abs(exact))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_leg_ik(R, precision):
    L = lib(precision)
    rng = np.random.default_rng(10)
    worst = 0.0
    tol = 1e-12 if precision == "double" else 2e-6
    for _ in range(500):
        body = np.array([rng.uniform(-0.3, 0.3), rng.uniform(0.3, 0.8), rng.uniform(-0.6, 0.6)])
        D = rng.uniform(0.02, 0.6 * np.cos(0.01))
        a = rng.uniform(-1.3, 1.3)
        foot = np.array([body[0] - D * np.sin(a), body[1] - D * np.cos(a), rng.uniform(-0.8, 0.8)])
        if precision == "float":
            body, foot = np.float32(body).astype(float), np.float32(foot).astype(float)
        j, st = L.call("biped_full_leg_ik", body, foot)
        assert st == 0 and j[1] > 0
        q = np.concatenate([body, j, j])
        worst = max(worst, np.max(np.abs(R.frames(q)["foot_0"] - foot)))
        if precision == "double":
            assert np.max(np.abs(j - ref.leg_ik(body, foot, 0.3, 0.3))) < 1e-9
    print(precision, "IK FK error", worst)
    assert worst < tol
    # out of reach: status, finite outputs, stretched leg towards the foot, foot pitch met
    body, far = np.array([0.0, 0.7, 0.2]), np.array([0.2, 0.0, 0.1])
    j, st = L.call("biped_full_leg_ik", body, far)
    assert st == int(L.defines["BIPED_FULL_IK_OUT_OF_REACH"]) and np.all(np.isfinite(j)) and j[1] == 0
    assert body[2] + j.sum() == pytest.approx(far[2], abs=1e-6)
    # nearly stretched
    foot = np.array([0.0, 0.7 - 0.6 * np.cos(2e-4), 0.0])
    j, st = L.call("biped_full_leg_ik", np.array([0.0, 0.7, 0.0]), foot)
    assert st == int(L.defines["BIPED_FULL_IK_STRETCHED"]) and np.all(np.isfinite(j))
    # non-finite input
    j, st = L.call("biped_full_leg_ik", np.array([np.nan, 0.7, 0.0]), foot)
    assert st == int(L.defines["BIPED_FULL_IK_ERR_ARGUMENT"]) and np.all(j == 0)


def test_simple_model_constants(R):
    """Takenaka Sec. 2.1: the generated constants (exact derivatives, derive/) equal the
    reference (feet-held Jacobians of its own kinematics)."""
    L = lib("double")
    r = ref.simple_constants(R)
    d = {k: float(L.defines["BIPED_FULL_H_PEND" if k == "h" else f"BIPED_FULL_{k.upper()}"].strip("()")) for k in r}
    print({k: f"{v:.6g}" for k, v in d.items()})
    for k in r:
        assert d[k] == pytest.approx(r[k], rel=1e-12, abs=1e-14), k
    assert d["m_pend"] + d["m_sup"] + d["m_swg"] == pytest.approx(d["m_total"], rel=1e-15)
    # I_wheel by its definition, on the C: tilt with the CoG kept, the moment per theta_b''
    assert 0 < d["I_wheel"] < sum(b["I"] + b["m"] * 1.0 for b in R.bodies.values())


def test_linearization_equals_reference_differences(R):
    """A = df/dx, B = df/du of the C against central differences of the reference's forward dynamics."""
    L = lib("double")
    rng = np.random.default_rng(11)
    q, dq, u = R.q_ref + rng.normal(0, 0.2, 9), rng.normal(0, 1, 9), rng.normal(0, 5, 6)
    A, B, st = L.call("biped_full_linearize", q, dq, u)
    assert st == 0
    A, B = A.reshape(18, 18), B.reshape(18, 6)
    f = lambda x, uu: np.concatenate([x[9:], R.forward_dynamics(x[:9], x[9:], uu)])
    x = np.concatenate([q, dq])
    eps = 1e-6
    An = np.array([(f(x + eps * e, u) - f(x - eps * e, u)) / (2 * eps) for e in np.eye(18)]).T
    Bn = np.array([(f(x, u + eps * e) - f(x, u - eps * e)) / (2 * eps) for e in np.eye(6)]).T
    assert np.max(np.abs(A - An)) < 1e-6 * np.max(np.abs(An)), np.max(np.abs(A - An))
    assert np.max(np.abs(B - Bn)) < 1e-6 * np.max(np.abs(Bn))


@pytest.mark.parametrize("precision", ["double", "float"])
def test_all_headers_of_the_module_include_together(tmp_path, precision):
    """biped_full_constants.h, biped_full.h and biped_full_model.h in one translation unit,
    in either order: no macro of one header may be another's include guard."""
    import subprocess
    from pathlib import Path
    root = Path(__file__).resolve().parents[2]
    inc = root / "generated" / precision
    for order in (("biped_full_constants.h", "biped_full.h", "biped_full_model.h"),
                  ("biped_full.h", "biped_full_model.h", "biped_full_constants.h")):
        src = tmp_path / "both.c"
        src.write_text("".join(f'#include "{h}"\n' for h in order) +
                       "double use(const ipc_real_t q[9]);\n"
                       "double use(const ipc_real_t q[9]) { ipc_real_t c[2]; biped_full_cog(q, c);"
                       " return (double)(c[0] + BIPED_FULL_H_PEND); }\n")
        r = subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-fsyntax-only",
                            f"-I{inc}", f"-I{inc / 'biped_full'}", str(src)], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr


@pytest.mark.parametrize("precision", ["double", "float"])
def test_c_never_ok_with_non_finite_outputs(R, precision):
    """biped_full_forward_dynamics / _linearize: BIPED_FULL_ERR_NUMERIC with the outputs unwritten
    (the wrapper's zeroed buffers stay 0) when q'' or A, B would not be finite (huge or NaN q', u);
    BIPED_FULL_ERR_SINGULAR with all NaN for a NaN q; OK with finite outputs otherwise.  The leg IK's
    domain |entry| <= BIPED_FULL_IK_POSE_MAX: ERR_ARGUMENT and joints 0 exactly outside it."""
    L = lib(precision)
    num, sing = int(L.defines["BIPED_FULL_ERR_NUMERIC"]), int(L.defines["BIPED_FULL_ERR_SINGULAR"])
    big = 1e200 if precision == "double" else 1e30         # its square overflows
    huge = 0.5 * float(np.finfo(np.float64 if precision == "double" else np.float32).max)   # M^-1 u overflows
    q, dq, u = R.q_ref, np.zeros(9), np.zeros(6)
    for dq_bad, u_bad in ((dq + big, u), (dq + np.nan, u), (dq, u + huge), (dq, u + np.inf)):
        dd, st = L.call("biped_full_forward_dynamics", q, dq_bad, u_bad)
        assert st == num and np.all(dd == 0), (dq_bad[0], u_bad[0], st, dd)
        A, B, st = L.call("biped_full_linearize", q, dq_bad, u_bad)
        assert st == num and np.all(A == 0) and np.all(B == 0)
    dd, st = L.call("biped_full_forward_dynamics", q + np.nan, dq, u)
    assert st == sing and np.all(np.isnan(dd))
    A, B, st = L.call("biped_full_linearize", q + np.nan, dq, u)
    assert st == sing and np.all(np.isnan(A)) and np.all(np.isnan(B))
    dd, st = L.call("biped_full_forward_dynamics", q, dq + 3.0, u + 10.0)
    assert st == 0 and np.all(np.isfinite(dd))
    # leg IK: inside the domain every status but ERR_ARGUMENT, finite joints; outside ERR_ARGUMENT, zeros
    pose_max = float(L.defines["BIPED_FULL_IK_POSE_MAX"].strip("()f"))
    assert pose_max == 1e6
    foot = np.array([0.0, 0.1, 0.0])
    for x, expect_arg in ((0.9 * pose_max, False), (-pose_max, False), (1.01 * pose_max, True), (1e30, True),
                          (np.inf, True)):
        for body in (np.array([x, 0.7, 0.0]), np.array([0.0, 0.7, x])):
            j, st = L.call("biped_full_leg_ik", body, foot)
            assert np.all(np.isfinite(j))
            if expect_arg:
                assert st == int(L.defines["BIPED_FULL_IK_ERR_ARGUMENT"]) and np.all(j == 0)
            else:
                assert st != int(L.defines["BIPED_FULL_IK_ERR_ARGUMENT"])


def test_c_linearize_numeric_where_forward_dynamics_is_finite(R):
    """Float: a finite q'' can still give A, B entries that overflow (the Jacobians carry q'^2 and
    q'' q'): biped_full_linearize then returns BIPED_FULL_ERR_NUMERIC with A, B unwritten."""
    L = lib("float")
    num = int(L.defines["BIPED_FULL_ERR_NUMERIC"])
    rng = np.random.default_rng(1)
    hits = 0
    for _ in range(3000):
        q = R.q_ref + rng.normal(0, 0.5, 9)
        dq = rng.normal(0, 1, 9) * 10 ** rng.uniform(0, 21)
        u = rng.normal(0, 1, 6) * 10 ** rng.uniform(0, 38)
        _, st = L.call("biped_full_forward_dynamics", q, dq, u)
        A, B, st2 = L.call("biped_full_linearize", q, dq, u)
        if st2 == 0:
            assert st == 0 and np.all(np.isfinite(A)) and np.all(np.isfinite(B))
        elif st == 0:
            assert st2 == num and np.all(A == 0) and np.all(B == 0)
            hits += 1
    assert hits >= 1

"""cffi bindings of the host library build/<precision>/libwip.so.

The declarations mirror generated/<precision>/wip/*.h and runtime_c/wip/*.h;
a mismatch shows up as failing tests, not silently (cffi checks nothing, so
tests compare every function against the reference).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import cffi

ROOT = Path(__file__).resolve().parents[1]

CDEF = """
typedef {real} ipc_real_t;
void wip_forward_dynamics(const ipc_real_t q[2], const ipc_real_t dq[2], const ipc_real_t tau_w, ipc_real_t ddq[2]);
int wip_inverse_dynamics(const ipc_real_t psi, const ipc_real_t dpsi, const ipc_real_t dtheta_w, const ipc_real_t ddpsi, ipc_real_t *tau_w);
int wip_constraint(const ipc_real_t psi, const ipc_real_t dpsi, const ipc_real_t ddpsi, ipc_real_t *ddtheta_w);
void wip_generalized_forces(const ipc_real_t q[2], const ipc_real_t dq[2], const ipc_real_t ddq[2], ipc_real_t Q[2]);
void wip_mass_matrix(const ipc_real_t q[2], ipc_real_t M[4]);
void wip_total_energy(const ipc_real_t q[2], const ipc_real_t dq[2], ipc_real_t *energy);
int wip_trajectory_order5(const ipc_real_t t, const ipc_real_t psi_0, const ipc_real_t t_f, ipc_real_t psi[3]);
int wip_trajectory_order6(const ipc_real_t t, const ipc_real_t psi_0, const ipc_real_t t_f, ipc_real_t psi[3]);
typedef struct {{ ipc_real_t q[2]; ipc_real_t dq[2]; }} wip_plant_state_t;
typedef struct {{ ipc_real_t M_g, m_w, l_g, r_w, I_yy, I_wa, I_ra, gamma, c_w, g; }} wip_model_params_t;
void wip_forward_dynamics_params(const wip_model_params_t *mp, const ipc_real_t q[2], const ipc_real_t dq[2], const ipc_real_t tau_w, ipc_real_t ddq[2]);
int wip_inverse_dynamics_params(const wip_model_params_t *mp, const ipc_real_t psi, const ipc_real_t dpsi, const ipc_real_t dtheta_w, const ipc_real_t ddpsi, ipc_real_t *tau_w);
int wip_constraint_params(const wip_model_params_t *mp, const ipc_real_t psi, const ipc_real_t dpsi, const ipc_real_t ddpsi, ipc_real_t *ddtheta_w);
void wip_generalized_forces_params(const wip_model_params_t *mp, const ipc_real_t q[2], const ipc_real_t dq[2], const ipc_real_t ddq[2], ipc_real_t Q[2]);
void wip_mass_matrix_params(const wip_model_params_t *mp, const ipc_real_t q[2], ipc_real_t M[4]);
void wip_total_energy_params(const wip_model_params_t *mp, const ipc_real_t q[2], const ipc_real_t dq[2], ipc_real_t *energy);
void wip_plant_rk4(wip_plant_state_t *x, ipc_real_t tau_w, ipc_real_t dt);
void wip_double_motor(ipc_real_t tau_w, ipc_real_t motor_speed, ipc_real_t voltage[4]);
"""

STATUS = {"WIP_OK": 0, "WIP_ERR_DOMAIN": 1, "WIP_ERR_ARGUMENT": 2}


class WipLib:
    def __init__(self, precision: str, path: Path | None = None):
        self.precision = precision
        self.ffi = cffi.FFI()
        self.ffi.cdef(CDEF.format(real=precision))
        self.lib = self.ffi.dlopen(str(path or ROOT / "build" / precision / "libwip.so"))

    def arr(self, values):
        return self.ffi.new(f"ipc_real_t[{len(values)}]", list(values))

    def out(self, n=1):
        return self.ffi.new(f"ipc_real_t[{n}]")

    def model_params(self, p):
        """A wip_model_params_t from a reference Params (or anything with the Table 2 fields)."""
        mp = self.ffi.new("wip_model_params_t *")
        for name in ("M_g", "m_w", "l_g", "r_w", "I_yy", "I_wa", "I_ra", "gamma", "c_w", "g"):
            setattr(mp, name, getattr(p, name))
        return mp

    def forward_dynamics_params(self, mp, q, dq, tau):
        o = self.out(2)
        self.lib.wip_forward_dynamics_params(mp, self.arr(q), self.arr(dq), tau, o)
        return [o[0], o[1]]

    def inverse_dynamics_params(self, mp, psi, dpsi, dth, ddpsi):
        o = self.out()
        st = self.lib.wip_inverse_dynamics_params(mp, psi, dpsi, dth, ddpsi, o)
        return st, o[0]

    def constraint_params(self, mp, psi, dpsi, ddpsi):
        o = self.out()
        st = self.lib.wip_constraint_params(mp, psi, dpsi, ddpsi, o)
        return st, o[0]

    def total_energy_params(self, mp, q, dq):
        o = self.out()
        self.lib.wip_total_energy_params(mp, self.arr(q), self.arr(dq), o)
        return o[0]

    def mass_matrix_params(self, mp, q):
        o = self.out(4)
        self.lib.wip_mass_matrix_params(mp, self.arr(q), o)
        return [[o[0], o[1]], [o[2], o[3]]]

    def forward_dynamics(self, q, dq, tau):
        o = self.out(2)
        self.lib.wip_forward_dynamics(self.arr(q), self.arr(dq), tau, o)
        return [o[0], o[1]]

    def inverse_dynamics(self, psi, dpsi, dth, ddpsi):
        o = self.out()
        st = self.lib.wip_inverse_dynamics(psi, dpsi, dth, ddpsi, o)
        return st, o[0]

    def constraint(self, psi, dpsi, ddpsi):
        o = self.out()
        st = self.lib.wip_constraint(psi, dpsi, ddpsi, o)
        return st, o[0]

    def generalized_forces(self, q, dq, ddq):
        o = self.out(2)
        self.lib.wip_generalized_forces(self.arr(q), self.arr(dq), self.arr(ddq), o)
        return [o[0], o[1]]

    def mass_matrix(self, q):
        o = self.out(4)
        self.lib.wip_mass_matrix(self.arr(q), o)
        return [[o[0], o[1]], [o[2], o[3]]]

    def total_energy(self, q, dq):
        o = self.out()
        self.lib.wip_total_energy(self.arr(q), self.arr(dq), o)
        return o[0]

    def trajectory(self, order, t, psi_0, t_f):
        o = self.out(3)
        fn = {5: self.lib.wip_trajectory_order5, 6: self.lib.wip_trajectory_order6}[order]
        st = fn(t, psi_0, t_f, o)
        return st, (o[0], o[1], o[2])

    def rk4(self, x, tau, dt):
        s = self.ffi.new("wip_plant_state_t *")
        s.q[0], s.q[1], s.dq[0], s.dq[1] = x
        self.lib.wip_plant_rk4(s, tau, dt)
        return [s.q[0], s.q[1], s.dq[0], s.dq[1]]

    def double_motor(self, tau, speed):
        o = self.out(4)
        self.lib.wip_double_motor(tau, speed, o)
        return [o[i] for i in range(4)]


@lru_cache(maxsize=None)
def load(precision: str) -> WipLib:
    return WipLib(precision)

"""cffi bindings of the host library build/<precision>/libwip.so.

The declarations are read from generated/<precision>/wip/*.h and
runtime_c/wip/*.h (cffi's ABI mode checks nothing itself, so they are not
typed a second time here).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import re

import cffi

ROOT = Path(__file__).resolve().parents[2]

def _strip_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/", "", text, flags=re.S)


def _struct(text: str, name: str) -> str:
    m = re.search(r"typedef struct \{[^{}]*\} " + name + ";", text)
    assert m, f"no typedef {name}"
    return _strip_comments(m.group(0))


def _prototypes(text: str, names=None) -> list[str]:
    """One-line prototypes ``int|void wip_name(...);`` of a header."""
    found = re.findall(r"^((?:void|int) (wip_\w+)\(.*\);)$", text, flags=re.M)
    return [proto for proto, name in found if names is None or name in names]


def cdef(precision: str) -> str:
    """The declarations, read from the headers themselves, so they cannot drift."""
    gen = ROOT / "generated" / precision / "wip"
    plant = (ROOT / "runtime_c" / "wip" / "wip_plant.h").read_text()
    controller = (ROOT / "runtime_c" / "wip" / "wip_controller.h").read_text()
    params_h = (gen / "wip_dynamics_params.h").read_text()
    parts = [f"typedef {precision} ipc_real_t;", _struct(params_h, "wip_model_params_t"),
             _struct(params_h, "wip_model_t"),
             _struct(plant, "wip_plant_state_t")]
    for h in ("wip_dynamics.h", "wip_dynamics_params.h", "wip_trajectory.h", "wip_exact.h"):
        parts += _prototypes((gen / h).read_text())
    parts += _prototypes((ROOT / "runtime_c" / "wip" / "wip_stop.h").read_text())
    parts += [_struct(controller, n) for n in ("wip_controller_config_t", "wip_sensors_t", "wip_controller_t",
                                                "wip_output_t")]
    parts += _prototypes(plant, {"wip_plant_rk4"}) + _prototypes(controller, {"wip_double_motor"})
    parts += [p.replace("\n", " ") for p in re.findall(r"^int wip_controller_\w+\([^;]*\);", controller, flags=re.M)]
    return "\n".join(parts)


STATUS = {"WIP_OK": 0, "WIP_ERR_DOMAIN": 1, "WIP_ERR_ARGUMENT": 2, "WIP_ERR_NUMERIC": 3}


class WipLib:
    def __init__(self, precision: str, path: Path | None = None):
        self.precision = precision
        self.ffi = cffi.FFI()
        self.ffi.cdef(cdef(precision))
        self.lib = self.ffi.dlopen(str(path or ROOT / "build" / precision / "libwip.so"))

    def arr(self, values):
        return self.ffi.new(f"ipc_real_t[{len(values)}]", list(values))

    def out(self, n=1):
        return self.ffi.new(f"ipc_real_t[{n}]")

    def raw_params(self, p, **over):
        """A wip_model_params_t from a reference Params (or anything with the Table 2 fields)."""
        mp = self.ffi.new("wip_model_params_t *")
        for name in ("M_g", "m_w", "l_g", "r_w", "I_yy", "I_wa", "I_ra", "gamma", "c_w", "g"):
            setattr(mp, name, over.get(name, getattr(p, name)))
        return mp

    def prepare(self, mp):
        """(status, wip_model_t) of wip_model_prepare for a raw parameter struct."""
        model = self.ffi.new("wip_model_t *")
        return self.lib.wip_model_prepare(mp, model), model

    def model_params(self, p):
        """The prepared wip_model_t the _params kernels take, for a valid parameter set."""
        st, model = self.prepare(self.raw_params(p))
        assert st == STATUS["WIP_OK"], f"wip_model_prepare: status {st}"
        return model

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

"""Load build/<precision>/libbiped.so with cffi and wrap the BIPED C API.

The cdef mirrors runtime_c/biped/biped_comp.h and the generated
biped_kernels.h; load() checks the struct sizes against the library's
biped_comp_sizes(), so a layout drift fails loudly.
"""
from __future__ import annotations

import re
from functools import lru_cache
from pathlib import Path

import cffi

ROOT = Path(__file__).resolve().parents[2]

INPUT_FIELDS = ["x_zmp", "F_z", "ddz_pend", "x_body", "theta_body", "M_full", "F_full",
                "F_min", "F_max", "M_min", "M_max"]
OUTPUT_REAL = ["x_body_mdfd", "theta_body_mdfd", "x_zmp", "F_mdfd", "M_mdfd", "M_pend", "M_wheel", "F_pend",
               "M_pend_stab", "M_wheel_stab", "M_pend_stab_ltd", "M_wheel_stab_ltd",
               "F_total_unltd", "M_total_unltd", "F_total_ltd", "M_total_ltd", "F_bias_pred", "x_target",
               "x_pend", "v_pend", "theta_wheel", "omega_wheel", "K_x", "K_v", "alpha_still",
               "q_E", "q_E_next", "M_err", "M_pert", "F_pert"]

CONFIG_FIELDS = ["m_pend", "h", "g", "I_wheel", "C_wheel", "dt", "T_conv", "T_target", "kp_wheel", "kd_wheel", "K_M",
                 "x_pend_max", "theta_wheel_max"]

CDEF = """
typedef {ctype} ipc_real_t;
typedef struct {{
    ipc_real_t {config};
    int32_t F_bias_current;
    int32_t fb_model;
    int32_t stab_lqr;
    ipc_real_t K_lqr[8];
    ipc_real_t K_int;
}} biped_comp_config_t;
typedef struct {{
    int32_t n;
    ipc_real_t ddz[{N}];
    ipc_real_t r[{N1}][2];
    ipc_real_t alpha_still[{N}];
    ipc_real_t K_x[{N}];
    ipc_real_t K_v[{N}];
}} biped_gait_plan_t;
typedef struct {{
    biped_comp_config_t cfg;
    ipc_real_t inv_hm, decay, lpf_a;
    int32_t mode, planned, k, active, fault;
    biped_gait_plan_t curr;
    biped_gait_plan_t cyc;
    ipc_real_t lambda_p, lambda_q, gamma_p, gamma_q;
    ipc_real_t x_pend, v_pend, theta_wheel, omega_wheel;
    ipc_real_t lpf, integral, F_bias_prev, F_pend_prev;
    ipc_real_t x_pend_prev, theta_wheel_prev, M_pend_prev, M_wheel_prev;
    ipc_real_t x_err_int;
    ipc_real_t x_pend_max, v_pend_max, theta_wheel_max, omega_wheel_max;
    uint32_t steps;
}} biped_comp_t;
typedef struct {{
    ipc_real_t {inputs};
}} biped_comp_input_t;
typedef struct {{
    ipc_real_t {outputs};
    int32_t limited;
    int32_t status;
}} biped_comp_output_t;
void biped_comp_default_config(biped_comp_config_t *cfg);
int biped_comp_init(biped_comp_t *st, int32_t mode, const biped_comp_config_t *cfg);
int biped_comp_plan(biped_comp_t *st, const ipc_real_t *ddz_curr, int32_t n_curr,
                    const ipc_real_t *ddz_cyc, int32_t n_cyc);
void biped_comp_pose(const biped_comp_t *st, ipc_real_t x_body, ipc_real_t theta_body,
                     ipc_real_t *x_body_mdfd, ipc_real_t *theta_body_mdfd);
void biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                          ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next,
                          ipc_real_t *theta_body_mdfd_next);
int biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out);
void biped_comp_sizes(size_t sizes[4]);
void biped_zoh(const ipc_real_t w2, const ipc_real_t dt, const ipc_real_t inv_hm, ipc_real_t A[4], ipc_real_t B[2]);
void biped_zoh_series(const ipc_real_t w2, const ipc_real_t dt, const ipc_real_t inv_hm, ipc_real_t A[4], ipc_real_t B[2]);
void biped_zoh_hyperbolic(const ipc_real_t w2, const ipc_real_t dt, const ipc_real_t inv_hm, ipc_real_t A[4], ipc_real_t B[2]);
void biped_zoh_trigonometric(const ipc_real_t w2, const ipc_real_t dt, const ipc_real_t inv_hm, ipc_real_t A[4], ipc_real_t B[2]);
void biped_pend_accel(const ipc_real_t x_pend, const ipc_real_t ddz_pend, const ipc_real_t M_pend,
                      const ipc_real_t m_pend, const ipc_real_t h, const ipc_real_t g, ipc_real_t *ddx_pend);
void biped_pend_force(const ipc_real_t x_pend, const ipc_real_t ddz_pend, const ipc_real_t M_pend,
                      const ipc_real_t m_pend, const ipc_real_t h, const ipc_real_t g, ipc_real_t *F_pend);
void biped_wheel_step(const ipc_real_t wheel[2], const ipc_real_t M_wheel, const ipc_real_t I_wheel,
                      const ipc_real_t dt, ipc_real_t wheel_next[2]);
void biped_wheel_stab(const ipc_real_t wheel[2], const ipc_real_t kp_wheel, const ipc_real_t kd_wheel,
                      ipc_real_t *M_wheel_stab);
void biped_cyc_eigen(const ipc_real_t phi[4], ipc_real_t lambda_pq[2], ipc_real_t gamma_pq[2], ipc_real_t *disc);
void biped_gains(const ipc_real_t r_k[2], const ipc_real_t r_k1[2], const ipc_real_t B[2], const ipc_real_t decay,
                 ipc_real_t *alpha_still, ipc_real_t *K_x, ipc_real_t *K_v);
void biped_limiter_2d(const ipc_real_t F_unltd, const ipc_real_t M_unltd, const ipc_real_t range[4],
                      const ipc_real_t h, ipc_real_t out[4]);
void biped_target_lpf(const ipc_real_t y, const ipc_real_t u, const ipc_real_t a, ipc_real_t *y_next);
void biped_wheel_shift(const ipc_real_t theta_wheel, const ipc_real_t C_wheel, ipc_real_t *x_wheel);
void biped_matmul2(const ipc_real_t P[4], const ipc_real_t A[4], ipc_real_t PA[4]);
void biped_row_step(const ipc_real_t r_next[2], const ipc_real_t A[4], ipc_real_t r[2]);
void biped_allowed_ranges(const ipc_real_t F_z, const ipc_real_t x_zmp, const ipc_real_t sup_min,
                          const ipc_real_t sup_max, const ipc_real_t w_mu, const ipc_real_t margin,
                          ipc_real_t range[4]);
"""


def max_steps(precision: str) -> int:
    text = (ROOT / "generated" / precision / "biped" / "biped_params.h").read_text()
    return int(re.search(r"#define BIPED_MAX_STEPS (\d+)", text).group(1))


@lru_cache(maxsize=None)
def load(precision: str = "double"):
    """(ffi, lib) for build/<precision>/libbiped.so (built by `make`)."""
    ffi = cffi.FFI()
    n = max_steps(precision)
    ffi.cdef(CDEF.format(ctype="double" if precision == "double" else "float", N=n, N1=n + 1,
                         inputs=", ".join(INPUT_FIELDS), outputs=", ".join(OUTPUT_REAL),
                         config=", ".join(CONFIG_FIELDS)))
    lib = ffi.dlopen(str(ROOT / "build" / precision / "libbiped.so"))
    sizes = ffi.new("size_t[4]")
    lib.biped_comp_sizes(sizes)
    mine = [ffi.sizeof("biped_comp_t"), ffi.sizeof("biped_comp_input_t"), ffi.sizeof("biped_comp_output_t"),
            ffi.sizeof("biped_comp_config_t")]
    if list(sizes) != mine:
        raise RuntimeError(f"cdef out of date: library sizes {list(sizes)}, cdef {mine}")
    return ffi, lib


class CStage:
    """One compensation stage in C (mirror of verify.reference.biped.Stage)."""

    def __init__(self, precision: str = "double", mode: int = 0, **config):
        """config: fields of biped_comp_config_t overriding biped_comp_default_config()."""
        self.ffi, self.lib = load(precision)
        self.st = self.ffi.new("biped_comp_t *")
        self.inp = self.ffi.new("biped_comp_input_t *")
        self.out = self.ffi.new("biped_comp_output_t *")
        self.cfg = self.ffi.new("biped_comp_config_t *")
        self.lib.biped_comp_default_config(self.cfg)
        for name, value in config.items():
            if name == "K_lqr":
                for i, v in enumerate(value):
                    self.cfg.K_lqr[i] = v
            else:
                setattr(self.cfg, name, value)
        if self.lib.biped_comp_init(self.st, mode, self.cfg) != 0:
            raise ValueError(f"biped_comp_init rejected the configuration {config}")

    def plan(self, ddz_curr, ddz_cyc) -> int:
        a = self.ffi.new("ipc_real_t[]", list(map(float, ddz_curr)))
        b = self.ffi.new("ipc_real_t[]", list(map(float, ddz_cyc)))
        return self.lib.biped_comp_plan(self.st, a, len(ddz_curr), b, len(ddz_cyc))

    def pose(self, x_body, theta_body):
        x = self.ffi.new("ipc_real_t *")
        th = self.ffi.new("ipc_real_t *")
        self.lib.biped_comp_pose(self.st, x_body, theta_body, x, th)
        return x[0], th[0]

    def pose_next(self, ddz, x_body_next, theta_body_next):
        x = self.ffi.new("ipc_real_t *")
        th = self.ffi.new("ipc_real_t *")
        self.lib.biped_comp_pose_next(self.st, ddz, x_body_next, theta_body_next, x, th)
        return x[0], th[0]

    def step(self, x_zmp, F_z, ddz, x_body, theta_body, M_full, F_full, F_min, F_max, M_min, M_max) -> dict:
        for name, v in zip(INPUT_FIELDS, (x_zmp, F_z, ddz, x_body, theta_body, M_full, F_full,
                                          F_min, F_max, M_min, M_max)):
            setattr(self.inp, name, v)
        rc = self.lib.biped_comp_step(self.st, self.inp, self.out)
        o = {name: getattr(self.out, name) for name in OUTPUT_REAL}
        o["limited"] = self.out.limited
        o["status"] = rc
        return o


def default_config(precision: str = "double") -> dict:
    ffi, lib = load(precision)
    cfg = ffi.new("biped_comp_config_t *")
    lib.biped_comp_default_config(cfg)
    out = {name: getattr(cfg, name) for name in CONFIG_FIELDS + ["F_bias_current", "fb_model", "stab_lqr", "K_int"]}
    out["K_lqr"] = [cfg.K_lqr[i] for i in range(8)]
    return out


def zoh(precision: str, w2: float, dt: float, inv_hm: float | None = None):
    """biped_zoh with the default 1/(h m_pend) unless given."""
    ffi, lib = load(precision)
    if inv_hm is None:
        c = default_config(precision)
        inv_hm = 1.0 / (c["h"] * c["m_pend"])
    A = ffi.new("ipc_real_t[4]")
    B = ffi.new("ipc_real_t[2]")
    lib.biped_zoh(w2, dt, inv_hm, A, B)
    return list(A), list(B)


def limiter(precision: str, F_u: float, M_u: float, rg, h: float | None = None):
    ffi, lib = load(precision)
    h = default_config(precision)["h"] if h is None else h
    r = ffi.new("ipc_real_t[4]", list(rg))
    o = ffi.new("ipc_real_t[4]")
    lib.biped_limiter_2d(F_u, M_u, r, h, o)
    return tuple(o)


def allowed_ranges(precision: str, F_z, x_zmp, sup_min, sup_max, w_mu, margin):
    ffi, lib = load(precision)
    r = ffi.new("ipc_real_t[4]")
    lib.biped_allowed_ranges(F_z, x_zmp, sup_min, sup_max, w_mu, margin, r)
    return list(r)

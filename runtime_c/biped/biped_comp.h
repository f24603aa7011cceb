/*
 * BIPED compensation core (Takenaka, Matsumoto, Yoshiike): the per-cycle
 * loop that corrects an approximate gait's body horizontal position and
 * inclination with a compensating inverted pendulum (3)-(5) and a flywheel
 * (6)-(7) so that the ground reaction stays within its allowed ranges.
 *
 * Use (one stage; the paper ran an FF stage then an FB stage in series):
 *
 *     biped_comp_config_t cfg;
 *     biped_comp_default_config(&cfg);                 // params/biped.toml; change fields as needed
 *     biped_comp_t st;                                 // caller-owned state
 *     biped_comp_init(&st, BIPED_MODE_FF, &cfg);
 *     biped_comp_plan(&st, ddz_curr, n_curr, ddz_cyc, n_cyc);  // at each gait start
 *     ...every BIPED_DT seconds:
 *     biped_comp_input_t in = {...};                   // see the struct
 *     biped_comp_output_t out;
 *     biped_comp_step(&st, &in, &out);
 *
 * FB stage (Sec. 4.5): before the step, biped_comp_pose() gives this
 * cycle's modified body pose (it depends only on the state); the caller
 * evaluates its full model on that pose and passes the result as
 * in.M_full / in.F_full.
 *
 * Per cycle the work is O(1): the gains of (43)-(44) come from tables that
 * biped_comp_plan() fills once per planned gait by a backward recursion.
 * No allocation, no globals; every array has a fixed size (BIPED_MAX_STEPS).
 *
 * Choices where the paper's block diagrams are missing (Figs. 7, 8, 10, 18)
 * are listed in docs/biped.md and in biped_comp.c.
 *
 * Errors (status codes of biped_params.h):
 *   BIPED_ERR_ARGUMENT  an argument outside its domain (below, per function);
 *                       nothing changes in the state, except after a failed
 *                       biped_comp_init, which latches it (see there).
 *   BIPED_ERR_PLAN      biped_comp_plan found no usable eigen-decomposition.
 *   BIPED_ERR_DIVERGED  the request cannot be met: this cycle's next state
 *                       would leave its bounds (|x_pend| <= cfg.x_pend_max,
 *                       |x_pend'| <= cfg.x_pend_max / dt, |theta_wheel| <=
 *                       cfg.theta_wheel_max, |theta_wheel'| <= cfg.theta_wheel_max / dt)
 *                       or one of its results would not be finite.  This is
 *                       what happens when the allowed ranges cannot absorb the
 *                       dynamics error for long (e.g. a target ZMP outside the
 *                       allowed band: moment range [50, 60] N m with no moment
 *                       to balance): the limited pendulum (Sec. 4.4) is pushed
 *                       away and the flywheel winds up.  The loop does not
 *                       saturate the pendulum (a saturated pendulum would no
 *                       longer produce the moments the modified gait claims);
 *                       it stops: the cycle is not committed, the state keeps
 *                       the last good cycle (inside the bounds, finite), the
 *                       fault is latched in st->fault, and every later
 *                       biped_comp_step and biped_comp_plan returns
 *                       BIPED_ERR_DIVERGED with all outputs 0 until
 *                       biped_comp_init.  The caller (gait generator) must
 *                       then re-plan a gait the ranges can carry.
 * A biped_comp_step that returns BIPED_OK has every output finite and the
 * state inside the bounds above.
 */
#ifndef BIPED_COMP_H
#define BIPED_COMP_H

#include <stddef.h>
#include <stdint.h>

#include "ipc_real.h"
#include "biped_params.h"
#include "biped_kernels.h"

#define BIPED_MODE_FF 0   /**< feed-forward compensation, Sec. 4.1-4.4 */
#define BIPED_MODE_FB 1   /**< feedback compensation, Sec. 4.5 */

/** Model constants and gains of one stage (Takenaka Sec. 3, 4.3, 4.5, App. B). */
typedef struct {
    ipc_real_t m_pend;     /**< pendulum mass, kg (3) */
    ipc_real_t h;          /**< pendulum height, m (3) */
    ipc_real_t g;          /**< gravity, m/s^2 */
    ipc_real_t I_wheel;    /**< flywheel inertia, kg m^2 (6) */
    ipc_real_t C_wheel;    /**< body shift per tilt, m/rad (7) */
    ipc_real_t dt;         /**< control period, s */
    ipc_real_t T_conv;     /**< convergence time constant of (42), s */
    ipc_real_t T_target;   /**< low-pass time constant of x_pend^target (Fig. 18), s */
    ipc_real_t kp_wheel;   /**< flywheel PD position gain, N m/rad (Sec. 4.3) */
    ipc_real_t kd_wheel;   /**< flywheel PD rate gain, N m s/rad */
    ipc_real_t K_M;        /**< FB integral gain, 1/s (Sec. 4.5) */
    ipc_real_t x_pend_max; /**< bound of |x_pend|, m (default limits.x_pend_max); |x_pend'| <= x_pend_max / dt */
    ipc_real_t theta_wheel_max; /**< bound of |theta_wheel|, rad (limits.theta_wheel_max); rate <= it / dt */
    int32_t F_bias_current; /**< 0 (default, the paper's (14)): predict the non-feedthrough part of
                                 F_mdfd by last cycle's z^-1 F_bias; 1 (FF only, not in the paper):
                                 use this cycle's, F_full + m_pend w2 x_pend - M_full/h, which the FF
                                 stage knows exactly, so F_mdfd itself stays in [F_min, F_max] */
    int32_t fb_model;      /**< FB only (ignored in FF): 0 (default, the paper's Sec. 4.5): the integral of
                                K_M M_err (20), the full model taken as one sample late (backward differences);
                                1 (not in the paper; needs a one-sample look-ahead of the gait): the internal-model
                                FB stage of biped_comp_pose_next -- the caller evaluates its full model at this
                                cycle with central differences on the poses of cycles k-1, k (biped_comp_pose) and
                                k+1 (biped_comp_pose_next), the stage subtracts its own perturbation models'
                                reaction on the same poses (out.M_pert, out.F_pert) and its integral follows the
                                rest: I += K_M dt (M_full - M_pert - I), stable for 0 < K_M dt < 2 with an exact
                                model (K_M dt = 1: I = M_full - M_pert); F_mdfd = F_full - F_pert + F_pend and the
                                limiter uses this cycle's non-feedthrough part (as F_bias_current = 1) */
    int32_t stab_lqr;      /**< 0 (default, the paper's): M_pend_stab by (43)-(44), M_wheel_stab by the PD of Sec. 4.3;
                                1 (not in the paper; the look-ahead loop's FF stage, docs/biped_running.md): both from
                                one state feedback, (M_pend_stab, M_wheel_stab) = -K_lqr (x_pend - x_target, x_pend',
                                theta_wheel, theta_wheel'), a discrete LQR of the combined pendulum + flywheel model that
                                weights their sum (the moment about the target ZMP) and the horizontal force heavily:
                                the flywheel's angular momentum goes back in stance through the pendulum.  The limiter,
                                (8)/(16) and the rest of the cycle are unchanged */
    ipc_real_t K_lqr[8];   /**< row-major 2 x 4 gains of stab_lqr = 1: rows M_pend_stab, M_wheel_stab [N m]; columns per
                                m, m/s, rad, rad/s; default BIPED_LQR_K00..K13 (params/biped.toml [lqr]); any finite */
    ipc_real_t K_int;      /**< 1/s, >= 0; 0 (default, the paper's): off.  > 0 (not in the paper; the look-ahead
                                loop's FB stage, BIPED_FB_K_INT, docs/biped_running.md): the pendulum's stabilization
                                acts on x_pend - x_target + K_int X with X = sum dt (x_pend - x_target) over the past
                                cycles whose limiter passed its input (out.limited = 0: conditional integration, no
                                windup in flight or against a range; state x_err_int), i.e. a PI on the pendulum's
                                offset from its target with the plan's gains:
                                M_pend_stab = -K_x (x_pend - x_target + K_int X) - K_v x_pend' (with
                                stab_lqr = 1 the same error in both rows of K_lqr).  It takes out the constant offset
                                x_pend - x_target that the flight phases' [0, 0] ranges leave, whose moment the
                                stage would otherwise put about the target ZMP in every stance */
} biped_comp_config_t;

/** Gain tables of one gait, filled by biped_comp_plan (Appendix B). */
typedef struct {
    int32_t n;                               /**< samples in the gait, 1..BIPED_MAX_STEPS */
    ipc_real_t ddz[BIPED_MAX_STEPS];         /**< z_pend''(j) the gains were planned for, m/s^2 */
    ipc_real_t r[BIPED_MAX_STEPS + 1][2];    /**< r(j) = (0 1) Gamma_cyc^-1 phi(k_E, j), (37) */
    ipc_real_t alpha_still[BIPED_MAX_STEPS]; /**< (41) */
    ipc_real_t K_x[BIPED_MAX_STEPS];         /**< (44), N m/m */
    ipc_real_t K_v[BIPED_MAX_STEPS];         /**< (44), N m s/m */
} biped_gait_plan_t;

/** State of one compensation stage (read-only for the caller). */
typedef struct {
    biped_comp_config_t cfg;  /**< configuration given to biped_comp_init */
    ipc_real_t inv_hm;        /**< 1/(h m_pend), input gain of (24) */
    ipc_real_t decay;         /**< e^{-dT/T_conv} of (42) */
    ipc_real_t lpf_a;         /**< e^{-dT/T_target}, Fig. 18 low-pass */
    int32_t mode;             /**< BIPED_MODE_FF or BIPED_MODE_FB */
    int32_t planned;          /**< 1 once biped_comp_plan succeeded */
    int32_t k;                /**< sample index in the active gait */
    int32_t active;           /**< 0: the current gait, 1: the periodic gait (after the current one ended) */
    int32_t fault;            /**< BIPED_OK, or the latched error (bad init, BIPED_ERR_DIVERGED) */
    biped_gait_plan_t curr;   /**< current gait ("今回歩容") */
    biped_gait_plan_t cyc;    /**< periodic gait ("定常歩容") that follows it */
    ipc_real_t lambda_p, lambda_q;  /**< eigenvalues of phi_cyc, (29) */
    ipc_real_t gamma_p, gamma_q;    /**< Gamma_cyc^-1 = [[1, -gamma_p], [1, gamma_q]], (30) */
    ipc_real_t x_pend, v_pend;       /**< pendulum state (24), m, m/s */
    ipc_real_t theta_wheel, omega_wheel; /**< flywheel state (6), rad, rad/s */
    ipc_real_t lpf;           /**< low-pass state of the target input, N m (Fig. 18) */
    ipc_real_t integral;      /**< FB: integral of K_M M_err, N m (Sec. 4.5) */
    ipc_real_t F_bias_prev;   /**< z^-1 F_bias of (14), N */
    ipc_real_t F_pend_prev;   /**< FB: F_pend of the previous cycle, N */
    ipc_real_t x_pend_prev, theta_wheel_prev; /**< x_pend, theta_wheel of the previous cycle (0 after init), m, rad */
    ipc_real_t M_pend_prev, M_wheel_prev;     /**< M_pend, M_wheel held over the previous cycle (0 after init), N m */
    ipc_real_t x_err_int;     /**< cfg.K_int > 0: sum of dt (x_pend - x_target) over the past unlimited cycles, m s (0 after init) */
    ipc_real_t x_pend_max, v_pend_max;           /**< state bounds from cfg (see BIPED_ERR_DIVERGED) */
    ipc_real_t theta_wheel_max, omega_wheel_max;
    uint32_t steps;           /**< cycles done (wraps after 2^32; nothing depends on it) */
} biped_comp_t;

/**
 * Domain of z = w2 dt^2 = (g + z_pend'') dt^2 / h in the loop (plan and step):
 * |z| <= 100, i.e. the pendulum's time constant is at least dt / 10, far
 * beyond any gait (default h, dt: |g + z_pend''| <= 3.4e6 m/s^2); inside it (24)
 * is finite (|A| <= cosh 10).  Outside: BIPED_ERR_ARGUMENT.
 */
#define BIPED_COMP_Z_MAX IPC_REAL(100.0)
/** Largest 1/(h m_pend) biped_comp_init accepts, 1/(kg m) (m_pend h >= 1e-6 kg m): the hold's input gain
 *  B of (24) is inv_hm (cosh sqrt(z) - 1)/w2, and with inv_hm near the float range it overflows to inf for
 *  |z| up to BIPED_COMP_Z_MAX (cosh 10 = 1.1e4), so that the next pose of held zero moments turned NaN
 *  (found by the fuzzer at m_pend = FLT_MIN).  A physical pendulum is 9 to 12 orders inside. */
#define BIPED_COMP_INV_HM_MAX IPC_REAL(1e6)

/** Inputs of one cycle. */
typedef struct {
    ipc_real_t x_zmp;         /**< target ZMP, m (the moment range is about it; passed through) */
    ipc_real_t F_z;           /**< vertical ground reaction of the target gait, N; <= 0 forces [0,0] ranges */
    ipc_real_t ddz_pend;      /**< z_pend'', m/s^2 (from (1)) */
    ipc_real_t x_body;        /**< approximate body horizontal position, m */
    ipc_real_t theta_body;    /**< approximate body inclination, rad */
    ipc_real_t M_full;        /**< FF: full-model moment of the approximate gait about the target ZMP; FB: of the modified pose, N m */
    ipc_real_t F_full;        /**< the same for the horizontal force, N */
    ipc_real_t F_min, F_max;  /**< allowed horizontal force, N (see biped_allowed_ranges); F_min <= F_max,
                                   F_min = -inf / F_max = +inf for "no limit" (Sec. 4.1, 4.2), F_min < +inf, F_max > -inf */
    ipc_real_t M_min, M_max;  /**< allowed moment about the target ZMP, N m; the same rules */
} biped_comp_input_t;

/** Outputs of one cycle, with the internal signals a log wants. */
typedef struct {
    ipc_real_t x_body_mdfd;       /**< modified body horizontal position (9)+(7), m */
    ipc_real_t theta_body_mdfd;   /**< modified body inclination, rad */
    ipc_real_t x_zmp;             /**< target ZMP (unchanged), m */
    ipc_real_t F_mdfd;            /**< horizontal ground reaction of the modified gait (12), N */
    ipc_real_t M_mdfd;            /**< moment about the target ZMP of the modified gait (19), N m */
    ipc_real_t M_pend;            /**< (8)/(16), N m */
    ipc_real_t M_wheel;           /**< (17), N m */
    ipc_real_t F_pend;            /**< (5), N */
    ipc_real_t M_pend_stab;       /**< pendulum stabilization (App. B), N m */
    ipc_real_t M_wheel_stab;      /**< flywheel stabilization (Sec. 4.3), N m */
    ipc_real_t M_pend_stab_ltd;   /**< (15), N m */
    ipc_real_t M_wheel_stab_ltd;  /**< Sec. 4.3, N m */
    ipc_real_t F_total_unltd, M_total_unltd; /**< limiter input (14), (19), N, N m */
    ipc_real_t F_total_ltd, M_total_ltd;     /**< limiter output, Sec. 4.4, N, N m */
    ipc_real_t F_bias_pred;       /**< z^-1 F_bias used in (14), N */
    ipc_real_t x_target;          /**< x_pend^target, m (Fig. 18) */
    ipc_real_t x_pend, v_pend;    /**< pendulum state at this cycle, m, m/s */
    ipc_real_t theta_wheel, omega_wheel; /**< flywheel state at this cycle, rad, rad/s */
    ipc_real_t K_x, K_v, alpha_still; /**< the plan's gains of this sample, (41), (44) (used unless cfg.stab_lqr):
                                           K_x [N m/m], K_v [N m s/m], alpha_still [-] */
    ipc_real_t q_E;               /**< divergent-component prediction q_k^E (37) of this cycle's state, m
                                       (q = x_pend + gamma_q x_pend' at k_E, biped_cyc_eigen) */
    ipc_real_t q_E_next;          /**< q_{k+1}^E of the next state with the same gait's r(k+1) (38), m */
    ipc_real_t M_err;             /**< FB: M_full - M_mdfd (20), N m; FF: 0 */
    ipc_real_t M_pert;            /**< FB with fb_model = 1: the perturbation models' moment on the poses of
                                       cycles k-1, k, k+1 (central differences, the next pose of biped_comp_pose_next):
                                       m_pend h x'' - m_pend (g + z_pend'') x_pend + I_wheel theta_wheel'', N m; else 0 */
    ipc_real_t F_pert;            /**< the same for the horizontal force, m_pend x'', N; else 0 */
    int32_t limited;              /**< 1 if the limiter changed its input */
    int32_t status;               /**< BIPED_OK (every field finite), or an error code (every other field 0) */
} biped_comp_output_t;

/** The defaults of params/biped.toml (the BIPED_* constants of biped_params.h).  cfg == NULL: nothing. */
void biped_comp_default_config(biped_comp_config_t *cfg);

/**
 * Reset a stage with its model constants and gains: states 0, no plan.
 * Every field of *st is written, so what the memory held before does not
 * matter: the results of later calls are bit for bit the same.
 * @param mode BIPED_MODE_FF or BIPED_MODE_FB
 * @param cfg model and gains; m_pend, h, g, I_wheel, dt, T_conv, T_target,
 *            x_pend_max, theta_wheel_max > 0, kp_wheel, kd_wheel, K_M >= 0,
 *            C_wheel any, all finite, with 0 < 1/(h m_pend) <= BIPED_COMP_INV_HM_MAX, g/h, x_pend_max/dt,
 *            theta_wheel_max/dt finite; F_bias_current 0 or 1; fb_model 0 or 1; stab_lqr 0 or 1,
 *            K_lqr finite, K_int finite and >= 0
 * @return BIPED_OK, or BIPED_ERR_ARGUMENT (bad mode, NULL cfg, a field outside
 *         its domain): then *st (st != NULL) is reset to a defined state (all
 *         fields 0) with st->fault = BIPED_ERR_ARGUMENT latched, so that
 *         biped_comp_plan and biped_comp_step return BIPED_ERR_ARGUMENT
 *         (outputs 0) without reading the configuration, until a successful init.
 *         st == NULL: BIPED_ERR_ARGUMENT, nothing written.
 */
int biped_comp_init(biped_comp_t *st, int32_t mode, const biped_comp_config_t *cfg);

/**
 * Plan the gains for a new gait (Appendix B, O(n_curr + n_cyc), once per gait):
 * phi_cyc = A(n_cyc-1) ... A(0) (28), its eigen-decomposition (29)-(34), then the
 * backward recursions r(j) = r(j+1) A(j) from r(k_E) = (1, gamma_q) over the
 * periodic and the current gait (35)/(37), and alpha_still, K_x, K_v per sample
 * ((41), (43)-(44)).  Resets the sample index to the start of the current gait;
 * keeps the states.
 * @param ddz_curr z_pend''(j) of the current gait, n_curr samples, each finite with
 *                 |z| <= BIPED_COMP_Z_MAX
 * @param ddz_cyc  z_pend''(j) of one period of the periodic gait, n_cyc samples, the same
 * @return BIPED_OK; the latched st->fault (nothing changes); BIPED_ERR_ARGUMENT
 *         (NULL pointer, n out of 1..BIPED_MAX_STEPS, a sample outside its domain:
 *         nothing changes, a previous plan stays in force); BIPED_ERR_PLAN (no real
 *         eigenvalues lambda_p < 1 < lambda_q, or a non-finite gain: the stage has no
 *         plan, steps return BIPED_ERR_ARGUMENT until a successful plan; states kept)
 */
int biped_comp_plan(biped_comp_t *st, const ipc_real_t *ddz_curr, int32_t n_curr,
                    const ipc_real_t *ddz_cyc, int32_t n_cyc);

/**
 * This cycle's modified body pose, from the state only (for the FB stage's full model):
 * x_body + x_pend + C_wheel theta_wheel (9), (7); theta_body + theta_wheel.
 * Finite for finite x_body, theta_body (the state is finite and bounded after init).
 * A NULL pointer: nothing written.  After a latched fault: the pose of the frozen state.
 */
void biped_comp_pose(const biped_comp_t *st, ipc_real_t x_body, ipc_real_t theta_body,
                     ipc_real_t *x_body_mdfd, ipc_real_t *theta_body_mdfd);

/**
 * This stage's modified body pose at the NEXT cycle if this cycle held the previous cycle's
 * moments (M_pend, M_wheel of the last step; 0 after init): x_pend(k+1) = A(k) x(k) + B(k) M_pend(k-1)
 * (24) with A(k), B(k) of this cycle's z_pend'', theta_wheel(k+1) by (6), then (9), (7) on the
 * approximate gait's next pose (x_body_next, theta_body_next).  For the FB stage with
 * cfg.fb_model = 1 (look-ahead): the caller evaluates its full model on the modified poses of the
 * previous cycle, this cycle (biped_comp_pose) and this one, with central differences; the stage
 * then removes exactly its own perturbation models' share of it (out.M_pert), so that what this
 * cycle's moments change is not needed to evaluate it.  Call it before biped_comp_step of this cycle.
 * @param ddz_pend this cycle's z_pend'' (the in.ddz_pend of the coming step), m/s^2, finite with
 *                 |z| <= BIPED_COMP_Z_MAX
 * @param x_body_next, theta_body_next the approximate (input) gait's body pose at the next cycle, m, rad
 * Outputs finite for finite inputs.  NULL pointer, st not initialized (fault latched at init) or
 * ddz_pend outside its domain: nothing written.  After BIPED_ERR_DIVERGED: the frozen state's.
 */
void biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                          ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next,
                          ipc_real_t *theta_body_mdfd_next);

/**
 * One cycle of the compensation (FF: Sec. 4.1-4.4, (8)-(19); FB: Sec. 4.5, (20)),
 * then the state update (24), (6).  When the current gait's samples are used
 * up, the periodic gait's tables take over (and repeat).
 * Domain: st initialized and planned, every input finite except the range ends
 * (see biped_comp_input_t), ddz_pend with |z| <= BIPED_COMP_Z_MAX.
 * @return out->status: BIPED_OK (every output finite, the new state inside its
 *         bounds); BIPED_ERR_ARGUMENT (out == NULL: nothing written; st or in NULL,
 *         not planned, an input outside its domain: outputs 0, state unchanged,
 *         not latched); the latched st->fault (outputs 0, state frozen);
 *         BIPED_ERR_DIVERGED (see above: outputs 0, not committed, latched)
 */
int biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out);

/** sizeof biped_comp_t, _input_t, _output_t, _config_t: for FFI checks.  NULL: nothing. */
void biped_comp_sizes(size_t sizes[4]);

#endif /* BIPED_COMP_H */

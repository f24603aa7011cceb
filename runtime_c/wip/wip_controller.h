/*
 * WIP stand-up controller (Kimura et al.), one call per control period.
 *
 * Firmware use (1 ms timer interrupt, see wip_hw.h):
 *
 *     static wip_controller_t ctl;            // firmware-owned state
 *     if (wip_controller_init(&ctl, psi_seat, t_f, 6) != WIP_OK) { ... }  // motors stay off
 *     ...every WIP_PERIOD seconds:
 *     wip_sensors_t in = { wip_hw_read_gyro(), { wip_hw_read_encoder(0), wip_hw_read_encoder(1) } };
 *     wip_output_t out;
 *     wip_controller_step(&ctl, &in, &out);
 *     for (int i = 0; i < 4; ++i) wip_hw_set_motor_voltage(i, (float)out.voltage[i]);
 *
 * The state lives in a caller-owned struct: no globals, no allocation.
 */
#ifndef WIP_CONTROLLER_H
#define WIP_CONTROLLER_H

#include <stdint.h>

#include "ipc_real.h"
#include "wip_limits.h"   /* WIP_ERR_LIMIT, WIP_LIMIT_BIND_* */
#include "wip_params.h"

/**
 * The theta_w reference (the integral of (19) along the psi reference) is
 * for logging and Fig. 10-style comparison only: the control law (17)-(18)
 * with (21) does not use it.  It costs two evaluations of (19) (a sine and
 * a cosine each) per step, about two thirds of the step on an MCU without
 * FPU.  Build with -DWIP_THETA_REFERENCE=0 to leave it out: the torque and
 * the voltages are bit for bit the same, theta_w_ref stays 0.
 */
#ifndef WIP_THETA_REFERENCE
#define WIP_THETA_REFERENCE 1
#endif

/** Raw sensor readings of one control period. */
typedef struct {
    int16_t gyro;          /**< gyro, LSB (WIP_GYRO_LSB rad/s each) */
    int32_t encoder[2];    /**< motor-shaft encoders, left and right, counts */
} wip_sensors_t;

/** Trajectory choice: the exact stop family (wip_exact.h, lambda by wip_stop_solve). */
#define WIP_TRAJECTORY_EXACT 0

/** States of the state machine (machine = 1); the paper's controller stays in STANDING_UP. */
#define WIP_STATE_SITTING     0  /**< on the seat, motors off, gyro bias estimated */
#define WIP_STATE_STANDING_UP 1  /**< computed torque along the trajectory, Kimura (17)-(18), (21) */
#define WIP_STATE_BALANCING   2  /**< LQR on the upright model + Kalman filter with gyro bias (wip_balance.h) */
#define WIP_STATE_FAULT       3  /**< latched, motors off (0 V) until the next init */

/** Fault reasons (ctl->fault, bits) and the status a fault latches. */
#define WIP_FAULT_PSI        1   /**< |psi| beyond WIP_BAL_PSI_FAULT (balancing) or WIP_PSI_DOMAIN */
#define WIP_FAULT_GYRO       2   /**< gyro jumped by > WIP_GYRO_JUMP_MAX in a step, or seat bias > WIP_GYRO_BIAS_MAX */
#define WIP_FAULT_ENCODER    4   /**< an encoder moved > WIP_ENCODER_JUMP_MAX counts in a step */
#define WIP_FAULT_STUCK      8   /**< a sensor disagreed with the model for > WIP_BAL_DISAGREE_STEPS (stuck, lying) */
#define WIP_FAULT_NONFINITE 16   /**< a non-finite estimate or torque */
#define WIP_FAULT_SATURATION 32  /**< |torque| above WIP_TAU_MAX for > WIP_SATURATION_STEPS steps */
#ifndef WIP_ERR_FAULT
#define WIP_ERR_FAULT 8          /**< status of a latched state-machine fault */
#endif

/* Fault thresholds (override with -D).  Physical reasoning: with tau_max the
 * body's psi'' stays under ~150 rad/s^2 (0.15 rad/s per step) and the motors'
 * no-load speed is ~330 counts per step. */
#ifndef WIP_GYRO_JUMP_MAX
#define WIP_GYRO_JUMP_MAX IPC_REAL(1.0)          /**< rad/s per step */
#endif
#ifndef WIP_ENCODER_JUMP_MAX
#define WIP_ENCODER_JUMP_MAX 1000                /**< counts per step */
#endif
#ifndef WIP_GYRO_BIAS_MAX
#define WIP_GYRO_BIAS_MAX IPC_REAL(0.1)          /**< rad/s: largest plausible seat reading */
#endif
#ifndef WIP_SATURATION_STEPS
#define WIP_SATURATION_STEPS 200u                /**< steps of torque saturation tolerated */
#endif
#ifndef WIP_BAL_PSI_FAULT
#define WIP_BAL_PSI_FAULT IPC_REAL(0.5)          /**< rad: |psi| that ends balancing */
#endif
#ifndef WIP_BAL_GYRO_INNOVATION_MAX
#define WIP_BAL_GYRO_INNOVATION_MAX IPC_REAL(0.3)   /**< rad/s: gyro vs filter */
#endif
#ifndef WIP_BAL_ENCODER_INNOVATION_MAX
#define WIP_BAL_ENCODER_INNOVATION_MAX IPC_REAL(0.05) /**< rad: encoder angle vs filter */
#endif
#ifndef WIP_BAL_DISAGREE_STEPS
#define WIP_BAL_DISAGREE_STEPS 50u               /**< consecutive steps of disagreement tolerated */
#endif

/** Configuration of wip_controller_init_config (all SI). */
typedef struct {
    ipc_real_t psi_seat;     /**< seated angle [rad], |psi_seat| <= WIP_PSI_DOMAIN (exact: <= WIP_PSI_DOMAIN / 1.1) */
    ipc_real_t t_f;          /**< stand-up time [s], WIP_PERIOD <= t_f <= WIP_T_F_MAX */
    int trajectory;          /**< 5 (Kimura (22)), 6 ((27)) or WIP_TRAJECTORY_EXACT (theta_w'(t_f) = 0 exactly) */
    int machine;             /**< 0: the paper's controller (reference held after t_f);
                                  1: the state machine SITTING -> STANDING_UP -> BALANCING, FAULT */
    ipc_real_t seat_time;    /**< machine = 1: time on the seat [s] in [WIP_PERIOD, 10] (gyro bias) */
    int check_limits;        /**< 1: reject a request the robot's limits cannot fly (wip_controller_limits,
                                  status WIP_ERR_LIMIT); 0: no check (the paper's controller) */
    int tvlqr;               /**< 1: the stand-up also feeds back theta_w: LQR gains scheduled on the
                                  reference psi (wip_tvlqr.h), psi''* = psi''_d - K(psi_d) e over the errors of
                                  (psi, theta_w, psi', theta_w'); needs trajectory = WIP_TRAJECTORY_EXACT and
                                  WIP_THETA_REFERENCE = 1, else WIP_ERR_ARGUMENT.  0: psi only, Kimura (18) */
} wip_controller_config_t;

/** Controller state (read-only for the caller; diagnostics included). */
typedef struct {
    /* configuration */
    ipc_real_t psi_seat;     /**< seated angle, rad: the gyro integral starts here */
    ipc_real_t t_f;          /**< stand-up time, s */
    int order;               /**< trajectory: 5 (Kimura (22)), 6 ((27)) or WIP_TRAJECTORY_EXACT */
    ipc_real_t lambda;       /**< exact trajectory: lambda of the stop family (0 otherwise) */
    ipc_real_t stop_residual;/**< exact trajectory: theta_w'(t_f) left by the solve, rad/s (0 otherwise) */
    /* sensor processing */
    uint32_t k;              /**< control steps done; saturates at UINT32_MAX, never wraps */
    uint32_t k_end;          /**< first step whose time k h is >= t_f: from it on the reference is
                                  constant, so the reference time index stops there (runs forever) */
    ipc_real_t psi;          /**< body angle from the integrated gyro, rad */
    ipc_real_t dpsi;         /**< body rate, rad/s */
    ipc_real_t theta_w;      /**< wheel angle from encoders and psi, rad, for logging (its float
                                  resolution decays with travel; control uses wheel_counts) */
    ipc_real_t dtheta_w;     /**< wheel rate from this step's integer count differences and the
                                  psi increment, rad/s: its resolution does not decay with travel */
    int32_t encoder_0[2];    /**< encoder counts at the first step */
    int32_t encoder_prev[2]; /**< encoder counts of the previous step */
    int64_t wheel_counts;    /**< sum over both encoders of the count changes since the first step
                                  (exact integer; 2 x the mean motor-shaft travel in counts) */
    /* reference */
    ipc_real_t psi_0;        /**< psi measured at the start of the stand-up, rad */
    ipc_real_t theta_w_ref;  /**< theta_w reference, integral of (19), rad */
    ipc_real_t dtheta_w_ref; /**< its rate, rad/s */
    ipc_real_t ddtheta_w_ref;/**< (19) at the current time, rad/s^2 */
    ipc_real_t psi_ref_next[3];   /**< reference (22)/(27) at the next step, computed this step */
    ipc_real_t ddtheta_w_ref_next;/**< (19) at the next step */
    int have_next;           /**< the two above are valid */
    int status;              /**< WIP_OK, or the first error seen */
    /* state machine (machine = 1; with machine = 0 state stays STANDING_UP) */
    int machine;             /**< 1: the state machine runs */
    int state;               /**< WIP_STATE_* */
    int fault;               /**< WIP_FAULT_* bits of the latched fault, 0 if none */
    uint32_t k_state;        /**< steps spent in the current state (saturating) */
    uint32_t seat_steps;     /**< steps of SITTING */
    int32_t gyro_sum;        /**< sum of the seat's gyro readings, LSB */
    ipc_real_t gyro_bias;    /**< gyro bias estimated on the seat, rad/s (subtracted from the gyro) */
    int16_t gyro_prev;       /**< previous raw gyro reading */
    int have_prev_raw;       /**< gyro_prev and encoder_prev are valid */
    uint32_t sat_steps;      /**< consecutive steps with |torque| > WIP_TAU_MAX */
    uint32_t disagree_steps; /**< consecutive steps of sensor-model disagreement (balancing) */
    int64_t counts_ref;      /**< wheel_counts where the stand-up ended: the balancing position target */
    ipc_real_t phi_ref;      /**< reserved: offset of the target relative angle, rad (0) */
    ipc_real_t xhat[5];      /**< balancing estimate: psi, theta_w - target, psi', theta_w', gyro bias (SI) */
    int limit_binding;       /**< WIP_LIMIT_BIND_* bits of the limit a rejected request exceeds (0 if none) */
    int tvlqr;               /**< 1: theta_w feedback during the stand-up (cfg->tvlqr) */
} wip_controller_t;

/** Outputs of one step, with the signals a log wants. */
typedef struct {
    ipc_real_t tau_w;        /**< wheel torque commanded after saturation, N m (both wheels) */
    ipc_real_t tau_w_unsat;  /**< computed torque before saturation, N m */
    ipc_real_t voltage[4];   /**< motor voltages: left A, left B, right A, right B, V */
    ipc_real_t psi_ref[3];   /**< psi, psi', psi'' reference */
    ipc_real_t theta_w_ref[2]; /**< theta_w, theta_w' reference */
    int status;              /**< WIP_OK; else torque and voltages are 0 */
} wip_output_t;

/** Longest stand-up time wip_controller_init accepts [s]: a minute is no
 *  stand-up any more, and k_end h stays exact in float (60000 < 2^24). */
#define WIP_T_F_MAX IPC_REAL(60.0)

/**
 * Reset the controller for a stand-up.
 * @param ctl      caller-owned state; its previous contents do not matter
 * @param psi_seat seated body angle [rad], |psi_seat| <= WIP_PSI_DOMAIN (a property of the seat)
 * @param t_f      stand-up time [s], WIP_PERIOD <= t_f <= WIP_T_F_MAX (NaN, inf rejected)
 * @param order    5 (Kimura (22)) or 6 ((27))
 * @return WIP_OK, or WIP_ERR_ARGUMENT (also for ctl == NULL): then the
 *         controller is still in a defined state, latched in that error
 *         (every step outputs 0 torque and 0 V) until a successful init.
 */
int wip_controller_init(wip_controller_t *ctl, ipc_real_t psi_seat, ipc_real_t t_f, int order);

/**
 * Reset the controller with a configuration (the paper's controller is
 * wip_controller_init(ctl, psi_seat, t_f, order) = { psi_seat, t_f, order }).
 * With WIP_TRAJECTORY_EXACT, the stop family's lambda is solved here by
 * Newton (wip_stop_solve, at most WIP_STOP_MAX_ITER residual evaluations).
 * With check_limits = 1 the request is first checked against the robot's
 * limits (wip_controller_limits); ctl->limit_binding names what binds.
 * @return WIP_OK; WIP_ERR_ARGUMENT (ctl NULL: nothing written; cfg NULL or a field out of its range, or
 *         no lambda found to WIP_STOP_TOLERANCE); WIP_ERR_LIMIT (check_limits = 1
 *         and the request exceeds a limit); on error the controller is
 *         latched with the motors off as for wip_controller_init.
 */
int wip_controller_init_config(wip_controller_t *ctl, const wip_controller_config_t *cfg);

/**
 * Can the robot fly this stand-up within its limits (params/wip.toml [limits]:
 * wheel torque, motor voltage, gyro rate, floor friction mu, floor distance)?
 * Looks the seated angle up in the generated table of wip_limits.h: the
 * feasible stand-up times [t_min, t_max] of each trajectory per |psi_0| node
 * (computed at generation time on the nominal model, the node at or above
 * |psi_seat| taken: conservative, and the table's own margin).
 * @param psi_seat   seated angle [rad]; |psi_seat| <= WIP_LIMIT_PSI_MAX, else rejected
 * @param t_f        stand-up time [s]
 * @param trajectory 5, 6 or WIP_TRAJECTORY_EXACT
 * @param binding    out (may be NULL): WIP_LIMIT_BIND_* bits of the limit that binds
 *                   (t_f too short: what the faster stand-up exceeds; too long: usually
 *                   the floor distance; WIP_LIMIT_BIND_RANGE: |psi_seat| beyond the table
 *                   or not finite), 0 when feasible
 * @return WIP_OK, WIP_ERR_LIMIT, or WIP_ERR_ARGUMENT (unknown trajectory, non-finite t_f)
 */
int wip_controller_limits(ipc_real_t psi_seat, ipc_real_t t_f, int trajectory, int *binding);

/**
 * One control period: sensor processing, reference (22)/(27) and (19),
 * computed torque (17)-(18) with (21), saturation, double-motor output (Fig. 8).
 * With machine = 1: SITTING for seat_time (motors off; gyro bias = mean
 * reading), STANDING_UP (as above, bias removed) until t_f, then BALANCING
 * (Kalman filter + LQR, theta_w held where the stand-up ended); any fault
 * (WIP_FAULT_*) latches FAULT: 0 N m, 0 V, status WIP_ERR_FAULT.
 * Any int16 gyro and int32 encoder values are accepted; the encoder counters
 * may wrap (differences are taken modulo 2^32 per step, so up to 2^31 - 1
 * counts per step).  The step counter saturates and the reference time stops
 * at t_f (after t_f the reference is constant): the controller can be stepped
 * forever.  ctl must come from wip_controller_init; ctl, in, out non-NULL.
 * @return out->status: WIP_OK, or the first error seen, latched (then tau_w,
 *         tau_w_unsat and the voltages are 0): WIP_ERR_DOMAIN (|psi| beyond
 *         WIP_PSI_DOMAIN), WIP_ERR_NUMERIC (non-finite torque), WIP_ERR_ARGUMENT (bad init)
 */
int wip_controller_step(wip_controller_t *ctl, const wip_sensors_t *in, wip_output_t *out);

/**
 * Double-motor drive (Kimura Fig. 8): wheel torque to the four motor voltages.
 * Each wheel carries tau_w / 2 through two motors on one gear (reduction
 * WIP_GAMMA), so each motor gives tau_w / (4 gamma); the voltage is
 * R_a tau / k_t + k_e omega (back-EMF at the motor speed
 * omega = gamma (theta_w' - psi')), plus +alpha on motor A and -alpha on
 * motor B, which pull against each other and take up the backlash.
 * Clamped to +-WIP_V_SUPPLY.
 * @param tau_w       wheel torque [N m] (both wheels), any value
 * @param motor_speed motor shaft speed relative to the body [rad/s], any value
 * @param voltage     out: left A, left B, right A, right B [V], always finite and
 *                    within +-WIP_V_SUPPLY; all four 0 V (motors off) when tau_w or
 *                    motor_speed is NaN or infinite, or their voltage is NaN
 */
void wip_double_motor(ipc_real_t tau_w, ipc_real_t motor_speed, ipc_real_t voltage[4]);

#endif /* WIP_CONTROLLER_H */

/*
 * A plant that is not the controller's model: the true robot's parameters
 * (Kimura Table 2, at run time, so they can differ from the ones the
 * controller was generated with) and a first-order motor torque lag
 * tau_act' = (tau_cmd - tau_act) / motor_lag.  Kimura Sec. 6 names both --
 * parameter identification error and the unmodelled motor time constant --
 * as causes of the poor theta_w tracking of Fig. 10; sim_wip --scale and
 * --motor-lag reproduce that.  Host simulation only.
 *
 * Realism of issue 10 (each off after init, see the setters): a seat, gyro
 * bias and white noise, a push, the motors' voltage limit (back-EMF), and
 * floor friction: the wheel slips when the floor's force |F_t| would exceed
 * mu F_n (Coulomb, the same mu sliding); then the axle position
 * x = r_w theta_w + slip is a third coordinate, with the generalized forces
 * F on x and -r_w F on theta_w (virtual work of F at the contact point,
 * whose velocity is x' - r_w theta_w').
 */
#ifndef WIP_PLANT_MODEL_H
#define WIP_PLANT_MODEL_H

#include "wip_dynamics_params.h"
#include "wip_standup.h"

typedef struct {
    wip_model_params_t params;   /**< the true robot */
    wip_model_t model;           /**< its constants (wip_model_prepare; all NaN if params is invalid) */
    ipc_real_t motor_lag;        /**< torque time constant [s]; 0: none */
    wip_plant_state_t x;         /**< psi, theta_w and rates */
    ipc_real_t tau_act;          /**< torque acting on the wheel [N m] */
    /* realism (all off after init; see the setters) */
    int seat;                    /**< 1: a seat holds psi >= psi_seat until the torque lifts the body off */
    int seated;                  /**< resting on the seat now */
    ipc_real_t psi_seat;         /**< seat angle [rad] (set by reset) */
    ipc_real_t gyro_bias;        /**< gyro bias [rad/s] */
    ipc_real_t gyro_noise;       /**< gyro white noise [rad/s rms] */
    uint32_t rng;                /**< xorshift32 state of the noise (seeded) */
    ipc_real_t t;                /**< time since reset [s] */
    ipc_real_t push_time;        /**< time of a push [s] (< 0: none) */
    ipc_real_t push_dpsi;        /**< the push: a step of psi' [rad/s] (an impulse on the body) */
    int pushed;                  /**< the push happened */
    int voltage_limit;           /**< 1: the torque is what +-(V_supply - V_bias) can drive at this motor speed */
    ipc_real_t mu;               /**< floor friction coefficient; 0: no slip model (rolls whatever the force) */
    int slipping;                /**< the wheel slides on the floor now */
    ipc_real_t slip;             /**< x - r_w theta_w: how far the wheel has slid [m] */
    ipc_real_t dslip;            /**< its rate [m/s] */
    ipc_real_t friction_dir;     /**< sliding: the sign of the friction force on the robot (+1 forward) */
    ipc_real_t peak_slip;        /**< max |slip| since reset [m] */
    ipc_real_t friction_ratio;   /**< |F_t| / F_n at the last step (F_n <= 0: a huge value) */
    ipc_real_t peak_friction;    /**< its max since reset (with slip: at most mu) */
} wip_plant_model_t;

/** Set the true parameters and the lag [s] (< WIP_DT_PLANT, negative or NaN: none; +inf: the torque never
 *  acts); the state is set by the stand-up loop.  Check params with wip_model_prepare first: invalid ones give
 *  NaN dynamics (no trap, no undefined behaviour).  Every pointer argument of this header must be non-NULL (not
 *  checked). */
void wip_plant_model_init(wip_plant_model_t *m, const wip_model_params_t *params, ipc_real_t motor_lag);

/** seat != 0: the robot rests on a seat at psi_0 until the motor torque lifts the body off it; 0: no seat. */
void wip_plant_model_set_seat(wip_plant_model_t *m, int seat);

/** Gyro bias [rad/s] and white noise [rad/s rms, >= 0; negative or NaN: none] with a seed (reproducible). */
void wip_plant_model_set_gyro(wip_plant_model_t *m, ipc_real_t bias, ipc_real_t noise, uint32_t seed);

/** A push at time t [s] since reset: psi' jumps by dpsi [rad/s] (an impulse on the body about the axle), once;
 *  t < 0 or NaN: no push (the default after init). */
void wip_plant_model_set_push(wip_plant_model_t *m, ipc_real_t t, ipc_real_t dpsi);

/** Floor friction mu (> 0: the wheel slips beyond mu F_n; 0, negative or NaN: off) and the motors' voltage
 *  limit (0/1). */
void wip_plant_model_set_floor(wip_plant_model_t *m, ipc_real_t mu, int voltage_limit);

/** The plant interface of wip_standup_run_with() for this model; m must outlive the run. */
wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m);

#endif /* WIP_PLANT_MODEL_H */

/*
 * A plant that is not the controller's model: the true robot's parameters
 * (Kimura Table 2, at run time, so they can differ from the ones the
 * controller was generated with) and a first-order motor torque lag
 * tau_act' = (tau_cmd - tau_act) / motor_lag.  Kimura Sec. 6 names both --
 * parameter identification error and the unmodelled motor time constant --
 * as causes of the poor theta_w tracking of Fig. 10; sim_wip --scale and
 * --motor-lag reproduce that.  Host simulation only.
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
} wip_plant_model_t;

/** Set the true parameters and the lag (>= 0); the state is set by the stand-up loop.
 *  Check params with wip_model_prepare first: invalid ones give NaN dynamics. */
void wip_plant_model_init(wip_plant_model_t *m, const wip_model_params_t *params, ipc_real_t motor_lag);

/** The robot rests on a seat at psi_0 until the motor torque lifts the body off it. */
void wip_plant_model_set_seat(wip_plant_model_t *m, int seat);

/** Gyro bias [rad/s] and white noise [rad/s rms, >= 0] with a seed (reproducible). */
void wip_plant_model_set_gyro(wip_plant_model_t *m, ipc_real_t bias, ipc_real_t noise, uint32_t seed);

/** A push at time t [s]: psi' jumps by dpsi [rad/s] (an impulse on the body about the axle). */
void wip_plant_model_set_push(wip_plant_model_t *m, ipc_real_t t, ipc_real_t dpsi);

/** The plant interface of wip_standup_run_with() for this model. */
wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m);

#endif /* WIP_PLANT_MODEL_H */

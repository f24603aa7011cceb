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
} wip_plant_model_t;

/** Set the true parameters and the lag (>= 0); the state is set by the stand-up loop.
 *  Check params with wip_model_prepare first: invalid ones give NaN dynamics. */
void wip_plant_model_init(wip_plant_model_t *m, const wip_model_params_t *params, ipc_real_t motor_lag);

/** The plant interface of wip_standup_run_with() for this model. */
wip_plant_ops_t wip_plant_model_ops(wip_plant_model_t *m);

#endif /* WIP_PLANT_MODEL_H */

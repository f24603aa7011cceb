/*
 * Closed-loop stand-up run: plant (RK4 every WIP_DT_PLANT) + controller
 * (every WIP_PERIOD, torque held in between).  Shared by the host
 * simulation (sim_wip.c) and the emulated-MCU program, so both run the
 * same code.  Each control instant is handed to a sink as one sample.
 */
#ifndef WIP_STANDUP_H
#define WIP_STANDUP_H

#include <stdint.h>

#include "wip_controller.h"
#include "wip_plant.h"

typedef struct {
    ipc_real_t t;                 /**< time [s] */
    wip_plant_state_t x;          /**< true plant state at t */
    ipc_real_t tau_act;           /**< torque acting on the wheel at t [N m] (= command without motor lag) */
    wip_controller_t ctl;         /**< controller after its step at t (estimates, references) */
    wip_output_t out;             /**< controller output at t */
    ipc_real_t energy;            /**< T + U of the plant at t [J] */
} wip_standup_sample_t;

typedef void (*wip_standup_sink_t)(void *user, const wip_standup_sample_t *sample);

/** A plant the stand-up loop can drive (the nominal one is built in). */
typedef struct {
    void *plant;
    /** Seat the robot at psi_0, at rest. */
    void (*reset)(void *plant, ipc_real_t psi_0);
    /** Advance by dt [s] with the commanded torque tau_cmd [N m] held. */
    void (*advance)(void *plant, ipc_real_t tau_cmd, ipc_real_t dt);
    /** State, acting torque and total energy T + U now. */
    void (*observe)(const void *plant, wip_plant_state_t *x, ipc_real_t *tau_act, ipc_real_t *energy);
    /** Sensor readings now; NULL: the ideal sensor model wip_plant_sense() of the state. */
    void (*sense)(void *plant, wip_sensors_t *out);
} wip_plant_ops_t;

/** The longest run [s]: round(t_end / WIP_PERIOD) + 1 control instants must fit a uint32_t counter. */
#define WIP_STANDUP_T_END_MAX IPC_REAL(1.0e6)

/**
 * Run a stand-up from the seated angle psi_0 [rad], trajectory of the given
 * order, over [0, t_end] s; calls sink at every control instant.
 * @return WIP_OK, WIP_ERR_ARGUMENT on bad arguments (wip_controller_init rejects psi_0, t_f or order; sink, plant or
 *         one of its reset, advance, observe NULL; t_end not in [0, WIP_STANDUP_T_END_MAX], NaN included): then the sink is never called;
 *         or the controller's status.  The same for the _with and _config variants.
 */
int wip_standup_run(ipc_real_t psi_0, ipc_real_t t_f, int order, ipc_real_t t_end,
                    wip_standup_sink_t sink, void *user);

/** The same loop with a controller configuration (wip_controller_init_config; its status,
 *  WIP_ERR_ARGUMENT or WIP_ERR_LIMIT, is returned when the init fails). */
int wip_standup_run_config(const wip_plant_ops_t *plant, const wip_controller_config_t *cfg, ipc_real_t t_end,
                           wip_standup_sink_t sink, void *user);

/** The nominal plant's interface; `storage` must outlive the run. */
typedef struct {
    wip_plant_state_t x;
    ipc_real_t tau;
} wip_nominal_plant_t;
wip_plant_ops_t wip_nominal_plant_ops(wip_nominal_plant_t *storage);

/** The same loop on another plant (e.g. wip_plant_model.h: parameter errors, motor lag). */
int wip_standup_run_with(const wip_plant_ops_t *plant, ipc_real_t psi_0, ipc_real_t t_f, int order,
                         ipc_real_t t_end, wip_standup_sink_t sink, void *user);

#endif /* WIP_STANDUP_H */

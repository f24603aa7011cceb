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
    wip_controller_t ctl;         /**< controller after its step at t (estimates, references) */
    wip_output_t out;             /**< controller output at t */
    ipc_real_t energy;            /**< T + U of the plant at t [J] */
} wip_standup_sample_t;

typedef void (*wip_standup_sink_t)(void *user, const wip_standup_sample_t *sample);

/**
 * Run a stand-up from the seated angle psi_0 [rad], trajectory of the given
 * order, over [0, t_end] s; calls sink at every control instant.
 * @return WIP_OK, WIP_ERR_ARGUMENT on bad arguments, or the controller's status
 */
int wip_standup_run(ipc_real_t psi_0, ipc_real_t t_f, int order, ipc_real_t t_end,
                    wip_standup_sink_t sink, void *user);

#endif /* WIP_STANDUP_H */

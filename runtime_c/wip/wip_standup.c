/* Closed-loop stand-up run; see wip_standup.h. */
#include "wip_standup.h"

#include <stddef.h>

#include "wip_dynamics.h"

int wip_standup_run(ipc_real_t psi_0, ipc_real_t t_f, int order, ipc_real_t t_end,
                    wip_standup_sink_t sink, void *user)
{
    wip_standup_sample_t s;
    if (sink == NULL || !(t_end >= IPC_REAL(0.0)) ||
        wip_controller_init(&s.ctl, psi_0, t_f, order) != WIP_OK) {
        return WIP_ERR_ARGUMENT;
    }
    const uint32_t steps = (uint32_t)(t_end / WIP_PERIOD + IPC_REAL(0.5));
    s.x.q[0] = psi_0;
    s.x.q[1] = IPC_REAL(0.0);
    s.x.dq[0] = IPC_REAL(0.0);
    s.x.dq[1] = IPC_REAL(0.0);
    for (uint32_t k = 0u; k <= steps; ++k) {
        wip_sensors_t in;
        s.t = (ipc_real_t)k * WIP_PERIOD;
        wip_plant_sense(&s.x, &in);
        wip_controller_step(&s.ctl, &in, &s.out);
        wip_total_energy(s.x.q, s.x.dq, &s.energy);
        sink(user, &s);
        for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
            wip_plant_rk4(&s.x, s.out.tau_w, WIP_DT_PLANT);
        }
    }
    return s.ctl.status;
}

/* Closed-loop stand-up run; see wip_standup.h. */
#include "wip_standup.h"

#include <stddef.h>

#include "wip_dynamics.h"

/* The nominal plant: the model the controller was generated from. */
typedef wip_nominal_plant_t nominal_plant_t;

static void nominal_reset(void *plant, ipc_real_t psi_0)
{
    nominal_plant_t *p = (nominal_plant_t *)plant;
    p->x.q[0] = psi_0;
    p->x.q[1] = IPC_REAL(0.0);
    p->x.dq[0] = IPC_REAL(0.0);
    p->x.dq[1] = IPC_REAL(0.0);
    p->tau = IPC_REAL(0.0);
}

static void nominal_advance(void *plant, ipc_real_t tau_cmd, ipc_real_t dt)
{
    nominal_plant_t *p = (nominal_plant_t *)plant;
    p->tau = tau_cmd;
    wip_plant_rk4(&p->x, tau_cmd, dt);
}

static void nominal_observe(const void *plant, wip_plant_state_t *x, ipc_real_t *tau_act, ipc_real_t *energy)
{
    const nominal_plant_t *p = (const nominal_plant_t *)plant;
    *x = p->x;
    *tau_act = p->tau;
    wip_total_energy(p->x.q, p->x.dq, energy);
}

wip_plant_ops_t wip_nominal_plant_ops(wip_nominal_plant_t *storage)
{
    const wip_plant_ops_t ops = { storage, nominal_reset, nominal_advance, nominal_observe, NULL };
    return ops;
}

static int run(const wip_plant_ops_t *plant, wip_standup_sample_t *s, ipc_real_t psi_0, ipc_real_t t_end,
               wip_standup_sink_t sink, void *user);

int wip_standup_run_with(const wip_plant_ops_t *plant, ipc_real_t psi_0, ipc_real_t t_f, int order,
                         ipc_real_t t_end, wip_standup_sink_t sink, void *user)
{
    wip_standup_sample_t s = { 0 };
    if (wip_controller_init(&s.ctl, psi_0, t_f, order) != WIP_OK) {
        return WIP_ERR_ARGUMENT;
    }
    return run(plant, &s, psi_0, t_end, sink, user);
}

int wip_standup_run_config(const wip_plant_ops_t *plant, const wip_controller_config_t *cfg, ipc_real_t t_end,
                           wip_standup_sink_t sink, void *user)
{
    wip_standup_sample_t s = { 0 };
    if (cfg == NULL) {
        return WIP_ERR_ARGUMENT;
    }
    const int st = wip_controller_init_config(&s.ctl, cfg);
    if (st != WIP_OK) {
        return st;            /* WIP_ERR_ARGUMENT, or WIP_ERR_LIMIT */
    }
    return run(plant, &s, cfg->psi_seat, t_end, sink, user);
}

static int run(const wip_plant_ops_t *plant, wip_standup_sample_t *s, ipc_real_t psi_0, ipc_real_t t_end,
               wip_standup_sink_t sink, void *user)
{
    /* t_end bounded: (uint32_t) of t_end / WIP_PERIOD beyond 2^32 (or of +inf) is undefined behaviour (C99
     * 6.3.1.4; found by the fuzzer with -fsanitize=float-cast-overflow) */
    if (plant == NULL || plant->reset == NULL || plant->advance == NULL || plant->observe == NULL || sink == NULL
        || !(t_end >= IPC_REAL(0.0)) || !(t_end <= WIP_STANDUP_T_END_MAX)) {
        return WIP_ERR_ARGUMENT;
    }
    const uint32_t steps = (uint32_t)(t_end / WIP_PERIOD + IPC_REAL(0.5));
    plant->reset(plant->plant, psi_0);
    for (uint32_t k = 0u; k <= steps; ++k) {
        wip_sensors_t in;
        s->t = (ipc_real_t)k * WIP_PERIOD;
        plant->observe(plant->plant, &s->x, &s->tau_act, &s->energy);
        if (plant->sense != NULL) {
            plant->sense(plant->plant, &in);
        } else {
            wip_plant_sense(&s->x, &in);
        }
        wip_controller_step(&s->ctl, &in, &s->out);
        sink(user, s);
        for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
            plant->advance(plant->plant, s->out.tau_w, WIP_DT_PLANT);
        }
    }
    return s->ctl.status;
}

int wip_standup_run(ipc_real_t psi_0, ipc_real_t t_f, int order, ipc_real_t t_end,
                    wip_standup_sink_t sink, void *user)
{
    nominal_plant_t p = { { { 0 }, { 0 } }, 0 };
    const wip_plant_ops_t ops = { &p, nominal_reset, nominal_advance, nominal_observe, NULL };
    return wip_standup_run_with(&ops, psi_0, t_f, order, t_end, sink, user);
}

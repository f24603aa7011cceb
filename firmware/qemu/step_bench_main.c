/*
 * Per-step cost of the controller alone on the emulated MCU.  The closed
 * loop is the one of wip_standup_run() (sense, controller step, RK4 plant
 * substeps) for the simulation case, but the call to wip_controller_step()
 * is bracketed by two marker functions.  The counting plugin
 * (firmware/plugin/insn_count.c) records the instructions executed from
 * fw_marker_begin to fw_marker_end; FW_CAL_PAIRS empty pairs first measure
 * the bracket's own cost, which the analysis subtracts.
 *
 *   BENCH <precision> cal=<pairs> then per order: ORDER <order> <steps> <status>
 */
#include <stdint.h>

#include "fw_cases.h"
#include "fw_markers.h"
#include "fw_out.h"
#include "wip_controller.h"
#include "wip_dynamics.h"
#include "wip_plant.h"

static int run(const fw_case_t *c, int order, uint32_t *steps_done)
{
    wip_controller_t ctl;
    wip_plant_state_t x;
    if (wip_controller_init(&ctl, c->psi_0, c->t_f, order) != WIP_OK) {
        return WIP_ERR_ARGUMENT;
    }
    const uint32_t steps = (uint32_t)(c->t_end / WIP_PERIOD + IPC_REAL(0.5));
    x.q[0] = c->psi_0;
    x.q[1] = IPC_REAL(0.0);
    x.dq[0] = IPC_REAL(0.0);
    x.dq[1] = IPC_REAL(0.0);
    *steps_done = 0;
    for (uint32_t k = 0u; k <= steps; ++k) {
        wip_sensors_t in;
        wip_output_t out;
        wip_plant_sense(&x, &in);
        fw_marker_begin();
        wip_controller_step(&ctl, &in, &out);
        fw_marker_end();
        *steps_done += 1u;
        for (int j = 0; j < WIP_PLANT_SUBSTEPS; ++j) {
            wip_plant_rk4(&x, out.tau_w, WIP_DT_PLANT);
        }
    }
    return ctl.status;
}

int main(void)
{
    static const fw_case_t cases[] = FW_CASES;
    fw_line_t l;
    l.len = 0;
    fw_marker_calibrate();
    fw_line_str(&l, "BENCH " IPC_PRECISION_NAME " cal=");
    fw_line_u32(&l, FW_CAL_PAIRS);
    fw_line_str(&l, " case=");
    fw_line_str(&l, cases[0].name);
    fw_line_str(&l, "\n");
    fw_line_flush(&l);
    int failures = 0;
    for (int order = 5; order <= 6; ++order) {
        uint32_t steps = 0;
        const int st = run(&cases[0], order, &steps);
        fw_line_str(&l, "ORDER ");
        fw_line_u32(&l, (uint32_t)order);
        fw_line_str(&l, " ");
        fw_line_u32(&l, steps);
        fw_line_str(&l, " ");
        fw_line_u32(&l, (uint32_t)st);
        fw_line_str(&l, "\n");
        fw_line_flush(&l);
        failures += (st != WIP_OK);
    }
    return failures;
}

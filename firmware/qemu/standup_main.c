/*
 * Bare-metal stand-up on the emulated MCU: wip_standup_run() (plant RK4 +
 * controller, cycle by cycle) for each case of fw_cases.h, every control
 * instant reported over semihosting as the IEEE bits of the same columns
 * that the host simulation (sim_wip) writes:
 *
 *   BEGIN <case> <order> <precision>
 *   S <k> <21 hex values> <status>
 *   END <case> <order> <status of wip_standup_run> <samples>
 *
 * Exit status 0 iff every run returned WIP_OK.
 */
#include <stdint.h>

#include "fw_cases.h"
#include "fw_out.h"
#include "wip_standup.h"

typedef struct {
    fw_line_t line;
    uint32_t samples;
} run_t;

static void sink(void *user, const wip_standup_sample_t *s)
{
    run_t *r = (run_t *)user;
    fw_line_t *l = &r->line;
    const ipc_real_t v[] = {
        s->t, s->x.q[0], s->x.dq[0], s->x.q[1], s->x.dq[1],
        s->ctl.psi, s->ctl.dpsi, s->ctl.theta_w, s->ctl.dtheta_w,
        s->out.psi_ref[0], s->out.psi_ref[1], s->out.psi_ref[2],
        s->out.theta_w_ref[0], s->out.theta_w_ref[1],
        s->out.tau_w, s->out.tau_w_unsat,
        s->out.voltage[0], s->out.voltage[1], s->out.voltage[2], s->out.voltage[3],
        s->energy,
    };
    fw_line_str(l, "S ");
    fw_line_u32(l, r->samples);
    for (unsigned i = 0; i < sizeof v / sizeof v[0]; ++i) {
        fw_line_real(l, v[i]);
    }
    fw_line_str(l, " ");
    fw_line_u32(l, (uint32_t)s->out.status);
    fw_line_str(l, "\n");
    fw_line_flush(l);
    r->samples += 1u;
}

int main(void)
{
    static const fw_case_t cases[] = FW_CASES;
    int failures = 0;
    for (unsigned c = 0; c < sizeof cases / sizeof cases[0]; ++c) {
        for (int order = 5; order <= 6; ++order) {
            run_t r;
            r.line.len = 0;
            r.samples = 0;
            fw_line_str(&r.line, "BEGIN ");
            fw_line_str(&r.line, cases[c].name);
            fw_line_str(&r.line, " ");
            fw_line_u32(&r.line, (uint32_t)order);
            fw_line_str(&r.line, " " IPC_PRECISION_NAME "\n");
            fw_line_flush(&r.line);
            const int st = wip_standup_run(cases[c].psi_0, cases[c].t_f, order, cases[c].t_end, sink, &r);
            fw_line_str(&r.line, "END ");
            fw_line_str(&r.line, cases[c].name);
            fw_line_str(&r.line, " ");
            fw_line_u32(&r.line, (uint32_t)order);
            fw_line_str(&r.line, " ");
            fw_line_u32(&r.line, (uint32_t)st);
            fw_line_str(&r.line, " ");
            fw_line_u32(&r.line, r.samples);
            fw_line_str(&r.line, "\n");
            fw_line_flush(&r.line);
            failures += (st != WIP_OK);
        }
    }
    return failures;
}

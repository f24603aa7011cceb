/*
 * The BIPED compensation loop on the emulated Cortex-M4F: the host program
 * runtime_c/biped/sim_biped.c itself (compiled with -Dmain=sim_biped_main),
 * writing its CSV to a host file through semihosting (newlib stdio over
 * rdimon), so the target's CSV compares with the host's
 * build/runs/<precision>/biped_scenario.csv column by column.
 *
 * Linked with -Wl,--wrap=biped_comp_step: every call of the compensation
 * step from sim_biped goes through __wrap_biped_comp_step below, which
 * brackets it with the instruction-count markers (FF stage, then FB stage,
 * every cycle).  Built with -DFW_BIPED_LOOKAHEAD: sim_biped --lookahead, the loop
 * as the host's look-ahead loop configures it (sim_biped_run --lookahead 1: FF
 * stage with the LQR and this cycle's force bias, FB stage with the internal
 * model and the PI on its pendulum's offset, cfg.K_int = BIPED_FB_K_INT),
 * biped_comp_pose_next counted as well.
 */
#include "biped_comp.h"
#include "fw_markers.h"

#ifndef FW_BIPED_OUT
#error "FW_BIPED_OUT (the CSV path on the host) must be defined"
#endif

int sim_biped_main(int argc, char **argv);
int __real_biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out);
int __wrap_biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out);

int __wrap_biped_comp_step(biped_comp_t *st, const biped_comp_input_t *in, biped_comp_output_t *out)
{
    fw_marker_begin();
    const int r = __real_biped_comp_step(st, in, out);
    fw_marker_end();
    return r;
}

#ifdef FW_BIPED_LOOKAHEAD
/* The look-ahead loop's FB stage also predicts its next pose each cycle (-Wl,--wrap=biped_comp_pose_next):
 * counted too, so that a cycle is FF step, pose_next, FB step. */
void __real_biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                                 ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next, ipc_real_t *theta_body_mdfd_next);
void __wrap_biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                                 ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next, ipc_real_t *theta_body_mdfd_next);

void __wrap_biped_comp_pose_next(const biped_comp_t *st, ipc_real_t ddz_pend, ipc_real_t x_body_next,
                                 ipc_real_t theta_body_next, ipc_real_t *x_body_mdfd_next, ipc_real_t *theta_body_mdfd_next)
{
    fw_marker_begin();
    __real_biped_comp_pose_next(st, ddz_pend, x_body_next, theta_body_next, x_body_mdfd_next, theta_body_mdfd_next);
    fw_marker_end();
}
#endif

/* newlib's rename() is link() + unlink(), which semihosting lacks; librdimon
 * has _rename (SYS_RENAME): retarget rename() to it, as board support does. */
int _rename(const char *from, const char *to);
int rename(const char *from, const char *to);
int rename(const char *from, const char *to) { return _rename(from, to); }

int main(void)
{
    static char arg0[] = "sim_biped", arg1[] = "--out", arg2[] = FW_BIPED_OUT;
#ifdef FW_BIPED_LOOKAHEAD
    static char arg3[] = "--lookahead";
    char *argv[] = {arg0, arg1, arg2, arg3, 0};
    fw_marker_calibrate();
    return sim_biped_main(4, argv);
#else
    char *argv[] = {arg0, arg1, arg2, 0};
    fw_marker_calibrate();
    return sim_biped_main(3, argv);
#endif
}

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
 * every cycle).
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

/* newlib's rename() is link() + unlink(), which semihosting lacks; librdimon
 * has _rename (SYS_RENAME): retarget rename() to it, as board support does. */
int _rename(const char *from, const char *to);
int rename(const char *from, const char *to);
int rename(const char *from, const char *to) { return _rename(from, to); }

int main(void)
{
    static char arg0[] = "sim_biped", arg1[] = "--out", arg2[] = FW_BIPED_OUT;
    char *argv[] = {arg0, arg1, arg2, 0};
    fw_marker_calibrate();
    return sim_biped_main(3, argv);
}

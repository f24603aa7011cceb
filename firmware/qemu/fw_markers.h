/* Instruction-count markers: the counting plugin (firmware/plugin/insn_count.c)
 * counts the instructions executed from the first instruction of
 * fw_marker_begin to the first instruction of fw_marker_end. */
#ifndef FW_MARKERS_H
#define FW_MARKERS_H

#include <stdint.h>

/* Empty begin/end pairs run first, to measure the bracket's own cost. */
#define FW_CAL_PAIRS 16u

__attribute__((noinline)) void fw_marker_begin(void);
__attribute__((noinline)) void fw_marker_end(void);
void fw_marker_calibrate(void);   /* FW_CAL_PAIRS empty pairs */

#endif

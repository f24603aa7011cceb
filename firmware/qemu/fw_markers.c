/* See fw_markers.h.  Distinct bodies, so that no identical-code folding merges them. */
#include "fw_markers.h"

volatile uint32_t fw_marker_sink;

void fw_marker_begin(void) { fw_marker_sink = 1u; }
void fw_marker_end(void) { fw_marker_sink = 2u; }

void fw_marker_calibrate(void)
{
    for (uint32_t i = 0; i < FW_CAL_PAIRS; ++i) {
        fw_marker_begin();
        fw_marker_end();
    }
}

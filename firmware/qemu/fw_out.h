/* Semihosting output helpers of the emulated-MCU programs: exact values as
 * the hexadecimal IEEE-754 bits of ipc_real_t, no printf, no float formatting
 * (so nothing but the code under test does floating point). */
#ifndef FW_OUT_H
#define FW_OUT_H

#include <stddef.h>
#include <stdint.h>

#include "ipc_real.h"

typedef struct {
    char buf[512];
    size_t len;
} fw_line_t;

void fw_line_str(fw_line_t *l, const char *s);
void fw_line_u32(fw_line_t *l, uint32_t v);           /* decimal */
void fw_line_real(fw_line_t *l, ipc_real_t v);        /* ' ' + hex bits */
void fw_line_flush(fw_line_t *l);                     /* write to stdout (semihosting) */

#endif

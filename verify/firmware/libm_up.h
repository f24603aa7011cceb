/*
 * Forced include of build/double/ulp_replay_libm_up (verify/firmware/ulp_envelope.py): every sin
 * and cos that code compiled with it calls returns the next double above libm's value: one ulp
 * off, always in the same direction, the coherent worst case of two libms that differ by an ulp
 * (glibc on the host, newlib on the emulated MCU).  Double only.
 */
#ifndef LIBM_UP_H
#define LIBM_UP_H
#include <math.h>

static inline double libm_up_sin(double x) { return nextafter(sin(x), INFINITY); }
static inline double libm_up_cos(double x) { return nextafter(cos(x), INFINITY); }
#define sin(x) libm_up_sin(x)
#define cos(x) libm_up_cos(x)

#endif

/* WIP plant: RK4 on the generated forward dynamics; sensor model. */
#include "wip_plant.h"

#include <math.h>

#include "wip_dynamics.h"

static void derivative(const ipc_real_t q[2], const ipc_real_t dq[2], ipc_real_t tau_w,
                       ipc_real_t dxq[2], ipc_real_t dxdq[2])
{
    dxq[0] = dq[0];
    dxq[1] = dq[1];
    wip_forward_dynamics(q, dq, tau_w, dxdq);
}

void wip_plant_rk4(wip_plant_state_t *x, ipc_real_t tau_w, ipc_real_t dt)
{
    ipc_real_t k1q[2], k1d[2], k2q[2], k2d[2], k3q[2], k3d[2], k4q[2], k4d[2], q[2], dq[2];
    const ipc_real_t half = IPC_REAL(0.5) * dt;
    int i;
    derivative(x->q, x->dq, tau_w, k1q, k1d);
    for (i = 0; i < 2; ++i) { q[i] = x->q[i] + half * k1q[i]; dq[i] = x->dq[i] + half * k1d[i]; }
    derivative(q, dq, tau_w, k2q, k2d);
    for (i = 0; i < 2; ++i) { q[i] = x->q[i] + half * k2q[i]; dq[i] = x->dq[i] + half * k2d[i]; }
    derivative(q, dq, tau_w, k3q, k3d);
    for (i = 0; i < 2; ++i) { q[i] = x->q[i] + dt * k3q[i]; dq[i] = x->dq[i] + dt * k3d[i]; }
    derivative(q, dq, tau_w, k4q, k4d);
    for (i = 0; i < 2; ++i) {
        x->q[i] += dt / IPC_REAL(6.0) * (k1q[i] + IPC_REAL(2.0) * k2q[i] + IPC_REAL(2.0) * k3q[i] + k4q[i]);
        x->dq[i] += dt / IPC_REAL(6.0) * (k1d[i] + IPC_REAL(2.0) * k2d[i] + IPC_REAL(2.0) * k3d[i] + k4d[i]);
    }
}

void wip_plant_sense(const wip_plant_state_t *x, wip_sensors_t *out)
{
    /* No float-to-integer conversion may see a value outside the integer's range (C99 6.3.1.4: undefined
     * behaviour; found by the fuzzer with -fsanitize=float-cast-overflow): the gyro saturates and reads a
     * NaN rate as 0; the encoder count wraps modulo 2^32 like the hardware's free-running counter (wip_hw.h),
     * a non-finite angle reads as 0.  In range both are the plain conversions, bit for bit as before. */
    const ipc_real_t two32 = IPC_REAL(4294967296.0), two31 = IPC_REAL(2147483648.0);
    const ipc_real_t raw = IPC_FLOOR(x->dq[0] / WIP_GYRO_LSB + IPC_REAL(0.5));
    const ipc_real_t gyro = raw > IPC_REAL(32767.0) ? IPC_REAL(32767.0)
                            : (raw < IPC_REAL(-32768.0) ? IPC_REAL(-32768.0) : (raw == raw ? raw : IPC_REAL(0.0)));
    const ipc_real_t phi = WIP_GAMMA * (x->q[1] - x->q[0]);
    ipc_real_t c = IPC_FLOOR(phi * ((ipc_real_t)WIP_ENCODER_COUNTS / IPC_REAL(6.283185307179586)));
    if (!(IPC_FABS(c) < two31)) {
        if (!isfinite(c)) {
            c = IPC_REAL(0.0);                              /* NaN or +-inf */
        } else {
            c -= two32 * IPC_FLOOR(c / two32);              /* exact (Sterbenz): [0, 2^32) */
            if (c >= two31) {
                c -= two32;                                 /* exact: [-2^31, 0) */
            }
        }
    }
    out->gyro = (int16_t)gyro;
    out->encoder[0] = (int32_t)c;
    out->encoder[1] = (int32_t)c;
}

/*
 * The full model's share of the BIPED look-ahead loop on the emulated Cortex-M4F (session 9): what
 * sim_biped_run --lookahead 1 evaluates each 5 ms cycle besides the two compensation stages (counted
 * by biped_main.c): the legs' inverse kinematics of three poses (the FF stage's alpha_0 at k+1, the FB
 * stage's alpha_2 at k and the predicted k+1: biped_full_leg_ik six times) and the reaction by central
 * differences twice (alpha_0 for the FF stage, alpha_2 for the FB stage; each biped_full_ground_reaction_bd
 * forward and backward: four calls).
 *
 * Poses of a running body (1.667 m/s, the scenario's speed), hip height and pitch oscillating, one
 * foot near the floor under the hip and one swinging; for each of FW_FULL_SAMPLES samples the program brackets with
 * the count markers, in this order: leg 0's and leg 1's biped_full_leg_ik, then the forward and the
 * backward biped_full_ground_reaction_bd over the samples k-1, k, k+1 (the plugin prints one count per
 * pair, verify/firmware/biped.py reads them).  Exit 0 when every IK solved and every reaction is finite.
 */
#include <math.h>

#include "biped_full_model.h"
#include "fw_markers.h"

#define FW_FULL_SAMPLES 64
#define FW_DT IPC_REAL(0.005)

static void pose(int k, ipc_real_t q[9], int *ok)
{
    const ipc_real_t t = (ipc_real_t)k * FW_DT;
    const ipc_real_t body[3] = {IPC_REAL(1.667) * t, IPC_REAL(0.56) + IPC_REAL(0.02) * IPC_SIN(IPC_REAL(20.0) * t),
                                IPC_REAL(0.02) * IPC_SIN(IPC_REAL(12.0) * t)};
    const ipc_real_t stance[3] = {body[0] + IPC_REAL(0.05) * IPC_SIN(IPC_REAL(10.0) * t), IPC_REAL(0.07), IPC_REAL(0.0)};
    const ipc_real_t swing[3] = {body[0] - IPC_REAL(0.05) + IPC_REAL(0.15) * IPC_SIN(IPC_REAL(8.0) * t),
                                 IPC_REAL(0.12) + IPC_REAL(0.05) * IPC_SIN(IPC_REAL(16.0) * t), IPC_REAL(0.0)};
    q[0] = body[0];
    q[1] = body[1];
    q[2] = body[2];
    fw_marker_begin();
    const int32_t s0 = biped_full_leg_ik(body, stance, q + 3);
    fw_marker_end();
    fw_marker_begin();
    const int32_t s1 = biped_full_leg_ik(body, swing, q + 6);
    fw_marker_end();
    *ok = *ok && s0 != BIPED_FULL_IK_OUT_OF_REACH && s0 != BIPED_FULL_IK_ERR_ARGUMENT
          && s1 != BIPED_FULL_IK_OUT_OF_REACH && s1 != BIPED_FULL_IK_ERR_ARGUMENT;
}

int main(void)
{
    ipc_real_t q[3][9];
    int ok = 1;
    fw_marker_calibrate();
    pose(-1, q[0], &ok);
    pose(0, q[1], &ok);
    for (int k = 0; k < FW_FULL_SAMPLES; ++k) {
        ipc_real_t R1[3], R2[3];
        pose(k + 1, q[2], &ok);
        fw_marker_begin();
        biped_full_ground_reaction_bd(q[0], q[1], q[2], FW_DT, q[1][0], IPC_REAL(0.0), R1);
        fw_marker_end();
        fw_marker_begin();
        biped_full_ground_reaction_bd(q[2], q[1], q[0], FW_DT, q[1][0], IPC_REAL(0.0), R2);
        fw_marker_end();
        for (int i = 0; i < 3; ++i) {
            ok = ok && isfinite(R1[i]) && isfinite(R2[i]);
        }
        for (int i = 0; i < 9; ++i) {
            q[0][i] = q[1][i];
            q[1][i] = q[2][i];
        }
    }
    return ok ? 0 : 1;
}

/*
 * Seven-link sagittal full model of the running loop (Takenaka Fig. 1 (b)):
 * leg inverse kinematics, link CoMs, and the ground reaction of a motion from
 * three consecutive poses by backward differences (Sec. 4.5).
 *
 * Hand-written stand-in until the emitted full model of issue 7 lands; the
 * robot's constants are run-time data (the gait file's header), the same
 * numbers derive/biped/gait_robot.py and verify/reference/biped_running.py use.
 *
 * Conventions (docs/biped_running.md): world x forward, z up, floor z = 0; a
 * pitch th > 0 leans a link forward: a link-frame vector (a_x, a_z) is, in the
 * world, (cos th a_x + sin th a_z, -sin th a_x + cos th a_z).  Body pose
 * (x_b, z_b, theta_b) at the hip axis, foot pose (x_f, z_f, theta_f) at the
 * ankle; knee > 0 bent forward.  Links in the order body, thigh0, shank0,
 * foot0, thigh1, shank1, foot1.
 *
 * Ground reaction: the total force (F_x forward, F_z up, N) and pitch moment M
 * (N m) the floor exerts on the robot about the floor point (x_P, 0), with the
 * sign of the compensation core's M_full / M_mdfd: M = -F_z (x_ZMP - x_P), i.e.
 * M = sum_j m_j [z_j a_x,j - (x_j - x_P)(a_z,j + g)] + I_j theta_j''.
 */
#ifndef BIPED_FULL_H
#define BIPED_FULL_H

#include <stdint.h>

#include "ipc_real.h"

#define BIPED_FULL_LINKS 7
#define BIPED_FULL_OK 0
#define BIPED_FULL_ERR_REACH 1    /**< an ankle lies beyond l_thigh + l_shank from the hip, or a NaN */

/** Robot constants (SI); masses and inertias per link in link order. */
typedef struct {
    ipc_real_t m[BIPED_FULL_LINKS];   /**< kg */
    ipc_real_t I[BIPED_FULL_LINKS];   /**< kg m^2, about the link CoM */
    ipc_real_t c_body;                /**< torso CoM above the hip axis, m */
    ipc_real_t l_thigh, c_thigh;      /**< hip-knee length; hip to thigh CoM along the thigh, m */
    ipc_real_t l_shank, c_shank;      /**< knee-ankle length; knee to shank CoM, m */
    ipc_real_t cx_foot, cz_foot;      /**< foot CoM in the foot frame from the ankle, m */
} biped_full_robot_t;

/** One pose of the robot: link CoMs and pitches, knee angles. */
typedef struct {
    ipc_real_t x[BIPED_FULL_LINKS], z[BIPED_FULL_LINKS], th[BIPED_FULL_LINKS];  /**< m, m, rad */
    ipc_real_t knee[2];               /**< rad, >= 0 */
} biped_full_pose_t;

/**
 * Leg IK and link CoMs of the pose (body, foot0, foot1 each (x, z, theta)).
 * @return BIPED_FULL_OK, or BIPED_FULL_ERR_REACH (out untouched) if an ankle is
 *         out of reach or an input is not finite
 */
int biped_full_pose(const biped_full_robot_t *rb, const ipc_real_t body[3], const ipc_real_t foot0[3],
                    const ipc_real_t foot1[3], biped_full_pose_t *out);

/**
 * Ground reaction at the pose p0 from the poses p0 (now), p1 (one sample
 * earlier), p2 (two earlier): accelerations by backward differences
 * (p0 - 2 p1 + p2)/dt^2, Newton-Euler of the whole body.
 * @param x_P the floor point of the moment (the target ZMP), m
 * @param out F_x [N], F_z [N], M about (x_P, 0) [N m]
 */
void biped_full_reaction(const biped_full_robot_t *rb, const biped_full_pose_t *p0, const biped_full_pose_t *p1,
                         const biped_full_pose_t *p2, ipc_real_t dt, ipc_real_t g, ipc_real_t x_P,
                         ipc_real_t out[3]);

#endif /* BIPED_FULL_H */

/* Board of the example (board_hil.c): the 1 ms tick and the simulated robot. */
#ifndef BOARD_H
#define BOARD_H

#include "ipc_real.h"

void board_init(ipc_real_t psi_0);     /* the robot sits at psi_0 */
void board_wait_for_tick(void);        /* returns at the next 1 ms tick */
ipc_real_t board_body_angle(void);     /* true body angle (for the check) */

#endif

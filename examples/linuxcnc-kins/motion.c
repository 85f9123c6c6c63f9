/* Drives a pkmkins module the way LinuxCNC's motion controller does, for the tests: loads it
 * (rtapi_app_main, with HAL stand-ins), checks kinematicsType, then every period of the path
 * on standard input (one world pose per line: X Y Z [A B C], mm and degrees) calls
 * kinematicsInverse, then kinematicsForward from the previous pose, and prints the joints and
 * the forward pose (or "refused"). */
#include <stdio.h>

#include "kinematics.h"

/* The HAL calls of rtapi_app_main and rtapi_app_exit. */
int hal_init(const char *name) {
    (void)name;
    return 1;
}
int hal_ready(int comp_id) {
    (void)comp_id;
    return 0;
}
int hal_exit(int comp_id) {
    (void)comp_id;
    return 0;
}
int rtapi_app_main(void);
void rtapi_app_exit(void);

#ifndef AXES
#error "define AXES (3 or 6)"
#endif

int main(void) {
    EmcPose previous = {{0.0, 0.0, 0.0}, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
    int first = 1;
    if (rtapi_app_main() != 0 || kinematicsType() != KINEMATICS_BOTH) {
        return 2;
    }
    for (;;) {
        EmcPose world = {{0.0, 0.0, 0.0}, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        double v[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, joints[AXES];
        KINEMATICS_FORWARD_FLAGS fflags = 0;
        KINEMATICS_INVERSE_FLAGS iflags = 0;
        int k;
        for (k = 0; k < AXES; ++k) {
            if (scanf("%lf", &v[k]) != 1) {
                rtapi_app_exit();
                return 0;
            }
        }
        world.tran.x = v[0];
        world.tran.y = v[1];
        world.tran.z = v[2];
        world.a = v[3];
        world.b = v[4];
        world.c = v[5];
        if (first) {
            previous = world;
            first = 0;
        }
        if (kinematicsInverse(&world, joints, &iflags, &fflags) != 0) {
            printf("refused\n");
            continue;
        }
        if (kinematicsForward(joints, &previous, &fflags, &iflags) != 0) {
            printf("refused\n");
            continue;
        }
        for (k = 0; k < AXES; ++k) {
            printf("%.17g ", joints[k]);
        }
        printf("%.17g %.17g %.17g %.17g %.17g %.17g\n", previous.tran.x, previous.tran.y,
               previous.tran.z, previous.a, previous.b, previous.c);
    }
}

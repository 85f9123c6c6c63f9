/* A LinuxCNC kinematics module on the C that `pkmc emit-c` prints for a robot, the same
 * source for the Gough-Stewart platform and the Delta: built with -DPKM_GOUGH_STEWART (joints:
 * the six leg lengths in mm; world: X Y Z in mm, A B C = roll, pitch, yaw in degrees) or
 * -DPKM_DELTA (joints: the three arm angles in degrees; world: X Y Z in mm).
 *
 * kinematicsInverse is the closed-form IKM; kinematicsForward is Newton's FKM started from the
 * pose LinuxCNC passes in `world` (the previous one), so it tracks the assembly mode; both
 * return -1 (and leave their outputs as they were) when pkm refuses the pose or joints. */
#include "rtapi.h"
#include "rtapi_app.h"
#include "hal.h"
#include "kinematics.h"

#if defined(PKM_GOUGH_STEWART)
#include "gough_stewart.h"
#define R(name) gough_stewart_##name
#define PKM_N 6
#define KINS_NAME "pkmkins_gough_stewart"
#elif defined(PKM_DELTA)
#include "delta.h"
#define R(name) delta_##name
#define PKM_N 3
#define KINS_NAME "pkmkins_delta"
#else
#error "define PKM_GOUGH_STEWART or PKM_DELTA"
#endif

#define MM_PER_M 1000.0
#define DEG_PER_RAD (180.0 / 3.14159265358979323846)

/* The pose in pkm's units (m, rad) from LinuxCNC's world coordinates. */
static void pose_of(const EmcPose *w, double x[PKM_N]) {
    x[0] = w->tran.x / MM_PER_M;
    x[1] = w->tran.y / MM_PER_M;
    x[2] = w->tran.z / MM_PER_M;
#if PKM_N == 6
    x[3] = w->a / DEG_PER_RAD;
    x[4] = w->b / DEG_PER_RAD;
    x[5] = w->c / DEG_PER_RAD;
#endif
}

/* LinuxCNC's world coordinates from the pose (the other axes untouched). */
static void world_of(const double x[PKM_N], EmcPose *w) {
    w->tran.x = x[0] * MM_PER_M;
    w->tran.y = x[1] * MM_PER_M;
    w->tran.z = x[2] * MM_PER_M;
#if PKM_N == 6
    w->a = x[3] * DEG_PER_RAD;
    w->b = x[4] * DEG_PER_RAD;
    w->c = x[5] * DEG_PER_RAD;
#endif
}

/* Joint units: leg lengths in mm (prismatic), arm angles in degrees (revolute). */
#if PKM_N == 6
#define JOINT_SCALE MM_PER_M
#else
#define JOINT_SCALE DEG_PER_RAD
#endif

int kinematicsForward(const double *joints, EmcPose *world, const KINEMATICS_FORWARD_FLAGS *fflags,
                      KINEMATICS_INVERSE_FLAGS *iflags) {
    R(params) p = R(params_nominal)();
    double q[PKM_N], start[PKM_N], x[PKM_N];
    int k;
    (void)fflags;
    (void)iflags;
    for (k = 0; k < PKM_N; ++k) {
        q[k] = joints[k] / JOINT_SCALE;
    }
    pose_of(world, start);
    if (R(fkm)(&p, q, start, NULL, x, NULL, NULL, NULL) != 0) {
        return -1;
    }
    world_of(x, world);
    return 0;
}

int kinematicsInverse(const EmcPose *world, double *joints, const KINEMATICS_INVERSE_FLAGS *iflags,
                      KINEMATICS_FORWARD_FLAGS *fflags) {
    R(params) p = R(params_nominal)();
    double x[PKM_N], q[PKM_N];
    int k;
    (void)iflags;
    (void)fflags;
    pose_of(world, x);
    if (R(ikm)(&p, x, q, NULL) != 0) {
        return -1;
    }
    for (k = 0; k < PKM_N; ++k) {
        joints[k] = q[k] * JOINT_SCALE;
    }
    return 0;
}

int kinematicsHome(EmcPose *world, double *joints, KINEMATICS_FORWARD_FLAGS *fflags,
                   KINEMATICS_INVERSE_FLAGS *iflags) {
    *fflags = 0;
    *iflags = 0;
    return kinematicsForward(joints, world, fflags, iflags);
}

KINEMATICS_TYPE kinematicsType(void) {
    return KINEMATICS_BOTH;
}

KINS_NOT_SWITCHABLE
EXPORT_SYMBOL(kinematicsType);
EXPORT_SYMBOL(kinematicsForward);
EXPORT_SYMBOL(kinematicsInverse);
EXPORT_SYMBOL(kinematicsHome);
MODULE_LICENSE("GPL");

static int comp_id;

int rtapi_app_main(void) {
    comp_id = hal_init(KINS_NAME);
    if (comp_id < 0) {
        return comp_id;
    }
    hal_ready(comp_id);
    return 0;
}

void rtapi_app_exit(void) {
    hal_exit(comp_id);
}

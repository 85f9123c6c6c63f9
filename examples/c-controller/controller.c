/* The H4 redundant-sensor controller of Marquet et al. (ICRA 2002) at 1 kHz, in plain C on
 * the code `pkmc emit-c robots/h4.robot` prints (h4.h, h4.c). It replays a recorded trace
 * (one period per line: the set-point x_d (4), its rate xd_dot (4), the measured motors q (4)
 * and gripper reading r (1), SI units) and prints the four motor torques of each period.
 *
 * Each period is pkm's `RedundantPd::step`: q_d = IKM(x_d), qd_dot = J^-1 xd_dot, the sensor
 * monitor, the joint error e = M+(x_d, q_d) [q_d - q; (r_d - r) / ratio] (q_d - q on a fault
 * or a refused TEJ), then the PID u = kp e + ki int(e) + kd (qd_dot - qdot). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "h4.h"

#define DT 1e-3
#define INERTIA 0.02
#define PI 3.14159265358979323846

/* The monitor of pkm::control::SensorMonitor with FaultConfig's defaults. */
#define MAX_INNOVATION 0.2
#define FROZEN_STEPS 50
#define FROZEN_MOTION 1e-3

typedef struct {
    double kp, ki, kd;
    double integral[H4_N];
    double q_prev[H4_N];
    int have_prev;
    double last[H4_R];
    int have_last;
    unsigned long count[H4_R];
    double anchor[H4_R];
} controller;

/* Whether the readings pass the monitor (and its state advanced), as SensorMonitor::check. */
static int monitor_ok(controller *c, const double r[H4_R], const double r_d[H4_R]) {
    int k, fault = 0;
    for (k = 0; k < H4_R; ++k) {
        if (!isfinite(r[k])) {
            return 0;
        }
    }
    for (k = 0; k < H4_R; ++k) {
        double moved;
        if (c->have_last && memcmp(&r[k], &c->last[k], sizeof(double)) == 0) {
            ++c->count[k];
        } else {
            c->count[k] = 0;
            c->anchor[k] = r_d[k];
        }
        c->last[k] = r[k];
        moved = fabs((r_d[k] - c->anchor[k]) / h4_sensor_ratios[k]);
        if (!fault && c->count[k] >= FROZEN_STEPS && moved > FROZEN_MOTION) {
            fault = 1;
        }
    }
    c->have_last = 1;
    if (fault) {
        return 0;
    }
    for (k = 0; k < H4_R; ++k) {
        double innovation = fabs((r[k] - r_d[k]) / h4_sensor_ratios[k]);
        if (!(innovation <= MAX_INNOVATION)) {
            return 0;
        }
    }
    return 1;
}

/* One period: the torques u, or a status (the controller's state then unchanged). */
static h4_status step(controller *c, const h4_params *p, const double x_d[H4_N],
                      const double xd_dot[H4_N], const double q[H4_N], const double r[H4_R],
                      double u[H4_N]) {
    double q_d[H4_N], jinv[H4_N * H4_N], qd_dot[H4_N], r_d[H4_R], eq[H4_N], er[H4_R], e[H4_N];
    double integral[H4_N], v[4 * H4_N + H4_R];
    controller next = *c;
    h4_status s;
    int i, j;
    memcpy(v, x_d, sizeof(double) * H4_N);
    memcpy(v + H4_N, xd_dot, sizeof(double) * H4_N);
    memcpy(v + 2 * H4_N, q, sizeof(double) * H4_N);
    for (i = 0; i < 3 * H4_N; ++i) {
        if (!isfinite(v[i])) {
            return H4_NON_FINITE;
        }
    }
    if ((s = h4_ikm(p, x_d, q_d, NULL)) != H4_OK) {
        return s;
    }
    if ((s = h4_inverse_jacobian(p, x_d, q_d, jinv, NULL)) != H4_OK) {
        return s;
    }
    for (i = 0; i < H4_N; ++i) {
        qd_dot[i] = 0.0;
        for (j = 0; j < H4_N; ++j) {
            qd_dot[i] += jinv[i * H4_N + j] * xd_dot[j];
        }
    }
    h4_rkm(p, x_d, q_d, r_d);
    for (i = 0; i < H4_N; ++i) {
        eq[i] = q_d[i] - q[i];
    }
    if (monitor_ok(&next, r, r_d)) {
        for (i = 0; i < H4_R; ++i) {
            er[i] = (r_d[i] - r[i]) / h4_sensor_ratios[i];
        }
        if (h4_tej_error(p, x_d, q_d, eq, er, e, NULL) != H4_OK) {
            memcpy(e, eq, sizeof e);
        }
    } else {
        memcpy(e, eq, sizeof e);
    }
    for (i = 0; i < H4_N; ++i) {
        double q_dot = next.have_prev ? (q[i] - next.q_prev[i]) / DT : 0.0;
        integral[i] = next.integral[i] + e[i] * DT;
        u[i] = next.kp * e[i] + next.ki * integral[i] + next.kd * (qd_dot[i] - q_dot);
        if (!isfinite(u[i]) || !isfinite(integral[i])) {
            return H4_NON_FINITE;
        }
    }
    memcpy(next.integral, integral, sizeof integral);
    memcpy(next.q_prev, q, sizeof next.q_prev);
    next.have_prev = 1;
    *c = next;
    return H4_OK;
}

int main(void) {
    const double w = 2.0 * PI * 10.0; /* 10 Hz bandwidth */
    h4_params p = h4_params_nominal();
    controller c;
    double x_d[H4_N], xd_dot[H4_N], q[H4_N], r[H4_R], u[H4_N];
    unsigned long period = 0;
    int k;
    memset(&c, 0, sizeof c);
    c.kp = 3.0 * INERTIA * w * w;
    c.ki = INERTIA * w * w * w;
    c.kd = 3.0 * INERTIA * w;
    for (;;) {
        int got = 0;
        for (k = 0; k < H4_N; ++k) {
            got += scanf("%lf", &x_d[k]);
        }
        for (k = 0; k < H4_N; ++k) {
            got += scanf("%lf", &xd_dot[k]);
        }
        for (k = 0; k < H4_N; ++k) {
            got += scanf("%lf", &q[k]);
        }
        for (k = 0; k < H4_R; ++k) {
            got += scanf("%lf", &r[k]);
        }
        if (got != 3 * H4_N + H4_R) {
            return 0;
        }
        h4_status s = step(&c, &p, x_d, xd_dot, q, r, u);
        if (s != H4_OK) {
            printf("period %lu: %s\n", period, h4_status_name(s));
            return 1;
        }
        printf("%.17g %.17g %.17g %.17g\n", u[0], u[1], u[2], u[3]);
        ++period;
    }
}

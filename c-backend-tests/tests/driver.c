/* Drives every function of one emitted robot over the poses on standard input (one pose of
 * PKM_TEST_N numbers per line, any of them nan, inf, huge or subnormal), for the sanitizer
 * runs of tests/c_compilers.rs. Built with -DHEADER="NAME.h" -DPREFIX=NAME and the sizes
 * -DN_=.. -DR_=.. -DS_=..; prints one status line per pose. */
#include <stdio.h>
#include <stdlib.h>
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define F(name) CAT(PREFIX, name)

typedef CAT(PREFIX, _real) real;

int main(void) {
    CAT(PREFIX, _params) p = F(_params_nominal)();
    CAT(PREFIX, _error) err;
    real x[N_], q[N_], f[N_], jx[N_ * N_], jq[N_ * N_], j[N_ * N_], r[R_], hx[R_ * N_], hq[R_ * N_];
    real df[N_ * S_], dh[R_ * S_], motor[N_ * N_], sensor[N_ * R_], e[N_], eq[N_], er[R_];
    real qs[N_], rs[R_], x2[N_], residual;
    size_t iterations;
    double v[N_];
    unsigned long lines = 0;
    int k;
    for (;;) {
        for (k = 0; k < N_; ++k) {
            if (scanf("%lf", &v[k]) != 1) {
                printf("%lu poses\n", lines);
                return 0;
            }
            x[k] = (real)v[k];
        }
        ++lines;
        int s = F(_ikm)(&p, x, q, &err);
        if (s != 0) {
            for (k = 0; k < N_; ++k) {
                q[k] = x[k];
            }
        }
        for (k = 0; k < N_; ++k) {
            eq[k] = (real)1e-3;
        }
        for (k = 0; k < R_; ++k) {
            er[k] = (real)1e-3;
            rs[k] = (real)0;
        }
        F(_constraints)(&p, x, q, f);
        F(_constraint_jacobians)(&p, x, q, jx, jq);
        printf("%d", s);
        printf(" %d", F(_jacobians)(&p, x, q, jx, jq, j, &err));
        printf(" %d", F(_ikm_constraint_jacobians)(&p, x, qs, jx, jq, NULL));
        F(_rkm)(&p, x, q, r);
        F(_sensor_jacobians)(&p, x, q, hx, hq);
        printf(" %d", F(_param_jacobians)(&p, x, q, df, dh, &err));
        printf(" %d", F(_tej)(&p, x, q, motor, sensor, &err));
        printf(" %d", F(_tej_error)(&p, x, q, eq, er, e, &err));
        printf(" %d", F(_control_step)(&p, x, q, rs, qs, r, e, &err));
        printf(" %d", F(_fkm)(&p, q, x, NULL, x2, &iterations, &residual, &err));
#if DYN_
        printf(" %d", F(_mass_matrix)(&p, x, q, motor, &err));
        printf(" %d", F(_inverse_dynamics)(&p, x, q, eq, e, f, &err));
#endif
        printf(" %s\n", F(_status_name)((CAT(PREFIX, _status))s));
    }
}

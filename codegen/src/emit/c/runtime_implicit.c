/* The solve of a block of implicit unknowns (pkm::__private::solve_block, the same arithmetic
 * step by step): damped Newton on g(u) = 0 for m <= PKM_MAX_BLOCK unknowns, each step
 * J du = -g by Gaussian elimination with partial pivoting, halved until the residual's
 * max-norm decreases; converged when the step is within 4 ulps of every unknown, the residual
 * is zero, or two successive residuals are at round-off. The caller's residual function
 * writes g (m) and J (m x m, row-major) at u. */
#define PKM_MAX_BLOCK 3
#define PKM_MAX_NEWTON_STEPS 60
#define PKM_MAX_HALVINGS 30
typedef void (*pkm_block_residual)(const void *ctx, const pkm_real *u, pkm_real *g, pkm_real *jac);

typedef struct pkm_block_point {
    pkm_real u[PKM_MAX_BLOCK];
    pkm_real g[PKM_MAX_BLOCK];
    pkm_real jac[PKM_MAX_BLOCK * PKM_MAX_BLOCK];
    double norm;
} pkm_block_point;

/* The system at u; false when u, g or J is not finite. */
static inline bool pkm_block_eval(size_t m, const pkm_real *u, pkm_block_residual f,
                                  const void *ctx, pkm_block_point *at) {
    size_t i;
    for (i = 0; i < m; ++i) {
        at->u[i] = u[i];
    }
    if (!pkm_all_finite(at->u, m)) {
        return false;
    }
    f(ctx, at->u, at->g, at->jac);
    if (!pkm_all_finite(at->g, m) || !pkm_all_finite(at->jac, m * m)) {
        return false;
    }
    at->norm = (double)pkm_amax(at->g, m);
    return true;
}

/* max |J_ij u_j|: the size of the residual's terms, whose rounding is its floor. */
static inline double pkm_block_term_scale(size_t m, const pkm_block_point *at) {
    double scale = 0.0, t;
    size_t i, j;
    for (i = 0; i < m; ++i) {
        for (j = 0; j < m; ++j) {
            t = fabs((double)at->jac[i * m + j] * (double)at->u[j]);
            scale = t > scale ? t : scale;
        }
    }
    return scale;
}

/* du = -J^-1 g; false for a pivot at most `tiny` times the largest entry of J. */
static inline bool pkm_block_newton_step(size_t m, const pkm_block_point *at, double tiny,
                                         pkm_real *du) {
    pkm_real a[PKM_MAX_BLOCK * PKM_MAX_BLOCK], t, f, s;
    size_t i, j, k, pivot;
    const double big = (double)pkm_amax(at->jac, m * m);
    for (i = 0; i < m * m; ++i) {
        a[i] = at->jac[i];
    }
    for (i = 0; i < m; ++i) {
        du[i] = -at->g[i];
    }
    for (k = 0; k < m; ++k) {
        pivot = k;
        for (i = k + 1; i < m; ++i) {
            if (PKM_FABS(a[i * m + k]) > PKM_FABS(a[pivot * m + k])) {
                pivot = i;
            }
        }
        if (fabs((double)a[pivot * m + k]) <= tiny * big) {
            return false;
        }
        if (pivot != k) {
            for (j = 0; j < m; ++j) {
                t = a[k * m + j];
                a[k * m + j] = a[pivot * m + j];
                a[pivot * m + j] = t;
            }
            t = du[k];
            du[k] = du[pivot];
            du[pivot] = t;
        }
        for (i = k + 1; i < m; ++i) {
            f = a[i * m + k] / a[k * m + k];
            for (j = k + 1; j < m; ++j) {
                a[i * m + j] -= f * a[k * m + j];
            }
            du[i] -= f * du[k];
        }
    }
    for (i = m; i-- > 0;) {
        s = du[i];
        for (j = i + 1; j < m; ++j) {
            s -= a[i * m + j] * du[j];
        }
        du[i] = s / a[i * m + i];
    }
    return true;
}

/* The first of u + du, u + du / 2, ... whose system is finite and whose residual is below
 * `here`'s (any finite one at round-off); false after PKM_MAX_HALVINGS. */
static inline bool pkm_block_backtrack(size_t m, const pkm_block_point *here, const pkm_real *du,
                                       bool roundoff, pkm_block_residual f, const void *ctx,
                                       pkm_block_point *next) {
    pkm_real trial[PKM_MAX_BLOCK], s = 1;
    size_t i, h;
    for (h = 0; h <= PKM_MAX_HALVINGS; ++h) {
        for (i = 0; i < m; ++i) {
            trial[i] = here->u[i] + s * du[i];
        }
        if (pkm_block_eval(m, trial, f, ctx, next) && (roundoff || next->norm < here->norm)) {
            return true;
        }
        s *= (pkm_real)0.5;
    }
    return false;
}

static inline pkm_status pkm_not_converged(pkm_error *err, size_t iterations, double residual) {
    pkm_status s = pkm_fail(err, PKM_NOT_CONVERGED);
    if (err != NULL) {
        err->iterations = iterations;
        err->residual = residual;
    }
    return s;
}

/* The solution x in the declared ranges (lo, hi where bounded, with a relative slack of 1e-9),
 * then written to u. */
static inline pkm_status pkm_block_finish(size_t m, pkm_real *u, const pkm_real *x,
                                          const char *const *names, const double *lo,
                                          const double *hi, const bool *bounded, pkm_error *err) {
    size_t i;
    if (!pkm_all_finite(x, m)) {
        return pkm_non_finite(err, "implicit unknowns");
    }
    for (i = 0; i < m; ++i) {
        const double v = (double)x[i];
        if (bounded[i] && !(v >= lo[i] - 1e-9 * (1.0 + fabs(lo[i])) &&
                            v <= hi[i] + 1e-9 * (1.0 + fabs(hi[i])))) {
            pkm_status s = pkm_fail(err, PKM_OUT_OF_RANGE);
            if (err != NULL) {
                err->variable = names[i];
                err->value = v;
            }
            return s;
        }
    }
    for (i = 0; i < m; ++i) {
        u[i] = x[i];
    }
    return PKM_OK;
}

/* Solve the block: u (m) in: the start, out: the solution (written only on success). */
static inline pkm_status pkm_solve_block(size_t m, pkm_real *u, const char *const *names,
                                         const double *lo, const double *hi, const bool *bounded,
                                         pkm_block_residual f, const void *ctx, pkm_error *err) {
    pkm_block_point here, next;
    pkm_real du[PKM_MAX_BLOCK], x[PKM_MAX_BLOCK];
    const double eps = (double)PKM_EPS, tiny = 1e-14 * (eps / 2.220446049250313e-16);
    double start_norm, scale;
    bool was_roundoff = false, roundoff, small;
    size_t step, i;
    if (m == 0 || m > PKM_MAX_BLOCK) {
        return pkm_non_finite(err, "implicit unknowns");
    }
    if (!pkm_block_eval(m, u, f, ctx, &here)) {
        return pkm_non_finite(err, "implicit unknowns");
    }
    start_norm = here.norm;
    for (step = 1; step <= PKM_MAX_NEWTON_STEPS; ++step) {
        if (!pkm_block_newton_step(m, &here, tiny, du)) {
            return pkm_singular(err, INFINITY);
        }
        scale = pkm_block_term_scale(m, &here);
        roundoff = here.norm <= 64.0 * eps * (start_norm > scale ? start_norm : scale);
        small = true;
        for (i = 0; i < m; ++i) {
            small = small && fabs((double)du[i]) <= 4.0 * eps * (1.0 + fabs((double)here.u[i]));
        }
        if (small || here.norm == 0.0 || (roundoff && was_roundoff)) {
            for (i = 0; i < m; ++i) {
                x[i] = here.u[i] + du[i];
            }
            return pkm_block_finish(m, u, x, names, lo, hi, bounded, err);
        }
        was_roundoff = roundoff;
        if (!pkm_block_backtrack(m, &here, du, roundoff, f, ctx, &next)) {
            return pkm_not_converged(err, step, here.norm);
        }
        here = next;
    }
    return pkm_not_converged(err, PKM_MAX_NEWTON_STEPS, here.norm);
}

/* ---- The pkm C runtime: the same for every robot (only the sizes and the scalar type,
 * defined above, differ). It mirrors the Rust runtime (crate `pkm`): the closed-form solve's
 * checks, the row-equilibrated pivoted elimination with its condition guard, J, H, the TEJ
 * and Newton's FKM, with the same stopping rules and errors. ---- */

/* Loops over the robot's sizes written out by the compiler (gcc and clang; other compilers
 * ignore the pragma). */
#if defined(__GNUC__)
#define PKM_UNROLL _Pragma("GCC unroll 8")
#else
#define PKM_UNROLL
#endif

/* Whether all n values are finite (linalg::all_finite_slice): v - v is 0 for a finite v and
 * NaN otherwise, and a NaN survives the sums; no branch a value, two running sums. */
static inline bool pkm_all_finite(const pkm_real *v, size_t n) {
    pkm_real acc[2] = {0, 0};
    size_t i;
    PKM_UNROLL
    for (i = 0; i < n; ++i) {
        acc[i % 2] += v[i] - v[i];
    }
    return acc[0] + acc[1] == 0;
}

/* The error record, cleared, with its status. */
static inline pkm_status pkm_fail(pkm_error *err, pkm_status status) {
    if (err != NULL) {
        pkm_error blank = {PKM_OK, 0, 0.0, 0.0, NULL, 0, 0.0, NULL, 0.0, NULL, 0.0, 0.0, 0.0};
        *err = blank;
        err->status = status;
    }
    return status;
}

static inline pkm_status pkm_non_finite(pkm_error *err, const char *what) {
    pkm_status s = pkm_fail(err, PKM_NON_FINITE);
    if (err != NULL) {
        err->what = what;
    }
    return s;
}

static inline pkm_status pkm_singular(pkm_error *err, double condition) {
    pkm_status s = pkm_fail(err, PKM_SINGULAR);
    if (err != NULL) {
        err->condition = condition;
    }
    return s;
}

static inline pkm_status pkm_branch_condition(pkm_error *err, size_t chain) {
    pkm_status s = pkm_fail(err, PKM_BRANCH_CONDITION);
    if (err != NULL) {
        err->chain = chain;
    }
    return s;
}

static inline pkm_status pkm_check_finite(const char *what, const pkm_real *v, size_t n, pkm_error *err) {
    return pkm_all_finite(v, n) ? PKM_OK : pkm_non_finite(err, what);
}

static inline pkm_real pkm_max(pkm_real a, pkm_real b) {
    /* As Rust's f64::max for the finite values it is used on. */
    return b > a ? b : a;
}

/* max |v_i| (nalgebra's amax). */
static inline pkm_real pkm_amax(const pkm_real *v, size_t n) {
    pkm_real m = 0;
    size_t i;
    for (i = 0; i < n; ++i) {
        m = pkm_max(m, PKM_FABS(v[i]));
    }
    return m;
}

/* sqrt(plus - minus) of chain `chain`'s discriminant; the sign is judged at the scale of
 * its terms (below the normal range they have underflowed). */
static inline pkm_status pkm_sqrt_discriminant(size_t chain, pkm_real plus, pkm_real minus,
                                        pkm_real *out, pkm_error *err) {
    pkm_real d = plus - minus;
    pkm_real scale;
    if (!isfinite(d)) {
        return pkm_non_finite(err, "discriminant");
    }
    scale = pkm_max(PKM_FABS(plus), PKM_FABS(minus));
    if (scale < PKM_MIN_NORMAL) {
        pkm_status s = pkm_fail(err, PKM_UNDERFLOW);
        if (err != NULL) {
            err->chain = chain;
            err->scale = (double)scale;
        }
        return s;
    }
    if (d < 0) {
        pkm_status s = pkm_fail(err, PKM_UNREACHABLE);
        if (err != NULL) {
            err->chain = chain;
            err->discriminant = (double)d;
        }
        return s;
    }
    *out = PKM_SQRT(d);
    return PKM_OK;
}

/* atan2(y, x) given r = sqrt(x^2 + y^2), by the half-angle form away from the branch cut. */
static inline pkm_real pkm_revolute_angle(pkm_real y, pkm_real x, pkm_real r) {
    pkm_real two = (pkm_real)2;
    bool regular = r > 0 && isfinite(x) && isfinite(y) && isfinite(r);
    if (!regular) {
        return PKM_ATAN2(y, x);
    } else if (x >= 0) {
        return two * PKM_ATAN(y / (r + x));
    } else {
        return two * PKM_ATAN((r - x) / y);
    }
}

/* How far v lies outside [lo, hi] (0 inside; NaN counts as outside). */
static inline bool pkm_outside(double v, double lo, double hi, double *distance) {
    if (v >= lo && v <= hi) {
        return false;
    }
    *distance = v < lo ? lo - v : v - hi;
    return true;
}

static inline pkm_status pkm_check_joint_range(size_t chain, pkm_real value, double lo, double hi,
                                        pkm_error *err) {
    double outside = 0.0;
    if (pkm_outside((double)value, lo, hi, &outside)) {
        pkm_status s = pkm_fail(err, PKM_UNREACHABLE);
        if (err != NULL) {
            err->chain = chain;
            err->discriminant = -outside;
        }
        return s;
    }
    return PKM_OK;
}

static inline pkm_status pkm_check_pose_range(const char *variable, pkm_real value, double lo,
                                       double hi, pkm_error *err) {
    double outside = 0.0;
    if (pkm_outside((double)value, lo, hi, &outside)) {
        pkm_status s = pkm_fail(err, PKM_OUT_OF_RANGE);
        if (err != NULL) {
            err->variable = variable;
            err->value = (double)value;
        }
        return s;
    }
    return PKM_OK;
}

/* The largest accepted condition number: 1 / sqrt(eps) of the scalar type. */
static inline double pkm_singularity_limit(void) {
    return 1.0 / sqrt((double)PKM_EPS);
}

/* Row-equilibrated Gaussian elimination with partial pivoting of the n x n row-major `a`
 * (linalg::Equilibrated): the inverse, the solution of a x = b for the c columns of `b`
 * (row-major n x c, may be NULL when c == 0) and the 1-norm condition number of D^-1 a.
 * false for a zero row or a zero pivot. */
static inline bool pkm_equilibrated(const pkm_real *a, const pkm_real *b, size_t c,
                             pkm_real inv[PKM_N][PKM_N], pkm_real x[PKM_N][PKM_N],
                             double *condition) {
    pkm_real m[PKM_N][PKM_N];
    pkm_real big[PKM_N];
    pkm_real scale[PKM_N];
    pkm_real norm = 0, inv_norm = 0;
    bool finite = true;
    size_t i, j, k, col;
    for (i = 0; i < PKM_N; ++i) {
        pkm_real d = 0;
        for (j = 0; j < PKM_N; ++j) {
            m[i][j] = a[i * PKM_N + j];
            d = pkm_max(d, PKM_FABS(a[i * PKM_N + j]));
            inv[i][j] = (pkm_real)(i == j ? 1 : 0);
            x[i][j] = 0;
        }
        if (d == 0) {
            return false;
        }
        big[i] = d;
        scale[i] = (pkm_real)1 / d;
        for (j = 0; j < c; ++j) {
            x[i][j] = b[i * c + j];
        }
    }
    for (j = 0; j < PKM_N; ++j) {
        pkm_real s = 0;
        for (i = 0; i < PKM_N; ++i) {
            s += PKM_FABS(m[i][j]) * scale[i];
        }
        norm = pkm_max(norm, s);
    }
    for (k = 0; k < PKM_N; ++k) {
        size_t p = k;
        pkm_real best = PKM_FABS(m[k][k]) * scale[k];
        pkm_real r;
        for (i = k + 1; i < PKM_N; ++i) {
            pkm_real v = PKM_FABS(m[i][k]) * scale[i];
            if (v > best) {
                best = v;
                p = i;
            }
        }
        if (p != k) {
            pkm_real t;
            for (col = k; col < PKM_N; ++col) {
                t = m[k][col];
                m[k][col] = m[p][col];
                m[p][col] = t;
            }
            t = scale[k];
            scale[k] = scale[p];
            scale[p] = t;
            for (col = 0; col < PKM_N; ++col) {
                t = inv[k][col];
                inv[k][col] = inv[p][col];
                inv[p][col] = t;
                t = x[k][col];
                x[k][col] = x[p][col];
                x[p][col] = t;
            }
        }
        if (m[k][k] == 0) {
            return false;
        }
        r = (pkm_real)1 / m[k][k];
        m[k][k] = r;
        for (i = k + 1; i < PKM_N; ++i) {
            pkm_real l = m[i][k] * r;
            for (col = k + 1; col < PKM_N; ++col) {
                m[i][col] -= l * m[k][col];
            }
            for (col = 0; col < PKM_N; ++col) {
                inv[i][col] -= l * inv[k][col];
            }
            for (col = 0; col < c; ++col) {
                x[i][col] -= l * x[k][col];
            }
        }
    }
    for (k = PKM_N; k-- > 0;) {
        size_t u;
        pkm_real r;
        for (u = PKM_N - 1; u > k; --u) {
            pkm_real f = m[k][u];
            for (col = 0; col < PKM_N; ++col) {
                inv[k][col] -= f * inv[u][col];
            }
            for (col = 0; col < c; ++col) {
                x[k][col] -= f * x[u][col];
            }
        }
        r = m[k][k];
        for (col = 0; col < PKM_N; ++col) {
            inv[k][col] *= r;
        }
        for (col = 0; col < c; ++col) {
            x[k][col] *= r;
        }
    }
    for (j = 0; j < PKM_N; ++j) {
        pkm_real s = 0;
        for (i = PKM_N; i-- > 0;) {
            pkm_real v = inv[i][j];
            finite = finite && isfinite(v);
            s += PKM_FABS(v);
        }
        inv_norm = pkm_max(inv_norm, s * big[j]);
    }
    *condition = (finite && isfinite(inv_norm)) ? (double)norm * (double)inv_norm : INFINITY;
    return true;
}

static inline pkm_status pkm_check_condition(double condition, pkm_error *err) {
    if (isnan(condition) || condition > pkm_singularity_limit()) {
        return pkm_singular(err, condition);
    }
    return PKM_OK;
}

/* a x = b for the n x c row-major b, with the checks of linalg::solve_checked. */
static inline pkm_status pkm_solve_checked(const pkm_real *a, const pkm_real *b, size_t c,
                                    pkm_real *out, pkm_error *err) {
    pkm_real inv[PKM_N][PKM_N], x[PKM_N][PKM_N];
    double condition = 0.0;
    pkm_real sol[PKM_N * PKM_N];
    pkm_status s;
    size_t i, j;
    if ((s = pkm_check_finite("jacobian", a, PKM_N * PKM_N, err)) != PKM_OK) {
        return s;
    }
    if ((s = pkm_check_finite("jacobian", b, PKM_N * c, err)) != PKM_OK) {
        return s;
    }
    if (!pkm_equilibrated(a, b, c, inv, x, &condition)) {
        return pkm_singular(err, INFINITY);
    }
    if ((s = pkm_check_condition(condition, err)) != PKM_OK) {
        return s;
    }
    for (i = 0; i < PKM_N; ++i) {
        for (j = 0; j < c; ++j) {
            sol[i * c + j] = x[i][j];
        }
    }
    if ((s = pkm_check_finite("result", sol, PKM_N * c, err)) != PKM_OK) {
        return s;
    }
    for (i = 0; i < PKM_N * c; ++i) {
        out[i] = sol[i];
    }
    return PKM_OK;
}

/* J = jx^-1 jq (linalg::solve_jacobian): for a diagonal jq the checked inverse times the
 * diagonal, otherwise the checked solve. */
static inline pkm_status pkm_solve_jacobian(const pkm_real *jx, const pkm_real *jq, pkm_real *j,
                                     pkm_error *err) {
    bool diagonal = true;
    size_t r, c;
    for (r = 0; r < PKM_N; ++r) {
        for (c = 0; c < PKM_N; ++c) {
            diagonal = diagonal && (r == c || jq[r * PKM_N + c] == 0);
        }
    }
    if (!diagonal) {
        return pkm_solve_checked(jx, jq, PKM_N, j, err);
    } else {
        pkm_real inv[PKM_N][PKM_N], x[PKM_N][PKM_N];
        pkm_real out[PKM_N * PKM_N];
        double condition = 0.0;
        pkm_status s;
        if (!(pkm_all_finite(jx, PKM_N * PKM_N) && pkm_all_finite(jq, PKM_N * PKM_N))) {
            return pkm_non_finite(err, "jacobian");
        }
        if (!pkm_equilibrated(jx, NULL, 0, inv, x, &condition)) {
            return pkm_singular(err, INFINITY);
        }
        if ((s = pkm_check_condition(condition, err)) != PKM_OK) {
            return s;
        }
        for (r = 0; r < PKM_N; ++r) {
            for (c = 0; c < PKM_N; ++c) {
                out[r * PKM_N + c] = inv[r][c] * jq[c * PKM_N + c];
            }
        }
        if (!pkm_all_finite(out, PKM_N * PKM_N)) {
            return pkm_non_finite(err, "result");
        }
        for (r = 0; r < PKM_N * PKM_N; ++r) {
            j[r] = out[r];
        }
        return PKM_OK;
    }
}

/* Whether a fast path's bound is finite and within 63/64 of the singularity limit
 * (linalg::bounded_lu::within_limit). */
static inline bool pkm_within_guard(pkm_real bound) {
    return bound <= (pkm_real)(pkm_singularity_limit() * (63.0 / 64.0)) && isfinite(bound);
}

/* Row equilibration A_s = D^-1 a (linalg::cofactor::equilibrated_rows: 1 / D_ii in scale) and
 * ||A_s||_1; false for a zero row. */
static inline bool pkm_equilibrate(const pkm_real *a, pkm_real m[PKM_N][PKM_N],
                                   pkm_real scale[PKM_N], pkm_real *norm_out) {
    pkm_real norm = 0;
    size_t i, j;
    PKM_UNROLL
    for (i = 0; i < PKM_N; ++i) {
        pkm_real d = 0;
        PKM_UNROLL
        for (j = 0; j < PKM_N; ++j) {
            d = pkm_max(d, PKM_FABS(a[i * PKM_N + j]));
        }
        if (d == 0) {
            return false;
        }
        scale[i] = (pkm_real)1 / d;
        PKM_UNROLL
        for (j = 0; j < PKM_N; ++j) {
            m[i][j] = a[i * PKM_N + j] * scale[i];
        }
    }
    PKM_UNROLL
    for (j = 0; j < PKM_N; ++j) {
        pkm_real c = 0;
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            c += PKM_FABS(m[i][j]);
        }
        norm = pkm_max(norm, c);
    }
    *norm_out = norm;
    return true;
}

/* P A_s = L U of the equilibrated m in place (partial pivoting; U on and above the diagonal,
 * L's multipliers below), with the bound ||A_s||_1 ||M(U)^-1||_1 ||M(L)^-1||_1 of its
 * condition number (linalg::bounded_lu); false for a zero pivot. */
static inline bool pkm_bounded_lu(pkm_real m[PKM_N][PKM_N], pkm_real norm, size_t perm[PKM_N],
                                  pkm_real inv_pivot[PKM_N], pkm_real *bound) {
    pkm_real z[PKM_N], u_norm = 0, l_norm = 0;
    size_t i, j, k;
    PKM_UNROLL
    for (i = 0; i < PKM_N; ++i) {
        perm[i] = i;
    }
    PKM_UNROLL
    for (k = 0; k < PKM_N; ++k) {
        size_t p = k;
        pkm_real best = PKM_FABS(m[k][k]), r;
        PKM_UNROLL
        for (i = k + 1; i < PKM_N; ++i) {
            if (PKM_FABS(m[i][k]) > best) {
                best = PKM_FABS(m[i][k]);
                p = i;
            }
        }
        if (p != k) {
            size_t t = perm[k];
            PKM_UNROLL
            for (j = 0; j < PKM_N; ++j) {
                pkm_real v = m[k][j];
                m[k][j] = m[p][j];
                m[p][j] = v;
            }
            perm[k] = perm[p];
            perm[p] = t;
        }
        if (m[k][k] == 0) {
            return false;
        }
        r = (pkm_real)1 / m[k][k];
        inv_pivot[k] = r;
        PKM_UNROLL
        for (i = k + 1; i < PKM_N; ++i) {
            pkm_real l = m[i][k] * r;
            m[i][k] = l;
            PKM_UNROLL
            for (j = k + 1; j < PKM_N; ++j) {
                m[i][j] -= l * m[k][j];
            }
        }
    }
    /* ||M(U)^-1||_1: M(U)^T z = 1 forward; ||M(L)^-1||_1: M(L)^T z = 1 backward. */
    PKM_UNROLL
    for (k = 0; k < PKM_N; ++k) {
        pkm_real s = 1;
        PKM_UNROLL
        for (i = 0; i < k; ++i) {
            s += PKM_FABS(m[i][k]) * z[i];
        }
        z[k] = s * PKM_FABS(inv_pivot[k]);
        u_norm = pkm_max(u_norm, z[k]);
    }
    PKM_UNROLL
    for (k = PKM_N; k-- > 0;) {
        pkm_real s = 1;
        PKM_UNROLL
        for (i = k + 1; i < PKM_N; ++i) {
            s += PKM_FABS(m[i][k]) * z[i];
        }
        z[k] = s;
        l_norm = pkm_max(l_norm, s);
    }
    *bound = norm * u_norm * l_norm;
    return true;
}

/* a x = b (N) by the certified LU (linalg::bounded_lu::certified_solve): false (x untouched)
 * for non-finite input, a zero row or pivot, a bound past 63/64 of the singularity limit or
 * a non-finite result; then the exact path (pkm_solve_checked) decides. */
static inline bool pkm_certified_solve(const pkm_real *a, const pkm_real *b, pkm_real *x) {
    pkm_real m[PKM_N][PKM_N], scale[PKM_N], inv_pivot[PKM_N], y[PKM_N], out[PKM_N], norm, bound;
    size_t perm[PKM_N], i, j, k;
    if (!(pkm_all_finite(a, PKM_N * PKM_N) & pkm_all_finite(b, PKM_N))) {
        return false;
    }
    if (!pkm_equilibrate(a, m, scale, &norm) || !pkm_bounded_lu(m, norm, perm, inv_pivot, &bound)) {
        return false;
    }
    if (!pkm_within_guard(bound)) {
        return false;
    }
    /* L y = P D^-1 b, then U x = y. */
    PKM_UNROLL
    for (i = 0; i < PKM_N; ++i) {
        pkm_real s = b[perm[i]] * scale[perm[i]];
        PKM_UNROLL
        for (k = 0; k < i; ++k) {
            s -= m[i][k] * y[k];
        }
        y[i] = s;
    }
    PKM_UNROLL
    for (k = PKM_N; k-- > 0;) {
        pkm_real s = y[k];
        PKM_UNROLL
        for (j = k + 1; j < PKM_N; ++j) {
            s -= m[k][j] * out[j];
        }
        out[k] = s * inv_pivot[k];
    }
    if (!pkm_all_finite(out, PKM_N)) {
        return false;
    }
    for (i = 0; i < PKM_N; ++i) {
        x[i] = out[i];
    }
    return true;
}

/* The redundant sensors' part: compiled only for a robot with sensors (with R = 0 its loops
 * over the sensors would be comparisons of an unsigned index with 0). */
#if PKM_R > 0

/* H = hx J + hq (R x N), with the checks of ParallelRobot::sensor_jacobian. */
static inline pkm_status pkm_total_sensor_jacobian(const pkm_real *hx, const pkm_real *hq,
                                            const pkm_real *j, pkm_real *h, pkm_error *err) {
    size_t k, i, l;
    if (!pkm_all_finite(hx, PKM_R * PKM_N) || !pkm_all_finite(hq, PKM_R * PKM_N)) {
        return pkm_non_finite(err, "sensor jacobian");
    }
    for (k = 0; k < PKM_R; ++k) {
        for (i = 0; i < PKM_N; ++i) {
            pkm_real s = 0;
            for (l = 0; l < PKM_N; ++l) {
                s += hx[k * PKM_N + l] * j[l * PKM_N + i];
            }
            h[k * PKM_N + i] = s + hq[k * PKM_N + i];
        }
    }
    if (!pkm_all_finite(h, PKM_R * PKM_N)) {
        return pkm_non_finite(err, "result");
    }
    return PKM_OK;
}

/* The TEJ blocks of H with the weights w (linalg::tej_rank_one for one sensor, otherwise
 * linalg::tej: the Cholesky factor of I + H^T W H): motor N x N, sensor N x R. */
static inline pkm_status pkm_tej_weighted(const pkm_real *h, const pkm_real *w, pkm_real *motor,
                                   pkm_real *sensor, pkm_error *err) {
    size_t i, j, k;
    pkm_real mo[PKM_N * PKM_N], se[PKM_N * PKM_R1];
    if (!pkm_all_finite(h, PKM_R * PKM_N)) {
        return pkm_non_finite(err, "sensor jacobian");
    }
    if (PKM_R == 1) {
        pkm_real w0 = w[0], n2 = 0, d, f;
        if (!isfinite(w0)) {
            return pkm_non_finite(err, "weights");
        }
        for (i = 0; i < PKM_N; ++i) {
            n2 += h[i] * h[i];
        }
        d = (pkm_real)1 + w0 * n2;
        if (d <= 0) {
            return pkm_singular(err, INFINITY);
        }
        f = w0 / d;
        for (i = 0; i < PKM_N; ++i) {
            se[i] = h[i] * f;
        }
        for (i = 0; i < PKM_N; ++i) {
            for (j = 0; j < PKM_N; ++j) {
                mo[i * PKM_N + j] = (pkm_real)(i == j ? 1 : 0) - se[i] * h[j];
            }
        }
    } else {
        pkm_real l[PKM_N][PKM_N];
        pkm_real htw[PKM_N][PKM_R1];
        if (!pkm_all_finite(w, PKM_R)) {
            return pkm_non_finite(err, "weights");
        }
        for (i = 0; i < PKM_N; ++i) {
            for (k = 0; k < PKM_R; ++k) {
                htw[i][k] = h[k * PKM_N + i] * w[k];
            }
        }
        for (i = 0; i < PKM_N; ++i) {
            for (j = 0; j < PKM_N; ++j) {
                pkm_real s = 0;
                for (k = 0; k < PKM_R; ++k) {
                    s += htw[i][k] * h[k * PKM_N + j];
                }
                l[i][j] = (pkm_real)(i == j ? 1 : 0) + s;
            }
        }
        /* Cholesky as nalgebra's: column by column, below the diagonal divided by the root. */
        for (j = 0; j < PKM_N; ++j) {
            pkm_real diag;
            for (k = 0; k < j; ++k) {
                pkm_real factor = l[j][k];
                for (i = j; i < PKM_N; ++i) {
                    l[i][j] -= factor * l[i][k];
                }
            }
            diag = l[j][j];
            if (!(diag >= 0)) {
                return pkm_singular(err, INFINITY);
            }
            diag = PKM_SQRT(diag);
            l[j][j] = diag;
            for (i = j + 1; i < PKM_N; ++i) {
                l[i][j] /= diag;
            }
        }
        /* motor = A^-1 (columns of I), sensor = A^-1 H^T W. */
        for (k = 0; k < PKM_N + PKM_R; ++k) {
            pkm_real v[PKM_N];
            for (i = 0; i < PKM_N; ++i) {
                v[i] = k < PKM_N ? (pkm_real)(i == k ? 1 : 0) : htw[i][k - PKM_N];
            }
            for (i = 0; i < PKM_N; ++i) {
                v[i] /= l[i][i];
                for (j = i + 1; j < PKM_N; ++j) {
                    v[j] -= l[j][i] * v[i];
                }
            }
            for (i = PKM_N; i-- > 0;) {
                pkm_real s = v[i];
                for (j = i + 1; j < PKM_N; ++j) {
                    s -= l[j][i] * v[j];
                }
                v[i] = s / l[i][i];
            }
            for (i = 0; i < PKM_N; ++i) {
                if (k < PKM_N) {
                    mo[i * PKM_N + k] = v[i];
                } else {
                    se[i * PKM_R + (k - PKM_N)] = v[i];
                }
            }
        }
    }
    if (!pkm_all_finite(mo, PKM_N * PKM_N) || !pkm_all_finite(se, PKM_N * PKM_R)) {
        return pkm_non_finite(err, "result");
    }
    for (i = 0; i < PKM_N * PKM_N; ++i) {
        motor[i] = mo[i];
    }
    for (i = 0; i < PKM_N * PKM_R; ++i) {
        sensor[i] = se[i];
    }
    return PKM_OK;
}

/* e = motor eq + sensor er (Tej::apply). */
static inline void pkm_apply_tej(const pkm_real *motor, const pkm_real *sensor, const pkm_real *eq,
                          const pkm_real *er, pkm_real *e) {
    size_t i, j;
    for (i = 0; i < PKM_N; ++i) {
        pkm_real a = 0, b = 0;
        for (j = 0; j < PKM_N; ++j) {
            a += motor[i * PKM_N + j] * eq[j];
        }
        for (j = 0; j < PKM_R; ++j) {
            b += sensor[i * PKM_R + j] * er[j];
        }
        e[i] = a + b;
    }
}

#if PKM_N == 3 || PKM_N == 4
/* gamma_k = k u / (1 - k u) of the scalar type. */
static inline pkm_real pkm_gamma(int k) {
    pkm_real ku = (PKM_EPS / 2) * (pkm_real)k;
    return ku / ((pkm_real)1 - ku);
}

/* The cofactor matrix of a (linalg/cofactor.rs): signed 2 x 2 minors for N = 3; for N = 4 the
 * Laplace expansion along the row pairs {0, 1} and {2, 3}. */
#define PKM_A(r, c) a[(r) * PKM_N + (c)]
#define PKM_MINOR(r0, r1, c0, c1) (PKM_A(r0, c0) * PKM_A(r1, c1) - PKM_A(r1, c0) * PKM_A(r0, c1))
#define PKM_EXPAND(row, sign, r, m)                                                          \
    do {                                                                                     \
        (row)[0] = sign(PKM_A(r, 1) * (m)[5] - PKM_A(r, 2) * (m)[4] + PKM_A(r, 3) * (m)[3]);  \
        (row)[1] = sign - (PKM_A(r, 0) * (m)[5] - PKM_A(r, 2) * (m)[2] + PKM_A(r, 3) * (m)[1]); \
        (row)[2] = sign(PKM_A(r, 0) * (m)[4] - PKM_A(r, 1) * (m)[2] + PKM_A(r, 3) * (m)[0]);  \
        (row)[3] = sign - (PKM_A(r, 0) * (m)[3] - PKM_A(r, 1) * (m)[1] + PKM_A(r, 2) * (m)[0]); \
    } while (0)
/* a is row-major N x N (a flat pointer: C before C2X refuses a const 2-D array parameter). */
static inline void pkm_cofactors(const pkm_real *a, pkm_real c[PKM_N][PKM_N]) {
#if PKM_N == 3
    c[0][0] = PKM_MINOR(1, 2, 1, 2);
    c[0][1] = -PKM_MINOR(1, 2, 0, 2);
    c[0][2] = PKM_MINOR(1, 2, 0, 1);
    c[1][0] = -PKM_MINOR(0, 2, 1, 2);
    c[1][1] = PKM_MINOR(0, 2, 0, 2);
    c[1][2] = -PKM_MINOR(0, 2, 0, 1);
    c[2][0] = PKM_MINOR(0, 1, 1, 2);
    c[2][1] = -PKM_MINOR(0, 1, 0, 2);
    c[2][2] = PKM_MINOR(0, 1, 0, 1);
#else
    /* Minors of rows 0, 1 (s) and rows 2, 3 (t) on the column pairs 01 02 03 12 13 23. */
    const pkm_real s[6] = {PKM_MINOR(0, 1, 0, 1), PKM_MINOR(0, 1, 0, 2), PKM_MINOR(0, 1, 0, 3),
                           PKM_MINOR(0, 1, 1, 2), PKM_MINOR(0, 1, 1, 3), PKM_MINOR(0, 1, 2, 3)};
    const pkm_real t[6] = {PKM_MINOR(2, 3, 0, 1), PKM_MINOR(2, 3, 0, 2), PKM_MINOR(2, 3, 0, 3),
                           PKM_MINOR(2, 3, 1, 2), PKM_MINOR(2, 3, 1, 3), PKM_MINOR(2, 3, 2, 3)};
    /* Row i expands row `other` against the minors of the other pair, with signs
     * (-1)^(i + j): rows 0, 1 from rows 1, 0 and t; rows 2, 3 from rows 3, 2 and s. */
    PKM_EXPAND(c[0], +, 1, t);
    PKM_EXPAND(c[1], -, 0, t);
    PKM_EXPAND(c[2], +, 3, s);
    PKM_EXPAND(c[3], -, 2, s);
#endif
}
#undef PKM_EXPAND
#undef PKM_MINOR
#undef PKM_A
#endif

/* The fast path of the fused step (runtime/src/step.rs): H^T from the cofactors of the
 * row-equilibrated A_s = D^-1 jx (N = 3, 4, with their certified bound) or from one pivoted
 * LU and a transposed solve per sensor (other N, with the LU's bound below), then
 * e by the rank-one closed form (one sensor) or the push-through identity (an R x R
 * Cholesky). The LU's upper bound ||A_s||_1 ||M(U)^-1||_1 ||M(L)^-1||_1 of the condition
 * number must be within 63/64 of the singularity limit. false whenever the exact path must
 * decide (a non-finite value, a zero row or pivot, the bound, a weight);
 * then nothing is written. */
static inline bool pkm_fast_tej_error(const pkm_real *jx, const pkm_real *jq, const pkm_real *hx,
                                      const pkm_real *hq, const pkm_real *eq, const pkm_real *er,
                                      pkm_real *e) {
    pkm_real m[PKM_N][PKM_N], scale[PKM_N];
    pkm_real ht[PKM_N][PKM_R1], out[PKM_N];
    pkm_real norm = 0, den = 1;
    size_t i, j, k;
#if PKM_N != 3 && PKM_N != 4
    /* The cofactor branch needs no finiteness test: a NaN or an infinity in jx reaches every
     * cofactor and fails the bound, one in jq, hx or hq makes ht and the tail non-finite. */
    if (!(pkm_all_finite(jx, PKM_N * PKM_N) & pkm_all_finite(jq, PKM_N) &
          pkm_all_finite(hx, PKM_R * PKM_N) & pkm_all_finite(hq, PKM_R * PKM_N))) {
        return false;
    }
#endif
    if (!pkm_equilibrate(jx, m, scale, &norm)) {
        return false;
    }
#if PKM_N == 3 || PKM_N == 4
    /* N = 3, 4: the cofactors C of A_s, A_s^-T = C / det, with the certified bound of
     * linalg/cofactor.rs; g = det H^T over den = det. */
    {
        pkm_real cof[PKM_N][PKM_N], det = 0, p = 1, inv_norm = 0, g2 = pkm_gamma(2), limit, num,
                 det_low;
        pkm_real n = (pkm_real)PKM_N, two = 2;
        pkm_cofactors(&m[0][0], cof);
        PKM_UNROLL
        for (j = 0; j < PKM_N; ++j) {
            det += m[0][j] * cof[0][j];
        }
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            pkm_real r = 0, c = 0;
            PKM_UNROLL
            for (j = 0; j < PKM_N; ++j) {
                r += PKM_FABS(m[i][j]);
                c += PKM_FABS(cof[i][j]);
            }
            p *= r;
            inv_norm = pkm_max(inv_norm, c);
        }
        num = norm * (inv_norm + n * (two * pkm_gamma(2 * PKM_N - 2)) * p);
        det_low = PKM_FABS(det) - two * pkm_gamma(2 * PKM_N + 1) * p;
        limit = (pkm_real)(pkm_singularity_limit() * (63.0 / 64.0));
        if (!(g2 * limit <= (pkm_real)0.5)) {
            return false;
        }
        limit = limit / (((pkm_real)1 + g2) * ((pkm_real)1 + two * g2 * limit));
        if (!(det_low > 0 && num <= limit * det_low && isfinite(num))) {
            return false;
        }
        den = det;
        PKM_UNROLL
        for (k = 0; k < PKM_R; ++k) {
            PKM_UNROLL
            for (i = 0; i < PKM_N; ++i) {
                pkm_real t = 0;
                PKM_UNROLL
                for (j = 0; j < PKM_N; ++j) {
                    t += cof[i][j] * hx[k * PKM_N + j];
                }
                ht[i][k] = jq[i] * scale[i] * t + den * hq[k * PKM_N + i];
            }
        }
    }
#else
    pkm_real inv_pivot[PKM_N], bound;
    size_t perm[PKM_N];
    if (!pkm_bounded_lu(m, norm, perm, inv_pivot, &bound)) {
        return false;
    }
    if (!pkm_within_guard(bound)) {
        return false;
    }
    /* Column k of H^T: jq_ii y_i + dh/dq_ki with jx^T y = dh/dx row k (U^T, L^T, P^T, D^-1). */
    PKM_UNROLL
    for (k = 0; k < PKM_R; ++k) {
        pkm_real v[PKM_N];
        PKM_UNROLL
        for (j = 0; j < PKM_N; ++j) {
            pkm_real s = hx[k * PKM_N + j];
            PKM_UNROLL
            for (i = 0; i < j; ++i) {
                s -= m[i][j] * v[i];
            }
            v[j] = s * inv_pivot[j];
        }
        PKM_UNROLL
        for (j = PKM_N; j-- > 0;) {
            pkm_real s = v[j];
            PKM_UNROLL
            for (i = j + 1; i < PKM_N; ++i) {
                s -= m[i][j] * v[i];
            }
            v[j] = s;
        }
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            size_t c = perm[i];
            ht[c][k] = jq[c] * (v[i] * scale[c]) + hq[k * PKM_N + c];
        }
    }
#endif
    if (PKM_R == 1) {
        /* e = eq + j w (er - j . eq) / (1 + w |j|^2) with j = g / den, times den^2. */
        pkm_real w0 = pkm_weights[0], g2 = 0, ge = 0, d, f;
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            g2 += ht[i][0] * ht[i][0];
            ge += ht[i][0] * eq[i];
        }
        d = den * den + w0 * g2;
        if (!(d > 0) || !isfinite(d)) {
            return false;
        }
        f = w0 * (er[0] * den - ge) / d;
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            out[i] = eq[i] + ht[i][0] * f;
        }
    } else {
        /* e = b - G^T (I + G G^T)^-1 G b, G = W^1/2 H, b = eq + G^T W^1/2 er; the exact path
         * decides past 1/64 of Cholesky's success bound (20 N^3/2 kappa_2 u <= 1). */
        pkm_real root[PKM_R1], b[PKM_N], s[PKM_R1][PKM_R1], y[PKM_R1];
        pkm_real spread = 1, n = (pkm_real)PKM_N;
        PKM_UNROLL
        for (k = 0; k < PKM_R; ++k) {
            if (!(pkm_weights[k] >= 0) || !isfinite(pkm_weights[k])) {
                return false;
            }
            root[k] = PKM_SQRT(pkm_weights[k]);
            PKM_UNROLL
            for (i = 0; i < PKM_N; ++i) {
                ht[i][k] = ht[i][k] / den * root[k];
                spread += ht[i][k] * ht[i][k];
            }
        }
        if (!((pkm_real)64 * (pkm_real)20 * n * PKM_SQRT(n) * spread * (PKM_EPS / 2) <= 1)) {
            return false;
        }
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            pkm_real t = eq[i];
            PKM_UNROLL
            for (k = 0; k < PKM_R; ++k) {
                t += ht[i][k] * (er[k] * root[k]);
            }
            b[i] = t;
        }
        PKM_UNROLL
        for (j = 0; j < PKM_R; ++j) {
            pkm_real t = 0;
            PKM_UNROLL
            for (k = 0; k < PKM_R; ++k) {
                pkm_real g = 0;
                PKM_UNROLL
                for (i = 0; i < PKM_N; ++i) {
                    g += ht[i][j] * ht[i][k];
                }
                s[j][k] = (pkm_real)(j == k ? 1 : 0) + g;
            }
            PKM_UNROLL
            for (i = 0; i < PKM_N; ++i) {
                t += ht[i][j] * b[i];
            }
            y[j] = t;
        }
        /* Cholesky of s, then s z = y (forward and backward), z in y. */
        PKM_UNROLL
        for (j = 0; j < PKM_R; ++j) {
            pkm_real diag;
            PKM_UNROLL
            for (k = 0; k < j; ++k) {
                PKM_UNROLL
                for (i = j; i < PKM_R; ++i) {
                    s[i][j] -= s[j][k] * s[i][k];
                }
            }
            diag = s[j][j];
            if (!(diag > 0)) {
                return false;
            }
            diag = PKM_SQRT(diag);
            s[j][j] = diag;
            PKM_UNROLL
            for (i = j + 1; i < PKM_R; ++i) {
                s[i][j] /= diag;
            }
        }
        PKM_UNROLL
        for (i = 0; i < PKM_R; ++i) {
            PKM_UNROLL
            for (k = 0; k < i; ++k) {
                y[i] -= s[i][k] * y[k];
            }
            y[i] /= s[i][i];
        }
        PKM_UNROLL
        for (i = PKM_R; i-- > 0;) {
            PKM_UNROLL
            for (k = i + 1; k < PKM_R; ++k) {
                y[i] -= s[k][i] * y[k];
            }
            y[i] /= s[i][i];
        }
        PKM_UNROLL
        for (i = 0; i < PKM_N; ++i) {
            pkm_real t = b[i];
            PKM_UNROLL
            for (k = 0; k < PKM_R; ++k) {
                t -= ht[i][k] * y[k];
            }
            out[i] = t;
        }
    }
    if (!pkm_all_finite(out, PKM_N)) {
        return false;
    }
    PKM_UNROLL
    for (i = 0; i < PKM_N; ++i) {
        e[i] = out[i];
    }
    return true;
}

/* e = M+ [eq; er] with jq = diag(jq_diag) (each chain's closure has its own joint only): the
 * fast path, else the separate calls' steps (J, H, the TEJ, its application), which decide
 * every refusal, as the Rust fused tail does. */
static inline pkm_status pkm_tej_error(const pkm_real *jx, const pkm_real *jq_diag,
                                       const pkm_real *hx, const pkm_real *hq, const pkm_real *eq,
                                       const pkm_real *er, pkm_real *e, pkm_error *err) {
    pkm_real j[PKM_N * PKM_N], h[PKM_R1 * PKM_N], jq[PKM_N * PKM_N];
    pkm_real motor[PKM_N * PKM_N], sensor[PKM_N * PKM_R1];
    pkm_status s;
    size_t i;
    if (PKM_R > 0 && pkm_fast_tej_error(jx, jq_diag, hx, hq, eq, er, e)) {
        return PKM_OK;
    }
    for (i = 0; i < PKM_N * PKM_N; ++i) {
        jq[i] = i / PKM_N == i % PKM_N ? jq_diag[i / PKM_N] : 0;
    }
    if ((s = pkm_solve_jacobian(jx, jq, j, err)) != PKM_OK) {
        return s;
    }
    if (PKM_R == 0) {
        for (i = 0; i < PKM_N; ++i) {
            e[i] = eq[i];
        }
        return PKM_OK;
    }
    if ((s = pkm_total_sensor_jacobian(hx, hq, j, h, err)) != PKM_OK) {
        return s;
    }
    if ((s = pkm_tej_weighted(h, pkm_weights, motor, sensor, err)) != PKM_OK) {
        return s;
    }
    pkm_apply_tej(motor, sensor, eq, er, e);
    return PKM_OK;
}
#endif /* PKM_R > 0 */

/* The three spheres s (per chain: centre x, y, z, radius^2; m, m^2) meet at foot -+ tn, written
 * to ft[0..3] (the foot) and ft[3..6] (the half chord tn) (pkm::spheres::intersect: u = x - c1,
 * a_k = c_k - c1, n = a2 x a3; the planes a_k . u = beta_k, u0 = l2 a2 + l3 a3 from the Gram
 * system of determinant |n|^2, then t^2 |n|^2 = rho1^2 - |u0|^2; foot c1 + u0, tn = t n).
 * NON_FINITE "result", SINGULAR (condition = 1 / sin of the angle at c1), UNREACHABLE (chain 2:
 * spheres 1 and 2 do not meet; chain 3: their circle misses sphere 3; discriminant in m^2). */
static inline pkm_status pkm_intersect_spheres(const pkm_real *s, pkm_real *ft,
                                               pkm_error *err) {
    pkm_real a2[3], a3[3], n[3], u0[3], b[3];
    pkm_real n2, a22, a33, a23, r1, limit, inv, l2, l3, t2n2, t;
    size_t k;
    for (k = 0; k < 3; ++k) {
        a2[k] = s[4 + k] - s[k];
        a3[k] = s[8 + k] - s[k];
    }
    n[0] = a2[1] * a3[2] - a2[2] * a3[1];
    n[1] = a2[2] * a3[0] - a2[0] * a3[2];
    n[2] = a2[0] * a3[1] - a2[1] * a3[0];
    n2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
    a22 = a2[0] * a2[0] + a2[1] * a2[1] + a2[2] * a2[2];
    a33 = a3[0] * a3[0] + a3[1] * a3[1] + a3[2] * a3[2];
    r1 = s[3];
    b[0] = (r1 - s[7] + a22) * (pkm_real)0.5;
    b[1] = (r1 - s[11] + a33) * (pkm_real)0.5;
    b[2] = r1;
    if (!(pkm_all_finite(n, 3) & pkm_all_finite(b, 3))) {
        return pkm_non_finite(err, "result");
    }
    limit = (pkm_real)pkm_singularity_limit();
    if (n2 * limit * limit <= a22 * a33) {
        return pkm_singular(err, n2 > 0 ? (double)PKM_SQRT(a22 * a33 / n2) : INFINITY);
    }
    inv = (pkm_real)1 / n2;
    a23 = a2[0] * a3[0] + a2[1] * a3[1] + a2[2] * a3[2];
    l2 = (b[0] * a33 - b[1] * a23) * inv;
    l3 = (b[1] * a22 - b[0] * a23) * inv;
    for (k = 0; k < 3; ++k) {
        u0[k] = a2[k] * l2 + a3[k] * l3;
    }
    t2n2 = r1 - (u0[0] * u0[0] + u0[1] * u0[1] + u0[2] * u0[2]);
    if (t2n2 < 0) {
        pkm_real circle = r1 - b[0] * b[0] / a22;
        pkm_status st = pkm_fail(err, PKM_UNREACHABLE);
        if (err != NULL) {
            err->chain = circle < 0 ? 2 : 3;
            err->discriminant = (double)(circle < 0 ? circle : t2n2);
        }
        return st;
    }
    t = PKM_SQRT(t2n2 * inv);
    for (k = 0; k < 3; ++k) {
        ft[k] = s[k] + u0[k];
        ft[3 + k] = n[k] * t;
    }
    return PKM_OK;
}

/* The first three of the m spheres s (4 values each) whose centres make an angle with a sine of
 * at least 1/2 at the first one (in chain order), else the best-conditioned three, into best
 * (pkm::spheres::best_triple); SINGULAR (condition inf) for fewer than three spheres. */
static inline pkm_status pkm_best_triple(const pkm_real *s, size_t m, size_t *best,
                                         pkm_error *err) {
    pkm_real bn = 0, bd = 0;
    bool found = false;
    size_t i, j, k, l;
    for (i = 0; i < m; ++i) {
        for (j = i + 1; j < m; ++j) {
            for (k = j + 1; k < m; ++k) {
                pkm_real a2[3], a3[3], n[3], n2, d2;
                for (l = 0; l < 3; ++l) {
                    a2[l] = s[4 * j + l] - s[4 * i + l];
                    a3[l] = s[4 * k + l] - s[4 * i + l];
                }
                n[0] = a2[1] * a3[2] - a2[2] * a3[1];
                n[1] = a2[2] * a3[0] - a2[0] * a3[2];
                n[2] = a2[0] * a3[1] - a2[1] * a3[0];
                n2 = n[0] * n[0] + n[1] * n[1] + n[2] * n[2];
                d2 = (a2[0] * a2[0] + a2[1] * a2[1] + a2[2] * a2[2]) *
                     (a3[0] * a3[0] + a3[1] * a3[1] + a3[2] * a3[2]);
                if ((pkm_real)4 * n2 >= d2) {
                    best[0] = i;
                    best[1] = j;
                    best[2] = k;
                    return PKM_OK;
                }
                if (!found || n2 * bd > bn * d2) {
                    found = true;
                    bn = n2;
                    bd = d2;
                    best[0] = i;
                    best[1] = j;
                    best[2] = k;
                }
            }
        }
    }
    return found ? PKM_OK : pkm_singular(err, INFINITY);
}

/* dx scaled to max-norm at most max_step (fkm::limit_step). */
static inline void pkm_limit_step(pkm_real *dx, pkm_real max_step) {
    pkm_real s = pkm_amax(dx, PKM_N);
    size_t i;
    if (s > max_step && max_step > 0) {
        pkm_real f = max_step / s;
        for (i = 0; i < PKM_N; ++i) {
            dx[i] *= f;
        }
    }
}
/* ---- end of the runtime ---- */

/* The numeric joint solve of a chain without a closed form (pkm::__private::RootSearch, the
 * same arithmetic step by step): a scan of PKM_SCAN_POINTS joints from the branch's end of
 * [lo, hi], then safeguarded Newton in the first bracket. The caller evaluates the residual
 * at rs.q and passes it to pkm_root_step until that returns true, then reads the result. */
#define PKM_SCAN_POINTS 129
#define PKM_MAX_REFINE_STEPS 100
typedef struct pkm_root_search {
    size_t chain;
    pkm_real lo, hi;
    bool highest;
    bool refining;
    size_t k; /* scan point, or refinement steps */
    pkm_real q, a, fa, smallest, low, high, last_width;
    bool low_negative;
    pkm_status status;
    pkm_real result, residual;
} pkm_root_search;

static inline pkm_real pkm_root_scan_point(const pkm_root_search *rs, size_t k) {
    const pkm_real t = (pkm_real)k, steps = (pkm_real)(PKM_SCAN_POINTS - 1);
    return rs->highest ? rs->hi - (rs->hi - rs->lo) * (t / steps)
                       : rs->lo + (rs->hi - rs->lo) * (t / steps);
}

static inline bool pkm_root_begin(pkm_root_search *rs, size_t chain, pkm_real lo, pkm_real hi,
                                  bool highest) {
    rs->chain = chain;
    rs->lo = lo;
    rs->hi = hi;
    rs->highest = highest;
    rs->refining = false;
    rs->k = 0;
    rs->a = lo;
    rs->fa = 0;
    rs->smallest = 0;
    rs->low = lo;
    rs->high = hi;
    rs->low_negative = false;
    rs->last_width = hi - lo;
    rs->status = PKM_OK;
    rs->result = 0;
    rs->residual = 0;
    rs->q = pkm_root_scan_point(rs, 0);
    return isfinite(lo) && isfinite(hi) && lo < hi;
}

static inline bool pkm_root_done(pkm_root_search *rs, pkm_status status, pkm_real result) {
    rs->status = status;
    rs->result = result;
    return true;
}

static inline bool pkm_root_scan(pkm_root_search *rs, pkm_real f) {
    const size_t k = rs->k;
    const pkm_real q = rs->q;
    if (f == 0) {
        return pkm_root_done(rs, PKM_OK, q);
    }
    if (k == 0 || PKM_FABS(f) < rs->smallest || !isfinite(rs->smallest)) {
        rs->smallest = PKM_FABS(f);
    }
    if (isfinite(f)) {
        if (k > 0 && isfinite(rs->fa) && (rs->fa < 0) != (f < 0)) {
            rs->low = rs->a;
            rs->high = q;
            rs->low_negative = rs->fa < 0;
            rs->last_width = PKM_FABS(rs->high - rs->low);
            rs->q = (rs->low + rs->high) / (pkm_real)2;
            rs->refining = true;
            rs->k = 0;
            return false;
        }
        rs->a = q;
        rs->fa = f;
    } else if (k == 0) {
        rs->fa = f;
    }
    if (k + 1 == PKM_SCAN_POINTS) {
        rs->residual = rs->smallest;
        return pkm_root_done(rs, PKM_UNREACHABLE, 0);
    }
    rs->q = pkm_root_scan_point(rs, k + 1);
    rs->k = k + 1;
    return false;
}

static inline bool pkm_root_refine(pkm_root_search *rs, pkm_real f, pkm_real slope) {
    const size_t n = rs->k;
    const pkm_real q = rs->q, two = (pkm_real)2;
    pkm_real left, right, newton, tolerance, next;
    if (f == 0) {
        return pkm_root_done(rs, PKM_OK, q);
    }
    if (!isfinite(f) || n + 1 >= PKM_MAX_REFINE_STEPS) {
        rs->residual = PKM_FABS(f);
        rs->k = n + 1;
        return pkm_root_done(rs, PKM_NOT_CONVERGED, 0);
    }
    if ((f < 0) == rs->low_negative) {
        rs->low = q;
    } else {
        rs->high = q;
    }
    left = rs->low < rs->high ? rs->low : rs->high;
    right = rs->low < rs->high ? rs->high : rs->low;
    newton = q - f / slope;
    tolerance = PKM_EPS * two * (PKM_FABS(q) + (pkm_real)1);
    if (isfinite(newton) && PKM_FABS(newton - q) <= tolerance) {
        return pkm_root_done(rs, PKM_OK, newton);
    }
    if (right - left <= tolerance) {
        return pkm_root_done(rs, PKM_OK, (left + right) / two);
    }
    if (isfinite(newton) && newton > left && newton < right &&
        PKM_FABS(newton - q) * two <= rs->last_width) {
        next = newton;
    } else {
        next = (left + right) / two;
    }
    rs->last_width = PKM_FABS(next - q);
    rs->q = next;
    rs->k = n + 1;
    return false;
}

/* Takes the residual and its slope at rs->q; true when the search has its result. */
static inline bool pkm_root_step(pkm_root_search *rs, pkm_real f, pkm_real slope) {
    return rs->refining ? pkm_root_refine(rs, f, slope) : pkm_root_scan(rs, f);
}

/* The search's result into *q, or its typed failure. */
static inline pkm_status pkm_root_result(const pkm_root_search *rs, pkm_real *q, pkm_error *err) {
    pkm_status s;
    if (rs->status == PKM_OK) {
        *q = rs->result;
        return PKM_OK;
    }
    s = pkm_fail(err, rs->status);
    if (err != NULL && rs->status == PKM_UNREACHABLE) {
        err->chain = rs->chain;
        err->discriminant = -(double)rs->residual;
    } else if (err != NULL) {
        err->iterations = rs->k;
        err->residual = (double)rs->residual;
    }
    return s;
}

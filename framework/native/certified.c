/* The certified B's kernels: interval box tests of the 3-RPR and the two-rod point, the voxel
 * bisection, the tile driver and the piecewise path test (docs/certified.md). Called through
 * ctypes by framework/certified/kernels.py, which documents each entry point.
 *
 * Every interval operation rounds outwards: each endpoint moves by one unit in the last place
 * of its value plus a floor below the normal range (dn, up), more than the half unit a
 * correctly rounded IEEE operation can err, so the enclosures hold in floating point. The
 * formulas, their order of evaluation and the libm functions are those of the numba kernels
 * this file replaces, so its results are the same bit for bit; setup.py builds it without
 * FMA contraction or fast-math, which would change them. mn and mx are Python's min and max
 * (the first argument unless the second is strictly smaller / larger). */
#include "certified_box.h"

#define BLOCK 16 /* consecutive tiles per parallel work item */

/* every piece of the box, bisected up to depth times, passes (same labels in all); the work
 * arrays hold 1 + depth 2^m rows of m */
static inline int voxel_ok(int64_t m, const double *lo, const double *hi, int64_t depth, const mech_t *mc,
                           const wp_t *w, double *st_lo, double *st_hi, int64_t *st_lv) {
    const int64_t nchild = (int64_t)1 << m;
    double blo[8], bhi[8];
    for (int64_t d = 0; d < m; d++) {
        st_lo[d] = lo[d];
        st_hi[d] = hi[d];
    }
    st_lv[0] = 0;
    int64_t top = 1, mask = -1;
    while (top > 0) {
        top--;
        for (int64_t d = 0; d < m; d++) {
            blo[d] = st_lo[top * m + d];
            bhi[d] = st_hi[top * m + d];
        }
        int64_t lv = st_lv[top], in_mask;
        double aj, cl;
        if (test_box(blo, bhi, mc, w, 1, &in_mask, &aj, &cl)) {
            if (mask >= 0 && in_mask != mask) return 0;
            mask = in_mask;
            continue;
        }
        if (lv >= depth) return 0;
        for (int64_t c = 0; c < nchild; c++) {
            for (int64_t d = 0; d < m; d++) {
                double mid = 0.5 * (blo[d] + bhi[d]);
                st_lo[top * m + d] = (c >> d) & 1 ? mid : blo[d];
                st_hi[top * m + d] = (c >> d) & 1 ? bhi[d] : mid;
            }
            st_lv[top] = lv + 1;
            top++;
        }
    }
    return 1;
}

typedef struct {
    const uint8_t *free;
    uint8_t *out;
    int64_t m, L, n, nt, tile, depth;
    double lmin, lmax;
} grid_t;

static inline void tile_box(const grid_t *g, const int64_t *idx0, int64_t size, double *lo, double *hi) {
    double h = (g->lmax - g->lmin) / (double)g->L;
    for (int64_t d = 0; d < g->m; d++) {
        int64_t a = idx0[d], b = imn(idx0[d] + size - 1, g->n - 1);
        lo[d] = mx(g->lmin + (double)a / (double)g->L * (g->lmax - g->lmin) - 0.5 * h, g->lmin);
        hi[d] = mn(g->lmin + (double)b / (double)g->L * (g->lmax - g->lmin) + 0.5 * h, g->lmax);
    }
}

/* with mark, certify the grid-allowed cells of a tile and return 2; without, return 0 if none
 * of its cells is grid-allowed, 2 if all are, else 1 */
static inline int tile_cells(const grid_t *g, const int64_t *idx0, int64_t size, int mark) {
    const int64_t m = g->m, n = g->n;
    int64_t e0 = imn(size, n - idx0[0]), e1 = imn(size, n - idx0[1]), e2 = m == 3 ? imn(size, n - idx0[2]) : 1;
    int64_t s0 = m == 2 ? n : n * n, s1 = m == 2 ? 1 : n;
    int64_t base = idx0[0] * s0 + idx0[1] * s1 + (m == 3 ? idx0[2] : 0);
    int seen_free = 0, seen_forbidden = 0;
    for (int64_t a = 0; a < e0; a++) {
        for (int64_t b = 0; b < e1; b++) {
            int64_t f0 = base + a * s0 + b * s1;
            if (mark) {
                for (int64_t c = 0; c < e2; c++) g->out[f0 + c] = g->free[f0 + c];
            } else {
                for (int64_t c = 0; c < e2; c++) {
                    if (g->free[f0 + c])
                        seen_free = 1;
                    else
                        seen_forbidden = 1;
                }
                if (seen_free && seen_forbidden) return 1;
            }
        }
    }
    if (mark) return 2;
    return seen_free && !seen_forbidden ? 2 : 0;
}

/* one tile, split down to cells (and their voxels' pieces); returns the tests made */
static int64_t certify_tile(const grid_t *g, int64_t ti, const mech_t *mc, const wp_t *w, int64_t *st,
                            int64_t *sz, double *st_lo, double *st_hi, int64_t *st_lv) {
    const int64_t m = g->m, nchild = (int64_t)1 << m;
    int64_t idx0[3];
    double lo[3], hi[3];
    int64_t rem = ti;
    for (int64_t d = m - 1; d >= 0; d--) {
        st[d] = (rem % g->nt) * g->tile;
        rem /= g->nt;
    }
    sz[0] = g->tile;
    int64_t top = 1, tests = 0;
    while (top > 0) {
        top--;
        for (int64_t d = 0; d < m; d++) idx0[d] = st[top * m + d];
        int64_t size = sz[top];
        int cells = tile_cells(g, idx0, size, 0);
        if (cells == 0) continue;
        if (size == 1 || cells == 2) {
            tile_box(g, idx0, size, lo, hi);
            tests++;
        }
        if (size == 1) {
            if (voxel_ok(m, lo, hi, g->depth, mc, w, st_lo, st_hi, st_lv)) tile_cells(g, idx0, size, 1);
            continue;
        }
        /* a tile with a grid-forbidden cell is split untested: its box holds that cell's grid
         * point, where grid mode found a violation */
        if (cells == 2) {
            int64_t mask;
            double aj, cl;
            if (test_box(lo, hi, mc, w, 0, &mask, &aj, &cl)) {
                tile_cells(g, idx0, size, 1);
                continue;
            }
        }
        int64_t half = size / 2;
        for (int64_t c = 0; c < nchild; c++) {
            for (int64_t d = 0; d < m; d++) st[top * m + d] = idx0[d] + ((c >> d) & 1 ? half : 0);
            sz[top] = half;
            top++;
        }
    }
    return tests;
}

static void make_mech(mech_t *mc, int64_t kind, const double *fp, const double *cmin, const double *cmax,
                      const int64_t *on) {
    mc->kind = kind;
    for (int i = 0; i < 4; i++) mc->fp[i] = fp[i];
    for (int i = 0; i < 2; i++) {
        mc->cmin[i] = cmin[i];
        mc->cmax[i] = cmax[i];
        mc->on[i] = on[i];
    }
}

static void make_wp(wp_t *w, const int64_t *A, int64_t arows, int64_t acols, const double *ex, const double *D,
                    int64_t du, int64_t dv, int64_t pad, double R) {
    w->A0 = A;
    w->A1 = A + arows * acols;
    w->M = arows - 1;
    w->N = acols - 1;
    for (int i = 0; i < 8; i++) w->ex[i] = ex[i];
    w->D = D;
    w->du = du;
    w->dv = dv;
    w->pad = pad;
    w->R = R;
}

#define MECH_ARGS int64_t kind, const double *fp, const double *cmin, const double *cmax, const int64_t *on
#define WP_ARGS                                                                                              \
    const int64_t *A, int64_t arows, int64_t acols, const double *ex, const double *D, int64_t du, int64_t dv, \
        int64_t pad, double R
#define SETUP                                                 \
    mech_t mc;                                                \
    wp_t w;                                                   \
    make_mech(&mc, kind, fp, cmin, cmax, on);                 \
    make_wp(&w, A, arows, acols, ex, D, du, dv, pad, R)

/* ---- entry points ---------------------------------------------------------------------- */

void tp_cert_constants(double *out) {
    for (int i = 0; i < 3; i++) {
        out[i] = UX[i];
        out[3 + i] = UY[i];
    }
}

double tp_cert_box_clearance(double x0, double x1, double y0, double y1, const int64_t *A, int64_t arows,
                             int64_t acols, const double *ex, const double *D, int64_t du, int64_t dv, int64_t pad,
                             double cap, int32_t scan) {
    wp_t w;
    make_wp(&w, A, arows, acols, ex, D, du, dv, pad, cap);
    return box_clearance(x0, x1, y0, y1, &w, cap, scan);
}

int32_t tp_cert_test_box(const double *lo, const double *hi, MECH_ARGS, WP_ARGS, int32_t scan, int64_t *mask,
                         double *bounds) {
    SETUP;
    return test_box(lo, hi, &mc, &w, scan, mask, &bounds[0], &bounds[1]);
}

int32_t tp_cert_voxel_ok(int64_t m, const double *lo, const double *hi, int64_t depth, MECH_ARGS, WP_ARGS,
                         double *st_lo, double *st_hi, int64_t *st_lv) {
    SETUP;
    return voxel_ok(m, lo, hi, depth, &mc, &w, st_lo, st_hi, st_lv);
}

/* the certified B: out[f] = free[f] where the cell's voxel passes; returns the tests made.
 * Runs of BLOCK consecutive tiles go to the threads one at a time as each becomes free. */
int64_t tp_cert_certify_grid(const uint8_t *free, uint8_t *out, int64_t m, int64_t L, double lmin, double lmax,
                             MECH_ARGS, WP_ARGS, int64_t tile, int64_t depth, int32_t nthreads) {
    SETUP;
    grid_t g = {free, out, m, L, L + 1, (L + tile) / tile, tile, depth, lmin, lmax};
    int64_t ntiles = 1;
    for (int64_t d = 0; d < m; d++) ntiles *= g.nt;
    const int64_t nblocks = (ntiles + BLOCK - 1) / BLOCK, nchild = (int64_t)1 << m;
    int64_t levels = 1;
    for (int64_t s = tile; s > 1; s /= 2) levels++;
    const int64_t cap = 1 + levels * nchild, ncap = 1 + depth * nchild;
    int64_t tests = 0;
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads) reduction(+ : tests)
    for (int64_t bi = 0; bi < nblocks; bi++) {
        int64_t st[cap * m], sz[cap], st_lv[ncap];
        double st_lo[ncap * m], st_hi[ncap * m];
        int64_t end = imn((bi + 1) * BLOCK, ntiles);
        for (int64_t ti = bi * BLOCK; ti < end; ti++) tests += certify_tile(&g, ti, &mc, &w, st, sz, st_lo, st_hi, st_lv);
    }
    return tests;
}

/* the certified test along a polyline of lengths pts (K, m); returns ok, with the smallest
 * proven bounds in bounds[0] (aspect*J) and bounds[1] (clearance) and the pieces tested */
int32_t tp_cert_path_pieces(const double *pts, int64_t K, int64_t m, double lmin, double lmax, double piece,
                            int64_t depth, MECH_ARGS, WP_ARGS, double *bounds, int64_t *tested_out) {
    SETUP;
    int ok_all = 1;
    int64_t mask = -1, tested = 0;
    double aj = INFINITY, cl = INFINITY;
    const int64_t cap = 2 * depth + 2;
    double st_t[cap * 2];
    int64_t st_lv[cap];
    double lo[8], hi[8];
    for (int64_t s = 0; s + 1 < K; s++) {
        const double *p0 = pts + s * m, *p1 = pts + (s + 1) * m;
        double span = 0.0;
        for (int64_t d = 0; d < m; d++) span = mx(span, fabs(p1[d] - p0[d]));
        int64_t n = imx(1, (int64_t)ceil(span / piece));
        for (int64_t p = 0; p < n; p++) {
            st_t[0] = (double)p / (double)n;
            st_t[1] = (double)(p + 1) / (double)n;
            st_lv[0] = 0;
            int64_t top = 1;
            while (top > 0) {
                top--;
                double t0 = st_t[2 * top], t1 = st_t[2 * top + 1];
                int64_t lv = st_lv[top];
                int inside = 1;
                for (int64_t d = 0; d < m; d++) {
                    double a = p0[d] + t0 * (p1[d] - p0[d]);
                    double b = p0[d] + t1 * (p1[d] - p0[d]);
                    lo[d] = dn(dn(mn(a, b))); /* the computed ends round; widen by their rounding */
                    hi[d] = up(up(mx(a, b)));
                    if (t0 == 0.0) {
                        lo[d] = mn(lo[d], p0[d]);
                        hi[d] = mx(hi[d], p0[d]);
                    }
                    if (t1 == 1.0) {
                        lo[d] = mn(lo[d], p1[d]);
                        hi[d] = mx(hi[d], p1[d]);
                    }
                    /* the segment lies in the rod limits iff its ends do (convexity) */
                    if (mn(p0[d], p1[d]) < lmin || mx(p0[d], p1[d]) > lmax) inside = 0;
                    lo[d] = mx(lo[d], lmin);
                    hi[d] = mn(hi[d], lmax);
                }
                tested++;
                int64_t in_mask;
                double a_lo, c_lo;
                int ok = test_box(lo, hi, &mc, &w, 1, &in_mask, &a_lo, &c_lo);
                if (ok && inside && (mask < 0 || in_mask == mask)) {
                    mask = in_mask;
                    aj = mn(aj, a_lo);
                    cl = mn(cl, c_lo);
                    continue;
                }
                if (lv >= depth || !inside) {
                    ok_all = 0;
                    aj = mn(aj, a_lo);
                    cl = mn(cl, c_lo);
                    continue;
                }
                double tm = 0.5 * (t0 + t1);
                st_t[2 * top] = t0, st_t[2 * top + 1] = tm, st_lv[top] = lv + 1;
                st_t[2 * top + 2] = tm, st_t[2 * top + 3] = t1, st_lv[top + 1] = lv + 1;
                top += 2;
            }
        }
    }
    bounds[0] = aj;
    bounds[1] = cl;
    *tested_out = tested;
    return ok_all;
}

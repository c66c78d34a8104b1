/* Grid-mode kernels: the fused B builder of the symmetric 3-RPR (paper Fig. 7, eqs. 9-15)
 * and the clearance tests (eqs. 9-11); the wavefront and the segment traversal are in
 * traverse.c.
 *
 * Every function is a line-by-line port of the numba kernels they replace, evaluated in the
 * same order with IEEE double semantics (setup.py: -ffp-contract=off, -fno-fast-math), so the
 * results are bit-identical. Arrays are C-contiguous; the Python wrappers are in
 * framework/kernels.py. Exported names start with tp_, helpers are static.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "intround.h"

typedef int64_t i64;

/* relative tolerance of the certified decisions of tp_build_3rpr (framework/kernels.py TOL) */
#define TOL 1e-13
/* math.pi, the double nearest pi */
#define TP_PI 3.141592653589793

static inline i64 imax(i64 a, i64 b) { return a > b ? a : b; }
static inline i64 imin(i64 a, i64 b) { return a < b ? a : b; }


/* --- clearance (eqs. 9-11) ------------------------------------------------------------- */

/* Eqs. 9-11: some forbidden pixel of A ((M+1) x (N+1)) lies at distance < R from (x, y). */
static int blocked_exact(double x, double y, const uint8_t *A, i64 na0, i64 na1, double x0,
                         double x1, double y0, double y1, double R) {
    i64 M = na0 - 1, N = na1 - 1;
    double dx = (x1 - x0) / (double)M;
    double dy = (y1 - y0) / (double)N;
    i64 mlo = imax(ifloor((x - R - x0) / dx) - 1, 0);
    i64 mhi = imin(iceil((x + R - x0) / dx) + 1, M);
    i64 nlo = imax(ifloor((y - R - y0) / dy) - 1, 0);
    i64 nhi = imin(iceil((y + R - y0) / dy) + 1, N);
    for (i64 m = mlo; m <= mhi; m++) {
        double px = x0 + (double)m / (double)M * (x1 - x0);
        const uint8_t *row = A + m * na1;
        for (i64 n = nlo; n <= nhi; n++) {
            if (row[n]) {
                double py = y0 + (double)n / (double)N * (y1 - y0);
                if (hypot(x - px, y - py) < R) return 1;
            }
        }
    }
    return 0;
}

/* The clearance test, decided by the padded distance transform D where it is conclusive. */
static int blocked_d(double x, double y, const uint8_t *A, i64 na0, i64 na1, double x0, double x1,
                     double y0, double y1, double R, const double *D, i64 nu, i64 nv, i64 pad,
                     double slack) {
    if (R <= 0.0) return 0;
    double dx = (x1 - x0) / (double)(na0 - 1);
    double dy = (y1 - y0) / (double)(na1 - 1);
    i64 iu = ifloor((x - x0) / dx + 0.5) + pad;
    i64 iv = ifloor((y - y0) / dy + 0.5) + pad;
    if (iu < 0 || iv < 0 || iu >= nu || iv >= nv) return 0;
    double d0 = D[iu * nv + iv];
    if (d0 - slack > R) return 0;
    if (d0 + slack < R) return 1;
    return blocked_exact(x, y, A, na0, na1, x0, x1, y0, y1, R);
}

/* Exact eqs. 9-11 scan with a rounding band mR: 0 clear, 1 blocked (a pixel closer than
 * R - mR), 2 too close to call (a pixel within R +- mR and none below). */
static int scan_window(double x, double y, const uint8_t *A, i64 na0, i64 na1, double x0, double x1,
                       double y0, double y1, double R, double mR) {
    i64 M = na0 - 1, N = na1 - 1;
    double dx = (x1 - x0) / (double)M;
    double dy = (y1 - y0) / (double)N;
    double Rw = R + mR;
    i64 mlo = imax(ifloor((x - Rw - x0) / dx) - 1, 0);
    i64 mhi = imin(iceil((x + Rw - x0) / dx) + 1, M);
    i64 nlo = imax(ifloor((y - Rw - y0) / dy) - 1, 0);
    i64 nhi = imin(iceil((y + Rw - y0) / dy) + 1, N);
    double lo2 = R > mR ? (R - mR) * (R - mR) : -1.0;
    double hi2 = Rw * Rw;
    int res = 0;
    for (i64 m = mlo; m <= mhi; m++) {
        double ex = x - (x0 + (double)m / (double)M * (x1 - x0));
        double ex2 = ex * ex;
        if (ex2 >= hi2) continue;
        const uint8_t *row = A + m * na1;
        for (i64 n = nlo; n <= nhi; n++) {
            if (row[n]) {
                double ey = y - (y0 + (double)n / (double)N * (y1 - y0));
                double d2 = ex2 + ey * ey;
                if (d2 < lo2) return 1;
                if (d2 < hi2) res = 2;
            }
        }
    }
    return res;
}

/* Clearance for K points xy (K, 2) through D (bulk use); out[t] = 1 where blocked. */
void tp_blocked_points(const double *xy, i64 K, const uint8_t *A, i64 na0, i64 na1, double x0,
                       double x1, double y0, double y1, double R, const double *D, i64 nu, i64 nv,
                       i64 pad, uint8_t *out) {
    double dxp = (x1 - x0) / (double)(na0 - 1);
    double dyp = (y1 - y0) / (double)(na1 - 1);
    double slack = 0.5 * hypot(dxp, dyp) * (1.0 + 1e-9) + 1e-12;
    for (i64 t = 0; t < K; t++)
        out[t] = (uint8_t)blocked_d(xy[2 * t], xy[2 * t + 1], A, na0, na1, x0, x1, y0, y1, R, D, nu,
                                    nv, pad, slack);
}

/* Clearance for K points by the direct eq. 9 window scan (no distance transform needed). */
void tp_blocked_points_exact(const double *xy, i64 K, const uint8_t *A, i64 na0, i64 na1, double x0,
                             double x1, double y0, double y1, double R, uint8_t *out) {
    for (i64 t = 0; t < K; t++)
        out[t] = R > 0.0 ? (uint8_t)blocked_exact(xy[2 * t], xy[2 * t + 1], A, na0, na1, x0, x1, y0,
                                                  y1, R)
                         : 0;
}

/* --- the fused B builder (Fig. 7) ---------------------------------------------------------- */

typedef struct {
    double lmin, lmax, theta, r, jmin, aspect;
    const uint8_t *A;
    i64 na0, na1;
    double x0, x1, y0, y1, R;
    const double *D;
    i64 nu, nv, pad;
    /* derived */
    double th2r2, tr2, inv2tr, K, rod_tol, m2min, dxp, dyp, slack;
    int has_wp;
    int clo_on[2], chi_on[2], never[2];
    double clo[2], chi[2];
} Build;

/* One cell from its q = (1/3) sum l_i^2 u_i and s = sum l_i^2: the state (0 forbidden,
 * 1 allowed, 2 left to the reference) + 4 * the number of aspect poses (0 when the state is 2).
 * No pointer is written, so the compiler keeps b's fields in registers. */
static inline int build_cell(const Build *b, double s, double qx, double qy) {
    const double theta = b->theta, r = b->r, R = b->R;
    double S6 = s * (1.0 / 6.0);
    double Sq = S6 * S6;
    double qq = qx * qx + qy * qy;
    double disc = Sq - qq;
    double e_disc = TOL * (Sq + qq);
    if (disc < -e_disc) return 0;
    if (disc <= e_disc) return 2;
    double root = sqrt(disc);
    double e_root = e_disc / root + TOL * root;
    double e_m2 = TOL * S6 + e_root;
    double e_q = TOL * s;
    double qa = fabs(qx) + fabs(qy);
    int nasp = 0, ok = 1;
    for (int sg = 0; sg < 2; sg++) {
        double m2 = sg == 0 ? S6 + root : S6 - root;
        double c = (b->th2r2 - m2) * b->inv2tr;
        double e_c = (TOL * (b->th2r2 + fabs(m2)) + e_m2) * b->inv2tr + TOL;
        double ac = fabs(c);
        if (ac - 1.0 > e_c) continue; /* no real phi */
        if (1.0 - ac <= 4.0 * e_c || m2 <= b->m2min) return 2;
        double mc = e_c + TOL;
        double sinphi = sqrt(1.0 - c * c);
        double inv_sin = 1.0 / sinphi;
        for (int ps = 0; ps < 2; ps++) {
            if (b->never[ps]) continue;
            if (b->clo_on[ps]) {
                if (c >= b->clo[ps] + mc) continue;
                if (c > b->clo[ps] - mc) return 2;
            }
            if (b->chi_on[ps]) {
                if (c <= b->chi[ps] - mc) continue;
                if (c < b->chi[ps] + mc) return 2;
            }
            double sp = ps == 0 ? sinphi : -sinphi;
            double m00 = r * c - theta;
            double m01 = -r * sp;
            double inv_m2 = 1.0 / m2;
            double x = (m00 * qx + m01 * qy) * inv_m2;
            double y = (-m01 * qx + m00 * qy) * inv_m2;
            double e_s = 2.0 * e_c * inv_sin + TOL;
            double axy = fabs(x) + fabs(y);
            double e_xy = (qa * (r * (e_c + e_s) + TOL * (2.0 * r + theta)) +
                           2.0 * (fabs(m00) + r * sinphi) * e_q + 2.0 * TOL * (fabs(m00) + r) * qa) *
                              inv_m2 +
                          axy * (e_m2 * inv_m2 + TOL);
            double pp = x * x + y * y;
            double G = theta * theta - b->tr2 * c + r * r - pp;
            double e_G = b->tr2 * (e_c + TOL) + 2.0 * axy * e_xy + 2.0 * e_xy * e_xy +
                         2.0 * TOL * (b->th2r2 + b->tr2 + pp);
            double J = b->K * sp * G;
            double e_J = b->K * ((e_s + TOL) * fabs(G) + sinphi * e_G) + TOL * fabs(J);
            double aJ = b->aspect * J;
            if (aJ < -e_J) continue; /* the other aspect */
            if (aJ <= e_J) return 2;
            nasp++;
            if (!ok) continue;
            if (aJ - b->jmin < -e_J) {
                ok = 0;
                continue;
            }
            if (aJ - b->jmin <= e_J) return 2;
            /* rod lengths by IK of this pose stay within the reference's tolerance */
            double e_pose = 2.0 * e_xy + r * (2.0 * e_c * inv_sin + TOL);
            if (2.0 * e_pose + 10.0 * TOL * (1.0 + theta + r) >= b->rod_tol) return 2;
            if (b->has_wp) {
                double mR = 2.0 * e_xy + TOL * (R + 1.0);
                i64 iu = ifloor((x - b->x0) / b->dxp + 0.5) + b->pad;
                i64 iv = ifloor((y - b->y0) / b->dyp + 0.5) + b->pad;
                if (iu < 0 || iv < 0 || iu >= b->nu || iv >= b->nv) continue; /* far outside */
                double d0 = b->D[iu * b->nv + iv];
                if (d0 - b->slack > R + mR) continue;
                if (d0 + b->slack < R - mR) {
                    ok = 0;
                    continue;
                }
                int res = scan_window(x, y, b->A, b->na0, b->na1, b->x0, b->x1, b->y0, b->y1, R, mR);
                if (res == 1)
                    ok = 0;
                else if (res == 2)
                    return 2;
            }
        }
    }
    return ((nasp > 0 && ok) ? 1 : 0) + 4 * (nasp < 2 ? nasp : 2);
}

static void build_setup(Build *b, double philo, double phihi) {
    b->th2r2 = b->theta * b->theta + b->r * b->r;
    b->tr2 = 2.0 * b->theta * b->r;
    b->inv2tr = 1.0 / b->tr2;
    b->K = 12.0 * sqrt(3.0) * b->theta * b->r;
    b->rod_tol = 1e-9 * (b->lmax - b->lmin) - 4e-16 * b->lmax;
    b->m2min = 1e-6 * b->th2r2;
    b->has_wp = b->R > 0.0;
    b->dxp = (b->x1 - b->x0) / (double)(b->na0 - 1);
    b->dyp = (b->y1 - b->y0) / (double)(b->na1 - 1);
    /* |p - nearest pixel| <= half the pixel diagonal (a little more for rounding) */
    b->slack = 0.5 * hypot(b->dxp, b->dyp) * (1.0 + 1e-9) + 1e-12;
    /* phi range per branch (+phi, -phi) as tests on c = cos phi, phi = acos c in [0, pi] */
    double blo[2] = {philo, -phihi}, bhi[2] = {phihi, -philo};
    for (int k = 0; k < 2; k++) {
        b->never[k] = blo[k] > TP_PI || bhi[k] < 0.0 || blo[k] > bhi[k];
        b->clo_on[k] = blo[k] > 0.0;
        b->clo[k] = b->clo_on[k] ? cos(blo[k]) : 0.0;
        b->chi_on[k] = bhi[k] < TP_PI;
        b->chi[k] = b->chi_on[k] ? cos(bhi[k]) : 0.0;
    }
}

/* Wider instructions where the CPU has them (the same IEEE operations, one at a time: the
 * results are identical); the loader picks the clone once. */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define TP_CLONES __attribute__((target_clones("arch=x86-64-v3", "default")))
#else
#define TP_CLONES
#endif

/* One row (i, j) of cells k = 0..n-1: the states into out, the tallies added to c. */
TP_CLONES __attribute__((noinline)) static void build_row(const Build *b, i64 n, double s12,
                                                          double qx12, double qy12,
                                                          const double *sq, const double *t2x,
                                                          const double *t2y, uint8_t *out,
                                                          i64 *c) {
    const Build lb = *b; /* a local copy: the uint8 stores below cannot alias it */
    i64 c0 = 0, c1 = 0, c2 = 0, c3 = 0;
    for (i64 k = 0; k < n; k++) {
        int v = build_cell(&lb, s12 + sq[k], qx12 + t2x[k], qy12 + t2y[k]);
        int st = v & 3, nasp = v >> 2;
        out[k] = (uint8_t)st;
        if (st == 2)
            c3++;
        else if (nasp == 0)
            c0++;
        else if (nasp == 1)
            c1++;
        else
            c2++;
    }
    c[0] += c0, c[1] += c1, c[2] += c2, c[3] += c3;
}

/* Fused per-cell Fig. 7 (framework.kernels.build_3rpr documents the certified decisions).
 * state: uint8 (L+1)^3; counts: [cells with 0, 1, 2+ aspect poses, cells left]; ux, uy: the
 * unit vectors u_i. Returns 0, or -1 when out of memory. */
int tp_build_3rpr(i64 L, double lmin, double lmax, double theta, double r, double jmin,
                  double aspect, double philo, double phihi, const uint8_t *A, i64 na0, i64 na1,
                  double x0, double x1, double y0, double y1, double R, const double *D, i64 nu,
                  i64 nv, i64 pad, const double *ux, const double *uy, uint8_t *state, i64 *counts,
                  int nthreads) {
    Build b = {lmin, lmax, theta, r, jmin, aspect, A, na0, na1, x0, x1, y0, y1, R, D, nu, nv, pad};
    build_setup(&b, philo, phihi);
    i64 n = L + 1;
    double *tab = malloc(sizeof(double) * 7 * (size_t)n);
    if (!tab) return -1;
    double *sq = tab, *t0x = tab + n, *t0y = tab + 2 * n, *t1x = tab + 3 * n, *t1y = tab + 4 * n,
           *t2x = tab + 5 * n, *t2y = tab + 6 * n;
    double c0x = ux[0] / 3.0, c0y = uy[0] / 3.0, c1x = ux[1] / 3.0, c1y = uy[1] / 3.0,
           c2x = ux[2] / 3.0, c2y = uy[2] / 3.0;
    for (i64 t = 0; t < n; t++) {
        double lg = lmin + (double)t / (double)L * (lmax - lmin);
        sq[t] = lg * lg;
        /* q = (1/3) sum l_i^2 u_i by parts */
        t0x[t] = sq[t] * c0x, t0y[t] = sq[t] * c0y;
        t1x[t] = sq[t] * c1x, t1y[t] = sq[t] * c1y;
        t2x[t] = sq[t] * c2x, t2y[t] = sq[t] * c2y;
    }
    i64 n0 = 0, n1 = 0, n2 = 0, nflag = 0;
#pragma omp parallel for num_threads(nthreads) if (nthreads > 1) schedule(dynamic, 8) \
    reduction(+ : n0, n1, n2, nflag)
    for (i64 ij = 0; ij < n * n; ij++) {
        i64 i = ij / n, j = ij - i * n, c[4] = {0, 0, 0, 0};
        build_row(&b, n, sq[i] + sq[j], t0x[i] + t1x[j], t0y[i] + t1y[j], sq, t2x, t2y,
                  state + ij * n, c);
        n0 += c[0], n1 += c[1], n2 += c[2], nflag += c[3];
    }
    free(tab);
    counts[0] = n0, counts[1] = n1, counts[2] = n2, counts[3] = nflag;
    return 0;
}

/* Flat indices of the first `count` cells equal to `value` into out; returns how many match. */
i64 tp_cells_with(const uint8_t *state, i64 size, uint8_t value, i64 count, i64 *out) {
    i64 t = 0;
    for (i64 f = 0; f < size; f++) {
        if (state[f] == value) {
            if (t < count) out[t] = f;
            t++;
        }
    }
    return t;
}

/* The certified B's box tests (docs/certified.md): interval arithmetic with outward
 * rounding, the 3-RPR and two-rod tests and the box-to-pixels clearance; included by
 * certified.c, whose opening comment says how the results match the former kernels. */
#ifndef TP_CERTIFIED_BOX_H
#define TP_CERTIFIED_BOX_H

#include <math.h>
#include <stdint.h>
#include <string.h>

#define U_ULP 0x1p-52 /* 2^-52 */
#define TINY 1e-300
#define EDGE 1e-12 /* a label's phi must clear its range edge by this much in cos phi */

/* cos and sin of 210, 330 and 90 degrees as numpy computes them (np.cos(np.deg2rad(...))) */
static const double UX[3] = {-0x1.bb67ae8584caap-1, 0x1.bb67ae8584ca8p-1, 0x1.1a62633145c07p-54};
static const double UY[3] = {-0x1.0000000000001p-1, -0x1.0000000000004p-1, 0x1.0000000000000p+0};

typedef struct {
    int64_t kind; /* 0: 3-RPR, 1: two-rod */
    double fp[4]; /* theta (or d), r, jmin, aspect */
    double cmin[2], cmax[2];
    int64_t on[2];
} mech_t;

typedef struct {
    const int64_t *A0, *A1; /* forbidden_tables: last / first forbidden column, rows of N + 1 */
    int64_t M, N;
    double ex[8]; /* extent_args */
    const double *D;
    int64_t du, dv, pad;
    double R;
} wp_t;

typedef struct {
    double lo, hi;
} iv_t;

static inline double mn(double a, double b) { return b < a ? b : a; }
static inline double mx(double a, double b) { return b > a ? b : a; }
static inline int64_t imn(int64_t a, int64_t b) { return b < a ? b : a; }
static inline int64_t imx(int64_t a, int64_t b) { return b > a ? b : a; }
static inline double dn(double v) { return v - fabs(v) * U_ULP - TINY; }
static inline double up(double v) { return v + fabs(v) * U_ULP + TINY; }
static inline iv_t IV(double a, double b) { return (iv_t){a, b}; }

static inline iv_t imul(double a, double b, double c, double d) {
    double p1 = a * c, p2 = a * d, p3 = b * c, p4 = b * d;
    return IV(dn(mn(mn(p1, p2), mn(p3, p4))), up(mx(mx(p1, p2), mx(p3, p4))));
}
static inline iv_t isqr(double a, double b) {
    if (a >= 0.0) return IV(dn(a * a), up(b * b));
    if (b <= 0.0) return IV(dn(b * b), up(a * a));
    return IV(0.0, up(mx(a * a, b * b)));
}
static inline iv_t isqrt(double a, double b) {
    return IV(a > 0.0 ? dn(sqrt(a)) : 0.0, up(sqrt(mx(b, 0.0))));
}
static inline iv_t iadd(double a, double b, double c, double d) { return IV(dn(a + c), up(b + d)); }
static inline iv_t isub(double a, double b, double c, double d) { return IV(dn(a - d), up(b - c)); }
static inline iv_t iscl(double k, double a, double b) {
    double p = k * a, q = k * b;
    return IV(dn(mn(p, q)), up(mx(p, q)));
}
static inline double mag(double a, double b) { return mx(fabs(a), fabs(b)); }
/* numba wraps negative indices around, as Python does */
static inline int64_t wrap(int64_t i, int64_t n) { return i < 0 ? i + n : i; }

/* One walk of box_clearance's row scan: from the forbidden pixel n of a row, along ``next``
 * (the previous forbidden pixel for dir = -1, the next for +1) while n is within ``stop``
 * (the scan's nlo or nhi), until the distance in y rises, is 0 or the row's ``edge`` pixel is
 * reached; the least squared distance goes to *best2 (and *found). */
static inline void row_walk(int64_t n, int dir, const int64_t *next, int64_t stop, int64_t edge,
                            double ey0, double dyp, double y0, double y1, double ex2, double *best2,
                            int *found) {
    double last = INFINITY;
    while (dir < 0 ? n >= stop : n <= stop) {
        double py = ey0 + (double)n * dyp;
        double ey = mx(mx(y0 - py, py - y1), 0.0);
        if (ey > last) break;
        last = ey;
        double d2 = ex2 + ey * ey;
        if (d2 < *best2) {
            *best2 = d2;
            *found = 1;
        }
        if (ey == 0.0 || n == edge) break;
        n = next[n + dir];
    }
}

/* A lower bound on the distance from the box [x0, x1] x [y0, y1] to the forbidden pixels
 * (framework.certified.kernels.box_clearance). */
static inline double box_clearance(double x0, double x1, double y0, double y1, const wp_t *w, double cap,
                                   int scan) {
    const int64_t M = w->M, N = w->N, W = w->N + 1;
    const double ex0 = w->ex[0], ex1 = w->ex[1], ey0 = w->ex[2], ey1 = w->ex[3];
    const double dxp = w->ex[4], dyp = w->ex[5], dxf = w->ex[6], dyf = w->ex[7];
    double gx = mx(mx(ex0 - x1, x0 - ex1), 0.0);
    double gy = mx(mx(ey0 - y1, y0 - ey1), 0.0);
    if ((gx > 0.0 || gy > 0.0) && hypot(gx, gy) * (1.0 - 1e-12) > cap) return cap;
    double xc = 0.5 * (x0 + x1), yc = 0.5 * (y0 + y1);
    double half = 0.5 * hypot(x1 - x0, y1 - y0) * (1.0 + 1e-12);
    int64_t iu = (int64_t)floor((xc - ex0) / dxf + 0.5) + w->pad;
    int64_t iv = (int64_t)floor((yc - ey0) / dyf + 0.5) + w->pad;
    if (iu >= 0 && iv >= 0 && iu < w->du && iv < w->dv) {
        double off = hypot(xc - (ex0 + (double)(iu - w->pad) * dxf), yc - (ey0 + (double)(iv - w->pad) * dyf));
        double lb = w->D[iu * w->dv + iv] * (1.0 - 1e-12) - (off * (1.0 + 1e-12) + 1e-12) - half;
        if (lb >= cap || !scan) return lb;
    }
    int64_t mlo = imx((int64_t)floor((x0 - cap - ex0) / dxp) - 1, 0);
    int64_t mhi = imn((int64_t)ceil((x1 + cap - ex0) / dxp) + 1, M);
    int64_t nlo = imx((int64_t)floor((y0 - cap - ey0) / dyp) - 1, 0);
    int64_t nhi = imn((int64_t)ceil((y1 + cap - ey0) / dyp) + 1, N);
    double best2 = cap * cap;
    int found = 0;
    double ncf = (yc - ey0) / dyp;
    for (int64_t m = mlo; m <= mhi; m++) {
        const int64_t *prv = w->A0 + m * W, *nxt = w->A1 + m * W;
        double px = ex0 + (double)m * dxp;
        double exd = mx(mx(x0 - px, px - x1), 0.0);
        double ex2 = exd * exd;
        if (ex2 >= best2) continue;
        /* along the row the distance in y falls and then rises with n: walk from the box
         * centre's column to the forbidden pixels on either side, each walk stopping where
         * the distance rises (or is 0) */
        int64_t nc = imn(imx((int64_t)floor(ncf), nlo), nhi);
        row_walk(prv[wrap(nc, W)], -1, prv, nlo, 0, ey0, dyp, y0, y1, ex2, &best2, &found);
        row_walk(nc < N ? nxt[wrap(nc + 1, W)] : N + 1, 1, nxt, nhi, N, ey0, dyp, y0, y1, ex2, &best2,
                 &found);
    }
    /* a handful of correctly rounded operations on coordinates of at most big */
    double big = fabs(ex0);
    big = mx(big, fabs(ex1));
    big = mx(big, fabs(ey0));
    big = mx(big, fabs(ey1));
    big = mx(big, fabs(x0));
    big = mx(big, fabs(x1));
    big = mx(big, fabs(y0));
    big = mx(big, fabs(y1));
    return found ? sqrt(best2) * (1.0 - 16.0 * U_ULP) - 32.0 * U_ULP * big : cap;
}

/* S, q = (1/3) sum s_i u_i, disc = P f1 f2 f3 / 12 and sqrt(disc) over a box of lengths */
typedef struct {
    double S0, S1, qx0, qx1, qy0, qy1, d0, d1, rho0, rho1;
} fk_t;

static inline fk_t fk_box(double a0, double a1, double a2, double b0, double b1, double b2) {
    fk_t f;
    double S0 = 0.0, S1 = 0.0, qx0 = 0.0, qx1 = 0.0, qy0 = 0.0, qy1 = 0.0;
    const double los[3] = {a0, a1, a2}, his[3] = {b0, b1, b2};
    for (int i = 0; i < 3; i++) {
        iv_t s = isqr(los[i], his[i]);
        S0 += s.lo;
        S1 += s.hi;
        double cx = UX[i] / 3.0, cy = UY[i] / 3.0;
        qx0 += mn(cx * s.lo, cx * s.hi);
        qx1 += mx(cx * s.lo, cx * s.hi);
        qy0 += mn(cy * s.lo, cy * s.hi);
        qy1 += mx(cy * s.lo, cy * s.hi);
    }
    f.S0 = dn(dn(S0));
    f.S1 = up(up(S1));
    double e = 8.0 * U_ULP * f.S1 + TINY; /* the sums' rounding, far less than this */
    f.qx0 = qx0 - e;
    f.qx1 = qx1 + e;
    f.qy0 = qy0 - e;
    f.qy1 = qy1 + e;
    double P0 = dn(dn(a0 + a1) + a2), P1 = up(up(b0 + b1) + b2);
    iv_t d = IV(dn(P0 / 12.0), up(P1 / 12.0));
    d = imul(d.lo, d.hi, dn(dn(P0 - b0) - b0), up(up(P1 - a0) - a0));
    d = imul(d.lo, d.hi, dn(dn(P0 - b1) - b1), up(up(P1 - a1) - a1));
    d = imul(d.lo, d.hi, dn(dn(P0 - b2) - b2), up(up(P1 - a2) - a2));
    f.d0 = d.lo;
    f.d1 = d.hi;
    iv_t rho = isqrt(d.lo, d.hi);
    f.rho0 = rho.lo;
    f.rho1 = rho.hi;
    return f;
}

/* |m|^2 = S/6 + rho (k = 0) or S/6 - rho (k = 1) */
static inline iv_t m2(double S0, double S1, double rho0, double rho1, int k) {
    if (k == 0) return IV(dn(dn(S0 / 6.0) + rho0), up(up(S1 / 6.0) + rho1));
    return IV(dn(dn(S0 / 6.0) - rho1), up(up(S1 / 6.0) - rho0));
}

/* d sqrt(disc) / ds_i over the box: (S - 2 s_i) / (12 rho), ir = 1 / (12 rho) */
static inline iv_t drho(int i, const iv_t s[3], double ir0, double ir1) {
    iv_t g = IV(0.0, 0.0);
    for (int j = 0; j < 3; j++) g = j == i ? isub(g.lo, g.hi, s[j].lo, s[j].hi) : iadd(g.lo, g.hi, s[j].lo, s[j].hi);
    return imul(g.lo, g.hi, ir0, ir1);
}

/* d|m|^2 / ds_i from d rho / ds_i in [g0, g1]: 1/6 +- d rho / ds_i */
static inline iv_t dm2(double g0, double g1, int k) {
    if (k == 1) {
        double t = g0;
        g0 = -g1;
        g1 = -t;
    }
    return iadd(g0, g1, 1.0 / 6.0 - U_ULP, 1.0 / 6.0 + U_ULP);
}

static inline double reach(double a, double b) {
    double mid = 0.5 * (a + b);
    return up(up(mx(mid - a, b - mid)) * up(2.0 * b));
}

/* p = M q / |m|^2 with M = r R(phi) - theta I (plain interval arithmetic): x, y */
static inline void pose(double r, double theta, double c0, double c1, double sn0, double sn1, double qx0,
                        double qx1, double qy0, double qy1, double m0, double m1, iv_t *x, iv_t *y) {
    double mc0 = dn(r * c0 - theta), mc1 = up(r * c1 - theta);
    iv_t rs = iscl(r, sn0, sn1);
    iv_t t = imul(mc0, mc1, qx0, qx1);
    iv_t u = imul(rs.lo, rs.hi, qy0, qy1);
    double im0 = dn(1.0 / m1), im1 = up(1.0 / m0);
    *x = imul(dn(t.lo - u.hi), up(t.hi - u.lo), im0, im1);
    t = imul(rs.lo, rs.hi, qx0, qx1);
    u = imul(mc0, mc1, qy0, qy1);
    *y = imul(dn(t.lo + u.lo), up(t.hi + u.hi), im0, im1);
}

/* sin phi for cos phi in [c0, c1] on label j (phi >= 0 for j = 0), |c| < 1 */
static inline iv_t sin_of(double c0, double c1, int j) {
    iv_t cc = isqr(c0, c1);
    iv_t s = isqrt(dn(1.0 - cc.hi), up(1.0 - cc.lo));
    return j == 0 ? s : IV(-s.hi, -s.lo);
}

/* the box's state shared by box_3rpr and its label tests */
typedef struct {
    double theta, r, jmin, K2;
    double ce[3], gr[6];
    double qx0, qx1, qy0, qy1, rho0, rho1;
    fk_t mid; /* the centre's values */
} box_t;

/* bounds of sum_i |dx/ds_i| reach_i and of the same for y (the pose's mean-value form) */
static inline void pose_reach(int k, int j, const box_t *b, double c0, double c1, double sn0, double sn1,
                              double ias0, double ias1, double m0, double m1, iv_t x, iv_t y, double *ax_out,
                              double *ay_out) {
    const double theta = b->theta, r = b->r;
    double ax = 0.0, ay = 0.0;
    double im0 = dn(1.0 / m1), im1 = up(1.0 / m0);
    double rc0 = dn(r * c0 - theta), rc1 = up(r * c1 - theta);
    for (int i = 0; i < 3; i++) {
        iv_t dm = dm2(b->gr[2 * i], b->gr[2 * i + 1], k);
        iv_t dc = iscl(-1.0 / (2.0 * theta * r), dm.lo, dm.hi);
        iv_t t = imul(c0, c1, dc.lo, dc.hi);
        iv_t das = imul(-t.hi, -t.lo, ias0, ias1);
        iv_t dsn = j == 0 ? das : IV(-das.hi, -das.lo);
        double ux = UX[i] / 3.0, uy = UY[i] / 3.0;
        iv_t rdc = iscl(r, dc.lo, dc.hi);
        iv_t rds = iscl(r, dsn.lo, dsn.hi);
        /* dNx = r dc qx + (r c - theta) ux - r dsn qy - r sn uy - x d|m|^2 */
        iv_t n = imul(rdc.lo, rdc.hi, b->qx0, b->qx1);
        t = iscl(ux, rc0, rc1);
        n = iadd(n.lo, n.hi, t.lo, t.hi);
        t = imul(rds.lo, rds.hi, b->qy0, b->qy1);
        n = isub(n.lo, n.hi, t.lo, t.hi);
        t = iscl(r * uy, sn0, sn1);
        n = isub(n.lo, n.hi, t.lo, t.hi);
        t = imul(x.lo, x.hi, dm.lo, dm.hi);
        n = isub(n.lo, n.hi, t.lo, t.hi);
        t = imul(n.lo, n.hi, im0, im1);
        ax = up(ax + up(mag(t.lo, t.hi) * b->ce[i]));
        /* dNy = r dsn qx + r sn ux + r dc qy + (r c - theta) uy - y d|m|^2 */
        n = imul(rds.lo, rds.hi, b->qx0, b->qx1);
        t = iscl(r * ux, sn0, sn1);
        n = iadd(n.lo, n.hi, t.lo, t.hi);
        t = imul(rdc.lo, rdc.hi, b->qy0, b->qy1);
        n = iadd(n.lo, n.hi, t.lo, t.hi);
        t = iscl(uy, rc0, rc1);
        n = iadd(n.lo, n.hi, t.lo, t.hi);
        t = imul(y.lo, y.hi, dm.lo, dm.hi);
        n = isub(n.lo, n.hi, t.lo, t.hi);
        t = imul(n.lo, n.hi, im0, im1);
        ay = up(ay + up(mag(t.lo, t.hi) * b->ce[i]));
    }
    *ax_out = ax;
    *ay_out = ay;
}

/* label (k, j), a pose of the robot throughout the box: aspect*J >= jmin and clearance;
 * returns ok, with the proven lower bounds in *aj and *cl */
static inline int label_safe(int k, int j, const box_t *b, double c0, double c1, double m0, double m1,
                             const wp_t *w, int scan, double *aj, double *cl_out) {
    const double theta = b->theta, r = b->r, R = w->R;
    iv_t sn = sin_of(c0, c1, j);
    iv_t as = j == 0 ? sn : IV(-sn.hi, -sn.lo); /* |sin phi|, > 0 */
    if (!(m0 > 0.0) || !(as.lo > 0.0)) {
        /* a reciprocal below would be unbounded (numba raised ZeroDivisionError here): the box
         * proves nothing, so it fails and the caller bisects it (docs/certified.md) */
        *aj = -INFINITY;
        *cl_out = 0.0;
        return 0;
    }
    iv_t x, y;
    pose(r, theta, c0, c1, sn.lo, sn.hi, b->qx0, b->qx1, b->qy0, b->qy1, m0, m1, &x, &y);
    /* plain interval arithmetic decides most boxes; the mean-value forms the rest */
    double a = dn(b->K2 * dn(b->rho0 * as.lo));
    double cl = INFINITY;
    if (R > 0.0) cl = box_clearance(x.lo, x.hi, y.lo, y.hi, w, R, 0);
    int need_a = a < b->jmin;
    int need_p = R > 0.0 && cl < R;
    *aj = a;
    *cl_out = cl;
    if (!need_a && !need_p) return 1;
    const fk_t *md = &b->mid;
    iv_t mm = m2(md->S0, md->S1, md->rho0, md->rho1, k);
    double mc0 = dn(dn(theta * theta + r * r - mm.hi) / (2.0 * theta * r));
    double mc1 = up(up(theta * theta + r * r - mm.lo) / (2.0 * theta * r));
    iv_t ms = sin_of(mc0, mc1, j);
    double ias0 = dn(1.0 / as.hi), ias1 = up(1.0 / as.lo);
    if (need_a) {
        double mas0 = j == 0 ? ms.lo : -ms.hi;
        double aT = 0.0;
        for (int i = 0; i < 3; i++) {
            iv_t dm = dm2(b->gr[2 * i], b->gr[2 * i + 1], k);
            iv_t dc = iscl(-1.0 / (2.0 * theta * r), dm.lo, dm.hi);
            /* d|sin| = -c dc / |sin|; T = rho |sin|, dT = drho |sin| + rho d|sin| */
            iv_t t = imul(c0, c1, dc.lo, dc.hi);
            iv_t das = imul(-t.hi, -t.lo, ias0, ias1);
            iv_t p = imul(b->gr[2 * i], b->gr[2 * i + 1], as.lo, as.hi);
            iv_t q = imul(b->rho0, b->rho1, das.lo, das.hi);
            p = iadd(p.lo, p.hi, q.lo, q.hi);
            aT = up(aT + up(mag(p.lo, p.hi) * b->ce[i]));
        }
        a = mx(a, dn(b->K2 * dn(dn(md->rho0 * mas0) - aT)));
        *aj = a;
        if (a < b->jmin) {
            *cl_out = -INFINITY;
            return 0;
        }
    }
    if (!need_p) return 1;
    iv_t mxy, myy;
    pose(r, theta, mc0, mc1, ms.lo, ms.hi, md->qx0, md->qx1, md->qy0, md->qy1, mm.lo, mm.hi, &mxy, &myy);
    double ax, ay;
    pose_reach(k, j, b, c0, c1, sn.lo, sn.hi, ias0, ias1, m0, m1, x, y, &ax, &ay);
    double x0 = mx(x.lo, dn(mxy.lo - ax)), x1 = mn(x.hi, up(mxy.hi + ax));
    double y0 = mx(y.lo, dn(myy.lo - ay)), y1 = mn(y.hi, up(myy.hi + ay));
    cl = box_clearance(x0, x1, y0, y1, w, R, scan);
    *cl_out = cl;
    return cl >= R;
}

/* the certified test of one box of lengths for the symmetric planar 3-RPR
 * (framework.certified.kernels.box_3rpr) */
static int box_3rpr(const double *lo, const double *hi, const mech_t *mc, const wp_t *w, int scan,
                    int64_t *mask_out, double *aj_out, double *cl_out) {
    const double theta = mc->fp[0], r = mc->fp[1], jmin = mc->fp[2], aspect = mc->fp[3];
    fk_t f = fk_box(lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
    *mask_out = 0;
    *aj_out = -INFINITY;
    *cl_out = -INFINITY;
    if (f.d1 < 0.0) return 0;
    box_t b;
    memset(&b, 0, sizeof b);
    b.theta = theta;
    b.r = r;
    b.jmin = jmin;
    b.K2 = 2.0 * 12.0 * 0x1.bb67ae8584caap+0 * theta * r; /* 0x1.bb...p+0 = sqrt(3) */
    b.qx0 = f.qx0, b.qx1 = f.qx1, b.qy0 = f.qy0, b.qy1 = f.qy1, b.rho0 = f.rho0, b.rho1 = f.rho1;
    const double th2r2 = theta * theta + r * r, tr2 = 2.0 * theta * r;
    const double lo_m2 = (theta - r) * (theta - r), hi_m2 = (theta + r) * (theta + r);
    int64_t in_mask = 0;
    double aj_lo = INFINITY, cl_lo = INFINITY;
    /* the centre's values, reaches and d rho / ds_i are computed on first use */
    int ready = 0, smooth = 0;
    for (int k = 0; k < 2; k++) {
        iv_t m = m2(f.S0, f.S1, f.rho0, f.rho1, k);
        double m0 = m.lo, m1 = m.hi;
        if (m1 < lo_m2 || m0 > hi_m2) continue; /* no real phi anywhere in the box */
        double c0 = dn(dn(th2r2 - m1) / tr2), c1 = up(up(th2r2 - m0) / tr2);
        int live = 0;
        for (int j = 0; j < 2; j++) {
            double sgn = k == j ? 1.0 : -1.0;
            if (sgn * aspect < 0 || mc->on[j] == 0) continue;
            if (!(c1 < mc->cmin[j] - EDGE || c0 > mc->cmax[j] + EDGE || c0 > 1.0 || c1 < -1.0)) live = 1;
        }
        if (!live) continue;
        if (!ready && f.d0 > 0.0) {
            ready = 1;
            for (int i = 0; i < 3; i++) b.ce[i] = reach(lo[i], hi[i]);
            double c[3];
            for (int i = 0; i < 3; i++) c[i] = 0.5 * (lo[i] + hi[i]);
            b.mid = fk_box(c[0], c[1], c[2], c[0], c[1], c[2]);
            /* (12 rho0 > 0: its reciprocal below is bounded) */
            smooth = b.mid.d0 > 0.0 && dn(12.0 * f.rho0) > 0.0;
            if (smooth) {
                double ir0 = dn(1.0 / up(12.0 * f.rho1)), ir1 = up(1.0 / dn(12.0 * f.rho0));
                iv_t s[3];
                for (int i = 0; i < 3; i++) s[i] = isqr(lo[i], hi[i]);
                for (int i = 0; i < 3; i++) {
                    iv_t g = drho(i, s, ir0, ir1);
                    b.gr[2 * i] = g.lo;
                    b.gr[2 * i + 1] = g.hi;
                }
            }
        }
        if (smooth) {
            /* mean-value form of cos phi = (theta^2 + r^2 - |m|^2) / (2 theta r) */
            iv_t mm = m2(b.mid.S0, b.mid.S1, b.mid.rho0, b.mid.rho1, k);
            double acc = 0.0;
            for (int i = 0; i < 3; i++) {
                iv_t g = dm2(b.gr[2 * i], b.gr[2 * i + 1], k);
                acc = up(acc + up(mag(g.lo, g.hi) * b.ce[i]));
            }
            acc = up(acc / tr2);
            c0 = mx(c0, dn(dn(dn(th2r2 - mm.hi) / tr2) - acc));
            c1 = mn(c1, up(up(up(th2r2 - mm.lo) / tr2) + acc));
            m0 = mx(m0, dn(th2r2 - up(tr2 * c1)));
            m1 = mn(m1, up(th2r2 - dn(tr2 * c0)));
        }
        for (int j = 0; j < 2; j++) {
            double sgn = k == j ? 1.0 : -1.0; /* the sign of J on this label */
            if (sgn * aspect < 0 || mc->on[j] == 0) continue;
            if (c1 < mc->cmin[j] - EDGE || c0 > mc->cmax[j] + EDGE || c0 > 1.0 || c1 < -1.0) continue;
            /* from here the label must be a pose of the robot throughout, and safe */
            int inside = smooth && m0 > lo_m2 && m1 < hi_m2 && m0 > 0.0 && c0 >= mc->cmin[j] + EDGE &&
                         c1 <= mc->cmax[j] - EDGE;
            if (!inside) return 0; /* (0, -inf, -inf) */
            double a, cl;
            int ok = label_safe(k, j, &b, c0, c1, m0, m1, w, scan, &a, &cl);
            aj_lo = mn(aj_lo, a);
            cl_lo = mn(cl_lo, cl);
            if (!ok) {
                *aj_out = aj_lo;
                *cl_out = cl_lo;
                return 0;
            }
            in_mask |= (int64_t)1 << (2 * k + j);
        }
    }
    *mask_out = in_mask;
    *aj_out = aj_lo;
    *cl_out = cl_lo;
    return in_mask != 0;
}

/* the certified test of one box of lengths for the two-rod point
 * (framework.certified.kernels.box_two_rod) */
static int box_two_rod(const double *lo, const double *hi, const mech_t *mc, const wp_t *w, int scan,
                       int64_t *mask_out, double *aj_out, double *cl_out) {
    const double d = mc->fp[0], jmin = mc->fp[2], aspect = mc->fp[3], R = w->R;
    *mask_out = 0;
    *aj_out = -INFINITY;
    *cl_out = -INFINITY;
    double P0 = dn(dn(lo[0] + lo[1]) + d), P1 = up(up(hi[0] + hi[1]) + d);
    iv_t h = IV(P0, P1);
    h = imul(h.lo, h.hi, dn(dn(P0 - hi[0]) - hi[0]), up(up(P1 - lo[0]) - lo[0]));
    h = imul(h.lo, h.hi, dn(dn(P0 - hi[1]) - hi[1]), up(up(P1 - lo[1]) - lo[1]));
    double f0 = dn(P0 - 2.0 * d), f1 = up(P1 - 2.0 * d);
    if (f0 <= 0.0 || h.lo <= 0.0) return 0; /* the rods may not meet, or meet on the pivot line */
    h = imul(h.lo, h.hi, f0, f1);
    iv_t y = isqrt(h.lo, h.hi);
    y = IV(dn(y.lo / (2.0 * d)), up(y.hi / (2.0 * d)));
    double a = dn(d * y.lo);
    *aj_out = a;
    if (a < jmin || a <= 0.0) return 0;
    iv_t s1 = isqr(lo[0], hi[0]), s2 = isqr(lo[1], hi[1]);
    double x0 = dn(dn(s1.lo - s2.hi) / (2.0 * d)), x1 = up(up(s1.hi - s2.lo) / (2.0 * d));
    if (aspect < 0) y = IV(-y.hi, -y.lo);
    double cl = INFINITY;
    if (R > 0.0) {
        cl = box_clearance(x0, x1, y.lo, y.hi, w, R, scan);
        if (cl < R) {
            *cl_out = cl;
            return 0;
        }
    }
    *mask_out = aspect > 0 ? 1 : 2;
    *cl_out = cl;
    return 1;
}

static inline int test_box(const double *lo, const double *hi, const mech_t *mc, const wp_t *w, int scan,
                           int64_t *mask, double *aj, double *cl) {
    if (mc->kind == 0) return box_3rpr(lo, hi, mc, w, scan, mask, aj, cl);
    return box_two_rod(lo, hi, mc, w, scan, mask, aj, cl);
}

#endif

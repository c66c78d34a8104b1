/* Exact Euclidean distance transform of a 2-D grid with per-axis sampling (framework/workpiece.py
 * ``distance_transform``): for every element, the distance to the nearest zero element.
 *
 * The algorithm is the separable feature transform of Maurer, Qi and Raghavan (IEEE PAMI 25,
 * 2003): a pass along axis 0 (columns) and then one along axis 1 (rows), each keeping, per line,
 * the features whose Voronoi regions meet the line and then walking that list. Every decision
 * and every floating-point operation is the one scipy.ndimage.distance_transform_edt makes, in
 * the same order, so ties are broken the same way and the distances agree bit for bit; the
 * final value is sqrt((di*s0)^2 + (dj*s1)^2) from the chosen feature's integer offsets.
 * Build flags (setup.py) forbid FMA contraction, so each product is rounded on its own. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

/* One line of ``len`` elements, ``stride`` apart, along axis ``d`` (0 or 1); the other
 * coordinate of the line is ``coor``; ``sd`` and ``so`` are the sampling along and across it.
 * fr/fc hold each element's feature (row, column); fr < 0 marks "no feature yet". ``al``,
 * ``ot`` (the features' along / across coordinates) and ``g`` are scratch of ``len``. */
static void line_ft(int32_t *fr, int32_t *fc, int64_t len, int64_t stride, int d, int64_t coor,
                    double sd, double so, int64_t *al, int64_t *ot, int64_t *g) {
    for (int64_t i = 0; i < len; i++) {
        int64_t r = fr[i * stride], c = fc[i * stride];
        al[i] = d == 0 ? r : c;
        ot[i] = d == 0 ? c : r;
    }
    int64_t l = -1;
    for (int64_t i = 0; i < len; i++) {
        if (fr[i * stride] < 0) continue;
        double fd = (double)al[i];
        double tw = (double)(ot[i] - coor) * so;
        double wR = tw * tw;
        while (l >= 1) { /* drop g[l] when its region misses the line between g[l-1] and i */
            int64_t i1 = g[l], i2 = g[l - 1];
            double f1 = (double)al[i1];
            double a = (f1 - (double)al[i2]) * sd, b = (fd - f1) * sd, c = a + b;
            double tu = (double)(ot[i2] - coor) * so, tv = (double)(ot[i1] - coor) * so;
            double uR = tu * tu, vR = tv * tv;
            if (c * vR - b * uR - a * wR - a * b * c <= 0.0) break;
            --l;
        }
        g[++l] = i;
    }
    if (l < 0) return;
    int64_t maxl = l;
    l = 0;
    for (int64_t i = 0; i < len; i++) {
        double t = (double)(al[g[l]] - i) * sd, u = (double)(ot[g[l]] - coor) * so;
        double delta1 = t * t + u * u;
        while (l < maxl) {
            t = (double)(al[g[l + 1]] - i) * sd;
            u = (double)(ot[g[l + 1]] - coor) * so;
            double delta2 = t * t + u * u;
            if (delta1 <= delta2) break;
            delta1 = delta2;
            ++l;
        }
        int64_t k = g[l];
        fr[i * stride] = (int32_t)(d == 0 ? al[k] : ot[k]);
        fc[i * stride] = (int32_t)(d == 0 ? ot[k] : al[k]);
    }
}

/* Columns per block of the pass along axis 0: a block is copied to contiguous lines first,
 * so the pass reads whole cache lines instead of one element of each. */
#define BLOCK 16

/* The pass along axis 0 for the columns j0 .. j0 + nb - 1 through the scratch ``tr``, ``tc``
 * (BLOCK x M each) and ``buf`` (3 M). */
static void column_block(int32_t *fr, int32_t *fc, int64_t M, int64_t N, int64_t j0, int64_t nb,
                         double s0, double s1, int32_t *tr, int32_t *tc, int64_t *buf) {
    for (int64_t i = 0; i < M; i++)
        for (int64_t b = 0; b < nb; b++) {
            tr[b * M + i] = fr[i * N + j0 + b];
            tc[b * M + i] = fc[i * N + j0 + b];
        }
    for (int64_t b = 0; b < nb; b++)
        line_ft(tr + b * M, tc + b * M, M, 1, 0, j0 + b, s0, s1, buf, buf + M, buf + 2 * M);
    for (int64_t i = 0; i < M; i++)
        for (int64_t b = 0; b < nb; b++) {
            fr[i * N + j0 + b] = tr[b * M + i];
            fc[i * N + j0 + b] = tc[b * M + i];
        }
}

/* The pass along ``axis`` over all its lines, ``nthreads`` at a time; -1 when out of memory. */
static int pass(int32_t *fr, int32_t *fc, int64_t M, int64_t N, int axis, double s0, double s1,
                int32_t nthreads) {
    int64_t len = axis == 0 ? M : N, tasks = axis == 0 ? (N + BLOCK - 1) / BLOCK : M;
    int failed = 0;
#pragma omp parallel num_threads(nthreads) if (nthreads > 1)
    {
        int64_t *buf = malloc((size_t)(3 * len) * sizeof(int64_t));
        int32_t *tr = axis == 0 ? malloc((size_t)(2 * BLOCK * M) * sizeof(int32_t)) : NULL;
        if (!buf || (axis == 0 && !tr)) {
#pragma omp atomic write
            failed = 1;
        }
#pragma omp for schedule(static)
        for (int64_t k = 0; k < tasks; k++) {
            if (!buf || (axis == 0 && !tr)) continue;
            if (axis == 0) {
                int64_t j0 = k * BLOCK, nb = N - j0 < BLOCK ? N - j0 : BLOCK;
                column_block(fr, fc, M, N, j0, nb, s0, s1, tr, tr + BLOCK * M, buf);
            } else {
                line_ft(fr + k * N, fc + k * N, N, 1, 1, k, s1, s0, buf, buf + len, buf + 2 * len);
            }
        }
        free(buf);
        free(tr);
    }
    return failed ? -1 : 0;
}

/* ``out`` (M x N, C order) = distance of each element of ``a`` to its nearest zero element with
 * sampling (s0, s1). Without any zero element, every element keeps the placeholder feature
 * (-1, 0), as scipy's does. Lines are independent: any ``nthreads`` gives the same array.
 * Returns 0, or -1 when out of memory. */
int32_t tp_edt(const uint8_t *a, int64_t M, int64_t N, double s0, double s1, double *out,
               int32_t nthreads) {
    int64_t n = M * N;
    int32_t *fr = malloc((size_t)n * sizeof(int32_t)), *fc = calloc((size_t)n, sizeof(int32_t));
    int rc = -1;
    if (!fr || !fc) goto done;
    for (int64_t i = 0; i < M; i++)
        for (int64_t j = 0; j < N; j++) {
            int64_t e = i * N + j;
            fr[e] = a[e] ? -1 : (int32_t)i;
            if (!a[e]) fc[e] = (int32_t)j;
        }
    if (pass(fr, fc, M, N, 0, s0, s1, nthreads) || pass(fr, fc, M, N, 1, s0, s1, nthreads)) goto done;
#pragma omp parallel for num_threads(nthreads) if (nthreads > 1) schedule(static)
    for (int64_t i = 0; i < M; i++)
        for (int64_t j = 0; j < N; j++) {
            int64_t e = i * N + j;
            double di = (double)(fr[e] - (int32_t)i) * s0, dj = (double)(fc[e] - (int32_t)j) * s1;
            out[e] = sqrt(di * di + dj * dj);
        }
    rc = 0;
done:
    free(fr), free(fc);
    return rc;
}

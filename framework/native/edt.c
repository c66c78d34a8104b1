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

/* ``out`` (M x N, C order) = distance of each element of ``a`` to its nearest zero element with
 * sampling (s0, s1). Without any zero element, every element keeps the placeholder feature
 * (-1, 0), as scipy's does. Returns 0, or -1 when out of memory. */
int32_t tp_edt(const uint8_t *a, int64_t M, int64_t N, double s0, double s1, double *out) {
    int64_t n = M * N, mx = M > N ? M : N;
    int32_t *fr = malloc((size_t)n * sizeof(int32_t)), *fc = calloc((size_t)n, sizeof(int32_t));
    int64_t *buf = malloc((size_t)(3 * mx) * sizeof(int64_t));
    if (!fr || !fc || !buf) {
        free(fr), free(fc), free(buf);
        return -1;
    }
    for (int64_t i = 0; i < M; i++)
        for (int64_t j = 0; j < N; j++) {
            int64_t e = i * N + j;
            fr[e] = a[e] ? -1 : (int32_t)i;
            if (!a[e]) fc[e] = (int32_t)j;
        }
    for (int64_t j = 0; j < N; j++) line_ft(fr + j, fc + j, M, N, 0, j, s0, s1, buf, buf + mx, buf + 2 * mx);
    for (int64_t i = 0; i < M; i++)
        line_ft(fr + i * N, fc + i * N, N, 1, 1, i, s1, s0, buf, buf + mx, buf + 2 * mx);
    for (int64_t i = 0; i < M; i++)
        for (int64_t j = 0; j < N; j++) {
            int64_t e = i * N + j;
            double di = (double)(fr[e] - (int32_t)i) * s0, dj = (double)(fc[e] - (int32_t)j) * s1;
            out[e] = sqrt(di * di + dj * dj);
        }
    free(fr), free(fc), free(buf);
    return 0;
}

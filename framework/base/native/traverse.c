/* Wavefront BFS over B (docs/method.md#the-lower-bound) and the point / segment traversal
 * against B (docs/method.md#safety): line-by-line ports of the numba kernels they replace,
 * in the same IEEE operations (setup.py: -ffp-contract=off, -fno-fast-math), so the results
 * are bit-identical. Arrays are C-contiguous; the Python wrappers are in framework/kernels.py.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

#include "intround.h"
#include <string.h>

typedef int64_t i64;


/* --- wavefront ------------------------------------------------------------------------------- */

/* The padded int32 field for tp_bfs_padded: -1 free, -2 forbidden (and the border). Row t of
 * free2 (rows x nlast) starts at row_base[t] of the padded flat array of `size` cells. Returns
 * 0, or -1 when out of memory. */
int tp_pad_state(const uint8_t *free2, i64 rows, i64 nlast, const i64 *row_base, i64 size,
                 int32_t *dist, int nthreads) {
    i64 w = nlast + 2;
    i64 nrows = size / w;
    i64 *inner = malloc(sizeof(i64) * (size_t)(nrows > 0 ? nrows : 1));
    if (!inner) return -1;
    for (i64 p = 0; p < nrows; p++) inner[p] = -1;
    for (i64 t = 0; t < rows; t++) inner[(row_base[t] - 1) / w] = t;
#pragma omp parallel for num_threads(nthreads) if (nthreads > 1) schedule(static)
    for (i64 pr = 0; pr < nrows; pr++) {
        i64 b = pr * w, t = inner[pr];
        if (t < 0) {
            for (i64 u = 0; u < w; u++) dist[b + u] = -2;
        } else {
            const uint8_t *src = free2 + t * nlast;
            dist[b] = -2;
            dist[b + w - 1] = -2;
            for (i64 u = 0; u < nlast; u++) dist[b + 1 + u] = (int32_t)src[u] - 2;
        }
    }
    free(inner);
    return 0;
}

/* Queue BFS in place on the padded field from `source`; returns the cells reached, -1 when
 * out of memory, -2 when more than nfree cells are free (a wrong nfree). */
i64 tp_bfs_padded(int32_t *dist, const i64 *offsets, i64 no, i64 source, i64 nfree) {
    if (dist[source] != -1) return 0;
    i64 cap = nfree > 1 ? nfree : 1;
    int32_t *queue = malloc(sizeof(int32_t) * (size_t)cap);
    if (!queue) return -1;
    queue[0] = (int32_t)source;
    dist[source] = 0;
    i64 head = 0, tail = 1;
    while (head < tail) {
        int32_t c = queue[head++];
        int32_t dc = dist[c] + 1;
        for (i64 t = 0; t < no; t++) {
            i64 nb = c + offsets[t];
            if (dist[nb] == -1) {
                if (tail >= cap) {
                    free(queue);
                    return -2;
                }
                dist[nb] = dc;
                queue[tail++] = (int32_t)nb;
            }
        }
    }
    free(queue);
    return tail;
}

/* The inner cells of the padded field into out (rows x nlast), -1 where unreachable. */
void tp_unpad_state(const int32_t *dist, const i64 *row_base, i64 rows, i64 nlast, int32_t *out,
                    int nthreads) {
#pragma omp parallel for num_threads(nthreads) if (nthreads > 1) schedule(static)
    for (i64 t = 0; t < rows; t++) {
        const int32_t *src = dist + row_base[t];
        int32_t *dst = out + t * nlast;
        for (i64 u = 0; u < nlast; u++) {
            int32_t v = src[u];
            dst[u] = v >= 0 ? v : -1;
        }
    }
}

/* --- segment traversal (docs/method.md#safety) ------------------------------------------------ */

static inline int cell_free(const uint8_t *fr, const i64 *shape, const i64 *strides, const i64 *cell,
                            i64 m) {
    i64 flat = 0;
    for (i64 d = 0; d < m; d++) {
        i64 c = cell[d];
        if (c < 0 || c >= shape[d]) return 0;
        flat += c * strides[d];
    }
    return fr[flat] != 0;
}

/* Cells whose closed voxel holds p: all must be allowed (conservative on faces). scratch: 3m. */
static int point_free(const uint8_t *fr, const i64 *shape, const i64 *strides, const double *p,
                      i64 m, double tol, i64 *scratch) {
    i64 *lo = scratch, *hi = scratch + m, *cell = scratch + 2 * m;
    for (i64 d = 0; d < m; d++) {
        i64 f = ifloor(p[d] + 0.5);
        lo[d] = f;
        hi[d] = f;
        /* on a face (half-integer), both neighbours touch the point */
        if (fabs(p[d] + 0.5 - (double)f) < tol) lo[d] = f - 1;
    }
    memcpy(cell, lo, sizeof(i64) * (size_t)m);
    for (;;) {
        if (!cell_free(fr, shape, strides, cell, m)) return 0;
        i64 d = 0;
        while (d < m) {
            if (cell[d] < hi[d]) {
                cell[d]++;
                break;
            }
            cell[d] = lo[d];
            d++;
        }
        if (d == m) return 1;
    }
}

/* Points pts (K, m): out[t] = 1 when safe. Returns 0, or -1 when out of memory. */
int tp_points_free(const uint8_t *fr, const i64 *shape, const i64 *strides, i64 m, const double *pts,
                   i64 K, double tol, uint8_t *out) {
    i64 *scratch = malloc(sizeof(i64) * 3 * (size_t)(m > 0 ? m : 1));
    if (!scratch) return -1;
    for (i64 t = 0; t < K; t++) out[t] = (uint8_t)point_free(fr, shape, strides, pts + t * m, m, tol, scratch);
    free(scratch);
    return 0;
}

static int cmp_double(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void sort_doubles(double *v, i64 n) {
    if (n > 32) {
        qsort(v, (size_t)n, sizeof(double), cmp_double);
        return;
    }
    for (i64 i = 1; i < n; i++) { /* insertion sort: the lists are short */
        double x = v[i];
        i64 j = i - 1;
        while (j >= 0 && v[j] > x) {
            v[j + 1] = v[j];
            j--;
        }
        v[j + 1] = x;
    }
}

/* Every cell whose open voxel the segment a -> b passes through is allowed. Crossing parameters
 * of half-integers within tol are merged. *ts / *cap: a reusable buffer. Returns 0, 1, or -1
 * when out of memory. */
static int segment_free(const uint8_t *fr, const i64 *shape, const i64 *strides, const double *a,
                        const double *b, i64 m, double tol, i64 *scratch, double **ts, i64 *cap) {
    if (!point_free(fr, shape, strides, a, m, tol, scratch) ||
        !point_free(fr, shape, strides, b, m, tol, scratch))
        return 0;
    i64 total = 0;
    for (i64 d = 0; d < m; d++) total += (i64)fabs(b[d] - a[d]) + 2;
    if (total + 2 > *cap) {
        double *nts = realloc(*ts, sizeof(double) * (size_t)(total + 2));
        if (!nts) return -1;
        *ts = nts;
        *cap = total + 2;
    }
    double *t_ = *ts;
    i64 nt = 0;
    t_[nt++] = 0.0;
    for (i64 d = 0; d < m; d++) {
        double delta = b[d] - a[d];
        if (fabs(delta) < 1e-15) continue;
        double lo = fmin(a[d], b[d]), hi = fmax(a[d], b[d]);
        for (i64 k = iceil(lo - 0.5); (double)k + 0.5 <= hi; k++) {
            double t = ((double)k + 0.5 - a[d]) / delta;
            if (t > 0.0 && t < 1.0) t_[nt++] = t;
        }
    }
    t_[nt++] = 1.0;
    sort_doubles(t_, nt);
    i64 *cell = scratch;
    double prev = t_[0], length = 0.0;
    for (i64 d = 0; d < m; d++) length = fmax(length, fabs(b[d] - a[d]));
    /* crossings closer than tol in index units along the segment are one crossing */
    double ttol = tol / fmax(length, 1e-300);
    for (i64 s = 1; s < nt; s++) {
        double t = t_[s];
        if (t - prev <= ttol) continue;
        double tm = 0.5 * (prev + t);
        for (i64 d = 0; d < m; d++) cell[d] = ifloor(a[d] + tm * (b[d] - a[d]) + 0.5);
        if (!cell_free(fr, shape, strides, cell, m)) return 0;
        prev = t;
    }
    return 1;
}

/* Segments A[t] -> B[t] (K, m): out[t] = 1 when safe. Returns 0, or -1 when out of memory. */
int tp_segments_free(const uint8_t *fr, const i64 *shape, const i64 *strides, i64 m,
                     const double *A, const double *B, i64 K, double tol, uint8_t *out) {
    i64 *scratch = malloc(sizeof(i64) * 3 * (size_t)(m > 0 ? m : 1));
    double *ts = NULL;
    i64 cap = 0;
    int rc = 0;
    if (!scratch) return -1;
    for (i64 t = 0; t < K; t++) {
        int v = segment_free(fr, shape, strides, A + t * m, B + t * m, m, tol, scratch, &ts, &cap);
        if (v < 0) {
            rc = -1;
            break;
        }
        out[t] = (uint8_t)v;
    }
    free(ts);
    free(scratch);
    return rc;
}

/* Kernels of framework/boxes.py: greedy growth of axis-aligned boxes of allowed cells, covers
 * of B by such boxes and the joins between boxes (docs/gcs.md). Arrays are flat C-order grids
 * of ``m`` dimensions (``shape``, ``strides`` in cells); a box is inclusive corners lo..hi. */
#include <stdint.h>
#include <string.h>

/* The box lo..hi (with coordinate ``d`` pinned at ``k`` unless d < 0) as runs along its last
 * free dimension: ``cur`` (scratch of m) walks the other coordinates, last fastest. */
typedef struct {
    const int64_t *strides, *lo, *hi;
    int64_t m, d, k, in, len, step;
    int64_t *cur;
} runs_t;

static runs_t runs_of(const int64_t *strides, int64_t m, const int64_t *lo, const int64_t *hi,
                      int64_t d, int64_t k, int64_t *cur) {
    runs_t r = {strides, lo, hi, m, d, k, m - 1, 1, 0, cur};
    if (r.in == d) r.in--;
    memcpy(cur, lo, (size_t)m * sizeof(int64_t));
    if (d >= 0) cur[d] = k;
    if (r.in >= 0) {
        r.len = hi[r.in] - lo[r.in] + 1;
        r.step = strides[r.in];
    }
    return r;
}

/* Offset of the current run's first cell. */
static int64_t run_start(const runs_t *r) {
    int64_t off = 0;
    for (int64_t e = 0; e < r->m; e++) off += r->cur[e] * r->strides[e];
    return off;
}

/* Move to the next run; 0 when there is none. */
static int next_run(runs_t *r) {
    for (int64_t e = r->m - 1; e >= 0; e--) {
        if (e == r->d || e == r->in) continue;
        if (++r->cur[e] <= r->hi[e]) return 1;
        r->cur[e] = r->lo[e];
    }
    return 0;
}

/* Are all cells of the box lo..hi with coordinate d fixed at k unblocked? ``cur`` is scratch
 * of m coordinates. */
static int layer_clear(const uint8_t *blocked, const int64_t *strides, int64_t m,
                       const int64_t *lo, const int64_t *hi, int64_t d, int64_t k, int64_t *cur) {
    runs_t r = runs_of(strides, m, lo, hi, d, k, cur);
    do {
        const uint8_t *p = blocked + run_start(&r);
        uint8_t any = 0;
        if (r.step == 1)
            for (int64_t i = 0; i < r.len; i++) any |= p[i];
        else
            for (int64_t i = 0; i < r.len; i++) any |= p[i * r.step];
        if (any) return 0;
    } while (next_run(&r));
    return 1;
}

/* Set every cell of lo..hi to ``value``. */
static void mark(uint8_t *arr, const int64_t *strides, int64_t m, const int64_t *lo,
                 const int64_t *hi, uint8_t value, int64_t *cur) {
    runs_t r = runs_of(strides, m, lo, hi, -1, 0, cur);
    do {
        uint8_t *p = arr + run_start(&r);
        if (r.step == 1)
            memset(p, value, (size_t)r.len);
        else
            for (int64_t i = 0; i < r.len; i++) p[i * r.step] = value;
    } while (next_run(&r));
}

/* Grow lo..hi in place, one layer per face in turn (high face, then low face, dimension by
 * dimension), while the new layer is clear. */
static void grow(const uint8_t *blocked, const int64_t *shape, const int64_t *strides, int64_t m,
                 int64_t *lo, int64_t *hi, int64_t *cur) {
    int grown = 1;
    while (grown) {
        grown = 0;
        for (int64_t d = 0; d < m; d++) {
            if (hi[d] + 1 < shape[d] &&
                layer_clear(blocked, strides, m, lo, hi, d, hi[d] + 1, cur)) {
                hi[d]++;
                grown = 1;
            }
            if (lo[d] - 1 >= 0 && layer_clear(blocked, strides, m, lo, hi, d, lo[d] - 1, cur)) {
                lo[d]--;
                grown = 1;
            }
        }
    }
}

/* The exported forms of the helpers take no scratch; m is at most 64 dimensions. */
#define TP_MAXDIM 64

int64_t tp_boxes_layer_clear(const uint8_t *blocked, const int64_t *strides, int64_t m,
                             const int64_t *lo, const int64_t *hi, int64_t d, int64_t k) {
    int64_t cur[TP_MAXDIM];
    if (m > TP_MAXDIM) return -1;
    return layer_clear(blocked, strides, m, lo, hi, d, k, cur);
}

void tp_boxes_mark(uint8_t *arr, const int64_t *strides, int64_t m, const int64_t *lo,
                   const int64_t *hi, uint8_t value) {
    int64_t cur[TP_MAXDIM];
    if (m <= TP_MAXDIM) mark(arr, strides, m, lo, hi, value, cur);
}

void tp_boxes_grow(const uint8_t *blocked, const int64_t *shape, const int64_t *strides, int64_t m,
                   int64_t *lo, int64_t *hi) {
    int64_t cur[TP_MAXDIM];
    if (m <= TP_MAXDIM) grow(blocked, shape, strides, m, lo, hi, cur);
}

/* Boxes covering every seed (``ns`` seeds of m coordinates, in order): a seed already covered
 * or forbidden is skipped, any other grows a box over ``blocked`` (a copy of ``forbidden`` the
 * caller made; with ``disjoint`` each box is added to it). ``covered`` is zeroed scratch of the
 * grid's size; ``los``/``his`` receive up to ``ns`` boxes. Returns their count. */
int64_t tp_boxes_cover(const uint8_t *forbidden, uint8_t *blocked, uint8_t *covered,
                       const int64_t *shape, const int64_t *strides, int64_t m,
                       const int64_t *seeds, int64_t ns, int64_t disjoint, int64_t *los,
                       int64_t *his) {
    int64_t cur[TP_MAXDIM];
    if (m > TP_MAXDIM) return -1;
    int64_t n = 0;
    for (int64_t s = 0; s < ns; s++) {
        const int64_t *seed = seeds + s * m;
        int64_t off = 0;
        for (int64_t e = 0; e < m; e++) off += seed[e] * strides[e];
        if (covered[off] || forbidden[off]) continue;
        int64_t *lo = los + n * m, *hi = his + n * m;
        memcpy(lo, seed, (size_t)m * sizeof(int64_t));
        memcpy(hi, seed, (size_t)m * sizeof(int64_t));
        grow(blocked, shape, strides, m, lo, hi, cur);
        mark(covered, strides, m, lo, hi, 1, cur);
        if (disjoint) mark(blocked, strides, m, lo, hi, 1, cur);
        n++;
    }
    return n;
}

/* Pairs i < j of the n boxes lo/hi whose closed regions meet in an overlap or a shared face
 * (no dimension of negative extent, at most one of zero extent), in (i, j) order. The first
 * ``cap`` pairs go to ``out`` (2 per pair); returns the total count (call again with a larger
 * buffer when it exceeds ``cap``). */
int64_t tp_boxes_joins(const int64_t *lo, const int64_t *hi, int64_t n, int64_t m, int64_t *out,
                       int64_t cap) {
    int64_t count = 0;
    for (int64_t i = 0; i < n; i++) {
        const int64_t *li = lo + i * m, *hi_i = hi + i * m;
        for (int64_t j = i + 1; j < n; j++) {
            const int64_t *lj = lo + j * m, *hj = hi + j * m;
            int64_t zero = 0, ok = 1;
            for (int64_t d = 0; d < m; d++) {
                int64_t top = hi_i[d] < hj[d] ? hi_i[d] : hj[d];
                int64_t bot = li[d] > lj[d] ? li[d] : lj[d];
                int64_t ext = top - bot + 1; /* in cells */
                if (ext < 0) {
                    ok = 0;
                    break;
                }
                zero += ext == 0;
            }
            if (ok && zero <= 1) {
                if (count < cap) {
                    out[2 * count] = i;
                    out[2 * count + 1] = j;
                }
                count++;
            }
        }
    }
    return count;
}

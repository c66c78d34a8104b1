/* Kernels of optimisers/turn_kernels.py: A* over (cell, incoming direction, run length) for
 * the turn-penalised wavefront (optimisers/turn_wavefront.py, docs/dynamics.md) and A* with a
 * per-cell step penalty for fir's clear path (optimisers/fir.py). The open list is a binary
 * min-heap of (key, state) with stale entries skipped at pop, as in the numba reference: the
 * same comparisons in the same order, so ties break identically. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>

typedef struct {
    double *keys;
    int64_t *vals;
    int64_t n, cap;
} heap_t;

static int heap_init(heap_t *h) {
    h->n = 0;
    h->cap = 1 << 14;
    h->keys = malloc((size_t)h->cap * sizeof(double));
    h->vals = malloc((size_t)h->cap * sizeof(int64_t));
    return h->keys != NULL && h->vals != NULL;
}

static void heap_free(heap_t *h) {
    free(h->keys);
    free(h->vals);
}

/* Exchange the entries a and b of the heap's arrays. */
static inline void heap_swap(double *keys, int64_t *vals, int64_t a, int64_t b) {
    double tk = keys[a];
    keys[a] = keys[b];
    keys[b] = tk;
    int64_t tv = vals[a];
    vals[a] = vals[b];
    vals[b] = tv;
}

/* Sift a new entry up; returns 0 when the heap cannot grow. */
static int heap_push(heap_t *h, double key, int64_t val) {
    if (h->n == h->cap) {
        double *k2 = realloc(h->keys, (size_t)(2 * h->cap) * sizeof(double));
        if (k2 == NULL) return 0;
        h->keys = k2;
        int64_t *v2 = realloc(h->vals, (size_t)(2 * h->cap) * sizeof(int64_t));
        if (v2 == NULL) return 0;
        h->vals = v2;
        h->cap *= 2;
    }
    double *keys = h->keys;
    int64_t *vals = h->vals, i = h->n++;
    keys[i] = key;
    vals[i] = val;
    while (i > 0) {
        int64_t p = (i - 1) >> 1;
        if (keys[p] <= keys[i]) break;
        heap_swap(keys, vals, p, i);
        i = p;
    }
    return 1;
}

/* Remove the root (the heap is not empty) into *key, *val. */
static void heap_pop(heap_t *h, double *key, int64_t *val) {
    double *keys = h->keys;
    int64_t *vals = h->vals;
    *key = keys[0];
    *val = vals[0];
    int64_t n = --h->n, i = 0;
    keys[0] = keys[n];
    vals[0] = vals[n];
    for (;;) {
        int64_t lft = 2 * i + 1, c = lft;
        if (lft >= n) break;
        if (lft + 1 < n && keys[lft + 1] < keys[lft]) c = lft + 1;
        if (keys[i] <= keys[c]) break;
        heap_swap(keys, vals, c, i);
        i = c;
    }
}

/* Neighbour band ids (-1 outside) of every band cell, (nb, nd) row-major. */
static int32_t *band_neighbours(const int32_t *band_id, const int64_t *cells, int64_t nb,
                                const int64_t *offsets, int64_t nd) {
    int32_t *nbr = malloc((size_t)(nb * nd) * sizeof(int32_t));
    if (nbr == NULL) return NULL;
    for (int64_t c = 0; c < nb; c++)
        for (int64_t d = 0; d < nd; d++) nbr[c * nd + d] = band_id[cells[c] + offsets[d]];
    return nbr;
}

/* Least-cost path from band cell ``start`` to band cell ``goal`` over states
 * ``(cell * nd + direction) * K + r`` (the docstring of optimisers/turn_kernels.turn_astar
 * gives the costs, the dominance rule and the bound ``upper``). ``parent`` (nb * nd * K
 * states) receives each state's predecessor (-1 none), ``out[0]`` the goal's cost (inf when
 * not reached), ``counts`` the pops and pushes. Returns the goal state, -1 when the goal is not
 * reached, -2 when memory runs out. */
int64_t tp_turn_astar(const int32_t *restrict band_id, const int64_t *restrict cells, int64_t nb,
                      const int64_t *restrict offsets, int64_t nd, const double *restrict hcost,
                      const double *restrict inc,
                      int64_t K, int64_t start, int64_t goal, double penalty, double upper,
                      int32_t *restrict parent, double *restrict out, int64_t *restrict counts) {
    int64_t ns = nb * nd * K, result = -1;
    int32_t *nbr = band_neighbours(band_id, cells, nb, offsets, nd);
    double *g0 = malloc((size_t)nb * sizeof(double)), *g = malloc((size_t)ns * sizeof(double));
    heap_t h;
    int ok = heap_init(&h) && nbr != NULL && g0 != NULL && g != NULL;
    out[0] = INFINITY;
    counts[0] = counts[1] = 0;
    if (!ok) goto done;
    for (int64_t c = 0; c < nb; c++) g0[c] = INFINITY;
    for (int64_t s = 0; s < ns; s++) {
        g[s] = INFINITY;
        parent[s] = -1;
    }
    for (int64_t d = 0; d < nd && ok; d++) {
        int64_t c = nbr[start * nd + d];
        if (c < 0) continue;
        int64_t s = (c * nd + d) * K;
        g[s] = inc[0];
        if (inc[0] < g0[c]) g0[c] = inc[0];
        ok = heap_push(&h, inc[0] + hcost[c], s);
    }
    counts[1] = h.n;
    while (h.n > 0 && ok) {
        double key;
        int64_t s;
        heap_pop(&h, &key, &s);
        int64_t r = s % K, cd = s / K, d = cd % nd, c = cd / nd;
        double gs = g[s];
        if (key > gs + hcost[c] || gs > g0[c] + penalty) continue; /* stale or dominated */
        counts[0]++;
        if (c == goal) {
            out[0] = gs;
            result = s;
            break;
        }
        for (int64_t d2 = 0; d2 < nd; d2++) {
            int64_t c2 = nbr[c * nd + d2], r2;
            if (c2 < 0) continue;
            double ng;
            if (d2 == d) {
                r2 = r + 1 < K ? r + 1 : K - 1;
                ng = gs + inc[r + 1];
            } else {
                r2 = 0;
                ng = gs + inc[0];
            }
            double f = ng + hcost[c2];
            if (ng > g0[c2] + penalty || f > upper) continue;
            int64_t s2 = (c2 * nd + d2) * K + r2;
            if (ng < g[s2]) {
                g[s2] = ng;
                parent[s2] = (int32_t)s;
                if (ng < g0[c2]) g0[c2] = ng;
                if (!(ok = heap_push(&h, f, s2))) break;
                counts[1]++;
            }
        }
    }
done:
    heap_free(&h);
    free(nbr);
    free(g0);
    free(g);
    return ok ? result : -2;
}

/* Least-cost path over the padded flat grid ``free`` (n cells, nd neighbour offsets), a step
 * into cell c costing 1 + penalty[c], heuristic ``hcost`` (consistent). The cells from
 * ``start`` to ``goal`` go to ``path`` (distinct cells, so at most n); returns their count, 0
 * when the goal is not reached, -2 when memory runs out. */
int64_t tp_turn_penalty_astar(const uint8_t *restrict free_flat, int64_t n,
                              const int64_t *restrict offsets, int64_t nd,
                              const double *restrict penalty, const double *restrict hcost,
                              int64_t start, int64_t goal, int64_t *restrict path) {
    double *g = malloc((size_t)n * sizeof(double));
    int64_t *parent = malloc((size_t)n * sizeof(int64_t));
    uint8_t *done = calloc((size_t)n, 1);
    heap_t h;
    int ok = heap_init(&h) && g != NULL && parent != NULL && done != NULL;
    int64_t k = 0;
    if (!ok) goto out;
    for (int64_t i = 0; i < n; i++) {
        g[i] = INFINITY;
        parent[i] = -1;
    }
    g[start] = 0.0;
    ok = heap_push(&h, hcost[start], start);
    while (h.n > 0 && ok) {
        double key;
        int64_t c;
        heap_pop(&h, &key, &c);
        if (done[c]) continue;
        done[c] = 1;
        if (c == goal) break;
        for (int64_t j = 0; j < nd && ok; j++) {
            int64_t c2 = c + offsets[j];
            if (!free_flat[c2] || done[c2]) continue;
            double ng = g[c] + 1.0 + penalty[c2];
            if (ng < g[c2]) {
                g[c2] = ng;
                parent[c2] = c;
                ok = heap_push(&h, ng + hcost[c2], c2);
            }
        }
    }
    if (ok && done[goal]) {
        for (int64_t c = goal; c >= 0; c = parent[c]) k++;
        int64_t i = k;
        for (int64_t c = goal; c >= 0; c = parent[c]) path[--i] = c;
    }
out:
    heap_free(&h);
    free(g);
    free(parent);
    free(done);
    return ok ? k : -2;
}

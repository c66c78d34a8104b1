/* Kernels of framework/paths.py: a breadth-first wavefront stopped at its target and the
 * random steepest descent of its distance field (the seeders' repair operator ``connect``).
 * Grids are flat and padded by one forbidden cell on every side, so no bounds checks. */
#include <stdint.h>

/* Breadth-first distance from ``source`` over the padded flat mask ``free`` (``n`` cells,
 * ``no`` neighbour offsets), written to ``dist`` (-1 = unlabelled) and stopped as soon as
 * ``target`` is labelled. ``queue`` is scratch of ``n`` cells (each enters it once). While
 * searching, forbidden cells hold -2 so that one load tests a neighbour. */
void tp_paths_bfs_until(const uint8_t *restrict free, int64_t n, const int64_t *restrict offsets,
                        int64_t no, int64_t source, int64_t target, int32_t *restrict dist,
                        int64_t *restrict queue) {
    for (int64_t i = 0; i < n; i++) dist[i] = free[i] ? -1 : -2;
    dist[source] = 0;
    int64_t head = 0, tail = 1;
    queue[0] = source;
    while (head < tail && source != target) {
        int64_t c = queue[head++];
        int32_t dc = dist[c] + 1;
        for (int64_t k = 0; k < no; k++) {
            int64_t nb = c + offsets[k];
            if (dist[nb] == -1) {
                dist[nb] = dc;
                if (nb == target) goto done;
                queue[tail++] = nb;
            }
        }
    }
done:
    for (int64_t i = 0; i < n; i++) dist[i] = dist[i] == -2 ? -1 : dist[i];
}

/* Steepest descent of ``dist`` from ``start`` into ``path`` (``dist[start] + 1`` cells):
 * step k takes candidate ``floor(u[k - 1] nc)`` (at most nc - 1) among the ``nc`` neighbours
 * one layer closer, in offset order. Returns 0, or -1 when a cell has no such neighbour
 * (``dist`` is not a distance field). */
int64_t tp_paths_descend(const int32_t *restrict dist, const int64_t *restrict offsets, int64_t no,
                         int64_t start, const double *restrict u, int64_t *restrict path) {
    int64_t d = dist[start], cur = start;
    path[0] = start;
    for (int64_t k = 1; k <= d; k++) {
        int64_t nc = 0;
        for (int64_t j = 0; j < no; j++) nc += dist[cur + offsets[j]] == d - k;
        if (nc == 0) return -1;
        int64_t pick = (int64_t)(u[k - 1] * (double)nc);
        if (pick > nc - 1) pick = nc - 1;
        for (int64_t j = 0; j < no; j++) {
            int64_t nb = cur + offsets[j];
            if (dist[nb] == d - k && pick-- == 0) {
                cur = nb;
                break;
            }
        }
        path[k] = cur;
    }
    return 0;
}

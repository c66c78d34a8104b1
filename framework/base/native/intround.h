/* Integer floor and ceiling of a double without a libm call (baseline x86-64 has no roundsd):
 * the same integers for every x, including the x86 "indefinite" INT64_MIN for NaN and
 * out-of-range values that the numba kernels also produced (docs/native.md). */
#ifndef TP_INTROUND_H
#define TP_INTROUND_H
#include <stdint.h>

static inline int64_t ifloor(double x) {
    int64_t f = (int64_t)x;
    return (f != INT64_MIN && (double)f > x) ? f - 1 : f;
}
static inline int64_t iceil(double x) {
    int64_t c = (int64_t)x;
    return (c != INT64_MIN && (double)c < x) ? c + 1 : c;
}
#endif

/* CSV text of a table of doubles, byte for byte what Python's "%.12g" (and pandas'
 * to_csv(float_format="%.12g")) writes; integer columns as "%d", NaN as an empty field
 * (framework/motion/trajectory.py format_table; docs/native.md).
 *
 * The fast path: for 1e-4 <= |x| < 1e12 (where %.12g writes no exponent), scale |x| by an
 * exact power of ten into [1e11, 1e12) (one rounding, at most half an ulp: < 1.3e-4) and round
 * to the 12 significant digits. When the scaled value lies within 1e-3 of a rounding tie, or
 * x is outside that range, the value goes to snprintf, which rounds the exact binary value
 * correctly: so the text never differs from "%.12g". */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

static const double POW10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                               1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};

/* "%.12g" of a finite nonzero x with 1e-4 <= |x| < 1e12, or -1 when the fast path cannot
 * decide the rounding; returns the bytes written to out (at most 20). */
static int g12_fast(double x, char *out) {
    double a = fabs(x);
    if (!(a >= 1e-4 && a < 1e12)) return -1;
    int e = 11; /* the decimal exponent: 10^e <= a < 10^(e+1) */
    while (e > 0 && a < POW10[e]) --e;
    if (e == 0 && a < 1.0) {
        e = -1;
        while (e > -4 && a * POW10[-e] < 1.0) --e; /* a wrong e is caught below */
    }
    double m = a * POW10[11 - e]; /* 11 - e in [0, 15]: an exact power of ten */
    if (m < 1e11 || m >= 1e12) return -1; /* a product rounded across a power of ten */
    double r = floor(m);
    double frac = m - r;
    if (fabs(frac - 0.5) < 1e-3) return -1; /* near a tie: let snprintf round it exactly */
    int64_t d = (int64_t)r + (frac > 0.5);
    if (d >= 1000000000000LL) { /* rounded up to the next power of ten */
        if (e == 11) return -1;
        d /= 10;
        e += 1;
    }
    char dig[12];
    for (int i = 11; i >= 0; --i) {
        dig[i] = (char)('0' + d % 10);
        d /= 10;
    }
    int last = 11; /* the last significant digit after stripping trailing zeros */
    while (last > 0 && dig[last] == '0') --last;
    int n = 0;
    if (x < 0) out[n++] = '-';
    if (e >= 0) {
        for (int i = 0; i <= e; ++i) out[n++] = dig[i];
        if (last > e) {
            out[n++] = '.';
            for (int i = e + 1; i <= last; ++i) out[n++] = dig[i];
        }
    } else {
        out[n++] = '0';
        out[n++] = '.';
        for (int i = 0; i < -e - 1; ++i) out[n++] = '0';
        for (int i = 0; i <= last; ++i) out[n++] = dig[i];
    }
    return n;
}

/* One field: the bytes written to out (at most 32). */
static int field(double x, int is_int, char *out) {
    if (isnan(x)) return 0;
    if (is_int) return snprintf(out, 32, "%lld", (long long)x);
    if (x == 0.0) {
        if (!signbit(x)) {
            out[0] = '0';
            return 1;
        }
        out[0] = '-';
        out[1] = '0';
        return 2;
    }
    if (isfinite(x)) {
        int n = g12_fast(x, out);
        if (n >= 0) return n;
    }
    return snprintf(out, 32, "%.12g", x);
}

/* The rows of a row-major (rows x cols) table into out (capacity cap bytes): fields joined by
 * ',', each row ended by '\n'. Returns the bytes written, or -1 when cap is too small (cap of
 * rows * cols * 33 always suffices). */
int64_t tp_format_csv(const double *data, int64_t rows, int64_t cols, const int32_t *is_int, char *out,
                      int64_t cap) {
    int64_t n = 0;
    for (int64_t i = 0; i < rows; ++i) {
        for (int64_t j = 0; j < cols; ++j) {
            if (n + 34 > cap) return -1;
            n += field(data[i * cols + j], is_int[j], out + n);
            out[n++] = j + 1 < cols ? ',' : '\n';
        }
    }
    return n;
}

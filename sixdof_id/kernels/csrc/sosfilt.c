/* The recursion of a cascade of second-order IIR sections (direct form II transposed),
 * as scipy.signal.sosfilt computes it, over the columns of a sample-major array: the
 * native half of kernels/filters.py's zero-phase Butterworth filter (issue 17). */
#include <stdlib.h>

#include "native.h"

int sx_sosfilt(int64_t n, int64_t m, int64_t nsec, const double *sos, const double *x,
               double *zi, double *y)
{
    /* columns in blocks of up to 64, so that each sample row is read once per block */
    for (int64_t c0 = 0; c0 < m; c0 += 64) {
        const int64_t c1 = c0 + 64 < m ? c0 + 64 : m;
        for (int64_t i = 0; i < n; i++) {
            for (int64_t c = c0; c < c1; c++) {
                double cur = x[i * m + c];
                double *z = zi + c * nsec * 2;
                for (int64_t s = 0; s < nsec; s++) {
                    const double *q = sos + 6 * s;
                    const double nxt = q[0] * cur + z[2 * s];
                    z[2 * s] = q[1] * cur - q[4] * nxt + z[2 * s + 1];
                    z[2 * s + 1] = q[2] * cur - q[5] * nxt;
                    cur = nxt;
                }
                y[i * m + c] = cur;
            }
        }
    }
    return 0;
}

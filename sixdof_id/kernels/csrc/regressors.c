/* The per-body regressors of SPEC §6 and their normal statistics, in C (the native
 * backend): kernels/compiled.py's _regressors_samples and _stats_blocks over
 * body.regression_rows, with the same operations in the same order. */
#include <stdlib.h>
#include <string.h>

#include "body.h"
#include "native.h"

/* body.wrench_balance + body.regression_rows of body b at sample i: x, y, t (3), W (9);
 * A (9) receives A(Λ_b) */
static void regression_rows(int64_t i, int64_t b, int64_t nb, const double *hv,
                            const double *g, const int64_t *kid_ptr, const int64_t *kid,
                            const double *L, const double *Wm, const double *Dm,
                            const double *ACC, const double *FRC, const double *MOM,
                            double *A, double *x, double *y, double *t, double *W)
{
    const int64_t ib = i * nb + b;
    double w[3], d[3];
    body_kinematics(L + 4 * ib, Wm + 3 * ib, Dm + 3 * ib, A, w, d);
    const double *acc = ACC + 3 * ib, *F = FRC + 3 * ib, *M = MOM + 3 * ib;
    for (int k = 0; k < 3; k++) {
        x[k] = acc[k] - g[k];
        y[k] = F[k];
    }
    double cb[3], cf[3], tw[3];
    matvec(A, hv + (b * 6 + 1) * 3, cb);
    cross3(cb, F, cf);
    for (int k = 0; k < 3; k++)
        tw[k] = M[k] + cf[k];
    for (int64_t q = kid_ptr[b]; q < kid_ptr[b + 1]; q++) {
        const int64_t kk = kid[q];
        const double *Fk = FRC + 3 * (i * nb + kk), *Mk = MOM + 3 * (i * nb + kk);
        double ck[3], cfk[3];
        matvec(A, hv + (kk * 6 + 2) * 3, ck);
        cross3(ck, Fk, cfk);
        for (int k = 0; k < 3; k++) {
            y[k] = y[k] - Fk[k];
            tw[k] = tw[k] - (Mk[k] + cfk[k]);
        }
    }
    matTvec(A, tw, t);
    euler_regressor(w, d, W);
}

/* samples per block of sx_regressors_samples: the block's inputs stay in cache across
 * the bodies while one body's 18 output rows are written at a time */
#define REGRESSOR_BLOCK 512

int sx_regressors_samples(int64_t i0, int64_t i1, int64_t n, int64_t nb, const double *hv,
                          const double *g, const int64_t *kid_ptr, const int64_t *kid,
                          const double *L, const double *Wm, const double *Dm,
                          const double *ACC, const double *FRC, const double *MOM, double *x,
                          double *y, double *W, double *t)
{
    double A[9], xv[3], yv[3], tv[3], Wv[9];
    for (int64_t k0 = i0; k0 < i1; k0 += REGRESSOR_BLOCK) {
        const int64_t k1 = k0 + REGRESSOR_BLOCK < i1 ? k0 + REGRESSOR_BLOCK : i1;
        for (int64_t b = 0; b < nb; b++) {
            for (int64_t i = k0; i < k1; i++) {
                regression_rows(i, b, nb, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM, A,
                                xv, yv, tv, Wv);
                for (int r = 0; r < 3; r++) {
                    x[(b * 3 + r) * n + i] = xv[r];
                    y[(b * 3 + r) * n + i] = yv[r];
                    t[(b * 3 + r) * n + i] = tv[r];
                    for (int k = 0; k < 3; k++)
                        W[((b * 3 + r) * 3 + k) * n + i] = Wv[3 * r + k];
                }
            }
        }
    }
    return 0;
}

/* per body: x·x, x·y, y·y per direction (9), WᵀW (9, row-major), Wᵀt (3), tᵀt (1) */
#define N_STATS 22

int sx_stats_blocks(int64_t k0, int64_t k1, int64_t n, int64_t nb, int64_t block,
                    const double *hv, const double *g, const int64_t *kid_ptr,
                    const int64_t *kid, const double *L, const double *Wm, const double *Dm,
                    const double *ACC, const double *FRC, const double *MOM, double *part)
{
    double A[9], xv[3], yv[3], tv[3], Wv[9], acc[N_STATS];
    for (int64_t k = k0; k < k1; k++) {
        const int64_t i0 = k * block;
        const int64_t i1 = i0 + block < n ? i0 + block : n;
        for (int64_t b = 0; b < nb; b++) {
            memset(acc, 0, sizeof acc);
            for (int64_t i = i0; i < i1; i++) {
                regression_rows(i, b, nb, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM, A,
                                xv, yv, tv, Wv);
                for (int r = 0; r < 3; r++) {
                    acc[r] += xv[r] * xv[r];
                    acc[3 + r] += xv[r] * yv[r];
                    acc[6 + r] += yv[r] * yv[r];
                }
                for (int a = 0; a < 3; a++) {
                    for (int c = 0; c < 3; c++)
                        acc[9 + 3 * a + c] +=
                            (Wv[a] * Wv[c] + Wv[3 + a] * Wv[3 + c]) + Wv[6 + a] * Wv[6 + c];
                    acc[18 + a] += (Wv[a] * tv[0] + Wv[3 + a] * tv[1]) + Wv[6 + a] * tv[2];
                }
                acc[21] += (tv[0] * tv[0] + tv[1] * tv[1]) + tv[2] * tv[2];
            }
            memcpy(part + (k * nb + b) * N_STATS, acc, sizeof acc);
        }
    }
    return 0;
}

/* The joint-torque regressor of a kinematic tree, one sample at a time (the native form
 * of models/joint_tree.py's torque_regressor: _kinematics_cm, then _regressor_block).
 *
 * The same operations in the same order as the numpy form, sample by sample, so the two
 * agree to rounding (tests/test_native.py).  Per link j (tree order, parent[j] < j):
 * C0, C1 = C0·ã, C2 = C0·ã² (3×3 row-major), t the joint origin in the parent, ca = C0·a,
 * a the joint axis; revolute[j] 1 or 0 (prismatic).  Pairs (K[p], I[p]): joint K and a
 * link I of its subtree.  q, qd, qdd (n, nl) sample-major; out (n, nl, 10 nl), its
 * entries outside the pairs set to 0.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "body.h"
#include "native.h"

int sx_torque_regressor(int64_t i0, int64_t i1, int64_t nl, const int64_t *parent,
                        const int64_t *revolute, const double *axis, const double *C0,
                        const double *C1, const double *C2, const double *trans,
                        const double *ca, const double *minus_g, int64_t npairs,
                        const int64_t *K, const int64_t *I, const double *q,
                        const double *qd, const double *qdd, double *out)
{
    /* per link: R (9), o, w, wd, acc, u (3 each) */
    double *kin = malloc(sizeof(double) * 24 * (size_t)(nl > 0 ? nl : 1));
    if (kin == NULL)
        return -1;
    const int64_t p_row = 10 * nl;
    for (int64_t s = i0; s < i1; s++) {
        for (int64_t j = 0; j < nl; j++) {
            double *R = kin + 24 * j, *o = R + 9, *w = R + 12, *wd = R + 15, *acc = R + 18,
                   *u = R + 21;
            const double *a = axis + 3 * j, *c0 = C0 + 9 * j;
            const double qj = q[s * nl + j], qdj = qd[s * nl + j], qddj = qdd[s * nl + j];
            double Rpj[9], r[3];
            if (revolute[j]) {
                const double sn = sin(qj), cs = 1.0 - cos(qj);
                const double *c1 = C1 + 9 * j, *c2 = C2 + 9 * j;
                for (int e = 0; e < 9; e++)
                    Rpj[e] = (c0[e] + c1[e] * sn) + c2[e] * cs;
                for (int e = 0; e < 3; e++)
                    r[e] = trans[3 * j + e];
            } else {
                memcpy(Rpj, c0, sizeof Rpj);
                for (int e = 0; e < 3; e++)
                    r[e] = trans[3 * j + e] + ca[3 * j + e] * qj;
            }
            double w_in[3], wd_in[3], a_in[3];
            const int64_t p = parent[j];
            if (p < 0) {
                matTvec(Rpj, minus_g, a_in);
                for (int e = 0; e < 3; e++)
                    w_in[e] = wd_in[e] = 0.0;
                memcpy(R, Rpj, sizeof Rpj);
                memcpy(o, r, sizeof r);
            } else {
                const double *Rp = kin + 24 * p, *op = Rp + 9, *wp = Rp + 12, *wdp = Rp + 15,
                             *accp = Rp + 18;
                double x1[3], x2[3], x3[3], a_o[3];
                cross3(wdp, r, x1);
                cross3(wp, r, x2);
                cross3(wp, x2, x3);
                for (int e = 0; e < 3; e++)
                    a_o[e] = (accp[e] + x1[e]) + x3[e];
                matTvec(Rpj, wp, w_in);
                matTvec(Rpj, wdp, wd_in);
                matTvec(Rpj, a_o, a_in);
                for (int e = 0; e < 3; e++)
                    for (int b = 0; b < 3; b++)
                        R[3 * e + b] = (Rp[3 * e] * Rpj[b] + Rp[3 * e + 1] * Rpj[3 + b]) +
                                       Rp[3 * e + 2] * Rpj[6 + b];
                for (int e = 0; e < 3; e++)
                    o[e] = op[e] + ((Rp[3 * e] * r[0] + Rp[3 * e + 1] * r[1]) +
                                    Rp[3 * e + 2] * r[2]);
            }
            double av[3] = {a[0] * qdj, a[1] * qdj, a[2] * qdj}, x[3];
            cross3(w_in, av, x);
            if (revolute[j]) {
                for (int e = 0; e < 3; e++) {
                    w[e] = w_in[e] + av[e];
                    wd[e] = (wd_in[e] + a[e] * qddj) + x[e];
                    acc[e] = a_in[e];
                }
            } else {
                for (int e = 0; e < 3; e++) {
                    w[e] = w_in[e];
                    wd[e] = wd_in[e];
                    acc[e] = (a_in[e] + a[e] * qddj) + 2.0 * x[e];
                }
            }
            for (int e = 0; e < 3; e++)
                u[e] = (R[3 * e] * a[0] + R[3 * e + 1] * a[1]) + R[3 * e + 2] * a[2];
        }
        double *row = out + s * nl * p_row;
        memset(row, 0, sizeof(double) * (size_t)(nl * p_row));
        for (int64_t pp = 0; pp < npairs; pp++) {
            const int64_t k = K[pp], i = I[pp];
            const double *Ri = kin + 24 * i, *oi = Ri + 9, *wi = Ri + 12, *wdi = Ri + 15,
                         *ai = Ri + 18;
            const double *ok = kin + 24 * k + 9, *uk = kin + 24 * k + 21;
            const int pris = !revolute[k];
            double lever[3], lf[3], ln[3], d[3];
            for (int e = 0; e < 3; e++)
                d[e] = ok[e] - oi[e];
            if (pris)
                memcpy(lever, uk, sizeof lever);
            else
                cross3(d, uk, lever);
            matTvec(Ri, lever, lf);
            matTvec(Ri, uk, ln);
            if (pris)
                ln[0] = ln[1] = ln[2] = 0.0;
            double *o10 = row + k * p_row + 10 * i;
            o10[0] = (lf[0] * ai[0] + lf[1] * ai[1]) + lf[2] * ai[2];
            double c1[3], c2[3], c3[3], c4[3], v[3];
            cross3(lf, wdi, c1);
            cross3(wi, lf, c2);
            cross3(wi, c2, c3);
            cross3(ai, ln, c4);
            for (int e = 0; e < 3; e++)
                o10[1 + e] = (c1[e] + c3[e]) + c4[e];
            cross3(ln, wi, v);
            static const int XY[6][2] = {{0, 0}, {0, 1}, {1, 1}, {0, 2}, {1, 2}, {2, 2}};
            for (int c = 0; c < 6; c++) {
                const int xx = XY[c][0], yy = XY[c][1];
                double t = ln[xx] * wdi[yy] + v[xx] * wi[yy];
                if (xx != yy)
                    t = t + (ln[yy] * wdi[xx] + v[yy] * wi[xx]);
                o10[4 + c] = t;
            }
        }
    }
    free(kin);
    return 0;
}

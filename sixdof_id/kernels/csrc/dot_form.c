/* The dot-form per-sample kernel of sixdof_id/kernels/dot_form.py, in C (the native
 * backend, issue 17): sx_dot_samples is dot_form.dot_samples and sx_data_rows_samples is
 * dot_form.data_rows_samples, over samples i0:i1 of the measured arrays.
 *
 * Every function here is the Python function of the same name, with the same operations
 * in the same order and association (Python's a + b + c is (a + b) + c, as in C), so that
 * the results agree with the numpy backend to the last bit wherever the numpy backend's
 * folding of exact zeros of the robot constants (kernels.ops) changes nothing but the sign
 * of a zero; the extension is built with -ffp-contract=off and without -ffast-math.
 * numpy's minimum/maximum propagate NaN (np_minimum/np_maximum of body.h).
 *
 * Layouts (native.h): parent (nh) int64, parent[j] < j, -1 the ground; in this robot model
 * body j's inner hinge is hinge j (nh == nb).  hv[(j*6 + r)*3 + k], rows r = s_c, C_cj,
 * C_pj, f, h, s_p (body frames; the ground's in world); hs[j*2 + 0/1] = |C_cj|², |C_pj|²;
 * m (nb) kg; J (nb, 3) kg·m²; g (3) m/s².  Inputs sample-major and C-contiguous:
 * L[(i*nb + b)*4 + k] unit Λ (scalar first), Wm, Dm, ACC, MOM[(i*nb + b)*3 + k] world ω
 * (rad/s), ω̇ (rad/s²), centroid accelerations (m/s²), measured hinge moments (N·m, about
 * O_j).  Outputs sample-major: lam[i*6*nh + 6*j + k], mom[(i*nh + j)*3 + k],
 * qdd[i*7*nb + 7*j + k] (only with want_qddot), R/S[i*6*nh + 6*j + k].
 *
 * Plain C99; no globals: the scratch (dot_form.scratch_shapes) is allocated per call, so
 * several threads may run these on disjoint sample ranges.
 */
#include <stdlib.h>

#include "body.h"
#include "native.h"

/* the work arrays of dot_form.scratch_shapes (I6, U, Ik, pw live on the stack) */
typedef struct {
    double *A;     /* (nb, 3, 3) A(Λ_b), row-major */
    double *wb;    /* (nb, 3) ω(i) */
    double *db;    /* (nb, 3) ω̇(i) */
    double *inert; /* (nb, 3) A·(W·J), world */
    double *ww;    /* (nb) |ω|² */
    double *O;     /* (nb, 3) hinge point of the inner hinge, world, about the origin */
    double *r;     /* (nb, 3) centroid */
    double *hg;    /* (nh, 3, 7) u, c_c, c_p, v_f, v_h, w1, w2 (columns) */
    double *gs;    /* (nh, 11) g11 g12 g22 idet tau ef eh cf ch pf ph */
    double *rho;   /* (nh, 5) ρ_pos (3), ρ_f, ρ_h */
    double *Fs;    /* (nb, 3) accumulators, zero between uses: Σ_k λ_k1..3 */
    double *Ss;    /* (nb, 3) */
    double *Ns;    /* (nb, 3) */
    double *Ps;    /* (nb) */
    double *S6;    /* (nb, 6, 6) upper triangle */
    double *pA;    /* (nb, 6) */
    double *Ud;    /* (nh, 6) */
    double *coef;  /* (nh) */
    double *kap;   /* (nh, 6) */
    double *s6;    /* (nh, 6) */
    double *y;     /* (nh, 6) */
    double *sc;    /* (nh, 6) term scales of data_rows */
    double *mem;   /* the one allocation holding them all */
} work_t;

/* allocate the scratch, all zero (the accumulators must start at zero); 0 or -1 */
static int work_alloc(work_t *w, int64_t nb, int64_t nh)
{
    size_t b = (size_t)nb, h = (size_t)nh;
    size_t sizes[22] = {
        9 * b, 3 * b, 3 * b, 3 * b, b, 3 * b, 3 * b, 21 * h, 11 * h, 5 * h, 3 * b,
        3 * b, 3 * b, b, 36 * b, 6 * b, 6 * h, h, 6 * h, 6 * h, 6 * h, 6 * h,
    };
    double **ptrs[22] = {
        &w->A, &w->wb, &w->db, &w->inert, &w->ww, &w->O, &w->r, &w->hg,
        &w->gs, &w->rho, &w->Fs, &w->Ss, &w->Ns, &w->Ps, &w->S6, &w->pA,
        &w->Ud, &w->coef, &w->kap, &w->s6, &w->y, &w->sc,
    };
    size_t total = 1;
    for (int k = 0; k < 22; k++)
        total += sizes[k];
    w->mem = (double *)calloc(total, sizeof(double));
    if (w->mem == NULL)
        return -1;
    double *at = w->mem;
    for (int k = 0; k < 22; k++) {
        *ptrs[k] = at;
        at += sizes[k];
    }
    return 0;
}

/* hinge j's column col of hg (u 0, c_c 1, c_p 2, v_f 3, v_h 4, w1 5, w2 6) into v */
static inline void hg_col(const double *hg, int64_t j, int col, double *v)
{
    v[0] = hg[(j * 3 + 0) * 7 + col];
    v[1] = hg[(j * 3 + 1) * 7 + col];
    v[2] = hg[(j * 3 + 2) * 7 + col];
}

/* dot_form.body_terms: body b at this sample (l, wm, dm, acc its rows); fills A[b], wb[b],
 * db[b], ww[b]; returns its share of ‖q̈‖² */
static inline double body_terms(const double *l, const double *wm, const double *dm,
                                const double *acc, double *A, double *w, double *d,
                                double *ww)
{
    body_kinematics(l, wm, dm, A, w, d);
    double w2s = (w[0] * w[0] + w[1] * w[1]) + w[2] * w[2];
    *ww = w2s;
    double a0 = acc[0], a1 = acc[1], a2 = acc[2];
    return (((a0 * a0 + a1 * a1) + a2 * a2) + 0.25 * ((d[0] * d[0] + d[1] * d[1]) + d[2] * d[2]))
           + 0.0625 * (w2s * w2s);
}

/* dot_form.hinge_geometry: hg[j], gs[j] (all but gs[j, 4]); returns det, g11 g12 g22 out */
static inline double hinge_geometry(int64_t j, const int64_t *parent, const double *hv,
                                    const double *A, double *hg, double *gs, double *g11o,
                                    double *g12o, double *g22o)
{
    int64_t p = parent[j];
    const double *s = hv + (j * 6 + 0) * 3;
    const double *Cc = hv + (j * 6 + 1) * 3;
    const double *Cp = hv + (j * 6 + 2) * 3;
    const double *f = hv + (j * 6 + 3) * 3;
    const double *h = hv + (j * 6 + 4) * 3;
    double u[3], cc[3], cp[3], vf[3], vh[3], w1[3], w2[3];
    matvec(A + 9 * j, s, u);
    matvec(A + 9 * j, Cc, cc);
    if (p < 0) {
        for (int k = 0; k < 3; k++) {
            cp[k] = Cp[k];
            vf[k] = f[k];
            vh[k] = h[k];
        }
    } else {
        matvec(A + 9 * p, Cp, cp);
        matvec(A + 9 * p, f, vf);
        matvec(A + 9 * p, h, vh);
    }
    cross3(u, vf, w1);
    cross3(u, vh, w2);
    for (int k = 0; k < 3; k++) {
        double *row = hg + (j * 3 + k) * 7;
        row[0] = u[k];
        row[1] = cc[k];
        row[2] = cp[k];
        row[3] = vf[k];
        row[4] = vh[k];
        row[5] = w1[k];
        row[6] = w2[k];
    }
    double g11 = dot3(w1, w1), g12 = dot3(w1, w2), g22 = dot3(w2, w2);
    double det = g11 * g22 - g12 * g12;
    double ef = dot3(vf, u), eh = dot3(vh, u);
    double *gj = gs + 11 * j;
    gj[0] = g11;
    gj[1] = g12;
    gj[2] = g22;
    gj[3] = 1.0 / det;
    gj[5] = ef;
    gj[6] = eh;
    gj[7] = ef + dot3(vf, s);
    gj[8] = eh + dot3(vh, s);
    gj[9] = ef + dot3(u, f);
    gj[10] = eh + dot3(u, h);
    *g11o = g11;
    *g12o = g12;
    *g22o = g22;
    return det;
}

/* dot_form._row_terms: Σ_m |K[r, m]|·|x_m| */
static inline double row_terms(const double *K, int r, const double *x)
{
    return ((fabs(K[4 * r]) * fabs(x[0]) + fabs(K[4 * r + 1]) * fabs(x[1]))
            + fabs(K[4 * r + 2]) * fabs(x[2]))
           + fabs(K[4 * r + 3]) * fabs(x[3]);
}

/* dot_form._row_norm2: Σ_m K[r, m]² */
static inline double row_norm2(const double *K, int r)
{
    return ((K[4 * r] * K[4 * r] + K[4 * r + 1] * K[4 * r + 1]) + K[4 * r + 2] * K[4 * r + 2])
           + K[4 * r + 3] * K[4 * r + 3];
}

/* dot_form._dot_terms: Σ_m |(vᵀK)_m|·|x_m| */
static inline double dot_terms(const double *v, const double *K, const double *x)
{
    double t = 0.0;
    for (int m = 0; m < 4; m++) {
        double col[3] = {K[m], K[4 + m], K[8 + m]};
        t = t + fabs(dot3(v, col)) * fabs(x[m]);
    }
    return t;
}

/* dot_form.data_relative: (‖Φ_q·q̈ − ζ‖, that over ‖Φ_q‖_F·‖q̈‖ + ‖ζ‖) */
static inline void data_relative(double dres2, double zz2, double phi2, double qq,
                                 double *dres, double *drel)
{
    double dr = sqrt(dres2);
    *dres = dr;
    *drel = dr / positive_or_one(sqrt(phi2) * sqrt(qq) + sqrt(zz2));
}

/* dot_form.data_rows at sample i (Lm, Wm, Dm, ACC: the sample's rows, (nb, 4|3));
 * writes rho and, with term_scale, sc; returns dres2, zz2, phi2 through pointers */
static void data_rows(int64_t nh, const int64_t *parent, const double *hv, const double *hs,
                      const double *Lm, const double *Wm, const double *Dm, const double *ACC,
                      const work_t *w, int paper, int term_scale, double *dres2o,
                      double *zz2o, double *phi2o)
{
    const double *A = w->A, *wb = w->wb, *db = w->db, *ww = w->ww, *hg = w->hg, *gs = w->gs;
    double *rho = w->rho, *sc = w->sc;
    double dres2 = 0.0, zz2 = 0.0, phi2 = 0.0;
    for (int64_t j = 0; j < nh; j++) {
        int64_t p = parent[j];
        int64_t c = j;
        const double *s = hv + (j * 6 + 0) * 3;
        const double *Cc = hv + (j * 6 + 1) * 3;
        const double *Cp = hv + (j * 6 + 2) * 3;
        const double *gj = gs + 11 * j;
        double u[3], cc[3], cp[3], vf[3], vh[3];
        hg_col(hg, j, 0, u);
        hg_col(hg, j, 1, cc);
        hg_col(hg, j, 2, cp);
        hg_col(hg, j, 3, vf);
        hg_col(hg, j, 4, vh);
        const double *wc = Wm + 3 * c;
        const double *alc = Dm + 3 * c;
        const double *wbc = wb + 3 * c;
        double wwc = ww[c];
        double hwc = 0.5 * wwc;
        double gc[3], hc[3];
        point_acceleration(wc, Dm + 3 * c, ACC + 3 * c, wbc, wwc, Cc, cc, gc, hc);
        double uc = dot3(wbc, s);
        double ef = gj[5], eh = gj[6];
        double hwp, gp0, gp1, gp2, rp0, rp1, rp2, dal[3], dd, zf, zh;
        if (p >= 0) {
            hwp = 0.5 * ww[p];
            const double *wp = Wm + 3 * p;
            const double *alp = Dm + 3 * p;
            double gp[3], hp[3];
            point_acceleration(wp, alp, ACC + 3 * p, wb + 3 * p, ww[p], Cp, cp, gp, hp);
            gp0 = gp[0];
            gp1 = gp[1];
            gp2 = gp[2];
            rp0 = hp[0] - hc[0];
            rp1 = hp[1] - hc[1];
            rp2 = hp[2] - hc[2];
            double dw[3] = {wc[0] - wp[0], wc[1] - wp[1], wc[2] - wp[2]};
            dal[0] = alc[0] - alp[0];
            dal[1] = alc[1] - alp[1];
            dal[2] = alc[2] - alp[2];
            double pu = dot3(wp, u);
            double du = uc - pu;
            dd = dot3(dw, dw);
            zf = (pu * dot3(dw, vf) + dd * ef) - du * dot3(wc, vf);
            zh = (pu * dot3(dw, vh) + dd * eh) - du * dot3(wc, vh);
        } else {
            hwp = 0.0;
            gp0 = 0.0;
            gp1 = 0.0;
            gp2 = 0.0;
            rp0 = -hc[0];
            rp1 = -hc[1];
            rp2 = -hc[2];
            dal[0] = alc[0];
            dal[1] = alc[1];
            dal[2] = alc[2];
            dd = wwc;
            zf = dd * ef - uc * dot3(wc, vf);
            zh = dd * eh - uc * dot3(wc, vh);
        }
        /* ζ of the position rows */
        double z0 = (gc[0] - gp0) + (cc[0] + Cc[0]) * hwc;
        double z1 = (gc[1] - gp1) + (cc[1] + Cc[1]) * hwc;
        double z2 = (gc[2] - gp2) + (cc[2] + Cc[2]) * hwc;
        double phij = (7.0 + 16.0 * hs[2 * j]) + 8.0 * dot3(Cc, cc);
        if (p >= 0) {
            z0 = z0 - (cp[0] + Cp[0]) * hwp;
            z1 = z1 - (cp[1] + Cp[1]) * hwp;
            z2 = z2 - (cp[2] + Cp[2]) * hwp;
            phij = phij + ((3.0 + 16.0 * hs[2 * j + 1]) + 8.0 * dot3(Cp, cp));
        }
        double rf, rh, zfd, zhd;
        if (paper) {
            /* rows 4–5: [ẍ_p − ẍ_c]_{1,2}, x_p = A_p s_p, x_c = A_c s_c = u */
            const double *sp = hv + (j * 6 + 5) * 3;
            double uq[3], ux[3], Kc[12];
            vector_acceleration(wc, alc, wbc, wwc, s, u, uq, ux);
            rf = -(ux[0] + uq[0]);
            rh = -(ux[1] + uq[1]);
            zfd = uq[0] + (u[0] + s[0]) * hwc;
            zhd = uq[1] + (u[1] + s[1]) * hwc;
            rotation_partials(Lm + 4 * c, s, Kc);
            phij = phij + (row_norm2(Kc, 0) + row_norm2(Kc, 1));
            if (p >= 0) {
                double up[3], pq[3], px[3], Kp[12];
                matvec(A + 9 * p, sp, up);
                vector_acceleration(Wm + 3 * p, Dm + 3 * p, wb + 3 * p, ww[p], sp, up, pq, px);
                rf = rf + (px[0] + pq[0]);
                rh = rh + (px[1] + pq[1]);
                zfd = zfd - (pq[0] + (up[0] + sp[0]) * hwp);
                zhd = zhd - (pq[1] + (up[1] + sp[1]) * hwp);
                rotation_partials(Lm + 4 * p, sp, Kp);
                phij = phij + (row_norm2(Kp, 0) + row_norm2(Kp, 1));
            }
        } else {
            double w1[3], w2[3];
            hg_col(hg, j, 5, w1);
            hg_col(hg, j, 6, w2);
            rf = dot3(dal, w1) - zf;
            rh = dot3(dal, w2) - zh;
            double cf = gj[7], ch = gj[8];
            zfd = zf - hwc * cf;
            zhd = zh - hwc * ch;
            /* ‖vᵀ ∂(A s)/∂Λ‖² = 4|A s × v|² + 4(v·(A s + s))²  (unit Λ) */
            double g4 = 4.0 * (gj[0] + gj[2]);
            phij = phij + (g4 + 4.0 * (cf * cf + ch * ch));
            if (p >= 0) {
                double pf = gj[9], ph = gj[10];
                zfd = zfd - hwp * pf;
                zhd = zhd - hwp * ph;
                phij = phij + (g4 + 4.0 * (pf * pf + ph * ph));
            }
        }
        double *rj = rho + 5 * j;
        rj[0] = rp0;
        rj[1] = rp1;
        rj[2] = rp2;
        rj[3] = rf;
        rj[4] = rh;
        dres2 = dres2 + (((rp0 * rp0 + rp1 * rp1) + rp2 * rp2) + (rf * rf + rh * rh));
        zz2 = (zz2 + ((((z0 * z0 + z1 * z1) + z2 * z2) + zfd * zfd) + zhd * zhd)) + hwc * hwc;
        phi2 = phi2 + phij;
        if (term_scale) {
            /* Σ_m |Φ_q[r, m]|·|q̈_m| + |ζ_r| per row */
            const double *lc = Lm + 4 * c;
            double xc[4], Jc[12], Kc[12], sf, sh;
            double *scj = sc + 6 * j;
            quaternion_acceleration(lc, ww[c], db[3 * c], db[3 * c + 1], db[3 * c + 2], xc);
            rotation_partials(lc, Cc, Jc);
            rotation_partials(lc, s, Kc);
            for (int k = 0; k < 3; k++)
                scj[k] = row_terms(Jc, k, xc) + fabs(ACC[3 * c + k]);
            if (paper) {
                sf = row_terms(Kc, 0, xc);
                sh = row_terms(Kc, 1, xc);
            } else {
                sf = dot_terms(vf, Kc, xc);
                sh = dot_terms(vh, Kc, xc);
            }
            if (p >= 0) {
                const double *lp = Lm + 4 * p;
                double xp[4], Jp[12], Kp[12];
                quaternion_acceleration(lp, ww[p], db[3 * p], db[3 * p + 1], db[3 * p + 2], xp);
                rotation_partials(lp, Cp, Jp);
                for (int k = 0; k < 3; k++)
                    scj[k] = scj[k] + (row_terms(Jp, k, xp) + fabs(ACC[3 * p + k]));
                if (paper) {
                    rotation_partials(lp, hv + (j * 6 + 5) * 3, Kp);
                    sf = sf + row_terms(Kp, 0, xp);
                    sh = sh + row_terms(Kp, 1, xp);
                } else {
                    rotation_partials(lp, hv + (j * 6 + 3) * 3, Kp);
                    sf = sf + dot_terms(u, Kp, xp);
                    rotation_partials(lp, hv + (j * 6 + 4) * 3, Kp);
                    sh = sh + dot_terms(u, Kp, xp);
                }
            }
            scj[0] = scj[0] + fabs(z0);
            scj[1] = scj[1] + fabs(z1);
            scj[2] = scj[2] + fabs(z2);
            scj[3] = sf + fabs(zfd);
            scj[4] = sh + fabs(zhd);
            scj[5] = 2.0 * (((fabs(lc[0]) * fabs(xc[0]) + fabs(lc[1]) * fabs(xc[1]))
                             + fabs(lc[2]) * fabs(xc[2]))
                            + fabs(lc[3]) * fabs(xc[3]))
                     + hwc;
        }
    }
    *dres2o = dres2;
    *zz2o = zz2;
    *phi2o = phi2;
}

int sx_data_rows_samples(int64_t i0, int64_t i1, int64_t nb, int64_t nh,
                         const int64_t *parent, const double *hv, const double *hs,
                         const double *L, const double *Wm, const double *Dm,
                         const double *ACC, int32_t paper, int32_t term_scale, double *R,
                         double *S, double *fro, double *zn, double *dres, double *drel)
{
    if (i1 <= i0)
        return 0;
    work_t w;
    if (work_alloc(&w, nb, nh) != 0)
        return -1;
    for (int64_t i = i0; i < i1; i++) {
        const double *Li = L + i * nb * 4;
        const double *Wi = Wm + i * nb * 3;
        const double *Di = Dm + i * nb * 3;
        const double *Ai = ACC + i * nb * 3;
        double qq = 0.0;
        for (int64_t b = 0; b < nb; b++)
            qq = qq + body_terms(Li + 4 * b, Wi + 3 * b, Di + 3 * b, Ai + 3 * b, w.A + 9 * b,
                                 w.wb + 3 * b, w.db + 3 * b, w.ww + b);
        for (int64_t j = 0; j < nh; j++) {
            double g11, g12, g22;
            hinge_geometry(j, parent, hv, w.A, w.hg, w.gs, &g11, &g12, &g22);
        }
        double dres2, zz2, phi2;
        data_rows(nh, parent, hv, hs, Li, Wi, Di, Ai, &w, paper, term_scale, &dres2, &zz2,
                  &phi2);
        double *Ri = R + i * 6 * nh;
        for (int64_t j = 0; j < nh; j++) {
            for (int k = 0; k < 5; k++)
                Ri[6 * j + k] = w.rho[5 * j + k];
            Ri[6 * j + 5] = 0.0;
            if (term_scale)
                for (int k = 0; k < 6; k++)
                    S[i * 6 * nh + 6 * j + k] = w.sc[6 * j + k];
        }
        fro[i] = sqrt(phi2);
        zn[i] = sqrt(zz2);
        data_relative(dres2, zz2, phi2, qq, dres + i, drel + i);
    }
    free(w.mem);
    return 0;
}

int sx_dot_samples(int64_t i0, int64_t i1, int64_t nb, int64_t nh, const int64_t *parent,
                   const double *hv, const double *hs, const double *m, const double *J,
                   const double *g, const double *L, const double *Wm, const double *Dm,
                   const double *ACC, const double *MOM, double rank_rtol, double gnorm,
                   int32_t want_qddot, double *lam, double *mom, double *res, double *smin,
                   int64_t *rank_def, double *close, double *dres, double *drel,
                   double *qdd)
{
    if (i1 <= i0)
        return 0;
    work_t w;
    if (work_alloc(&w, nb, nh) != 0)
        return -1;
    double *A = w.A, *wb = w.wb, *db = w.db, *inert = w.inert, *ww = w.ww, *O = w.O;
    double *r = w.r, *hg = w.hg, *gs = w.gs, *rho = w.rho, *Fs = w.Fs, *Ss = w.Ss;
    double *Ns = w.Ns, *Ps = w.Ps, *S6 = w.S6, *pA = w.pA, *Ud = w.Ud, *coef = w.coef;
    double *kap = w.kap, *s6 = w.s6, *y = w.y;
    double I6[36], U[6], Ik[6], pw[6];

    for (int64_t i = i0; i < i1; i++) {
        const double *Li = L + i * nb * 4;
        const double *Wi = Wm + i * nb * 3;
        const double *Di = Dm + i * nb * 3;
        const double *Ai = ACC + i * nb * 3;
        const double *Mi = MOM + i * nb * 3;
        double *lami = lam + i * 6 * nh;

        /* ---- per body: world kinematics and inertial terms ---- */
        double qq = 0.0;
        for (int64_t b = 0; b < nb; b++) {
            double *wv = wb + 3 * b, *dv = db + 3 * b;
            double qb = body_terms(Li + 4 * b, Wi + 3 * b, Di + 3 * b, Ai + 3 * b, A + 9 * b,
                                   wv, dv, ww + b);
            double W[9], ib[3];
            euler_regressor(wv, dv, W);
            inertial_moment(W, J + 3 * b, ib);
            matvec(A + 9 * b, ib, inert + 3 * b);
            qq = qq + qb;
        }

        /* ---- per hinge: geometry, Gram matrix, actuator torque, rank ---- */
        double sm = INFINITY;
        int64_t rdef = 0;
        for (int64_t j = 0; j < nh; j++) {
            double g11, g12, g22;
            double det = hinge_geometry(j, parent, hv, A, hg, gs, &g11, &g12, &g22);
            double u[3];
            hg_col(hg, j, 0, u);
            gs[11 * j + 4] = dot3(Mi + 3 * j, u); /* τ_j = M_j·u_j */
            double dg = g11 - g22;
            double lmax = 0.5 * (g11 + g22) + sqrt(0.25 * (dg * dg) + g12 * g12);
            double safe = positive_or_one(lmax);
            double ratio = sqrt(np_maximum(det, 0.0) / (safe * safe));
            sm = np_minimum(sm, ratio);
            rdef = rdef + (ratio <= rank_rtol);
            rdef = rdef + (lmax <= 0);
        }

        /* ---- data residual Φ_q q̈ − ζ per hinge and the dense norms ---- */
        double dres2, zz2, phi2;
        data_rows(nh, parent, hv, hs, Li, Wi, Di, Ai, &w, 0, 0, &dres2, &zz2, &phi2);

        /* ---- positions about the world origin (root first) ---- */
        for (int64_t j = 0; j < nh; j++) {
            int64_t p = parent[j];
            for (int k = 0; k < 3; k++) {
                double o = p < 0 ? hg[(j * 3 + k) * 7 + 2] : r[3 * p + k] + hg[(j * 3 + k) * 7 + 2];
                O[3 * j + k] = o;
                r[3 * j + k] = o - hg[(j * 3 + k) * 7 + 1];
            }
        }

        /* ---- backward sweep (leaves → ground): λ, its residual, elimination ---- */
        double res2 = 0.0, bb2 = 0.0;
        for (int64_t j = nh - 1; j >= 0; j--) {
            int64_t c = j;
            int64_t p = parent[j];
            int64_t base = 6 * j;
            const double *gj = gs + 11 * j;
            double g11 = gj[0], g12 = gj[1], g22 = gj[2], idet = gj[3];
            double tau = gj[4];
            double u[3], cc[3], pv[3], qv[3];
            hg_col(hg, j, 0, u);
            hg_col(hg, j, 1, cc);
            hg_col(hg, j, 5, pv);
            hg_col(hg, j, 6, qv);
            double mc = m[c];
            /* translation rows: λ_j1..3 = m_c (a_c − g) + Σ_k λ_k1..3 */
            double ag0 = Ai[3 * c] - g[0], ag1 = Ai[3 * c + 1] - g[1], ag2 = Ai[3 * c + 2] - g[2];
            double F[3];
            F[0] = ag0 * mc + Fs[3 * c];
            F[1] = ag1 * mc + Fs[3 * c + 1];
            F[2] = ag2 * mc + Fs[3 * c + 2];
            lami[base] = F[0];
            lami[base + 1] = F[1];
            lami[base + 2] = F[2];
            /* moment rows of body c (world) */
            double tu[3] = {u[0] * tau, u[1] * tau, u[2] * tau};
            double x[3];
            cross3(cc, F, x);
            double D[3];
            for (int k = 0; k < 3; k++)
                D[k] = ((tu[k] - inert[3 * c + k]) + x[k]) - Ss[3 * c + k];
            double r1 = (pv[0] * D[0] + pv[1] * D[1]) + pv[2] * D[2];
            double r2 = (qv[0] * D[0] + qv[1] * D[1]) + qv[2] * D[2];
            double l4 = (g22 * r1 - g12 * r2) * idet;
            double l5 = (g11 * r2 - g12 * r1) * idet;
            lami[base + 3] = l4;
            lami[base + 4] = l5;
            double mv[3], mu[3], nn[3];
            for (int k = 0; k < 3; k++) {
                mv[k] = pv[k] * l4 + qv[k] * l5;
                mom[(i * nh + j) * 3 + k] = -mv[k]; /* the ideal constraint moment */
                mu[k] = mv[k] - D[k];               /* the moment residual of body c */
            }
            res2 = res2 + 4.0 * ((mu[0] * mu[0] + mu[1] * mu[1]) + mu[2] * mu[2]);
            for (int k = 0; k < 3; k++)
                nn[k] = (tu[k] - Ns[3 * c + k]) - inert[3 * c + k];
            bb2 = bb2 + ((mc * mc) * ((ag0 * ag0 + ag1 * ag1) + ag2 * ag2)
                         + 4.0 * ((nn[0] * nn[0] + nn[1] * nn[1]) + nn[2] * nn[2]));
            /* Λ-direction row: 2λ_j6 + Σ (∂Φ/∂Λ_c·Λ_c) λ = 0 */
            double cf = gj[7], ch = gj[8];
            const double *Cc = hv + (j * 6 + 1) * 3;
            double cC[3] = {cc[0] + Cc[0], cc[1] + Cc[1], cc[2] + Cc[2]};
            double l6 = dot3(cC, F) - (cf * l4 + ch * l5);
            lami[base + 5] = l6 - Ps[c];
            for (int k = 0; k < 3; k++) {
                Fs[3 * c + k] = 0.0;
                Ss[3 * c + k] = 0.0;
                Ns[3 * c + k] = 0.0;
            }
            Ps[c] = 0.0;
            if (p >= 0) {
                double e[3];
                hg_col(hg, j, 2, e);
                cross3(e, F, x);
                for (int k = 0; k < 3; k++) {
                    Ss[3 * p + k] = Ss[3 * p + k] + ((tu[k] + x[k]) - mv[k]);
                }
                for (int k = 0; k < 3; k++)
                    Ns[3 * p + k] = Ns[3 * p + k] + tu[k];
                const double *Cp = hv + (j * 6 + 2) * 3;
                double eC[3] = {e[0] + Cp[0], e[1] + Cp[1], e[2] + Cp[2]};
                Ps[p] = Ps[p] + (dot3(eC, F) + (gj[9] * l4 + gj[10] * l5));
                for (int k = 0; k < 3; k++)
                    Fs[3 * p + k] = Fs[3 * p + k] + F[k];
            }

            /* ---- closing check: articulated-body elimination of δ, leaves first ---- */
            const double *Jc = J + 3 * c;
            const double *Ac = A + 9 * c;
            double *S6c = S6 + 36 * c;
            double J0 = Jc[0], J1 = Jc[1], J2 = Jc[2];
            const double *rc = r + 3 * c;
            double hh[3] = {rc[0] * mc, rc[1] * mc, rc[2] * mc};
            double mrr = mc * ((rc[0] * rc[0] + rc[1] * rc[1]) + rc[2] * rc[2]);
            for (int a = 0; a < 3; a++) {
                double ha = hh[a];
                for (int bb = a; bb < 3; bb++) {
                    const double *Aa = Ac + 3 * a, *Ab = Ac + 3 * bb;
                    double t = ((Aa[0] * (J0 * Ab[0]) + Aa[1] * (J1 * Ab[1]))
                                + Aa[2] * (J2 * Ab[2]))
                               - ha * rc[bb];
                    if (a == bb)
                        t = t + mrr;
                    t = t + S6c[6 * a + bb];
                    I6[6 * a + bb] = t;
                    I6[6 * bb + a] = t;
                }
            }
            I6[0 * 6 + 3] = S6c[0 * 6 + 3];
            I6[0 * 6 + 4] = -hh[2] + S6c[0 * 6 + 4];
            I6[0 * 6 + 5] = hh[1] + S6c[0 * 6 + 5];
            I6[1 * 6 + 3] = hh[2] + S6c[1 * 6 + 3];
            I6[1 * 6 + 4] = S6c[1 * 6 + 4];
            I6[1 * 6 + 5] = -hh[0] + S6c[1 * 6 + 5];
            I6[2 * 6 + 3] = -hh[1] + S6c[2 * 6 + 3];
            I6[2 * 6 + 4] = hh[0] + S6c[2 * 6 + 4];
            I6[2 * 6 + 5] = S6c[2 * 6 + 5];
            for (int a = 0; a < 3; a++)
                for (int bb = 0; bb < 3; bb++)
                    I6[6 * (3 + bb) + a] = I6[6 * a + 3 + bb];
            for (int a = 3; a < 6; a++) {
                for (int bb = a; bb < 6; bb++) {
                    double t = S6c[6 * a + bb];
                    if (a == bb)
                        t = t + mc;
                    I6[6 * a + bb] = t;
                    I6[6 * bb + a] = t;
                }
            }
            for (int a = 0; a < 6; a++)
                for (int bb = a; bb < 6; bb++)
                    S6c[6 * a + bb] = 0.0;
            double *pAc = pA + 6 * c;
            pw[0] = pAc[0] + mu[0];
            pw[1] = pAc[1] + mu[1];
            pw[2] = pAc[2] + mu[2];
            pw[3] = pAc[3];
            pw[4] = pAc[4];
            pw[5] = pAc[5];
            for (int a = 0; a < 6; a++)
                pAc[a] = 0.0;
            /* the exact null direction of the rotation rows, as a twist about the origin */
            double na[3];
            cross3(pv, qv, na);
            const double *Oj = O + 3 * j;
            cross3(Oj, na, x);
            double *s6j = s6 + 6 * j, *kapj = kap + 6 * j;
            s6j[0] = na[0];
            s6j[1] = na[1];
            s6j[2] = na[2];
            s6j[3] = x[0];
            s6j[4] = x[1];
            s6j[5] = x[2];
            /* particular relative twist: Δω̇·w1 = −ρ_f, Δω̇·w2 = −ρ_h, Δv + Δω̇ × O_j = ρ_pos */
            const double *rj = rho + 5 * j;
            double rf = rj[3], rh = rj[4];
            double y1 = (g12 * rh - g22 * rf) * idet;
            double y2 = (g12 * rf - g11 * rh) * idet;
            double be[3] = {pv[0] * y1 + qv[0] * y2, pv[1] * y1 + qv[1] * y2,
                            pv[2] * y1 + qv[2] * y2};
            cross3(be, Oj, x);
            kapj[0] = be[0];
            kapj[1] = be[1];
            kapj[2] = be[2];
            kapj[3] = rj[0] - x[0];
            kapj[4] = rj[1] - x[1];
            kapj[5] = rj[2] - x[2];
            /* U = I6·s, Ik = I6·κ in one pass over I6 */
            double sU = 0.0;
            for (int a = 0; a < 6; a++) {
                double t = 0.0, tk = 0.0;
                for (int bb = 0; bb < 6; bb++) {
                    t = t + I6[6 * a + bb] * s6j[bb];
                    tk = tk + I6[6 * a + bb] * kapj[bb];
                }
                U[a] = t;
                Ik[a] = tk;
                sU = sU + s6j[a] * t;
            }
            double invD = 1.0 / sU;
            double Uk = 0.0, sp = 0.0;
            double *Udj = Ud + 6 * j;
            for (int a = 0; a < 6; a++) {
                Udj[a] = U[a] * invD;
                Uk = Uk + U[a] * kapj[a];
                sp = sp + s6j[a] * pw[a];
            }
            double cf_ = (Uk + sp) * invD;
            coef[j] = cf_;
            if (p >= 0) {
                /* the parent's share: bias and articulated inertia (upper triangle only) */
                double *pAp = pA + 6 * p, *S6p = S6 + 36 * p;
                for (int a = 0; a < 6; a++)
                    pAp[a] = pAp[a] + ((Ik[a] + pw[a]) - U[a] * cf_);
                for (int a = 0; a < 6; a++)
                    for (int bb = a; bb < 6; bb++)
                        S6p[6 * a + bb] = S6p[6 * a + bb] + (I6[6 * a + bb] - U[a] * Udj[bb]);
            }
        }

        /* ---- closing check, root first: δ and its norm ---- */
        double dq2 = 0.0;
        for (int64_t j = 0; j < nh; j++) {
            int64_t p = parent[j];
            double *yj = y + 6 * j;
            const double *kapj = kap + 6 * j, *s6j = s6 + 6 * j;
            if (p < 0) {
                double th = -coef[j];
                for (int a = 0; a < 6; a++)
                    yj[a] = kapj[a] + s6j[a] * th;
            } else {
                const double *yp = y + 6 * p;
                double t = 0.0;
                for (int a = 0; a < 6; a++)
                    t = t + Ud[6 * j + a] * yp[a];
                double th = -coef[j] - t;
                for (int a = 0; a < 6; a++)
                    yj[a] = (yp[a] + kapj[a]) + s6j[a] * th;
            }
            double e[3] = {yj[0], yj[1], yj[2]}, x[3];
            cross3(e, r + 3 * j, x);
            double da0 = yj[3] + x[0], da1 = yj[4] + x[1], da2 = yj[5] + x[2];
            dq2 = dq2 + (((da0 * da0 + da1 * da1) + da2 * da2) + 0.25 * dot3(e, e));
            if (want_qddot) {
                double *q = qdd + i * 7 * nb + 7 * j;
                q[0] = Ai[3 * j] + da0;
                q[1] = Ai[3 * j + 1] + da1;
                q[2] = Ai[3 * j + 2] + da2;
                /* Λ̈ + ½Gᵀ·Aᵀδω̇ = ½Gᵀ(ω̇(i) + Aᵀδω̇) − ¼|ω|²Λ */
                double t[3];
                matTvec(A + 9 * j, e, t);
                quaternion_acceleration(Li + 4 * j, ww[j], db[3 * j] + t[0], db[3 * j + 1] + t[1],
                                        db[3 * j + 2] + t[2], q + 3);
            }
        }

        /* ---- finalize ---- */
        res[i] = sqrt(res2) / positive_or_one(sqrt(bb2));
        smin[i] = sm;
        rank_def[i] = rdef;
        data_relative(dres2, zz2, phi2, qq, dres + i, drel + i);
        close[i] = sqrt(dq2) / np_maximum(sqrt(qq), gnorm);
    }
    free(w.mem);
    return 0;
}

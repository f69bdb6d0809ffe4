/* The per-body kernels of sixdof_id/kernels/body.py, in C (the native backend, issue 17).
 *
 * Each function is the Python function of the same name, with the same operations in the
 * same order, so that the native backend agrees with the numpy backend to the last bit
 * wherever no fused multiply-add is formed (the extension is built with
 * -ffp-contract=off).  Vectors are double[3]; a rotation A(Λ) is double[9], row-major
 * (world from body).  Data arrays are sample-major and C-contiguous: X[(i*nb + b)*k + c].
 */
#ifndef SIXDOF_ID_BODY_H
#define SIXDOF_ID_BODY_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

/* a·b of two 3-vectors: (a0 b0 + a1 b1) + a2 b2 (ops.dot3) */
static inline double dot3(const double *a, const double *b)
{
    return (a[0] * b[0] + a[1] * b[1]) + a[2] * b[2];
}

/* out = a × b (ops.cross3); out may not alias a or b */
static inline void cross3(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* out = A·x, A 9 entries row-major (ops.matvec) */
static inline void matvec(const double *A, const double *x, double *out)
{
    out[0] = (A[0] * x[0] + A[1] * x[1]) + A[2] * x[2];
    out[1] = (A[3] * x[0] + A[4] * x[1]) + A[5] * x[2];
    out[2] = (A[6] * x[0] + A[7] * x[1]) + A[8] * x[2];
}

/* out = Aᵀ·x (ops.matTvec) */
static inline void matTvec(const double *A, const double *x, double *out)
{
    out[0] = (A[0] * x[0] + A[3] * x[1]) + A[6] * x[2];
    out[1] = (A[1] * x[0] + A[4] * x[1]) + A[7] * x[2];
    out[2] = (A[2] * x[0] + A[5] * x[1]) + A[8] * x[2];
}

/* numpy's minimum: NaN if either is NaN */
static inline double np_minimum(double a, double b)
{
    if (isnan(a) || isnan(b))
        return a + b;
    return a < b ? a : b;
}

static inline double np_maximum(double a, double b)
{
    if (isnan(a) || isnan(b))
        return a + b;
    return a > b ? a : b;
}

/* ops.positive_or_one: x where x > 0, else 1 */
static inline double positive_or_one(double x)
{
    return x > 0 ? x : 1.0;
}

/* A(Λ) of Eq. (24) (body.rotation), Λ = (l0, l1, l2, l3) scalar first */
static inline void rotation(double l0, double l1, double l2, double l3, double *A)
{
    double t0 = 2.0 * l0, t1 = 2.0 * l1, t2 = 2.0 * l2;
    double s0 = t0 * l0 - 1.0;
    double p01 = t1 * l2, q01 = t0 * l3;
    double p02 = t1 * l3, q02 = t0 * l2;
    double p12 = t2 * l3, q12 = t0 * l1;
    A[0] = s0 + t1 * l1;
    A[1] = p01 - q01;
    A[2] = p02 + q02;
    A[3] = p01 + q01;
    A[4] = s0 + t2 * l2;
    A[5] = p12 - q12;
    A[6] = p02 - q02;
    A[7] = p12 + q12;
    A[8] = s0 + 2.0 * l3 * l3;
}

/* Gᵀ(Λ)·w of Eq. (14), 4 entries (body.gt_times) */
static inline void gt_times(const double *l, double w0, double w1, double w2, double *out)
{
    out[0] = (-l[1] * w0 - l[2] * w1) - l[3] * w2;
    out[1] = (l[0] * w0 - l[3] * w1) + l[2] * w2;
    out[2] = (l[3] * w0 + l[0] * w1) - l[1] * w2;
    out[3] = (l[1] * w1 - l[2] * w0) + l[0] * w2;
}

/* A(Λ_b) into A (9), ω(i) = Aᵀω into w, ω̇(i) = Aᵀω̇ into d (body.body_kinematics);
 * l, wm, dm: this sample's Λ_b (4), world ω_b, ω̇_b (3) */
static inline void body_kinematics(const double *l, const double *wm, const double *dm,
                                   double *A, double *w, double *d)
{
    rotation(l[0], l[1], l[2], l[3], A);
    matTvec(A, wm, w);
    matTvec(A, dm, d);
}

/* Λ̈ = ½Gᵀ(Λ)ω̇(i) − ¼|ω|²Λ (body.quaternion_acceleration); ww = |ω|², d = ω̇(i) */
static inline void quaternion_acceleration(const double *l, double ww, double d0, double d1,
                                           double d2, double *out)
{
    double gg[4];
    gt_times(l, d0, d1, d2, gg);
    double q = 0.25 * ww;
    out[0] = 0.5 * gg[0] - q * l[0];
    out[1] = 0.5 * gg[1] - q * l[1];
    out[2] = 0.5 * gg[2] - q * l[2];
    out[3] = 0.5 * gg[3] - q * l[3];
}

/* ∂(A(Λ)·C)/∂Λ, 12 entries of its 3×4 rows, row-major (body.rotation_partials) */
static inline void rotation_partials(const double *l, const double *C, double *K)
{
    double C0 = C[0], C1 = C[1], C2 = C[2];
    double e[3] = {l[1], l[2], l[3]};
    double ec2 = 2.0 * dot3(e, C);
    double x[3];
    cross3(e, C, x);
    double a0 = 2.0 * l[0], a1 = 2.0 * l[1], a2 = 2.0 * l[2], a3 = 2.0 * l[3];
    K[0] = C0 * (2.0 * a0) + 2.0 * x[0];
    K[1] = ec2 + C0 * a1;
    K[2] = C1 * a1 + C2 * a0;
    K[3] = C2 * a1 - C1 * a0;
    K[4] = C1 * (2.0 * a0) + 2.0 * x[1];
    K[5] = C0 * a2 - C2 * a0;
    K[6] = ec2 + C1 * a2;
    K[7] = C2 * a2 + C0 * a0;
    K[8] = C2 * (2.0 * a0) + 2.0 * x[2];
    K[9] = C0 * a3 + C1 * a0;
    K[10] = C1 * a3 - C0 * a0;
    K[11] = ec2 + C2 * a3;
}

/* (γ, ω̇ × c) of the vector c = A·C fixed in a body (body.vector_acceleration):
 * wb = ω(i), ww = |ω|², wm, dm = world ω, ω̇ of the body at this sample */
static inline void vector_acceleration(const double *wm, const double *dm, const double *wb,
                                       double ww, const double *C, const double *c,
                                       double *gam, double *x)
{
    double wC = dot3(wb, C);
    gam[0] = wm[0] * wC - c[0] * ww;
    gam[1] = wm[1] * wC - c[1] * ww;
    gam[2] = wm[2] * wC - c[2] * ww;
    cross3(dm, c, x);
}

/* (γ, a + ω̇ × c + γ) of a point fixed in the body (body.point_acceleration) */
static inline void point_acceleration(const double *wm, const double *dm, const double *acc,
                                      const double *wb, double ww, const double *C,
                                      const double *c, double *gam, double *pa)
{
    double x[3];
    vector_acceleration(wm, dm, wb, ww, C, c, gam, x);
    pa[0] = (acc[0] + x[0]) + gam[0];
    pa[1] = (acc[1] + x[1]) + gam[1];
    pa[2] = (acc[2] + x[2]) + gam[2];
}

/* W(ω(i), ω̇(i)) of SPEC §6, 9 entries row-major (body.euler_regressor) */
static inline void euler_regressor(const double *w, const double *d, double *W)
{
    double p23 = w[1] * w[2], p13 = w[0] * w[2], p12 = w[0] * w[1];
    W[0] = d[0];
    W[1] = -p23;
    W[2] = p23;
    W[3] = p13;
    W[4] = d[1];
    W[5] = -p13;
    W[6] = -p12;
    W[7] = p12;
    W[8] = d[2];
}

/* W·J (body.inertial_moment) */
static inline void inertial_moment(const double *W, const double *J, double *out)
{
    out[0] = (W[0] * J[0] + W[1] * J[1]) + W[2] * J[2];
    out[1] = (W[3] * J[0] + W[4] * J[1]) + W[5] * J[2];
    out[2] = (W[6] * J[0] + W[7] * J[1]) + W[8] * J[2];
}

#endif

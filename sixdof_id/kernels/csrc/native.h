/* The exported functions of the native backend (sixdof_id/kernels/native.py calls them
 * through ctypes, which releases the GIL for the call, so several threads may run them on
 * disjoint sample ranges).
 *
 * Conventions, as kernels/compiled.py: the robot as the flat arrays of
 * kernels.numpy.geometry (parent (nh) int64; hv (nh, 6, 3): s_c, C_cj, C_pj, f, h, s_p of
 * each hinge; hs (nh, 2); m (nb); J (nb, 3); g (3); kid_ptr (nb + 1), kid (nh) int64);
 * measured arrays sample-major and C-contiguous, (n, nb, 4) for Λ (scalar first) and
 * (n, nb, 3) for the others (world components).  Every function works on samples i0:i1
 * and writes only their rows.  Return value: 0, or -1 when scratch memory could not be
 * allocated (nothing then is written).
 */
#ifndef SIXDOF_ID_NATIVE_H
#define SIXDOF_ID_NATIVE_H

#include <stdint.h>

/* dot_form.dot_samples: outputs sample-major, lam (n, 6 nh), mom (n, nh, 3), res, smin,
 * close, dres, drel (n), rank_def (n) int64, qdd (n, 7 nb) (written when want_qddot) */
int sx_dot_samples(int64_t i0, int64_t i1, int64_t nb, int64_t nh, const int64_t *parent,
                   const double *hv, const double *hs, const double *m, const double *J,
                   const double *g, const double *L, const double *Wm, const double *Dm,
                   const double *ACC, const double *MOM, double rank_rtol, double gnorm,
                   int32_t want_qddot, double *lam, double *mom, double *res, double *smin,
                   int64_t *rank_def, double *close, double *dres, double *drel,
                   double *qdd);

/* dot_form.data_rows_samples: R, S (n, 6 nh) (S written when term_scale), fro, zn, dres,
 * drel (n) */
int sx_data_rows_samples(int64_t i0, int64_t i1, int64_t nb, int64_t nh,
                         const int64_t *parent, const double *hv, const double *hs,
                         const double *L, const double *Wm, const double *Dm,
                         const double *ACC, int32_t paper, int32_t term_scale, double *R,
                         double *S, double *fro, double *zn, double *dres, double *drel);

/* compiled._regressors_samples: x, y, t (nb, 3, n), W (nb, 3, 3, n), component-major */
int sx_regressors_samples(int64_t i0, int64_t i1, int64_t n, int64_t nb, const double *hv,
                          const double *g, const int64_t *kid_ptr, const int64_t *kid,
                          const double *L, const double *Wm, const double *Dm,
                          const double *ACC, const double *FRC, const double *MOM, double *x,
                          double *y, double *W, double *t);

/* compiled._stats_blocks: blocks k0:k1 of STATS_BLOCK samples, part (nblk, nb, 22) */
int sx_stats_blocks(int64_t k0, int64_t k1, int64_t n, int64_t nb, int64_t block,
                    const double *hv, const double *g, const int64_t *kid_ptr,
                    const int64_t *kid, const double *L, const double *Wm, const double *Dm,
                    const double *ACC, const double *FRC, const double *MOM, double *part);

/* the JSON records of n samples (json_records.c): returns the bytes written to out, -1
 * (no memory), -2 (more than cap bytes) or -3 (tt, vt not n and n·k numbers) */
int64_t sx_json_records(const char *tt, int64_t tt_len, const char *vt, int64_t vt_len,
                        int64_t n, int64_t k, const char *lit, const int64_t *off,
                        const int64_t *slot, int64_t nslot, char *out, int64_t cap);

/* the second-order sections sos (nsec, 6; a0 = 1) run along the n samples of x (n, m),
 * each column from its state zi (m, nsec, 2), updated in place; y (n, m) may be x */
int sx_sosfilt(int64_t n, int64_t m, int64_t nsec, const double *sos, const double *x,
               double *zi, double *y);

/* the joint-torque regressor of samples i0:i1 (joint_tree.c; its comment gives the arrays) */
int sx_torque_regressor(int64_t i0, int64_t i1, int64_t nl, const int64_t *parent,
                        const int64_t *revolute, const double *axis, const double *C0,
                        const double *C1, const double *C2, const double *trans,
                        const double *ca, const double *minus_g, int64_t npairs,
                        const int64_t *K, const int64_t *I, const double *q,
                        const double *qd, const double *qdd, double *out);

#endif

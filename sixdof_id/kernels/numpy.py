"""The numpy (reference) backend of the kernels (STYLE §13).

Runs the per-sample kernels of :mod:`sixdof_id.kernels.body` and
:mod:`sixdof_id.kernels.dot_form` on blocks of :data:`CHUNK` samples: every "scalar" of a
kernel is then an array over the block (sample axis last, contiguous), and the robot's
constants are floats whose exact zeros the element arithmetic folds
(:mod:`sixdof_id.kernels.ops`).  The loops run over bodies, hinges and blocks, never over
single samples.  Same functions and results (to rounding) as
:mod:`sixdof_id.kernels.compiled`; no numba needed.

Arrays this backend creates have the public shapes (n, n_bodies, …) but component-major
memory (n_bodies, …, n): every per-body component is a contiguous run of samples
(:func:`component_major_empty`), which ``einsum`` over samples reads about 10× faster.
"""

from __future__ import annotations

import numpy as np

from sixdof_id.kernels import body as body_kernels
from sixdof_id.kernels import dot_form as dot_kernel

#: samples per block: the working set of one block (a few hundred arrays of CHUNK doubles)
#: stays in the L2/L3 caches, which makes numpy's element-wise kernels about 2× faster
#: than on whole columns of 10⁵ samples.  Tuned on the 2-core benchmark machine.
CHUNK = 4096


# ---------------------------------------------------------------------------------------
# layout
# ---------------------------------------------------------------------------------------
def component_major_empty(n: int, *shape: int) -> np.ndarray:
    """An uninitialized array of public shape (n, *shape) with the sample axis last in memory.

    Memory order is (*shape, n), so ``out[:, b, k]`` is contiguous.
    """
    mem = np.empty(tuple(shape) + (n,))
    return np.moveaxis(mem, -1, 0)


def component_major(a: np.ndarray) -> np.ndarray:
    """``a`` (n, …) with the same values and component-major memory (no copy if it has it)."""
    a = np.asarray(a, dtype=float)
    if a.ndim and a.strides[0] == a.itemsize and np.moveaxis(a, 0, -1).flags.c_contiguous:
        return a
    return np.moveaxis(np.ascontiguousarray(np.moveaxis(a, 0, -1)), -1, 0)


def block(a: np.ndarray, i0: int, i1: int) -> np.ndarray:
    """Samples i0:i1 of ``a`` (n, …) as an array (…, m) whose last axis is contiguous."""
    v = np.moveaxis(a[i0:i1], 0, -1)
    if v.strides[-1] != v.itemsize:
        v = np.ascontiguousarray(v)
    return v


def blocks(n: int, chunk: int | None):
    """The (i0, i1) ranges of blocks of ``chunk`` (default :data:`CHUNK`) samples."""
    chunk = CHUNK if chunk is None else max(1, int(chunk))
    return [(i, min(i + chunk, n)) for i in range(0, n, chunk)] or [(0, 0)]


# ---------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------
def geometry(robot, masses, inertias):
    """The robot as flat arrays for the kernels (both backends).

    Returns (parent (nh,) int64, hv (nh, 6, 3) float64 — rows s_c, C_cj, C_pj, f, h, s_p of
    each hinge (body frames; the ground's in world) —, hs (nh, 2) — |C_cj|², |C_pj|² —, m (nb,) kg,
    J (nb, 3) kg·m², g (3,) m/s², kid_ptr (nb + 1,) and kid (nh,) int64: the children of body b
    are kid[kid_ptr[b]:kid_ptr[b + 1]], in increasing order).
    """
    joints = robot.joints
    nb = robot.n_bodies
    parent = np.array([j.parent_index for j in joints], dtype=np.int64)
    hv = np.array(
        [[j.axis_child, j.point_child, j.point_parent, j.f, j.h, j.axis_parent] for j in joints],
        dtype=float,
    ).reshape(len(joints), 6, 3)
    hs = np.einsum("jk,jk->j", hv[:, 1:3].reshape(-1, 3), hv[:, 1:3].reshape(-1, 3))
    hs = hs.reshape(len(joints), 2)
    kids = [robot.children(b) for b in range(nb)]
    kid_ptr = np.zeros(nb + 1, dtype=np.int64)
    kid_ptr[1:] = np.cumsum([len(k) for k in kids])
    kid = np.array([k for ks in kids for k in ks], dtype=np.int64)
    m = np.ascontiguousarray(masses, dtype=float).reshape(nb)
    J = np.ascontiguousarray(inertias, dtype=float).reshape(nb, 3)
    g = np.ascontiguousarray(robot.gravity, dtype=float).reshape(3)
    return parent, hv, hs, m, J, g, kid_ptr, kid


def work_arrays(nb: int, nh: int, dtype=float):
    """The work arrays of ``dot_form.dot_samples``: float64 for one compiled sample; object
    arrays for a numpy block, whose entries hold references to the block's arrays (no
    copies) or float constants (which the element arithmetic folds, e.g. the zeroed
    accumulators)."""
    return tuple(
        np.full(shape, 0.0, dtype=dtype) if zero else np.empty(shape, dtype=dtype)
        for shape, zero in dot_kernel.scratch_shapes(nb, nh)
    )


# ---------------------------------------------------------------------------------------
# body kinematics (SPEC §2)
# ---------------------------------------------------------------------------------------
def kinematics(L, omega, omegadot, chunk=None):
    """(A, ω(i), ω̇(i)): (n, nb, 3, 3), (n, nb, 3), (n, nb, 3), component-major.

    L (n, nb, 4) unit Λ; omega, omegadot (n, nb, 3) world.  ``body.body_kinematics``."""
    n, nb = L.shape[:2]
    A = component_major_empty(n, nb, 3, 3)
    wb = component_major_empty(n, nb, 3)
    db = component_major_empty(n, nb, 3)
    Am, wm, dm = (np.moveaxis(x, 0, -1) for x in (A, wb, db))  # (nb, …, n) views
    for i0, i1 in blocks(n, chunk):
        Lb, wk, dk = block(L, i0, i1), block(omega, i0, i1), block(omegadot, i0, i1)
        Ab = Am[..., i0:i1]
        for b in range(nb):
            w, d = body_kernels.body_kinematics(0, b, Lb[None], wk[None], dk[None], Ab)
            for k in range(3):
                wm[b, k, i0:i1] = w[k]
                dm[b, k, i0:i1] = d[k]
    return A, wb, db


def rates(L, omega_b, omegadot_b, chunk=None):
    """(Λ̇, Λ̈) = (½Gᵀω(i), ½Gᵀω̇(i) − ¼|ω|²Λ), each (n, nb, 4), component-major (SPEC §2)."""
    L = np.asarray(L, dtype=float)
    n, nb = L.shape[:2]
    Ld = component_major_empty(n, nb, 4)
    Ldd = component_major_empty(n, nb, 4)
    ldm, lddm = np.moveaxis(Ld, 0, -1), np.moveaxis(Ldd, 0, -1)
    for i0, i1 in blocks(n, chunk):
        Lb, w, d = block(L, i0, i1), block(omega_b, i0, i1), block(omegadot_b, i0, i1)
        for b in range(nb):
            lb = (Lb[b, 0], Lb[b, 1], Lb[b, 2], Lb[b, 3])
            ld = body_kernels.gt_times(*lb, w[b, 0], w[b, 1], w[b, 2])
            ww = w[b, 0] * w[b, 0] + w[b, 1] * w[b, 1] + w[b, 2] * w[b, 2]
            ldd = body_kernels.quaternion_acceleration(*lb, ww, d[b, 0], d[b, 1], d[b, 2])
            for k in range(4):
                ldm[b, k, i0:i1] = 0.5 * ld[k]
                lddm[b, k, i0:i1] = ldd[k]
    return Ld, Ldd


# ---------------------------------------------------------------------------------------
# the per-body regressors (SPEC §6)
# ---------------------------------------------------------------------------------------
def sample_major_outputs(n: int, nb: int, nh: int, want_qddot: bool, qdd_rows: int = 0):
    """The empty outputs of ``dot_form.dot_samples`` over n samples, sample-major (the
    compiled and native backends): lam (n, 6·nh), mom (n, nh, 3), res, smin (n,),
    rank_def (n,) int64, close, dres, drel (n,) and qdd (n, 7·nb) — where not
    ``want_qddot``, (qdd_rows, 7·nb), or None for qdd_rows None."""
    lam = np.empty((n, 6 * nh))
    mom = np.empty((n, nh, 3))
    res, smin, close, dres, drel = (np.empty(n) for _ in range(5))
    rank_def = np.empty(n, dtype=np.int64)
    if want_qddot:
        qdd = np.empty((n, 7 * nb))
    else:
        qdd = None if qdd_rows is None else np.empty((qdd_rows, 7 * nb))
    return lam, mom, res, smin, rank_def, close, dres, drel, qdd


def regressor_arrays(nb: int, n: int):
    """Empty (x, y, W, t) with memory (nb, 3, n), (nb, 3, n), (nb, 3, 3, n), (nb, 3, n)."""
    return np.empty((nb, 3, n)), np.empty((nb, 3, n)), np.empty((nb, 3, 3, n)), np.empty((nb, 3, n))


def regressors(geo, L, omega, omegadot, acc, force, moment, chunk=None):
    """x, y, W, t of every body (``compiled.regressors``; memory (nb, …, n)):
    ``body.regression_rows`` on blocks of samples."""
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    x, y, W, t = regressor_arrays(nb, n)
    A = np.empty((nb, 3, 3, min(n, CHUNK if chunk is None else max(1, int(chunk)))))
    for i0, i1 in blocks(n, chunk):
        data = tuple(block(a, i0, i1)[None] for a in (L, omega, omegadot, acc, force, moment))
        Ab = A[..., : i1 - i0]
        for b in range(nb):
            xv, yv, tv, Wv = body_kernels.regression_rows(0, b, Ab, hv, g, kid_ptr, kid, *data)
            for r in range(3):
                x[b, r, i0:i1] = xv[r]
                y[b, r, i0:i1] = yv[r]
                t[b, r, i0:i1] = tv[r]
                for k in range(3):
                    W[b, r, k, i0:i1] = Wv[3 * r + k]
    return x, y, W, t


# ---------------------------------------------------------------------------------------
# the dot-form sweep (SPEC §3–6)
# ---------------------------------------------------------------------------------------
def dot_form(geo, L, omega, omegadot, acc, moment, *, rank_rtol, gnorm, want_qddot=False,
             chunk=None):  # fmt: skip
    """Every output of the ``dot`` form at every sample (``compiled.dot_form``): a dict of
    lam (n, 6·nh), moment (n, nh, 3), res, smin, close, dres, drel (n,), rank_def (n,) int
    and qdd (n, 7·nb) or None; the arrays are views of component-major buffers."""
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nh = parent.shape[0]
    lam = np.empty((6 * nh, n))
    mom = np.empty((nh, 3, n))
    res, smin, close, dres, drel = (np.empty(n) for _ in range(5))
    rank_def = np.empty(n, dtype=np.int64)
    qdd = np.empty((7 * nb, n)) if want_qddot else None
    with np.errstate(divide="ignore", invalid="ignore"):
        for i0, i1 in blocks(n, chunk):
            if i1 <= i0:
                continue
            dot_kernel.dot_samples(
                0, 1, parent, hv, hs, m, J, g,
                block(L, i0, i1)[None], block(omega, i0, i1)[None],
                block(omegadot, i0, i1)[None], block(acc, i0, i1)[None],
                block(moment, i0, i1)[None],
                rank_rtol, gnorm, want_qddot, work_arrays(nb, nh, object),
                lam[None, :, i0:i1], mom[None, ..., i0:i1], res[None, i0:i1],
                smin[None, i0:i1], rank_def[None, i0:i1], close[None, i0:i1],
                dres[None, i0:i1], drel[None, i0:i1], qdd if qdd is None else qdd[None, :, i0:i1],
            )  # fmt: skip
    outs = (lam.T, np.moveaxis(mom, -1, 0), res, smin, rank_def, close, dres, drel)
    return dict(zip(dot_kernel.OUTPUTS, outs + (None if qdd is None else qdd.T,), strict=True))


# ---------------------------------------------------------------------------------------
# the data rows of check (SPEC §6, data check)
# ---------------------------------------------------------------------------------------
def data_rows(geo, L, omega, omegadot, acc, *, paper=False, term_scale=False, chunk=None):
    """Φ_q·q̈ − ζ of every hinge row at every sample (``dot_form.data_rows``; the ``dot``
    or, with ``paper``, the ``paper`` rotation rows), without the dense Φ_q.

    geo : :func:`geometry`; L (n, nb, 4) unit Λ; omega, omegadot, acc (n, nb, 3) world.
    Returns a dict: rows (n, 6·nh) (row 6 of each hinge, the normalization, is 0), scale
    (n, 6·nh) the sum of the magnitudes of each row's terms |Φ_q|·|q̈| + |ζ| (with
    ``term_scale``; else None), fro ‖Φ_q‖_F, zeta ‖ζ‖, dres ‖Φ_q·q̈ − ζ‖ and drel (n,), that
    over ‖Φ_q‖_F·‖q̈‖ + ‖ζ‖; arrays in component-major memory.  The values do not depend on
    ``chunk`` (per-sample arithmetic only)."""
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nh = parent.shape[0]
    rows = np.empty((6 * nh, n))
    scale = np.empty((6 * nh, n)) if term_scale else None
    fro, zn, dres, drel = (np.empty(n) for _ in range(4))
    with np.errstate(divide="ignore", invalid="ignore"):
        for i0, i1 in blocks(n, chunk):
            if i1 <= i0:
                continue
            dot_kernel.data_rows_samples(
                0, 1, parent, hv, hs,
                block(L, i0, i1)[None], block(omega, i0, i1)[None],
                block(omegadot, i0, i1)[None], block(acc, i0, i1)[None],
                bool(paper), bool(term_scale), work_arrays(nb, nh, object),
                rows[None, :, i0:i1], None if scale is None else scale[None, :, i0:i1],
                fro[None, i0:i1], zn[None, i0:i1], dres[None, i0:i1], drel[None, i0:i1],
            )  # fmt: skip
    outs = (rows.T, None if scale is None else scale.T, fro, zn, dres, drel)
    return dict(zip(dot_kernel.DATA_ROWS_OUTPUTS, outs, strict=True))

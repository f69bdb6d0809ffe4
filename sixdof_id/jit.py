"""Compiled per-sample kernels of the ``dot``-form fast path (numba; optional).

This module needs ``numba`` (``pip install -e .[jit]``); importing it without numba raises
ImportError.  :mod:`sixdof_id.fast` imports it lazily, only for solves large enough to
pay for it (:data:`sixdof_id.fast.JIT_MIN_SAMPLES`, the ``SIXDOF_ID_JIT`` environment
variable), and falls back to its numpy code otherwise.

The arithmetic is that of :mod:`sixdof_id.fast` (see its docstring, SPEC §3–6), in the same
order, one sample at a time inside a compiled loop instead of one operation at a time over
blocks of samples:

* :func:`dot_form` — the backward λ sweep (translation rows exactly, the two rotation rows by
  2×2 normal equations, λ_j6 from the Λ-direction row) and the exact 42-row residual of its
  λ; the per-hinge data residual Φ_q·q̈ − ζ with the dense normalization
  ‖Φ_q‖_F·‖q̈‖ + ‖ζ‖; rank Φ_q by the per-hinge rule; the closing check by the
  articulated-body elimination of δ = q̈_fwd − q̈_meas; the hinge constraint moments.
* :func:`regressors` — the per-body regressors x, y, W, t of SPEC §6;
* :func:`normal_statistics` — their per-body sums of products (the normal equations of
  ``identify``), without building the regressor arrays.

All read the measured arrays directly (Λ, world ω and ω̇, a, F, M; sample-major
(n, nb, k), C order) and compute A(Λ) (Eq. 24) and ω(i) = Aᵀω, ω̇(i) = Aᵀω̇ on the fly,
so no (n, nb, 3, 3) array is ever read.  The robot enters as flat arrays (:func:`geometry`).
Errors follow numpy (a division by zero gives ±inf/NaN, which the caller detects through
the rank).  The only fast-math licence is ``contract`` (a·b + c may become one fused
multiply-add), so results agree with the numpy path to rounding (≈1e-15 relative).

Threads: :func:`run` splits the samples into contiguous ranges, one per thread
(:func:`n_threads`: the usable CPUs, at most one per :data:`MIN_PER_THREAD` samples, or
``SIXDOF_ID_JIT_THREADS``).  The kernels release the GIL (``nogil=True``) and write disjoint
rows, and the normal statistics are summed per fixed block of :data:`STATS_BLOCK` samples,
so every result is bit-for-bit the same for any number of threads.  Plain Python threads
are used instead of numba's ``parallel=True``: no OpenMP/TBB threading layer (which may not
be fork-safe or thread-safe), and a single compiled version of each kernel.

Compilation: every kernel is ``njit(cache=True)``; the machine code is written to the
``__pycache__`` folder next to this file (or numba's user-wide cache, or ``NUMBA_CACHE_DIR``)
and loaded from there by later processes (≈0.3 s including numba's import; the first
compile takes ≈8 s).  Where no cache folder is writable the kernels are compiled without a
cache, and numba's warnings about the cache are silenced.
"""

from __future__ import annotations

import os
import threading
import warnings

import numba
import numpy as np
from numba.core.errors import NumbaWarning

#: environment variable: the number of threads of the compiled sample loops (default: the
#: CPUs this process may run on); ``1`` runs them in the calling thread
THREADS_ENV = "SIXDOF_ID_JIT_THREADS"
#: fewest samples per thread (smaller calls run in fewer threads)
MIN_PER_THREAD = 8192
#: samples per block of :func:`regressors` (its inputs stay in cache across the bodies)
BLOCK = 512

_OPTS = {"error_model": "numpy", "nogil": True, "fastmath": {"contract"}}


def _njit(**kw):
    """``numba.njit(cache=True, …)``, without the cache where no cache folder is writable."""

    def deco(fn):
        opts = dict(_OPTS, **kw)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaWarning)
            try:
                return numba.njit(cache=True, **opts)(fn)
            except RuntimeError:  # "cannot cache function …: no locator available"
                return numba.njit(cache=False, **opts)(fn)

    return deco


def n_threads(n: int) -> int:
    """Threads for a call on n samples: :data:`THREADS_ENV`, else the usable CPUs, and at
    most one per :data:`MIN_PER_THREAD` samples."""
    raw = os.environ.get(THREADS_ENV, "").strip()
    if raw:
        try:
            t = int(raw)
        except ValueError:
            from .model import ConfigError  # a ValueError the CLI reports in one sentence

            raise ConfigError(
                f"environment variable {THREADS_ENV}={raw!r}: expected a positive integer"
            ) from None
    else:
        try:
            t = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):  # not Linux
            t = os.cpu_count() or 1
    return max(1, min(t, n // MIN_PER_THREAD))


def run(kernel, n: int, *args, min_per_thread: int | None = None) -> None:
    """kernel(i0, i1, *args) over the ranges of 0:n of :func:`n_threads` threads (at most
    one thread per ``min_per_thread`` units, default :data:`MIN_PER_THREAD` samples).

    The kernels are compiled with ``nogil=True`` and write disjoint rows of their outputs,
    so the threads run in parallel and the results do not depend on their number.  Plain
    Python threads, created per call: no numba threading layer, fork- and thread-safe.
    The first call of a kernel compiles it (or loads it from the cache), in this thread,
    with numba's warnings (e.g. that the cache cannot be written) silenced; later calls
    leave the warning filters alone (``warnings.catch_warnings`` is not thread-safe).
    """
    if not kernel.signatures:  # compile/load now, in this thread, not in the workers
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", NumbaWarning)
            for _ in range(8):
                try:
                    kernel(0, 0, *args)
                    break
                except OSError:  # the cache folder turned unwritable: numba keeps the
                    continue  # compiled code before it saves it, so the next try goes on
    t = n_threads(n if min_per_thread is None else n * MIN_PER_THREAD // min_per_thread)
    if t == 1:
        kernel(0, n, *args)
        return
    bounds = [n * k // t for k in range(t + 1)]
    errors: list[BaseException] = []

    def work(i0, i1):
        try:
            kernel(i0, i1, *args)
        except BaseException as exc:  # re-raised in the caller
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(bounds[k], bounds[k + 1]), daemon=True)
               for k in range(1, t)]  # fmt: skip
    for th in threads:
        th.start()
    work(bounds[0], bounds[1])
    for th in threads:
        th.join()
    if errors:
        raise errors[0]


# ---------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------
def geometry(robot, masses, inertias):
    """The robot as flat arrays for the kernels.

    Returns (parent (nh,) int64, hv (nh, 5, 3) float64 — rows s_c, C_cj, C_pj, f, h of each
    hinge (body frames; the ground's in world) —, hs (nh, 2) — |C_cj|², |C_pj|² —, m (nb,) kg,
    J (nb, 3) kg·m², g (3,) m/s², kid_ptr (nb + 1,) and kid (nh,) int64: the children of body b
    are kid[kid_ptr[b]:kid_ptr[b + 1]], in increasing order).
    """
    joints = robot.joints
    nb = robot.n_bodies
    parent = np.array([j.parent_index for j in joints], dtype=np.int64)
    hv = np.array(
        [[j.axis_child, j.point_child, j.point_parent, j.f, j.h] for j in joints], dtype=float
    ).reshape(len(joints), 5, 3)
    hs = np.array(
        [[np.dot(j.point_child, j.point_child), np.dot(j.point_parent, j.point_parent)]
         for j in joints],
        dtype=float,
    ).reshape(len(joints), 2)  # fmt: skip
    kids = [robot.children(b) for b in range(nb)]
    kid_ptr = np.zeros(nb + 1, dtype=np.int64)
    kid_ptr[1:] = np.cumsum([len(k) for k in kids])
    kid = np.array([k for ks in kids for k in ks], dtype=np.int64)
    m = np.ascontiguousarray(masses, dtype=float).reshape(nb)
    J = np.ascontiguousarray(inertias, dtype=float).reshape(nb, 3)
    g = np.ascontiguousarray(robot.gravity, dtype=float).reshape(3)
    return parent, hv, hs, m, J, g, kid_ptr, kid


def _c(a):
    return np.ascontiguousarray(a, dtype=np.float64)


# ---------------------------------------------------------------------------------------
# the dot-form kernel
# ---------------------------------------------------------------------------------------
def dot_form(geo, L, omega, omegadot, acc, moment, *, rank_rtol, gnorm, want_qddot=False):
    """Every output of ``fast.multipliers_and_closing`` (``dot`` form) at every sample.

    geo : :func:`geometry`.  L : (n, nb, 4) unit Λ; omega, omegadot : (n, nb, 3) world ω, ω̇;
    acc : (n, nb, 3) centroid accelerations, world; moment : (n, nb, 3) measured M_j, world.
    rank_rtol : relative σ of a hinge's [w1 w2] below which it loses rank; gnorm : the floor
    of the closing-check denominator (‖g‖).  Returns a dict of arrays: lam (n, 6·nh),
    moment (n, nh, 3), res, smin, close, dres, drel (n,), rank_def (n,) int64 and qdd
    (n, 7·nb) or None.
    """
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nh = parent.shape[0]
    lam = np.empty((n, 6 * nh))
    mom = np.empty((n, nh, 3))
    res, smin, close, dres, drel = (np.empty(n) for _ in range(5))
    rank_def = np.empty(n, dtype=np.int64)
    qdd = np.empty((n if want_qddot else 0, 7 * nb))
    args = (
        parent, hv, hs, m, J, g, kid_ptr, kid,
        _c(L), _c(omega), _c(omegadot), _c(acc), _c(moment),
        float(rank_rtol), float(gnorm), bool(want_qddot),
        lam, mom, res, smin, rank_def, close, dres, drel, qdd,
    )  # fmt: skip
    run(_dot_samples, n, *args)
    return {
        "lam": lam,
        "moment": mom,
        "res": res,
        "smin": smin,
        "rank_def": rank_def,
        "close": close,
        "dres": dres,
        "drel": drel,
        "qdd": qdd if want_qddot else None,
    }


@_njit()
def _rot(L, i, b, A):
    """A[b] = A(Λ) of Eq. (24), as in ``fast.body_state``."""
    l0, l1, l2, l3 = L[i, b, 0], L[i, b, 1], L[i, b, 2], L[i, b, 3]
    t0, t1, t2 = 2.0 * l0, 2.0 * l1, 2.0 * l2
    s0 = t0 * l0 - 1.0
    A[b, 0, 0] = s0 + t1 * l1
    A[b, 1, 1] = s0 + t2 * l2
    A[b, 2, 2] = s0 + 2.0 * l3 * l3
    p, q = t1 * l2, t0 * l3
    A[b, 0, 1] = p - q
    A[b, 1, 0] = p + q
    p, q = t1 * l3, t0 * l2
    A[b, 0, 2] = p + q
    A[b, 2, 0] = p - q
    p, q = t2 * l3, t0 * l1
    A[b, 1, 2] = p - q
    A[b, 2, 1] = p + q


@_njit()
def _mv(A, b, x0, x1, x2):
    """A[b]·x."""
    return (
        A[b, 0, 0] * x0 + A[b, 0, 1] * x1 + A[b, 0, 2] * x2,
        A[b, 1, 0] * x0 + A[b, 1, 1] * x1 + A[b, 1, 2] * x2,
        A[b, 2, 0] * x0 + A[b, 2, 1] * x1 + A[b, 2, 2] * x2,
    )


@_njit()
def _mtv(A, b, x0, x1, x2):
    """A[b]ᵀ·x."""
    return (
        A[b, 0, 0] * x0 + A[b, 1, 0] * x1 + A[b, 2, 0] * x2,
        A[b, 0, 1] * x0 + A[b, 1, 1] * x1 + A[b, 2, 1] * x2,
        A[b, 0, 2] * x0 + A[b, 1, 2] * x1 + A[b, 2, 2] * x2,
    )


@_njit()
def _cross(a0, a1, a2, b0, b1, b2):
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@_njit()
def _dot_samples(
    i0, i1,
    parent, hv, hs, m, J, g, kid_ptr, kid,
    L, Wm, Dm, ACC, MOM,
    rank_rtol, gnorm, want_qddot,
    lam, mom, res, smin, rank_def, close, dres, drel, qdd,
):  # fmt: skip
    """Samples i0:i1 of :func:`dot_form` (names and steps as in ``fast._dot_block``)."""
    nb = L.shape[1]
    nh = parent.shape[0]
    # per body
    A = np.empty((nb, 3, 3))
    wb = np.empty((nb, 3))  # ω(i)
    db = np.empty((nb, 3))  # ω̇(i)
    inert = np.empty((nb, 3))  # A (J ω̇(i) + ω(i) × J ω(i)), world
    ww = np.empty(nb)  # |ω|²
    O = np.empty((nb, 3))  # hinge point of the inner hinge, world, about the origin
    r = np.empty((nb, 3))  # centroid
    # per hinge: geometry
    u = np.empty((nh, 3))
    cc = np.empty((nh, 3))
    cp = np.empty((nh, 3))
    vf = np.empty((nh, 3))
    vh = np.empty((nh, 3))
    w1 = np.empty((nh, 3))
    w2 = np.empty((nh, 3))
    gs = np.empty((nh, 11))  # g11 g12 g22 idet tau ef eh cf ch pf ph
    rho = np.empty((nh, 5))  # ρ_pos (3), ρ_f, ρ_h
    # accumulators over the children of each body (zeroed after use)
    Fs = np.zeros((nb, 3))  # Σ_k λ_k1..3
    Ss = np.zeros((nb, 3))  # Σ_k (τ_k u_k + c_pk × F_k − λ_k4 w1_k − λ_k5 w2_k)
    Ns = np.zeros((nb, 3))  # Σ_k τ_k u_k
    Ps = np.zeros(nb)  # Σ_k of the Λ-direction terms
    S6 = np.zeros((nb, 6, 6))  # Σ_k articulated inertias (upper triangle)
    pA = np.zeros((nb, 6))  # Σ_k articulated biases
    # articulated-body elimination, per hinge
    Ud = np.empty((nh, 6))
    coef = np.empty(nh)
    kap = np.empty((nh, 6))
    s6 = np.empty((nh, 6))
    I6 = np.empty((6, 6))
    U = np.empty(6)
    Ik = np.empty(6)
    pw = np.empty(6)
    y = np.empty((nb, 6))

    for i in range(i0, i1):
        # ---- per body: world kinematics and inertial terms ----------------------------
        qq = 0.0
        for b in range(nb):
            _rot(L, i, b, A)
            w0, w1_, w2_ = Wm[i, b, 0], Wm[i, b, 1], Wm[i, b, 2]
            for k in range(3):
                wb[b, k] = A[b, 0, k] * w0 + A[b, 1, k] * w1_ + A[b, 2, k] * w2_
            d0, d1, d2 = Dm[i, b, 0], Dm[i, b, 1], Dm[i, b, 2]
            for k in range(3):
                db[b, k] = A[b, 0, k] * d0 + A[b, 1, k] * d1 + A[b, 2, k] * d2
            x0, x1, x2 = wb[b, 0], wb[b, 1], wb[b, 2]
            e0, e1, e2 = db[b, 0], db[b, 1], db[b, 2]
            J0, J1, J2 = J[b, 0], J[b, 1], J[b, 2]
            jw0, jw1, jw2 = J0 * x0, J1 * x1, J2 * x2
            ib0 = J0 * e0 + (x1 * jw2 - x2 * jw1)
            ib1 = J1 * e1 + (x2 * jw0 - x0 * jw2)
            ib2 = J2 * e2 + (x0 * jw1 - x1 * jw0)
            for k in range(3):
                inert[b, k] = A[b, k, 0] * ib0 + A[b, k, 1] * ib1 + A[b, k, 2] * ib2
            w2s = x0 * x0 + x1 * x1 + x2 * x2
            ww[b] = w2s
            a0, a1, a2 = ACC[i, b, 0], ACC[i, b, 1], ACC[i, b, 2]
            qq += (
                (a0 * a0 + a1 * a1 + a2 * a2)
                + 0.25 * (e0 * e0 + e1 * e1 + e2 * e2)
                + 0.0625 * (w2s * w2s)
            )

        # ---- per hinge: geometry, Gram matrix, actuator torque, rank ---------------------
        sm = np.inf
        rdef = 0
        for j in range(nh):
            p = parent[j]
            s0, s1, s2 = hv[j, 0, 0], hv[j, 0, 1], hv[j, 0, 2]
            u0, u1, u2 = _mv(A, j, s0, s1, s2)
            u[j, 0], u[j, 1], u[j, 2] = u0, u1, u2
            cc[j, 0], cc[j, 1], cc[j, 2] = _mv(A, j, hv[j, 1, 0], hv[j, 1, 1], hv[j, 1, 2])
            f0, f1, f2 = hv[j, 3, 0], hv[j, 3, 1], hv[j, 3, 2]
            h0, h1, h2 = hv[j, 4, 0], hv[j, 4, 1], hv[j, 4, 2]
            if p < 0:
                cp[j, 0], cp[j, 1], cp[j, 2] = hv[j, 2, 0], hv[j, 2, 1], hv[j, 2, 2]
                a0, a1, a2 = f0, f1, f2
                b0, b1, b2 = h0, h1, h2
            else:
                cp[j, 0], cp[j, 1], cp[j, 2] = _mv(A, p, hv[j, 2, 0], hv[j, 2, 1], hv[j, 2, 2])
                a0, a1, a2 = _mv(A, p, f0, f1, f2)
                b0, b1, b2 = _mv(A, p, h0, h1, h2)
            vf[j, 0], vf[j, 1], vf[j, 2] = a0, a1, a2
            vh[j, 0], vh[j, 1], vh[j, 2] = b0, b1, b2
            p0, p1, p2 = _cross(u0, u1, u2, a0, a1, a2)
            q0, q1, q2 = _cross(u0, u1, u2, b0, b1, b2)
            w1[j, 0], w1[j, 1], w1[j, 2] = p0, p1, p2
            w2[j, 0], w2[j, 1], w2[j, 2] = q0, q1, q2
            g11 = p0 * p0 + p1 * p1 + p2 * p2
            g12 = p0 * q0 + p1 * q1 + p2 * q2
            g22 = q0 * q0 + q1 * q1 + q2 * q2
            det = g11 * g22 - g12 * g12
            ef = a0 * u0 + a1 * u1 + a2 * u2
            eh = b0 * u0 + b1 * u1 + b2 * u2
            gs[j, 0], gs[j, 1], gs[j, 2], gs[j, 3] = g11, g12, g22, 1.0 / det
            gs[j, 4] = MOM[i, j, 0] * u0 + MOM[i, j, 1] * u1 + MOM[i, j, 2] * u2
            gs[j, 5], gs[j, 6] = ef, eh
            gs[j, 7] = ef + (a0 * s0 + a1 * s1 + a2 * s2)
            gs[j, 8] = eh + (b0 * s0 + b1 * s1 + b2 * s2)
            gs[j, 9] = ef + (u0 * f0 + u1 * f1 + u2 * f2)
            gs[j, 10] = eh + (u0 * h0 + u1 * h1 + u2 * h2)
            half = 0.5 * (g11 + g22)
            lmax = half + np.sqrt(0.25 * (g11 - g22) ** 2 + g12 * g12)
            safe = lmax if lmax > 0 else 1.0
            ratio = np.sqrt(max(det, 0.0) / (safe * safe))
            sm = min(sm, ratio)
            rdef += (ratio <= rank_rtol) + (lmax <= 0)
        smin[i] = sm
        rank_def[i] = rdef

        # ---- data residual Φ_q q̈ − ζ per hinge and the dense norms ----------------------
        dres2 = 0.0
        zz2 = 0.0
        phi2 = 0.0
        for j in range(nh):
            p = parent[j]
            c = j
            Cc0, Cc1, Cc2 = hv[j, 1, 0], hv[j, 1, 1], hv[j, 1, 2]
            Cp0, Cp1, Cp2 = hv[j, 2, 0], hv[j, 2, 1], hv[j, 2, 2]
            c0, c1, c2 = cc[j, 0], cc[j, 1], cc[j, 2]
            e0, e1, e2 = cp[j, 0], cp[j, 1], cp[j, 2]
            u0, u1, u2 = u[j, 0], u[j, 1], u[j, 2]
            wc0, wc1, wc2 = Wm[i, c, 0], Wm[i, c, 1], Wm[i, c, 2]
            ac0, ac1, ac2 = Dm[i, c, 0], Dm[i, c, 1], Dm[i, c, 2]
            wcC = wb[c, 0] * Cc0 + wb[c, 1] * Cc1 + wb[c, 2] * Cc2
            wwc = ww[c]
            gc0, gc1, gc2 = wc0 * wcC - c0 * wwc, wc1 * wcC - c1 * wwc, wc2 * wcC - c2 * wwc
            x0, x1, x2 = _cross(ac0, ac1, ac2, c0, c1, c2)
            hc0 = (ACC[i, c, 0] + x0) + gc0
            hc1 = (ACC[i, c, 1] + x1) + gc1
            hc2 = (ACC[i, c, 2] + x2) + gc2
            uc = wb[c, 0] * hv[j, 0, 0] + wb[c, 1] * hv[j, 0, 1] + wb[c, 2] * hv[j, 0, 2]
            vf0, vf1, vf2 = vf[j, 0], vf[j, 1], vf[j, 2]
            vh0, vh1, vh2 = vh[j, 0], vh[j, 1], vh[j, 2]
            ef, eh = gs[j, 5], gs[j, 6]
            if p >= 0:
                wp0, wp1, wp2 = Wm[i, p, 0], Wm[i, p, 1], Wm[i, p, 2]
                wpC = wb[p, 0] * Cp0 + wb[p, 1] * Cp1 + wb[p, 2] * Cp2
                wwp = ww[p]
                gp0, gp1, gp2 = wp0 * wpC - e0 * wwp, wp1 * wpC - e1 * wwp, wp2 * wpC - e2 * wwp
                x0, x1, x2 = _cross(Dm[i, p, 0], Dm[i, p, 1], Dm[i, p, 2], e0, e1, e2)
                rp0 = ((ACC[i, p, 0] + x0) + gp0) - hc0
                rp1 = ((ACC[i, p, 1] + x1) + gp1) - hc1
                rp2 = ((ACC[i, p, 2] + x2) + gp2) - hc2
                dw0, dw1, dw2 = wc0 - wp0, wc1 - wp1, wc2 - wp2
                da0, da1, da2 = ac0 - Dm[i, p, 0], ac1 - Dm[i, p, 1], ac2 - Dm[i, p, 2]
                pu = wp0 * u0 + wp1 * u1 + wp2 * u2
                du = uc - pu
                dd = dw0 * dw0 + dw1 * dw1 + dw2 * dw2
                zf = (pu * (dw0 * vf0 + dw1 * vf1 + dw2 * vf2) + dd * ef) - du * (
                    wc0 * vf0 + wc1 * vf1 + wc2 * vf2
                )
                zh = (pu * (dw0 * vh0 + dw1 * vh1 + dw2 * vh2) + dd * eh) - du * (
                    wc0 * vh0 + wc1 * vh1 + wc2 * vh2
                )
            else:
                gp0, gp1, gp2 = 0.0, 0.0, 0.0
                rp0, rp1, rp2 = -hc0, -hc1, -hc2
                da0, da1, da2 = ac0, ac1, ac2
                dd = wwc
                zf = dd * ef - uc * (wc0 * vf0 + wc1 * vf1 + wc2 * vf2)
                zh = dd * eh - uc * (wc0 * vh0 + wc1 * vh1 + wc2 * vh2)
            rf = (da0 * w1[j, 0] + da1 * w1[j, 1] + da2 * w1[j, 2]) - zf
            rh = (da0 * w2[j, 0] + da1 * w2[j, 1] + da2 * w2[j, 2]) - zh
            rho[j, 0], rho[j, 1], rho[j, 2], rho[j, 3], rho[j, 4] = rp0, rp1, rp2, rf, rh
            dres2 += (rp0 * rp0 + rp1 * rp1 + rp2 * rp2) + (rf * rf + rh * rh)
            hwc = 0.5 * wwc
            z0 = (gc0 - gp0) + (c0 + Cc0) * hwc
            z1 = (gc1 - gp1) + (c1 + Cc1) * hwc
            z2 = (gc2 - gp2) + (c2 + Cc2) * hwc
            cf, ch = gs[j, 7], gs[j, 8]
            zfd = zf - hwc * cf
            zhd = zh - hwc * ch
            g4 = 4.0 * (gs[j, 0] + gs[j, 2])
            phij = (
                (7.0 + 16.0 * hs[j, 0])
                + 8.0 * (Cc0 * c0 + Cc1 * c1 + Cc2 * c2)
                + g4
                + 4.0 * (cf * cf + ch * ch)
            )
            if p >= 0:
                hwp = 0.5 * ww[p]
                z0 -= (e0 + Cp0) * hwp
                z1 -= (e1 + Cp1) * hwp
                z2 -= (e2 + Cp2) * hwp
                pf, ph = gs[j, 9], gs[j, 10]
                zfd -= hwp * pf
                zhd -= hwp * ph
                phij += (
                    (3.0 + 16.0 * hs[j, 1])
                    + 8.0 * (Cp0 * e0 + Cp1 * e1 + Cp2 * e2)
                    + g4
                    + 4.0 * (pf * pf + ph * ph)
                )
            zz2 += (z0 * z0 + z1 * z1 + z2 * z2) + zfd * zfd + zhd * zhd + hwc * hwc
            phi2 += phij

        # ---- positions about the world origin (root first) -------------------------------
        for j in range(nh):
            p = parent[j]
            for k in range(3):
                o = cp[j, k] if p < 0 else r[p, k] + cp[j, k]
                O[j, k] = o
                r[j, k] = o - cc[j, k]

        # ---- backward sweep (leaves → ground): λ, its residual, elimination --------------
        res2 = 0.0
        bb2 = 0.0
        for j in range(nh - 1, -1, -1):
            c = j
            p = parent[j]
            base = 6 * j
            g11, g12, g22, idet = gs[j, 0], gs[j, 1], gs[j, 2], gs[j, 3]
            tau = gs[j, 4]
            u0, u1, u2 = u[j, 0], u[j, 1], u[j, 2]
            c0, c1, c2 = cc[j, 0], cc[j, 1], cc[j, 2]
            p0, p1, p2 = w1[j, 0], w1[j, 1], w1[j, 2]
            q0, q1, q2 = w2[j, 0], w2[j, 1], w2[j, 2]
            mc = m[c]
            # translation rows: λ_j1..3 = m_c (a_c − g) + Σ_k λ_k1..3
            ag0, ag1, ag2 = ACC[i, c, 0] - g[0], ACC[i, c, 1] - g[1], ACC[i, c, 2] - g[2]
            F0 = ag0 * mc + Fs[c, 0]
            F1 = ag1 * mc + Fs[c, 1]
            F2 = ag2 * mc + Fs[c, 2]
            lam[i, base], lam[i, base + 1], lam[i, base + 2] = F0, F1, F2
            # moment rows of body c (world)
            tu0, tu1, tu2 = u0 * tau, u1 * tau, u2 * tau
            x0, x1, x2 = _cross(c0, c1, c2, F0, F1, F2)
            D0 = ((tu0 - inert[c, 0]) + x0) - Ss[c, 0]
            D1 = ((tu1 - inert[c, 1]) + x1) - Ss[c, 1]
            D2 = ((tu2 - inert[c, 2]) + x2) - Ss[c, 2]
            r1 = p0 * D0 + p1 * D1 + p2 * D2
            r2 = q0 * D0 + q1 * D1 + q2 * D2
            l4 = (g22 * r1 - g12 * r2) * idet
            l5 = (g11 * r2 - g12 * r1) * idet
            lam[i, base + 3], lam[i, base + 4] = l4, l5
            mv0, mv1, mv2 = p0 * l4 + q0 * l5, p1 * l4 + q1 * l5, p2 * l4 + q2 * l5
            mom[i, j, 0], mom[i, j, 1], mom[i, j, 2] = -mv0, -mv1, -mv2
            mu0, mu1, mu2 = mv0 - D0, mv1 - D1, mv2 - D2
            res2 += 4.0 * (mu0 * mu0 + mu1 * mu1 + mu2 * mu2)
            n0 = (tu0 - Ns[c, 0]) - inert[c, 0]
            n1 = (tu1 - Ns[c, 1]) - inert[c, 1]
            n2 = (tu2 - Ns[c, 2]) - inert[c, 2]
            bb2 += (mc * mc) * (ag0 * ag0 + ag1 * ag1 + ag2 * ag2) + 4.0 * (
                n0 * n0 + n1 * n1 + n2 * n2
            )
            cf, ch = gs[j, 7], gs[j, 8]
            l6 = ((c0 + hv[j, 1, 0]) * F0 + (c1 + hv[j, 1, 1]) * F1 + (c2 + hv[j, 1, 2]) * F2) - (
                cf * l4 + ch * l5
            )
            lam[i, base + 5] = l6 - Ps[c]
            for k in range(3):
                Fs[c, k] = 0.0
                Ss[c, k] = 0.0
                Ns[c, k] = 0.0
            Ps[c] = 0.0
            if p >= 0:
                e0, e1, e2 = cp[j, 0], cp[j, 1], cp[j, 2]
                x0, x1, x2 = _cross(e0, e1, e2, F0, F1, F2)
                Ss[p, 0] += (tu0 + x0) - mv0
                Ss[p, 1] += (tu1 + x1) - mv1
                Ss[p, 2] += (tu2 + x2) - mv2
                Ns[p, 0] += tu0
                Ns[p, 1] += tu1
                Ns[p, 2] += tu2
                Ps[p] += (
                    (e0 + hv[j, 2, 0]) * F0 + (e1 + hv[j, 2, 1]) * F1 + (e2 + hv[j, 2, 2]) * F2
                ) + (gs[j, 9] * l4 + gs[j, 10] * l5)
                Fs[p, 0] += F0
                Fs[p, 1] += F1
                Fs[p, 2] += F2

            # ---- closing check: articulated-body elimination of δ, leaves first ----------
            # spatial inertia about the world origin, twist order (ω̇, v_O), plus children's
            J0, J1, J2 = J[c, 0], J[c, 1], J[c, 2]
            rc0, rc1, rc2 = r[c, 0], r[c, 1], r[c, 2]
            h0, h1, h2 = rc0 * mc, rc1 * mc, rc2 * mc
            hh = (h0, h1, h2)
            mrr = mc * (rc0 * rc0 + rc1 * rc1 + rc2 * rc2)
            for a in range(3):
                for bb in range(a, 3):
                    t = (
                        A[c, a, 0] * (J0 * A[c, bb, 0])
                        + A[c, a, 1] * (J1 * A[c, bb, 1])
                        + A[c, a, 2] * (J2 * A[c, bb, 2])
                    ) - hh[a] * r[c, bb]
                    if a == bb:
                        t += mrr
                    I6[a, bb] = t + S6[c, a, bb]
                    I6[bb, a] = I6[a, bb]
            # h̃ in the upper right block, h̃ᵀ in the lower left, m·I lower right
            I6[0, 3] = S6[c, 0, 3]
            I6[0, 4] = -h2 + S6[c, 0, 4]
            I6[0, 5] = h1 + S6[c, 0, 5]
            I6[1, 3] = h2 + S6[c, 1, 3]
            I6[1, 4] = S6[c, 1, 4]
            I6[1, 5] = -h0 + S6[c, 1, 5]
            I6[2, 3] = -h1 + S6[c, 2, 3]
            I6[2, 4] = h0 + S6[c, 2, 4]
            I6[2, 5] = S6[c, 2, 5]
            for a in range(3):
                for bb in range(3):
                    I6[3 + bb, a] = I6[a, 3 + bb]
            for a in range(3, 6):
                for bb in range(a, 6):
                    t = S6[c, a, bb]
                    if a == bb:
                        t += mc
                    I6[a, bb] = t
                    I6[bb, a] = t
            for a in range(6):
                for bb in range(a, 6):
                    S6[c, a, bb] = 0.0
            pw[0] = pA[c, 0] + mu0
            pw[1] = pA[c, 1] + mu1
            pw[2] = pA[c, 2] + mu2
            pw[3], pw[4], pw[5] = pA[c, 3], pA[c, 4], pA[c, 5]
            for a in range(6):
                pA[c, a] = 0.0
            # the exact null direction of the rotation rows, as a twist about the origin
            na0, na1, na2 = _cross(p0, p1, p2, q0, q1, q2)
            Oj0, Oj1, Oj2 = O[j, 0], O[j, 1], O[j, 2]
            x0, x1, x2 = _cross(Oj0, Oj1, Oj2, na0, na1, na2)
            s6[j, 0], s6[j, 1], s6[j, 2], s6[j, 3], s6[j, 4], s6[j, 5] = na0, na1, na2, x0, x1, x2
            # particular relative twist: Δω̇·w1 = −ρ_f, Δω̇·w2 = −ρ_h, Δv + Δω̇ × O_j = ρ_pos
            rf, rh = rho[j, 3], rho[j, 4]
            y1 = (g12 * rh - g22 * rf) * idet
            y2 = (g12 * rf - g11 * rh) * idet
            be0, be1, be2 = p0 * y1 + q0 * y2, p1 * y1 + q1 * y2, p2 * y1 + q2 * y2
            x0, x1, x2 = _cross(be0, be1, be2, Oj0, Oj1, Oj2)
            kap[j, 0], kap[j, 1], kap[j, 2] = be0, be1, be2
            kap[j, 3] = rho[j, 0] - x0
            kap[j, 4] = rho[j, 1] - x1
            kap[j, 5] = rho[j, 2] - x2
            # U = I6·s, Ik = I6·κ in one pass over I6
            sU = 0.0
            for a in range(6):
                t = 0.0
                tk = 0.0
                for bb in range(6):
                    t += I6[a, bb] * s6[j, bb]
                    tk += I6[a, bb] * kap[j, bb]
                U[a] = t
                Ik[a] = tk
                sU += s6[j, a] * t
            invD = 1.0 / sU
            Uk = 0.0
            sp = 0.0
            for a in range(6):
                Ud[j, a] = U[a] * invD
                Uk += U[a] * kap[j, a]
                sp += s6[j, a] * pw[a]
            cf_ = (Uk + sp) * invD
            coef[j] = cf_
            if p >= 0:
                # the parent's share: bias and articulated inertia (upper triangle only)
                for a in range(6):
                    pA[p, a] += (Ik[a] + pw[a]) - U[a] * cf_
                for a in range(6):
                    for bb in range(a, 6):
                        S6[p, a, bb] += I6[a, bb] - U[a] * Ud[j, bb]

        # ---- closing check, root first: δ and its norm -----------------------------------
        dq2 = 0.0
        for j in range(nh):
            p = parent[j]
            if p < 0:
                th = -coef[j]
                for a in range(6):
                    y[j, a] = kap[j, a] + s6[j, a] * th
            else:
                t = 0.0
                for a in range(6):
                    t += Ud[j, a] * y[p, a]
                th = -coef[j] - t
                for a in range(6):
                    y[j, a] = (y[p, a] + kap[j, a]) + s6[j, a] * th
            e0, e1, e2 = y[j, 0], y[j, 1], y[j, 2]
            x0, x1, x2 = _cross(e0, e1, e2, r[j, 0], r[j, 1], r[j, 2])
            da0, da1, da2 = y[j, 3] + x0, y[j, 4] + x1, y[j, 5] + x2
            dq2 += (da0 * da0 + da1 * da1 + da2 * da2) + 0.25 * (e0 * e0 + e1 * e1 + e2 * e2)
            if want_qddot:
                base = 7 * j
                qdd[i, base] = ACC[i, j, 0] + da0
                qdd[i, base + 1] = ACC[i, j, 1] + da1
                qdd[i, base + 2] = ACC[i, j, 2] + da2
                # Λ̈ + ½Gᵀ·Aᵀδω̇ = ½Gᵀ(ω̇(i) + Aᵀδω̇) − ¼|ω|²Λ
                t0, t1, t2 = _mtv(A, j, e0, e1, e2)
                x0 = 0.5 * (db[j, 0] + t0)
                x1 = 0.5 * (db[j, 1] + t1)
                x2 = 0.5 * (db[j, 2] + t2)
                l0, l1, l2, l3 = L[i, j, 0], L[i, j, 1], L[i, j, 2], L[i, j, 3]
                qw = 0.25 * ww[j]
                qdd[i, base + 3] = ((-l1 * x0 - l2 * x1) - l3 * x2) - qw * l0
                qdd[i, base + 4] = ((l0 * x0 - l3 * x1) + l2 * x2) - qw * l1
                qdd[i, base + 5] = ((l3 * x0 + l0 * x1) - l1 * x2) - qw * l2
                qdd[i, base + 6] = ((l1 * x1 - l2 * x0) + l0 * x2) - qw * l3

        # ---- finalize --------------------------------------------------------------------
        bb = np.sqrt(bb2)
        res[i] = np.sqrt(res2) / (bb if bb > 0 else 1.0)
        dr = np.sqrt(dres2)
        dres[i] = dr
        sc = np.sqrt(phi2) * np.sqrt(qq) + np.sqrt(zz2)
        drel[i] = dr / (sc if sc > 0 else 1.0)
        close[i] = np.sqrt(dq2) / max(np.sqrt(qq), gnorm)


# ---------------------------------------------------------------------------------------
# regressors
# ---------------------------------------------------------------------------------------
def regressors(geo, L, omega, omegadot, acc, force, moment):
    """The per-body regressors of SPEC §6, component-major (``fast.regressors``).

    geo : :func:`geometry`; L (n, nb, 4); omega, omegadot, acc, force, moment (n, nb, 3),
    world (force, moment: F_j, M_j on B_j, M_j about O_j).  Returns (x, y, W, t) with memory
    (nb, 3, n), (nb, 3, n), (nb, 3, 3, n), (nb, 3, n): a − g, F_i − Σ F_k,
    W(ω(i), ω̇(i)) and A_iᵀ[M_i + c_ii × F_i − Σ (M_k + c_ik × F_k)].
    """
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    x = np.empty((nb, 3, n))
    y = np.empty((nb, 3, n))
    t = np.empty((nb, 3, n))
    W = np.empty((nb, 3, 3, n))
    run(
        _regressors_samples, n,
        hv, g, kid_ptr, kid,
        _c(L), _c(omega), _c(omegadot), _c(acc), _c(force), _c(moment),
        x, y, W, t,
    )  # fmt: skip
    return x, y, W, t


@_njit()
def _regressors_samples(i0, i1, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM, x, y, W, t):
    """Samples i0:i1 of :func:`regressors`, in blocks of :data:`BLOCK` samples and body by
    body inside a block, so that only one body's 18 output rows are written at a time (few
    concurrent store streams into the component-major arrays) while the block's inputs stay
    in cache."""
    nb = L.shape[1]
    A = np.empty((nb, 3, 3))
    g0, g1, g2 = g[0], g[1], g[2]
    for k0 in range(i0, i1, BLOCK):
        for b in range(nb):
            _regressors_body(k0, min(i1, k0 + BLOCK), b, hv, g0, g1, g2, kid_ptr, kid,
                             L, Wm, Dm, ACC, FRC, MOM, x, y, W, t, A)  # fmt: skip


@_njit()
def _body_row(i, b, A, hv, g0, g1, g2, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM):
    """The regression rows of body b at sample i (SPEC §6), shared by :func:`regressors`
    and :func:`normal_statistics`: x = a − g (world), y = F_b − Σ F_k (world), the
    rotation right side t (body) and ω(i), ω̇(i) (body), as 15 scalars.  Fills A[b]."""
    _rot(L, i, b, A)
    x0, x1, x2 = ACC[i, b, 0] - g0, ACC[i, b, 1] - g1, ACC[i, b, 2] - g2
    F0, F1, F2 = FRC[i, b, 0], FRC[i, b, 1], FRC[i, b, 2]
    c0, c1, c2 = _mv(A, b, hv[b, 1, 0], hv[b, 1, 1], hv[b, 1, 2])
    z0, z1, z2 = _cross(c0, c1, c2, F0, F1, F2)
    tw0, tw1, tw2 = MOM[i, b, 0] + z0, MOM[i, b, 1] + z1, MOM[i, b, 2] + z2
    y0, y1, y2 = F0, F1, F2
    for q in range(kid_ptr[b], kid_ptr[b + 1]):
        k = kid[q]
        G0, G1, G2 = FRC[i, k, 0], FRC[i, k, 1], FRC[i, k, 2]
        y0, y1, y2 = y0 - G0, y1 - G1, y2 - G2
        c0, c1, c2 = _mv(A, b, hv[k, 2, 0], hv[k, 2, 1], hv[k, 2, 2])
        z0, z1, z2 = _cross(c0, c1, c2, G0, G1, G2)
        tw0 -= MOM[i, k, 0] + z0
        tw1 -= MOM[i, k, 1] + z1
        tw2 -= MOM[i, k, 2] + z2
    t0, t1, t2 = _mtv(A, b, tw0, tw1, tw2)
    e0, e1, e2 = _mtv(A, b, Wm[i, b, 0], Wm[i, b, 1], Wm[i, b, 2])
    d0, d1, d2 = _mtv(A, b, Dm[i, b, 0], Dm[i, b, 1], Dm[i, b, 2])
    return x0, x1, x2, y0, y1, y2, t0, t1, t2, e0, e1, e2, d0, d1, d2


@_njit()
def _regressors_body(i0, i1, b, hv, g0, g1, g2, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM,
                     x, y, W, t, A):  # fmt: skip
    """Body b at samples i0:i1 of :func:`regressors`."""
    for i in range(i0, i1):
        x0, x1, x2, y0, y1, y2, t0, t1, t2, e0, e1, e2, f0, f1, f2 = _body_row(
            i, b, A, hv, g0, g1, g2, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM
        )
        x[b, 0, i], x[b, 1, i], x[b, 2, i] = x0, x1, x2
        y[b, 0, i], y[b, 1, i], y[b, 2, i] = y0, y1, y2
        t[b, 0, i], t[b, 1, i], t[b, 2, i] = t0, t1, t2
        W[b, 0, 0, i], W[b, 1, 1, i], W[b, 2, 2, i] = f0, f1, f2
        W[b, 0, 2, i] = e1 * e2
        W[b, 0, 1, i] = -(e1 * e2)
        W[b, 1, 0, i] = e0 * e2
        W[b, 1, 2, i] = -(e0 * e2)
        W[b, 2, 1, i] = e0 * e1
        W[b, 2, 0, i] = -(e0 * e1)


# ---------------------------------------------------------------------------------------
# normal statistics of the identification, without the regressor arrays
# ---------------------------------------------------------------------------------------
#: samples per partial sum of :func:`normal_statistics` (fixed, so that the sums do not
#: depend on the number of threads)
STATS_BLOCK = 4096
#: per body: x·x, x·y, y·y per direction (9), WᵀW (9, row-major), Wᵀt (3), tᵀt (1)
N_STATS = 22


def normal_statistics(geo, L, omega, omegadot, acc, force, moment):
    """Σ over samples of the per-body products of the regressors of :func:`regressors`.

    Returns (nb, :data:`N_STATS`): for each body Σ x_d², Σ x_d·y_d, Σ y_d² (d = 1..3), ΣWᵀW
    (3×3, row-major), ΣWᵀt (3) and Σ|t|², summed per block of :data:`STATS_BLOCK` samples
    in the kernel and over the blocks, in order, here.  Same inputs as :func:`regressors`.
    """
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nblk = (n + STATS_BLOCK - 1) // STATS_BLOCK
    part = np.zeros((nblk, nb, N_STATS))
    run(
        _stats_blocks, nblk,
        hv, g, kid_ptr, kid,
        _c(L), _c(omega), _c(omegadot), _c(acc), _c(force), _c(moment),
        part,
        min_per_thread=max(1, MIN_PER_THREAD // STATS_BLOCK),
    )  # fmt: skip
    out = np.zeros((nb, N_STATS))
    for k in range(nblk):
        out += part[k]
    return out


@_njit()
def _stats_blocks(k0, k1, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM, part):
    """Blocks k0:k1 of :func:`normal_statistics` (one partial sum per block and body)."""
    n, nb = L.shape[0], L.shape[1]
    A = np.empty((nb, 3, 3))
    g0, g1, g2 = g[0], g[1], g[2]
    for k in range(k0, k1):
        i0 = k * STATS_BLOCK
        i1 = min(n, i0 + STATS_BLOCK)
        for b in range(nb):
            acc = np.zeros(N_STATS)
            for i in range(i0, i1):
                x0, x1, x2, y0, y1, y2, t0, t1, t2, e0, e1, e2, d0, d1, d2 = _body_row(
                    i, b, A, hv, g0, g1, g2, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM
                )
                acc[0] += x0 * x0
                acc[1] += x1 * x1
                acc[2] += x2 * x2
                acc[3] += x0 * y0
                acc[4] += x1 * y1
                acc[5] += x2 * y2
                acc[6] += y0 * y0
                acc[7] += y1 * y1
                acc[8] += y2 * y2
                # W = [[ω̇1, −ω2ω3, ω2ω3], [ω1ω3, ω̇2, −ω1ω3], [−ω1ω2, ω1ω2, ω̇3]]
                p23, p13, p12 = e1 * e2, e0 * e2, e0 * e1
                W00, W01, W02 = d0, -p23, p23
                W10, W11, W12 = p13, d1, -p13
                W20, W21, W22 = -p12, p12, d2
                a00 = W00 * W00 + W10 * W10 + W20 * W20
                a01 = W00 * W01 + W10 * W11 + W20 * W21
                a02 = W00 * W02 + W10 * W12 + W20 * W22
                a11 = W01 * W01 + W11 * W11 + W21 * W21
                a12 = W01 * W02 + W11 * W12 + W21 * W22
                a22 = W02 * W02 + W12 * W12 + W22 * W22
                acc[9] += a00
                acc[10] += a01
                acc[11] += a02
                acc[12] += a01
                acc[13] += a11
                acc[14] += a12
                acc[15] += a02
                acc[16] += a12
                acc[17] += a22
                acc[18] += W00 * t0 + W10 * t1 + W20 * t2
                acc[19] += W01 * t0 + W11 * t1 + W21 * t2
                acc[20] += W02 * t0 + W12 * t1 + W22 * t2
                acc[21] += t0 * t0 + t1 * t1 + t2 * t2
            for q in range(N_STATS):
                part[k, b, q] = acc[q]

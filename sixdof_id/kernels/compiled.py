"""The compiled backend of the kernels (numba; optional ``[jit]`` extra), STYLE §13.

Importing this module without numba raises ImportError;
:func:`~sixdof_id.wrench.structured.select_backend`
and ``wrench.structured.jit_module`` import it lazily, only for solves large enough to pay
for it, and fall back to :mod:`sixdof_id.kernels.numpy` otherwise.
``sixdof_id.kernels.jit`` is another name of this module.

Nothing here restates the physics.  The per-sample kernels of :mod:`sixdof_id.kernels.body`
and :mod:`sixdof_id.kernels.dot_form` are compiled as they are written: the element
arithmetic of :mod:`sixdof_id.kernels.ops` gets a plain numba implementation
(``numba.extending.overload``), every other function is compiled from its own source.
This module adds only the loops over samples and threads:

* :func:`dot_form` — ``dot_form.dot_samples`` over every sample (λ sweep, residuals, rank,
  data check, closing elimination, hinge constraint moments);
* :func:`data_rows` — ``dot_form.data_rows_samples`` over every sample (``check``'s hinge
  rows Φ_q·q̈ − ζ, ``dot`` or ``paper``, with their optional term scale);
* :func:`regressors` — the per-body regressors x, y, W, t of SPEC §6
  (``body.regression_rows``: ``wrench_balance``, ``euler_regressor``);
* :func:`normal_statistics` — their per-body sums of products, without the regressor arrays.

All read the measured arrays directly (Λ, world ω and ω̇, a, F, M; sample-major
(n, nb, k), C order) and compute A(Λ) (Eq. 24) and ω(i), ω̇(i) on the fly.  The robot enters
as flat arrays (:func:`geometry`).  Errors follow numpy (a division by zero gives ±inf/NaN,
which the caller detects through the rank).  The only fast-math licence is ``contract``
(a·b + c may become one fused multiply-add), so results agree with the numpy backend to
rounding (≈1e-15 relative).

Threads: :func:`run` splits the samples into contiguous ranges, one per thread
(:func:`n_threads`: the usable CPUs, at most one per :data:`MIN_PER_THREAD` samples, or
``SIXDOF_ID_JIT_THREADS``).  The kernels release the GIL (``nogil=True``) and write disjoint
rows, and the normal statistics are summed per fixed block of :data:`STATS_BLOCK` samples,
so every result is bit-for-bit the same for any number of threads.  Plain Python threads
are used instead of numba's ``parallel=True``: no OpenMP/TBB threading layer, and a single
compiled version of each kernel.

Compilation: every kernel is ``njit(cache=True)``; the machine code is written to one
folder per version of the kernel source (:mod:`sixdof_id.kernels.cache`: under
``SIXDOF_ID_CACHE_DIR``, ``$NUMBA_CACHE_DIR/sixdof-id`` or ``~/.cache/sixdof-id``) and
loaded from there by every later process, clone and install of that source: only the very
first run on a machine pays the compile (about 3 CPU-minutes for the solve kernels), a
later process about 0.85 CPU-s to import numba and load them.  Where that folder is not
writable numba's own locators apply (``__pycache__``, its user-wide cache), and where no
cache folder is writable the kernels are compiled without a cache; numba's warnings about
the cache are silenced.
"""

from __future__ import annotations

import threading
import warnings

import numba
import numpy as np
from numba.core.errors import NumbaWarning
from numba.extending import overload

from sixdof_id.core.threads import usable_threads
from sixdof_id.kernels import body as body_kernels
from sixdof_id.kernels import cache as kernel_cache
from sixdof_id.kernels import dot_form as dot_kernel
from sixdof_id.kernels import ops
from sixdof_id.kernels.numpy import (
    geometry,
    regressor_arrays,
    sample_major_outputs,
    work_arrays,
)

__all__ = [
    "data_rows", "dot_form", "geometry", "normal_statistics", "regressors", "run", "n_threads",
]  # fmt: skip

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

    kernel_cache.install()  # the source-keyed cache folder (kernels.cache)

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
    most one per :data:`MIN_PER_THREAD` samples (``core.threads.usable_threads``)."""
    return usable_threads(THREADS_ENV, n, MIN_PER_THREAD)


def run(
    kernel, n: int, *args, min_per_thread: int | None = None, per_thread=None, after=()
) -> None:
    """kernel(i0, i1, *args) over the ranges of 0:n of :func:`n_threads` threads (at most
    one thread per ``min_per_thread`` units, default :data:`MIN_PER_THREAD` samples).

    The kernels are compiled with ``nogil=True`` and write disjoint rows of their outputs,
    so the threads run in parallel and the results do not depend on their number.  Plain
    Python threads, created per call: no numba threading layer, fork- and thread-safe.
    per_thread : a callable whose result is passed after ``args``, a fresh one for each
    thread (work arrays); ``after``: arguments passed last (the outputs).  The first call
    for a new signature compiles it (or loads it from the cache): a zero-length call in this
    thread, with numba's warnings (the cache, IR assumptions) silenced, before any worker.
    """

    def extra():
        return ((), ()) if per_thread is None else ((per_thread(),), ())

    # a zero-length call compiles (or loads) any new signature (e.g. read-only inputs)
    # here, in this thread, with numba's warnings silenced, not in the workers
    name = kernel.py_func.__name__
    if not kernel.signatures:
        kernel_cache.note_cold_compile(name)  # says so on stderr when nothing is cached
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NumbaWarning)
        for _ in range(8):
            try:
                kernel(0, 0, *args, *extra()[0], *after)
                break
            except OSError:  # the cache folder turned unwritable: numba keeps the
                continue  # compiled code before it saves it, so the next try goes on
    kernel_cache.mark_ready(name)
    t = n_threads(n if min_per_thread is None else n * MIN_PER_THREAD // min_per_thread)
    if t == 1:
        kernel(0, n, *args, *extra()[0], *after)
        return
    bounds = [n * k // t for k in range(t + 1)]
    errors: list[BaseException] = []

    def work(i0, i1):
        try:
            kernel(i0, i1, *args, *extra()[0], *after)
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
# the shared kernels, compiled from their own source
# ---------------------------------------------------------------------------------------
def _compile_as_written(fn, inline="always"):
    """Register fn's own source as its numba implementation (for calls from compiled code),
    inlined into the caller (numba IR), so that no array argument is passed at run time;
    ``inline="never"``: compiled once as a function of its own (for a large kernel called
    once per sample, whose copies would multiply the compile time)."""
    names = fn.__code__.co_varnames[: fn.__code__.co_argcount]
    ns = {"_fn": fn}
    exec(f"def typer({', '.join(names)}):\n    return _fn", ns)  # same signature as fn
    overload(fn, jit_options=dict(_OPTS), inline=inline)(ns["typer"])


@overload(ops.mul, inline="always")
def _mul(a, b):
    return lambda a, b: a * b


@overload(ops.add, inline="always")
def _add(a, b):
    return lambda a, b: a + b


@overload(ops.sub, inline="always")
def _sub(a, b):
    return lambda a, b: a - b


@overload(ops.positive_or_one, inline="always")
def _positive_or_one(x):
    return lambda x: x if x > 0 else 1.0


for _fn in (*ops.COMPOSITES, *body_kernels.KERNELS, *dot_kernel.KERNELS):
    _compile_as_written(_fn)
for _fn in dot_kernel.CALLED_KERNELS:
    _compile_as_written(_fn, inline="never")


# ---------------------------------------------------------------------------------------
# geometry
# ---------------------------------------------------------------------------------------
def _c(a):
    return np.ascontiguousarray(a, dtype=np.float64)


# ---------------------------------------------------------------------------------------
# the dot-form kernel
# ---------------------------------------------------------------------------------------
def dot_form(
    geo, L, omega, omegadot, acc, moment, *, rank_rtol, gnorm, want_qddot=False, chunk=None
):
    """Every output of ``wrench.structured.multipliers_and_closing`` (``dot`` form) at every sample.

    geo : :func:`geometry`.  L : (n, nb, 4) unit Λ; omega, omegadot : (n, nb, 3) world ω, ω̇;
    acc : (n, nb, 3) centroid accelerations, world; moment : (n, nb, 3) measured M_j, world.
    rank_rtol : relative σ of a hinge's [w1 w2] below which it loses rank; gnorm : the floor
    of the closing-check denominator (‖g‖).  Returns a dict of arrays: lam (n, 6·nh),
    moment (n, nh, 3), res, smin, close, dres, drel (n,), rank_def (n,) int64 and qdd
    (n, 7·nb) or None.  ``chunk`` (the numpy backend's block size) does not apply here.
    """
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nh = parent.shape[0]
    outs = sample_major_outputs(n, nb, nh, want_qddot)  # qdd (0, 7·nb) when not wanted
    args = (
        parent, hv, hs, m, J, g,
        _c(L), _c(omega), _c(omegadot), _c(acc), _c(moment),
        float(rank_rtol), float(gnorm), bool(want_qddot),
    )  # fmt: skip
    run(_dot_samples, n, *args, per_thread=lambda: work_arrays(nb, nh), after=outs)
    return dict(zip(dot_kernel.OUTPUTS, outs[:-1] + (outs[-1] if want_qddot else None,),
                    strict=True))  # fmt: skip


#: ``dot_form.dot_samples`` compiled from its own source
_dot_samples = _njit()(dot_kernel.dot_samples)


def data_rows(geo, L, omega, omegadot, acc, *, paper=False, term_scale=False, chunk=None):
    """Φ_q·q̈ − ζ of every hinge row at every sample (``check``'s data rows): the dict of
    ``kernels.numpy.data_rows`` (same arguments; ``chunk`` does not apply here), from
    ``dot_form.data_rows_samples`` compiled from its own source."""
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    nh = parent.shape[0]
    rows = np.empty((n, 6 * nh))
    scale = np.empty((n if term_scale else 0, 6 * nh))
    fro, zn, dres, drel = (np.empty(n) for _ in range(4))
    args = (parent, hv, hs, _c(L), _c(omega), _c(omegadot), _c(acc), bool(paper), bool(term_scale))
    outs = (rows, scale, fro, zn, dres, drel)
    run(_data_rows_samples, n, *args, per_thread=lambda: work_arrays(nb, nh), after=outs)
    outs = (rows, scale if term_scale else None, fro, zn, dres, drel)
    return dict(zip(dot_kernel.DATA_ROWS_OUTPUTS, outs, strict=True))


#: ``dot_form.data_rows_samples`` compiled from its own source
_data_rows_samples = _njit()(dot_kernel.data_rows_samples)


# ---------------------------------------------------------------------------------------
# regressors
# ---------------------------------------------------------------------------------------
def regressors(geo, L, omega, omegadot, acc, force, moment, chunk=None):
    """The per-body regressors of SPEC §6, component-major (``wrench.structured.regressors``).

    geo : :func:`geometry`; L (n, nb, 4); omega, omegadot, acc, force, moment (n, nb, 3),
    world (force, moment: F_j, M_j on B_j, M_j about O_j).  Returns (x, y, W, t) with memory
    (nb, 3, n), (nb, 3, n), (nb, 3, 3, n), (nb, 3, n): a − g, F_i − Σ F_k,
    W(ω(i), ω̇(i)) and A_iᵀ[M_i + c_ii × F_i − Σ (M_k + c_ik × F_k)].
    """
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    n, nb = L.shape[:2]
    x, y, W, t = regressor_arrays(nb, n)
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
    for k0 in range(i0, i1, BLOCK):
        for b in range(nb):
            for i in range(k0, min(i1, k0 + BLOCK)):
                xv, yv, tv, Wv = body_kernels.regression_rows(
                    i, b, A, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM
                )
                for r in range(3):
                    x[b, r, i] = xv[r]
                    y[b, r, i] = yv[r]
                    t[b, r, i] = tv[r]
                    for k in range(3):
                        W[b, r, k, i] = Wv[3 * r + k]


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
    for k in range(k0, k1):
        i0 = k * STATS_BLOCK
        i1 = min(n, i0 + STATS_BLOCK)
        for b in range(nb):
            acc = np.zeros(N_STATS)
            for i in range(i0, i1):
                xv, yv, tv, Wv = body_kernels.regression_rows(
                    i, b, A, hv, g, kid_ptr, kid, L, Wm, Dm, ACC, FRC, MOM
                )
                for r in range(3):
                    acc[r] += xv[r] * xv[r]
                    acc[3 + r] += xv[r] * yv[r]
                    acc[6 + r] += yv[r] * yv[r]
                # WᵀW (row-major), Wᵀt, |t|²
                for a in range(3):
                    for c in range(3):
                        acc[9 + 3 * a + c] += (Wv[a] * Wv[c] + Wv[3 + a] * Wv[3 + c]) + Wv[
                            6 + a
                        ] * Wv[6 + c]
                    acc[18 + a] += (Wv[a] * tv[0] + Wv[3 + a] * tv[1]) + Wv[6 + a] * tv[2]
                acc[21] += (tv[0] * tv[0] + tv[1] * tv[1]) + tv[2] * tv[2]
            for q in range(N_STATS):
                part[k, b, q] = acc[q]

"""The native backend of the kernels: C, compiled when the package is installed (issue 17).

The per-sample kernels of :mod:`sixdof_id.kernels.body` and
:mod:`sixdof_id.kernels.dot_form`, and three more loops over samples, written in C with the
same operations in the same order as their numpy forms (``kernels/csrc``), built by
``setup.py`` as the extension ``sixdof_id.kernels._native`` with ``-ffp-contract=off``: the
results agree with numpy to rounding, and to the last bit where both form the same
operations (tests/test_native.py).  There is nothing to compile at run time and no import
beyond the standard library's ``ctypes``: a fresh process pays about a millisecond to load
it, where numba (the ``[jit]`` extra, :mod:`sixdof_id.kernels.compiled`) pays about a
CPU-second to import and load its cache, and minutes on its first compile.

* :func:`dot_form`, :func:`data_rows`, :func:`regressors`, :func:`normal_statistics`: those
  of :mod:`sixdof_id.kernels.compiled` (same arguments, same arrays returned;
  ``dot_form.c``, ``regressors.c``, ``body.h``);
* :func:`torque_regressor`: ``models.joint_tree.torque_regressor`` (``joint_tree.c``);
* :func:`sosfilt`: the second-order-section recursion of ``kernels.filters``
  (``sosfilt.c``);
* :func:`json_records`: the record assembly of ``wrench.solve``'s JSON writer
  (``json_records.c``).

Every wrapper checks the shapes the C indexes by (ValueError, never a read past an
array).  The extension is optional: where the install found no C compiler, importing this
module raises ImportError and the callers (``kernels.choice.native_module``) fall back to
numpy and scipy.  So does a library built from other C sources than those beside this file
(a checkout edited since its build; ``kernels.source_hash``).  ``SIXDOF_ID_NATIVE=0`` turns
the native kernels off.  ctypes releases the GIL for every call, so :func:`run` splits a
long record into contiguous sample ranges on :func:`n_threads` threads; each writes its own
rows, and the normal statistics are summed per fixed block of :data:`STATS_BLOCK` samples,
so every result is bit-for-bit the same for any number of threads.
"""

from __future__ import annotations

import ctypes
import threading
from pathlib import Path

import numpy as np

from sixdof_id.core.threads import usable_threads
from sixdof_id.kernels import _native  # ImportError where the extension was not built
from sixdof_id.kernels import dot_form as dot_kernel
from sixdof_id.kernels.numpy import geometry, regressor_arrays, sample_major_outputs
from sixdof_id.kernels.source_hash import source_hash

__all__ = [
    "data_rows", "dot_form", "geometry", "json_records", "normal_statistics", "regressors",
    "n_threads", "sosfilt", "torque_regressor",
]  # fmt: skip

#: environment variable: the threads of the native sample loops (default: the CPUs this
#: process may run on); ``1`` runs them in the calling thread
THREADS_ENV = "SIXDOF_ID_NATIVE_THREADS"
#: fewest samples per thread (smaller calls run in fewer threads)
MIN_PER_THREAD = 8192
#: samples per partial sum of :func:`normal_statistics` (fixed: the sums do not depend on
#: the number of threads); the same block as the compiled backend's
STATS_BLOCK = 4096
#: per body: x·x, x·y, y·y per direction (9), WᵀW (9, row-major), Wᵀt (3), tᵀt (1)
N_STATS = 22

_lib = ctypes.CDLL(_native.__file__)


def _check_build() -> None:
    """ImportError where the library was built from other C sources than those beside
    this file (a checkout whose C changed since its last build: rebuild it)."""
    csrc = Path(__file__).parent / "csrc"
    try:
        fn = _lib.sx_source_hash
    except AttributeError:
        built = None
    else:
        fn.restype = ctypes.c_char_p
        built = fn().decode()
    if built is None or (csrc.is_dir() and built != source_hash(csrc)):
        raise ImportError(
            f"the native kernels ({_native.__file__}) were built from other C sources than "
            f"{csrc}; rebuild them: pip install -e . (or make test)"
        )


_check_build()
_I64 = ctypes.c_int64
_I32 = ctypes.c_int32
_F64 = ctypes.c_double
_P = ctypes.c_void_p


def _declare(name, *argtypes):
    fn = getattr(_lib, name)
    fn.argtypes = argtypes
    fn.restype = ctypes.c_int
    return fn


_dot_samples = _declare(
    "sx_dot_samples", _I64, _I64, _I64, _I64, *[_P] * 11, _F64, _F64, _I32, *[_P] * 9
)
_data_rows_samples = _declare(
    "sx_data_rows_samples", _I64, _I64, _I64, _I64, *[_P] * 7, _I32, _I32, *[_P] * 6
)
_regressors_samples = _declare("sx_regressors_samples", _I64, _I64, _I64, _I64, *[_P] * 14)
_stats_blocks = _declare("sx_stats_blocks", _I64, _I64, _I64, _I64, _I64, *[_P] * 11)
_json_records = _declare(
    "sx_json_records", ctypes.c_char_p, _I64, ctypes.c_char_p, _I64, _I64, _I64,
    ctypes.c_char_p, _P, _P, _I64, _P, _I64,
)  # fmt: skip
_json_records.restype = ctypes.c_int64
_sosfilt = _declare("sx_sosfilt", _I64, _I64, _I64, _P, _P, _P, _P)
_torque_regressor = _declare("sx_torque_regressor", _I64, _I64, _I64, *[_P] * 9, _I64, *[_P] * 6)


def n_threads(n: int) -> int:
    """Threads for a call on n samples: :data:`THREADS_ENV`, else the usable CPUs, and at
    most one per :data:`MIN_PER_THREAD` samples (``core.threads.usable_threads``)."""
    return usable_threads(THREADS_ENV, n, MIN_PER_THREAD)


def _ptr(a) -> int | None:
    """The data address of a C-contiguous array (None for None)."""
    return None if a is None else a.ctypes.data


def _c(a, dtype=np.float64) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=dtype)


def run(kernel, n: int, head: tuple, tail: tuple, min_per_thread: int = MIN_PER_THREAD):
    """kernel(i0, i1, *head, *tail) over the ranges of 0:n, one per thread (at most one
    thread per ``min_per_thread`` units); raises MemoryError if a kernel could not allocate
    its scratch."""
    t = n_threads(n * MIN_PER_THREAD // max(1, min_per_thread))
    bounds = [n * k // t for k in range(t + 1)]
    codes = [0] * t

    def work(k):
        codes[k] = kernel(bounds[k], bounds[k + 1], *head, *tail)

    threads = [threading.Thread(target=work, args=(k,), daemon=True) for k in range(1, t)]
    for th in threads:
        th.start()
    work(0)
    for th in threads:
        th.join()
    if any(codes):
        raise MemoryError("the native kernels could not allocate their work arrays")


def _check_output(a, dtype, what: str) -> None:
    """ValueError unless ``a`` is a writeable C-contiguous array of ``dtype`` (an array the
    C writes into)."""
    if not (a.dtype == dtype and a.flags.c_contiguous and a.flags.writeable):
        raise ValueError(f"{what} must be a writeable C-contiguous {np.dtype(dtype)} array")


def _in_tree_order(parent: np.ndarray) -> bool:
    """Whether every parent index lies in −1..j−1 (the C recursions read parents first)."""
    return not ((parent < -1) | (parent >= np.arange(len(parent)))).any()


def _inputs(L, *vectors):
    """Λ (n, nb, 4) and the world vectors (n, nb, 3) as C-contiguous float64, their shapes
    checked: the C kernels index them by n and nb, so a mismatch would read past an array
    (ValueError instead)."""
    L = _c(L)
    if L.ndim != 3 or L.shape[2] != 4:
        raise ValueError(f"expected Λ of shape (n, n_bodies, 4), got {L.shape}")
    out = [L]
    for v in vectors:
        v = _c(v)
        if v.shape != L.shape[:2] + (3,):
            raise ValueError(f"expected arrays of shape {L.shape[:2] + (3,)}, got {v.shape}")
        out.append(v)
    return tuple(out)


def _geometry(geo, nb: int) -> tuple:
    """The robot arrays of ``kernels.numpy.geometry`` as the C kernels read them, their
    shapes and the tree order checked (ValueError): one inner hinge per body (nh = nb),
    parent[j] < j."""
    parent, hv, hs, m, J, g, kid_ptr, kid = geo
    parent = _c(parent, np.int64)
    nh = len(parent)
    arrays = (parent, _c(hv), _c(hs), _c(m), _c(J), _c(g), _c(kid_ptr, np.int64),
              _c(kid, np.int64))  # fmt: skip
    kid_ptr, kid = arrays[6], arrays[7]
    shapes = ((nh,), (nh, 6, 3), (nh, 2), (nb,), (nb, 3), (3,), (nb + 1,), kid.shape)
    if (nh != nb or any(a.shape != sh for a, sh in zip(arrays, shapes, strict=True))
            or kid.ndim != 1 or kid_ptr[0] != 0 or (np.diff(kid_ptr) < 0).any()
            or kid_ptr[-1] != len(kid) or ((kid < 0) | (kid >= nb)).any()):  # fmt: skip
        raise ValueError(f"the robot arrays do not describe a tree of {nb} bodies")
    if not _in_tree_order(parent):
        raise ValueError("the robot arrays are not in tree order (parent[j] < j)")
    return arrays


# ---------------------------------------------------------------------------------------
# the dot-form kernel
# ---------------------------------------------------------------------------------------
def dot_form(
    geo, L, omega, omegadot, acc, moment, *, rank_rtol, gnorm, want_qddot=False, chunk=None
):
    """Every output of ``wrench.structured.multipliers_and_closing`` (``dot`` form) at every
    sample: ``kernels.compiled.dot_form`` (same arguments and dict; ``chunk`` does not apply)."""
    data = _inputs(L, omega, omegadot, acc, moment)
    n, nb = data[0].shape[:2]
    parent, hv, hs, m, J, g, kid_ptr, kid = _geometry(geo, nb)
    outs = sample_major_outputs(n, nb, nb, want_qddot, qdd_rows=None)
    keep = (parent, hv, hs, m, J, g, *data)
    head = (nb, nb, *map(_ptr, keep), float(rank_rtol), float(gnorm), int(bool(want_qddot)))
    run(_dot_samples, n, head, tuple(map(_ptr, outs)))
    return dict(zip(dot_kernel.OUTPUTS, outs, strict=True))


def data_rows(geo, L, omega, omegadot, acc, *, paper=False, term_scale=False, chunk=None):
    """Φ_q·q̈ − ζ of every hinge row at every sample: the dict of ``kernels.numpy.data_rows``
    (same arguments; ``chunk`` does not apply)."""
    data = _inputs(L, omega, omegadot, acc)
    n, nb = data[0].shape[:2]
    parent, hv, hs = _geometry(geo, nb)[:3]
    nh = nb
    rows = np.empty((n, 6 * nh))
    scale = np.empty((n, 6 * nh)) if term_scale else None
    fro, zn, dres, drel = (np.empty(n) for _ in range(4))
    keep = (parent, hv, hs, *data)
    head = (nb, nh, *map(_ptr, keep), int(bool(paper)), int(bool(term_scale)))
    outs = (rows, scale, fro, zn, dres, drel)
    run(_data_rows_samples, n, head, tuple(map(_ptr, outs)))
    return dict(zip(dot_kernel.DATA_ROWS_OUTPUTS, outs, strict=True))


# ---------------------------------------------------------------------------------------
# regressors and their normal statistics
# ---------------------------------------------------------------------------------------
def regressors(geo, L, omega, omegadot, acc, force, moment, chunk=None):
    """(x, y, W, t) of every body with memory (nb, 3, n), (nb, 3, n), (nb, 3, 3, n),
    (nb, 3, n): ``kernels.compiled.regressors`` (same arguments; ``chunk`` does not apply)."""
    data = _inputs(L, omega, omegadot, acc, force, moment)
    n, nb = data[0].shape[:2]
    parent, hv, hs, m, J, g, kid_ptr, kid = _geometry(geo, nb)
    x, y, W, t = regressor_arrays(nb, n)
    keep = (hv, g, kid_ptr, kid, *data)
    run(_regressors_samples, n, (n, nb, *map(_ptr, keep)), tuple(map(_ptr, (x, y, W, t))))
    return x, y, W, t


def normal_statistics(geo, L, omega, omegadot, acc, force, moment):
    """Σ over samples of the per-body products of the regressors of :func:`regressors`:
    (nb, :data:`N_STATS`), as ``kernels.compiled.normal_statistics`` (summed per block of
    :data:`STATS_BLOCK` samples in C, and over the blocks, in order, here)."""
    data = _inputs(L, omega, omegadot, acc, force, moment)
    n, nb = data[0].shape[:2]
    parent, hv, hs, m, J, g, kid_ptr, kid = _geometry(geo, nb)
    nblk = (n + STATS_BLOCK - 1) // STATS_BLOCK
    part = np.zeros((nblk, nb, N_STATS))
    keep = (hv, g, kid_ptr, kid, *data)
    head = (n, nb, STATS_BLOCK, *map(_ptr, keep))
    run(_stats_blocks, nblk, head, (part.ctypes.data,), max(1, MIN_PER_THREAD // STATS_BLOCK))
    out = np.zeros((nb, N_STATS))
    for k in range(nblk):
        out += part[k]
    return out


# ---------------------------------------------------------------------------------------
# JSON records (the writer of wrench.solve.SolveResult.write_json)
# ---------------------------------------------------------------------------------------
def json_records(times: bytes, values: bytes, n: int, k: int, lit: bytes, off, slot, out):
    """The JSON records of n samples into ``out`` (uint8, C-contiguous); returns the number
    of bytes written.

    times, values : JSON arrays of the n sample times and the n·k values (sample-major), as
    orjson writes them.  The records of a sample are lit[off[s]:off[s + 1]] for s = 0..nslot
    with slot s between segments s and s + 1: the time (slot −1) or value slot[s] of the
    sample.  Raises ValueError if ``out`` is too small or the arrays do not hold n and n·k
    numbers, MemoryError if the scratch could not be allocated."""
    off = _c(off, np.int64)
    slot = _c(slot, np.int64)
    _check_output(out, np.uint8, "out")
    w = _json_records(times, len(times), values, len(values), n, k, lit, off.ctypes.data,
                      slot.ctypes.data, len(slot), out.ctypes.data, out.size)  # fmt: skip
    if w == -1:
        raise MemoryError("the JSON writer could not allocate its scratch")
    if w == -2:
        raise ValueError("the JSON records do not fit the output buffer")
    if w < 0:
        raise ValueError(f"expected JSON arrays of {n} and {n * k} numbers")
    return int(w)


# ---------------------------------------------------------------------------------------
# IIR filtering (kernels.filters)
# ---------------------------------------------------------------------------------------
def sosfilt(sos, x, zi):
    """y = the sections ``sos`` (nsec, 6; a0 = 1) run along axis 0 of x (n, m) from the
    states zi (m, nsec, 2), which are updated in place (scipy.signal.sosfilt's direct form
    II transposed, same operations); returns y (n, m)."""
    sos = _c(sos)
    x = _c(x)
    _check_output(zi, np.float64, "zi")
    n, m = x.shape
    if zi.shape != (m, len(sos), 2):
        raise ValueError(f"zi must have shape {(m, len(sos), 2)}, got {zi.shape}")
    y = np.empty_like(x)
    _sosfilt(n, m, len(sos), sos.ctypes.data, x.ctypes.data, zi.ctypes.data, y.ctypes.data)
    return y


# ---------------------------------------------------------------------------------------
# the joint-torque regressor (models.joint_tree.torque_regressor)
# ---------------------------------------------------------------------------------------
def torque_regressor(tree_arrays: tuple, q, qd, qdd, out) -> None:
    """The joint-torque regressor of every sample into ``out`` (n, nl, 10·nl), C-contiguous
    float64 (``models.joint_tree.torque_regressor``, the same operations sample by sample).

    tree_arrays : (parent, revolute (nl,) int64; axis (nl, 3); C0, C1, C2 (nl, 3, 3); t,
    C0·a (nl, 3); −g (3,); the pairs K, I (P,) int64), from ``joint_tree._native_arrays``.
    q, qd, qdd : (n, nl)."""
    _check_output(out, np.float64, "out")
    parent, revolute, axis, C0, C1, C2, t, ca, minus_g, K, I = tree_arrays
    nl = len(parent)
    data = tuple(_c(a) for a in (q, qd, qdd))
    n = data[0].shape[0]
    if any(a.shape != (n, nl) for a in data):
        raise ValueError(f"expected q, qd and qdd of shape (n, {nl})")
    if out.shape != (n, nl, 10 * nl):
        raise ValueError(f"out must have shape {(n, nl, 10 * nl)}, got {out.shape}")
    ints = tuple(_c(a, np.int64) for a in (parent, revolute))
    floats = tuple(_c(a) for a in (axis, C0, C1, C2, t, ca, minus_g))
    pairs = (_c(K, np.int64), _c(I, np.int64))
    shapes = ((nl,),) * 2 + ((nl, 3), *((nl, 3, 3),) * 3, (nl, 3), (nl, 3), (3,))
    if any(a.shape != sh for a, sh in zip(ints + floats, shapes, strict=True)) or (
        not _in_tree_order(ints[0])
    ) or pairs[0].shape != pairs[1].shape or (
        len(pairs[0]) and (min(pairs[0].min(), pairs[1].min()) < 0
                           or max(pairs[0].max(), pairs[1].max()) >= nl)
    ):  # fmt: skip
        raise ValueError(f"the tree arrays do not describe a tree of {nl} joints")
    head = (nl, *map(_ptr, ints + floats), len(pairs[0]), *map(_ptr, pairs + data))
    run(_torque_regressor, n, head, (out.ctypes.data,))

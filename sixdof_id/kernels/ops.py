"""Element arithmetic shared by the numpy and the compiled backend (STYLE §13).

Every per-sample kernel of :mod:`sixdof_id.kernels` is written once, with these functions,
over "scalars" that are either

* Python/numpy floats and numpy arrays over a block of samples (the numpy backend,
  :mod:`sixdof_id.kernels.numpy`: the same formula, vectorized), or
* float64 scalars inside a compiled loop over samples (the compiled backend,
  :mod:`sixdof_id.kernels.compiled`, which registers a plain numba implementation of each
  function here with ``numba.extending.overload``).

In Python the primitives fold exact zeros and ±1 of *constants* (floats, e.g. a hinge axis
e3 or a lever (l/2, 0, 0) of the robot geometry), so a sparse geometry costs no array
operations; in compiled code that folding is left to the compiler.  Vectors are 3-tuples;
a rotation matrix A is read from an array ``A[b, r, k]`` (row r, column k).  Data-dependent
choices go through :func:`positive_or_one` (a branch in compiled code, ``np.where`` on
arrays); ``np.sqrt``, ``np.maximum`` and ``np.minimum`` work on both.
"""

from __future__ import annotations

import numpy as np


def _times_constant(x, c):
    """x·c for a float constant c, with its exact 0 and ±1 folded."""
    if c == 0.0:
        return 0.0
    if c == 1.0:
        return x
    if c == -1.0:
        return -x
    return x * c


def mul(a, b):
    """a·b, with exact 0 and ±1 of float operands folded."""
    if isinstance(a, float):
        if isinstance(b, float) and a != 0.0:
            return a * b
        return _times_constant(b, a)
    if isinstance(b, float):
        return _times_constant(a, b)
    return a * b


def add(a, b):
    """a + b, with an exact 0 of a float operand folded."""
    if isinstance(a, float):
        if a == 0.0:
            return b
        if isinstance(b, float):
            return a + b
    elif isinstance(b, float) and b == 0.0:
        return a
    return a + b


def sub(a, b):
    """a − b, with an exact 0 of a float operand folded."""
    if isinstance(b, float):
        if b == 0.0:
            return a
        if isinstance(a, float):
            return a - b
    elif isinstance(a, float) and a == 0.0:
        return -b
    return a - b


def positive_or_one(x):
    """x where x > 0, else 1 (a safe denominator)."""
    return np.where(x > 0, x, 1.0)


#: the primitives: the compiled backend gives each a plain implementation
PRIMITIVES = (mul, add, sub, positive_or_one)


# ---------------------------------------------------------------------------------------
# composites (compiled as they are, over the primitives)
# ---------------------------------------------------------------------------------------
def dot3(a, b):
    """a·b of two 3-vectors."""
    return add(add(mul(a[0], b[0]), mul(a[1], b[1])), mul(a[2], b[2]))


def cross3(a, b):
    """a × b of two 3-vectors."""
    return (
        sub(mul(a[1], b[2]), mul(a[2], b[1])),
        sub(mul(a[2], b[0]), mul(a[0], b[2])),
        sub(mul(a[0], b[1]), mul(a[1], b[0])),
    )


def vadd(a, b):
    return (add(a[0], b[0]), add(a[1], b[1]), add(a[2], b[2]))


def vsub(a, b):
    return (sub(a[0], b[0]), sub(a[1], b[1]), sub(a[2], b[2]))


def vscale(a, s):
    return (mul(a[0], s), mul(a[1], s), mul(a[2], s))


def matvec(A, b, x):
    """A[b]·x: A an array (…, 3, 3[, m]) of rotations, x a 3-tuple."""
    return (
        add(add(mul(A[b, 0, 0], x[0]), mul(A[b, 0, 1], x[1])), mul(A[b, 0, 2], x[2])),
        add(add(mul(A[b, 1, 0], x[0]), mul(A[b, 1, 1], x[1])), mul(A[b, 1, 2], x[2])),
        add(add(mul(A[b, 2, 0], x[0]), mul(A[b, 2, 1], x[1])), mul(A[b, 2, 2], x[2])),
    )


def matTvec(A, b, x):
    """A[b]ᵀ·x."""
    return (
        add(add(mul(A[b, 0, 0], x[0]), mul(A[b, 1, 0], x[1])), mul(A[b, 2, 0], x[2])),
        add(add(mul(A[b, 0, 1], x[0]), mul(A[b, 1, 1], x[1])), mul(A[b, 2, 1], x[2])),
        add(add(mul(A[b, 0, 2], x[0]), mul(A[b, 1, 2], x[1])), mul(A[b, 2, 2], x[2])),
    )


def vec(a, b):
    """Row b of an array (…, 3[, m]) as a 3-tuple."""
    return (a[b, 0], a[b, 1], a[b, 2])


#: the composites: compiled as written, over the primitives
COMPOSITES = (dot3, cross3, vadd, vsub, vscale, matvec, matTvec, vec)

"""Linear-time structured solves of Eq. (66): multipliers, closing check, data check, rank.

The dense reference paths (``multipliers.multipliers_dense``, ``multipliers.data_check``,
``multipliers.closing_check_dense``, ``constraints.rank_report``) build 36×42 and 78×78
matrices per sample.  This module exploits the tree: every hinge joins one parent to one
child, so each solve is a sweep over the bodies with small per-body arithmetic.  All work is
vectorized over samples; loops run over bodies and hinges only (and over cache-sized blocks
of samples, see :data:`CHUNK`).  SPEC §3–6.

Twist form (SPEC §2–3)
----------------------
For unit Λ the 4-space of each body's Λ rows splits into span(Gᵀ) (moments) and span(Λ)
(the normalization row 2Λᵀ).  With Λ̈ = ½Gᵀω̇(i) − ¼|ω|²Λ, which satisfies the normalization
row identically, the 7 coordinates of a body become its twist acceleration (a, ω̇), the mass
block becomes diag(m, m, m, J11, J22, J33), and each hinge keeps 5 rows: the hinge point
(rows 1–3) and the two rotation rows of the ``dot`` form (rows 4–5).  Written in world
components, for hinge j from parent p to child c with levers c_c = A_c·C_cj, c_p = A_p·C_pj,
axis u = A_c·s_c and parent vectors v_f = A_p·f, v_h = A_p·h:

    rows 1–3 :  (a_p + ω̇_p × c_p) − (a_c + ω̇_c × c_c)          = −(γ_p − γ_c)
    row 4    :  (ω̇_c − ω̇_p)·w1,  w1 = u × v_f                   = z_f
    row 5    :  (ω̇_c − ω̇_p)·w2,  w2 = u × v_h                   = z_h

with γ = ω × (ω × c).  λ is unchanged by the change of variables, and the twist rows of
Φ_qᵀλ are ½G·(Λ rows): the force λ_j1..3 at the hinge point and the moments −λ_j4·w1 and
−λ_j5·w2 on the child (their reactions on the parent).  λ_j6 only enters the Λ-direction of
the child's Λ rows and follows from it.  Every output below is the dense one, rewritten with
these identities (valid for unit Λ, which the readers guarantee); tests compare both paths.

Multipliers: a backward sweep (leaves → ground)
------------------------------------------------
For body c with inner hinge j, the translation rows give λ_j1..3 = m_c(a_c − g) + Σ_k λ_k1..3
(k: the children of c) exactly.  The moment rows, 3 equations for λ_j4, λ_j5, are solved by
least squares (2×2 normal equations), and λ_j6 from the Λ-direction row.  For consistent
data this is the unique solution, equal to the dense global least squares.  For inconsistent
data the two differ: the sweep satisfies every translation row and every Λ-direction row
exactly and leaves the residual of body c's moment rows on the direction w1 × w2 — the hinge
axis, the actuator direction; the dense path spreads it over all 42 rows.  The reported
residual is the dense one, ‖Φ_qᵀλ − (Q − M·q̈)‖/‖Q − M·q̈‖ of the sweep's λ, from the block
structure: ‖ ‖² = Σ_c 4·|μ_c|² (μ_c, the moment residual of body c; the translation and
Λ-direction rows vanish by construction).  So the sweep's residual is never smaller than the
dense one, and both vanish together.

Closing check: an articulated-body elimination
----------------------------------------------
The forward solve of Eq. (66) is linear, so q̈_fwd = q̈_meas + δ, where δ solves Eq. (66)
with the right-hand side of its residuals at the measured state: the moment residuals μ_c of
the sweep in the dynamic rows and the data residuals ρ_j (below) in the constraint rows.
δ is found by block elimination over the tree (Baraff 1996, in its articulated-body form,
Featherstone 2008): in world components about the world origin, the 5 rows of each hinge
fix the relative twist of its child up to s·θ̈, s = (n, O_j × n), n = w1 × w2 (the exact null
direction of the given rows, even on inconsistent data); a leaves-first pass reduces each
subtree to a 6×6 articulated inertia and bias (rank-one updates, one scalar division per
hinge), and a root-first pass recovers δ.  Cost: O(n_bodies), no dense 78×78 LU.  Solving for
δ instead of q̈ also avoids the cancellation in q̈_fwd − q̈_meas.

Data check and rank
-------------------
Φ_q·q̈ − ζ per hinge: rows 1–3 are the difference of the two hinge-point accelerations,
rows 4–5 the second time derivative of (A_p f)·(A_c s_c) from the measured ω, ω̇, and row 6
vanishes identically (Λ̈ is built from ω, ω̇).  The relative data residual needs ‖Φ_q‖_F,
‖q̈‖ and ‖ζ‖ of the dense matrices, computed per hinge in closed form.

For the ``dot`` form Φ_q is block triangular over the tree with diagonal blocks
[−I, ·; 0, R_j; 0, 2Λᵀ], so rank Φ_q = 6·n_h − Σ_j (2 − rank[w1 w2]) exactly; the per-hinge
check is σ_min/σ_max of the 3×2 [w1 w2].  The ``paper`` form is rank-deficient on this
robot by design (SPEC §4); for it, and for samples where a ``dot`` hinge degenerates,
:func:`multipliers_and_closing` uses the dense reference paths — correctness over speed.

Layout and speed
----------------
Arrays that this module creates for other modules (A, ω(i), ω̇(i), Λ̇, Λ̈ of
:func:`body_state`; every array of :func:`regressors`) have the public shapes
(n, n_bodies, …) but component-major memory (n_bodies, …, n): every per-body component is a
contiguous run of samples.  Values equal the reference modules' (to rounding); only the
strides differ, and ``einsum`` over samples (``identify``) runs about 10× faster on them.
Inside, samples are processed in blocks of :data:`CHUNK` so that the
temporaries stay in cache; the loops run over bodies, hinges and blocks, never over
single samples.  Cost per sample and hinge, in element-wise operations: ≈ 120 for λ,
≈ 170 for the data check, ≈ 330 for the closing check.

Compiled kernels
----------------
At that size numpy's per-operation cost is the limit.  :mod:`sixdof_id.jit` (numba,
optional: ``pip install -e .[jit]``) runs the same arithmetic one sample at a time in
compiled loops, on several threads: :func:`multipliers_and_closing` (``dot`` form),
:func:`regressors` and :func:`normal_statistics` use it when numba is importable and the
call has at least :data:`JIT_MIN_SAMPLES` samples, so that small solves never pay numba's
import or a first compile; the environment variable ``SIXDOF_ID_JIT`` (``0``/``1``/``auto``)
and the ``jit=`` keyword override that (:func:`jit_module`).  Both paths give the same
values to rounding (tests/test_jit.py).  The kernels read Λ and the measured world ω, ω̇
directly, so :func:`state_from_samples` is lazy: A(Λ), ω(i), ω̇(i), Λ̇ and Λ̈ are only
computed if something reads them.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from .constraints import FORMS, ROWS_PER_HINGE, constraint_jacobian, rank_report
from .state import BodyState

#: samples per block: the working set of one block (a few hundred arrays of CHUNK doubles)
#: stays in the L2/L3 caches, which makes numpy's element-wise kernels about 2× faster
#: than on whole columns of 10⁵ samples.  Tuned on the 2-core benchmark machine.
CHUNK = 4096

#: relative singular value of a hinge's [w1 w2] below which its rotation rows are dependent
#: (``constraints.rank_report`` uses the same tolerance on the whole of Φ_q)
RANK_RTOL = 1e-10

#: from this many samples on, :func:`multipliers_and_closing` (``dot`` form) and
#: :func:`regressors` run the compiled kernels of :mod:`sixdof_id.jit` when numba is
#: importable; smaller solves never pay numba's import (≈0.3 s) or a first compile
JIT_MIN_SAMPLES = 20_000
#: environment variable that overrides the rule: ``0`` never, ``1`` always (when numba is
#: importable), ``auto`` (or unset) from :data:`JIT_MIN_SAMPLES` samples on
JIT_ENV = "SIXDOF_ID_JIT"
_JIT_MODES = {"0": False, "off": False, "false": False, "no": False,
              "1": True, "on": True, "true": True, "yes": True, "auto": None, "": None}  # fmt: skip
_jit_error: ImportError | None = None


def jit_module(n: int, jit: bool | None = None):
    """The :mod:`sixdof_id.jit` module if a call on ``n`` samples should use it, else None.

    jit : True (use it; ImportError without numba), False (never), or None: the
    :data:`JIT_ENV` environment variable decides — ``0`` never, ``1`` whenever numba is
    importable, ``auto``/unset from :data:`JIT_MIN_SAMPLES` samples on.
    """
    global _jit_error
    if jit is None:
        raw = os.environ.get(JIT_ENV, "auto")
        mode = _JIT_MODES.get(raw.strip().lower(), "invalid")
        if mode == "invalid":
            from .model import ConfigError  # a ValueError the CLI reports in one sentence

            raise ConfigError(f"environment variable {JIT_ENV}={raw!r}: expected 0, 1 or auto")
        if mode is False or (mode is None and n < JIT_MIN_SAMPLES):
            return None
    elif not jit:
        return None
    if _jit_error is None:
        try:
            from . import jit as module

            return module
        except ImportError as exc:  # numba missing or unusable: the numpy paths
            _jit_error = exc
    if jit:
        raise ImportError(f"the compiled kernels need numba ({_jit_error})") from _jit_error
    return None


def _raw_state(state):
    """(Λ, world ω, world ω̇) of a state: the measured arrays of a :class:`LazyBodyState`,
    else ω = A·ω(i) and ω̇ = A·ω̇(i) from the state's body components."""
    d = getattr(state, "__dict__", {})
    ow, od = d.get("omega_w"), d.get("omegadot_w")
    if ow is None:
        ow = np.einsum("nbij,nbj->nbi", state.A, state.omega_b)
    if od is None:
        od = np.einsum("nbij,nbj->nbi", state.A, state.omegadot_b)
    return state.L, ow, od


# ---------------------------------------------------------------------------------------
# element arithmetic on "scalars" that are either arrays over samples or Python floats
# (constants of the robot).  Exact zeros and ±1 are folded, so a sparse constant vector
# (a hinge axis e1, a lever (l/2, 0, 0)) or the ground (ω = 0, A = I) costs nothing.
# ---------------------------------------------------------------------------------------
def _mul(a, b):
    if type(a) is float:
        if a == 0.0:
            return 0.0
        if type(b) is float:
            return a * b
        if a == 1.0:
            return b
        if a == -1.0:
            return -b
        return a * b
    if type(b) is float:
        if b == 0.0:
            return 0.0
        if b == 1.0:
            return a
        if b == -1.0:
            return -a
    return a * b


def _add(a, b):
    if type(a) is float:
        if a == 0.0:
            return b
        if type(b) is float:
            return a + b
    elif type(b) is float and b == 0.0:
        return a
    return a + b


def _sub(a, b):
    if type(b) is float:
        if b == 0.0:
            return a
        if type(a) is float:
            return a - b
    elif type(a) is float and a == 0.0:
        return -b
    return a - b


def _sum(*terms):
    out = 0.0
    for t in terms:
        out = _add(out, t)
    return out


def _dot(a, b):
    return _sum(_mul(a[0], b[0]), _mul(a[1], b[1]), _mul(a[2], b[2]))


def _cross(a, b):
    return [
        _sub(_mul(a[1], b[2]), _mul(a[2], b[1])),
        _sub(_mul(a[2], b[0]), _mul(a[0], b[2])),
        _sub(_mul(a[0], b[1]), _mul(a[1], b[0])),
    ]


def _vadd(a, b):
    return [_add(a[0], b[0]), _add(a[1], b[1]), _add(a[2], b[2])]


def _vsub(a, b):
    return [_sub(a[0], b[0]), _sub(a[1], b[1]), _sub(a[2], b[2])]


def _vscale(a, s):
    return [_mul(a[0], s), _mul(a[1], s), _mul(a[2], s)]


def _matvec(A, v):
    """A·v for A a 3×3 nested list (rows) and v a 3-list."""
    return [_dot(A[0], v), _dot(A[1], v), _dot(A[2], v)]


def _matTvec(A, v):
    """Aᵀ·v."""
    return [_sum(_mul(A[0][k], v[0]), _mul(A[1][k], v[1]), _mul(A[2][k], v[2])) for k in range(3)]


def _const(v) -> list:
    return [float(x) for x in np.asarray(v, dtype=float)]


def _sqnorm(a):
    return _dot(a, a)


_ZERO3 = [0.0, 0.0, 0.0]
_EYE3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]


# ---------------------------------------------------------------------------------------
# layout helpers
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


def _block(a: np.ndarray, i0: int, i1: int) -> np.ndarray:
    """Samples i0:i1 of ``a`` (n, …) as an array (…, m) whose last axis is contiguous."""
    v = np.moveaxis(a[i0:i1], 0, -1)
    if v.strides[-1] != v.itemsize:
        v = np.ascontiguousarray(v)
    return v


def _blocks(n: int, chunk: int | None):
    chunk = CHUNK if chunk is None else max(1, int(chunk))
    return [(i, min(i + chunk, n)) for i in range(0, n, chunk)] or [(0, 0)]


def _vec(blk, b) -> list:
    return [blk[b, 0], blk[b, 1], blk[b, 2]]


def _mat(blk, b) -> list:
    return [[blk[b, r, 0], blk[b, r, 1], blk[b, r, 2]] for r in range(3)]


# ---------------------------------------------------------------------------------------
# state and regressors (drop-in equivalents of state.state_from_samples and
# identify.regressors, in component-major memory)
# ---------------------------------------------------------------------------------------
class LazyBodyState(BodyState):
    """A :class:`~sixdof_id.state.BodyState` that computes what it derives on first use.

    L and acc are the caller's arrays.  ``omega_w``, ``omegadot_w`` keep the measured
    world-frame ω and ω̇ (n, nb, 3), which the sweeps and the compiled kernels
    (:mod:`sixdof_id.jit`) use directly.  A(Λ) (Eq. 24), ω(i) = Aᵀω and ω̇(i) = Aᵀω̇ are
    computed together the first time one of them is read, and Λ̇ = ½Gᵀω(i),
    Λ̈ = ½Gᵀω̇(i) − ¼|ω|²Λ (SPEC §2) the first time one of those is read; all five in
    component-major memory.  The compiled fast solve reads none of them.  Otherwise a
    BodyState.
    """

    def __init__(
        self, L, A=None, omega_b=None, omegadot_b=None, Ldot=None, Lddot=None, acc=None, *,
        omega_w=None, omegadot_w=None, chunk=None,
    ):  # fmt: skip
        self.L, self.acc = L, acc
        self.omega_w, self.omegadot_w, self._chunk = omega_w, omegadot_w, chunk
        for name, value in (
            ("A", A), ("omega_b", omega_b), ("omegadot_b", omegadot_b),
            ("Ldot", Ldot), ("Lddot", Lddot),
        ):  # fmt: skip
            if value is not None:
                setattr(self, name, value)

    def __getattr__(self, name):
        d = self.__dict__
        if name in ("A", "omega_b", "omegadot_b") and "omega_w" in d:
            d["A"], d["omega_b"], d["omegadot_b"] = _kinematics(
                d["L"], d["omega_w"], d["omegadot_w"], d.get("_chunk")
            )
            return d[name]
        if name in ("Ldot", "Lddot") and "L" in d:
            d["Ldot"], d["Lddot"] = _rates(d["L"], self.omega_b, self.omegadot_b, d.get("_chunk"))
            return d[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


def body_state(L, omega, omegadot, acc, *, chunk: int | None = None) -> LazyBodyState:
    """:func:`sixdof_id.state.body_state`, blockwise and lazy (SPEC §2).

    L : (n, nb, 4) unit quaternions; omega, omegadot : (n, nb, 3) rad/s, rad/s², world;
    acc : (n, nb, 3) m/s², world.  Returns a :class:`LazyBodyState` with the same values
    (to rounding) as the reference: A(Λ) of Eq. (24), ω(i) = Aᵀω, ω̇(i) = Aᵀω̇, Λ̇, Λ̈,
    each computed when first read.
    """
    return LazyBodyState(
        np.asarray(L, dtype=float),
        acc=np.asarray(acc, dtype=float),
        omega_w=np.asarray(omega, dtype=float),
        omegadot_w=np.asarray(omegadot, dtype=float),
        chunk=chunk,
    )


def _kinematics(L, omega, omegadot, chunk):
    """(A, ω(i), ω̇(i)): (n, nb, 3, 3), (n, nb, 3), (n, nb, 3), component-major."""
    n, nb = L.shape[:2]
    A = component_major_empty(n, nb, 3, 3)
    wb = component_major_empty(n, nb, 3)
    db = component_major_empty(n, nb, 3)
    Am, wm, dm = (np.moveaxis(x, 0, -1) for x in (A, wb, db))  # (nb, …, n) views
    for i0, i1 in _blocks(n, chunk):
        Lb, wk, dk = _block(L, i0, i1), _block(omega, i0, i1), _block(omegadot, i0, i1)
        for b in range(nb):
            l0, l1, l2, l3 = Lb[b, 0], Lb[b, 1], Lb[b, 2], Lb[b, 3]
            Ai = Am[b, :, :, i0:i1]
            t0, t1, t2 = 2.0 * l0, 2.0 * l1, 2.0 * l2
            s0 = t0 * l0 - 1.0
            np.add(s0, t1 * l1, out=Ai[0, 0])
            np.add(s0, t2 * l2, out=Ai[1, 1])
            np.add(s0, 2.0 * l3 * l3, out=Ai[2, 2])
            p, q = t1 * l2, t0 * l3
            np.subtract(p, q, out=Ai[0, 1])
            np.add(p, q, out=Ai[1, 0])
            p, q = t1 * l3, t0 * l2
            np.add(p, q, out=Ai[0, 2])
            np.subtract(p, q, out=Ai[2, 0])
            p, q = t2 * l3, t0 * l1
            np.subtract(p, q, out=Ai[1, 2])
            np.add(p, q, out=Ai[2, 1])
            for src, o in ((wk, wm), (dk, dm)):
                v0, v1, v2 = src[b, 0], src[b, 1], src[b, 2]
                for k in range(3):
                    np.add(Ai[0, k] * v0 + Ai[1, k] * v1, Ai[2, k] * v2, out=o[b, k, i0:i1])
    return A, wb, db


def _rates(L, omega_b, omegadot_b, chunk):
    """(Λ̇, Λ̈) = (½Gᵀω(i), ½Gᵀω̇(i) − ¼|ω|²Λ), each (n, nb, 4), component-major."""
    L = np.asarray(L, dtype=float)
    n, nb = L.shape[:2]
    Ld = component_major_empty(n, nb, 4)
    Ldd = component_major_empty(n, nb, 4)
    ldm, lddm = np.moveaxis(Ld, 0, -1), np.moveaxis(Ldd, 0, -1)
    for i0, i1 in _blocks(n, chunk):
        Lb, w, d = _block(L, i0, i1), _block(omega_b, i0, i1), _block(omegadot_b, i0, i1)
        for b in range(nb):
            l0, l1, l2, l3 = Lb[b, 0], Lb[b, 1], Lb[b, 2], Lb[b, 3]
            ld, ldd = ldm[b, :, i0:i1], lddm[b, :, i0:i1]
            _gt_times(l0, l1, l2, l3, w[b, 0], w[b, 1], w[b, 2], 0.5, ld)
            _gt_times(l0, l1, l2, l3, d[b, 0], d[b, 1], d[b, 2], 0.5, ldd)
            q = 0.25 * (w[b, 0] * w[b, 0] + w[b, 1] * w[b, 1] + w[b, 2] * w[b, 2])
            for k in range(4):
                ldd[k] -= q * Lb[b, k]
    return Ld, Ldd


def _gt_times(l0, l1, l2, l3, w1, w2, w3, scale, out):
    """out[0..3] = scale·Gᵀ(Λ)·w (Eq. 14)."""
    x, y, z = scale * w1, scale * w2, scale * w3
    np.subtract(-l1 * x - l2 * y, l3 * z, out=out[0])
    np.add(l0 * x - l3 * y, l2 * z, out=out[1])
    np.subtract(l3 * x + l0 * y, l1 * z, out=out[2])
    np.add(l1 * y - l2 * x, l0 * z, out=out[3])


def state_from_samples(samples, *, chunk: int | None = None) -> LazyBodyState:
    """:func:`body_state` applied to a :class:`~sixdof_id.samples.Samples`."""
    return body_state(samples.quaternion, samples.omega, samples.omegadot, samples.acc, chunk=chunk)


@dataclass
class RegressorArrays:
    """The per-body regressors of ``identify.Regressors`` (same fields, same meaning).

    x : (n, nb, 3) a_i − g, m/s², world.       y : (n, nb, 3) F_i − Σ F_k, N, world.
    W : (n, nb, 3, 3) inertia regressor, body. t : (n, nb, 3) the rotation right side, N·m,
    body.  Component-major memory.  ``identify.identify`` accepts it in place of
    ``identify.Regressors`` (it reads these four arrays only).
    """

    x: np.ndarray
    y: np.ndarray
    W: np.ndarray
    t: np.ndarray


def regressors(
    robot, state, force, moment, *, chunk: int | None = None, jit: bool | None = None
) -> RegressorArrays:
    """:func:`sixdof_id.identify.regressors`, blockwise and in component-major memory (SPEC §6).

    state : a BodyState (uses A, ω(i), ω̇(i), a).  force, moment : (n, nb, 3) measured
    F_j, M_j on B_j (world, M_j about O_j).  Per body B_i, with k over its children:
    x = a_i − g, y = F_i − Σ F_k, t = A_iᵀ[M_i + c_ii × F_i − Σ (M_k + c_ik × F_k)] and
    W(ω(i), ω̇(i)) of SPEC §6.  jit : see :func:`jit_module` (the compiled kernel computes
    A and ω(i), ω̇(i) from Λ and the world ω, ω̇ itself; ``chunk`` does not apply to it).
    """
    n, nb = state.acc.shape[:2]
    jm = jit_module(n, jit)
    if jm is not None:
        L, ow, od = _raw_state(state)
        geo = jm.geometry(robot, np.zeros(nb), np.zeros((nb, 3)))
        arrays = jm.regressors(geo, L, ow, od, state.acc, force, moment)
        return RegressorArrays(*(np.moveaxis(a, -1, 0) for a in arrays))
    g = _const(robot.gravity)
    kids = [robot.children(b) for b in range(nb)]
    x = component_major_empty(n, nb, 3)
    y = component_major_empty(n, nb, 3)
    t = component_major_empty(n, nb, 3)
    W = component_major_empty(n, nb, 3, 3)
    xm, ym, tm, Wm = (np.moveaxis(a, 0, -1) for a in (x, y, t, W))
    pc = [_const(j.point_child) for j in robot.joints]
    pp = [_const(j.point_parent) for j in robot.joints]
    for i0, i1 in _blocks(n, chunk):
        Ab = _block(state.A, i0, i1)
        wb = _block(state.omega_b, i0, i1)
        db = _block(state.omegadot_b, i0, i1)
        ab = _block(state.acc, i0, i1)
        Fb = _block(force, i0, i1)
        Mb = _block(moment, i0, i1)
        for b in range(nb):
            A = _mat(Ab, b)
            F = _vec(Fb, b)
            tw = _vadd(_vec(Mb, b), _cross(_matvec(A, pc[b]), F))
            yv = F
            for k in kids[b]:
                Fk = _vec(Fb, k)
                yv = _vsub(yv, Fk)
                tw = _vsub(tw, _vadd(_vec(Mb, k), _cross(_matvec(A, pp[k]), Fk)))
            tb = _matTvec(A, tw)
            for r in range(3):
                xm[b, r, i0:i1] = _sub(ab[b, r], g[r])
                ym[b, r, i0:i1] = yv[r]
                tm[b, r, i0:i1] = tb[r]
            w1, w2, w3 = wb[b, 0], wb[b, 1], wb[b, 2]
            Wb = Wm[b, :, :, i0:i1]
            Wb[0, 0], Wb[1, 1], Wb[2, 2] = db[b, 0], db[b, 1], db[b, 2]
            np.multiply(w2, w3, out=Wb[0, 2])
            np.negative(Wb[0, 2], out=Wb[0, 1])
            np.multiply(w1, w3, out=Wb[1, 0])
            np.negative(Wb[1, 0], out=Wb[1, 2])
            np.multiply(w1, w2, out=Wb[2, 1])
            np.negative(Wb[2, 1], out=Wb[2, 0])
    return RegressorArrays(x, y, W, t)


def normal_statistics(robot, state, force, moment, *, jit: bool | None = None) -> dict:
    """``identify.normal_statistics(regressors(robot, state, force, moment))`` (SPEC §6).

    Same arguments as :func:`regressors`; returns the sufficient statistics of every
    per-body least-squares problem, {group: (YᵀY, Yᵀb, bᵀb, n_rows)}, for
    ``identify.identify_from_statistics``.  With the compiled kernel (jit, see
    :func:`jit_module`) the sums are accumulated per block of samples and no regressor
    array is built; they equal the reference to rounding (summation order only).
    Unweighted rows only (weighted least squares: ``identify.normal_statistics``).
    """
    from .identify import AXIS
    from .identify import normal_statistics as from_regressors

    n, nb = state.acc.shape[:2]
    jm = jit_module(n, jit)
    if jm is None:
        return from_regressors(regressors(robot, state, force, moment, jit=False))
    L, ow, od = _raw_state(state)
    geo = jm.geometry(robot, np.zeros(nb), np.zeros((nb, 3)))
    S = jm.normal_statistics(geo, L, ow, od, state.acc, force, moment)
    xx, xy, yy = S[:, 0:3], S[:, 3:6], S[:, 6:9]
    stats = {f"m_{AXIS[d]}": (xx[:, d, None, None], xy[:, d, None], yy[:, d], n) for d in range(3)}
    stats["mass"] = (xx.sum(1)[:, None, None], xy.sum(1)[:, None], yy.sum(1), 3 * n)
    stats["inertia"] = (S[:, 9:18].reshape(nb, 3, 3), S[:, 18:21], S[:, 21], 3 * n)
    return stats


def constraint_wrenches(robot, A, lam, form: str = "dot", *, chunk: int | None = None):
    """:func:`sixdof_id.dynamics.constraint_wrenches`, blockwise (SPEC §5).

    A : (n, nb, 3, 3); lam : (n, 6·nh).  Returns (force (n, nh, 3) N, moment (n, nh, 3) N·m),
    world: (λ_j1, λ_j2, λ_j3), and λ_j4·(A_p f × A_c s_c) + λ_j5·(A_p h × A_c s_c) for the
    ``dot`` form, λ_j4·(A_c s_c × e1) + λ_j5·(A_c s_c × e2) for ``paper``.
    """
    if form not in FORMS:
        raise ValueError(f"unknown constraint form {form!r}; expected one of {', '.join(FORMS)}")
    lam = np.asarray(lam, dtype=float)
    n = lam.shape[0]
    nh = len(robot.joints)
    lam3 = lam.reshape(n, nh, ROWS_PER_HINGE)
    force = lam3[:, :, 0:3].copy()
    moment = component_major_empty(n, nh, 3)
    mm = np.moveaxis(moment, 0, -1)
    for i0, i1 in _blocks(n, chunk):
        Ab = _block(A, i0, i1)
        lb = _block(lam3, i0, i1)
        for j, joint in enumerate(robot.joints):
            p, c = joint.parent_index, joint.child_index
            u = _matvec(_mat(Ab, c), _const(joint.axis_child))
            if form == "dot":
                Ap = _EYE3 if p < 0 else _mat(Ab, p)
                v1 = _matvec(Ap, _const(joint.f))
                v2 = _matvec(Ap, _const(joint.h))
            else:
                v1, v2 = [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]
            mv = _vadd(_vscale(_cross(v1, u), lb[j, 3]), _vscale(_cross(v2, u), lb[j, 4]))
            for r in range(3):
                mm[j, r, i0:i1] = mv[r]
    return force, moment


# ---------------------------------------------------------------------------------------
# multipliers, closing check, data check and rank
# ---------------------------------------------------------------------------------------
@dataclass
class FastResult:
    """Outputs of :func:`multipliers_and_closing`, per sample.

    lam : (n, 6·nh) multipliers, rows per hinge x, y, z, rot1, rot2, norm (``constraints``).
    residual : (n,) ‖Φ_qᵀλ − (Q − M·q̈)‖ / ‖Q − M·q̈‖ of this λ.
    phi_q_rank : (n,) int.   singular_min : (n,) smallest per-hinge σ_min/σ_max of the
    rotation rows in twist space (``dot``), or ``rank_report``'s (``paper``).
    deficient_rows : names of the rows that lose rank (``constraints.rank_report``).
    closing_error : (n,) ‖q̈_fwd − q̈_meas‖ / max(‖q̈_meas‖, ‖g‖), q̈_fwd from Eq. (66)
        solved forward with the given parameters and the measured actuator torques;
        NaN where Φ_q is rank-deficient (no unique forward solution).
    data_residual : (n,) ‖Φ_q·q̈ − ζ‖.  data_residual_rel : (n,) that over
        ‖Φ_q‖_F·‖q̈‖ + ‖ζ‖ (``multipliers.data_check``).
    force, moment : (n, nh, 3) the hinge constraint wrenches of λ, N and N·m, world
        (``dynamics.constraint_wrenches``); ``force`` is a view of ``lam``.
    qddot_fwd : (n, 7·nb) q̈_fwd, only when asked for (``want_qddot=True``), else None.
    dense : True where the dense reference paths produced the values (``paper`` form or a
        degenerate ``dot`` hinge).
    """

    lam: np.ndarray
    residual: np.ndarray
    phi_q_rank: np.ndarray
    singular_min: np.ndarray
    deficient_rows: list[str]
    closing_error: np.ndarray
    data_residual: np.ndarray
    data_residual_rel: np.ndarray
    force: np.ndarray
    moment: np.ndarray
    qddot_fwd: np.ndarray | None
    dense: np.ndarray


class _Plan:
    """Per-robot constants of the sweeps, as Python floats (folded by ``_mul``)."""

    def __init__(self, robot, masses, inertias):
        self.nb = robot.n_bodies
        self.nh = len(robot.joints)
        self.parent = [j.parent_index for j in robot.joints]
        self.kids = [robot.children(b) for b in range(self.nb)]
        self.m = [float(x) for x in np.asarray(masses, dtype=float)]
        self.J = [_const(x) for x in np.asarray(inertias, dtype=float)]
        self.g = _const(robot.gravity)
        self.s = [_const(j.axis_child) for j in robot.joints]
        self.Cc = [_const(j.point_child) for j in robot.joints]
        self.Cp = [_const(j.point_parent) for j in robot.joints]
        self.f = [_const(j.f) for j in robot.joints]
        self.h = [_const(j.h) for j in robot.joints]
        self.Cc2 = [float(np.dot(j.point_child, j.point_child)) for j in robot.joints]
        self.Cp2 = [float(np.dot(j.point_parent, j.point_parent)) for j in robot.joints]
        # bodies are topologically ordered: hinge j (the inner hinge of body j) comes after
        # the inner hinge of its parent
        self.order = list(range(self.nb))


class _Out:
    """Output buffers, sample axis last (component-major)."""

    def __init__(self, n, nb, nh, want_qddot):
        self.lam = np.empty((ROWS_PER_HINGE * nh, n))
        self.moment = np.empty((nh, 3, n))
        self.res = np.empty(n)
        self.smin = np.empty(n)
        self.rank_def = np.empty(n, dtype=int)
        self.close = np.empty(n)
        self.dres = np.empty(n)
        self.drel = np.empty(n)
        self.qdd = np.empty((7 * nb, n)) if want_qddot else None


def multipliers_and_closing(
    robot,
    state,
    moment,
    masses,
    inertias,
    form: str = "dot",
    *,
    want_qddot: bool = False,
    chunk: int | None = None,
    jit: bool | None = None,
) -> FastResult:
    """λ by the backward sweep, the closing check, the data check and rank Φ_q (SPEC §5–6).

    robot : the robot.  state : a :class:`~sixdof_id.state.BodyState` (n samples; any
    layout; a :class:`LazyBodyState` from :func:`state_from_samples` is fastest).
    moment : (n, nb, 3) measured hinge moments M_j, N·m, world (only τ_j = M_j·u_j enters).
    masses : (nb,) kg; inertias : (nb, 3) kg·m² (finite: substitute unidentifiable ones
    first, ``solve.model_parameters``).  form : 'dot' (linear-time paths) or 'paper' (the
    dense reference paths: Φ_q is rank-deficient on this robot by design, SPEC §4).
    want_qddot : also return q̈_fwd (n, 7·nb).  chunk : samples per block of the numpy
    path (:data:`CHUNK`).  jit : the compiled kernel :func:`sixdof_id.jit.dot_form` (same
    algorithm, same results to rounding) — True, False or None (:func:`jit_module`:
    by default from :data:`JIT_MIN_SAMPLES` samples on, when numba is importable).
    """
    if form not in FORMS:
        raise ValueError(f"unknown constraint form {form!r}; expected one of {', '.join(FORMS)}")
    if form == "paper":
        return _dense_result(robot, state, moment, masses, inertias, form, want_qddot)
    n = state.L.shape[0]
    nh = len(robot.joints)
    gnorm = float(np.linalg.norm(robot.gravity)) or 1.0  # as multipliers.closing_scale
    jm = jit_module(n, jit)
    if jm is not None:
        L, ow, od = _raw_state(state)
        o = jm.dot_form(
            jm.geometry(robot, masses, inertias), L, ow, od, state.acc, moment,
            rank_rtol=RANK_RTOL, gnorm=gnorm, want_qddot=want_qddot,
        )  # fmt: skip
        lam, mom, qdd = o["lam"], o["moment"], o["qdd"]
        res, smin, rank_def = o["res"], o["smin"], o["rank_def"]
        close, dres, drel = o["close"], o["dres"], o["drel"]
    else:
        plan = _Plan(robot, masses, inertias)
        out = _Out(n, plan.nb, nh, want_qddot)
        with np.errstate(divide="ignore", invalid="ignore"):
            for i0, i1 in _blocks(n, chunk):
                if i1 > i0:
                    _dot_block(plan, state, moment, i0, i1, out, gnorm)
        lam = out.lam.T
        mom = np.moveaxis(out.moment, -1, 0)
        qdd = None if out.qdd is None else out.qdd.T
        res, smin, rank_def = out.res, out.smin, out.rank_def
        close, dres, drel = out.close, out.dres, out.drel
    rank = ROWS_PER_HINGE * nh - rank_def
    force = lam.reshape(n, nh, ROWS_PER_HINGE)[:, :, 0:3]
    dense = np.zeros(n, dtype=bool)
    deficient: list[str] = []
    bad = np.flatnonzero(rank < ROWS_PER_HINGE * nh)
    if bad.size:
        # a degenerate hinge (w1 ∥ w2): the sweep's 2×2 solve is singular there; use the
        # dense reference paths at those samples (pseudo-inverse λ, no closing check)
        sub = _take_state(state, bad)
        ref = _dense_result(robot, sub, np.asarray(moment)[bad], masses, inertias, form, False)
        lam = np.array(lam)
        lam[bad] = ref.lam
        force = lam.reshape(n, nh, ROWS_PER_HINGE)[:, :, 0:3]
        mom = np.array(mom)
        mom[bad] = ref.moment
        res[bad] = ref.residual
        rank[bad] = ref.phi_q_rank
        close[bad] = np.nan
        dres[bad] = ref.data_residual
        drel[bad] = ref.data_residual_rel
        if qdd is not None:
            qdd = np.array(qdd)
            qdd[bad] = np.nan
        dense[bad] = True
        deficient = ref.deficient_rows
    return FastResult(
        lam=lam,
        residual=res,
        phi_q_rank=rank,
        singular_min=smin,
        deficient_rows=deficient,
        closing_error=close,
        data_residual=dres,
        data_residual_rel=drel,
        force=force,
        moment=mom,
        qddot_fwd=qdd,
        dense=dense,
    )


def _take_state(state, index) -> BodyState:
    d = getattr(state, "__dict__", {})
    if isinstance(state, LazyBodyState) and "omega_w" in d and "omegadot_w" in d:
        # from the measured arrays: the full A, ω(i), … are not built for a few samples
        return body_state(state.L[index], d["omega_w"][index], d["omegadot_w"][index],
                          state.acc[index])  # fmt: skip
    return BodyState(
        **{
            k: np.asarray(getattr(state, k))[index]
            for k in ("L", "A", "omega_b", "omegadot_b", "Ldot", "Lddot", "acc")
        }
    )


def _dense_result(robot, state, moment, masses, inertias, form, want_qddot) -> FastResult:
    """The dense reference paths, packed as a :class:`FastResult` (``paper`` form)."""
    from . import multipliers as mp  # dense reference (higher layer), only on this path
    from .dynamics import constraint_wrenches as wrenches_dense

    n = state.L.shape[0]
    m = mp.multipliers_dense(robot, state, moment, masses, inertias, form)
    rep = rank_report(robot, constraint_jacobian(robot, state.L, form, state.A), state.L)
    dc = mp.data_check(robot, state, form)
    close = np.full(n, np.nan)
    qdd = np.full((n, 7 * robot.n_bodies), np.nan) if want_qddot else None
    if rep.full_rank and n:
        q, _, close = mp.closing_check_dense(robot, state, moment, masses, inertias, form)
        qdd = q if want_qddot else None
    force, mom = wrenches_dense(robot, state.A, m.lam, form)
    return FastResult(
        lam=m.lam,
        residual=m.residual,
        phi_q_rank=rep.rank,
        singular_min=rep.singular_min,
        deficient_rows=list(rep.deficient_rows),
        closing_error=close,
        data_residual=dc.abs_residual,
        data_residual_rel=dc.rel_residual,
        force=force,
        moment=mom,
        qddot_fwd=qdd,
        dense=np.ones(n, dtype=bool),
    )


class _Hinge:
    """Per-block geometry of one hinge (world components, arrays over the block)."""

    __slots__ = (
        "u", "cc", "cp", "vf", "vh", "w1", "w2", "g11", "g12", "g22", "det", "idet",
        "tau", "ef", "eh", "cf", "ch", "pf", "ph",
    )  # fmt: skip


def _dot_block(plan: _Plan, state, moment, i0, i1, out: _Out, gnorm):
    """Every output of the ``dot`` form at samples i0:i1 (see the module docstring)."""
    nb, nh = plan.nb, plan.nh
    sl = slice(i0, i1)
    Ab = _block(state.A, i0, i1)
    wbb = _block(state.omega_b, i0, i1)
    dbb = _block(state.omegadot_b, i0, i1)
    ab = _block(state.acc, i0, i1)
    Mb = _block(moment, i0, i1)
    ow, od = getattr(state, "omega_w", None), getattr(state, "omegadot_w", None)
    wwb = None if ow is None else _block(ow, i0, i1)
    adb = None if od is None else _block(od, i0, i1)

    # ---- per body: world kinematics and inertial terms --------------------------------
    A, wb, w, al, acc, ww, inert = [], [], [], [], [], [], []
    qq = 0.0
    for b in range(nb):
        Ai = _mat(Ab, b)
        wi, di = _vec(wbb, b), _vec(dbb, b)
        J0, J1, J2 = plan.J[b]
        jw0, jw1, jw2 = J0 * wi[0], J1 * wi[1], J2 * wi[2]
        ib0 = J0 * di[0] + (wi[1] * jw2 - wi[2] * jw1)
        ib1 = J1 * di[1] + (wi[2] * jw0 - wi[0] * jw2)
        ib2 = J2 * di[2] + (wi[0] * jw1 - wi[1] * jw0)
        inert.append([Ai[r][0] * ib0 + Ai[r][1] * ib1 + Ai[r][2] * ib2 for r in range(3)])
        A.append(Ai)
        wb.append(wi)
        w.append(_matvec(Ai, wi) if wwb is None else _vec(wwb, b))
        al.append(_matvec(Ai, di) if adb is None else _vec(adb, b))
        ai = _vec(ab, b)
        acc.append(ai)
        w2 = wi[0] * wi[0] + wi[1] * wi[1] + wi[2] * wi[2]
        ww.append(w2)
        # ‖q̈‖² = Σ |a|² + |Λ̈|², |Λ̈|² = ¼|ω̇|² + |ω|⁴/16 (unit Λ)
        qq = _add(
            qq,
            (ai[0] * ai[0] + ai[1] * ai[1] + ai[2] * ai[2])
            + 0.25 * (di[0] * di[0] + di[1] * di[1] + di[2] * di[2])
            + 0.0625 * (w2 * w2),
        )

    # ---- per hinge: geometry, Gram matrix of the rotation rows, actuator torque ---------
    geo = []
    smin = None
    rank_def = 0
    for j in range(nh):
        p, c = plan.parent[j], j
        Ap = _EYE3 if p < 0 else A[p]
        G = _Hinge()
        G.u = u = _matvec(A[c], plan.s[j])
        G.cc = _matvec(A[c], plan.Cc[j])
        G.cp = plan.Cp[j] if p < 0 else _matvec(Ap, plan.Cp[j])
        G.vf = vf = _matvec(Ap, plan.f[j])
        G.vh = vh = _matvec(Ap, plan.h[j])
        G.w1 = w1 = _cross(u, vf)
        G.w2 = w2 = _cross(u, vh)
        G.g11, G.g12, G.g22 = g11, g12, g22 = _sqnorm(w1), _dot(w1, w2), _sqnorm(w2)
        G.det = det = g11 * g22 - g12 * g12
        G.idet = 1.0 / det
        G.tau = _dot(_vec(Mb, c), u)
        G.ef, G.eh = ef, eh = _dot(vf, u), _dot(vh, u)  # Φ_j4, Φ_j5
        # ½ ∂Φ_j4/∂Λ·Λ for child and parent: ∂(A x)/∂Λ·Λ = 2(A x + x) (Eq. 24's A)
        G.cf, G.ch = _add(ef, _dot(vf, plan.s[j])), _add(eh, _dot(vh, plan.s[j]))
        G.pf, G.ph = _add(ef, _dot(u, plan.f[j])), _add(eh, _dot(u, plan.h[j]))
        geo.append(G)
        # rank of [w1 w2]: σ_min/σ_max from the eigenvalues of the 2×2 Gram matrix
        half = 0.5 * (g11 + g22)
        lmax = half + np.sqrt(0.25 * (g11 - g22) ** 2 + g12 * g12)
        safe = np.where(lmax > 0, lmax, 1.0)
        ratio = np.sqrt(np.maximum(det, 0.0) / (safe * safe))
        smin = ratio if smin is None else np.minimum(smin, ratio)
        rank_def = rank_def + (ratio <= RANK_RTOL) + (lmax <= 0)
    out.smin[sl] = smin
    out.rank_def[sl] = rank_def

    # ---- data residual Φ_q q̈ − ζ per hinge and the dense norms ‖Φ_q‖_F, ‖ζ‖ ---------------
    # rows 1–3: difference of the hinge-point accelerations a + ω̇ × c + ω × (ω × c) of the
    # parent and the child; rows 4–5: d²/dt² (v·u) from the measured ω, ω̇; row 6 vanishes.
    # ω·(A C) = ω(i)·C, so the centripetal terms need no world dot products.
    rho = [None] * nh
    dres2 = zz2 = phi2 = 0.0
    for j in range(nh):
        p, c = plan.parent[j], j
        G = geo[j]
        cc, cp, u, vf, vh = G.cc, G.cp, G.u, G.vf, G.vh
        wc, alc = w[c], al[c]
        gam_c = _vsub(_vscale(wc, _dot(wb[c], plan.Cc[j])), _vscale(cc, ww[c]))
        hc = _vadd(_vadd(acc[c], _cross(alc, cc)), gam_c)
        uc = _dot(wb[c], plan.s[j])  # ω_c·u
        if p >= 0:
            wp = w[p]
            gam_p = _vsub(_vscale(wp, _dot(wb[p], plan.Cp[j])), _vscale(cp, ww[p]))
            hp = _vadd(_vadd(acc[p], _cross(al[p], cp)), gam_p)
            rho_pos = _vsub(hp, hc)
            dw = _vsub(wc, wp)
            dal = _vsub(alc, al[p])
            pu = _dot(wp, u)
            du = _sub(uc, pu)
            dd = _sqnorm(dw)
            zf = (pu * _dot(dw, vf) + dd * G.ef) - du * _dot(wc, vf)
            zh = (pu * _dot(dw, vh) + dd * G.eh) - du * _dot(wc, vh)
        else:
            rho_pos = [-hc[0], -hc[1], -hc[2]]
            gam_p = _ZERO3
            dal = alc
            dd = ww[c]
            zf = _sub(_mul(dd, G.ef), _mul(uc, _dot(wc, vf)))
            zh = _sub(_mul(dd, G.eh), _mul(uc, _dot(wc, vh)))
        rho_f = _dot(dal, G.w1) - zf
        rho_h = _dot(dal, G.w2) - zh
        rho[j] = (rho_pos, rho_f, rho_h)
        dres2 = _add(dres2, _sqnorm(rho_pos) + (rho_f * rho_f + rho_h * rho_h))
        # ζ of the dense rows: ζ = Φ_q q̈ − ρ, with the Λ-direction part of Λ̈ moved right
        hw_c = 0.5 * ww[c]
        zpos = _vadd(_vsub(gam_c, gam_p), _vscale(_vadd(cc, plan.Cc[j]), hw_c))
        zf_d = _sub(zf, _mul(hw_c, G.cf))
        zh_d = _sub(zh, _mul(hw_c, G.ch))
        # ‖Φ_q‖_F² of hinge j's rows: ‖∂(A C)/∂Λ‖_F² = 16|C|² + 8 C·(A C) and
        # ‖vᵀ ∂(A s)/∂Λ‖² = 4|A s × v|² + 4(v·(A s + s))²  (unit Λ)
        g4 = 4.0 * (G.g11 + G.g22)
        phi_j = _sum(
            7.0 + 16.0 * plan.Cc2[j],
            _mul(8.0, _dot(plan.Cc[j], cc)),
            g4,
            _mul(4.0, _add(_mul(G.cf, G.cf), _mul(G.ch, G.ch))),
        )
        if p >= 0:
            hw_p = 0.5 * ww[p]
            zpos = _vsub(zpos, _vscale(_vadd(cp, plan.Cp[j]), hw_p))
            zf_d = _sub(zf_d, _mul(hw_p, G.pf))
            zh_d = _sub(zh_d, _mul(hw_p, G.ph))
            phi_j = _sum(
                phi_j,
                3.0 + 16.0 * plan.Cp2[j],
                _mul(8.0, _dot(plan.Cp[j], cp)),
                g4,
                _mul(4.0, _add(_mul(G.pf, G.pf), _mul(G.ph, G.ph))),
            )
        zz2 = _sum(zz2, _sqnorm(zpos), _mul(zf_d, zf_d), _mul(zh_d, zh_d), _mul(hw_c, hw_c))
        phi2 = _add(phi2, phi_j)

    # ---- positions about the world origin (root first): hinge points O_j, centroids r_c --
    O = [None] * nb
    r = [None] * nb
    for j in plan.order:
        p = plan.parent[j]
        O[j] = geo[j].cp if p < 0 else _vadd(r[p], geo[j].cp)
        r[j] = _vsub(O[j], geo[j].cc)

    # ---- backward sweep (leaves → ground): λ, its residual, ABA leaves-first ---------------
    m_, g = plan.m, plan.g
    lam = out.lam
    Ssum = [_ZERO3] * nb  # Σ_k (τ_k u_k + c_pk × F_k − λ_k4 w1_k − λ_k5 w2_k) on body c
    Nsum = [_ZERO3] * nb  # Σ_k τ_k u_k
    Pi = [0.0] * nb  # Σ_k of the children's Λ_c-direction terms
    F = [None] * nb
    S = [None] * nb  # Σ of the children's articulated inertias (6×6 nested lists)
    pA = [None] * nb  # Σ of the children's articulated biases (moment about O, force)
    aba = [None] * nb
    res2 = bb2 = 0.0
    for j in reversed(plan.order):
        c, p = j, plan.parent[j]
        G = geo[j]
        u, cc, cp, w1, w2 = G.u, G.cc, G.cp, G.w1, G.w2
        base = ROWS_PER_HINGE * j
        # translation rows: λ_j1..3 = m_c (a_c − g) + Σ_k λ_k1..3
        ag = _vsub(acc[c], g)
        Fj = []
        for k in range(3):
            row = lam[base + k, i0:i1]
            np.multiply(ag[k], m_[c], out=row)
            for kid in plan.kids[c]:
                row += F[kid][k]
            Fj.append(row)
        F[c] = Fj
        # moment rows of body c (world): E = inert − τ_j u + Σ_k P_k − c_c × F + λ4 w1 + λ5 w2
        tu = _vscale(u, G.tau)
        Dv = _vsub(_vadd(_vsub(tu, inert[c]), _cross(cc, Fj)), Ssum[c])
        r1, r2 = _dot(w1, Dv), _dot(w2, Dv)
        l4 = np.multiply(G.g22 * r1 - G.g12 * r2, G.idet, out=lam[base + 3, i0:i1])
        l5 = np.multiply(G.g11 * r2 - G.g12 * r1, G.idet, out=lam[base + 4, i0:i1])
        mvec = _vadd(_vscale(w1, l4), _vscale(w2, l5))  # −(ideal constraint moment on B_j)
        for k in range(3):
            np.negative(mvec[k], out=out.moment[j, k, i0:i1])
        mu = _vsub(mvec, Dv)  # the moment residual of body c (world)
        res2 = _add(res2, 4.0 * _sqnorm(mu))
        ngy = _vsub(_vsub(tu, Nsum[c]), inert[c])
        bb2 = _sum(bb2, (m_[c] * m_[c]) * _sqnorm(ag), 4.0 * _sqnorm(ngy))
        # Λ-direction row: 2λ_j6 + Σ (∂Φ/∂Λ_c·Λ_c) λ = 0
        l6 = _sub(_dot(_vadd(cc, plan.Cc[j]), Fj), _add(_mul(G.cf, l4), _mul(G.ch, l5)))
        np.subtract(l6, Pi[c], out=lam[base + 5, i0:i1])
        if p >= 0:
            Ssum[p] = _vadd(Ssum[p], _vsub(_vadd(tu, _cross(cp, Fj)), mvec))
            Nsum[p] = _vadd(Nsum[p], tu)
            Pi[p] = _sum(Pi[p], _dot(_vadd(cp, plan.Cp[j]), Fj), _mul(G.pf, l4), _mul(G.ph, l5))

        # ---- closing check: articulated-body elimination of δ, leaves first ---------------
        I6 = _rigid_inertia(A[c], plan.J[c], m_[c], r[c])
        if S[c] is not None:
            I6 = _sym6_add(I6, S[c])
        pw = pA[c] if pA[c] is not None else [0.0] * 6
        pw = [_add(pw[0], mu[0]), _add(pw[1], mu[1]), _add(pw[2], mu[2])] + pw[3:]
        n_ax = _cross(w1, w2)  # the exact null direction of the rotation rows
        s6 = n_ax + _cross(O[j], n_ax)
        # particular relative twist: Δω̇·w1 = −ρ_f, Δω̇·w2 = −ρ_h, Δv + Δω̇ × O_j = ρ_pos
        rho_pos, rho_f, rho_h = rho[j]
        y1 = (G.g12 * rho_h - G.g22 * rho_f) * G.idet
        y2 = (G.g12 * rho_f - G.g11 * rho_h) * G.idet
        beta = _vadd(_vscale(w1, y1), _vscale(w2, y2))
        kap = beta + _vsub(rho_pos, _cross(beta, O[j]))
        U = _sym6_matvec(I6, s6)
        invD = 1.0 / _dot6(s6, U)
        Ud = [x * invD for x in U]
        coef = _mul(_add(_dot6(U, kap), _dot6(s6, pw)), invD)
        aba[j] = (Ud, coef, kap, s6)
        if p >= 0:
            Ik = _sym6_matvec(I6, kap)
            pa = [_sub(_add(Ik[i], pw[i]), U[i] * coef) for i in range(6)]
            Ia = [[None] * 6 for _ in range(6)]
            for a_ in range(6):
                for b_ in range(a_, 6):
                    Ia[a_][b_] = Ia[b_][a_] = _sub(I6[a_][b_], U[a_] * Ud[b_])
            S[p] = Ia if S[p] is None else _sym6_add(S[p], Ia)
            pA[p] = pa if pA[p] is None else [_add(pA[p][i], pa[i]) for i in range(6)]

    # ---- closing check, root first: δ and its norm -----------------------------------------
    y = [None] * nb
    dq2 = 0.0
    for j in plan.order:
        p = plan.parent[j]
        Ud, coef, kap, s6 = aba[j]
        if p < 0:
            th = -coef
            yc = [_add(kap[i], s6[i] * th) for i in range(6)]
        else:
            yp = y[p]
            th = -coef - _dot6(Ud, yp)
            yc = [_add(_add(yp[i], kap[i]), s6[i] * th) for i in range(6)]
        y[j] = yc
        dal = yc[0:3]
        da = _vadd(yc[3:6], _cross(dal, r[j]))
        dq2 = _add(dq2, _sqnorm(da) + 0.25 * _sqnorm(dal))
        if out.qdd is not None:
            _qddot_out(state, out.qdd, j, i0, i1, acc[j], da, A[j], dal)

    # ---- finalize --------------------------------------------------------------------------
    bb = np.sqrt(bb2)
    out.res[sl] = np.sqrt(res2) / np.where(bb > 0, bb, 1.0)
    dres = np.sqrt(dres2) + np.zeros(i1 - i0)
    out.dres[sl] = dres
    scale = np.sqrt(phi2) * np.sqrt(qq) + np.sqrt(zz2)
    out.drel[sl] = dres / np.where(scale > 0, scale, 1.0)
    out.close[sl] = np.sqrt(dq2) / np.maximum(np.sqrt(qq), gnorm)


def _qddot_out(state, qdd, j, i0, i1, acc, da, A, dal):
    """q̈_fwd of body j: (a + δa, Λ̈ + ½Gᵀ·Aᵀδω̇) into qdd (7·nb, n) at samples i0:i1."""
    m = i1 - i0
    base = 7 * j
    for k in range(3):
        qdd[base + k, i0:i1] = _add(acc[k], da[k])
    dwb = [x if type(x) is not float else np.full(m, x) for x in _matTvec(A, dal)]
    Lb = _block(state.L, i0, i1)
    tmp = np.empty((4, m))
    _gt_times(Lb[j, 0], Lb[j, 1], Lb[j, 2], Lb[j, 3], dwb[0], dwb[1], dwb[2], 0.5, tmp)
    qdd[base + 3 : base + 7, i0:i1] = _block(state.Lddot, i0, i1)[j] + tmp


def _dot6(a, b):
    out = _mul(a[0], b[0])
    for i in range(1, 6):
        out = _add(out, _mul(a[i], b[i]))
    return out


def _sym6_matvec(I6, x):
    return [_dot6(row, x) for row in I6]


def _sym6_add(P, Q):
    """P + Q for symmetric 6×6 nested lists (21 additions)."""
    R = [[None] * 6 for _ in range(6)]
    for a in range(6):
        for b in range(a, 6):
            R[a][b] = R[b][a] = _add(P[a][b], Q[a][b])
    return R


def _rigid_inertia(A, J, m, r):
    """Spatial inertia of a rigid body about the world origin, twist order (ω̇, v_O).

    A : body → world (3×3 nested list); J : principal inertias (body axes); m : kg;
    r : centroid position, world.  [[I_O, h̃], [h̃ᵀ, m·I]] with h = m·r and
    I_O = A·diag(J)·Aᵀ + m(|r|²I − r rᵀ); exact zeros are Python floats.
    """
    JA = [[_mul(J[k], A[s][k]) for s in range(3)] for k in range(3)]  # J_k A_sk
    h = _vscale(r, m)
    mrr = _mul(m, _sqnorm(r))
    IO = [[None] * 3 for _ in range(3)]
    for a in range(3):
        for b in range(a, 3):
            t = _sub(_sum(*(_mul(A[a][k], JA[k][b]) for k in range(3))), _mul(h[a], r[b]))
            IO[a][b] = IO[b][a] = _add(t, mrr) if a == b else t
    nh_ = [_mul(-1.0, x) for x in h]
    hx = [[0.0, nh_[2], h[1]], [h[2], 0.0, nh_[0]], [nh_[1], h[0], 0.0]]  # h̃
    I6 = [[None] * 6 for _ in range(6)]
    for a in range(3):
        for b in range(3):
            I6[a][b] = IO[a][b]
            I6[a][3 + b] = hx[a][b]
            I6[3 + b][a] = hx[a][b]
            I6[3 + a][3 + b] = m if a == b else 0.0
    return I6

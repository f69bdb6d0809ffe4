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

Kernels and backends
--------------------
The arithmetic above is written once, in :mod:`sixdof_id.kernels` (``kernels.dot_form``:
the sweep, the data residual, the rank and the elimination; ``kernels.body``: A(Λ), ω(i),
ω̇(i), W and the wrench balance of the regressors).  This module chooses the backend
(:func:`jit_module`, :func:`select_backend`): ``kernels.numpy`` runs the
kernels on blocks of :data:`CHUNK` samples (the loops run over bodies, hinges and blocks,
never over single samples); ``kernels.compiled`` (numba, optional: ``pip install -e
.[jit]``) compiles the same source and runs it one sample at a time on several threads,
from :data:`JIT_MIN_SAMPLES` samples on when numba is importable (``SIXDOF_ID_JIT``
``0``/``1``/``auto`` and the ``jit=`` keyword override that).  Both give the same values to
rounding (tests/test_kernels.py, tests/test_jit.py).  The kernels read Λ and the measured
world ω, ω̇ directly, so :func:`state_from_samples` is lazy: A(Λ), ω(i), ω̇(i), Λ̇ and Λ̈
are only computed if something reads them, in component-major memory (n_bodies, …, n) with
the public shapes (n, n_bodies, …), which ``einsum`` over samples reads about 10× faster.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from sixdof_id.equations.constraints import FORMS, ROWS_PER_HINGE, constraint_jacobian, rank_report
from sixdof_id.kernels import numpy as kernels_numpy
from sixdof_id.kernels.choice import NATIVE_ENV, native_module
from sixdof_id.kernels.choice import mode as switch_mode
from sixdof_id.kernels.numpy import CHUNK, block, blocks, component_major, component_major_empty
from sixdof_id.kernels.ops import cross3, matvec, vadd, vscale
from sixdof_id.models.state import BodyState

__all__ = ["CHUNK", "NATIVE_ENV", "component_major", "component_major_empty", "native_module"]

#: relative singular value of a hinge's [w1 w2] below which its rotation rows are dependent
#: (``constraints.rank_report`` uses the same tolerance on the whole of Φ_q)
RANK_RTOL = 1e-10

#: from this many samples on, :func:`multipliers_and_closing` (``dot`` form) and
#: :func:`regressors` run the compiled kernels of :mod:`sixdof_id.kernels.jit` when numba is
#: importable; smaller solves never pay numba's import (≈0.3 s) or a first compile
JIT_MIN_SAMPLES = 20_000
#: in a process that has not loaded the compiled kernels yet (a CLI run), numba's import
#: and cache load (≈1–2 s, more on the first compile) must pay for itself: the compiled
#: kernels save ≈4 µs per sample, so ``auto`` uses them from this many samples on
#: (issue 9: solve on 10⁵ samples is faster without numba in a fresh process)
JIT_COLD_MIN_SAMPLES = 500_000
#: a fresh process whose kernel cache is warm (``kernels.cache.is_warm``: every solve
#: kernel compiled on this machine for this source before) only loads the machine code:
#: that costs ≈1.1 CPU-s in all (numba's import 0.31, the first cache load 0.45, threads;
#: measured, issue 17) against 2.3–3.6 µs per sample saved by the solve kernels, so
#: ``auto`` uses them from this many samples on (break-even 3–5·10⁵)
JIT_WARM_MIN_SAMPLES = 400_000
#: environment variable that overrides the rule: ``0`` never, ``1`` always (when numba is
#: importable), ``auto`` (or unset) from :data:`JIT_MIN_SAMPLES` samples on
JIT_ENV = "SIXDOF_ID_JIT"
_jit_error: ImportError | None = None


def _auto_min_samples(n: int) -> int:
    """The fewest samples from which ``auto`` uses the compiled kernels in this process:
    :data:`JIT_MIN_SAMPLES` once they are loaded, :data:`JIT_WARM_MIN_SAMPLES` when their
    machine code is cached on disk, else :data:`JIT_COLD_MIN_SAMPLES`."""
    if "sixdof_id.kernels.compiled" in sys.modules:
        return JIT_MIN_SAMPLES
    if n >= JIT_WARM_MIN_SAMPLES:
        from sixdof_id.kernels import cache  # the standard library only: numba is not imported

        if cache.is_warm():
            return JIT_WARM_MIN_SAMPLES
    return JIT_COLD_MIN_SAMPLES


def jit_module(n: int, jit: bool | None = None):
    """The :mod:`sixdof_id.kernels.jit` module if a call on ``n`` samples should use it, else None.

    jit : True (use it; ImportError without numba), False (never), or None: the
    :data:`JIT_ENV` environment variable decides — ``0`` never, ``1`` whenever numba is
    importable, ``auto``/unset from :data:`JIT_MIN_SAMPLES` samples on in a process that
    has loaded the compiled kernels, from :data:`JIT_WARM_MIN_SAMPLES` in one that finds
    their machine code cached (``kernels.cache``), else from :data:`JIT_COLD_MIN_SAMPLES`.
    """
    global _jit_error
    if jit is None:
        mode = switch_mode(JIT_ENV)  # ConfigError (one sentence) for another value
        if mode is False or (
            mode is None and (native_module() is not None or n < _auto_min_samples(n))
        ):
            return None
    elif not jit:
        return None
    if _jit_error is None:
        try:
            from sixdof_id.kernels import compiled as module

            return module
        except ImportError as exc:  # numba missing or unusable: the numpy paths
            _jit_error = exc
    if jit:
        raise ImportError(f"the compiled kernels need numba ({_jit_error})") from _jit_error
    return None


def select_backend(n_samples: int, jit: bool | None = None):
    """The backend module for a call on ``n_samples`` samples (like scipy ``Rotation``).

    jit : True (the compiled backend; ImportError without numba), False (the numpy
    reference), or None: the compiled backend where :data:`JIT_ENV` is ``1``, else the
    native one (:func:`native_module`, built at install), else the rule of
    :func:`jit_module` (a size from which numba's import and cache load pay for
    themselves), else numpy.
    """
    module = sample_loop_module(n_samples, jit)
    if module is None:
        from sixdof_id.kernels import numpy as module
    return module


def sample_loop_module(n_samples: int, jit: bool | None = None):
    """The backend that runs the kernels one sample at a time for this call — the compiled
    one (:func:`jit_module`) or, for ``jit`` None, the native one — or None (numpy):
    :func:`select_backend` without its numpy fallback (``normal_statistics`` builds no
    regressor arrays on these)."""
    module = jit_module(n_samples, jit)
    if module is None and jit is None:
        module = native_module()
    return module


def raw_state(state):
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
# state and regressors (drop-in equivalents of state.state_from_samples and
# identify.regressors, in component-major memory)
# ---------------------------------------------------------------------------------------
class LazyBodyState(BodyState):
    """A :class:`~sixdof_id.models.state.BodyState` that computes what it derives on first use.

    L and acc are the caller's arrays.  ``omega_w``, ``omegadot_w`` keep the measured
    world-frame ω and ω̇ (n, nb, 3), which the sweeps and the compiled kernels
    (:mod:`sixdof_id.kernels.jit`) use directly.  A(Λ) (Eq. 24), ω(i) = Aᵀω and ω̇(i) = Aᵀω̇ are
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
            d["A"], d["omega_b"], d["omegadot_b"] = kernels_numpy.kinematics(
                d["L"], d["omega_w"], d["omegadot_w"], d.get("_chunk")
            )
            return d[name]
        if name in ("Ldot", "Lddot") and "L" in d:
            d["Ldot"], d["Lddot"] = kernels_numpy.rates(
                d["L"], self.omega_b, self.omegadot_b, d.get("_chunk")
            )
            return d[name]
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")


def body_state(L, omega, omegadot, acc, *, chunk: int | None = None) -> LazyBodyState:
    """:func:`sixdof_id.models.state.body_state`, blockwise and lazy (SPEC §2).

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


def state_from_samples(samples, *, chunk: int | None = None) -> LazyBodyState:
    """:func:`body_state` applied to a :class:`~sixdof_id.models.samples.Samples`."""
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
    """:func:`sixdof_id.wrench.identify.regressors`, blockwise and in component-major memory (SPEC
    §6).

    state : a BodyState (uses A, ω(i), ω̇(i), a).  force, moment : (n, nb, 3) measured
    F_j, M_j on B_j (world, M_j about O_j).  Per body B_i, with k over its children:
    x = a_i − g, y = F_i − Σ F_k, t = A_iᵀ[M_i + c_ii × F_i − Σ (M_k + c_ik × F_k)] and
    W(ω(i), ω̇(i)) of SPEC §6.  jit : see :func:`jit_module` (the compiled kernel computes
    A and ω(i), ω̇(i) from Λ and the world ω, ω̇ itself; ``chunk`` does not apply to it).
    """
    n, nb = state.acc.shape[:2]
    L, ow, od = raw_state(state)
    geo = kernels_numpy.geometry(robot, np.zeros(nb), np.zeros((nb, 3)))
    backend = select_backend(n, jit)
    arrays = backend.regressors(geo, L, ow, od, state.acc, force, moment, chunk)
    return RegressorArrays(*(np.moveaxis(a, -1, 0) for a in arrays))


def normal_statistics(robot, state, force, moment, *, jit: bool | None = None) -> dict:
    """``identify.normal_statistics(regressors(robot, state, force, moment))`` (SPEC §6).

    Same arguments as :func:`regressors`; returns the sufficient statistics of every
    per-body least-squares problem, {group: (YᵀY, Yᵀb, bᵀb, n_rows)}, for
    ``identify.identify_from_statistics``.  With the native or compiled kernels (see
    :func:`sample_loop_module`) the sums are accumulated per block of samples and no regressor
    array is built; they equal the reference to rounding (summation order only).
    Unweighted rows only (weighted least squares: ``identify.normal_statistics``).
    """
    from sixdof_id.wrench.identify import AXIS
    from sixdof_id.wrench.identify import normal_statistics as from_regressors

    n, nb = state.acc.shape[:2]
    jm = sample_loop_module(n, jit)
    if jm is None:
        return from_regressors(regressors(robot, state, force, moment, jit=False))
    L, ow, od = raw_state(state)
    geo = kernels_numpy.geometry(robot, np.zeros(nb), np.zeros((nb, 3)))
    S = jm.normal_statistics(geo, L, ow, od, state.acc, force, moment)
    xx, xy, yy = S[:, 0:3], S[:, 3:6], S[:, 6:9]
    stats = {f"m_{AXIS[d]}": (xx[:, d, None, None], xy[:, d, None], yy[:, d], n) for d in range(3)}
    stats["mass"] = (xx.sum(1)[:, None, None], xy.sum(1)[:, None], yy.sum(1), 3 * n)
    stats["inertia"] = (S[:, 9:18].reshape(nb, 3, 3), S[:, 18:21], S[:, 21], 3 * n)
    return stats


def constraint_wrenches(robot, A, lam, form: str = "dot", *, chunk: int | None = None):
    """:func:`sixdof_id.equations.dynamics.constraint_wrenches`, blockwise (SPEC §5).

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
    eye = np.eye(3).reshape(1, 3, 3)
    for i0, i1 in blocks(n, chunk):
        Ab = block(A, i0, i1)
        lb = block(lam3, i0, i1)
        for j, joint in enumerate(robot.joints):
            p, c = joint.parent_index, joint.child_index
            u = matvec(Ab, c, tuple(map(float, joint.axis_child)))
            if form == "dot":
                Ap, q = (eye, 0) if p < 0 else (Ab, p)
                v1 = matvec(Ap, q, tuple(map(float, joint.f)))
                v2 = matvec(Ap, q, tuple(map(float, joint.h)))
            else:
                v1, v2 = (-1.0, 0.0, 0.0), (0.0, -1.0, 0.0)
            mv = vadd(vscale(cross3(v1, u), lb[j, 3]), vscale(cross3(v2, u), lb[j, 4]))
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

    robot : the robot.  state : a :class:`~sixdof_id.models.state.BodyState` (n samples; any
    layout; a :class:`LazyBodyState` from :func:`state_from_samples` is fastest).
    moment : (n, nb, 3) measured hinge moments M_j, N·m, world (only τ_j = M_j·u_j enters).
    masses : (nb,) kg; inertias : (nb, 3) kg·m² (finite: substitute unidentifiable ones
    first, ``solve.model_parameters``).  form : 'dot' (linear-time paths) or 'paper' (the
    dense reference paths: Φ_q is rank-deficient on this robot by design, SPEC §4).
    want_qddot : also return q̈_fwd (n, 7·nb).  chunk : samples per block of the numpy
    path (:data:`CHUNK`).  jit : the compiled kernel :func:`sixdof_id.kernels.jit.dot_form` (same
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
    L, ow, od = raw_state(state)
    o = select_backend(n, jit).dot_form(
        kernels_numpy.geometry(robot, masses, inertias), L, ow, od, state.acc, moment,
        rank_rtol=RANK_RTOL, gnorm=gnorm, want_qddot=want_qddot, chunk=chunk,
    )  # fmt: skip
    lam, mom, qdd = o["lam"], o["moment"], o["qdd"]
    res, smin, rank_def = o["res"], o["smin"], o["rank_def"]
    close, dres, drel = o["close"], o["dres"], o["drel"]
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
    from sixdof_id.equations import (
        multipliers as mp,  # dense reference (higher layer), only on this path
    )
    from sixdof_id.equations.dynamics import constraint_wrenches as wrenches_dense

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

"""Hinge constraints Φ, their Jacobian Φ_q and ζ = −(Φ_q·q̇)_q·q̇ (SPEC §3–4).

Each revolute hinge j between parent p and child c = B_j contributes 6 rows:

- rows 0–2 (Φ_j1..3): r_p + A_p·C_pj − r_c − A_c·C_cj, the shared hinge point (Eq. 23);
- rows 3–4 (Φ_j4,5): the rotation constraints, in one of two forms:

  * ``dot`` (default): (A_p·f)·(A_c·s_c) = 0 and (A_p·h)·(A_c·s_c) = 0, with f, h unit
    vectors fixed in the parent and orthogonal to s_p (non-singular in every posture);
  * ``paper``: the e1(0) and e2(0) components of A_p·s_p − A_c·s_c, as printed in
    Eqs. (26–61).  Singular whenever the axis is horizontal (SPEC §4);
- row 5 (Φ_j6): Λ_cᵀΛ_c − 1, the normalization (Eq. 15).

Generalized coordinates q = (r_1, Λ_1, …, r_n, Λ_n), 7 per body.  For the ground, r = 0 and
A = I.  All functions broadcast over a leading sample axis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .quaternion import A2_times, dAc_dL, rotation_from_quaternion, world_from_body

FORMS = ("dot", "paper")
ROWS_PER_HINGE = 6
COORDS_PER_BODY = 7
ROW_LABELS = ("x", "y", "z", "rot1", "rot2", "norm")


def _check_form(form: str) -> None:
    if form not in FORMS:
        raise ValueError(f"unknown constraint form {form!r}; expected one of {', '.join(FORMS)}")


@dataclass
class HingeJacobian:
    """The nonzero blocks of hinge j's 6 rows of Φ_q.

    Rows 0–2 have +I on r_p and −I on r_c (constant; not stored).
    JLp : (n, 6, 4) or None (ground parent): ∂Φ_j/∂Λ_p.
    JLc : (n, 6, 4): ∂Φ_j/∂Λ_c.
    """

    parent: int
    child: int
    JLp: np.ndarray | None
    JLc: np.ndarray


def _parent_rotation(L: np.ndarray, p: int) -> tuple[np.ndarray | None, np.ndarray]:
    n = L.shape[0]
    if p < 0:
        return None, np.broadcast_to(np.eye(3), (n, 3, 3))
    return L[:, p], rotation_from_quaternion(L[:, p])


def hinge_jacobians(robot, L: np.ndarray, form: str = "dot", A=None) -> list[HingeJacobian]:
    """Per-hinge blocks of Φ_q.  L : (n, nb, 4).  A : optional precomputed A(Λ), (n, nb, 3, 3)."""
    _check_form(form)
    L = np.asarray(L, dtype=float)
    if A is None:
        A = rotation_from_quaternion(L)
    n = L.shape[0]
    out = []
    for joint in robot.joints:
        p, c = joint.parent_index, joint.child_index
        Lc = L[:, c]
        JLc = np.zeros((n, 6, 4))
        JLc[:, 0:3] = -dAc_dL(Lc, joint.point_child)
        JLc[:, 5] = 2.0 * Lc
        JLp = None
        Ap = np.broadcast_to(np.eye(3), (n, 3, 3)) if p < 0 else A[:, p]
        if p >= 0:
            JLp = np.zeros((n, 6, 4))
            JLp[:, 0:3] = dAc_dL(L[:, p], joint.point_parent)
        if form == "dot":
            sc_w = world_from_body(A[:, c], joint.axis_child)
            dsc = dAc_dL(Lc, joint.axis_child)
            for row, v in ((3, joint.f), (4, joint.h)):
                v_w = world_from_body(Ap, v)
                JLc[:, row] = np.einsum("ni,nij->nj", v_w, dsc)
                if p >= 0:
                    JLp[:, row] = np.einsum("ni,nij->nj", sc_w, dAc_dL(L[:, p], v))
        else:
            JLc[:, 3:5] = -dAc_dL(Lc, joint.axis_child)[:, 0:2]
            if p >= 0:
                JLp[:, 3:5] = dAc_dL(L[:, p], joint.axis_parent)[:, 0:2]
        out.append(HingeJacobian(p, c, JLp, JLc))
    return out


def constraint_jacobian(robot, L: np.ndarray, form: str = "dot", A=None) -> np.ndarray:
    """Φ_q, the dense (n, 6·n_hinges, 7·n_bodies) constraint Jacobian (36×42 for the paper)."""
    L = np.asarray(L, dtype=float)
    n, nb = L.shape[0], L.shape[1]
    Phi_q = np.zeros((n, ROWS_PER_HINGE * len(robot.joints), COORDS_PER_BODY * nb))
    eye = np.eye(3)
    for j, hj in enumerate(hinge_jacobians(robot, L, form, A)):
        r0 = ROWS_PER_HINGE * j
        c0 = COORDS_PER_BODY * hj.child
        Phi_q[:, r0 : r0 + 3, c0 : c0 + 3] = -eye
        Phi_q[:, r0 : r0 + 6, c0 + 3 : c0 + 7] = hj.JLc
        if hj.parent >= 0:
            p0 = COORDS_PER_BODY * hj.parent
            Phi_q[:, r0 : r0 + 3, p0 : p0 + 3] = eye
            Phi_q[:, r0 : r0 + 6, p0 + 3 : p0 + 7] = hj.JLp
    return Phi_q


def constraint_values(robot, r: np.ndarray, L: np.ndarray, form: str = "dot") -> np.ndarray:
    """Φ(q), shape (n, 6·n_hinges).  r : (n, nb, 3) centroid positions, m; L : (n, nb, 4).

    Uses the unnormalized A(Λ) of Eq. (24), so it is the exact function whose derivative
    :func:`constraint_jacobian` returns, also off the unit sphere.
    """
    _check_form(form)
    r = np.asarray(r, dtype=float)
    L = np.asarray(L, dtype=float)
    A = rotation_from_quaternion(L)
    n = L.shape[0]
    out = np.zeros((n, ROWS_PER_HINGE * len(robot.joints)))
    for j, joint in enumerate(robot.joints):
        p, c = joint.parent_index, joint.child_index
        Ap = np.broadcast_to(np.eye(3), (n, 3, 3)) if p < 0 else A[:, p]
        rp = np.broadcast_to(joint.point_parent, (n, 3)) if p < 0 else None
        if p >= 0:
            rp = r[:, p] + world_from_body(Ap, joint.point_parent)
        out[:, 6 * j : 6 * j + 3] = rp - r[:, c] - world_from_body(A[:, c], joint.point_child)
        sc_w = world_from_body(A[:, c], joint.axis_child)
        if form == "dot":
            out[:, 6 * j + 3] = np.sum(world_from_body(Ap, joint.f) * sc_w, axis=-1)
            out[:, 6 * j + 4] = np.sum(world_from_body(Ap, joint.h) * sc_w, axis=-1)
        else:
            out[:, 6 * j + 3 : 6 * j + 5] = (world_from_body(Ap, joint.axis_parent) - sc_w)[:, :2]
        out[:, 6 * j + 5] = np.sum(L[:, c] ** 2, axis=-1) - 1.0
    return out


def zeta(robot, L: np.ndarray, Ldot: np.ndarray, form: str = "dot", A=None) -> np.ndarray:
    """ζ = −(Φ_q·q̇)_q·q̇, shape (n, 6·n_hinges), so that Φ_q·q̈ = ζ on consistent motion.

    Exact, because every Φ is quadratic in Λ: the second derivative of A(Λ)·c along Λ̇ is
    2·A₂(Λ̇)·c, and the normalization row gives −2·Λ̇ᵀΛ̇.  Position rows have no velocity
    term in r.  L, Ldot : (n, nb, 4).
    """
    _check_form(form)
    L = np.asarray(L, dtype=float)
    Ldot = np.asarray(Ldot, dtype=float)
    if A is None:
        A = rotation_from_quaternion(L)
    n = L.shape[0]
    out = np.zeros((n, ROWS_PER_HINGE * len(robot.joints)))
    for j, joint in enumerate(robot.joints):
        p, c = joint.parent_index, joint.child_index
        Lc, Ldc = L[:, c], Ldot[:, c]
        acc_pc = -2.0 * A2_times(Ldc, joint.point_child)
        if p >= 0:
            acc_pc = acc_pc + 2.0 * A2_times(Ldot[:, p], joint.point_parent)
        out[:, 6 * j : 6 * j + 3] = -acc_pc
        sc_w = world_from_body(A[:, c], joint.axis_child)
        dsc_w = np.einsum("nij,nj->ni", dAc_dL(Lc, joint.axis_child), Ldc)
        ddsc_w = 2.0 * A2_times(Ldc, joint.axis_child)
        if form == "dot":
            for row, v in ((3, joint.f), (4, joint.h)):
                if p < 0:
                    v_w = np.broadcast_to(v, (n, 3))
                    second = np.sum(v_w * ddsc_w, axis=-1)
                else:
                    v_w = world_from_body(A[:, p], v)
                    dv_w = np.einsum("nij,nj->ni", dAc_dL(L[:, p], v), Ldot[:, p])
                    ddv_w = 2.0 * A2_times(Ldot[:, p], v)
                    second = (
                        np.sum(ddv_w * sc_w, axis=-1)
                        + 2.0 * np.sum(dv_w * dsc_w, axis=-1)
                        + np.sum(v_w * ddsc_w, axis=-1)
                    )
                out[:, 6 * j + row] = -second
        else:
            second = -ddsc_w
            if p >= 0:
                second = second + 2.0 * A2_times(Ldot[:, p], joint.axis_parent)
            out[:, 6 * j + 3 : 6 * j + 5] = -second[:, :2]
        out[:, 6 * j + 5] = -2.0 * np.sum(Ldc**2, axis=-1)
    return out


def row_names(robot) -> list[str]:
    """Human names of the 6·n_hinges rows of Φ, e.g. ``O2.rot1`` (Φ_2,4)."""
    return [f"{j.name}.{lab}" for j in robot.joints for lab in ROW_LABELS]


@dataclass
class RankReport:
    """Rank diagnostics of Φ_q over a set of samples.

    rank : (n,) numerical rank of Φ_q at each sample (SVD, tolerance ``tol``·σ_max).
    singular_min : (n,) smallest singular value relative to the largest.
    deficient_rows : names of the rows that span the left null space (the constraints that
        lose independence), over all deficient samples; empty when Φ_q has full row rank.
    """

    rank: np.ndarray
    n_rows: int
    singular_min: np.ndarray
    deficient_rows: list[str]

    @property
    def full_rank(self) -> bool:
        return bool(np.all(self.rank == self.n_rows))


def rank_report(robot, Phi_q: np.ndarray, L: np.ndarray, tol: float = 1e-10) -> RankReport:
    """Numerical rank of Φ_q (n, m, 7·nb) per sample and the rows that lose it (SPEC §4).

    The normalization rows 2·Λ_cᵀ are always independent and span the Λ directions, so
    rank Φ_q = n_hinges + rank(R·(I − P)), where R are the other rows and P projects each
    body's Λ block onto Λ.  The left null space of R·(I − P) names the rows responsible
    without smearing the blame onto the normalization rows.  L : (n, nb, 4).
    """
    n, m, k = Phi_q.shape
    nh = m // ROWS_PER_HINGE
    other = np.array([r for r in range(m) if r % ROWS_PER_HINGE != 5])
    R = Phi_q[:, other].copy()
    for b in range(L.shape[1]):
        c0 = COORDS_PER_BODY * b + 3
        Lb = L[:, b]
        blk = R[:, :, c0 : c0 + 4]
        R[:, :, c0 : c0 + 4] = blk - np.einsum("nri,ni,nj->nrj", blk, Lb, Lb)
    U, s, _ = np.linalg.svd(R, full_matrices=True)
    smax = np.maximum(s[:, :1], 1e-300)
    rank_R = np.sum(s > tol * smax, axis=1)
    names = row_names(robot)
    bad: set[int] = set()
    for i in np.flatnonzero(rank_R < len(other)):
        null = U[i, :, rank_R[i] :]
        weight = np.sum(null**2, axis=1)
        bad.update(other[np.flatnonzero(weight > 1e-6)].tolist())
    s_min = s[:, -1] / smax[:, 0] if s.shape[1] == len(other) else np.zeros(n)
    return RankReport(rank_R + nh, m, s_min, [names[r] for r in sorted(bad)])

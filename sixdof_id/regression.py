"""Linear least squares with identifiability by SVD, honest σ and conditioning (SPEC §6).

One kernel serves every estimate: masses and inertias, per body, single or stacked samples,
plain or weighted.  A parameter is *not identifiable* when its axis has a component in the
null space of the regressor, either the structural null space supplied by the caller (no
motion the hinges allow excites it) or the numerical null space of the data (this motion
does not excite it).  Such a parameter gets NaN and a reason, never a guess.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: relative singular value below which a direction of the column-scaled regressor is null
#: (solving from YᵀY, eigenvalue round-off alone reaches ~1e-8 in singular-value terms)
NULL_RTOL = 1e-6
#: a regressor column whose norm is below this share of the largest column is zero
ZERO_COLUMN = 1e-10
#: a parameter is in the null space when its axis has more than this share of a null vector
NULL_COMPONENT = 1e-6


@dataclass
class Regression:
    """Result of :func:`solve`.

    theta : (p,) estimates, NaN where not identifiable.   std : (p,) σ, NaN where unknown.
    identifiable : (p,) bool.   structural : (p,) bool, unidentifiable for every motion.
    cond : condition number of the column-scaled regressor on its identifiable subspace.
    rank, n_rows, dof : numerical rank, rows used, residual degrees of freedom.
    s2 : residual variance per row (weighted rows: per unit weight), NaN when dof = 0.
    residual_rms : RMS of the (weighted) residual.
    """

    theta: np.ndarray
    std: np.ndarray
    identifiable: np.ndarray
    structural: np.ndarray
    cond: float
    rank: int
    n_rows: int
    dof: int
    s2: float
    residual_rms: float
    cov: np.ndarray


def structural_projector(null_vectors: np.ndarray | None, p: int) -> np.ndarray:
    """P = I − N·Nᵀ for orthonormalized structural null directions N (p, k)."""
    if null_vectors is None or np.size(null_vectors) == 0:
        return np.eye(p)
    Nq, _ = np.linalg.qr(np.asarray(null_vectors, float).reshape(p, -1))
    return np.eye(p) - Nq @ Nq.T


def normal_equations(Y: np.ndarray, b: np.ndarray, w: np.ndarray | None = None):
    """Sufficient statistics (YᵀWY, YᵀWb, bᵀWb, n_rows) of a least-squares problem.

    Y (N, p), b (N,), w (N,) row weights.  Accumulating these over chunks gives the same
    estimate as the stacked problem, with memory independent of N.
    """
    if w is None:
        return Y.T @ Y, Y.T @ b, float(b @ b), Y.shape[0]
    Yw = Y * w[:, None]
    return Yw.T @ Y, Yw.T @ b, float(b @ (w * b)), Y.shape[0]


def solve(
    Y: np.ndarray,
    b: np.ndarray,
    w: np.ndarray | None = None,
    structural_null: np.ndarray | None = None,
    dof_factor: float = 1.0,
) -> Regression:
    """Least squares Y·θ ≈ b with row weights w; see :func:`solve_normal`."""
    return solve_normal(*normal_equations(Y, b, w), structural_null, dof_factor)


def solve_normal(
    YtY: np.ndarray,
    Ytb: np.ndarray,
    btb: float,
    n_rows: int,
    structural_null: np.ndarray | None = None,
    dof_factor: float = 1.0,
) -> Regression:
    """Solve from the normal equations by an eigen-decomposition of the scaled YᵀY.

    The singular values of the column-scaled regressor are the square roots of the
    eigenvalues of D·YᵀY·D, D = diag(1/‖y_k‖).  Directions below ``NULL_RTOL`` relative to
    the largest, and the caller's ``structural_null`` directions (p, k), form the null space.

    σ² = ‖r‖² / dof with dof = (n_rows − rank)/dof_factor: ``dof_factor`` > 1 accounts for
    rows that are not independent (filtered or oversampled data, see ``noise``).
    cov(θ) = σ²·(YᵀY)⁺ on the identifiable subspace.
    """
    p = YtY.shape[0]
    P = structural_projector(structural_null, p)
    A = P @ YtY @ P
    c = P @ Ytb
    d = np.sqrt(np.clip(np.diag(A), 0.0, None))
    # a column at round-off level of the largest is zero: scaling it up would invent data
    d = np.where(d > ZERO_COLUMN * (d.max() if d.size else 0.0), d, 0.0)
    scale = np.where(d > 0, 1.0 / np.where(d > 0, d, 1.0), 0.0)
    As = A * scale[:, None] * scale[None, :]
    ev, V = np.linalg.eigh(As)
    ev = np.clip(ev, 0.0, None)
    sv = np.sqrt(ev)
    smax = sv.max() if sv.size else 0.0
    keep = sv > NULL_RTOL * smax if smax > 0 else np.zeros(p, bool)
    null = V[:, ~keep]
    in_null = np.sum(null**2, axis=1) > NULL_COMPONENT
    in_null |= scale == 0
    rank = int(keep.sum())
    Vk = V[:, keep]
    inv_s = Vk @ np.diag(1.0 / ev[keep]) @ Vk.T if rank else np.zeros((p, p))
    theta_s = inv_s @ (c * scale)
    theta = theta_s * scale
    # residual from the normal equations: ‖r‖² = bᵀb − 2θᵀYᵀb + θᵀYᵀYθ
    rss = float(btb - 2.0 * theta @ Ytb + theta @ YtY @ theta)
    rss = max(rss, 0.0)
    dof = n_rows - rank
    dof_eff = dof / dof_factor
    s2 = rss / dof_eff if dof > 0 else float("nan")
    cov = s2 * (inv_s * scale[:, None] * scale[None, :])
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None)) if dof > 0 else np.full(p, np.nan)
    structural = np.zeros(p, bool)
    if structural_null is not None and np.size(structural_null):
        structural = np.sum((np.eye(p) - P) ** 2, axis=1) > NULL_COMPONENT
    identifiable = ~in_null & ~structural
    theta = np.where(identifiable, theta, np.nan)
    std = np.where(identifiable, std, np.nan)
    cond = float(smax / sv[keep].min()) if rank else float("inf")
    return Regression(
        theta=theta,
        std=std,
        identifiable=identifiable,
        structural=structural,
        cond=cond,
        rank=rank,
        n_rows=n_rows,
        dof=dof,
        s2=s2,
        residual_rms=float(np.sqrt(rss / n_rows)) if n_rows else float("nan"),
        cov=cov,
    )

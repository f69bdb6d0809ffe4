"""Robots in joint space: a tree of 1-DOF joints and its joint-torque regressor.

A :class:`JointTree` is a kinematic tree of revolute and prismatic joints rooted at a fixed
base (fixed joints merged into their parent link).  Joint ``j`` moves link ``j``; links and
joints share one index, parents come before their children.  Each link has one frame, the
*link frame*, which is the frame of its inner joint after the joint's motion (URDF and
Pinocchio convention): at q = 0 it sits at ``translation[j]`` with axes ``rotation[j]`` in
the parent's link frame (the base frame for a root joint); the joint turns (revolute) or
slides (prismatic) the link frame about / along ``axis[j]``, a unit vector in the link
frame, through its origin.  Hence

    R_pj(q) = rotation_j · Rot(axis_j, q_j)        r_pj(q) = translation_j        (revolute)
    R_pj(q) = rotation_j                           r_pj(q) = translation_j + rotation_j·axis_j·q_j
                                                                                   (prismatic)

The joint-torque regressor is the joint-torque row of the Newton–Euler wrench balance of
``sixdof_id.core.inertia`` (SPEC §3 Eq. (1) for every link): the wrench that link i needs for
its motion is ``Y_i·π_i`` (π_i in its link frame, ``sixdof_id.core.inertia`` order), joint j
carries the sum of these wrenches over its subtree, and its torque is that sum projected
on its actuated direction (the moment about the joint axis for a revolute joint, the force
along it for a prismatic one):

    τ_j = Σ_{i ∈ subtree(j)} ( [o_j × u_j ; u_j]ᵀ  for revolute,  [u_j ; 0]ᵀ  for prismatic )
          · (F_i ; N_i)

where (F_i ; N_i) is link i's wrench in base components with the moment about the base
origin, u_j the base-frame joint axis and o_j the joint origin (Plücker coordinates of
the joint's line).  Gravity enters as a base acceleration −g.  Loops run over joints only;
every operation is vectorized over samples.

Imports numpy and ``sixdof_id.core.inertia``; Pinocchio (the ``urdf`` extra) only inside
:func:`tree_from_urdf`; ``sixdof_id.generator.simulate`` (its rest pose) only inside
:func:`tree_from_robot`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sixdof_id.core.inertia import PARAM_NAMES, body_regressor, inertia_matrix
from sixdof_id.models import is_mechanism

REVOLUTE = "revolute"
PRISMATIC = "prismatic"
JOINT_TYPES = (REVOLUTE, PRISMATIC)


@dataclass(frozen=True, eq=False)
class JointTree:
    """A tree of revolute / prismatic joints (fixed joints merged), one link per joint.

    joint_names, link_names : n names each; link ``j`` is moved by joint ``j``.
    joint_types : n entries of ``"revolute"`` or ``"prismatic"``.
    parent : shape (n,), int, the parent link of each joint's link, −1 for the base;
        ``parent[j] < j``.
    rotation : shape (n, 3, 3), the joint frame at q = 0 in the parent's link frame
        (parent from joint).
    translation : shape (n, 3), m, the joint origin in the parent's link frame.
    axis : shape (n, 3), unit joint axis in the joint (= link) frame.
    pi : shape (n, 10), the prior dynamic parameters of each link in its link frame
        (``sixdof_id.core.inertia.PARAM_NAMES``: kg, kg·m, kg·m²; inertia about the link
        origin).  NaN where unknown.
    gravity : shape (3,), m/s², base frame.
    q_min, q_max : shape (n,), rad or m (−inf / +inf when unknown).
    qd_max, qdd_max, tau_max : shape (n,), rad/s or m/s, rad/s² or m/s², N·m or N
        (+inf or NaN when unknown).
    name, source : the robot's name and where it came from (for messages).
    notes : what the reader did to the model in words (locked joints, merged links).
    """

    joint_names: tuple[str, ...]
    link_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    parent: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    axis: np.ndarray
    pi: np.ndarray
    gravity: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    qdd_max: np.ndarray
    tau_max: np.ndarray
    name: str = "robot"
    source: str = "<memory>"
    notes: tuple[str, ...] = ()
    _subtree: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        n = len(self.joint_names)
        conv = {
            "parent": (np.asarray(self.parent, dtype=int), (n,)),
            "rotation": (np.asarray(self.rotation, dtype=float), (n, 3, 3)),
            "translation": (np.asarray(self.translation, dtype=float), (n, 3)),
            "axis": (np.asarray(self.axis, dtype=float), (n, 3)),
            "pi": (np.asarray(self.pi, dtype=float), (n, 10)),
            "gravity": (np.asarray(self.gravity, dtype=float), (3,)),
        }
        for key in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max"):
            conv[key] = (np.asarray(getattr(self, key), dtype=float), (n,))
        for key, (arr, shape) in conv.items():
            if arr.shape != shape:
                raise ValueError(f"Expected JointTree.{key} of shape {shape}, got {arr.shape}")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        for key in ("joint_names", "link_names", "joint_types"):
            val = tuple(getattr(self, key))
            if len(val) != n:
                raise ValueError(f"Expected {n} JointTree.{key}, got {len(val)}")
            object.__setattr__(self, key, val)
        bad = [t for t in self.joint_types if t not in JOINT_TYPES]
        if bad:
            raise ValueError(f"Unknown joint type {bad[0]!r}; expected one of {JOINT_TYPES}")
        if np.any(self.parent >= np.arange(n)) or np.any(self.parent < -1):
            raise ValueError("JointTree.parent must satisfy -1 <= parent[j] < j")
        sub = np.eye(n, dtype=bool)  # sub[j, i]: link i is in the subtree of joint j
        for i in range(n - 1, -1, -1):
            p = self.parent[i]
            if p >= 0:
                sub[p] |= sub[i]
        sub.setflags(write=False)
        object.__setattr__(self, "_subtree", sub)

    @property
    def n_joints(self) -> int:
        return len(self.joint_names)

    @property
    def n_links(self) -> int:
        return len(self.link_names)

    @property
    def subtree(self) -> np.ndarray:
        """shape (n, n), bool: ``subtree[j, i]`` where link i is moved by joint j."""
        return self._subtree

    @property
    def prismatic(self) -> np.ndarray:
        """shape (n,), bool."""
        return np.array([t == PRISMATIC for t in self.joint_types])

    def parameter_names(self) -> list[str]:
        """The 10·n names of the columns of :func:`torque_regressor`, e.g. ``m3``,
        ``mcx3``…, with the link index counted from 1 (``link_names`` give the names)."""
        return [f"{p}{i + 1}" for i in range(self.n_links) for p in PARAM_NAMES]

    def limits(self) -> dict[str, np.ndarray]:
        """The joint limits as a dict of shape (n,) arrays (see the class docstring)."""
        return {k: getattr(self, k) for k in ("q_min", "q_max", "qd_max", "qdd_max", "tau_max")}


# ---------------------------------------------------------------------------------------
# kinematics
# ---------------------------------------------------------------------------------------
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis (3) of broadcastable arrays (``np.cross`` without its
    axis handling: the kinematics call it per link on every sample)."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _cross_cm(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the first axis (3) of component-major arrays (3, ...)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _states(tree: JointTree, q, qd, qdd):
    n = tree.n_joints
    out = []
    for key, x in (("q", q), ("qd", qd), ("qdd", qdd)):
        x = np.asarray(x, dtype=float)
        if x.ndim == 1:
            x = x[None, :]
        if x.ndim != 2 or x.shape[1] != n:
            raise ValueError(f"Expected `{key}` of shape (n_samples, {n}), got {x.shape}")
        out.append(x)
    if not (out[0].shape == out[1].shape == out[2].shape):
        raise ValueError(
            f"Expected q, qd and qdd of one shape, got {out[0].shape}, {out[1].shape}, "
            f"{out[2].shape}"
        )
    return out


def _rotation_terms(C0: np.ndarray, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(C1, C2) = (C0·ã, C0·ã²) of a revolute joint with the fixed rotation C0 and the unit
    axis a: its parent-from-link rotation is C0 + sin q·C1 + (1 − cos q)·C2."""
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    return C0 @ K, C0 @ (K @ K)


def _kinematics_cm(tree: JointTree, q, qd, qdd):
    """The link kinematics of :func:`forward_kinematics` in component-major memory, the
    sample axis last and contiguous: every product is an elementwise operation on whole
    sample rows, with no batched 3×3 matrix products (numpy runs those one small matrix at
    a time: about 3.5× slower for 3×3 on 8192 samples, issue 17).

    q, qd, qdd : (n_samples, n_joints), validated.  Returns R (nl, 3, 3, n), base from
    link; o (nl, 3, n), base components; ω, ω̇, a − g (nl, 3, n), link components; u
    (nl, 3, n), the joint axis in base components (the quantities and units of
    :func:`forward_kinematics`).

    Per joint, Rot(a, θ) = 1 + sin θ·ã + (1 − cos θ)·ã², so the parent-from-link rotation
    rotation_j·Rot(a_j, q_j) = C0 + sin q_j·C1 + (1 − cos q_j)·C2 with constant matrices
    C0 = rotation_j, C1 = C0·ã, C2 = C0·ã².
    """
    n, nl = q.shape
    qT, qdT, qddT = (np.ascontiguousarray(x.T) for x in (q, qd, qdd))
    R = np.empty((nl, 3, 3, n))
    o = np.empty((nl, 3, n))
    w = np.empty((nl, 3, n))
    wd = np.empty((nl, 3, n))
    acc = np.empty((nl, 3, n))
    minus_g = -np.asarray(tree.gravity, dtype=float)
    for j in range(nl):
        p = tree.parent[j]
        a = tree.axis[j]
        C0 = tree.rotation[j]
        revolute = tree.joint_types[j] == REVOLUTE
        if revolute:
            C1, C2 = _rotation_terms(C0, a)
            s, c = np.sin(qT[j]), 1.0 - np.cos(qT[j])
            Rpj = C0[:, :, None] + C1[:, :, None] * s + C2[:, :, None] * c  # (3, 3, n)
            r = np.broadcast_to(tree.translation[j][:, None], (3, n))
        else:
            Rpj = np.broadcast_to(C0[:, :, None], (3, 3, n))
            r = tree.translation[j][:, None] + (C0 @ a)[:, None] * qT[j]
        if p < 0:  # the base: at rest, its origin accelerating by −g
            a_in = (Rpj * minus_g[:, None, None]).sum(axis=0)  # Rpjᵀ·(−g)
            w_in = np.zeros((3, n))
            wd_in = np.zeros((3, n))
            R[j] = Rpj
            o[j] = r
        else:
            Rp, wp, wdp = R[p], w[p], wd[p]
            a_o = acc[p] + _cross_cm(wdp, r) + _cross_cm(wp, _cross_cm(wp, r))
            # (ω, ω̇, a) of the parent in the link's components: Rpjᵀ·x
            w_in, wd_in, a_in = (Rpj[None] * np.stack([wp, wdp, a_o])[:, :, None]).sum(axis=1)
            R[j] = (Rp[:, :, None] * Rpj[None]).sum(axis=1)  # Rp·Rpj
            o[j] = o[p] + (Rp * r[None]).sum(axis=1)
        av = a[:, None]
        if revolute:
            w[j] = w_in + av * qdT[j]
            wd[j] = wd_in + av * qddT[j] + _cross_cm(w_in, av * qdT[j])
            acc[j] = a_in
        else:
            w[j] = w_in
            wd[j] = wd_in
            acc[j] = a_in + av * qddT[j] + 2.0 * _cross_cm(w_in, av * qdT[j])
    u = (R * tree.axis[:, None, :, None]).sum(axis=2)  # R_j·axis_j
    return R, o, w, wd, acc, u


def forward_kinematics(tree: JointTree, q, qd, qdd) -> dict[str, np.ndarray]:
    """Link kinematics for joint states q, q̇, q̈ (each shape (n_samples, n_joints) or
    (n_joints,); rad or m and their rates).

    Returns a dict, links in tree order:

    ``R`` : (n, nl, 3, 3), base from link.  ``o`` : (n, nl, 3), link origin in the base
    frame (m).  ``omega``, ``omegadot`` : (n, nl, 3), link angular velocity (rad/s) and
    acceleration (rad/s²) in link components.  ``acc`` : (n, nl, 3), the acceleration of
    the link origin minus gravity, a_o − g, in link components (m/s²).  ``axis`` :
    (n, nl, 3), the joint axis u_j in base components.  (:func:`_kinematics_cm`'s arrays,
    sample-major.)
    """
    q, qd, qdd = _states(tree, q, qd, qdd)
    return _sample_major(_kinematics_cm(tree, q, qd, qdd))


def _sample_major(kin_cm) -> dict[str, np.ndarray]:
    """:func:`_kinematics_cm`'s arrays as :func:`forward_kinematics` returns them."""
    R, o, w, wd, acc, u = kin_cm
    sample_major = {"R": R.transpose(3, 0, 1, 2)}
    for key, x in (("o", o), ("omega", w), ("omegadot", wd), ("acc", acc), ("axis", u)):
        sample_major[key] = x.transpose(2, 0, 1)
    return {k: np.ascontiguousarray(v) for k, v in sample_major.items()}


def torque_regressor(tree: JointTree, q, qd, qdd, out: np.ndarray | None = None) -> np.ndarray:
    """The joint-torque regressor W with τ = W·π, shape (n_samples, n_joints, 10·n_links).

    q, qd, qdd : shape (n_samples, n_joints) (or (n_joints,) for one sample, which still
    returns a leading sample axis of 1); rad / m, rad/s / m/s, rad/s² / m/s².  Columns in
    the order of :meth:`JointTree.parameter_names` (link by link, ``PARAM_NAMES`` within a
    link, π in the link frame), rows in joint order; τ in N·m (revolute) or N (prismatic).
    It equals Pinocchio's ``computeJointTorqueRegressor`` for the same model.  out : an
    optional float array of the result's shape (a view of a larger one: the caller's
    chunk) written in place and returned, so that no chunk is copied.

    The subtree sum of the module docstring, projected pair by pair: for joint k and a link
    i of its subtree, the joint line in link i's frame is l_f = R_iᵀ·((o_k − o_i) × u_k),
    l_n = R_iᵀ·u_k (revolute; l_f = R_iᵀ·u_k, l_n = 0 prismatic), and the torque of link
    i's wrench (f; n_o) = Y_i·π_i (``sixdof_id.core.inertia.body_regressor``, link frame) on
    it is l_f·f + l_n·n_o, so that the row of π_i is, with ω, ω̇, a = a_o − g of link i,

        m:   l_f·a
        m·c: l_f × ω̇ + ω × (ω × l_f) + a × l_n
        I_o: the entries of the symmetric l_n ⊗ ω̇ + (l_n × ω) ⊗ ω   (l_nᵀ·I·ω̇ + l_nᵀ·(ω × I·ω)).

    Every pair at once, component-major (:func:`_kinematics_cm`), no 6 × 10 body regressor
    formed, in blocks of ``REGRESSOR_BLOCK`` samples: 2.5–3.2× faster than projecting
    the body regressors with batched matrix products (issue 17).
    """
    q, qd, qdd = _states(tree, q, qd, qdd)
    ns, nl = q.shape
    if out is not None and out.shape != (ns, nl, nl * 10):
        raise ValueError(f"Expected `out` of shape {(ns, nl, nl * 10)}, got {out.shape}")
    from sixdof_id.kernels.choice import native_module

    native = native_module()
    if native is not None and (out is None or out.flags.c_contiguous):
        if out is None:
            out = np.empty((ns, nl, nl * 10))
        native.torque_regressor(_native_arrays(tree), q, qd, qdd, out)
        return out
    if out is None:
        out = np.zeros((ns, nl, nl * 10))
    for a in range(0, ns, REGRESSOR_BLOCK):
        b = min(a + REGRESSOR_BLOCK, ns)
        _regressor_block(tree, _kinematics_cm(tree, q[a:b], qd[a:b], qdd[a:b]), out[a:b])
    return out


def _native_arrays(tree: JointTree) -> tuple:
    """The tree as the flat arrays of ``kernels.native.torque_regressor``: parent,
    revolute, axis, C0, C1 = C0·ã, C2 = C0·ã², translation, C0·a, −g and the (joint,
    subtree link) pairs (the constants of :func:`_kinematics_cm`, computed as there)."""
    nl = tree.n_joints
    C0 = np.asarray(tree.rotation, dtype=float).reshape(nl, 3, 3)
    axis = np.asarray(tree.axis, dtype=float).reshape(nl, 3)
    C1 = np.empty_like(C0)
    C2 = np.empty_like(C0)
    for j, a in enumerate(axis):
        C1[j], C2[j] = _rotation_terms(C0[j], a)
    ca = np.array([C0[j] @ axis[j] for j in range(nl)]).reshape(nl, 3)
    K, I = np.nonzero(tree.subtree)
    return (
        np.asarray(tree.parent, dtype=np.int64),
        np.asarray([t == REVOLUTE for t in tree.joint_types], dtype=np.int64),
        axis, C0, C1, C2, np.asarray(tree.translation, dtype=float).reshape(nl, 3), ca,
        -np.asarray(tree.gravity, dtype=float), K, I,
    )  # fmt: skip


#: samples per block of :func:`torque_regressor`: its per-pair temporaries (about 30 floats
#: per joint-link pair and sample) then stay in the processor's cache; on 8192 samples of
#: a 6- and a 7-joint arm, blocks of 1024 ran 2.5–3.2× faster than the batched-matrix form
#: before, blocks of 8192 only 1.6× (issue 17)
REGRESSOR_BLOCK = 1024


def _regressor_block(tree, kin_cm, out) -> None:
    """:func:`torque_regressor` of one block of samples from its kinematics
    (:func:`_kinematics_cm`), written into ``out`` (n, nj, 10·nl)."""
    R, o, w, wd, acc, u = kin_cm
    nl, ns = o.shape[0], o.shape[-1]
    K, I = np.nonzero(tree.subtree)  # the pairs (joint k, link i of its subtree)
    pris = tree.prismatic[K]
    RI, uk = R[I], u[K]  # (P, 3, 3, n), (P, 3, n)
    moment = np.swapaxes(_cross_cm(np.swapaxes(o[K] - o[I], 0, 1), np.swapaxes(uk, 0, 1)), 0, 1)
    lever = np.where(pris[:, None, None], uk, moment)

    def to_link(x):  # (P, 3, n) base → (3, P, n) in link i's components, R_iᵀ·x
        return (RI * x[:, :, None]).sum(axis=1).swapaxes(0, 1)

    lf, ln = to_link(lever), to_link(uk)
    ln[:, pris] = 0.0
    wi, wdi, ai = (np.swapaxes(x[I], 0, 1) for x in (w, wd, acc))  # (3, P, n)
    rows = np.empty((10,) + lf.shape[1:])
    rows[0] = lf[0] * ai[0] + lf[1] * ai[1] + lf[2] * ai[2]
    rows[1:4] = _cross_cm(lf, wdi) + _cross_cm(wi, _cross_cm(wi, lf)) + _cross_cm(ai, ln)
    v = _cross_cm(ln, wi)
    for col, (x, y) in enumerate(((0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)), start=4):
        rows[col] = ln[x] * wdi[y] + v[x] * wi[y]
        if x != y:
            rows[col] += ln[y] * wdi[x] + v[y] * wi[x]
    out[...] = 0.0
    out.reshape(ns, nl, nl, 10)[:, K, I, :] = rows.transpose(2, 1, 0)


def inverse_dynamics(tree: JointTree, q, qd, qdd, pi=None) -> np.ndarray:
    """Joint torques τ = W(q, q̇, q̈)·π, shape (n_samples, n_joints), N·m or N.

    pi : shape (n_links, 10) or (10·n_links,), link frames; default the tree's prior.
    """
    pi = tree.pi if pi is None else np.asarray(pi, dtype=float)
    if pi.size != 10 * tree.n_links:
        raise ValueError(f"Expected `pi` with {10 * tree.n_links} entries, got {pi.shape}")
    return torque_regressor(tree, q, qd, qdd) @ pi.reshape(-1)


# ---------------------------------------------------------------------------------------
# exact state derivatives of weighted sums of the regressor (the design's gradients)
# ---------------------------------------------------------------------------------------
#  The excitation design (``sixdof_id.excitation.design``) needs, at every time t, the derivative
# with
#  respect to the joint state (q, q̇, q̈) of one scalar per output m,
#
#      s_m(t) = Σ_{k,p} w_{m,k,p}(t)·W_{k,p}(q(t), q̇(t), q̈(t)),
#
#  with W = :func:`torque_regressor` and weights w fixed (the criterion's ∂f/∂W, or δ_mk·π
#  for the torques themselves).  Central differences in the state cost 1 + 6·n_joints
#  regressor evaluations; :func:`torque_regressor_contraction` is exact and costs about six:
#
#  * the link kinematics (ω, ω̇, a − g in link components, the rotation tangent θ and the
#    origin tangent δo in base components) are carried forward along every state direction
#    (forward mode through the recursion of :func:`forward_kinematics`:
#    ∂R_j = [θ_j]×·R_j, θ_j = θ_p + u_j·δq_j);
#  * the body regressor Y_b(ω, ω̇, a) is linear in ω̇ and a and a homogeneous quadratic in
#    ω, so the gradient of ⟨Λ, Y_b⟩ for a fixed adjoint Λ is ⟨Λ, Y_b(0, e_c, 0)⟩,
#    ⟨Λ, Y_b(0, 0, e_c)⟩ and ⟨Λ, (Y_b(ω + e_c, 0, 0) − Y_b(ω − e_c, 0, 0))/2⟩, exactly
#    (the polarization of a quadratic form);
#  * the projection on the joint lines u_k·(M + (o_i − o_k) × F) is differentiated by hand.
_E3 = np.eye(3)


#: Y_b(0, e_c, 0) and Y_b(0, 0, e_c), shape (3, 6, 10): the linear parts of the body regressor
_B_OMEGADOT = body_regressor(np.zeros((3, 3)), _E3, np.zeros((3, 3)))
_B_ACC = body_regressor(np.zeros((3, 3)), np.zeros((3, 3)), _E3)
#: the ω-derivative of the quadratic part, linear in ω: ∂Y_b/∂ω_c at ω = e_a, shape
#: (3, 3, 6, 10) (a, c): (Y_b(e_a + e_c, 0, 0) − Y_b(e_a − e_c, 0, 0))/2 (polarization)
_B_OMEGA = 0.5 * (
    body_regressor(_E3[:, None] + _E3[None], 0.0, 0.0)
    - body_regressor(_E3[:, None] - _E3[None], 0.0, 0.0)
)
#: the three as one (60, 15) matrix on the flattened adjoint Λ (6·10): columns ω̇_c, a_c,
#: then (ω_a, ∂ω_c) pairs, a-major
_B_ALL = np.concatenate(
    [_B_OMEGADOT.reshape(3, 60).T, _B_ACC.reshape(3, 60).T, _B_OMEGA.reshape(9, 60).T], axis=1
)


def _kinematic_tangents(tree, kin, q, qd):
    """Tangents of the link kinematics along the 3·nj state directions d = (q_j, q̇_j, q̈_j).

    Returns th, do (n, nl, D, 3) in base components (the rotation tangent θ with
    ∂R = [θ]×·R, and ∂o) and tk (n, D, nl, 9), the tangents of (ω, ω̇, a − g) side by side
    in link components (directions first, so that the contraction's sum over the links
    and components is one product without a copy).
    """
    R, omega, omegadot, acc = kin["R"], kin["omega"], kin["omegadot"], kin["acc"]
    n, nl = q.shape
    D = 3 * nl
    th = np.zeros((n, nl, D, 3))
    do = np.zeros((n, nl, D, 3))
    tk = np.zeros((n, D, nl, 9))
    dw, dwd, dacc = (tk[..., c : c + 3].transpose(0, 2, 1, 3) for c in (0, 3, 6))  # views
    zero3 = np.zeros((n, 3))
    zeroD = np.zeros((n, D, 3))
    g = np.broadcast_to(-np.asarray(tree.gravity, dtype=float), (n, 3))
    for j in range(nl):
        p = int(tree.parent[j])
        a = np.asarray(tree.axis[j], dtype=float)
        rev = tree.joint_types[j] == REVOLUTE
        if p < 0:
            Rp = np.broadcast_to(_E3, (n, 3, 3))
            wp, wdp, accp = zero3, zero3, g
            thp, dop, dwp, dwdp, daccp = zeroD, zeroD, zeroD, zeroD, zeroD
        else:
            Rp, wp, wdp, accp = R[:, p], omega[:, p], omegadot[:, p], acc[:, p]
            thp, dop, dwp, dwdp, daccp = th[:, p], do[:, p], dw[:, p], dwd[:, p], dacc[:, p]
        Rpj = np.swapaxes(Rp, -1, -2) @ R[:, j]  # the joint's rotation, parent from link
        if rev:
            r = np.broadcast_to(np.asarray(tree.translation[j], dtype=float), (n, 3))
        else:  # ∂r = u_a along q_j only
            ua = np.asarray(tree.rotation[j], dtype=float) @ a
            r = tree.translation[j] + q[:, j, None] * ua
        wr = _cross(wp, r)
        a_o = accp + _cross(wdp, r) + _cross(wp, wr)
        dwr = _cross(dwp, r[:, None])  # ∂(ω_p × r)
        da_o = daccp + _cross(dwdp, r[:, None]) + _cross(dwp, wr[:, None])
        if not rev:
            dwr[:, j] += _cross(wp, ua)
            da_o[:, j] += _cross(wdp, ua)
        da_o += _cross(wp[:, None], dwr)
        # Rpjᵀ·x for every sample (and direction): x as rows times Rpj
        X = np.stack([wp, wdp, a_o], axis=1) @ Rpj  # (n, 3, 3): rows w_in, wd_in, a_in
        w_in, wd_in, a_in = X.transpose(1, 0, 2)
        dw_in, dwd_in, da_in = (
            (np.concatenate([dwp, dwdp, da_o], axis=1) @ Rpj)
            .reshape(n, 3, D, 3)
            .transpose(1, 0, 2, 3)
        )
        if rev:  # ∂Rpjᵀ/∂q_j = −[a]×·Rpjᵀ
            aX = _cross(a, X)
            dw_in[:, j] -= aX[:, 0]
            dwd_in[:, j] -= aX[:, 1]
            da_in[:, j] -= aX[:, 2]
        qa = qd[:, j, None] * a  # (n, 3)
        if rev:
            dw[:, j] = dw_in
            dw[:, j, nl + j] += a
            dwd[:, j] = dwd_in + _cross(dw_in, qa[:, None])
            dwd[:, j, nl + j] += _cross(w_in, a)
            dwd[:, j, 2 * nl + j] += a
            dacc[:, j] = da_in
        else:
            dw[:, j] = dw_in
            dwd[:, j] = dwd_in
            dacc[:, j] = da_in + 2.0 * _cross(dw_in, qa[:, None])
            dacc[:, j, nl + j] += 2.0 * _cross(w_in, a)
            dacc[:, j, 2 * nl + j] += a
        th[:, j] = thp
        if rev:
            th[:, j, j] += kin["axis"][:, j]
        rb = (r[:, None, :] @ np.swapaxes(Rp, -1, -2))[:, 0]
        do[:, j] = dop + _cross(thp, rb[:, None])
        if not rev:
            do[:, j, j] += (Rp @ ua[:, None])[..., 0]
    return th, do, tk


def torque_regressor_contraction(tree, q, qd, qdd, weights):
    """s = Σ_{k,p} w_{m,k,p}·W_{k,p} and its exact state derivatives (the section comment above;
    tested against central differences of :func:`torque_regressor` in tests/test_design.py).

    q, qd, qdd : (n, nj), rad or m and their rates.  weights : (n, m, nj, 10·nl), the
    weight of each regressor entry (``models.joint_tree.torque_regressor`` layout) per output m;
    or a function of the regressor W = :func:`torque_regressor` at these states (n, nj,
    10·nl) that returns them (the excitation design's ∂f/∂W).  Returns s (n, m) and
    ds (n, m, 3, nj): ∂s/∂q, ∂s/∂q̇, ∂s/∂q̈ along axis 2.
    """
    q, qd, qdd = _states(tree, q, qd, qdd)
    kin_cm = _kinematics_cm(tree, q, qd, qdd)  # once, for the regressor and the tangents
    kin = _sample_major(kin_cm)
    R, o, u = kin["R"], kin["o"], kin["axis"]
    n, nl = q.shape
    Yb = body_regressor(kin["omega"], kin["omegadot"], kin["acc"])  # (n, nl, 6, 10)
    if callable(weights):
        W = np.empty((n, nl, nl * 10))
        _regressor_block(tree, kin_cm, W)  # the rows of torque_regressor, from the same pass
        weights = weights(W)
    w = np.asarray(weights, dtype=float).reshape(n, -1, nl, nl, 10)
    w = w * tree.subtree[None, None, :, :, None]  # only the links beyond joint k act on it
    y = (Yb[:, None, None] @ w[..., None])[..., 0]  # link wrenches per weight, link comps
    F = np.einsum("niab,nmkib->nmkia", R, y[..., 0:3])  # base components
    M = np.einsum("niab,nmkib->nmkia", R, y[..., 3:6])
    rki = o[:, None, :, :] - o[:, :, None, :]  # (n, k, i, 3): o_i − o_k
    rev = np.array([t == REVOLUTE for t in tree.joint_types])
    uk = u[:, None, :, None, :]  # (n, 1, k, 1, 3)
    # line_k·(F; N): revolute u_k·(M + r × F), prismatic u_k·F
    P = np.where(rev[None, None, :, None, None], M + _cross(rki[:, None], F), F)
    s = np.einsum("nmkic,nkc->nm", P, u)

    # the adjoint of the body regressor of each link: Λ_i = Σ_k ℓ_ki ⊗ w_ki (link components)
    lm = (u[:, None] @ R).transpose(0, 2, 1, 3)  # R_iᵀ u_k, (n, k, i, 3)
    lf_rev = (_cross(u[:, :, None, :], rki)[..., None, :] @ R[:, None])[..., 0, :]
    ell = np.concatenate(
        [
            np.where(rev[None, :, None, None], lf_rev, lm),
            np.where(rev[None, :, None, None], lm, 0.0),
        ],
        axis=-1,
    )  # (n, k, i, 6)
    Lam = np.einsum("nkia,nmkis->nmias", ell, w)
    # ⟨Λ, ∂Y_b⟩ along ω̇_c, a_c (constant) and ω_c (linear in ω), one product
    G = (Lam.reshape(-1, 60) @ _B_ALL).reshape(*Lam.shape[:3], 15)
    g_wd, g_acc = G[..., 0:3], G[..., 3:6]
    g_w = np.einsum("nmiac,nia->nmic", G[..., 6:15].reshape(*Lam.shape[:3], 3, 3), kin["omega"])
    th, do, tk = _kinematic_tangents(tree, kin, q, qd)
    D = 3 * nl
    # Σ_i g_i·t_i over the links and components, one batched product per sample
    gcat = np.concatenate([g_w, g_wd, g_acc], axis=-1).reshape(n, -1, nl * 9)
    ds = gcat @ tk.reshape(n, D, nl * 9).transpose(0, 2, 1)
    # the geometry: ∂u_k = θ_k × u_k, ∂R_i·x = θ_i × (R_i x), ∂o
    du = _cross(th, u[:, :, None, :])  # (n, k, D, 3)
    ds += np.einsum("nkdc,nmkc->nmd", du, P.sum(axis=3))
    FxU = _cross(F, uk)  # (n, m, k, i, 3)
    MxU = _cross(M, uk)
    revk = rev[None, None, :, None, None]
    # revolute: u·(θ_i × M) + (δo_i − δo_k)·(F × u) + θ_i·(u (r·F) − r (u·F)); prismatic u·(θ_i × F)
    Vth = np.where(
        revk,
        MxU
        + uk * np.einsum("nkic,nmkic->nmki", rki, F)[..., None]
        - rki[:, None] * np.einsum("nkc,nmkic->nmki", u, F)[..., None],
        FxU,
    )
    thT = th.transpose(0, 1, 3, 2).reshape(n, nl * 3, D)
    ds += Vth.sum(axis=2).reshape(n, -1, nl * 3) @ thT
    Fu = np.where(revk, FxU, 0.0)
    doT = do.transpose(0, 1, 3, 2).reshape(n, nl * 3, D)
    ds += (Fu.sum(axis=2) - Fu.sum(axis=3)).reshape(n, -1, nl * 3) @ doT
    return s, ds.reshape(n, -1, 3, nl)


# ---------------------------------------------------------------------------------------
# forward dynamics: M(q), the bias torques and q̈ (vectorized over samples)
# ---------------------------------------------------------------------------------------
def _pi_array(tree: JointTree, pi) -> np.ndarray:
    pi = tree.pi if pi is None else np.asarray(pi, dtype=float)
    if pi.size != 10 * tree.n_links:
        raise ValueError(f"Expected `pi` with {10 * tree.n_links} entries, got {pi.shape}")
    return pi.reshape(tree.n_links, 10)


def _joint_lines(tree: JointTree, kin) -> np.ndarray:
    """(n, nj, 6): each joint's actuated direction in Plücker form (base components, about
    the base origin), [o_j × u_j ; u_j] (revolute) or [u_j ; 0] (prismatic).  Paired with a
    wrench (F; N) it gives the joint torque; as a twist (v_0; ω) it is the motion of the
    joint's subtree per unit q̇_j (v_0 the velocity of the point at the base origin)."""
    o, u = kin["o"], kin["axis"]
    line = np.zeros(o.shape[:2] + (6,))
    pris = tree.prismatic
    line[:, ~pris, 0:3] = _cross(o[:, ~pris], u[:, ~pris])
    line[:, ~pris, 3:6] = u[:, ~pris]
    line[:, pris, 0:3] = u[:, pris]
    return line


def rnea(tree: JointTree, q, qd, qdd, pi=None, *, gravity: bool = True) -> np.ndarray:
    """Joint torques τ(q, q̇, q̈) by the Newton–Euler wrenches, shape (n_samples, n_joints),
    N·m or N — equal to :func:`inverse_dynamics` (the same balance, module docstring) but
    without forming the regressor: link i's wrench about its origin, link components, is

        f_i = m·a_o + ω̇ × h + ω × (ω × h),   n_i = h × a_o + I_o·ω̇ + ω × (I_o·ω)

    (h = m·c, I_o about the link origin, a_o = acceleration of the origin minus gravity).
    q, qd, qdd : shape (n_samples, n_joints) or (n_joints,).  pi : shape (n_links, 10) or
    (10·n_links,), link frames; default the tree's prior.  gravity : False drops g (the
    tree with zero gravity).
    """
    pi = _pi_array(tree, pi)
    if not gravity:
        from dataclasses import replace

        tree = replace(tree, gravity=np.zeros(3))
    return _rnea(tree, forward_kinematics(tree, q, qd, qdd), pi)


def _rnea(tree: JointTree, kin, pi: np.ndarray) -> np.ndarray:
    w, wd, a, R, o = kin["omega"], kin["omegadot"], kin["acc"], kin["R"], kin["o"]
    m = pi[:, 0]
    h = np.broadcast_to(pi[:, 1:4], w.shape)
    I_o = inertia_matrix(pi[:, 4:10])  # (nl, 3, 3)
    f = m[None, :, None] * a + _cross(wd, h) + _cross(w, _cross(w, h))
    Iw = np.einsum("lab,nlb->nla", I_o, w)
    n_o = _cross(h, a) + np.einsum("lab,nlb->nla", I_o, wd) + _cross(w, Iw)
    F = np.einsum("nlab,nlb->nla", R, f)  # base components
    N = np.einsum("nlab,nlb->nla", R, n_o) + _cross(o, F)  # about the base origin
    wrench = np.concatenate([F, N], axis=-1)  # (n, nl, 6)
    carried = np.einsum("ji,nia->nja", tree.subtree.astype(float), wrench)
    return np.einsum("nja,nja->nj", _joint_lines(tree, kin), carried)


def mass_matrix(tree: JointTree, q, pi=None) -> np.ndarray:
    """The joint-space mass matrix M(q), shape (n_samples, n_joints, n_joints), kg·m², kg·m
    or kg (composite rigid bodies, vectorized over samples).

    Link i's spatial inertia about the base origin, base components, maps the acceleration
    twist (a_0; ω̇) (a_0 of the body point at the base origin) to its wrench (F; N_0):

        Φ_i = [[m·1, −(m·o + h_w)~], [(m·o + h_w)~, I_0]],
        I_0 = R·I_o·Rᵀ − m·õ·õ − õ·h̃_w − h̃_w·õ,   h_w = R·h,

    with o the link origin and R base from link.  With the composite Φᶜ_j = Σ_{i ∈
    subtree(j)} Φ_i and S_j the joint's Plücker direction (:func:`_joint_lines`),
    M_jk = S_jᵀ·Φᶜ_j·S_k for k an ancestor of j (or j itself), M_kj = M_jk, and 0 for joints
    on different branches.  q : shape (n_samples, n_joints) or (n_joints,); pi as in
    :func:`rnea`.
    """
    pi = _pi_array(tree, pi)
    q = np.asarray(q, dtype=float)
    if q.ndim == 1:
        q = q[None, :]
    zero = np.zeros_like(q)
    return _mass_matrix(tree, forward_kinematics(tree, q, zero, zero), pi)


def _mass_matrix(tree: JointTree, kin, pi: np.ndarray) -> np.ndarray:
    from sixdof_id.core.rotations import skew

    R, o = kin["R"], kin["o"]
    m = pi[:, 0]
    h_w = np.einsum("nlab,lb->nla", R, pi[:, 1:4])
    I_ow = R @ inertia_matrix(pi[:, 4:10])[None] @ np.swapaxes(R, -1, -2)
    ox, hx = skew(o), skew(h_w)
    I_0 = I_ow - m[None, :, None, None] * (ox @ ox) - ox @ hx - hx @ ox
    cx = skew(m[None, :, None] * o + h_w)
    ns, nl = o.shape[:2]
    Phi = np.zeros((ns, nl, 6, 6))
    Phi[..., 0:3, 0:3] = m[None, :, None, None] * np.eye(3)
    Phi[..., 0:3, 3:6] = -cx
    Phi[..., 3:6, 0:3] = cx
    Phi[..., 3:6, 3:6] = I_0
    composite = np.einsum("ji,niab->njab", tree.subtree.astype(float), Phi)
    S = _joint_lines(tree, kin)
    A = np.einsum("nja,njab,nkb->njk", S, composite, S)  # S_jᵀ·Φᶜ_j·S_k
    L = A * tree.subtree.T[None]  # k ancestor of j (or j)
    return L + np.swapaxes(L, -1, -2) - L * np.eye(tree.n_joints)[None]


def mass_matrix_and_bias(tree: JointTree, q, qd, pi=None) -> tuple[np.ndarray, np.ndarray]:
    """(M(q), b(q, q̇) = C(q, q̇)·q̇ + g(q)) from one pass of the kinematics: shapes
    (n_samples, n_joints, n_joints) and (n_samples, n_joints); τ = M·q̈ + b.  Arguments as
    in :func:`rnea` (:func:`mass_matrix`, :func:`rnea` with q̈ = 0)."""
    pi = _pi_array(tree, pi)
    q, qd, _ = _states(tree, q, qd, np.zeros_like(np.asarray(q, dtype=float)))
    kin = forward_kinematics(tree, q, qd, np.zeros_like(q))
    return _mass_matrix(tree, kin, pi), _rnea(tree, kin, pi)


# ---------------------------------------------------------------------------------------
# builders
# ---------------------------------------------------------------------------------------
def tree_from_robot(robot) -> JointTree:
    """The YAML robot (:class:`sixdof_id.models.robot.Robot`) as a :class:`JointTree`.

    Hinge j becomes revolute joint j about its child-frame axis s_c.  The link frame of
    body j sits at its inner hinge point O_j with the body's axes (the body frame moved
    from the centroid by C_jj), so q_j is the hinge angle θ_j of SPEC §7 (zero at the rest
    pose, right-handed about the axis).  Placement: R = (A_p^rest)ᵀ·A_j^rest and
    t = C_pj − C_pp in the parent's link frame (root: A_j^rest and the world hinge point).
    Prior π: the body's mass and principal inertias with the centroid at −C_jj (NaN where
    the YAML gives none).  Limits are unknown (±inf).
    """
    from sixdof_id.core.rotations import rotation_from_quaternion
    from sixdof_id.generator.simulate import rest_quaternions

    try:
        rest = rotation_from_quaternion(rest_quaternions(robot))
    except ValueError as exc:
        from sixdof_id.models.robot import ConfigError

        raise ConfigError(f"{robot.source}: {exc}") from None
    n = robot.n_bodies
    rotation = np.empty((n, 3, 3))
    translation = np.empty((n, 3))
    pi = np.full((n, 10), np.nan)
    for b, (body, joint) in enumerate(zip(robot.bodies, robot.joints, strict=True)):
        p = joint.parent_index
        if p < 0:
            rotation[b], translation[b] = rest[b], joint.point_parent
        else:
            rotation[b] = rest[p].T @ rest[b]
            translation[b] = joint.point_parent - robot.joints[p].point_child
        if body.mass is not None and body.inertia is not None:
            from sixdof_id.core.inertia import parameters_from_inertia

            pi[b] = parameters_from_inertia(
                body.mass, -np.asarray(joint.point_child), np.diag(body.inertia)
            )
    inf = np.full(n, np.inf)
    return JointTree(
        joint_names=tuple(j.name for j in robot.joints),
        link_names=tuple(robot.body_names),
        joint_types=(REVOLUTE,) * n,
        parent=np.array([j.parent_index for j in robot.joints], dtype=int),
        rotation=rotation,
        translation=translation,
        axis=np.array([j.axis_child for j in robot.joints], dtype=float),
        pi=pi,
        gravity=np.asarray(robot.gravity, dtype=float),
        q_min=-inf,
        q_max=inf,
        qd_max=inf,
        qdd_max=inf,
        tau_max=inf,
        name=robot.name,
        source=robot.source,
    )


def _import_pinocchio(src: str, what: str):
    from sixdof_id.models.robot import ConfigError

    try:
        import pinocchio as pin
    except ImportError:
        raise ConfigError(
            f"{src}: reading {what} needs Pinocchio; install the extra: pip install "
            "'sixdof-id[urdf]'"
        ) from None
    return pin


def _read_xml(path: Path, kind: str):
    """The root element of a URDF or MJCF file, read by the bounded, entity-free reader of
    ``io.robot_xml_check`` (ConfigError naming the file and line otherwise)."""
    from sixdof_id.io import robot_xml_check as rx

    depth = rx.MAX_DEPTH_URDF if kind == "urdf" else rx.MAX_DEPTH_MJCF
    what = "URDF" if kind == "urdf" else "MJCF model"
    return rx.read_xml(path, what=what, max_depth=depth)


def tree_from_urdf(path, lock=None, logged=None) -> JointTree:
    """Read a URDF with Pinocchio's reader (the ``urdf`` extra: PyPI ``pin``).

    Only the kinematic/dynamic model is built, no geometry, so missing meshes and
    ``package://`` paths do not matter.  Fixed joints are merged by Pinocchio (their
    links' inertials added to the parent link, moved by the parallel-axis rule and rotated
    into the parent's link frame); continuous joints are revolute joints without position
    limits (q is the angle in rad, not Pinocchio's (cos q, sin q)).  π is each link's
    URDF inertial in its link (joint) frame; the limits are the URDF's ``<limit>``
    (position, velocity, effort; no acceleration: NaN).

    lock : {joint name: position (rad or m)} joints held fixed at that position (their
        child link merged into the parent link, :func:`reduce_model`).
    logged : the joint names the data have columns for (None: every joint).  A joint
        outside it is locked at the URDF's zero; a ``<mimic>`` joint whose leader is
        locked is locked at multiplier·value + offset (the notes of the tree say so).

    The file is checked first (``io.robot_xml_check``: bounded, entity-free, the element
    named) and Pinocchio reads only its checked dynamic part (links, inertials, joints), its
    stderr kept off the terminal.

    Raises :class:`sixdof_id.models.robot.ConfigError` (one sentence naming the file, and the line,
    link / joint and attribute where there is one) for a missing or invalid file, a floating
    or planar joint, a mimic joint whose leader stays free, or a missing ``pin``;
    :class:`sixdof_id.io.OptionError` for a ``lock`` name that is not a movable joint of
    the model.
    """
    from sixdof_id.models.robot import ConfigError

    path = Path(path)
    src = str(path)
    from sixdof_id.io import robot_xml_check as rx

    root = _read_xml(path, "urdf")
    if root.tag != "robot":
        raise ConfigError(
            f"{src}: not a URDF; expected a <robot> root element, got <{root.tag[:40]}>"
        )
    check = rx.check_urdf(src, root)  # one sentence naming the element, before the parser
    text = rx.urdf_text(root, check, name=path.stem or "robot")  # what was checked, only
    pin = _import_pinocchio(src, "a URDF")
    with rx.quiet_stderr() as err:  # urdfdom's diagnostics stay off the terminal
        try:
            # mimic joints are read as independent joints here; reduce_model couples them
            model, failure = pin.buildModelFromXML(text), None
        except Exception as exc:  # Pinocchio raises ValueError / RuntimeError with its reason
            model, failure = None, exc
    if model is None:
        reason = rx.pinocchio_reason(failure, err.text)
        raise ConfigError(f"{src}: not a valid URDF ({reason})")
    rx.check_parsed(model, src, check.total_mass, err.text)
    with rx.quiet_stderr():
        model, notes = reduce_model(model, pin, src, lock=lock, logged=logged, mimic=check.mimic)
    tree = _tree_from_pinocchio(model, pin, name=root.get("name") or path.stem, source=src)
    return _with_notes(tree, [*check.notes, *notes])


def tree_from_mjcf(path, lock=None, logged=None) -> JointTree:
    """Read a MuJoCo MJCF model (``<mujoco>``) with Pinocchio's MJCF reader.

    Bodies without joints are welded to their parent (inertia merged as for a URDF fixed
    joint); each ``hinge`` / ``slide`` joint is a revolute / prismatic joint (a hinge
    without a range is continuous).  A body without ``<inertial>`` takes the inertia
    Pinocchio derives from its geoms (Pinocchio 4.1: a 0.2 m box of density 1000 is 8 kg,
    0.0533 kg·m²).  ``lock`` and ``logged`` as in
    :func:`tree_from_urdf`.  ConfigError for a free or ball joint, a body with several
    joints, or an ``<equality>`` joint coupling (not supported).
    """
    from sixdof_id.models.robot import ConfigError

    path = Path(path)
    src = str(path)
    from sixdof_id.io import robot_xml_check as rx

    root = _read_xml(path, "mjcf")
    if root.tag != "mujoco":
        raise ConfigError(f"{src}: not an MJCF model; expected a <mujoco> root element")
    check = rx.check_mjcf(src, root)  # one sentence naming the element, before the parser
    pin = _import_pinocchio(src, "an MJCF model")
    for eq in root.iter("equality"):
        if eq.find("joint") is not None:
            raise ConfigError(
                f"{src}: <equality><joint> couplings are not supported; lock the coupled "
                "joint with --lock NAME=VALUE or remove the coupling"
            )
    with rx.quiet_stderr() as err:  # the parser's diagnostics stay off the terminal
        try:
            model, failure = pin.buildModelFromMJCF(str(path)), None
        except Exception as exc:
            model, failure = None, exc
    if model is None:
        reason = rx.pinocchio_reason(failure, err.text)
        raise ConfigError(f"{src}: not a valid MJCF model ({reason})")
    if isinstance(model, tuple):
        model = model[0]
    rx.check_parsed(model, src, None, err.text)
    with rx.quiet_stderr():
        model, notes = reduce_model(model, pin, src, lock=lock, logged=logged, mimic={})
    tree = _tree_from_pinocchio(model, pin, name=root.get("model") or path.stem, source=src)
    # a slide joint's range is a length: Pinocchio 3-4 converts it as an angle in degrees
    ranges = check.slide_ranges
    if ranges:
        from dataclasses import replace

        q_min, q_max = tree.q_min.copy(), tree.q_max.copy()
        for j, name in enumerate(tree.joint_names):
            if name in ranges and tree.joint_types[j] == PRISMATIC:
                q_min[j], q_max[j] = ranges[name]
        tree = replace(tree, q_min=q_min, q_max=q_max)
    return _with_notes(tree, [*check.notes, *notes])


def _with_notes(tree: JointTree, notes) -> JointTree:
    from dataclasses import replace

    return replace(tree, notes=(*notes, *tree.notes)) if notes else tree


def reduce_model(model, pin, source: str, *, lock=None, logged=None, mimic=None):
    """(Pinocchio model with the locked joints turned fixed, notes).

    Which joints are locked, and at what position (rad or m):

    * every joint named in ``lock`` (``{name: value}``), at its value (why: "given");
    * with ``logged`` (the joint names the data have columns for), every other joint,
      at the model's zero (why: "no column in DATA") — but only when no such joint
      carries a logged joint and some joint is logged; otherwise (a column missing in the
      middle of the chain, or none at all) nothing is locked for want of a column and the
      data reader names the missing column;
    * a ``<mimic>`` joint (``mimic[name] = (leader, multiplier, offset)``) whose leader is
      locked, at multiplier·value_leader + offset (why: "mimics LEADER").  A mimic joint
      whose leader stays free and that is not locked itself is a ConfigError (following a
      logged leader is not supported).

    ``pin.buildReducedModel`` merges each locked joint's child link into its parent link
    (inertia moved and rotated into the parent's frame at the locked pose).
    """
    from sixdof_id.io import OptionError
    from sixdof_id.models.robot import ConfigError

    lock = dict(lock or {})
    mimic = dict(mimic or {})
    names = list(model.names)[1:]
    index = {n: i + 1 for i, n in enumerate(names)}
    for name, value in lock.items():
        if name not in index:
            raise OptionError(
                f"--lock {name}: {source} has no movable joint {name!r}; its joints are "
                f"{', '.join(names)}"
            )
        if not (isinstance(value, int | float) and math.isfinite(value)):
            raise OptionError(f"--lock {name}: expected a finite position, got {value!r}")
    for name, (leader, _, _) in mimic.items():
        if leader not in index:
            raise ConfigError(
                f"{source}: joint {name!r} mimics {leader!r}, which is not a movable joint"
            )
    logged_set = None if logged is None else set(logged)

    def unit(i):
        return "m" if model.joints[i].shortname().startswith("JointModelP") else "rad"

    def resolve(auto: bool) -> dict[str, tuple[float, str]]:
        out = {name: (float(value), "given") for name, value in lock.items()}
        if auto and logged_set is not None:
            for name in names:
                if name not in out and name not in logged_set and name not in mimic:
                    out[name] = (0.0, "no column in DATA")
        changed = True  # mimic joints follow a locked leader (chains resolved in turn)
        while changed:
            changed = False
            for name, (leader, mult, off) in mimic.items():
                if name not in out and leader in out:
                    out[name] = (
                        mult * out[leader][0] + off,
                        f"mimics {leader}: q = {mult:g}·q_{leader} + {off:g}",
                    )
                    changed = True
        return out

    locked = resolve(auto=True)
    # a joint without a column that carries logged joints (a column missing in the middle
    # of the chain), or no column at all: nothing is locked for want of columns, and the
    # data reader names the missing column and the file
    auto = [n for n, (_, why) in locked.items() if why == "no column in DATA"]
    free = [n for n in names if n not in locked]
    fall_back = bool(auto) and (
        not free or any(_is_ancestor(model, index[a], index[n]) for a in auto for n in free)
    )
    if fall_back:
        locked = resolve(auto=False)
    else:
        for name, (leader, _, _) in mimic.items():
            if name not in locked:
                raise ConfigError(
                    f"{source}: joint {name!r} mimics {leader!r}, which stays free; following "
                    f"a free leader is not supported: lock it with --lock {name}=VALUE (or "
                    f"lock {leader})"
                )
    if not locked:
        return model, []
    q_ref = pin.neutral(model)
    for name, (value, _) in locked.items():
        jm = model.joints[index[name]]
        if jm.nq == 1:
            q_ref[jm.idx_q] = value
        elif jm.nq == 2:  # continuous: (cos q, sin q)
            q_ref[jm.idx_q : jm.idx_q + 2] = (math.cos(value), math.sin(value))
        else:
            raise ConfigError(
                f"{source}: joint {name!r} ({jm.shortname()}) cannot be locked at one value"
            )
    ids = sorted(index[n] for n in locked)
    # Pinocchio's reduction refuses a link named like a joint (SO-100: joint and link
    # "gripper"); such links are renamed for the reduction and back after it
    tag = "#sixdof-id-link"
    joint_names = set(model.names)
    for k, f in enumerate(model.frames):
        if f.type != pin.FrameType.JOINT and f.name in joint_names:
            f.name += tag
            model.frames[k] = f
    try:
        reduced = pin.buildReducedModel(model, ids, q_ref)
    except Exception as exc:  # Pinocchio's reason, in one sentence
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise ConfigError(f"{source}: cannot lock {', '.join(locked)} ({reason})") from None
    for m in (model, reduced):
        for k, f in enumerate(m.frames):
            if f.name.endswith(tag):
                f.name = f.name[: -len(tag)]
                m.frames[k] = f
    notes = []
    for name in sorted(locked, key=index.get):
        value, why = locked[name]
        i = index[name]
        p = model.parents[i]
        while p > 0 and model.names[p] in locked:
            p = model.parents[p]
        into = repr(_link_of(model, pin, p)) if p > 0 else "the base"
        jm = model.joints[i]
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        outside = (
            f" (outside its limits [{lo:g}, {hi:g}] {unit(i)})"
            if jm.nq == 1 and hi > lo and abs(lo) < 1e300 and not lo <= value <= hi
            else ""
        )
        notes.append(
            f"joint {name!r} locked at {value:g} {unit(i)} ({why}){outside}: a fixed joint, "
            f"its link merged into {into}"
        )
    return reduced, notes


def _is_ancestor(model, i: int, k: int) -> bool:
    """Whether joint i is a strict ancestor of joint k (Pinocchio indices)."""
    p = model.parents[k]
    while p > 0:
        if p == i:
            return True
        p = model.parents[p]
    return False


def _link_of(model, pin, i: int) -> str:
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint == i:
            return f.name
    return model.names[i]


def _tree_from_pinocchio(model, pin, name: str, source: str) -> JointTree:
    from sixdof_id.models.robot import ConfigError

    n = model.njoints - 1
    if n == 0:
        raise ConfigError(f"{source}: the URDF has no revolute or prismatic joint")
    names, links, types = [], [], []
    parent = np.empty(n, dtype=int)
    rotation = np.empty((n, 3, 3))
    translation = np.empty((n, 3))
    axis = np.empty((n, 3))
    pi = np.empty((n, 10))
    lim = {k: np.empty(n) for k in ("q_min", "q_max", "qd_max", "tau_max")}
    body_of = {}
    for f in model.frames:
        if f.type == pin.FrameType.BODY and f.parentJoint not in body_of:
            body_of[f.parentJoint] = f.name
    for i in range(1, n + 1):
        jm = model.joints[i]
        jname = model.names[i]
        if jm.nv != 1:
            raise ConfigError(
                f"{source}: joint {jname!r} ({jm.shortname()}) has {jm.nv} degrees of "
                "freedom; expected revolute, continuous or prismatic joints"
            )
        jd = jm.createData()
        jm.calc(jd, pin.neutral(model)[jm.idx_q : jm.idx_q + jm.nq])
        S = np.asarray(jd.S).reshape(6)  # (linear; angular) motion subspace
        if np.linalg.norm(S[3:]) > 0.5:
            jtype, a = REVOLUTE, S[3:]
        else:
            jtype, a = PRISMATIC, S[:3]
        if not (np.all(np.isfinite(a)) and np.linalg.norm(a) > 0.5):  # unit, or zero
            raise ConfigError(
                f"{source}: joint {jname!r}: its axis is zero or not finite; expected a "
                "nonzero direction (<axis xyz=...>)"
            )
        names.append(jname)
        links.append(body_of.get(i, jname))
        types.append(jtype)
        parent[i - 1] = model.parents[i] - 1
        X = model.jointPlacements[i]
        rotation[i - 1] = X.rotation
        translation[i - 1] = X.translation
        axis[i - 1] = a / np.linalg.norm(a)
        pi[i - 1] = model.inertias[i].toDynamicParameters()
        iv = jm.idx_v
        if jm.nq == 1:
            lim["q_min"][i - 1] = model.lowerPositionLimit[jm.idx_q]
            lim["q_max"][i - 1] = model.upperPositionLimit[jm.idx_q]
        else:  # continuous (cos, sin) joints: no position limits
            lim["q_min"][i - 1], lim["q_max"][i - 1] = -np.inf, np.inf
        lim["qd_max"][i - 1] = model.velocityLimit[iv]
        lim["tau_max"][i - 1] = model.effortLimit[iv]
    for k in ("q_min", "q_max"):  # Pinocchio writes ±max-double for "no limit"
        big = np.abs(lim[k]) >= 1e300
        lim[k][big] = np.sign(lim[k][big]) * np.inf
    for k in ("qd_max", "tau_max"):
        bad = ~(lim[k] > 0) | (lim[k] >= 1e300)
        lim[k][bad] = np.inf
    # an empty range (lower = upper = 0 is a common placeholder) is no limit at all
    empty = ~(lim["q_max"] > lim["q_min"])
    notes = [
        f"joint {names[j]!r}: the position limits [{lim['q_min'][j]:g}, {lim['q_max'][j]:g}] "
        "are an empty range; treated as unknown"
        for j in np.nonzero(empty)[0]
    ]
    lim["q_min"][empty], lim["q_max"][empty] = -np.inf, np.inf
    return JointTree(
        joint_names=tuple(names),
        link_names=tuple(links),
        joint_types=tuple(types),
        parent=parent,
        rotation=rotation,
        translation=translation,
        axis=axis,
        pi=pi,
        gravity=np.asarray(model.gravity.linear, dtype=float),
        q_min=lim["q_min"],
        q_max=lim["q_max"],
        qd_max=lim["qd_max"],
        qdd_max=np.full(n, np.nan),
        tau_max=lim["tau_max"],
        name=name,
        source=source,
        notes=tuple(notes),
    )


def model_kind(path) -> str:
    """``"urdf"``, ``"mjcf"`` or ``"yaml"``: by suffix (``.urdf``; ``.xml`` and XML
    content is MJCF when its root is ``<mujoco``, else URDF), else by content."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".urdf":
        return "urdf"
    head = ""
    if path.is_file():
        try:
            with open(path, "rb") as fh:
                head = fh.read(4096).decode("utf-8", errors="replace")
        except OSError:
            head = ""
    body = re.sub(r"<\?.*?\?>|<!--.*?-->|<!DOCTYPE[^>]*>", "", head, flags=re.S).lstrip()
    if suffix == ".xml" or body.startswith("<"):
        if body.startswith("<mujoco"):
            return "mjcf"
        if body.startswith("<robot") or not path.is_file():
            return "urdf"
        from sixdof_id.io.robot_xml_check import root_tag  # past a long leading comment

        return "mjcf" if root_tag(path) == "mujoco" else "urdf"
    return "yaml"


def load_tree(path, lock=None, logged=None) -> JointTree:
    """A :class:`JointTree` from a URDF (``.urdf``/``.xml``, or XML content), an MJCF
    model (``<mujoco>`` root) or a YAML robot description (``sixdof_id.models.robot.load_robot``).

    lock, logged : as in :func:`tree_from_urdf` (URDF and MJCF only; a YAML robot's joints
    are all logged, and ``lock`` is an OptionError there).
    """
    kind = model_kind(path)
    if kind == "urdf":
        return tree_from_urdf(path, lock=lock, logged=logged)
    if kind == "mjcf":
        return tree_from_mjcf(path, lock=lock, logged=logged)
    if lock:
        from sixdof_id.io import OptionError

        raise OptionError(f"--lock: {path} is a YAML robot; --lock works with a URDF or MJCF")
    from sixdof_id.models.robot import ConfigError, load_robot

    robot = load_robot(path)
    if is_mechanism(robot):  # a mechanism config (parts:, `sixdof-id import`)
        raise ConfigError(
            f"{path}: a mechanism config (parts:) is not a joint tree; the joint-space "
            "commands (fit, design) take a URDF, an MJCF model or a revolute-tree YAML robot "
            "(bodies:), and a mechanism is identified by `sixdof-id solve CONFIG RUN "
            "--params full`"
        )
    return tree_from_robot(robot)


def pi_from_inertia(m: float, c, I_c) -> np.ndarray:
    """π (10,) from mass (kg), centroid c (3,) in the link frame (m) and the centroidal
    inertia I_c (3×3, kg·m², link axes); a convenience for building trees by hand."""
    from sixdof_id.core.inertia import parameters_from_inertia

    return parameters_from_inertia(np.float64(m), np.asarray(c, float), np.asarray(I_c, float))


__all__ = [
    "JOINT_TYPES",
    "PRISMATIC",
    "REVOLUTE",
    "JointTree",
    "forward_kinematics",
    "inverse_dynamics",
    "load_tree",
    "mass_matrix",
    "mass_matrix_and_bias",
    "model_kind",
    "pi_from_inertia",
    "reduce_model",
    "rnea",
    "torque_regressor",
    "torque_regressor_contraction",
    "tree_from_robot",
    "tree_from_mjcf",
    "tree_from_urdf",
]

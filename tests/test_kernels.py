"""The kernel interface and its two backends (issue 8 §1, STYLE §13).

Each kernel is checked against an independent formula (scipy's Rotation, the quaternion
product, numpy's cross products, the (6, 10) body regressor of ``regressor``), and the
numpy backend against the compiled (numba) and the native (C) backends on the same inputs.
Seeded RNG throughout.
"""

from __future__ import annotations

import inspect

import numpy as np
import pytest
from native_util import native_skip_reason
from scipy.spatial.transform import Rotation

from sixdof_id.core import inertia as regressor
from sixdof_id.kernels import body, interface, ops
from sixdof_id.kernels import numpy as knp
from sixdof_id.wrench import identify, structured

RNG_SEED = 20220499


@pytest.fixture(params=["compiled", "native"])
def fast_backend(request):
    """The backends that run the kernels one sample at a time: the compiled one (skipped
    without numba) and the native one (built at install; ``native_util``)."""
    if request.param == "compiled":
        pytest.importorskip("numba")
        from sixdof_id.kernels import compiled

        return compiled
    if native_skip_reason() is not None:
        pytest.skip(native_skip_reason())
    from sixdof_id.kernels import native

    return native


def unit_quaternions(n, seed=RNG_SEED):
    q = np.random.default_rng(seed).standard_normal((n, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_rotation_equals_scipy():
    L = unit_quaternions(200)
    A = np.stack(body.rotation(*L.T), axis=-1).reshape(-1, 3, 3)
    ref = Rotation.from_quat(L, scalar_first=True).as_matrix()
    np.testing.assert_allclose(A, ref, rtol=0, atol=1e-14)


def test_gt_times_is_the_quaternion_product():
    """½Gᵀ(Λ)·ω(i) = ½·Λ ⊗ (0, ω(i)) (scalar first), the rate of Λ (SPEC §2)."""
    L = unit_quaternions(50)
    w = np.random.default_rng(1).standard_normal((50, 3))
    got = np.stack(body.gt_times(*L.T, *w.T), axis=-1)
    l0, e = L[:, :1], L[:, 1:]
    ref = np.concatenate([-np.sum(e * w, axis=1, keepdims=True), l0 * w + np.cross(e, w)], axis=1)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14)


def test_euler_regressor_is_a_selection_of_the_body_regressor():
    rng = np.random.default_rng(2)
    w, d = rng.standard_normal((2, 40, 3))
    W = np.stack(body.euler_regressor(w.T, d.T), axis=-1).reshape(-1, 3, 3)
    Y = regressor.body_regressor(w, d, np.zeros_like(w))
    P = regressor.selection_known_centroid(np.zeros(3))
    np.testing.assert_allclose(W, (Y @ P)[:, 3:, 1:], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(identify.inertia_regressor(w, d), (Y @ P)[:, 3:, 1:])
    J = rng.uniform(0.5, 2.0, 3)
    np.testing.assert_allclose(
        np.stack(body.inertial_moment(W.reshape(-1, 9).T, J), axis=-1),
        J * d + np.cross(w, J * w),
        rtol=1e-14,
        atol=1e-14,
    )


def test_wrench_balance_equals_the_reference_sums(branch_case):
    robot, s = branch_case.robot, branch_case.samples
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    x, y, W, t = (np.moveaxis(a, -1, 0) for a in knp.regressors(
        geo, s.quaternion, s.omega, s.omegadot, s.acc, s.force, s.moment, chunk=37
    ))  # fmt: skip
    ref = identify.regressors(robot, branch_case.state, s.force, s.moment)
    for got, want in ((x, ref.x), (y, ref.y), (W, ref.W), (t, ref.t)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-9 * np.abs(want).max())


def test_rotation_partials_equal_central_differences():
    """∂(A(Λ)·C)/∂Λ of ``body.rotation_partials`` against central differences of A(Λ)·C
    (h = ε^(1/3)·max(1, |λ|)), also off the unit sphere (A of Eq. 24 is a polynomial)."""
    L = 1.3 * unit_quaternions(20, seed=4)
    C = (0.3, -1.2, 0.7)
    got = np.stack(body.rotation_partials(*L.T, C), axis=-1).reshape(-1, 3, 4)
    want = np.empty_like(got)
    for m in range(4):
        h = np.finfo(float).eps ** (1 / 3) * np.maximum(1.0, np.abs(L[:, m]))
        d = np.zeros_like(L)
        d[:, m] = h
        Ap = np.stack(body.rotation(*(L + d).T), axis=-1).reshape(-1, 3, 3)
        Am = np.stack(body.rotation(*(L - d).T), axis=-1).reshape(-1, 3, 3)
        want[:, :, m] = (Ap - Am) @ np.array(C) / (2 * h[:, None])
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)


def test_quaternion_acceleration_is_the_second_derivative():
    """Λ̈ = ½Gᵀω̇(i) − ¼|ω|²Λ of ``body.quaternion_acceleration`` keeps |Λ| = 1 to second
    order: Λ·Λ̈ + |Λ̇|² = 0 with Λ̇ = ½Gᵀω(i) (SPEC §2)."""
    L = unit_quaternions(30, seed=5)
    w, d = np.random.default_rng(6).standard_normal((2, 30, 3))
    ww = np.sum(w * w, axis=1)
    Ldd = np.stack(body.quaternion_acceleration(*L.T, ww, *d.T), axis=-1)
    Ld = 0.5 * np.stack(body.gt_times(*L.T, *w.T), axis=-1)
    np.testing.assert_allclose(np.sum(L * Ldd, 1) + np.sum(Ld * Ld, 1), 0, atol=1e-14)
    Gt_d = np.stack(body.gt_times(*L.T, *d.T), axis=-1)
    np.testing.assert_allclose(Ldd, 0.5 * Gt_d - 0.25 * ww[:, None] * L, rtol=0, atol=1e-15)


@pytest.mark.parametrize("form", ["dot", "paper"])
def test_data_rows_equal_the_dense_rows(branch_case, form):
    """``data_rows`` (the fast path's data residual) equals Φ_q·q̈ − ζ of the dense Φ_q and ζ
    of ``constraints`` row by row, its term scale |Φ_q|·|q̈| + |ζ|, ‖Φ_q‖_F and ‖ζ‖, on
    inconsistent data; the term scale does not change the rows, and the dot form's data
    check equals the λ sweep's (``dot_form``)."""
    from sixdof_id.equations.constraints import constraint_jacobian, zeta

    robot, s, st = branch_case.robot, branch_case.samples, branch_case.state
    acc = s.acc.copy()
    acc[:, 1] += 0.02  # a data residual far from round-off
    P = constraint_jacobian(robot, st.L, form, st.A)
    z = zeta(robot, st.L, st.Ldot, form, st.A)
    q = st.qddot().copy()
    q[:, 7:10] = acc[:, 1]
    R = np.einsum("nij,nj->ni", P, q) - z
    S = np.einsum("nij,nj->ni", np.abs(P), np.abs(q)) + np.abs(z)
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    args = (geo, s.quaternion, s.omega, s.omegadot, acc)
    o = knp.data_rows(*args, paper=form == "paper", term_scale=True, chunk=13)
    np.testing.assert_allclose(o["rows"], R, rtol=0, atol=1e-13 * S.max())
    np.testing.assert_allclose(o["scale"], S, rtol=1e-13, atol=0)
    np.testing.assert_allclose(o["fro"], np.linalg.norm(P, axis=(1, 2)), rtol=1e-13)
    np.testing.assert_allclose(o["zeta"], np.linalg.norm(z, axis=1), rtol=1e-13)
    np.testing.assert_allclose(o["dres"], np.linalg.norm(R, axis=1), rtol=1e-12)
    off = knp.data_rows(*args, paper=form == "paper")
    assert off["scale"] is None
    for key in ("rows", "fro", "zeta", "dres", "drel"):
        np.testing.assert_array_equal(off[key], o[key])
    if form == "dot":
        d = knp.dot_form(*args, s.moment, rank_rtol=1e-10, gnorm=9.80665)
        np.testing.assert_allclose(d["dres"], o["dres"], rtol=1e-14)
        np.testing.assert_allclose(d["drel"], o["drel"], rtol=1e-14)


@pytest.mark.parametrize("form", ["dot", "paper"])
def test_data_rows_backends_agree(branch_case, form, fast_backend):
    compiled = fast_backend
    robot, s = branch_case.robot, branch_case.samples
    acc = s.acc.copy()
    acc[:, 1] += 0.02
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    args = (geo, s.quaternion, s.omega, s.omegadot, acc)
    a = knp.data_rows(*args, paper=form == "paper", term_scale=True, chunk=16)
    b = compiled.data_rows(*args, paper=form == "paper", term_scale=True)
    # the rows are differences of terms up to |scale|: their round-off is relative to it
    big = {"rows": b["scale"].max(), "dres": b["scale"].max(), "drel": 1.0}
    for key in ("rows", "scale", "fro", "zeta", "dres", "drel"):
        atol = 1e-13 * big.get(key, np.abs(b[key]).max())
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=atol, err_msg=key)
    assert compiled.data_rows(*args, paper=form == "paper")["scale"] is None


def test_folding_only_touches_float_constants():
    a = np.arange(3.0)
    assert ops.mul(0.0, a) == 0.0 and ops.mul(a, 1.0) is a and ops.add(0.0, a) is a
    np.testing.assert_array_equal(ops.mul(-1.0, a), -a)
    np.testing.assert_array_equal(ops.sub(0.0, a), -a)
    np.testing.assert_array_equal(ops.positive_or_one(np.array([-1.0, 0.0, 2.0])), [1, 1, 2])
    assert ops.cross3((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)) == (0.0, 0.0, 1.0)


def test_select_backend():
    assert structured.select_backend(10, jit=False) is knp
    pytest.importorskip("numba")
    from sixdof_id.kernels import compiled

    assert structured.select_backend(10, jit=True) is compiled


def test_backends_implement_the_interface(fast_backend):
    for name in ("geometry", "regressors", "dot_form", "data_rows"):
        proto = inspect.signature(getattr(interface.Backend, name))
        want = [p for p in proto.parameters if p != "self"]
        for backend in (knp, fast_backend):
            assert list(inspect.signature(getattr(backend, name)).parameters) == want


def test_backends_agree(branch_case, fast_backend):
    """Same kernels, same values: the compiled and native dot-form and regressors equal the
    numpy backend's to rounding (numba may fuse a·b + c)."""
    compiled = fast_backend

    robot, s = branch_case.robot, branch_case.samples
    m, J = robot.masses() * 1.1, robot.inertias() * 0.9  # inconsistent: residuals ≠ 0
    geo = knp.geometry(robot, m, J)
    args = (geo, s.quaternion, s.omega, s.omegadot, s.acc, s.moment)
    kw = {"rank_rtol": 1e-10, "gnorm": 9.80665, "want_qddot": True}
    a = knp.dot_form(*args, chunk=16, **kw)
    b = compiled.dot_form(*args, **kw)
    # the data residual of consistent data is round-off (≈1e-14 m/s²): an absolute floor
    floor = {"dres": 1e-10, "drel": 1e-13}
    for key in ("lam", "moment", "res", "smin", "close", "dres", "drel", "qdd"):
        atol = max(1e-12 * np.abs(b[key]).max(), floor.get(key, 0.0))
        np.testing.assert_allclose(a[key], b[key], rtol=0, atol=atol, err_msg=key)
    np.testing.assert_array_equal(a["rank_def"], b["rank_def"])
    ra = knp.regressors(geo, s.quaternion, s.omega, s.omegadot, s.acc, s.force, s.moment)
    rb = compiled.regressors(geo, s.quaternion, s.omega, s.omegadot, s.acc, s.force, s.moment)
    for u, v in zip(ra, rb, strict=True):
        np.testing.assert_allclose(u, v, rtol=0, atol=1e-12 * np.abs(v).max())


def test_data_residual_reference_vanishes_on_consistent_data(paper_case):
    dc = interface.data_residual(paper_case.robot, paper_case.state)
    assert dc.rel_residual.max() < 1e-12
    blocks = interface.joint_rows(paper_case.robot, paper_case.state.L)
    assert len(blocks) == len(paper_case.robot.joints)

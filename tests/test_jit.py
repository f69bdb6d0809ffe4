"""The compiled kernels of ``sixdof_id.kernels.jit`` against the numpy fast path and the dense
reference paths (issue 5).

Every output of ``fast.multipliers_and_closing(..., jit=True)`` — λ, its residual, rank Φ_q,
the data residual, the closing check, q̈_fwd and the hinge wrenches — is compared with the
numpy fast path (``jit=False``, same algorithm: agreement to rounding) and with
``multipliers.multipliers_dense``, ``multipliers.data_check``,
``multipliers.closing_check_dense``, ``constraints.rank_report`` and
``dynamics.constraint_wrenches``, on the paper robot (multi-sine motion) and on the branched
robot of ``conftest`` (not the paper's), at n = 1, a few and ~100 samples, on consistent and
inconsistent data.  The jit path is forced by keyword (small n) or by ``SIXDOF_ID_JIT``.
Skipped without numba.  No timing is asserted (see ``benchmarks/bench_solve.py``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import yaml
from conftest import PAPER_CONFIG, branch_robot_dict
from lambda_reference import min_norm_conditions

pytest.importorskip("numba")

from sixdof_id.equations import multipliers as mp  # noqa: E402
from sixdof_id.equations.constraints import constraint_jacobian, rank_report  # noqa: E402
from sixdof_id.equations.dynamics import constraint_wrenches  # noqa: E402
from sixdof_id.generator import simulate as sim  # noqa: E402
from sixdof_id.kernels import jit  # noqa: E402
from sixdof_id.models.robot import robot_from_dict  # noqa: E402
from sixdof_id.models.state import state_from_samples  # noqa: E402
from sixdof_id.wrench import structured as fast  # noqa: E402

#: agreement required with the dense reference (issue 5)
RTOL = 1e-9
#: agreement with the numpy fast path: the same arithmetic, so round-off only
SAME = 1e-12
#: a residual of consistent data: round-off only
CONSISTENT = 1e-11

#: FastResult fields compared between the two fast paths
FIELDS = (
    "lam", "residual", "singular_min", "closing_error", "data_residual",
    "data_residual_rel", "force", "moment", "qddot_fwd",
)  # fmt: skip
#: absolute round-off floors of the outputs that vanish on consistent data: the relative
#: residuals (dimensionless, measured ≤ 1e-14) and the data residual (m/s² and 1/s², ≤ 1e-12)
FLOOR = {
    "residual": 1e-13, "multiplier_residual": 1e-13, "closing_error": 1e-13,
    "data_residual_rel": 1e-13, "data_residual": 1e-10,
}  # fmt: skip


@pytest.fixture(scope="module", params=["paper-multisine", "branch-multisine"])
def case(request, paper_multisine_case, branch_case):
    return paper_multisine_case if request.param == "paper-multisine" else branch_case


def perturbed_parameters(robot, seed=11):
    rng = np.random.default_rng(seed)
    m = robot.masses() * rng.uniform(0.8, 1.25, robot.n_bodies)
    J = robot.inertias() * rng.uniform(0.7, 1.4, (robot.n_bodies, 3))
    return m, J


def rel_err(actual, expected, floor=0.0) -> float:
    """max(|actual − expected| − floor, 0) / max |expected|: the largest deviation beyond
    the absolute round-off ``floor``, relative to the field's largest value."""
    actual, expected = np.asarray(actual, float), np.asarray(expected, float)
    if not expected.size:
        return 0.0
    dev = np.max(np.maximum(np.abs(actual - expected) - floor, 0.0))
    scale = np.max(np.abs(expected))
    return float(dev / (scale if scale > 0 else 1.0))


def assert_same_result(a: fast.FastResult, b: fast.FastResult, rtol=SAME):
    """Two FastResults equal to ``rtol`` (relative to each field's largest value)."""
    for key in FIELDS:
        x, y = getattr(a, key), getattr(b, key)
        if y is None:
            assert x is None, key
            continue
        assert x.shape == y.shape, key
        assert np.array_equal(np.isnan(x), np.isnan(y)), key
        ok = ~np.isnan(y)
        err = rel_err(x[ok], y[ok], FLOOR.get(key, 0.0))
        assert err <= rtol, f"{key}: {err:.3g} > {rtol:g}"
    np.testing.assert_array_equal(a.phi_q_rank, b.phi_q_rank)
    np.testing.assert_array_equal(a.dense, b.dense)
    assert a.deficient_rows == b.deficient_rows


def both_paths(robot, state, moment, m, J, **kw):
    a = fast.multipliers_and_closing(robot, state, moment, m, J, jit=True, **kw)
    b = fast.multipliers_and_closing(robot, state, moment, m, J, jit=False, **kw)
    return a, b


# ---------------------------------------------------------------------------------------
# dispatch
# ---------------------------------------------------------------------------------------
def test_dispatch_rule(monkeypatch):
    """The rule of ``auto`` where the native kernels are off (or were not built); where they
    are on, ``auto`` never imports numba (last lines)."""
    monkeypatch.delenv(fast.JIT_ENV, raising=False)
    monkeypatch.setenv(fast.NATIVE_ENV, "0")
    big, small = fast.JIT_MIN_SAMPLES, fast.JIT_MIN_SAMPLES - 1
    assert fast.jit_module(small) is None
    assert fast.jit_module(big) is jit
    assert fast.jit_module(small, True) is jit
    assert fast.jit_module(big, False) is None
    for value, expect_small, expect_big in (
        ("0", None, None), ("off", None, None), ("1", jit, jit), ("auto", None, jit),
        (" AUTO ", None, jit), ("", None, jit),
    ):  # fmt: skip
        monkeypatch.setenv(fast.JIT_ENV, value)
        assert fast.jit_module(small) is expect_small, value
        assert fast.jit_module(big) is expect_big, value
        assert fast.jit_module(1, True) is jit  # the keyword wins
        assert fast.jit_module(big, False) is None
    monkeypatch.setenv(fast.JIT_ENV, "maybe")
    with pytest.raises(ValueError, match="SIXDOF_ID_JIT='maybe': expected 0, 1 or auto"):
        fast.jit_module(10)
    monkeypatch.setattr(fast, "JIT_MIN_SAMPLES", 5)
    monkeypatch.setenv(fast.JIT_ENV, "auto")
    assert fast.jit_module(5) is jit and fast.jit_module(4) is None
    monkeypatch.setenv(fast.NATIVE_ENV, "auto")
    if fast.native_module() is not None:
        assert fast.jit_module(10**7) is None
        assert fast.jit_module(10**7, True) is jit


def test_env_forces_the_jit_path(monkeypatch, case):
    """SIXDOF_ID_JIT=1 sends a small solve through the compiled kernel, SIXDOF_ID_JIT=0 with
    SIXDOF_ID_NATIVE=0 through the numpy backend (component-major output); neither builds
    the state's (n, nb, 3, 3) rotation arrays (both compute A(Λ) from Λ in the kernel)."""
    robot, s = case.robot, case.samples
    m, J = perturbed_parameters(robot)
    monkeypatch.setenv(fast.JIT_ENV, "1")
    st = fast.state_from_samples(s)
    a = fast.multipliers_and_closing(robot, st, s.moment, m, J)
    assert not {"A", "omega_b", "omegadot_b", "Ldot", "Lddot"} & set(vars(st))
    assert a.lam.flags.c_contiguous  # the kernel's sample-major output
    monkeypatch.setenv(fast.JIT_ENV, "0")
    monkeypatch.setenv(fast.NATIVE_ENV, "0")  # else the native kernels (sample-major too)
    b = fast.multipliers_and_closing(robot, st, s.moment, m, J)
    assert not {"A", "omega_b", "omegadot_b", "Ldot", "Lddot"} & set(vars(st))
    assert not b.lam.flags.c_contiguous
    assert_same_result(a, b)


def test_paper_form_never_uses_the_kernel(paper_multisine_case):
    case = paper_multisine_case
    robot, s = case.robot, case.samples.take(np.arange(5))
    st = fast.state_from_samples(s)
    m, J = robot.masses(), robot.inertias()
    a = fast.multipliers_and_closing(robot, st, s.moment, m, J, "paper", jit=True)
    assert a.dense.all() and np.isnan(a.closing_error).all()
    # the minimum-norm least-squares λ, against numpy's lstsq on Eq. (66)'s dynamic rows
    from test_fast import assert_minimum_norm_lstsq

    assert_minimum_norm_lstsq(robot, state_from_samples(s), s.moment, m, J, a, "paper")


def test_kernel_multipliers_equal_the_generators_hinge_wrenches(case):
    """The compiled λ against the independent generator (simulate.newton_euler): forces
    F_j, and the constraint moments M_j − τ_j·u_j."""
    robot, s = case.robot, case.samples
    st = fast.state_from_samples(s)
    a = fast.multipliers_and_closing(robot, st, s.moment, robot.masses(), robot.inertias(),
                                     jit=True)  # fmt: skip
    np.testing.assert_allclose(a.force, s.force, rtol=0, atol=RTOL * np.abs(s.force).max())
    u = case.kin["axis"]
    M_c = s.moment - np.sum(s.moment * u, axis=-1, keepdims=True) * u
    np.testing.assert_allclose(a.moment, M_c, rtol=0, atol=RTOL * np.abs(s.moment).max())


# ---------------------------------------------------------------------------------------
# consistent data: the kernel equals the numpy fast path and the dense reference
# ---------------------------------------------------------------------------------------
def test_kernel_equals_numpy_and_dense_on_consistent_data(case):
    robot, s = case.robot, case.samples
    m, J = robot.masses(), robot.inertias()
    st = fast.state_from_samples(s)
    a, b = both_paths(robot, st, s.moment, m, J, want_qddot=True)
    assert_same_result(a, b)
    ref_state = case.state
    ref = mp.multipliers_dense(robot, ref_state, s.moment, m, J)
    assert rel_err(a.lam, ref.lam) < RTOL
    assert a.residual.max() < CONSISTENT
    q, _, err = mp.closing_check_dense(robot, ref_state, s.moment, m, J)
    assert rel_err(a.qddot_fwd, q) < RTOL
    assert a.closing_error.max() < CONSISTENT and err.max() < CONSISTENT
    dc = mp.data_check(robot, ref_state)
    np.testing.assert_allclose(a.data_residual, dc.abs_residual, rtol=0, atol=1e-9)
    assert a.data_residual_rel.max() < CONSISTENT
    rep = rank_report(robot, constraint_jacobian(robot, ref_state.L, "dot", ref_state.A),
                      ref_state.L)  # fmt: skip
    np.testing.assert_array_equal(a.phi_q_rank, rep.rank)
    assert a.deficient_rows == [] and not a.dense.any()
    F, M = constraint_wrenches(robot, ref_state.A, a.lam)
    assert rel_err(a.force, F) < RTOL and rel_err(a.moment, M) < RTOL
    # the hinge forces are the measured ones (SPEC §5)
    assert rel_err(a.force, s.force[:, [j.child_index for j in robot.joints]]) < RTOL


@pytest.mark.parametrize("n", [1, 3])
def test_one_and_few_samples(case, n):
    """n = 1 is the batch of one (STYLE §8): the same values as that sample in a batch."""
    robot = case.robot
    m, J = perturbed_parameters(robot)
    idx = np.arange(7, 7 + n)
    s = case.samples.take(idx)
    st = fast.state_from_samples(s)
    a, b = both_paths(robot, st, s.moment, m, J, want_qddot=True)
    assert a.lam.shape == (n, 6 * len(robot.joints)) and a.residual.shape == (n,)
    assert_same_result(a, b)
    full = fast.multipliers_and_closing(
        robot, fast.state_from_samples(case.samples), case.samples.moment, m, J,
        want_qddot=True, jit=True,
    )  # fmt: skip
    np.testing.assert_array_equal(a.lam, full.lam[idx])
    np.testing.assert_array_equal(a.closing_error, full.closing_error[idx])
    q, _, err = mp.closing_check_dense(robot, state_from_samples(s), s.moment, m, J)
    assert rel_err(a.qddot_fwd, q) < RTOL
    np.testing.assert_allclose(a.closing_error, err, rtol=RTOL)


def test_reference_state_gives_the_same_kernel_result(case):
    """A plain ``state.BodyState`` (no measured world ω, ω̇ kept) works too."""
    robot, s = case.robot, case.samples
    m, J = perturbed_parameters(robot)
    a = fast.multipliers_and_closing(robot, case.state, s.moment, m, J, jit=True)
    b = fast.multipliers_and_closing(robot, fast.state_from_samples(s), s.moment, m, J, jit=True)
    assert_same_result(a, b)


def test_concurrent_calls_from_threads(monkeypatch, case):
    """Calls from several Python threads at once (each with its own worker threads) give
    the results of one call at a time."""
    from concurrent.futures import ThreadPoolExecutor

    robot, s = case.robot, case.samples
    m, J = perturbed_parameters(robot)
    st = fast.state_from_samples(s)
    monkeypatch.setattr(jit, "MIN_PER_THREAD", 10)
    monkeypatch.setenv(jit.THREADS_ENV, "2")
    one = fast.multipliers_and_closing(robot, st, s.moment, m, J, jit=True)
    with ThreadPoolExecutor(4) as ex:
        many = list(ex.map(
            lambda _: fast.multipliers_and_closing(robot, st, s.moment, m, J, jit=True),
            range(8),
        ))  # fmt: skip
    for res in many:
        for key in FIELDS:
            np.testing.assert_array_equal(getattr(res, key), getattr(one, key))


# ---------------------------------------------------------------------------------------
# inconsistent data
# ---------------------------------------------------------------------------------------
def test_wrong_parameters(case):
    """Perturbed masses and inertias: q̈_fwd ≠ q̈_meas, the same q̈_fwd on every path."""
    robot, s = case.robot, case.samples
    m, J = perturbed_parameters(robot)
    a, b = both_paths(robot, fast.state_from_samples(s), s.moment, m, J, want_qddot=True)
    assert_same_result(a, b)
    q, _, err = mp.closing_check_dense(robot, case.state, s.moment, m, J)
    assert err.min() > 1e-3
    assert rel_err(a.qddot_fwd, q) < RTOL
    np.testing.assert_allclose(a.closing_error, err, rtol=RTOL)


def test_inconsistent_moments(case):
    """Wrong actuator torques: the residual is the exact 42-row residual of the sweep's λ."""
    robot, s = case.robot, case.samples
    m, J = robot.masses(), robot.inertias()
    rng = np.random.default_rng(2)
    moment = s.moment * (1.0 + 0.05 * rng.standard_normal(s.moment.shape))
    a, b = both_paths(robot, fast.state_from_samples(s), moment, m, J)
    assert_same_result(a, b)
    ref = mp.multipliers_dense(robot, case.state, moment, m, J)
    assert a.residual.min() > 1e-6
    assert np.all(a.residual >= ref.residual * (1 - 1e-12))
    rhs = mp.dynamic_rhs(robot, case.state, moment, m, J)
    PhiT = np.swapaxes(constraint_jacobian(robot, case.state.L, "dot", case.state.A), 1, 2)
    explicit = np.linalg.norm(np.einsum("nij,nj->ni", PhiT, a.lam) - rhs, axis=1)
    np.testing.assert_allclose(a.residual, explicit / np.linalg.norm(rhs, axis=1), rtol=RTOL)


def test_wrong_lengths(case):
    """Data of the true robot analysed with wrong lengths: Φ_q·q̈ ≠ ζ and both residuals of
    Eq. (66) nonzero; data residual and closing check equal the dense ones."""
    raw = (
        yaml.safe_load(PAPER_CONFIG.read_text())
        if case.name.startswith("paper")
        else (branch_robot_dict())
    )
    raw["bodies"][1]["length"] *= 1.15
    raw["bodies"][-1]["length"] *= 0.8
    robot = robot_from_dict(raw)
    s = case.samples
    m, J = perturbed_parameters(robot)
    a, b = both_paths(robot, fast.state_from_samples(s), s.moment, m, J, want_qddot=True)
    assert_same_result(a, b)
    dc = mp.data_check(robot, case.state)
    assert dc.rel_residual.min() > 1e-6
    np.testing.assert_allclose(a.data_residual, dc.abs_residual, rtol=RTOL)
    np.testing.assert_allclose(a.data_residual_rel, dc.rel_residual, rtol=RTOL)
    q, _, err = mp.closing_check_dense(robot, case.state, s.moment, m, J)
    assert rel_err(a.qddot_fwd, q) < RTOL
    np.testing.assert_allclose(a.closing_error, err, rtol=RTOL)


def test_degenerate_hinge_falls_back_to_dense(case):
    """A sample whose child axis is turned onto the parent's f (w1 = 0): the kernel's 2×2
    solve divides by zero (numpy error model: inf/NaN, no exception), the rank says so, and
    that sample gets the dense reference values, as on the numpy path."""
    from scipy.spatial.transform import Rotation

    robot, s = case.robot, case.samples.take(np.arange(12))
    st0 = state_from_samples(s)
    j, k = 1, 3
    joint = robot.joints[j]
    target = st0.A[k, joint.parent_index] @ joint.f
    R, _ = Rotation.align_vectors([target], [st0.A[k, j] @ joint.axis_child])
    xyzw = Rotation.from_matrix(R.as_matrix() @ st0.A[k, j]).as_quat()
    s.quaternion[k, j] = np.concatenate([xyzw[3:], xyzw[:3]])
    m, J = robot.masses(), robot.inertias()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no RuntimeWarning from the kernel either
        a, b = both_paths(robot, fast.state_from_samples(s), s.moment, m, J)
    assert_same_result(a, b)
    assert a.dense[k] and a.dense.sum() == 1 and np.isnan(a.closing_error[k])
    assert f"{joint.name}.rot1" in a.deficient_rows
    ref = mp.multipliers_dense(robot, state_from_samples(s), s.moment, m, J)
    np.testing.assert_allclose(a.lam[k], ref.lam[k], rtol=1e-12, atol=1e-9)
    # independent of the dense path: the minimum-norm least-squares conditions with Φ_q by
    # differences of Φ and b by Newton–Euler (tests/lambda_reference.py; measured ≤ 5e-11)
    stat, null, rank = min_norm_conditions(robot, s, k, a.lam[k])
    assert rank == a.phi_q_rank[k]
    assert stat < 1e-9 and null < 1e-8, (stat, null)


# ---------------------------------------------------------------------------------------
# regressors, normal statistics and the whole solve job
# ---------------------------------------------------------------------------------------
# ---------------------------------------------------------------------------------------
# compilation: the cache, and no warnings
# ---------------------------------------------------------------------------------------
def test_no_cache_folder_compiles_without_cache(monkeypatch):
    """Where numba finds no writable cache folder it refuses ``cache=True`` (RuntimeError);
    the kernels are then compiled without a cache instead of failing the import."""
    import numba

    real = numba.njit
    calls = []

    def njit(*args, **kw):
        calls.append(kw.get("cache"))
        if kw.get("cache"):
            raise RuntimeError("cannot cache function 'f': no locator available for file")
        return real(*args, **kw)

    monkeypatch.setattr(jit.numba, "njit", njit)

    @jit._njit()
    def f(x):
        return 2.0 * x

    assert calls == [True, False]
    assert f(1.5) == 3.0


def test_kernels_raise_no_warnings(case):
    robot, s = case.robot, case.samples.take(np.arange(4))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fast.multipliers_and_closing(robot, fast.state_from_samples(s), s.moment,
                                     robot.masses(), robot.inertias(), jit=True)  # fmt: skip


def test_other_robot_shapes():
    """A two-body chain and a three-body star (every body a child of the first): shapes the
    kernels handle only through ``parent`` and the children lists."""
    for joints in (
        [("ground", "a"), ("a", "b")],
        [("ground", "a"), ("a", "b"), ("a", "c"), ("a", "d")],
    ):
        bodies = sorted({c for _, c in joints}, key=[c for _, c in joints].index)
        raw = {
            "name": "shape",
            "bodies": [
                {"name": b, "length": 0.3 + 0.1 * i, "mass": 5.0 + i,
                 "inertia": [0.1 + 0.01 * i, 0.2, 0.25]}
                for i, b in enumerate(bodies)
            ],
            "joints": [
                {"name": f"H{i}", "parent": p, "child": c,
                 "axis": [0, 0, 1] if i % 2 == 0 else [0, 1, 0],
                 "child_axis": [0, 0, 1] if i % 2 == 0 else [0, 1, 0]}
                for i, (p, c) in enumerate(joints)
            ],
        }  # fmt: skip
        robot = robot_from_dict(raw)
        s = sim.generate(robot, sim.multisine_motion(len(joints), seed=4), 0.2, 50.0)
        st = fast.state_from_samples(s)
        m, J = perturbed_parameters(robot)
        a, b = both_paths(robot, st, s.moment, m, J, want_qddot=True)
        assert_same_result(a, b)
        q, _, _ = mp.closing_check_dense(robot, state_from_samples(s), s.moment, m, J)
        assert rel_err(a.qddot_fwd, q) < RTOL

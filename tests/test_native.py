"""The native (C) backend of the kernels (issue 17): built at install, chosen by default.

Against the numpy backend (the reference, the same operations in the same order): the
regressors bit for bit, the normal statistics and the dot form to rounding, on the paper
robot and a branched tree, over sample ranges that split into several threads and a
partial block; the choice of backend and its environment switches.  Seeded RNG throughout.
"""

from __future__ import annotations

import numpy as np
import pytest
from native_util import native_skip_reason

from sixdof_id.kernels import numpy as knp
from sixdof_id.wrench import structured

if native_skip_reason() is not None:
    pytest.skip(native_skip_reason(), allow_module_level=True)

from sixdof_id.kernels import native  # noqa: E402  (an ImportError: the install built no C)


def random_inputs(robot, n, seed):
    """Random unit Λ and world ω, ω̇, a, F, M of every body (n samples)."""
    rng = np.random.default_rng(seed)
    nb = robot.n_bodies
    L = rng.standard_normal((n, nb, 4))
    L /= np.linalg.norm(L, axis=-1, keepdims=True)
    return (L, *(rng.standard_normal((n, nb, 3)) for _ in range(5)))


@pytest.fixture(params=["paper", "branch"])
def robot(request, paper_robot, branch_robot):
    return {"paper": paper_robot, "branch": branch_robot}[request.param]


def test_regressors_are_bitwise_the_numpy_ones(robot):
    """Same operations in the same order and no fused multiply-add: equal to the last bit,
    on a length that is no multiple of the C block (512) or the numpy block (4096)."""
    L, W, D, A, F, M = random_inputs(robot, 5003, seed=1)
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    for a, b in zip(
        native.regressors(geo, L, W, D, A, F, M),
        knp.regressors(geo, L, W, D, A, F, M),
        strict=True,
    ):
        np.testing.assert_array_equal(a, b)


def test_normal_statistics_equal_the_sums_of_the_regressors(robot):
    L, W, D, A, F, M = random_inputs(robot, 9001, seed=2)
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    x, y, Wr, t = knp.regressors(geo, L, W, D, A, F, M)
    S = native.normal_statistics(geo, L, W, D, A, F, M)
    want = np.concatenate(
        [
            np.einsum("bdn,bdn->bd", x, x),
            np.einsum("bdn,bdn->bd", x, y),
            np.einsum("bdn,bdn->bd", y, y),
            np.einsum("brkn,brln->bkl", Wr, Wr).reshape(-1, 9),
            np.einsum("brkn,brn->bk", Wr, t),
            np.einsum("brn,brn->b", t, t)[:, None],
        ],
        axis=1,
    )
    np.testing.assert_allclose(S, want, rtol=1e-12, atol=1e-12 * np.abs(want).max())


@pytest.mark.parametrize("want_qddot", [False, True])
def test_dot_form_equals_numpy_on_random_states(robot, want_qddot):
    """Random (inconsistent) states: every output equal to the numpy backend's to
    rounding, the rank verdicts equal."""
    L, W, D, A, F, M = random_inputs(robot, 3001, seed=3)
    geo = knp.geometry(robot, robot.masses() * 1.2, robot.inertias() * 0.8)
    kw = {"rank_rtol": 1e-10, "gnorm": 9.80665, "want_qddot": want_qddot}
    a = native.dot_form(geo, L, W, D, A, M, **kw)
    b = knp.dot_form(geo, L, W, D, A, M, chunk=1000, **kw)
    for key in ("lam", "moment", "res", "smin", "close", "dres", "drel", "qdd"):
        if b[key] is None:
            assert a[key] is None
            continue
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-12 * np.abs(b[key]).max(),
                                   err_msg=key)  # fmt: skip
    np.testing.assert_array_equal(a["rank_def"], b["rank_def"])


@pytest.mark.parametrize("paper", [False, True])
def test_data_rows_equal_numpy_on_random_states(robot, paper):
    L, W, D, A, F, M = random_inputs(robot, 2001, seed=4)
    geo = knp.geometry(robot, robot.masses(), robot.inertias())
    a = native.data_rows(geo, L, W, D, A, paper=paper, term_scale=True)
    b = knp.data_rows(geo, L, W, D, A, paper=paper, term_scale=True, chunk=700)
    for key in ("rows", "scale", "fro", "zeta", "dres", "drel"):
        np.testing.assert_allclose(a[key], b[key], rtol=1e-12, atol=1e-12 * np.abs(b[key]).max(),
                                   err_msg=key)  # fmt: skip
    assert native.data_rows(geo, L, W, D, A, paper=paper)["scale"] is None


def test_thread_count_does_not_change_the_result(monkeypatch, paper_robot):
    """Three threads on 3·8192 + 5 samples, against one: identical outputs (each thread
    writes its own rows; the statistics are summed per fixed block)."""
    L, W, D, A, F, M = random_inputs(paper_robot, 3 * native.MIN_PER_THREAD + 5, seed=5)
    geo = knp.geometry(paper_robot, paper_robot.masses(), paper_robot.inertias())
    kw = {"rank_rtol": 1e-10, "gnorm": 9.80665, "want_qddot": True}

    def everything():
        d = native.dot_form(geo, L, W, D, A, M, **kw)
        r = native.regressors(geo, L, W, D, A, F, M)
        s = native.normal_statistics(geo, L, W, D, A, F, M)
        return [v for v in d.values()] + list(r) + [s]

    monkeypatch.setenv(native.THREADS_ENV, "3")
    assert native.n_threads(len(L)) == 3
    many = everything()
    monkeypatch.setenv(native.THREADS_ENV, "1")
    for a, b in zip(everything(), many, strict=True):
        np.testing.assert_array_equal(a, b)
    monkeypatch.setenv(native.THREADS_ENV, "two")
    with pytest.raises(ValueError, match="SIXDOF_ID_NATIVE_THREADS='two'"):
        native.n_threads(10**5)


def test_select_backend_prefers_native(monkeypatch):
    monkeypatch.delenv(structured.NATIVE_ENV, raising=False)
    monkeypatch.delenv(structured.JIT_ENV, raising=False)
    assert structured.select_backend(10) is native
    assert structured.select_backend(10**6) is native  # numba's start-up is never needed
    assert structured.select_backend(10, jit=False) is knp  # the reference, on request
    monkeypatch.setenv(structured.NATIVE_ENV, "0")
    assert structured.select_backend(10) is knp
    monkeypatch.setenv(structured.NATIVE_ENV, "perhaps")
    with pytest.raises(ValueError, match="SIXDOF_ID_NATIVE='perhaps': expected 0, 1 or auto"):
        structured.select_backend(10)


def test_json_records_puts_the_numbers_in_their_slots():
    """Two samples, three values each, a template time · value 2 · value 0: the literal
    segments and numbers in order; a buffer too small and a count that does not match the
    arrays are refused (never a partial or shifted record)."""
    lit = b"<t=|v2=|v0=|>"
    off = np.array([0, 3, 7, 11, 13])  # segments '<t=', '|v2=', '|v0=', '|>'
    slot = np.array([-1, 2, 0])
    out = np.zeros(200, np.uint8)
    w = native.json_records(b"[0.5,1e-05]", b"[1,2,3,-4.25,null,6]", 2, 3, lit, off, slot, out)
    assert bytes(out[:w]) == b"<t=0.5|v2=3|v0=1|><t=1e-05|v2=6|v0=-4.25|>"
    with pytest.raises(ValueError, match="do not fit"):
        native.json_records(b"[0.5,1]", b"[1,2,3,4,5,6]", 2, 3, lit, off, slot, out[:20])
    with pytest.raises(ValueError, match="expected JSON arrays of 2 and 6 numbers"):
        native.json_records(b"[0.5,1]", b"[1,2,3,4,5]", 2, 3, lit, off, slot, out)
    with pytest.raises(ValueError, match="expected JSON arrays"):
        native.json_records(b"[0.5]", b"[1,2,3,4,5,6]", 2, 3, lit, off, slot, out)
    assert native.json_records(b"[]", b"[]", 0, 3, lit, off, slot, out) == 0


def test_torque_regressor_equals_the_numpy_form(monkeypatch):
    """The native joint-torque regressor (the default) against the numpy form
    (SIXDOF_ID_NATIVE=0) on a random tree with branches and prismatic joints, over a length
    that spans several threads and numpy blocks: equal to rounding; ``out`` written in
    place, every entry outside the subtree pairs 0."""
    from test_joint_space import _random_states, random_tree

    from sixdof_id.models import joint_tree as js

    tree = random_tree(5)
    q, qd, qdd = _random_states(np.random.default_rng(9), 2 * native.MIN_PER_THREAD + 77, 6)
    monkeypatch.setenv(structured.NATIVE_ENV, "0")
    want = js.torque_regressor(tree, q, qd, qdd)
    monkeypatch.setenv(structured.NATIVE_ENV, "1")
    out = np.full_like(want, np.nan)
    got = js.torque_regressor(tree, q, qd, qdd, out=out)
    assert got is out
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-13 * np.abs(want).max())
    K, I = np.nonzero(tree.subtree)
    outside = np.ones((6, 6), bool)
    outside[K, I] = False
    assert not got.reshape(len(q), 6, 6, 10)[:, outside].any()


def test_the_c_sources_compile_without_a_warning(tmp_path):
    """Every C file of the native kernels compiles with -Wall -Wextra -Werror as C99 (an
    implicit declaration, e.g. a missing <math.h>, would otherwise pass silently)."""
    import shutil
    import subprocess
    import sysconfig
    from pathlib import Path

    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    src = Path(native.__file__).parent / "csrc"
    files = sorted(src.glob("*.c"))
    assert {f.name for f in files} >= {"dot_form.c", "regressors.c", "joint_tree.c"}
    for f in files:
        res = subprocess.run(
            [cc, "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-Wall", "-Wextra",
             "-Werror", "-I", sysconfig.get_paths()["include"], "-c", str(f),
             "-o", str(tmp_path / (f.stem + ".o"))],
            capture_output=True, text=True,
        )  # fmt: skip
        assert res.returncode == 0, f"{f.name}: {res.stderr[-2000:]}"


def test_inconsistent_arrays_are_refused_not_read_past(paper_robot):
    """The C kernels index their arrays by n and the body count: arrays that disagree are a
    ValueError before any C runs (never a read past an array)."""
    L, W, D, A, F, M = random_inputs(paper_robot, 50, seed=6)
    geo = knp.geometry(paper_robot, paper_robot.masses(), paper_robot.inertias())
    kw = {"rank_rtol": 1e-10, "gnorm": 9.80665}
    with pytest.raises(ValueError, match="expected arrays of shape"):
        native.dot_form(geo, L, W[:40], D, A, M, **kw)
    with pytest.raises(ValueError, match="Λ of shape"):
        native.regressors(geo, L[..., :3], W, D, A, F, M)
    with pytest.raises(ValueError, match="do not describe a tree of 5 bodies"):
        native.data_rows(geo, L[:, :5], W[:, :5], D[:, :5], A[:, :5])
    bad = (geo[0][::-1].copy(), *geo[1:])  # parents after their children
    with pytest.raises(ValueError, match="tree order"):
        native.normal_statistics(bad, L, W, D, A, F, M)


def _hypothesis_json_records():
    from hypothesis import given, settings
    from hypothesis import strategies as st

    text = st.text(st.characters(min_codepoint=32, max_codepoint=126), max_size=6)

    @settings(max_examples=200, deadline=None)
    @given(
        n=st.integers(0, 5),
        k=st.integers(1, 4),
        data=st.data(),
    )
    def check(n, k, data):
        """Any template and any numbers (NaN and ±inf → null): the records are the
        literal segments and orjson's numbers in slot order, sample after sample."""
        import orjson

        slots = data.draw(st.lists(st.integers(-1, k - 1), max_size=5))
        segs = data.draw(st.lists(text, min_size=len(slots) + 1, max_size=len(slots) + 1))
        floats = st.floats(allow_nan=True, allow_infinity=True)
        times = np.array(data.draw(st.lists(floats, min_size=n, max_size=n)), dtype=float)
        values = np.array(data.draw(st.lists(floats, min_size=n * k, max_size=n * k)),
                          dtype=float).reshape(n, k)  # fmt: skip
        opt = orjson.OPT_SERIALIZE_NUMPY
        tt, vt = orjson.dumps(times, option=opt), orjson.dumps(values.reshape(-1), option=opt)
        tok_t = tt[1:-1].split(b",") if n else []
        tok_v = vt[1:-1].split(b",") if n else []
        want = b""
        for i in range(n):
            for s, seg in enumerate(segs):
                want += seg.encode()
                if s < len(slots):
                    want += tok_t[i] if slots[s] < 0 else tok_v[i * k + slots[s]]
        lit = "".join(segs).encode()
        off = np.cumsum([0] + [len(x) for x in segs])
        out = np.zeros(len(want) + 8, np.uint8)
        w = native.json_records(tt, vt, n, k, lit, off, np.array(slots, dtype=np.int64), out)
        assert bytes(out[:w]) == want

    return check


def test_json_records_property():
    _hypothesis_json_records()()


def test_a_library_built_from_other_sources_is_refused(monkeypatch):
    """The library carries the hash of the C it was built from; beside other sources (C
    edited or pulled since the build) importing it is an ImportError that says to rebuild,
    so ``auto`` falls back to numpy rather than call a stale library."""
    from sixdof_id.kernels import source_hash as sh

    here = sh.source_hash(native.Path(native.__file__).parent / "csrc")
    assert native._lib.sx_source_hash().decode() == here  # this build: these sources
    monkeypatch.setattr(native, "source_hash", lambda folder: "0" * 64)
    with pytest.raises(ImportError, match="built from other C sources.*rebuild"):
        native._check_build()

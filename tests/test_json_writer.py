"""The vectorized JSON writer (``SolveResult.write_json``) writes the object of
``to_dict`` (INTERFACES "Results"): same keys, key order and values, nulls for non-finite.

Data: simulate.py (independent Newton–Euler generator), seeded.
"""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np
import pytest

from sixdof_id.generator import simulate
from sixdof_id.models.robot import load_robot
from sixdof_id.wrench.solve import TOKEN_WIDTH, _tokens, json_array, json_tokens, solve

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper_robot.yaml"


@pytest.fixture(scope="module")
def result():
    robot = load_robot(CONFIG)
    s = simulate.generate(robot, simulate.multisine_motion(6, seed=4), 0.2, 200.0)
    return solve(robot, s, engine="fast")


def _parse_ordered(text):
    return json.loads(text, object_pairs_hook=lambda pairs: pairs)


@pytest.mark.parametrize("block", [1, 7, 4096])
def test_write_json_equals_to_dict_with_key_order(result, block):
    buf = io.StringIO()
    result.write_json(buf, block=block)
    ref = json.dumps(result.to_dict(), allow_nan=False)
    assert json.loads(buf.getvalue()) == json.loads(ref)
    assert _parse_ordered(buf.getvalue()) == _parse_ordered(ref)  # key order too


def test_non_finite_values_are_null(result):
    res = result
    lam, force = res.lam.copy(), res.force.copy()
    try:
        res.lam[1, 4] = np.nan
        res.force[2, 3, 1] = np.inf
        buf = io.StringIO()
        res.write_json(buf, block=3)
        got = json.loads(buf.getvalue())
        assert got == json.loads(json.dumps(res.to_dict(), allow_nan=False))
        assert got["multipliers"][1 * 36 + 4]["value"] is None
        assert got["constraint_wrenches"][2 * 6 + 3]["FY"] is None
    finally:
        res.lam[:], res.force[:] = lam, force


def test_binary_buffer_path_equals_text_path(result, tmp_path):
    path = tmp_path / "r.json"
    with open(path, "w", encoding="utf-8") as fh:  # a file: bytes go to fh.buffer
        result.write_json(fh, block=5)
    buf = io.StringIO()
    result.write_json(buf, block=5)
    assert path.read_text() == buf.getvalue()


def test_tokens_round_trip_extremes():
    rng = np.random.default_rng(3)
    v = np.concatenate(
        [
            rng.standard_normal(1000) * 10.0 ** rng.integers(-300, 300, 1000),
            [0.0, -0.0, 5e-324, -2.2250738585072014e-308, 1.7976931348623157e308, 1e16],
            [np.nan, np.inf, -np.inf],
        ]
    )
    tok = json_tokens(v)
    assert tok.shape == (len(v), TOKEN_WIDTH)
    back = [json.loads(bytes(t).decode()) for t in tok]
    finite = np.isfinite(v)
    assert [b for b, f in zip(back, finite, strict=True) if not f] == [None] * 3
    got = np.array([b for b, f in zip(back, finite, strict=True) if f])
    assert np.array_equal(got, v[finite])  # bit-exact, signs of zero included
    assert np.array_equal(np.signbit(got), np.signbit(v[finite]))
    assert json.loads(json_array(v[finite])) == v[finite].tolist()


def test_tokens_without_orjson_are_the_same_numbers(monkeypatch):
    import builtins

    v = np.array([1.0, -2.5e-10, np.nan, 123456789.123])
    fast = [json.loads(bytes(t).decode()) for t in json_tokens(v)]
    real_import = builtins.__import__

    def no_orjson(name, *a, **k):
        if name == "orjson":
            raise ImportError(name)
        return real_import(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_orjson)
    slow = [json.loads(bytes(t).decode()) for t in json_tokens(v)]
    assert fast == slow == [1.0, -2.5e-10, None, 123456789.123]
    assert _tokens(v).shape == (4, len("123456789.123"))  # as wide as the longest
    assert json.loads(json_array(v[[0, 1, 3]])) == [1.0, -2.5e-10, 123456789.123]


def test_records_carry_no_padding(result):
    """Numbers are written at their own length: no blank before a ``,`` or ``}``, and the
    records are the compact ``json.dumps`` of each record (issue 17: bytes at disk speed)."""
    buf = io.StringIO()
    result.write_json(buf, block=4)
    text = buf.getvalue()
    records = [line.rstrip(",") for line in text.splitlines() if line.startswith('{"time": ')]
    nh = len(result.robot.joints)
    assert len(records) == len(result.times) * nh * 7  # 6 multipliers + 1 wrench per hinge
    assert not any(" ," in r or " }" in r for r in records)
    assert all(json.dumps(json.loads(r)) == r for r in records if "null" not in r)


def test_blocks_of_different_widths_and_sizes(result):
    """Each block's slots are as wide as its longest number: blocks of short numbers
    beside blocks of 24-character ones (and a shorter last block) give the same object."""
    res = result
    lam, force, times = res.lam.copy(), res.force.copy(), res.times.copy()
    try:
        res.lam[:4] = 0.5  # a block of three-character numbers
        res.force[:4] = -1.0
        res.lam[5, 0] = -2.2250738585072014e-308  # the longest shortest-repr (24)
        res.force[9, 2, 1] = 1e300
        res.times[8:12] = res.times[8:12] + 1e-17 * np.arange(4)
        for block in (2, 3, 4, 5):
            buf = io.StringIO()
            res.write_json(buf, block=block)
            ref = json.dumps(res.to_dict(), allow_nan=False)
            assert _parse_ordered(buf.getvalue()) == _parse_ordered(ref)
    finally:
        res.lam[:], res.force[:], res.times[:] = lam, force, times


def test_padded_tokens_are_as_wide_as_the_longest_number():
    v = np.array([[1.0, -0.5], [np.nan, 123.25]])
    tok = _tokens(v)
    assert tok.shape == (2, 2, 6)  # "123.25"
    assert [bytes(t).rstrip(b"\0") for t in tok.reshape(-1, 6)] == [
        b"1.0", b"-0.5", b"null", b"123.25"
    ]  # fmt: skip
    assert _tokens(np.array([1.0]), 5).shape == (1, 5)  # at least the width asked
    assert _tokens(np.empty((0, 3)), 4).shape == (0, 3, 4)


@pytest.mark.parametrize("block", [1, 5, 4096])
def test_native_and_numpy_writers_write_the_same_bytes(result, monkeypatch, block):
    """The native record writer (``kernels.native.json_records``, the default where the C
    kernels were built) and the numpy one (SIXDOF_ID_NATIVE=0): byte-identical files, with
    non-finite values and numbers of every length."""
    res = result
    lam, force = res.lam.copy(), res.force.copy()
    try:
        res.lam[1, 4], res.lam[2, 0], res.force[3, 1, 2] = np.nan, -2.2250738585072014e-308, np.inf
        monkeypatch.setenv("SIXDOF_ID_NATIVE", "0")
        ref = io.StringIO()
        res.write_json(ref, block=block)
        monkeypatch.setenv("SIXDOF_ID_NATIVE", "auto")
        got = io.StringIO()
        res.write_json(got, block=block)
        assert got.getvalue() == ref.getvalue()
    finally:
        res.lam[:], res.force[:] = lam, force


def test_a_write_error_reaches_the_caller(result):
    """The background writer's failure (a full disk) is raised by write_json, not lost in
    its thread, and the thread ends."""
    import threading

    class Full(io.StringIO):
        def write(self, s):
            if self.tell() > 1000:
                raise OSError(28, "No space left on device")
            return super().write(s)

    before = threading.active_count()
    with pytest.raises(OSError, match="No space left"):
        result.write_json(Full(), block=2)
    assert threading.active_count() == before

"""``solve --series FILE.parquet|FILE.csv``: per-sample λ, hinge wrenches and residuals as
one wide table, equal to the JSON records (data: simulate.py, seeded)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import write_multisine_csv

from sixdof_id.cli import main
from sixdof_id.generator import simulate
from sixdof_id.models.robot import load_robot
from sixdof_id.report.series import column_names, read_series, series_format, write_series
from sixdof_id.wrench.solve import solve

pytest.importorskip("pyarrow")

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper_robot.yaml"


@pytest.fixture(scope="module")
def csv_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("series") / "rec.csv"
    return write_multisine_csv(path, load_robot(CONFIG), seed=4, duration=0.3, rate=200.0)


@pytest.mark.parametrize("suffix", ["parquet", "csv"])
def test_series_equals_result_arrays(tmp_path, suffix):
    robot = load_robot(CONFIG)
    s = simulate.generate(robot, simulate.multisine_motion(6, seed=2), 0.1, 300.0)
    res = solve(robot, s, engine="fast")
    res.lam_valid[3] = False  # an invalid sample: nulls in λ and the wrenches
    path = write_series(res, tmp_path / f"s.{suffix}", block_rows=7)
    t = read_series(path)
    assert t.column_names == column_names(robot)
    assert t.num_rows == len(res.times)
    np.testing.assert_array_equal(t.column("time").to_numpy(), res.times)
    nh = len(robot.joints)
    names = [b.name for b in robot.bodies]
    for j, joint in enumerate(robot.joints):
        body = names[joint.child_index]
        for k in range(6):
            col = np.array(t.column(f"{body}.lambda{k + 1}").to_pylist(), dtype=float)
            want = res.lam[:, 6 * j + k].copy()
            want[3] = np.nan
            np.testing.assert_array_equal(col, want)  # bit-exact, null → NaN
        for k, c in enumerate(("FX", "FY", "FZ")):
            col = np.array(t.column(f"{joint.name}.{c}").to_pylist(), dtype=float)
            assert np.isnan(col[3])
            np.testing.assert_array_equal(np.delete(col, 3), np.delete(res.force[:, j, k], 3))
        for k, c in enumerate(("MX", "MY", "MZ")):
            col = np.array(t.column(f"{joint.name}.{c}").to_pylist(), dtype=float)
            np.testing.assert_array_equal(np.delete(col, 3), np.delete(res.moment[:, j, k], 3))
    assert nh == 6
    np.testing.assert_array_equal(
        t.column("multiplier_residual").to_numpy(), res.multiplier_residual
    )
    np.testing.assert_array_equal(t.column("data_residual_rel").to_numpy(), res.data_residual_rel)
    np.testing.assert_array_equal(t.column("phi_q_rank").to_numpy(), res.phi_q_rank)
    assert t.column("multipliers_valid").to_pylist()[3] is False


def test_series_format_from_name():
    assert series_format("a/b.PARQUET") == "parquet"
    assert series_format("x.csv") == "csv"
    with pytest.raises(ValueError, match=r"x\.txt: --series expects .*\.parquet or \.csv"):
        series_format("x.txt")


def test_cli_series_matches_json_records(csv_path, tmp_path):
    out = tmp_path / "s.parquet"
    r = CliRunner().invoke(
        main,
        ["solve", str(CONFIG), str(csv_path), "--times", "all", "--format", "json",
         "--series", str(out)],
    )  # fmt: skip
    assert r.exit_code == 0, r.output
    doc = json.loads(r.stdout)
    t = read_series(out)
    assert t.column("time").to_pylist() == doc["sample_times"]
    lam = {(m["time"], m["body"], m["index"]): m["value"] for m in doc["multipliers"]}
    col = t.column("B3.lambda2").to_pylist()
    for i, tm in enumerate(doc["sample_times"]):
        assert col[i] == lam[(tm, "B3", 2)]
    fz = t.column("O2.FZ").to_pylist()
    w = [x["FZ"] for x in doc["constraint_wrenches"] if x["hinge"] == "O2"]
    assert fz == w


def test_cli_series_streamed_equals_in_memory(csv_path, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    base = ["solve", str(CONFIG), str(csv_path), "--times", "all", "--format", "csv"]
    ra = CliRunner().invoke(main, [*base, "--series", str(a)])
    rb = CliRunner().invoke(main, [*base, "--series", str(b), "--chunk-rows", "17"])
    assert ra.exit_code == 0 and rb.exit_code == 0, (ra.output, rb.output)
    ta, tb = read_series(a), read_series(b)
    assert ta.column_names == tb.column_names
    for name in ta.column_names:
        x = np.array(ta.column(name).to_pylist(), dtype=float)
        y = np.array(tb.column(name).to_pylist(), dtype=float)
        if "residual" in name or "error" in name:  # rounding-level numbers (~1e-16)
            np.testing.assert_allclose(y, x, rtol=0, atol=1e-12)
            continue
        # estimates from sufficient statistics summed in another order (≤ 1e-10)
        np.testing.assert_allclose(y, x, rtol=1e-8, atol=1e-8 * np.nanmax(np.abs(x)) + 1e-300)


def test_cli_series_bad_name_is_one_sentence(csv_path, tmp_path):
    r = CliRunner().invoke(
        main, ["solve", str(CONFIG), str(csv_path), "--series", str(tmp_path / "s.txt")]
    )
    assert r.exit_code == 2
    assert "--series expects a file name ending in .parquet or .csv" in r.output
    assert "Traceback" not in r.output
    r = CliRunner().invoke(main, ["solve", str(CONFIG), str(csv_path), "--series", str(csv_path)])
    assert r.exit_code == 2 and "refusing to overwrite" in r.output
    assert csv_path.stat().st_size > 0


def test_arrow_columns_from_buffers_keep_values_and_nulls():
    """``series._column`` (arrow arrays from numpy buffers, no pa.array): floats, integers
    of any width, booleans of lengths that are no multiple of 8, and nulls where asked."""
    import pyarrow as pa

    from sixdof_id.report.series import _column

    x = np.array([1.5, -2.0, np.nan, 4.0, 5.0])
    col = _column(pa, x, ~np.isfinite(x))
    assert col.type == pa.float64() and col.null_count == 1
    assert col.to_pylist() == [1.5, -2.0, None, 4.0, 5.0]
    assert _column(pa, np.array([3, 1, 2], np.int32)).to_pylist() == [3, 1, 2]
    assert _column(pa, np.array([3, 1, 2], np.int32)).type == pa.int64()
    flags = np.array([True, False, True, True, False, False, True, False, True, True, False])
    assert _column(pa, flags).to_pylist() == flags.tolist()
    assert _column(pa, np.arange(3.0), np.array([False, True, False])).to_pylist() == [
        0.0, None, 2.0
    ]  # fmt: skip

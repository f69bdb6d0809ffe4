"""Joint-space recordings (sixdof_id.io.joint_data): CSV/Parquet/npz readers with units and
one-sentence errors, the data-chosen low-pass and differentiation, the check of logged
derivatives, and the exact conversion of the full-wrench body groups.  Seeded; tolerances
stated per test."""

import io
from pathlib import Path

import numpy as np
import pytest

from sixdof_id import joint_space as js
from sixdof_id.io import DataError
from sixdof_id.io import joint_data as jd

KUKA = Path(__file__).resolve().parents[1].parent / "shared" / "robots" / "kuka_lwr4"


def small_tree(q_lim=2.0) -> js.JointTree:
    """Two joints: a revolute ``turn`` and a prismatic ``slide``."""
    return js.JointTree(
        joint_names=("turn", "slide"),
        link_names=("arm", "carriage"),
        joint_types=("revolute", "prismatic"),
        parent=np.array([-1, 0]),
        rotation=np.array([np.eye(3), np.eye(3)]),
        translation=np.array([[0, 0, 0.1], [0.3, 0, 0]]),
        axis=np.array([[0, 0, 1.0], [1.0, 0, 0]]),
        pi=np.array([js.pi_from_inertia(2.0, [0.1, 0, 0], np.eye(3) * 0.01)] * 2),
        gravity=np.array([0, 0, -9.81]),
        q_min=np.array([-q_lim, -0.5]),
        q_max=np.array([q_lim, 0.5]),
        qd_max=np.full(2, np.inf),
        qdd_max=np.full(2, np.inf),
        tau_max=np.array([50.0, 200.0]),
    )


def _frame(n=201, rate=100.0):
    import pandas as pd

    t = np.arange(n) / rate
    return pd.DataFrame(
        {
            "time [ms]": 1e3 * t,
            "turn.q [deg]": np.degrees(0.5 * np.sin(t)),
            "turn.tau": np.cos(t),
            "slide.q [mm]": 100.0 * np.sin(2 * t),
            "slide.tau [kN]": 1e-3 * np.sin(t),
            "extra": 0.0,
        }
    )


def test_csv_with_units_in_the_header(tmp_path):
    path = tmp_path / "run.csv"
    _frame().to_csv(path, index=False)
    d = jd.read_joint_data(path, small_tree())
    t = np.arange(201) / 100.0
    np.testing.assert_allclose(d.time, t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.q[:, 0], 0.5 * np.sin(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.q[:, 1], 0.1 * np.sin(2 * t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d.tau[:, 1], np.sin(t), rtol=0, atol=1e-12)
    assert d.qd is None and d.qdd is None


def test_parquet_reads_like_csv(tmp_path):
    pytest.importorskip("pyarrow")
    path = tmp_path / "run.parquet"
    _frame().to_parquet(path, index=False)
    d = jd.read_joint_data(path, small_tree())
    assert d.q.shape == (201, 2)


@pytest.mark.parametrize(
    "edit, words",
    [
        (lambda f: f.drop(columns=["slide.tau [kN]"]), "no column 'slide.tau'"),
        (lambda f: f.rename(columns={"turn.q [deg]": "trun.q [deg]"}), "did you mean 'trun.q'"),
        (lambda f: f.assign(**{"turn.tau": np.r_[1.0, np.nan, np.ones(199)]}), "data row 2"),
        (lambda f: f.assign(**{"turn.q [deg]": ["x"] + [0.0] * 200}), "'x' is not a number"),
        (lambda f: f.assign(**{"time [ms]": np.zeros(201)}), "does not increase"),
        (lambda f: f.rename(columns={"turn.q [deg]": "turn.q [N]"}), "not an angle unit"),
        (lambda f: f.assign(**{"turn.qd": 0.0}), "give .qd for every joint or for none"),
        (lambda f: f.drop(columns=["time [ms]"]), "no 'time' column"),
    ],
)
def test_bad_csv_is_one_sentence(tmp_path, edit, words):
    path = tmp_path / "bad.csv"
    edit(_frame()).to_csv(path, index=False)
    with pytest.raises(DataError, match=words) as info:
        jd.read_joint_data(path, small_tree())
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def test_degrees_in_a_radian_column_are_caught(tmp_path):
    f = _frame().rename(columns={"turn.q [deg]": "turn.q"})
    path = tmp_path / "deg.csv"
    f.to_csv(path, index=False)
    d = jd.read_joint_data(path, small_tree())
    with pytest.raises(DataError, match="wrong units"):
        jd.check_units(d, small_tree())


def test_cutoff_from_the_noise_floor_and_derivatives():
    """q = Σ sines up to 2 Hz plus white noise (σ = 1e-4 rad) at 200 Hz, 30 s: the chosen
    cut-off lies between the signal band and the noise (2–30 Hz) and the derived q̈ has an
    RMS error below 5 % of its RMS (interior samples; the ends lose filter support)."""
    rng = np.random.default_rng(3)
    rate = 200.0
    t = np.arange(int(30 * rate)) / rate
    f = np.array([0.3, 0.9, 2.0])
    a = np.array([0.5, 0.2, 0.05])
    q = np.sum(a * np.sin(2 * np.pi * f * t[:, None]), axis=1)
    qdd = -np.sum(a * (2 * np.pi * f) ** 2 * np.sin(2 * np.pi * f * t[:, None]), axis=1)
    noisy = q + 1e-4 * rng.normal(size=q.shape)
    fc = jd.choose_cutoff(noisy[:, None], rate)
    assert 2.0 < fc < 30.0
    data = jd.JointData(t, ("j",), noisy[:, None], np.zeros((len(t), 1)))
    out = jd.prepare(data)
    assert out.cutoff_hz == pytest.approx(fc)
    assert any("chosen from the spectrum" in n for n in out.notes)
    inner = slice(200, -200)
    err = out.qdd[inner, 0] - qdd[inner]
    assert np.sqrt(np.mean(err**2)) < 0.05 * np.sqrt(np.mean(qdd[inner] ** 2))


def test_logged_accelerations_are_checked_against_the_positions():
    rate = 200.0
    t = np.arange(2000) / rate
    q = np.sin(t)[:, None]
    good = jd.JointData(t, ("j",), q, 0 * q, np.cos(t)[:, None], -np.sin(t)[:, None])
    out = jd.prepare(good, cutoff=10.0)
    assert out.derivatives["qdd"] == "logged (filtered)"
    bad = jd.JointData(t, ("j",), q, 0 * q, np.cos(t)[:, None], -1.3 * np.sin(t)[:, None])
    out = jd.prepare(bad, cutoff=10.0)
    assert out.derivatives["qdd"] == "d/dt of the velocities"
    assert any("not trusted" in n for n in out.notes)
    wrong_units = jd.JointData(t, ("j",), q, 0 * q, np.degrees(np.cos(t))[:, None])
    out = jd.prepare(wrong_units, cutoff=10.0)
    assert out.derivatives["qd"] == "d/dt of the filtered positions"


def test_jittery_stamps_on_a_uniform_clock_are_recognized():
    rng = np.random.default_rng(4)
    t = np.arange(1000) * 0.005 + rng.uniform(-0.001, 0.001, 1000)
    clock, note = jd.uniform_clock(t)
    assert note and "uniform" in note
    np.testing.assert_allclose(np.diff(clock), 0.005, rtol=1e-3)
    same, none = jd.uniform_clock(np.arange(100) * 0.01)
    assert none is None


def test_npz_layout_errors(tmp_path):
    path = tmp_path / "bad.npz"
    np.savez(path, times=np.arange(10.0), positions=np.zeros((10, 3)), torques=np.zeros((10, 2)))
    with pytest.raises(DataError, match=r"'positions' has shape \(10, 3\); expected \(10, 2\)"):
        jd.read_joint_data(path, small_tree())
    np.savez(path, times=np.arange(10.0), positions=np.zeros((10, 2)))
    with pytest.raises(DataError, match="no array 'torques'"):
        jd.read_joint_data(path, small_tree())
    q = np.zeros((10, 2))
    q[4, 1] = np.nan
    np.savez(path, times=np.arange(10.0), positions=q, torques=np.zeros((10, 2)))
    with pytest.raises(DataError, match="sample 5, joint 'slide'"):
        jd.read_joint_data(path, small_tree())


@pytest.mark.parametrize(
    "write, words",
    [
        (lambda p: p.write_bytes(b"not a zip"), r"not a \.npz file \(not a zip archive"),
        (lambda p: p.write_bytes(_npy(np.zeros(3))), r"not a \.npz file"),  # an .npy
        (lambda p: _npz(p, times=np.array(["a", "b", "c"])), r"array 'times': expected real"),
        (lambda p: _npz(p, positions=np.zeros((3, 2)) + 1j), r"'positions': expected real"),
        (lambda p: _npz(p, torques=np.zeros((3, 2), dtype=object)), r"'torques': expected real"),
        (lambda p: _npz(p, times=np.array([0.0, 2.0, 1.0])), r"time 1\.0 does not increase"),
    ],
)
def test_npz_content_errors_are_one_sentence(tmp_path, write, words):
    path = tmp_path / "bad.npz"
    write(path)
    with pytest.raises(DataError, match=words) as info:
        jd.read_joint_data(path, small_tree())
    assert str(path) in str(info.value) and "\n" not in str(info.value)


def _npy(array) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def _npz(path, **arrays):
    """A three-sample .npz for small_tree, with ``arrays`` replacing the valid ones."""
    valid = {"times": np.arange(3.0), "positions": np.zeros((3, 2)), "torques": np.zeros((3, 2))}
    with path.open("wb") as fh:
        np.savez(fh, **{**valid, **arrays})


@pytest.mark.pinocchio
@pytest.mark.skipif(not (KUKA / "measurements_1.npz").is_file(), reason=f"no KUKA data at {KUKA}")
def test_kuka_npz_as_it_is():
    pytest.importorskip("pinocchio")
    tree = js.tree_from_urdf(KUKA / "kuka_lwr4.urdf")
    d = jd.read_joint_data(KUKA / "measurements_1.npz", tree)
    assert d.q.shape == (5027, 7) and d.qd is not None and d.qdd is not None
    jd.check_units(d, tree)
    out = jd.prepare(d)
    assert 5.0 < out.cutoff_hz < 30.0
    # the README's warning: the logged accelerations do not match the velocities
    assert out.derivatives["qdd"] == "d/dt of the velocities"
    assert out.derivatives["qd"] == "logged (filtered)"


def test_body_groups_to_joint_space_are_exact(paper_robot):
    """Hinge angles, rates and torques from the simulated body groups equal the motion's
    analytic values and u·M (1e-9)."""
    from sixdof_id import simulate as sim

    motion = sim.multisine_motion(6, seed=2)
    samples = sim.generate(paper_robot, motion, 1.0, 100.0)
    d = jd.joint_data_from_samples(paper_robot, samples)
    q, qd, qdd = motion(samples.time)
    np.testing.assert_allclose(d.q, q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d.qd, qd, rtol=0, atol=1e-9)
    np.testing.assert_allclose(d.qdd, qdd, rtol=0, atol=1e-9)
    kin = sim.joint_kinematics(paper_robot, q, qd, qdd)
    tau = np.einsum("nja,nja->nj", samples.moment, kin["axis"])
    np.testing.assert_allclose(d.tau, tau, rtol=0, atol=1e-9 * np.abs(tau).max())

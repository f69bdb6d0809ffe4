"""Speed of the solve job: the fast engine, the dense 78×78 baseline and Pinocchio (issue 5).

    python benchmarks/bench_solve.py [--samples 100000] [--dense-samples 5000] [--repeat 3]
                                     [--pin-samples N] [--profile]

Everything is measured in this one process, on a multi-sine record of the paper robot
(``configs/paper_robot.yaml``) at 1 kHz, best of ``--repeat`` runs after a warm-up:

* the full solve job, ``solve.solve(robot, samples, method='lsq', engine='fast')``
  (identification, λ at every sample, closing check, data check, hinge wrenches), as
  ``solve.py`` is wired now, and with the drop-in kernels of ``sixdof_id.fast``
  (``state_from_samples``, ``regressors``, ``constraint_wrenches``) substituted for the
  reference ones that ``solve.py`` calls — the change proposed for ``solve.py``;
* the fast multipliers/closing/data/rank kernel alone (``fast.multipliers_and_closing``);
* the dense batched baseline: ``dynamics.assemble_eq66`` and ``np.linalg.solve`` on the
  (n, 78, 78) stack, on a subset of ``--dense-samples`` samples, scaled to samples/s;
* when ``pinocchio`` is importable, a Python loop of
  ``pinocchio.computeJointTorqueRegressor(model, data, q, v, a)`` over ``--pin-samples``
  samples (default: all) of the same motion; the model is built from the robot (revolute
  joints about the hinge axes, placements from the rest pose).  It is a speed baseline
  only, not numerically comparable with our outputs.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import pstats
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from sixdof_id import fast, solve  # noqa: E402
from sixdof_id import simulate as sim  # noqa: E402
from sixdof_id.dynamics import assemble_eq66  # noqa: E402
from sixdof_id.model import load_robot  # noqa: E402
from sixdof_id.state import state_from_samples  # noqa: E402

CONFIG = ROOT / "configs" / "paper_robot.yaml"
RATE = 1000.0  # Hz
SEED = 20220499

#: the reference kernels that solve.py calls, and their drop-in fast equivalents
DROP_INS = {
    "state_from_samples": fast.state_from_samples,
    "regressors": fast.regressors,
    "constraint_wrenches": fast.constraint_wrenches,
}


def best_time(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls of fn(), in s."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


@contextlib.contextmanager
def fast_drop_ins():
    """Substitute the drop-in fast kernels for the names that ``solve.py`` imported."""
    saved = {}
    try:
        for name, fn in DROP_INS.items():
            if hasattr(solve, name):
                saved[name] = getattr(solve, name)
                setattr(solve, name, fn)
        yield sorted(saved)
    finally:
        for name, fn in saved.items():
            setattr(solve, name, fn)


def pinocchio_model(robot, pin):
    """The robot as a Pinocchio chain/tree of revolute joints (joint frame at the hinge
    point, axes parallel to the child's body axes, placements from the rest pose)."""
    from scipy.spatial.transform import Rotation

    rest = sim.rest_quaternions(robot)
    R_rest = Rotation.from_quat(np.roll(rest, -1, axis=1)).as_matrix()  # scalar last
    model = pin.Model()
    model.gravity = pin.Motion(np.asarray(robot.gravity, dtype=float), np.zeros(3))
    ids = []
    for b, (body, joint) in enumerate(zip(robot.bodies, robot.joints, strict=True)):
        p = joint.parent_index
        if p < 0:
            parent_id, R, t = 0, R_rest[b], joint.point_parent
        else:
            parent_id = ids[p]
            R = R_rest[p].T @ R_rest[b]
            t = joint.point_parent - robot.joints[p].point_child
        jid = model.addJoint(
            parent_id,
            pin.JointModelRevoluteUnaligned(np.asarray(joint.axis_child, dtype=float)),
            pin.SE3(R, np.asarray(t, dtype=float)),
            joint.name,
        )
        lever = -np.asarray(joint.point_child, dtype=float)
        model.appendBodyToJoint(
            jid, pin.Inertia(body.mass, lever, np.diag(body.inertia)), pin.SE3.Identity()
        )
        ids.append(jid)
    return model


def rate(n: int, seconds: float) -> float:
    return n / seconds if seconds > 0 else float("inf")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=100_000, help="record length (samples)")
    ap.add_argument("--dense-samples", type=int, default=5_000, help="subset for the dense")
    ap.add_argument("--pin-samples", type=int, default=None, help="Pinocchio loop length")
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement (best)")
    ap.add_argument("--profile", action="store_true", help="cProfile the fast solve job")
    args = ap.parse_args(argv)
    n = max(2, args.samples)

    robot = load_robot(CONFIG)
    motion = sim.multisine_motion(robot.n_bodies, seed=SEED)
    t0 = time.perf_counter()
    samples = sim.generate(robot, motion, (n - 1) / RATE, RATE)
    print(
        f"data: {samples.n_samples} samples of {motion.describe()} on {robot.name} "
        f"({time.perf_counter() - t0:.1f} s to generate)"
    )
    n = samples.n_samples
    rows = []

    def job():
        return solve.solve(robot, samples, method="lsq", engine="fast")

    warm = samples.take(np.arange(min(n, 2000)))
    solve.solve(robot, warm, method="lsq", engine="fast")
    job()  # warm-up at full size (first-touch page faults of the large arrays)
    t_job = best_time(job, args.repeat)
    rows.append(("solve.solve(engine='fast'), solve.py as wired now", n, t_job))
    with fast_drop_ins() as patched:
        job()
        t_fast = best_time(job, args.repeat)
        result = job()
    rows.append((f"  … with fast drop-ins for {', '.join(patched)}", n, t_fast))
    assert np.nanmax(result.closing_error) < 1e-6, "fast job: closing check failed"

    state = fast.state_from_samples(samples)
    m, J, _ = solve.model_parameters(robot, result.identification)
    t_state = best_time(lambda: fast.state_from_samples(samples), args.repeat)
    t_kernel = best_time(
        lambda: fast.multipliers_and_closing(robot, state, samples.moment, m, J), args.repeat
    )
    rows.append(("  fast.state_from_samples", n, t_state))
    rows.append(("  fast.multipliers_and_closing (λ, closing, data, rank)", n, t_kernel))

    nd = min(args.dense_samples, n)
    sub = samples.take(np.arange(nd))
    dstate = state_from_samples(sub)

    def dense():
        K, rhs = assemble_eq66(robot, dstate, sub.moment, m, J, "dot")
        return np.linalg.solve(K, rhs[..., None])

    K, rhs = assemble_eq66(robot, dstate, sub.moment, m, J, "dot")
    t_dense = best_time(dense, args.repeat)
    t_lu = best_time(lambda: np.linalg.solve(K, rhs[..., None]), args.repeat)
    rows.append(("dense baseline: assemble_eq66 + np.linalg.solve (n,78,78)", nd, t_dense))
    rows.append(("  np.linalg.solve alone", nd, t_lu))

    t_pin = None
    try:
        import pinocchio as pin
    except ImportError:
        pin = None
    if pin is not None:
        npin = n if args.pin_samples is None else min(args.pin_samples, n)
        th, thd, thdd = motion(samples.time[:npin])
        model = pinocchio_model(robot, pin)
        data = model.createData()

        def pin_loop():
            reg = pin.computeJointTorqueRegressor
            for q, v, a in zip(th, thd, thdd, strict=True):
                reg(model, data, q, v, a)

        t_pin = best_time(pin_loop, max(1, min(args.repeat, 2)))
        rows.append(("pinocchio.computeJointTorqueRegressor, Python loop", npin, t_pin))

    print(f"\n{'measurement':60s} {'samples':>8s} {'seconds':>9s} {'samples/s':>12s}")
    for label, k, sec in rows:
        print(f"{label:60s} {k:8d} {sec:9.4f} {rate(k, sec):12,.0f}")
    fast_rate = rate(n, t_fast)
    print(f"\nfast job / dense baseline : {fast_rate / rate(nd, t_dense):7.1f}×")
    print(f"fast job / np.linalg.solve: {fast_rate / rate(nd, t_lu):7.1f}×")
    if t_pin is not None:
        print(f"fast job / pinocchio loop : {fast_rate / rate(npin, t_pin):7.1f}×")
    print(f"(as wired now: {rate(n, t_job):,.0f} samples/s)")

    if args.profile:
        with fast_drop_ins():
            prof = cProfile.Profile()
            prof.enable()
            job()
            prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(25)
        print("\nprofile of the fast solve job (with drop-ins), by cumulative time:")
        print(buf.getvalue())
    return 0


if __name__ == "__main__":
    sys.exit(main())

"""``solve --times all`` with each output, as a process, against the user's script (issue 17).

    python benchmarks/bench_solve_outputs.py [--samples 100000] [--repeat 3] [--jit 0|1|auto]

Every figure is a fresh process (best of ``--repeat``: wall, and CPU = user + system of the
child), on a multisine record of the paper robot (``bench_solve.record_file``):

* the user's script, ``baseline_pipeline.py`` (pandas.read_csv + a Python loop of
  Pinocchio's ``computeJointTorqueRegressor``) as a process, imports included: the
  reference of the printed ratios; its in-process read + loop time (best of ``--repeat``)
  is printed beside it, and each row's last ratio ("in process") is that time over our
  whole process (issue 17's bar: ≥ 1.0 for csv, ≥ 0.8 for the parquet series);
* ``sixdof-id solve CONFIG DATA --times all`` of this checkout with ``--format csv -o``,
  ``--format json -o``, ``--format csv -o … --series S.parquet`` and ``… --series S.csv``.

Then, in process, the writers alone against the disk: ``SolveResult.write_json`` and
``series.write_series`` (parquet) against writing the same number of bytes with one
``write`` call (what the disk allows).  ``--jit`` sets ``SIXDOF_ID_JIT`` for the solves
(default: unset, the CLI's own choice).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from bench_solve import (  # noqa: E402
    CONFIG,
    cli_command,
    cli_env,
    machine,
    process_time_of,
    ratio_row,
    record_file,
    timed,
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=100_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--jit", choices=["0", "1", "auto"], default=None)
    args = ap.parse_args(argv)
    path = record_file(args.samples)
    out = Path(tempfile.mkdtemp(prefix="bench-solve-outputs-"))
    print(f"machine: {machine()}")
    print(f"{args.samples} samples, {path.stat().st_size / 2**20:.0f} MiB; every row a process")

    base_cmd = [sys.executable, str(HERE / "baseline_pipeline.py"), str(path), "--seed", "0"]
    user = process_time_of(base_cmd, cli_env(), args.repeat)
    inner = min(
        float(subprocess.run(base_cmd, env=cli_env(), capture_output=True, text=True,
                             check=True).stdout.split()[5])
        for _ in range(args.repeat)
    )  # fmt: skip
    print(ratio_row("user's script as a process (imports included)", *user, user))
    print(f"    (its read + loop inside the process, best of {args.repeat}: {inner:.3f} s; "
          "'in process' below: that over our whole process)")  # fmt: skip
    env = cli_env(SIXDOF_ID_JIT=args.jit)
    solve = ["solve", CONFIG, path, "--times", "all"]
    cases = [
        ("--format csv -o r.csv", ["--format", "csv", "-o", out / "r.csv"]),
        ("--format json -o r.json", ["--format", "json", "-o", out / "r.json"]),
        ("--format csv -o r.csv --series s.parquet",
         ["--format", "csv", "-o", out / "r.csv", "--series", out / "s.parquet"]),
        ("--format csv -o r.csv --series s.csv",
         ["--format", "csv", "-o", out / "r.csv", "--series", out / "s.csv"]),
    ]  # fmt: skip
    try:
        walls = {}
        for label, extra in cases:
            ours = process_time_of(cli_command(*solve, *extra), env, args.repeat)
            walls[label] = ours[0]
            print(ratio_row(f"ours: solve {label}", *ours, user)
                  + f" | in process {inner / ours[0]:5.2f}")  # fmt: skip
        csv, json = walls[cases[0][0]], walls[cases[1][0]]
        print(f"  json job / csv job: {json / csv:.2f} (wall)")
        writers(path, out, args.repeat)
    finally:  # the outputs of 10⁵ samples take about a GB
        shutil.rmtree(out, ignore_errors=True)
    return 0


def writers(path: Path, out: Path, repeat: int) -> None:
    """The JSON and parquet writers in process, beside a plain write of as many bytes."""
    from sixdof_id.models.robot import load_robot
    from sixdof_id.report.series import write_series
    from sixdof_id.wrench.solve import solve_file

    robot = load_robot(CONFIG)
    result = solve_file(robot, str(path), times_spec="all")
    print("\nwriters alone, in process (the disk: one write() of as many bytes, fsync'd)")

    def write_json():
        with open(out / "w.json", "w") as fh:
            result.write_json(fh)

    for label, fn, target in (
        ("SolveResult.write_json", write_json, out / "w.json"),
        ("series.write_series (parquet)", lambda: write_series(result, out / "w.parquet"),
         out / "w.parquet"),
    ):  # fmt: skip
        wall, cpu = timed(fn, repeat)
        size = target.stat().st_size
        blob = os.urandom(1 << 20) * max(1, size >> 20)

        def plain(blob=blob):
            with open(out / "plain.bin", "wb") as fh:
                fh.write(blob)
                fh.flush()
                os.fsync(fh.fileno())

        disk, _ = timed(plain, repeat)
        print(f"  {label:32s} {size / 2**20:6.0f} MiB {wall:7.3f} s wall {cpu:7.3f} s CPU | "
              f"plain write {disk:7.3f} s: {wall / disk:5.2f}× the disk")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())

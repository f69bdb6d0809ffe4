"""Wall time of whole CLI invocations, as a batch script sees them (issue 5, "fast start").

    python benchmarks/bench_cli.py [--runs 7]

Runs each command as a fresh subprocess ``--runs`` times and prints the median and the
spread: ``sixdof-id --help``, ``solve`` at the paper's 1.2 s, and ``solve --times all`` on
``data/paper_motion.csv`` (2001 samples).  The baseline in the same process is the bare
interpreter start (``python -c pass``), so the ratio shows what the tool adds.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def exe() -> list[str]:
    venv = ROOT / ".venv" / "bin" / "sixdof-id"
    found = shutil.which("sixdof-id")
    if venv.exists():
        return [str(venv)]
    if found:
        return [found]
    return [sys.executable, "-m", "sixdof_id.cli"]


def wall(cmd: list[str], runs: int) -> list[float]:
    out = []
    for _ in range(runs):
        t = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        out.append(time.perf_counter() - t)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    args = ap.parse_args()
    tool = exe()
    cfg = str(ROOT / "configs" / "paper_robot.yaml")
    data = str(ROOT / "data" / "paper_motion.csv")
    cases = [
        ("python -c pass (interpreter baseline)", [sys.executable, "-c", "pass"]),
        ("sixdof-id --help", [*tool, "--help"]),
        ("sixdof-id solve … --time 1.2", [*tool, "solve", cfg, data, "--time", "1.2"]),
        (
            "sixdof-id solve … --times all --format json",
            [*tool, "solve", cfg, data, "--times", "all", "--format", "json"],
        ),
    ]
    base = None
    print(f"{'command':48s} {'median s':>9s} {'min s':>7s} {'max s':>7s} {'× baseline':>11s}")
    for label, cmd in cases:
        ts = wall(cmd, args.runs)
        med = statistics.median(ts)
        base = base or med
        print(f"{label:48s} {med:9.3f} {min(ts):7.3f} {max(ts):7.3f} {med / base:11.1f}")


if __name__ == "__main__":
    main()

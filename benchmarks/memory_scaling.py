"""Peak memory against data length: `flowangles calibrate` (and `diagnose`) on campaigns of
growing size, each command in its own process, its peak resident set size read from the
kernel's accounting of that process (``os.wait4``).

The target (issue 17): a campaign four times the default size (128 dynamic maneuvers
instead of 32, with the sideslips, accelerations and wind boxes of the default programme)
calibrates and diagnoses in under 2 GB.

    python benchmarks/memory_scaling.py                       # 8, 32 and 128 dynamic maneuvers
    python benchmarks/memory_scaling.py --dynamic 32 128 --steps calibrate diagnose

Prints, per size and command: maneuvers, samples, peak RSS [MB], MB per 1000 samples, and the
wall time [s] of the command (whole process).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

LIMIT_MB = 2048.0


def _run(argv: list[str]) -> tuple[int, float, float]:
    """Exit status, peak RSS [MB] and wall time [s] of one command in its own process."""
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "flowangles", *argv],
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    p.stderr.close()
    return p.returncode, usage.ru_maxrss / 1024.0, time.perf_counter() - t0   # kB on Linux


def _samples(campaign: Path) -> tuple[int, int]:
    from flowangles.campaign import read_campaign

    camp = read_campaign(campaign)
    kinds = ("dynamic", "sideslip", "accel")
    mans = [m for m in camp.maneuvers if m.kind in kinds]
    return len(mans), sum(camp.load(m).n for m in mans)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dynamic", type=int, nargs="+", default=[8, 32, 128],
                    help="dynamic maneuvers of each campaign (default 8 32 128)")
    ap.add_argument("--steps", nargs="+", default=["calibrate"],
                    choices=("calibrate", "diagnose"))
    ap.add_argument("--seed", type=int, default=41)
    args = ap.parse_args(argv)
    rows, worst = [], 0.0
    with tempfile.TemporaryDirectory(prefix="memory_scaling_") as tmp:
        for n in args.dynamic:
            sim = Path(tmp) / f"n{n}"
            rc, _, t_sim = _run(["simulate", "--maneuvers", str(n), "--no-photos", "--quiet",
                                 "--seed", str(args.seed), "--out", str(sim)])
            if rc != 0:
                print(f"simulate --maneuvers {n} failed (exit {rc})")
                return 1
            mans, samples = _samples(sim / "campaign")
            for step in args.steps:
                extra = ["--no-figures", "--quiet"]
                rc, mb, wall = _run([step, str(sim / "campaign"), "--out",
                                     str(Path(tmp) / f"r{n}_{step}"), *extra])
                worst = max(worst, mb)
                rows.append((n, mans, samples, step, rc, mb, 1000.0 * mb / samples, wall))
    print(f"{'dynamic':>7} {'maneuvers':>9} {'samples':>8} {'command':>9} {'exit':>4} "
          f"{'peak RSS MB':>11} {'MB/1000 samples':>15} {'wall s':>7}")
    for n, mans, samples, step, rc, mb, per, wall in rows:
        print(f"{n:>7} {mans:>9} {samples:>8} {step:>9} {rc:>4} {mb:>11.0f} {per:>15.2f} "
              f"{wall:>7.1f}")
    print(f"largest peak {worst:.0f} MB (target < {LIMIT_MB:.0f} MB): "
          f"{'met' if worst < LIMIT_MB else 'NOT met'}")
    return 0 if worst < LIMIT_MB else 1


if __name__ == "__main__":
    raise SystemExit(main())

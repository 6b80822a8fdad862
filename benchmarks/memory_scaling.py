"""Peak memory against data length: `flowangles calibrate` (and `diagnose`) on campaigns of
growing size, each command in its own process, its peak resident set size read from the
kernel's accounting of that process (``os.wait4``).

The target (issue 17): a campaign four times the default size (160 maneuvers instead of 40:
152 dynamic ones with the 6 sideslips and 2 accelerations of the default programme)
calibrates and diagnoses in under 2 GB. With ``--baseline-src DIR`` each command also runs
with an older tree, for the figure it replaces.

    python benchmarks/memory_scaling.py                       # 8, 32 and 128 dynamic maneuvers
    python benchmarks/memory_scaling.py --dynamic 32 128 --steps calibrate diagnose
    python benchmarks/memory_scaling.py --dynamic 152 --baseline-src /tmp/old   # 160 maneuvers

Prints, per size and command: maneuvers, samples, peak RSS [MB], MB per 1000 samples, and the
wall and CPU time [s] of the command (whole process; the machine is shared: compare the CPU).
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


def _run(argv: list[str], src: Path | None = None) -> tuple[int, float, float, float]:
    """Exit status, peak RSS [MB], wall and CPU time [s] of one command in its own process
    (with `src`, the code of that tree)."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "flowangles", *argv], env=env,
                         cwd=None if src is None else str(src),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    p.stderr.close()
    return (p.returncode, usage.ru_maxrss / 1024.0,   # kB on Linux
            time.perf_counter() - t0, usage.ru_utime + usage.ru_stime)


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
    ap.add_argument("--baseline-src", type=Path, default=None, metavar="DIR",
                    help="also run each command with an older tree (flowangles, flyby), e.g. "
                         "made by `git archive COMMIT flowangles flyby | tar -x -C DIR`")
    args = ap.parse_args(argv)
    codes = [("this", None)] + ([("baseline", args.baseline_src.resolve())]
                                if args.baseline_src is not None else [])
    rows, worst = [], 0.0
    with tempfile.TemporaryDirectory(prefix="memory_scaling_") as tmp:
        for n in args.dynamic:
            sim = Path(tmp) / f"n{n}"
            # by the baseline's code when there is one: files both versions read
            rc, *_ = _run(["simulate", "--maneuvers", str(n), "--no-photos", "--quiet",
                           "--seed", str(args.seed), "--out", str(sim.resolve())],
                          None if args.baseline_src is None else args.baseline_src.resolve())
            if rc != 0:
                print(f"simulate --maneuvers {n} failed (exit {rc})")
                return 1
            mans, samples = _samples(sim / "campaign")
            for step in args.steps:
                for code, src in codes:
                    extra = ["--no-figures", "--quiet"]
                    rc, mb, wall, cpu = _run([step, str(sim.resolve() / "campaign"), "--out",
                                         str(Path(tmp).resolve() / f"r{n}_{step}_{code}"),
                                         *extra], src)
                    if src is None:
                        worst = max(worst, mb)
                    rows.append((n, mans, samples, step, code, rc, mb, 1000.0 * mb / samples,
                                 wall, cpu))
    print(f"{'dynamic':>7} {'maneuvers':>9} {'samples':>8} {'command':>9} {'code':>8} "
          f"{'exit':>4} {'peak RSS MB':>11} {'MB/1000 samples':>15} {'wall s':>7} {'cpu s':>7}")
    for n, mans, samples, step, code, rc, mb, per, wall, cpu in rows:
        print(f"{n:>7} {mans:>9} {samples:>8} {step:>9} {code:>8} {rc:>4} {mb:>11.0f} "
              f"{per:>15.2f} {wall:>7.1f} {cpu:>7.1f}")
    for n, *_, step, code, _rc, mb, _per, _wall, _cpu in rows:
        if code == "baseline":
            new = next(r[6] for r in rows if r[0] == n and r[3] == step and r[4] == "this")
            print(f"{n} dynamic, {step}: {new:.0f} MB against the baseline's {mb:.0f} MB "
                  f"({mb / new:.2f}x less)")
    print(f"largest peak {worst:.0f} MB (target < {LIMIT_MB:.0f} MB): "
          f"{'met' if worst < LIMIT_MB else 'NOT met'}")
    return 0 if worst < LIMIT_MB else 1


if __name__ == "__main__":
    raise SystemExit(main())

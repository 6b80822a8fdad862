"""Benchmark (issue 17): `flowangles diagnose` on the whole default campaign (40 maneuvers of
the dynamic, sideslip and acceleration kinds, 126 740 samples), as a user runs it.

Each command runs in its own process; its wall time and the CPU time of it and its worker
processes (``os.wait4``) are printed, with the findings, for ``--workers 1`` and the default
(2 processes), and, with ``--baseline-src DIR``, the same diagnosis by an older version of
the code (a tree holding ``flowangles`` and ``flyby``, e.g. made by ``git archive COMMIT
flowangles flyby | tar -x -C DIR``), so that the new figure and the one it replaces come from
one run, under the same load. The findings must be the same.

    python benchmarks/diagnose_speed.py                        # simulate, then diagnose
    python benchmarks/diagnose_speed.py --campaign sim/campaign --baseline-src /tmp/old

Without ``--campaign`` the campaign is simulated (by the baseline's tree when given, so that
both versions read its files).

The machine is shared: the CPU time is the figure to compare; the wall time is the larger
when other processes hold the cores.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 60.0


def _run(argv: list[str], src: Path | None = None) -> tuple[int, float, float]:
    """Exit status, wall [s] and CPU [s] (the process and its children) of one command."""
    env = dict(os.environ)
    if src is not None:
        env["PYTHONPATH"] = str(src)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "flowangles", *argv], env=env,
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                         cwd=str(src) if src is not None else None)
    _, status, usage = os.wait4(p.pid, 0)
    p.stderr.close()
    return (os.waitstatus_to_exitcode(status), time.perf_counter() - t0,
            usage.ru_utime + usage.ru_stime)


def _findings(out: Path) -> list[str]:
    doc = json.loads((out / "diagnosis.json").read_text())
    return [f"{f['effect']}:{f.get('channel') or '-'}={f['value']:.5g}" for f in doc["findings"]]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", type=Path, default=None,
                    help="campaign folder (default: `flowangles simulate` in a temporary one)")
    ap.add_argument("--baseline-src", type=Path, default=None, metavar="DIR",
                    help="an older tree (flowangles, flyby) to time the same diagnosis with")
    ap.add_argument("--seed", type=int, default=1)
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory(prefix="diagnose_speed_") as tmp:
        camp = args.campaign
        if camp is None:
            # by the baseline's code when there is one: files both versions read
            rc, _, _ = _run(["simulate", "--out", f"{tmp}/sim", "--no-photos", "--quiet",
                             "--seed", str(args.seed)],
                            None if args.baseline_src is None else args.baseline_src.resolve())
            if rc != 0:
                print(f"simulate failed (exit {rc})")
                return 1
            camp = Path(tmp) / "sim" / "campaign"
        camp = camp.resolve()
        runs = [("workers 1", ["--workers", "1"], None), ("workers 2 (default)", [], None)]
        if args.baseline_src is not None:
            runs.insert(0, (f"baseline {args.baseline_src}", [], args.baseline_src.resolve()))
        for label, extra, src in runs:
            out = Path(tmp) / f"d{len(rows)}"
            rc, wall, cpu = _run(["diagnose", str(camp), "--out", str(out), "--no-figures",
                                  "--quiet", *extra], src)
            rows.append((label, rc, wall, cpu, _findings(out) if rc == 0 else []))
    print(f"flowangles diagnose, whole campaign {camp}")
    print(f"{'run':>40} {'exit':>4} {'wall s':>7} {'cpu s':>7}  findings")
    for label, rc, wall, cpu, found in rows:
        print(f"{label:>40} {rc:>4} {wall:>7.1f} {cpu:>7.1f}  {', '.join(found)}")
    new = rows[-1]
    if args.baseline_src is not None:
        base = rows[0]
        same = [f.split("=")[0] for f in base[4]] == [f.split("=")[0] for f in new[4]]
        print(f"default against the baseline: wall {base[2] / new[2]:.1f}x, cpu "
              f"{base[3] / new[3]:.1f}x faster; findings {'the same' if same else 'DIFFER'}")
    ok = all(r[1] == 0 for r in rows)
    print(f"default: {new[2]:.1f} s wall (target < {TARGET_S:.0f} s on 2 cores): "
          f"{'met' if new[2] < TARGET_S else 'NOT met'}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())

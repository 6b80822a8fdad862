"""`flowangles batch` against one campaign after the other: wall time and identical results.

Simulates N campaigns (the default campaign, or --small; seeds 500, 501, ...), then runs
the same step over them twice in one run of this script: serially in one process
(`--serial`, the baseline) and on a Dask LocalCluster of --workers processes. Prints both
wall times, their ratio, and whether every campaign's estimates.json is identical between
the two (it must be: the same code on the same data, one BLAS thread per process).

    python benchmarks/batch_campaigns.py --campaigns 8 --workers 2
    python benchmarks/batch_campaigns.py --campaigns 8 --step chain

Times are wall-clock (what the user waits for); on a machine with other work running the
ratio shrinks.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

from flowangles.cli import main


def _simulate(root: Path, n: int, small: bool) -> list[str]:
    dirs = []
    for k in range(n):
        out = root / f"flight{k:02d}"
        assert main(["simulate", *(["--small"] if small else []), "--no-photos", "--quiet",
                     "--seed", str(500 + k), "--out", str(out)]) == 0
        dirs.append(str(out / "campaign"))
    return dirs


def _batch(dirs, out: Path, step: str, extra: list[str]) -> float:
    t0 = time.perf_counter()
    main(["batch", *dirs, "--out", str(out), "--step", step, "--quiet", *extra])
    return time.perf_counter() - t0


def main_bench(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaigns", type=int, default=8)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--step", default="calibrate")
    ap.add_argument("--step-args", default="--no-figures --quiet")
    ap.add_argument("--small", action="store_true",
                    help="the small campaigns (seconds each: Dask's start-up dominates)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="batch_bench_") as tmp:
        root = Path(tmp)
        dirs = _simulate(root, args.campaigns, args.small)
        step_args = [] if args.step == "chain" else ["--step-args", args.step_args]
        serial = _batch(dirs, root / "serial", args.step, [*step_args, "--serial"])
        par = _batch(dirs, root / "dask", args.step, [*step_args, "--workers",
                                                      str(args.workers)])
        same = 0
        for d in sorted(p.name for p in (root / "serial").iterdir() if p.is_dir()):
            a, b = (root / w / d / "estimates.json" for w in ("serial", "dask"))
            if a.is_file() and b.is_file() and json.loads(a.read_text())["parameters"] == \
                    json.loads(b.read_text())["parameters"]:
                same += 1
    size = "small" if args.small else "default (40-maneuver)"
    print(f"{args.campaigns} {size} campaigns, step {args.step} (wall):")
    print(f"  serial, one process          {serial:7.1f} s")
    print(f"  Dask LocalCluster, {args.workers} workers  {par:7.1f} s   "
          f"({serial / par:.2f} x faster)")
    print(f"  estimates.json identical in {same} of {args.campaigns} campaigns")
    return 0 if same == args.campaigns else 1


if __name__ == "__main__":
    raise SystemExit(main_bench())

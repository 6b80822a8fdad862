"""The chain, or one of its steps, over many campaigns: a test programme, a fleet, a Monte
Carlo's seeds, in parallel on Dask.

Each CAMPAIGN_DIR (a folder with campaign.toml) gets its own results folder
OUT/<campaign>/, written by the step exactly as `flowangles <step> CAMPAIGN_DIR --out
OUT/<campaign>` writes it (the same code, the same files, identical numbers), with the
step's console output in OUT/<campaign>/batch.log. A campaign that fails is reported in the
summary; the others go on. At the end: one table on the console and in
OUT/batch_summary.csv and OUT/batch_summary.json (status, wall time, K and the delays with
their std, the wind-box coefficients, the diagnosis' findings, the message of a failure).

The work runs on dask.distributed (the optional extra: pip install
'airdata-calibration[batch]'): a LocalCluster of --workers processes on this machine, or the
scheduler at --scheduler. --serial runs one campaign after the other here, without Dask.

Examples::

    flowangles batch flights/*/campaign --out programme --step calibrate
    flowangles batch flights/*/campaign --out programme --step chain --workers 2
    flowangles batch seeds/*/campaign --out mc --step calibrate --step-args "--no-figures --quiet"
    flowangles batch flights/*/campaign --out programme --scheduler tcp://10.0.0.5:8786

Exit status: 0 when every campaign succeeded, 1 when one or more failed (the summary says
which and why), 2 bad arguments (an unknown step, a folder without campaign.toml), 3 the
environment (Dask not installed, the output folder not writable).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

NAME = "batch"
HELP = "the chain or one step over many campaigns, in parallel on Dask -> batch_summary.csv"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("campaign_dirs", type=Path, nargs="+", metavar="CAMPAIGN_DIR",
                   help="campaign folders (each with campaign.toml)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for one results folder per campaign and batch_summary.csv")
    p.add_argument("--step", default="chain",
                   help="what to run on each campaign: calibrate, windbox, diagnose or chain "
                        "(default: chain, every step to the report)")
    p.add_argument("--step-args", default="", metavar="ARGS",
                   help="more arguments for the step, as one quoted string "
                        "(e.g. \"--no-figures --quiet\"; not with --step chain)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster (default: the number of cores)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler (tcp://host:8786) instead of a local cluster")
    p.add_argument("--serial", action="store_true",
                   help="one campaign after the other in this process, without Dask")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _progress(total: int, quiet: bool):
    """A tqdm bar where tqdm is installed (the batch extra), else one line per campaign."""
    if quiet:
        return None, lambda: None
    try:
        from tqdm import tqdm
    except ImportError:
        tqdm = None
    if tqdm is not None:
        bar = tqdm(total=total, unit="campaign", file=sys.stderr, dynamic_ncols=True)

        def tick(outcome, done, n):
            state = "error" if not outcome.ok else ("ok" if outcome.value.ok else
                                                    f"exit {outcome.value.status}")
            bar.set_postfix_str(f"last: #{outcome.index + 1} {state}")
            bar.update(1)
        return tick, bar.close

    def line(outcome, done, n):
        state = "error" if not outcome.ok else ("ok" if outcome.value.ok else
                                                f"exit {outcome.value.status}")
        print(f"[{done}/{n}] campaign #{outcome.index + 1}: {state} in "
              f"{outcome.seconds:.1f} s", file=sys.stderr)
    return line, lambda: None


def run(args: argparse.Namespace) -> int:
    from flowangles.batch import plan_jobs, run_campaign, run_parallel
    from flowangles.batch_io import format_table, summary_rows, write_summary
    from flyby.io.result_set import check_output_folder

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    extra = shlex.split(args.step_args)
    if extra and args.step == "chain":
        raise ValueError("--step-args: not with --step chain (each step has its own options)")
    jobs = plan_jobs(args.campaign_dirs, args.out, args.step, extra)
    check_output_folder(args.out)
    tick, close = _progress(len(jobs), args.quiet)
    where = "here, one after the other" if args.serial else (
        f"on {args.scheduler}" if args.scheduler else
        f"on a local cluster of {args.workers or 'all the'} worker(s)")
    print(f"{len(jobs)} campaign(s), step {args.step}, {where}")
    try:
        outcomes = run_parallel(run_campaign, jobs, scheduler=args.scheduler,
                                workers=args.workers, serial=args.serial, progress=tick)
    except RuntimeError as exc:                     # no Dask: the environment's
        close()
        print(f"flowangles batch: error: {exc}", file=sys.stderr)
        return 3
    close()
    columns, rows = summary_rows(jobs, outcomes)
    print(format_table(columns, rows))
    written = write_summary(args.out, columns, rows)
    failed = [r["campaign"] for r in rows if r["status"] != "ok"]
    print(f"wrote {written['csv']}")
    if failed:
        print(f"flowangles batch: {len(failed)} of {len(rows)} campaign(s) failed: "
              f"{', '.join(failed)} (see their batch.log)", file=sys.stderr)
        return 1
    return 0

"""The whole calibration chain on the bundled synthetic campaign, one step after another.

simulate (flight data and tower photographs) -> flyby process -> flyby static ->
flowangles calibrate (with the position error) -> flowangles windbox -> flowangles diagnose
-> flowangles report. Each step is the command a user would type; the commands are printed
as they run, so the demo doubles as a walk-through.

Example::

    flowangles demo --out demo_out
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from flowangles.pipeline import Step, calibration_steps, run_steps

NAME = "demo"
HELP = "run the whole calibration chain on the synthetic campaign"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("demo_out"), metavar="DIR",
                   help="folder for the campaign and all results (default demo_out)")
    p.add_argument("--seed", type=int, default=1, help="seed of the simulated campaign")
    p.add_argument("--small", action="store_true",
                   help="a reduced campaign (fewer maneuvers): for a quick look")


def simulate_step(out: Path, seed: int, small: bool) -> Step:
    argv = ["simulate", "--out", str(out / "sim"), "--seed", str(seed)]
    return Step("simulate", "simulate the flight-test campaign", "flowangles",
                argv + (["--small"] if small else []), out / "sim" / "truth.json")


def run(args: argparse.Namespace) -> int:
    sim, res = args.out / "sim", args.out / "results"
    t0 = time.perf_counter()
    status = run_steps([simulate_step(args.out, args.seed, args.small)])
    if status.get("simulate") != 0:
        return status.get("simulate", 1)
    steps = calibration_steps(sim / "campaign", res, sim / "flyby", report_out=res)
    status = run_steps(steps)
    failed = [n for n, rc in status.items() if rc != 0]
    if failed:
        print(f"demo: {failed[0]} failed")
        return status[failed[0]]
    report = res / "report.html"
    final = report if report.exists() else res
    print(f"\ndemo finished in {time.perf_counter() - t0:.0f} s: {final}")
    return 0

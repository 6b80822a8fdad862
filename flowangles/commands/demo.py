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
import shlex
import time
from pathlib import Path

NAME = "demo"
HELP = "run the whole calibration chain on the synthetic campaign"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", type=Path, default=Path("demo_out"), metavar="DIR",
                   help="folder for the campaign and all results (default demo_out)")
    p.add_argument("--seed", type=int, default=1, help="seed of the simulated campaign")
    p.add_argument("--small", action="store_true",
                   help="a reduced campaign (fewer maneuvers): for a quick look")


# Steps whose input another step makes: a step runs only when those it needs run too.
NEEDS = {"static": {"process"}, "calibrate": {"static"}}


def steps(out: Path, seed: int, small: bool) -> list[tuple[str, str, list[str]]]:
    """The chain as ``(title, program, argv)``, in order."""
    sim, res = out / "sim", out / "results"
    camp, fly = sim / "campaign", sim / "flyby"
    simulate = ["simulate", "--out", str(sim), "--seed", str(seed)] + (["--small"] if small
                                                                        else [])
    return [
        ("simulate the flight-test campaign", "flowangles", simulate),
        ("evaluate the tower photographs", "flyby", ["process", str(fly), "--out", str(res)]),
        ("static pressure position error", "flyby",
         ["static", str(fly), "--flight", str(camp / "flyby_log.csv"), "--out", str(res)]),
        ("flow-angle calibration (output error)", "flowangles",
         ["calibrate", str(camp), "--position-error", str(res / "position_error.json"),
          "--out", str(res)]),
        ("wind-box calibration (Kalman filter)", "flowangles",
         ["windbox", str(camp), "--out", str(res)]),
        ("model discrepancy diagnosis", "flowangles", ["diagnose", str(camp), "--out", str(res)]),
        ("calibration report", "flowangles",
         ["report", str(camp), "--results", str(res), "--flyby", str(fly), "--out", str(res)]),
    ]


def _available(prog: str, command: str) -> bool:
    if prog == "flyby":
        from flyby.cli import COMMANDS
    else:
        from flowangles.cli import COMMANDS
    return f"{prog}.commands.{command}" in COMMANDS


def run(args: argparse.Namespace) -> int:
    from flowangles.cli import main as flowangles_main
    from flyby.cli import main as flyby_main

    mains = {"flyby": flyby_main, "flowangles": flowangles_main}
    chain, skipped, ran = [], [], set()
    for s in steps(args.out, args.seed, args.small):
        command = s[2][0]
        if _available(s[1], command) and NEEDS.get(command, set()) <= ran:
            chain.append(s)
            ran.add(command)
        else:
            skipped.append(s)
    t_all = time.perf_counter()
    for i, (title, prog, argv) in enumerate(chain, start=1):
        print(f"\n[{i}/{len(chain)}] {title}\n$ {prog} {shlex.join(argv)}", flush=True)
        t0 = time.perf_counter()
        rc = mains[prog](argv)
        if rc != 0:
            print(f"demo: step {i} ({title}) failed with exit status {rc}")
            return rc
        print(f"    done in {time.perf_counter() - t0:.1f} s", flush=True)
    if skipped:
        print("\nnot part of this version yet: " + ", ".join(f"{p} {a[0]}" for _, p, a in
                                                            skipped))
    report = args.out / "results" / "report.html"
    final = report if report.exists() else args.out
    print(f"\ndemo finished in {time.perf_counter() - t_all:.0f} s: {final}")
    return 0

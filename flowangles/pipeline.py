"""The calibration chain as the commands a user types, and which of its results exist.

Used by ``flowangles demo`` (the whole chain on a simulated campaign) and by
``flowangles report`` (which runs the steps whose result file is missing). Each step is a
command line of ``flyby`` or ``flowangles``; running it through the command-line entry points
keeps one code path for users, the demo and the report.
"""

from __future__ import annotations

import shlex
import time
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Step", "calibration_steps", "available", "run_steps"]


@dataclass(frozen=True)
class Step:
    """One command of the chain: what it makes and which steps' results it needs."""

    name: str
    title: str
    prog: str
    argv: list[str]
    output: Path | None = None
    needs: frozenset[str] = field(default_factory=frozenset)

    @property
    def command(self) -> str:
        return f"{self.prog} {shlex.join(self.argv)}"


def _flyby_log(campaign_dir: Path) -> Path | None:
    from flowangles.campaign import read_campaign

    logs = read_campaign(campaign_dir, check_files=False).maneuvers_of("flyby")
    return logs[0].file if logs else None


def _has_kinds(campaign_dir: Path, *kinds: str) -> bool:
    from flowangles.campaign import read_campaign

    camp = read_campaign(campaign_dir, check_files=False)
    return any(camp.maneuvers_of(k) for k in kinds)


def _has_windbox(campaign_dir: Path) -> bool:
    return _has_kinds(campaign_dir, "windbox")


def calibration_steps(campaign_dir: Path, results: Path, flyby_dir: Path | None,
                      report_out: Path | None = None) -> list[Step]:
    """The chain after the data exist: photographs to report, in order.

    Steps that do not apply to the campaign (no flyby folder or flyby log, no wind box; no
    dynamic, sideslip or acceleration maneuver: no calibrate and no diagnose, as for a UAV
    with wind boxes only) are left out. `report_out` None leaves out the report itself.
    """
    flights = _has_kinds(campaign_dir, "dynamic", "sideslip", "accel")
    campaign_dir, results = Path(campaign_dir), Path(results)
    steps: list[Step] = []
    pe = results / "position_error.json"
    log = _flyby_log(campaign_dir)
    if flyby_dir is not None and (Path(flyby_dir) / "site.toml").is_file():
        steps.append(Step("process", "evaluate the tower photographs", "flyby",
                          ["process", str(flyby_dir), "--out", str(results), "--overlays"],
                          results / "flybys.csv"))
        if log is not None:
            steps.append(Step("static", "static pressure position error", "flyby",
                              ["static", str(flyby_dir), "--flight", str(log), "--out",
                               str(results)], pe, frozenset({"process"})))
    # The static step's position error reaches every fit of the air data: calibrate, the wind
    # box and the diagnosis correct pdyn, h and vtas with the same file.
    with_pe = (["--position-error", str(pe)] if any(s.name == "static" for s in steps)
               else [])
    calibrate = ["calibrate", str(campaign_dir), "--out", str(results)] + with_pe
    if flights:
        steps.append(Step("calibrate", "flow-angle calibration (output error)", "flowangles",
                          calibrate, results / "estimates.json",
                          frozenset({"static"}) if "--position-error" in calibrate
                          else frozenset()))
    if _has_windbox(campaign_dir):
        steps.append(Step("windbox", "wind-box calibration (Kalman filter and smoother)",
                          "flowangles", ["windbox", str(campaign_dir), "--out", str(results)]
                          + (["--delays", "fixed"] if flights else []) + with_pe,
                          results / "windbox.json",
                          frozenset({"calibrate"} if flights else set())
                          | frozenset({"static"} if with_pe else set())))
    # The diagnosis looks at the whole campaign: the default 40 maneuvers take about 83 s
    # wall on an idle 2-core machine with its two workers (README, issue 17).
    if flights:
        steps.append(Step("diagnose", "model discrepancy diagnosis", "flowangles",
                          ["diagnose", str(campaign_dir), "--out", str(results)] + with_pe,
                          results / "diagnosis.json",
                          frozenset({"static"} if with_pe else set())))
    if report_out is not None:
        argv = ["report", str(campaign_dir), "--results", str(results), "--out",
                str(report_out), "--no-compute"]
        if flyby_dir is not None:
            argv += ["--flyby", str(flyby_dir)]
        steps.append(Step("report", "calibration report", "flowangles", argv,
                          Path(report_out) / "report.html"))
    return steps


def available(step: Step) -> bool:
    """Whether this version of the suite has the step's command."""
    if step.prog == "flyby":
        from flyby.cli import COMMANDS
    else:
        from flowangles.cli import COMMANDS
    return f"{step.prog}.commands.{step.argv[0]}" in COMMANDS


def run_steps(steps: list[Step], *, only_missing: bool = False, stop_on_error: bool = True,
              log=print) -> dict[str, int]:
    """Run `steps` in order; returns each step's exit status by name.

    A step whose command this version lacks, or whose needed steps did not all succeed, is
    not run (and has no entry). With `only_missing`, steps whose output file exists are
    taken as done.
    """
    from flowangles.cli import main as flowangles_main
    from flyby.cli import main as flyby_main

    mains = {"flyby": flyby_main, "flowangles": flowangles_main}
    done: dict[str, int] = {}
    todo = [s for s in steps if available(s)]
    for s in steps:
        if s not in todo:
            log(f"not in this version: {s.command}")
    for i, s in enumerate(todo, start=1):
        if only_missing and s.output is not None and s.output.exists():
            done[s.name] = 0
            continue
        if not all(done.get(n) == 0 for n in s.needs):
            log(f"skipped (needs {', '.join(sorted(s.needs))}): {s.command}")
            continue
        log(f"\n[{i}/{len(todo)}] {s.title}\n$ {s.command}")
        t0 = time.perf_counter()
        rc = mains[s.prog](s.argv)
        done[s.name] = rc
        log(f"    {'done' if rc == 0 else f'failed (exit status {rc})'} in "
            f"{time.perf_counter() - t0:.1f} s")
        if rc != 0 and stop_on_error:
            break
    return done

"""The full calibration report of a campaign: report.html (self-contained) and report.pdf.

Reads the result files of the other steps from --results (default: --out): flybys.csv and
position_error.json (also looked up in --flyby), estimates.json, windbox.json and
diagnosis.json, plus the campaign and its flight data and the site. A section whose result
file is absent is first computed by running its step (flyby process, flyby static,
calibrate, windbox, diagnose), unless --no-compute; what still is missing is listed as
"not run" with the command that produces it. Optional:
fit_timehistories.npz beside estimates.json and windbox_timehistories.npz beside
windbox.json (measured and model time histories), and a photograph with its detections
(*overlay*.png or *detections*.png in the flyby results folder or its overlays/).

Example::

    flowangles report sim/campaign --results results --flyby sim/flyby --out results
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

NAME = "report"
HELP = "full calibration report -> report.html and report.pdf"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("campaign_dir", type=Path, metavar="CAMPAIGN_DIR",
                   help="campaign folder (campaign.toml and the flight data)")
    p.add_argument("--out", type=Path, required=True, metavar="DIR",
                   help="folder for report.html and report.pdf")
    p.add_argument("--results", type=Path, default=None, metavar="DIR",
                   help="folder with the result files (default: --out)")
    p.add_argument("--no-compute", action="store_true",
                   help="only report what exists; by default the steps whose result file is "
                        "missing are run first (flyby process and static, calibrate, "
                        "windbox, diagnose)")
    p.add_argument("--flyby", type=Path, default=None, metavar="DIR",
                   help="tower-flyby folder with site.toml (default: the campaign's sibling "
                        "folder 'flyby' if it has a site.toml)")


def run(args: argparse.Namespace) -> int:
    from flowangles import __version__
    from flowangles.campaign import read_campaign
    from flyby.io.result_set import ResultSet

    results = args.results if args.results is not None else args.out
    argv = ["flowangles", "report", str(args.campaign_dir), "--out", str(args.out)]
    if args.results is not None:
        argv += ["--results", str(args.results)]
    if args.flyby is not None:
        argv += ["--flyby", str(args.flyby)]
    camp = read_campaign(args.campaign_dir, check_files=False)
    with ResultSet(args.out, NAME, software=f"flowangles {__version__}", argv=argv,
                   campaign=camp.path, campaign_name=camp.name) as rs:
        if not args.no_compute:
            from flowangles.pipeline import calibration_steps, run_steps

            flyby = args.flyby
            if flyby is None and (args.campaign_dir.parent / "flyby" / "site.toml").is_file():
                flyby = args.campaign_dir.parent / "flyby"
            status = run_steps(calibration_steps(args.campaign_dir, results, flyby),
                               only_missing=True, stop_on_error=False)
            for name, rc in status.items():
                if rc != 0:
                    print(f"flowangles report: step {name} failed (exit status {rc}); its "
                          f"section says so")
        inputs: dict = {}
        from flowangles.report import build_report  # here: other commands need not load it

        written = rs.finals(build_report(args.campaign_dir, results, rs.staging, args.flyby,
                                         command_line=shlex.join(argv), inputs=inputs))
        rs.add_inputs(inputs)
    print(f"wrote {written['pdf']}")
    print(f"wrote {written['html']}")
    return 0

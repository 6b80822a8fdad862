"""Static pressure position error from the tower flybys (paper Fig. 4-6).

Reads site.toml and the heights of flybys.csv (from --flybys, the --out folder or PHOTO_DIR;
when there is none, the photographs are processed first), averages the flight log over each
pass, and fits dp = c0 + c1 V + c2 V^2 for the noseboom (pst_nb) and the basic system (pst).
Writes position_error.json and the figures (PNG, SVG) into --out.

Example::

    flyby static sim/flyby --flight sim/campaign/flyby_log.csv --out results
"""

from __future__ import annotations

import argparse
from pathlib import Path

from flyby import __version__
from flyby.io.result_set import ResultSet, check_output_folder, check_result_file
from flyby.io.site import read_site
from flyby.static.plots import write_figures
from flyby.static.static_io import read_flight_log, static_from_files, write_static_outputs

NAME = "static"
HELP = "position error of the static sources from the flybys -> position_error.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("photo_dir", type=Path, metavar="PHOTO_DIR",
                   help="folder with site.toml, photos.csv and the photographs")
    p.add_argument("--flight", type=Path, required=True, metavar="FLIGHT.csv",
                   help="flight log covering the flybys (t, pst, pst_nb, ptot, oat)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: PHOTO_DIR)")
    p.add_argument("--flybys", type=Path, default=None, metavar="FLYBYS.csv",
                   help="heights per photo (default: flybys.csv in --out or PHOTO_DIR)")
    p.add_argument("--window", type=float, default=4.0,
                   help="length of the flight-log window per pass [s] (default 4)")
    p.add_argument("--method", choices=("mean", "interp"), default="mean",
                   help="average the log over the window (default) or interpolate")
    p.add_argument("--degree", type=int, default=2, help="polynomial degree in V (default 2)")
    p.add_argument("--level", type=float, default=0.95,
                   help="confidence level of the bands (default 0.95)")


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["flyby", "static", str(args.photo_dir), "--flight", str(args.flight)]
    for opt in ("out", "flybys"):
        if getattr(args, opt) is not None:
            argv += [f"--{opt}", str(getattr(args, opt))]
    return argv + ["--window", f"{args.window:g}", "--method", args.method, "--degree",
                   str(args.degree), "--level", f"{args.level:g}"]


def _flybys_file(args, out: Path) -> Path:
    if args.flybys is not None:
        if not args.flybys.is_file():
            raise FileNotFoundError(f"--flybys {args.flybys}: no such file")
        return args.flybys
    for cand in (out / "flybys.csv", args.photo_dir / "flybys.csv"):
        if cand.is_file():
            return cand
    from flyby.commands.process import process_into  # not evaluated yet

    print(f"flyby static: no flybys.csv yet: processing the photographs of {args.photo_dir}")
    return process_into(args.photo_dir, out, ["flyby", "process", str(args.photo_dir),
                                              "--out", str(out)]).flybys_csv


def run(args: argparse.Namespace) -> int:
    if not 0 < args.level < 1:
        raise ValueError(f"--level must be in (0, 1), got {args.level}")
    if args.window < 0:
        raise ValueError(f"--window must be >= 0 s, got {args.window}")
    out = args.out if args.out is not None else args.photo_dir
    site = read_site(args.photo_dir)
    flight = read_flight_log(args.flight)
    check_output_folder(out)
    flybys = _flybys_file(args, out)
    check_result_file(flybys, "process")
    with ResultSet(out, NAME, software=f"flyby {__version__}", argv=_argv(args),
                   campaign=site.path, campaign_name=args.photo_dir.name) as rs:
        rs.add_inputs({"site": site.path, "flybys": flybys, "flight": args.flight})
        cal = static_from_files(site, flybys, flight, window=args.window, method=args.method,
                                degree=args.degree, level=args.level)
        files = write_static_outputs(cal, rs.staging, extra={
            "site": str(site.path), "flybys": str(flybys), "flight": str(args.flight),
            "window_s": args.window, "method": args.method})
        files.update(write_figures(rs.staging, cal))
        written = rs.finals(files)
    used = len(cal.fit_points)
    print(f"flyby static: {used} of {len(cal.points)} passes used")
    for f in cal.flagged():
        scope = "" if f["left_out_of"] == "all" else f" (left out of the {f['left_out_of']} fit)"
        print(f"  {f['pass']}{scope}: {f['reason']}")
    for v in cal.verdicts.values():
        print("  " + v.text)
    print(f"wrote {written['json']}")
    return 0

"""Maneuver spans proposed from a long log: turns, straight legs, loiters, wind boxes and the
doublets, pulses and multisteps of the control inputs (of the rates without them), printed as
``[[maneuver]]`` entries with ``t_start``/``t_end`` to paste into ``campaign.toml``
(:mod:`flowangles.spans`). Read-only: writes nothing unless ``--out FILE``.

Examples::

    flowangles spans flight.ulg
    flowangles spans flight.bin --campaign uav/campaign.toml --out spans.toml
    flowangles spans flight.csv --what windbox,loiter,doublet
"""

from __future__ import annotations

import argparse
from pathlib import Path

NAME = "spans"
HELP = "propose maneuver time spans of a long log -> [[maneuver]] TOML entries"
EPILOG = """\
exit status:
  0  success (the entries printed, or written to --out FILE)
  2  bad input: the message names the file, channel or argument
  3  environment problem: --out FILE cannot be written"""
WHATS = ("turn", "loiter", "windbox", "straight", "pulse", "doublet", "multistep", "inputs")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("log", type=Path, metavar="LOG",
                   help="flight data: .ulg, .bin, .csv, .mat, .parquet")
    p.add_argument("--campaign", type=Path, default=None, metavar="DIR_OR_TOML",
                   help="campaign.toml (or its folder) whose [channels] map applies to the "
                        "log and whose folder the file name is made relative to; one not yet "
                        "written gives the folder only")
    p.add_argument("--what", type=_whats, default=None, metavar="W1,W2,...",
                   help=f"only these ({', '.join(WHATS)}; default all)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="write the entries to FILE (default: print them)")


def _whats(text: str) -> tuple[str, ...]:
    w = tuple(x.strip() for x in text.split(",") if x.strip())
    bad = [x for x in w if x not in WHATS]
    if bad or not w:
        raise argparse.ArgumentTypeError(f"expected some of {', '.join(WHATS)}, got {text!r}")
    return w


def run(args: argparse.Namespace) -> int:
    import os

    import numpy as np

    from flowangles.campaign import read_campaign
    from flowangles.spans import propose_spans, spans_toml
    from flyby.io.atomic import atomic_write_text
    from flyby.io.flightdata import read_flight_data

    cmap, folder = None, Path.cwd()
    if args.campaign is not None:
        toml = args.campaign / "campaign.toml" if args.campaign.is_dir() or \
            args.campaign.suffix != ".toml" else args.campaign
        if toml.is_file():
            camp = read_campaign(toml, check_files=False)
            cmap, folder = camp.channels, camp.path.parent
        else:                         # a campaign to be written: its folder names the file
            folder = toml.parent
    opt = ("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd", "gps_time", "gps_utc",
           "vtas", "vias", "pdyn", "pst", "oat", "h")
    fd = read_flight_data(args.log, cmap, allow_nan=opt, max_gap_factor=None)
    ch = dict(fd.channels)
    for c in ("de", "da", "dr"):     # control columns outside the contract's table
        x = fd.extra.get(c)
        if c not in ch and x is not None and x.dtype.kind == "f" and np.all(np.isfinite(x)):
            ch[c] = x
            print(f"# note: column {c!r} read in rad (map it in [channels] with its unit)")
    spans = propose_spans(ch)
    if args.what is not None:
        spans = [s for s in spans if s.what in args.what]
    try:
        rel = os.path.relpath(args.log.resolve(), folder.resolve())
    except ValueError:            # another drive
        rel = str(args.log.resolve())
    text = (f"# {len(spans)} spans proposed from {args.log} "
            f"({fd.t[0]:.3f} to {fd.t[-1]:.3f} s); keep those you flew\n\n"
            + spans_toml(spans, Path(rel).as_posix()))
    if args.out is None:
        print(text)
    else:
        print(f"wrote {atomic_write_text(args.out, text)} ({len(spans)} spans)")
    return 0

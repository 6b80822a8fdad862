"""Heights of the aircraft reference point from the tower photographs -> flybys.csv.

Reads site.toml and photos.csv in PHOTO_DIR and measures every photograph: marker lights,
camera orientation, aircraft, height above the runway (lateral offset of the flight path
from the apparent fuselage length, or from two cameras that photographed the same pass).
A photograph that gives no height gets a row with the reason in `status`. Before any
photograph is decoded, its size is read from its header: a photo over 110 Mpx, or one whose
size is not that of the camera photos.csv names (its image_size_px, or a principal point
near the photo's centre), is refused (exit 2), as are picks outside their photo. Manual picks
made with `flyby pick` (PHOTO_DIR/picks.json) take precedence over the automatic detection
for the photos they cover (method "manual").

Example::

    flyby process sim/flyby --out results --overlays
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

from flyby.photogrammetry.process import process_folder

NAME = "process"
HELP = "heights above the runway from the tower photographs -> flybys.csv"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("photo_dir", type=Path, metavar="PHOTO_DIR",
                   help="folder with site.toml, photos.csv and the photographs")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: PHOTO_DIR)")
    p.add_argument("--workers", type=int, default=2, help="processes to use (default 2)")
    p.add_argument("--overlays", action="store_true",
                   help="also write annotated photographs into DIR/overlays")
    p.add_argument("--pair-window", type=float, default=0.5, metavar="S",
                   help="photos of two cameras this close in time are one pass and give "
                        "the lateral position together [s] (default 0.5; 0: off)")
    p.add_argument("--centreline", action="store_true",
                   help="assume the flight path on the centreline for single photographs "
                        "(default: lateral offset from the apparent fuselage length)")
    p.add_argument("--light-sigma", type=float, default=1.6, metavar="PX",
                   help="size (Gaussian sigma) of a light's image [px] (default 1.6)")
    p.add_argument("--no-picks", action="store_true",
                   help="ignore the manual picks of PHOTO_DIR/picks.json")
    p.add_argument("--flight", type=Path, default=None, metavar="FLIGHT.csv",
                   help="flight log with h_rad: when the two cameras of a pass disagree, "
                        "keep the photo the radio altimeter confirms (default: flag both)")


def _progress(done: int, total: int) -> None:
    if not sys.stderr.isatty():
        return
    n = 30 * done // max(total, 1)
    print(f"\rflyby process: [{'#' * n}{' ' * (30 - n)}] {done}/{total}", end="",
          file=sys.stderr, flush=True)
    if done == total:
        print(file=sys.stderr)


def _argv(args: argparse.Namespace) -> list[str]:
    argv = ["flyby", "process", str(args.photo_dir)]
    if args.out is not None:
        argv += ["--out", str(args.out)]
    argv += ["--workers", str(args.workers), "--pair-window", f"{args.pair_window:g}",
             "--light-sigma", f"{args.light_sigma:g}"]
    argv += [f for f, on in (("--overlays", args.overlays), ("--centreline", args.centreline),
                             ("--no-picks", args.no_picks)) if on]
    if args.flight is not None:
        argv += ["--flight", str(args.flight)]
    return argv


def process_into(photo_dir: Path, out: Path, argv: list[str], *, overlays: bool = False,
                 **options):
    """:func:`flyby.photogrammetry.process.process_folder` written as one unit into `out` (a result
    set of the command ``process``: lock, staging folder, ``manifest_process.json``), with
    the annotated photographs (:func:`flyby.photogrammetry.overlay.write_overlays`) when
    `overlays`."""
    from flyby import __version__
    from flyby.io.photo_checks import check_photos
    from flyby.io.result_set import ResultSet
    from flyby.io.site import PHOTOS_FILE, SITE_FILE, read_photos, read_site
    from flyby.photogrammetry.overlay import write_overlays

    # the photos against their cameras, from their headers, before anything is decoded
    check_photos(photo_dir, read_site(photo_dir), read_photos(photo_dir))
    with ResultSet(out, NAME, software=f"flyby {__version__}", argv=argv,
                   campaign=photo_dir / SITE_FILE, campaign_name=photo_dir.name) as rs:
        res = process_folder(photo_dir, rs.staging, **options)
        if overlays:
            write_overlays(rs.staging, photo_dir, res.photo_measurements,
                           use_picks=options.get("use_picks", True))
        inputs = {"site": photo_dir / SITE_FILE, "photos": photo_dir / PHOTOS_FILE}
        if options.get("flight") is not None:
            inputs["flight"] = Path(options["flight"])
        if (photo_dir / "picks.json").is_file() and options.get("use_picks", True):
            inputs["picks"] = photo_dir / "picks.json"
        for rec in read_photos(photo_dir):
            path = rec.resolve(photo_dir)
            if path.is_file():
                inputs[f"photo:{rec.file}"] = path
        rs.add_inputs(inputs)
    return replace(res, flybys_csv=rs.final(res.flybys_csv),
                   details_json=rs.final(res.details_json))


def run(args: argparse.Namespace) -> int:
    out = args.out if args.out is not None else args.photo_dir
    res = process_into(args.photo_dir, out, _argv(args), workers=args.workers,
                       overlays=args.overlays, pair_window_s=args.pair_window,
                       centreline=args.centreline, light_sigma_px=args.light_sigma,
                       use_picks=not args.no_picks, flight=args.flight, progress=_progress)
    n_manual = sum(r.method == "manual" and r.status == "ok" for r in res.rows)
    manual = f" ({n_manual} from manual picks)" if n_manual else ""
    print(f"flyby process: {res.n_ok} of {len(res.rows)} photographs with a height{manual}")
    for r in res.rows:
        if r.status != "ok":
            print(f"  {r.file}: {r.status}")
    print(f"wrote {res.flybys_csv}")
    return 0

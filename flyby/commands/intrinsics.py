"""Camera intrinsics and lens distortion from checkerboard photographs -> a [[camera]] entry.

Photograph a flat checkerboard a dozen times with the tower camera (same zoom and focus as
for the flybys, full resolution), tilted up to 40 degrees and moved so that the corners
cover the whole frame, edges and corners included. PATTERN counts the inner corners
(a board of 10 x 7 squares is 9x6); SQUARE_MM is the side of one square, measured on the
printed board. Writes the [[camera]] entry for site.toml (focal length, principal point,
distortion, image size, with the accuracy in comments); add the surveyed position_m. The
file is written with manifest_intrinsics.json beside it (its SHA-256 and the photos'); the
output folder is checked before the calibration (exit 3).

Example::

    flyby intrinsics checker/ --pattern 9x6 --square-mm 40 --name east --out site_camera.toml
"""

from __future__ import annotations

import argparse
from pathlib import Path

from flyby.photogrammetry.intrinsics import parse_pattern
from flyby.photogrammetry.intrinsics_io import calibrate_folder, write_camera_toml

NAME = "intrinsics"
HELP = "camera intrinsics and distortion from checkerboard photos -> site_camera.toml"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("checker_dir", type=Path, metavar="CHECKER_DIR",
                   help="folder with the checkerboard photographs (JPEG, PNG, TIFF)")
    p.add_argument("--pattern", default="9x6", metavar="COLSxROWS",
                   help="inner corners of the board (default 9x6: 10 x 7 squares)")
    p.add_argument("--square-mm", type=float, required=True, metavar="MM",
                   help="side of a square of the printed board [mm]")
    p.add_argument("--name", default="camera", help="camera name in site.toml")
    p.add_argument("--out", type=Path, default=Path("site_camera.toml"), metavar="FILE",
                   help="file to write (a folder: FILE/site_camera.toml; "
                        "default ./site_camera.toml)")
    p.add_argument("--k3", action="store_true",
                   help="also estimate the 6th-order radial term k3 (wide-angle lenses)")
    p.add_argument("--no-tangential", action="store_true",
                   help="hold the tangential distortion p1, p2 at 0")


def _target(out: Path) -> Path:
    """The file to write: `out`, or ``site_camera.toml`` in it when it is a folder."""
    return out / "site_camera.toml" if out.is_dir() else out


def run(args: argparse.Namespace) -> int:
    from flyby import __version__
    from flyby.io.result_set import ResultSet, check_output_folder

    parse_pattern(args.pattern)
    if '"' in args.name or "\n" in args.name or not args.name:
        raise ValueError(f"--name must be a non-empty plain string, got {args.name!r}")
    target = _target(args.out)
    check_output_folder(target.parent)         # before the calibration, not after it
    res = calibrate_folder(args.checker_dir, args.pattern, args.square_mm, k3=args.k3,
                           tangential=not args.no_tangential)
    s, k = res.std, res.distortion
    print(f"flyby intrinsics: board {args.pattern} found in {len(res.files_used)} photographs"
          f" ({res.image_size_px[0]} x {res.image_size_px[1]} px)")
    for f, why in res.files_rejected:
        print(f"  {f}: {why}")
    print(f"  focal length   fx {res.fx:10.2f} +- {s['fx']:.2f} px   fy {res.fy:10.2f} +- "
          f"{s['fy']:.2f} px")
    print(f"  principal pt   cx {res.cx:10.2f} +- {s['cx']:.2f} px   cy {res.cy:10.2f} +- "
          f"{s['cy']:.2f} px")
    print("  distortion     " + "  ".join(f"{n} {v:.5g}" for n, v in
                                         zip(("k1", "k2", "p1", "p2", "k3"), k, strict=True)))
    print(f"  reprojection   RMS {res.rms_px:.3f} px (worst photo "
          f"{res.per_view_rms_px.max():.3f} px)")
    argv = ["flyby", NAME, str(args.checker_dir), "--pattern", args.pattern, "--square-mm",
            f"{args.square_mm:g}", "--name", args.name, "--out", str(args.out)]
    argv += [f for f, on in (("--k3", args.k3), ("--no-tangential", args.no_tangential)) if on]
    # one unit with its manifest; the cameras' files of earlier runs in the folder are kept
    with ResultSet(target.parent, NAME, software=f"flyby {__version__}", argv=argv,
                   replace_previous=False) as rs:
        rs.add_inputs({f"photo:{f}": args.checker_dir / f for f in res.files_used})
        path = rs.final(write_camera_toml(rs.staging / target.name, res, args.name,
                                          str(args.checker_dir)))
    print(f"wrote {path}")
    if not res.success:
        print(f"flyby intrinsics: {res.message}")
        return 1
    return 0

"""Pick the aircraft points and the lights by hand in the tower photographs -> picks.json.

Opens each photograph of PHOTO_DIR's photos.csv in a window with the automatic detections
drawn (hollow markers) and lets you place or drag the nose (n), tail (t), reference point
(r) and lights (l, then ] and [ to choose the light); u undoes, x deletes the pick under
the cursor, the arrow keys go to the next or previous photo, the wheel zooms, a zooms on
the aircraft, h shows the whole photo, q closes. Every change is saved at once in
PHOTO_DIR/picks.json (atomically: a crash leaves the previous save; a failed save is said in
the window's title and the picks are kept there); one picker at a time per folder (a second
is refused, exit 3); `flyby process` uses the picks in preference to the automatic
detection for the photos they cover (method "manual" in flybys.csv).

Needs a graphical display. On a machine without one, `--list` still shows what has been
picked.

Example::

    flyby pick sim/flyby --photo pass03_east.jpg --user jdoe
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

NAME = "pick"
HELP = "pick aircraft points and lights by hand in the tower photographs -> picks.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("photo_dir", type=Path, metavar="PHOTO_DIR",
                   help="folder with site.toml, photos.csv and the photographs")
    p.add_argument("--photo", default=None, metavar="FILE",
                   help="start with this photograph (its name in photos.csv)")
    p.add_argument("--user", default=None, metavar="NAME",
                   help="recorded as picked_by (default: your login name)")
    p.add_argument("--no-auto", action="store_true",
                   help="do not prefill with the automatic detections (faster on big photos)")
    p.add_argument("--light-sigma", type=float, default=1.6, metavar="PX",
                   help="size (Gaussian sigma) of a light's image for the automatic "
                        "detection [px] (default 1.6)")
    p.add_argument("--list", action="store_true",
                   help="only list the picks of the folder (works without a display)")


def _summary(photo_dir: Path, records, picks) -> None:
    print(f"{photo_dir / 'picks.json'}: picks for {len(picks)} of {len(records)} photographs")
    for r in records:
        p = picks.get(r.file)
        if p is None:
            continue
        pts = [k for k in ("nose", "tail", "reference") if p.point(k) is not None]
        if p.lights:
            pts.append(f"{len(p.lights)} lights")
        who = f" by {p.picked_by}" if p.picked_by else ""
        when = f" at {p.picked_at}" if p.picked_at else ""
        print(f"  {r.file}: {', '.join(pts)}{who}{when}")


def run(args: argparse.Namespace) -> int:
    from flyby.gui.picker import HEADLESS_MESSAGE, gui_backend
    from flyby.io.photo_checks import check_photos
    from flyby.io.picks import read_picks
    from flyby.io.site import read_photos, read_site
    if not args.light_sigma > 0:
        raise ValueError(f"--light-sigma must be > 0 px, got {args.light_sigma}")
    site = read_site(args.photo_dir)
    records = read_photos(args.photo_dir, site)
    check_photos(args.photo_dir, site, records)
    picks = read_picks(args.photo_dir, light_names=site.light_names,
                       photo_files=[r.file for r in records])
    if args.photo is not None and args.photo not in {r.file for r in records}:
        raise ValueError(f"--photo {args.photo!r} is not listed in "
                         f"{args.photo_dir / 'photos.csv'}")
    if args.list:
        _summary(args.photo_dir, records, picks)
        return 0
    backend = gui_backend()
    if backend is None:
        import matplotlib
        name = str(matplotlib.get_backend()).lower()
        if os.environ.get("MPLBACKEND"):
            why = ", set by MPLBACKEND"
        elif not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            why = ": neither DISPLAY nor WAYLAND_DISPLAY is set"
        else:
            why = ""
        msg = HEADLESS_MESSAGE.format(backend=name, why=why, folder=args.photo_dir)
        print(f"flyby pick: error: {msg}", file=sys.stderr)
        return 2
    import matplotlib.pyplot as plt

    from flyby.gui.picker import PointPicker
    from flyby.io.result_set import exclusive

    # one picker per folder: a second one would overwrite the picks the first saves
    with exclusive(args.photo_dir, NAME):
        for stale in args.photo_dir.glob(".picks.json.*.tmp"):   # of a picker killed saving
            stale.unlink(missing_ok=True)
        fig = plt.figure(figsize=(13, 8.5))
        picker = PointPicker(args.photo_dir, figure=fig, photo=args.photo, user=args.user,
                             auto=not args.no_auto, light_sigma_px=args.light_sigma)
        print(f"flyby pick: {len(records)} photographs, backend {backend}; picks are saved in "
              f"{picker.picks_file} after every change")
        plt.show()
    n = len(picker.picks)
    print(f"flyby pick: {n} photograph{'s' if n != 1 else ''} with picks in {picker.picks_file}")
    return 0

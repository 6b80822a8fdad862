"""The photographs of a flyby folder against their cameras, before any is decoded.

``photos.csv`` names, for each photograph, the camera that took it; a wrong name (two
cameras swapped, a photo of another camera copied in) would be measured with the wrong
intrinsics and position and give a wrong height quietly. The headers of the photos
(:mod:`flyby.io.image_header`) give their sizes, which must be the named camera's:

* its ``image_size_px`` when ``site.toml`` declares it (``flyby intrinsics`` writes it);
* otherwise its principal point must lie in the photo, within a quarter of the photo's
  width and height of its centre (the optical axis of a tower camera is near the centre of
  its sensor; a principal point far off it is another camera's).

And no photo may hold more than :data:`flyby.io.image_header.MAX_IMAGE_PIXELS`. A photo whose
header cannot be read is left to ``flyby process`` (a row with status "unreadable image").
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from flyby.io.image_header import check_image
from flyby.io.site import PHOTOS_FILE, PhotoRecord, Site

__all__ = ["CENTRE_TOLERANCE", "check_photos"]

CENTRE_TOLERANCE = 0.25
"""How far the principal point may lie from the photo's centre, as a fraction of the
photo's width (for cx) and height (for cy), when the camera declares no image size."""


def _fits(cam, w: int, h: int) -> str | None:
    """Why a photo of w x h px cannot be camera `cam`'s (None: it can)."""
    if cam.image_size_px is not None:
        if tuple(cam.image_size_px) != (w, h):
            cw, ch = cam.image_size_px
            return f"camera {cam.name!r} takes photos of {cw} x {ch} px"
        return None
    if not (0 <= cam.cx <= w and 0 <= cam.cy <= h) or \
            abs(cam.cx - w / 2) > CENTRE_TOLERANCE * w or \
            abs(cam.cy - h / 2) > CENTRE_TOLERANCE * h:
        return (f"the principal point [{cam.cx:g}, {cam.cy:g}] px of camera {cam.name!r} is "
                f"not near its centre [{w / 2:g}, {h / 2:g}]")
    return None


def check_photos(photo_dir: str | os.PathLike, site: Site, records: Sequence[PhotoRecord]
                 ) -> dict[str, tuple[int, int]]:
    """Check each photograph of `records` that exists against the camera it names.

    Returns
    -------
    dict of str to (int, int)
        ``(width, height)`` [px] of each photo whose header could be read, by file.

    Raises
    ------
    ValueError
        Naming ``photos.csv``, the photo and the camera: a photo larger than
        :data:`~flyby.io.image_header.MAX_IMAGE_PIXELS`, or one whose size is not the named
        camera's (with the camera whose size it has, when there is one).
    """
    folder = Path(photo_dir)
    listing = folder / PHOTOS_FILE
    cams = {c.name: c for c in site.cameras}
    sizes: dict[str, tuple[int, int]] = {}
    for rec in records:
        path = rec.resolve(folder)
        if not path.is_file():
            continue
        try:
            wh = check_image(path)
        except OSError:
            continue                        # unreadable: flyby process says so per photo
        if wh is None:
            continue
        sizes[rec.file] = wh
        cam = cams.get(rec.camera)
        if cam is None:
            continue                        # an unknown camera: flyby process says so
        why = _fits(cam, *wh)
        if why is None:
            continue
        others = [c.name for c in site.cameras if c.name != cam.name and _fits(c, *wh) is None]
        hint = (f"; it could be camera {others[0]!r}'s" if len(others) == 1 else
                f"; it could be one of cameras {', '.join(map(repr, others))}" if others else "")
        raise ValueError(f"{listing}: photo {rec.file!r} ({wh[0]} x {wh[1]} px) is listed "
                         f"as camera {rec.camera!r}'s, but {why}{hint}; is the camera name "
                         "in photos.csv right?")
    return sizes

"""Camera intrinsics from a folder of checkerboard photographs, and their ``site.toml`` entry.

:func:`calibrate_folder` reads the photographs (each one's size from its header first:
bounded), finds the board in each and calibrates (:mod:`flyby.photogrammetry.intrinsics`);
:func:`camera_toml` / :func:`write_camera_toml` give the ``[[camera]]`` entry of ``site.toml``
(to which the surveyed ``position_m`` is added), the accuracy in comments.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2

from flyby.io.atomic import atomic_write_text
from flyby.io.image_header import check_image
from flyby.photogrammetry.intrinsics import (
    IntrinsicsResult,
    calibrate_from_corners,
    find_corners,
    parse_pattern,
)

__all__ = ["IMAGE_SUFFIXES", "calibrate_folder", "camera_toml", "write_camera_toml"]

IMAGE_SUFFIXES = (".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp")


def calibrate_folder(folder: str | os.PathLike, pattern, square_mm: float, *,
                     k3: bool = False, tangential: bool = True) -> IntrinsicsResult:
    """Calibrate from every photo (JPEG, PNG, TIFF, BMP) of `folder`.

    Photos where the board is not found are listed in ``files_rejected``; photos of another
    size than the first are an error, as are fewer than 3 photos with the board.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"checkerboard folder {folder} does not exist")
    if not square_mm > 0:
        raise ValueError(f"square size must be > 0 mm, got {square_mm!r}")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise ValueError(f"{folder}: no photographs ({', '.join(IMAGE_SUFFIXES)})")
    sets, used, rejected, size = [], [], [], None
    for p in files:
        check_image(p, "checkerboard photograph")     # its size from its header: bounded
        img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
        if img is None:
            rejected.append((p.name, "unreadable image"))
            continue
        wh = (img.shape[1], img.shape[0])
        if size is None:
            size = wh
        elif wh != size:
            raise ValueError(f"{p}: is {wh[0]}x{wh[1]} px, the first photo {size[0]}x{size[1]}:"
                             f" calibrate each image size (and zoom) separately")
        c = find_corners(img, pattern)
        if c is None:
            rejected.append((p.name, f"no {'x'.join(map(str, parse_pattern(pattern)))} "
                                     f"checkerboard found"))
            continue
        sets.append(c)
        used.append(p.name)
    if len(sets) < 3:
        why = "; ".join(f"{f}: {r}" for f, r in rejected)
        raise ValueError(f"{folder}: the checkerboard was found in {len(sets)} photo(s), at "
                         f"least 3 are needed ({why})")
    return calibrate_from_corners(sets, pattern, square_mm / 1000.0, size, k3=k3,
                                  tangential=tangential, files=used, rejected=rejected)


def camera_toml(result: IntrinsicsResult, name: str = "camera", source: str = "") -> str:
    """The ``[[camera]]`` entry of ``site.toml`` for `result` (without ``position_m``, which
    comes from the survey), with the accuracy in comments."""
    s = result.std
    k = result.distortion
    lines = [f"# Intrinsics of camera {name!r} from {len(result.files_used)} checkerboard "
             f"photographs{' in ' + source if source else ''}",
             f"# RMS reprojection error {result.rms_px:.3f} px; standard deviations: "
             f"fx {s['fx']:.2f} px, fy {s['fy']:.2f} px, cx {s['cx']:.2f} px, cy {s['cy']:.2f} px, "
             f"k1 {s['k1']:.2g}, k2 {s['k2']:.2g}",
             "# Paste into site.toml and add the surveyed position_m = [x, y, z] (runway frame)",
             "# and a first guess orientation_deg = [yaw, pitch, roll].",
             "[[camera]]",
             f"name = \"{name}\"",
             f"focal_px = [{result.fx:.3f}, {result.fy:.3f}]",
             f"principal_px = [{result.cx:.3f}, {result.cy:.3f}]",
             "distortion = [" + ", ".join(f"{v:.6g}" for v in k) + "]",
             f"image_size_px = [{result.image_size_px[0]}, {result.image_size_px[1]}]"]
    return "\n".join(lines) + "\n"


def write_camera_toml(path: str | os.PathLike, result: IntrinsicsResult, name: str = "camera",
                      source: str = "") -> Path:
    """Write :func:`camera_toml` to `path` (a file, or ``site_camera.toml`` in a folder)."""
    p = Path(path)
    if p.is_dir():
        p = p / "site_camera.toml"
    if '"' in name or "\n" in name or not name:
        raise ValueError(f"camera name must be a non-empty plain string, got {name!r}")
    return atomic_write_text(p, camera_toml(result, name, source))

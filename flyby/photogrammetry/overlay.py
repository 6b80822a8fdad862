"""Annotated copies of the tower photographs: what ``flyby process`` found in each.

Drawn on the image array (RGB uint8) with OpenCV, sub-pixel exact: the surveyed lights
reprojected with the refined orientation (green circles), manual light picks (orange
crosses), the fuselage axis through the nose (red) and the tail (blue), the reference point
(magenta), and the result in words. When the aircraft is small in the frame, a magnified
inset of it (top right) shows the points at a scale where sub-pixel placement can be judged.
:func:`write_overlays` writes them (``overlays/<photo>_overlay.jpg``) for ``flyby process
--overlays``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import cv2
import numpy as np

__all__ = ["draw_overlay", "write_overlays", "OVERLAY_JPEG_QUALITY"]

#: JPEG quality of the overlay files.
OVERLAY_JPEG_QUALITY = 88

_GREEN, _ORANGE, _RED = (60, 230, 60), (255, 150, 0), (255, 40, 40)
_BLUE, _MAGENTA, _WHITE, _BLACK = (40, 120, 255), (255, 0, 255), (255, 255, 255), (0, 0, 0)
_SHIFT = 4


def _pt(uv, origin=(0.0, 0.0), k: float = 1.0):
    return tuple(int(round((c - o) * k * 16 + (k - 1) * 8)) for c, o in zip(uv, origin,
                                                                        strict=True))


def _finite(uv) -> bool:
    return uv is not None and bool(np.all(np.isfinite(uv)))


def _marks(img, m, lights_m, picks, origin=(0.0, 0.0), k=1.0, lw=1) -> None:
    """Draw the markers onto `img`, whose pixel (0, 0) is `origin` magnified `k` times."""
    r = max(5, int(6 * lw))
    if m.camera is not None:
        for uv in m.camera.project(np.asarray(lights_m, float)):
            if np.all(np.isfinite(uv)) and m.camera.in_image(uv):
                cv2.circle(img, _pt(uv, origin, k), r * 16, _GREEN, lw, cv2.LINE_AA, _SHIFT)
    if picks is not None:
        for uv in picks.lights.values():
            cv2.drawMarker(img, tuple(int(round(c / 16)) for c in _pt(uv, origin, k)),
                           _ORANGE, cv2.MARKER_TILTED_CROSS, 2 * r, lw, cv2.LINE_AA)
    d = m.detection
    if d is None or not d.found:
        return
    nose, tail, ref = d.nose_px, d.tail_px, d.reference_px
    manual = set(m.manual)
    if _finite(nose) and _finite(tail):
        ext = 0.08 * (nose - tail)
        cv2.line(img, _pt(tail - ext, origin, k), _pt(nose + ext, origin, k), _MAGENTA,
                 lw, cv2.LINE_AA, _SHIFT)
    for kind, uv, colour in (("nose", nose, _RED), ("tail", tail, _BLUE),
                             ("reference", ref, _MAGENTA)):
        if not _finite(uv):
            continue
        c = _ORANGE if kind in manual else colour
        p = _pt(uv, origin, k)
        cv2.circle(img, p, r * 16, c, lw, cv2.LINE_AA, _SHIFT)
        q = tuple(int(round(v / 16)) for v in p)
        cv2.drawMarker(img, q, c, cv2.MARKER_CROSS, r, lw, cv2.LINE_AA)


def _text(img, lines, x, y, scale) -> None:
    for i, line in enumerate(lines):
        yy = int(y + i * 34 * scale)
        cv2.putText(img, line, (x, yy), cv2.FONT_HERSHEY_SIMPLEX, 0.8 * scale, _BLACK,
                    int(4 * scale), cv2.LINE_AA)
        cv2.putText(img, line, (x, yy), cv2.FONT_HERSHEY_SIMPLEX, 0.8 * scale, _WHITE,
                    max(1, int(2 * scale)), cv2.LINE_AA)


def draw_overlay(image, m, lights_m, picks=None, *, inset: bool = True) -> np.ndarray:
    """Copy of `image` with what the measurement `m` found drawn on it.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8, RGB
    m : flyby.photogrammetry.photo_measure.PhotoMeasurement
    lights_m : array_like (N, 3)   the surveyed lights [m].
    picks : flyby.photogrammetry.pick_points.PhotoPicks, optional   manual light picks are
        drawn too.
    inset : bool   add a magnified view of the aircraft when it is small in the frame.

    Returns
    -------
    ndarray (H, W, 3) uint8, RGB
    """
    img = np.ascontiguousarray(np.asarray(image, np.uint8).copy())
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image must be (H, W, 3) RGB, got shape {img.shape}")
    h, w = img.shape[:2]
    scale = max(1.0, w / 1400.0)
    lw = max(1, int(round(scale)))
    _marks(img, m, lights_m, picks, lw=lw)
    if m.height is None:
        lines = [m.status]
    else:
        hr = m.height
        lines = [f"h = {hr.height_m:.2f} +- {hr.height_std_m:.2f} m, y = {hr.position_m[1]:.1f} m "
                 f"({m.lateral_source}, {m.method})"]
    if m.pose is not None:
        lines.append(f"{m.lights_used} lights, reprojection {m.pose.reprojection_rms_px:.2f} px")
    _text(img, lines, int(10 * scale), int(30 * scale), scale)
    d = m.detection
    if inset and d is not None and d.found and _finite(d.reference_px):
        pts = np.array([p for p in (d.nose_px, d.tail_px, d.reference_px) if _finite(p)])
        half = max(0.55 * np.ptp(pts, axis=0).max(), 20.0)
        k = (0.4 * w) / (2 * half)
        if k >= 2.0:
            c = pts.mean(axis=0)
            u0, v0 = int(np.floor(c[0] - half)), int(np.floor(c[1] - 0.5 * half))
            u1, v1 = u0 + int(2 * half), v0 + int(half)
            if u0 >= 0 and v0 >= 0 and u1 <= w and v1 <= h:
                crop = cv2.resize(image[v0:v1, u0:u1], None, fx=k, fy=k,
                                  interpolation=cv2.INTER_CUBIC)
                crop = np.ascontiguousarray(crop)
                _marks(crop, m, lights_m, picks, origin=(u0, v0), k=k, lw=lw)
                ch, cw = crop.shape[:2]
                y0, x0 = int(10 * scale), w - cw - int(10 * scale)
                if y0 + ch <= h and x0 >= 0:
                    img[y0:y0 + ch, x0:x0 + cw] = crop
                    cv2.rectangle(img, (x0 - 1, y0 - 1), (x0 + cw, y0 + ch), _WHITE, lw)
                    _text(img, [f"x{k:.0f}"], x0 + int(6 * scale), y0 + ch - int(10 * scale),
                          scale)
    return img


def write_overlays(out_dir: str | os.PathLike, photo_dir: str | os.PathLike,
                   measurements: Sequence, *, use_picks: bool = True) -> tuple[Path, ...]:
    """Write the annotated copy of every photograph of `photo_dir` that could be read.

    Parameters
    ----------
    out_dir : path-like   the overlays go into ``out_dir/overlays/<photo>_overlay.jpg``.
    photo_dir : path-like   the folder :func:`flyby.photogrammetry.process.process_folder`
        measured (``site.toml``, ``photos.csv``, the photographs, ``picks.json``).
    measurements : sequence of PhotoMeasurement   one per row of ``photos.csv``, in its order
        (:attr:`flyby.photogrammetry.process.ProcessResult.photo_measurements`: what each
        photograph gave alone).
    use_picks : bool   draw the manual light picks of ``picks.json`` (as the measurement
        used them).

    Returns
    -------
    tuple of Path   the files written (none for a photo that is missing, unreadable or of a
    camera the site file does not have).
    """
    from flyby.io.atomic import atomic_write_bytes
    from flyby.io.picks import read_picks
    from flyby.io.result_set import safe_name
    from flyby.io.site import read_photos, read_site
    from flyby.photogrammetry.process import read_image

    photo_dir, out = Path(photo_dir), Path(out_dir)
    site, records = read_site(photo_dir), read_photos(photo_dir)
    if len(measurements) != len(records):
        raise ValueError(f"{len(measurements)} measurements for the {len(records)} photos of "
                         f"{photo_dir / 'photos.csv'}")
    picks = read_picks(photo_dir, light_names=site.light_names,
                       photo_files=[r.file for r in records]) if use_picks else {}
    written = []
    for rec, m in zip(records, measurements, strict=True):
        if rec.camera not in site.camera_names:
            continue
        image = read_image(rec.resolve(photo_dir))
        if image is None:
            continue
        pp = picks.get(rec.file)
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(
            draw_overlay(image, m, site.light_positions, pp), cv2.COLOR_RGB2BGR),
            [cv2.IMWRITE_JPEG_QUALITY, OVERLAY_JPEG_QUALITY])
        if ok:       # a photo's name is data: a plain file name
            name = safe_name(Path(rec.file).stem) + "_overlay.jpg"
            written.append(atomic_write_bytes(out / "overlays" / name, buf.tobytes()))
    return tuple(written)

"""Tower-flyby photographs to heights above the runway: ``flybys.csv`` (issue 4).

Per photograph (:func:`measure_photo`): marker lights -> camera orientation (known centre) ->
aircraft silhouette, fuselage tips and reference point -> height, the lateral offset of the
flight path from the apparent fuselage length (:func:`flyby.height.height_from_length`).
Then, for photographs of the same pass taken by two cameras (different cameras within
`pair_window_s`), the lateral position from both (:func:`flyby.height.triangulate` in the
cross-runway plane, which does not care about the time between the exposures) replaces the
length-based one, and each photograph's height is its own ray at that lateral position.

Every photograph gets a row; a photograph that gives no height gets a ``status`` saying why
(missing file, unreadable image, camera not in the site file, too few lights, no aircraft,
...) and empty numbers: nothing crashes, nothing is invented. Besides ``flybys.csv`` the
folder gets ``flybys_details.json`` (pose, image points, lateral-position source per photo)
and, on request, annotated overlays in ``overlays/``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path

import cv2
import numpy as np

from flyby.aircraft_detect import AircraftDetection, detect_aircraft
from flyby.atomic import atomic_write_bytes, write_json
from flyby.camera import CameraModel, look_at_orientation
from flyby.flybys_file import FlybyRow, write_flybys_csv
from flyby.height import HeightResult, height_from_length, height_from_plane, triangulate
from flyby.lights import detect_spots, match_lights
from flyby.pose import PoseResult
from flyby.site import PhotoRecord, read_photos, read_site

__all__ = ["PhotoMeasurement", "ProcessResult", "measure_photo", "process_folder",
           "draw_overlay", "read_image"]


@dataclass(frozen=True)
class PhotoMeasurement:
    """What one photograph gave.

    Attributes
    ----------
    status : str   ``ok`` or why there is no height.
    camera : CameraModel or None   with the refined orientation.
    pose : PoseResult or None
    lights_used : int
    detection : AircraftDetection or None
    height : HeightResult or None
    lateral_source : str   ``length``, ``centreline`` or ``two cameras``.
    """

    status: str
    camera: CameraModel | None = None
    pose: PoseResult | None = None
    lights_used: int = 0
    detection: AircraftDetection | None = None
    height: HeightResult | None = None
    lateral_source: str = ""


@dataclass(frozen=True)
class ProcessResult:
    """Rows written, and where."""

    rows: tuple[FlybyRow, ...]
    measurements: tuple[PhotoMeasurement, ...]
    flybys_csv: Path
    details_json: Path

    @property
    def n_ok(self) -> int:
        return sum(r.status == "ok" for r in self.rows)


def read_image(path: str | os.PathLike) -> np.ndarray | None:
    """RGB uint8 image of a PNG/JPEG file, or None if it cannot be read."""
    data = np.fromfile(str(path), dtype=np.uint8) if Path(path).is_file() else None
    if data is None or data.size == 0:
        return None
    img = cv2.imdecode(data, cv2.IMREAD_COLOR)
    return None if img is None else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def _camera_for(site_cam, size_wh) -> tuple[CameraModel, float]:
    """CameraModel of a site camera for an image of `size_wh`, and the search width [deg]."""
    if site_cam.orientation_deg is None:            # no first guess: look at the runway
        ori = look_at_orientation(site_cam.position_m, [0.0, 0.0, 0.0]) * [1.0, 0.0, 0.0]
        max_rot = 25.0
    else:
        ori, max_rot = np.radians(np.asarray(site_cam.orientation_deg, float)), 8.0
    cam = CameraModel(site_cam.position_m, ori, site_cam.fx, site_cam.fy, site_cam.cx,
                      site_cam.cy, site_cam.distortion, tuple(size_wh), site_cam.name)
    return cam, max_rot


def measure_photo(image, camera, lights_m, *, fuselage_length_m: float,
                  fuselage_diameter_m: float, reference_station_m: float,
                  light_sigma_px: float = 1.6, centreline: bool = False) -> PhotoMeasurement:
    """Lights -> orientation -> aircraft -> height, for one RGB photograph.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8, RGB
    camera : site camera (duck-typed: name, position_m, fx, fy, cx, cy, distortion,
        orientation_deg or None, image_size_px or None)
    lights_m : array_like (N, 3)   surveyed lights [m].
    fuselage_length_m, fuselage_diameter_m, reference_station_m : float [m]
    light_sigma_px : float   PSF standard deviation of the lights [px].
    centreline : bool   assume the flight path on the centreline (y = 0) instead of
        estimating the lateral offset from the fuselage length.
    """
    h, w = image.shape[:2]
    size = getattr(camera, "image_size_px", None)
    if size is not None and tuple(size) != (w, h):
        return PhotoMeasurement(f"image is {w}x{h} px, the site says {size[0]}x{size[1]}")
    cam0, max_rot = _camera_for(camera, (w, h))
    match = match_lights(detect_spots(image, sigma_px=light_sigma_px), lights_m, cam0,
                         max_rotation_deg=max_rot)
    if not match.success:
        return PhotoMeasurement(match.message, lights_used=len(match.light_index))
    cam = match.pose.camera(cam0)
    common = dict(camera=cam, pose=match.pose, lights_used=len(match.light_index))
    det = detect_aircraft(image, fuselage_length_m=fuselage_length_m,
                          fuselage_diameter_m=fuselage_diameter_m,
                          reference_station_m=reference_station_m, camera=cam)
    if not det.found:
        return PhotoMeasurement(det.message, **common)
    det = replace(det, mask=np.zeros((0, 0), bool))
    try:
        if centreline:
            hr = height_from_plane(cam, det.reference_px, pixel_cov=det.reference_cov_px2,
                                   orientation_cov=match.pose.covariance)
            src = "centreline"
        else:
            hr = height_from_length(cam, det.nose_px, det.tail_px,
                                    fuselage_length_m=fuselage_length_m,
                                    reference_station_m=reference_station_m,
                                    nose_cov=det.nose_cov_px2, tail_cov=det.tail_cov_px2,
                                    orientation_cov=match.pose.covariance)
            src = "length"
    except ValueError as exc:
        return PhotoMeasurement(f"no height: {exc}", detection=det, **common)
    return PhotoMeasurement("ok", detection=det, height=hr, lateral_source=src, **common)


def _task(args):
    path, site_cam, lights, dims, opts, overlay_path = args
    image = read_image(path)
    if image is None:
        return PhotoMeasurement("unreadable image")
    m = measure_photo(image, site_cam, lights, **dims, **opts)
    if overlay_path is not None:
        ok, buf = cv2.imencode(".jpg", cv2.cvtColor(draw_overlay(image, m, lights),
                                                    cv2.COLOR_RGB2BGR),
                               [cv2.IMWRITE_JPEG_QUALITY, 88])
        if ok:
            atomic_write_bytes(overlay_path, buf.tobytes())
    return m


def _pair(records: list[PhotoRecord], meas: list[PhotoMeasurement], window_s: float):
    """Replace the lateral position by the two-camera one where a pass has two cameras."""
    out = list(meas)
    ok = [i for i, m in enumerate(meas) if m.status == "ok"]
    for i in ok:
        partners = [j for j in ok if records[j].camera != records[i].camera
                    and abs(records[j].time - records[i].time) <= window_s]
        if not partners:
            continue
        j = min(partners, key=lambda k: abs(records[k].time - records[i].time))
        a, b = meas[i], meas[j]
        try:
            tri = triangulate([a.camera, b.camera],
                              [a.detection.reference_px, b.detection.reference_px],
                              pixel_covs=[a.detection.reference_cov_px2,
                                          b.detection.reference_cov_px2],
                              orientation_covs=[a.pose.covariance, b.pose.covariance],
                              cross_plane=True)
            hr = height_from_plane(a.camera, a.detection.reference_px, y_plane_m=tri.y_plane_m,
                                   y_plane_std_m=tri.y_plane_std_m,
                                   pixel_cov=a.detection.reference_cov_px2,
                                   orientation_cov=a.pose.covariance)
        except ValueError:
            continue                                  # cameras that cannot triangulate
        out[i] = replace(a, height=hr, lateral_source="two cameras")
    return out


def _row(rec: PhotoRecord, m: PhotoMeasurement) -> FlybyRow:
    rms = m.pose.reprojection_rms_px if m.pose is not None else math.nan
    if m.status != "ok" or m.height is None:
        return FlybyRow(rec.file, rec.camera, rec.time, lights_used=m.lights_used,
                        reprojection_px=rms, status=m.status)
    hr = m.height
    return FlybyRow(rec.file, rec.camera, rec.time, height_m=hr.height_m,
                    height_std_m=hr.height_std_m, x_m=float(hr.position_m[0]),
                    y_m=float(hr.position_m[1]), method="auto", lights_used=m.lights_used,
                    reprojection_px=rms, status="ok")


def _details(rec: PhotoRecord, m: PhotoMeasurement) -> dict:
    d: dict = {"file": rec.file, "camera": rec.camera, "time": rec.time, "status": m.status,
               "lights_used": m.lights_used}
    if m.pose is not None:
        d["orientation_deg"] = m.pose.orientation_deg
        d["orientation_std_deg"] = np.degrees(m.pose.std_rad)
        d["reprojection_px"] = m.pose.reprojection_rms_px
    if m.detection is not None:
        d.update(nose_px=m.detection.nose_px, tail_px=m.detection.tail_px,
                 reference_px=m.detection.reference_px, length_px=m.detection.length_px)
    if m.height is not None:
        d.update(position_m=m.height.position_m, height_std_m=m.height.height_std_m,
                 y_std_m=m.height.y_plane_std_m, lateral_source=m.lateral_source,
                 pitch_deg=math.degrees(m.height.pitch_rad)
                 if math.isfinite(m.height.pitch_rad) else None)
    return d


def process_folder(photo_dir: str | os.PathLike, out_dir: str | os.PathLike | None = None, *,
                   workers: int = 2, overlays: bool = False, pair_window_s: float = 0.5,
                   centreline: bool = False, light_sigma_px: float = 1.6,
                   progress: Callable[[int, int], None] | None = None) -> ProcessResult:
    """Measure every photograph of ``photos.csv`` and write ``flybys.csv`` into `out_dir`.

    Parameters
    ----------
    photo_dir : path-like   folder with ``site.toml``, ``photos.csv`` and the photographs.
    out_dir : path-like, optional   default `photo_dir`.
    workers : int   processes (the photographs are independent).
    overlays : bool   also write annotated JPEGs into ``out_dir/overlays``.
    pair_window_s : float   photos of two cameras this close in time are one pass [s];
        0 disables the two-camera lateral position.
    centreline : bool   assume y = 0 for single photographs.
    light_sigma_px : float   PSF standard deviation of the lights [px].
    progress : callable(done, total), optional
    """
    photo_dir = Path(photo_dir)
    out = Path(out_dir) if out_dir is not None else photo_dir
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if pair_window_s < 0:
        raise ValueError(f"pair_window_s must be >= 0 s, got {pair_window_s}")
    if not light_sigma_px > 0:
        raise ValueError(f"light_sigma_px must be > 0, got {light_sigma_px}")
    site = read_site(photo_dir)
    records = read_photos(photo_dir)
    lights = site.light_positions
    dims = dict(fuselage_length_m=site.fuselage_length_m,
                fuselage_diameter_m=site.fuselage_diameter_m,
                reference_station_m=site.reference_station_m)
    opts = dict(light_sigma_px=light_sigma_px, centreline=centreline)
    meas: list[PhotoMeasurement | None] = [None] * len(records)
    tasks, index = [], []
    for k, rec in enumerate(records):
        path = rec.resolve(photo_dir)
        if rec.camera not in site.camera_names:
            meas[k] = PhotoMeasurement(f"camera {rec.camera!r} is not in the site file")
        elif not path.is_file():
            meas[k] = PhotoMeasurement("missing file")
        else:
            ov = out / "overlays" / (Path(rec.file).stem + "_overlay.jpg") if overlays else None
            tasks.append((path, site.camera(rec.camera), lights, dims, opts, ov))
            index.append(k)
    done = len(records) - len(tasks)
    if progress is not None:
        progress(done, len(records))
    if workers > 1 and len(tasks) > 1:
        with ProcessPoolExecutor(max_workers=min(workers, len(tasks))) as pool:
            for k, m in zip(index, pool.map(_task, tasks), strict=True):
                meas[k] = m
                done += 1
                if progress is not None:
                    progress(done, len(records))
    else:
        for k, t in zip(index, tasks, strict=True):
            meas[k] = _task(t)
            done += 1
            if progress is not None:
                progress(done, len(records))
    final = _pair(records, meas, pair_window_s) if pair_window_s > 0 else meas
    rows = tuple(_row(r, m) for r, m in zip(records, final, strict=True))
    csv_path = write_flybys_csv(out / "flybys.csv", list(rows))
    details = write_json(out / "flybys_details.json",
                         {"photos": [_details(r, m) for r, m in zip(records, final,
                                                                    strict=True)]})
    return ProcessResult(rows, tuple(final), csv_path, details)


def draw_overlay(image, m: PhotoMeasurement, lights_m) -> np.ndarray:
    """Copy of `image` with the matched lights (green: reprojected), the aircraft tips and
    reference point (magenta) and the status written on it."""
    img = np.ascontiguousarray(image.copy())
    scale = max(1, img.shape[1] // 1400)
    if m.camera is not None:
        for uv in m.camera.project(np.asarray(lights_m, float)):
            if np.all(np.isfinite(uv)) and m.camera.in_image(uv):
                cv2.circle(img, (int(uv[0]), int(uv[1])), 6 * scale, (0, 255, 0), scale)
    d = m.detection
    if d is not None and d.found:
        pts = [tuple(int(round(c)) for c in p) for p in (d.nose_px, d.tail_px, d.reference_px)]
        cv2.line(img, pts[0], pts[1], (255, 0, 255), scale)
        for p in pts:
            cv2.drawMarker(img, p, (255, 0, 255), cv2.MARKER_CROSS, 14 * scale, scale)
    text = m.status if m.height is None else \
        f"h = {m.height.height_m:.2f} +- {m.height.height_std_m:.2f} m ({m.lateral_source})"
    cv2.putText(img, text, (10 * scale, 30 * scale), cv2.FONT_HERSHEY_SIMPLEX, 0.8 * scale,
                (255, 255, 255), 2 * scale)
    return img

"""What the point picker shows besides the picks: the automatic detections of a photo, and
the lights reprojected from a few picked ones (:mod:`flyby.gui.picker`)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from flyby.photogrammetry.photo_measure import camera_for, measure_photo
from flyby.photogrammetry.pose import initial_orientation, refine_pose

__all__ = ["AutoPoints", "automatic_points", "lights_from_picks"]


@dataclass(frozen=True)
class AutoPoints:
    """The automatic measurement of a photo, for prefilling (image points [px]).

    Attributes
    ----------
    status : str   ``ok`` or why the measurement stopped.
    nose_px, tail_px, reference_px : ndarray (2,) or None
    lights : dict of str to ndarray (2,), or None   surveyed lights reprojected with the
        refined orientation (those inside the image); None without an orientation.
    camera : CameraModel or None   with the refined orientation.
    """

    status: str
    nose_px: np.ndarray | None = None
    tail_px: np.ndarray | None = None
    reference_px: np.ndarray | None = None
    lights: dict[str, np.ndarray] | None = None
    camera: object | None = None


def _in_view(cam, site) -> dict[str, np.ndarray]:
    uv = cam.project(site.light_positions)
    return {n: q for n, q, ok in zip(site.light_names, uv, cam.in_image(uv), strict=True) if ok}


def automatic_points(image, site, camera_name: str, light_sigma_px: float = 1.6
                     ) -> AutoPoints:
    """:func:`flyby.photogrammetry.photo_measure.measure_photo` of `image` (RGB) by the site camera
    `camera_name`, as the points the picker prefills."""
    m = measure_photo(image, site.camera(camera_name), site.light_positions,
                      fuselage_length_m=site.fuselage_length_m,
                      fuselage_diameter_m=site.fuselage_diameter_m,
                      reference_station_m=site.reference_station_m,
                      light_sigma_px=light_sigma_px)
    lights = None if m.camera is None else _in_view(m.camera, site)
    d = m.detection
    if d is None or not d.found:
        return AutoPoints(m.status, lights=lights, camera=m.camera)
    return AutoPoints(m.status, d.nose_px, d.tail_px, d.reference_px, lights, m.camera)


def lights_from_picks(site, camera_name: str, size_wh, picked: Mapping[str, np.ndarray]
                      ) -> dict[str, np.ndarray]:
    """Every light in view [px], reprojected with the orientation that 2 or more `picked`
    lights (name to pixel) give the site camera `camera_name` for an image of `size_wh`;
    ``{}`` with fewer picks or no orientation."""
    if len(picked) < 2:
        return {}
    names = list(site.light_names)
    pts = site.light_positions[[names.index(n) for n in picked]]
    px = np.array([np.asarray(v, float) for v in picked.values()])
    cam0, _ = camera_for(site.camera(camera_name), tuple(size_wh))
    try:
        pose = refine_pose(cam0, pts, px, orientation0=initial_orientation(cam0, pts, px))
    except ValueError:
        return {}
    return _in_view(pose.camera(cam0), site)

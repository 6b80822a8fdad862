"""One tower photograph to the height of the aircraft reference point, with manual picks.

:func:`measure_photo` runs, for one RGB photograph: the marker lights (detection, matching
to the survey) -> the camera orientation (the projection centre is surveyed) -> the aircraft
(silhouette, fuselage tips, reference point) -> the height, with the lateral offset of the
flight path from the apparent fuselage length (:func:`flyby.physics.height.height_from_length`) or
on the centreline.

Manual picks (:class:`flyby.photogrammetry.pick_points.PhotoPicks`) take precedence over the
automatic detection point by point:

* picked lights replace the automatic match of the same light and add to the others; with
  no automatic match, the orientation comes from the picked lights alone (two or more;
  their scatter is taken as at least ``pick_std_px``);
* a picked nose or tail replaces the detected one; a picked reference point replaces the
  one interpolated between the tips. With both tips (picked or detected), the lateral
  offset comes from the fuselage length, and the height from the ray through the
  reference point at that offset; with the reference point alone, the flight path is taken
  on the centreline (two cameras may improve that later, :mod:`flyby.photogrammetry.process`).

A measurement that used any pick has ``method = "manual"``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from flyby.photogrammetry.aircraft_detect import AircraftDetection, detect_aircraft
from flyby.photogrammetry.crosschecks import (
    MAX_ONE_SIDED_PX,
    axis_scatter_credibility,
    detection_credibility,
    one_sided_width_px,
)
from flyby.photogrammetry.lights import CENTROID_SIGMA_FLOOR_PX, detect_spots, match_lights
from flyby.photogrammetry.pick_points import POINT_KINDS, PhotoPicks
from flyby.photogrammetry.pose import PoseResult, initial_orientation, refine_pose
from flyby.physics.camera import CameraModel, look_at_orientation
from flyby.physics.height import (
    Fuselage,
    HeightResult,
    fuselage_from_endpoints,
    height_from_length,
    height_from_plane,
)

__all__ = ["PhotoMeasurement", "measure_photo", "camera_for"]


@dataclass(frozen=True)
class PhotoMeasurement:
    """What one photograph gave.

    Attributes
    ----------
    status : str   ``ok`` or why there is no height.
    camera : CameraModel or None   with the refined orientation.
    pose : PoseResult or None
    lights_used : int
    detection : AircraftDetection or None   the aircraft points used (picks included).
    height : HeightResult or None
    lateral_source : str   ``length``, ``centreline`` or ``two cameras``.
    method : str   ``auto``, or ``manual`` when a pick was used.
    manual : tuple of str   what was picked and used: ``nose``, ``tail``, ``reference``,
        ``light <name>``.
    """

    status: str
    camera: CameraModel | None = None
    pose: PoseResult | None = None
    lights_used: int = 0
    detection: AircraftDetection | None = None
    height: HeightResult | None = None
    lateral_source: str = ""
    method: str = "auto"
    manual: tuple[str, ...] = ()


def camera_for(site_cam, size_wh) -> tuple[CameraModel, float]:
    """CameraModel of a site camera for an image of `size_wh`, and the search width [deg]."""
    if site_cam.orientation_deg is None:            # no first guess: look at the runway
        ori = look_at_orientation(site_cam.position_m, [0.0, 0.0, 0.0]) * [1.0, 0.0, 0.0]
        max_rot = 25.0
    else:
        ori, max_rot = np.radians(np.asarray(site_cam.orientation_deg, float)), 8.0
    cam = CameraModel(site_cam.position_m, ori, site_cam.fx, site_cam.fy, site_cam.cx,
                      site_cam.cy, site_cam.distortion, tuple(size_wh), site_cam.name)
    return cam, max_rot


def _orient(image, cam0, max_rot, lights, light_sigma_px, picks, light_names):
    """(pose, lights used, manual light names) or (None, n, status)."""
    spots = detect_spots(image, sigma_px=light_sigma_px)
    match = match_lights(spots, lights, cam0, max_rotation_deg=max_rot)
    manual = {} if picks is None else picks.lights
    if not manual:
        return (match.pose, len(match.light_index), ()) if match.success else \
            (None, len(match.light_index), match.message)
    index = {n: i for i, n in enumerate(light_names)}
    unknown = [n for n in manual if n not in index]
    if unknown:
        raise ValueError(f"picks of {picks.file}: light {unknown[0]!r} is not in the site")
    pairs = {}
    if match.success:
        pairs = {int(li): spots.uv[si] for li, si in zip(match.light_index, match.spot_index,
                                                         strict=True)}
    for name, uv in manual.items():
        pairs[index[name]] = np.asarray(uv, float)
    if len(pairs) < 2:
        return None, len(pairs), (f"too few lights: {len(pairs)} picked and no automatic "
                                  f"match ({match.message}); pick at least 2 lights")
    idx = np.array(sorted(pairs))
    pts, px = lights[idx], np.array([pairs[i] for i in idx])
    try:
        start = match.pose.orientation_rad if match.success else \
            initial_orientation(cam0, pts, px)
        floor = CENTROID_SIGMA_FLOOR_PX if match.success else picks.pick_std_px
        pose = refine_pose(cam0, pts, px, orientation0=start, pixel_sigma_floor=floor)
    except ValueError as exc:
        return None, len(pairs), f"no orientation from the picked lights: {exc}"
    res = np.linalg.norm(pose.residuals_px, axis=1)
    names = [light_names[i] for i in idx]
    worst = max((k for k, n in enumerate(names) if n in manual), key=lambda k: res[k])
    if len(pairs) > 2 and res[worst] > max(3.0, 6.0 * picks.pick_std_px):
        return None, len(pairs), (f"the pick of light {names[worst]} is {res[worst]:.1f} px "
                                  f"from where the other lights put it (wrong light?)")
    if not pose.success:
        return None, len(pairs), f"no orientation from the picked lights: {pose.message}"
    return pose, len(pairs), tuple(f"light {n}" for n in sorted(manual))


def _with_picks(det: AircraftDetection, picks: PhotoPicks | None, cam: CameraModel,
                length_m: float, ref_m: float):
    """The aircraft points to use (picks over detections), and the picked kinds used."""
    if picks is None or all(picks.point(k) is None for k in POINT_KINDS):
        return det, ()
    pick_cov = picks.pick_std_px ** 2 * np.eye(2)
    pts, covs, used = {}, {}, []
    for kind, auto, auto_cov in (("nose", det.nose_px, det.nose_cov_px2),
                                 ("tail", det.tail_px, det.tail_cov_px2)):
        uv = picks.point(kind)
        if uv is not None:
            pts[kind], covs[kind] = uv, pick_cov
            used.append(kind)
        elif det.found:
            pts[kind], covs[kind] = auto, auto_cov
    tips = "nose" in pts and "tail" in pts and np.linalg.norm(pts["nose"] - pts["tail"]) > 1
    ref = picks.reference_px
    if ref is not None:
        ref_cov = pick_cov
        used.append("reference")
    elif tips and ("nose" in used or "tail" in used):
        frac = ref_m / length_m
        try:
            n3, t3, _ = fuselage_from_endpoints(cam, pts["nose"], pts["tail"], length_m)
            ref = cam.project(n3 + frac * (t3 - n3))
        except ValueError:
            ref = pts["nose"] + frac * (pts["tail"] - pts["nose"])
        ref_cov = ((1 - frac) ** 2 * covs["nose"] + frac ** 2 * covs["tail"])
    elif det.found:
        ref, ref_cov = det.reference_px, det.reference_cov_px2
    else:
        return None, tuple(used)
    nan2, nan22 = np.full(2, np.nan), np.full((2, 2), np.nan)
    nose, tail = pts.get("nose", nan2), pts.get("tail", nan2)
    if tips:
        axis = (nose - tail) / np.linalg.norm(nose - tail)
        length = float(np.linalg.norm(nose - tail))
    else:
        axis, length = det.axis_direction, det.length_px
    out = replace(det, found=True, message="ok", nose_px=nose, tail_px=tail,
                  reference_px=np.asarray(ref, float), axis_direction=axis, length_px=length,
                  nose_cov_px2=covs.get("nose", nan22), tail_cov_px2=covs.get("tail", nan22),
                  reference_cov_px2=np.asarray(ref_cov, float), mask=np.zeros((0, 0), bool))
    return out, tuple(used)


def _height(cam, det, pose, length_m, ref_m, centreline, ref_picked):
    """(HeightResult, lateral source) of the reference point."""
    tips = bool(np.all(np.isfinite(det.nose_px)) and np.all(np.isfinite(det.tail_px)))
    if centreline or not tips:
        return height_from_plane(cam, det.reference_px, pixel_cov=det.reference_cov_px2,
                                 orientation_cov=pose.covariance), "centreline"
    hl = height_from_length(cam, det.nose_px, det.tail_px, Fuselage(length_m, ref_m),
                            nose_cov=det.nose_cov_px2, tail_cov=det.tail_cov_px2,
                            orientation_cov=pose.covariance)
    if not ref_picked:
        return hl, "length"
    hp = height_from_plane(cam, det.reference_px, y_plane_m=hl.y_plane_m,
                           y_plane_std_m=hl.y_plane_std_m, pixel_cov=det.reference_cov_px2,
                           orientation_cov=pose.covariance)
    return replace(hp, pitch_rad=hl.pitch_rad), "length"


def measure_photo(image, camera, lights_m, *, fuselage_length_m: float,
                  fuselage_diameter_m: float, reference_station_m: float,
                  light_sigma_px: float = 1.6, centreline: bool = False,
                  picks: PhotoPicks | None = None, light_names=None,
                  predicted_m=None, flight_direction: float | None = None
                  ) -> PhotoMeasurement:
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
    picks : PhotoPicks, optional   manual points of this photo (module docstring).
    light_names : sequence of str, optional   names of `lights_m`, needed with light picks.
    predicted_m : array_like (3,), optional   where the reference point is expected in the
        runway frame [m] (the other camera of the pass): the aircraft is looked for there.
    flight_direction : float, optional   sign of the flight along the runway's x (+1, -1):
        the nose is the end that way (else the fin and the taper of the tail cone say).
    """
    h, w = image.shape[:2]
    size = getattr(camera, "image_size_px", None)
    if size is not None and tuple(size) != (w, h):
        return PhotoMeasurement(f"image is {w}x{h} px, the site says {size[0]}x{size[1]}")
    lights = np.asarray(lights_m, float).reshape(-1, 3)
    if picks is not None and picks.lights and (light_names is None
                                               or len(light_names) != len(lights)):
        raise ValueError("light_names (one per light of lights_m) are needed with light picks")
    cam0, max_rot = camera_for(camera, (w, h))
    pose, n_used, info = _orient(image, cam0, max_rot, lights, light_sigma_px, picks,
                                 light_names)
    if pose is None:
        return PhotoMeasurement(info, lights_used=n_used, method="manual"
                                if picks is not None and picks.lights else "auto")
    cam = pose.camera(cam0)
    manual = tuple(info)
    common = dict(camera=cam, pose=pose, lights_used=n_used)
    pred_px, nose_dir = None, None
    if predicted_m is not None:
        p3 = np.asarray(predicted_m, float)
        pred_px = cam.project(p3)
        if flight_direction is not None:
            a, b = cam.project(np.array([p3, p3 + [np.sign(flight_direction), 0.0, 0.0]]))
            nose_dir = float(np.sign(b[0] - a[0])) or None
    det = detect_aircraft(image, fuselage_length_m=fuselage_length_m,
                          fuselage_diameter_m=fuselage_diameter_m,
                          reference_station_m=reference_station_m, camera=cam,
                          predicted_px=pred_px if pred_px is not None
                          and np.all(np.isfinite(pred_px)) else None,
                          nose_direction=nose_dir)
    det = replace(det, mask=np.zeros((0, 0), bool))
    used_det, used = _with_picks(det, picks, cam, fuselage_length_m, reference_station_m)
    manual = tuple(used) + manual
    method = "manual" if manual else "auto"
    if used_det is None or not used_det.found:
        hint = "" if not used else "; the picks give no reference point (pick the nose " \
            "and the tail, or the reference point)"
        return PhotoMeasurement(det.message + hint, method=method, manual=manual, **common)
    try:
        hr, src = _height(cam, used_det, pose, fuselage_length_m, reference_station_m,
                          centreline, "reference" in used)
    except ValueError as exc:
        return PhotoMeasurement(f"no height: {exc}", detection=used_det, method=method,
                                manual=manual, **common)
    if not used:
        status = _credible(cam, used_det, hr if src == "length" else None, fuselage_length_m,
                           fuselage_diameter_m, reference_station_m)
        side = one_sided_width_px(cam, used_det.diameter_px, hr.position_m,
                                  fuselage_diameter_m=fuselage_diameter_m)
        if status == "ok":
            status = axis_scatter_credibility(used_det.axis_rms_px)
        if status == "ok" and side > MAX_ONE_SIDED_PX:
            return PhotoMeasurement(
                f"detection not credible: fuselage {used_det.diameter_px:.1f} px thick, "
                f"wider than blur makes it: its axis may stand {side:.1f} px off the "
                f"middle (more than {MAX_ONE_SIDED_PX:g} px)", detection=used_det,
                height=hr, lateral_source=src, method=method, manual=manual, **common)
        elif status == "ok" and side > 0:  # the axis may stand off the midline
            used_det = _widened_across(used_det, side)
            try:
                hr, src = _height(cam, used_det, pose, fuselage_length_m,
                                  reference_station_m, centreline, False)
            except ValueError as exc:
                return PhotoMeasurement(f"no height: {exc}", detection=used_det,
                                        method=method, manual=manual, **common)
        if status == "ok" and used_det.nose_evidence.startswith("ambiguous"):
            status = "nose and tail " + used_det.nose_evidence   # the pass may settle it
        if status != "ok":                 # the measurement is kept for the details only
            return PhotoMeasurement(status, detection=used_det, height=hr,
                                    lateral_source=src, method=method, manual=manual, **common)
    return PhotoMeasurement("ok", detection=used_det, height=hr, lateral_source=src,
                            method=method, manual=manual, **common)


def _widened_across(det: AircraftDetection, std_px: float) -> AircraftDetection:
    """`det` with `std_px` [px] more across its axis on the tips and the reference point
    (in quadrature): a fuselage wider than blur explains
    (:func:`flyby.photogrammetry.crosschecks.one_sided_width_px`)."""
    ax = np.asarray(det.axis_direction, float)
    extra = std_px ** 2 * np.outer([-ax[1], ax[0]], [-ax[1], ax[0]])
    return replace(det, nose_cov_px2=det.nose_cov_px2 + extra,
                   tail_cov_px2=det.tail_cov_px2 + extra,
                   reference_cov_px2=det.reference_cov_px2 + extra)


def _credible(cam, det, hl, length_m, diam_m, ref_m) -> str:
    """:func:`flyby.photogrammetry.crosschecks.detection_credibility` of an automatic detection, at
    the position its apparent length gives (`hl`, computed here when the height came from the
    centreline)."""
    try:
        if hl is None:
            hl = height_from_length(cam, det.nose_px, det.tail_px, Fuselage(length_m, ref_m))
    except ValueError as exc:
        return f"detection not credible: {exc}"
    return detection_credibility(cam, det.nose_px, det.tail_px, det.diameter_px,
                                 hl.position_m, fuselage_length_m=length_m,
                                 fuselage_diameter_m=diam_m)

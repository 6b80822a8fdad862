"""The height of a pass from two cameras: the cross-runway triangulation of the two
photos' reference points (:func:`flyby.physics.height.triangulate`) with its covariance.

Each photo's pixel and orientation errors are counted once: the reference point along the
fuselage axis as the detector states it; across the axis the axis fit's own scatter of
midpoints over a floor (:data:`TRI_CROSS_STD_PX`, :data:`TRI_AXIS_CORR_D`), and the sunlit
side's share (:data:`SHADE_STD_PX`), which the two cameras share (:data:`SHADE_CORR`): the
sun lights the same side of the fuselage in both views, so both midlines stand off the axis
towards it. Two cameras on the same side of the runway see the point along nearly the same
direction; moved to the same side, their height parts have opposite signs and cancel in
part. Used by :mod:`flyby.photogrammetry.process` (``flyby process``).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from flyby.photogrammetry.photo_measure import PhotoMeasurement
from flyby.physics.height import HeightResult, triangulate

__all__ = ["TRI_CROSS_STD_PX", "TRI_AXIS_CORR_D", "SHADE_STD_PX", "SHADE_CORR",
           "pair_pixel_cov", "upward_perp", "with_shared_shading", "triangulate_pair"]


#: The reference point's standard deviation across the fuselage axis in a triangulation
#: [px]: ``hypot(TRI_CROSS_STD_PX, axis_rms / sqrt(n_eff))``, the axis fit's own scatter of
#: midpoints with ``n_eff = n_columns / (TRI_AXIS_CORR_D * diameter)`` independent columns,
#: plus the sunlit side's share (:data:`SHADE_STD_PX`), shared by the two cameras. It
#: replaces the detector's single-photo ``AXIS_STD`` floor (0.13 px, calibrated on the tips
#: of other renders), which overstated the cross-axis error of the reference point 3 times
#: in the tower's side view (0.045 px RMS) and understated it in the oblique apron view
#: where wing roots stand on the outline (axis scatter 0.3-0.5 px, errors 0.35 px).
#: Set on the cluttered sets of seeds 101-103 (twin jet, scale 0.3; the held-out seeds are
#: in the README): the normalized RMS of the two-camera heights was 0.82 / 0.27 / 0.61 per
#: set with the detector's cross-axis std, 0.83 / 0.48 / 1.07 with one independent column in
#: a diameter and the detector's old edge level; with the limb's edge level
#: (:mod:`flyby.photogrammetry.fuselage_axis`) 1.00 / 0.52 / 0.72, and 1.18 / 0.80 / 1.08
#: with one independent column in a quarter diameter (the midpoints' scatter is the edges'
#: pixel noise, which does not reach further) and the shared shading term.
TRI_CROSS_STD_PX = 0.03
TRI_AXIS_CORR_D = 0.25


def pair_pixel_cov(m: PhotoMeasurement) -> np.ndarray:
    """The reference point's pixel covariance for a triangulation: the detector's along the
    axis, :data:`TRI_CROSS_STD_PX` and the axis fit's scatter across it (a picked nose, tail
    or reference point keeps its own)."""
    det = m.detection
    cov = np.asarray(det.reference_cov_px2, float)
    ax = np.asarray(det.axis_direction, float)
    if any(not k.startswith("light") for k in m.manual):
        return cov
    if not (np.all(np.isfinite(cov)) and np.all(np.isfinite(ax))
            and math.isfinite(det.axis_rms_px) and det.n_axis_columns > 0
            and math.isfinite(det.diameter_px) and det.diameter_px > 0):
        return cov                      # picked points: their own covariance
    perp = np.array([-ax[1], ax[0]])
    n_eff = max(1.0, det.n_axis_columns / (TRI_AXIS_CORR_D * det.diameter_px))
    cross = math.hypot(TRI_CROSS_STD_PX, det.axis_rms_px / math.sqrt(n_eff))
    return float(ax @ cov @ ax) * np.outer(ax, ax) + cross ** 2 * np.outer(perp, perp)


#: The sunlit side's share of the reference point's error across the fuselage axis, in a
#: triangulation: std [px] per photo, and its correlation between the two cameras of a pass.
#: The sun above lights the fuselage's upper limb: it meets the sky with more contrast than
#: the shading just inside it, and a half-contrast edge taken from inside stands outward
#: there, so every camera's fuselage midline stands off the axis towards the same (upper)
#: side of the fuselage. The detector's edge level is now that of the limb itself
#: (:mod:`flyby.photogrammetry.fuselage_axis`), which halved the offset (rendered clean
#: oblique views of seed 102: 0.15 -> 0.07 px; none without the sun); what is left is
#: shared by the cameras, so in the height their parts cancel in part (the oblique camera's
#: error moves the point along the other camera's ray), where counted as independent they
#: add. The std is the offset left in rendered clean oblique views (0.07 px); the
#: correlation 0.8 (the same sun, but not quite the same limb in the two views) was chosen;
#: the normalized RMS on seeds 101-103 moves by less than 0.15 between 0.5 and 1.
SHADE_STD_PX = 0.07
SHADE_CORR = 0.8


def upward_perp(m: PhotoMeasurement, point_m) -> np.ndarray:
    """The unit image vector across `m`'s fuselage axis whose side is up at `point_m`
    (the fuselage's upper side, the sunlit one)."""
    ax = np.asarray(m.detection.axis_direction, float)
    perp = np.array([-ax[1], ax[0]])
    up = m.camera.project(np.asarray(point_m, float) + [0.0, 0.0, 0.5]) \
        - m.camera.project(np.asarray(point_m, float))
    return perp if float(perp @ up) >= 0 else -perp


def with_shared_shading(tri: HeightResult, a: PhotoMeasurement,
                        b: PhotoMeasurement) -> HeightResult:
    """`tri` with the shading term (:data:`SHADE_STD_PX`, :data:`SHADE_CORR`) added to its
    covariance (automatic points only): each camera's reference point moved across its
    axis towards the upper side, the two moves correlated."""
    pts = [np.asarray(a.detection.reference_px, float), np.asarray(b.detection.reference_px,
                                                                   float)]
    cams = [a.camera, b.camera]
    grads = []
    for k, m in enumerate((a, b)):
        step = 0.01 * upward_perp(m, tri.position_m)
        plus, minus = list(pts), list(pts)
        plus[k], minus[k] = pts[k] + step, pts[k] - step
        grads.append((triangulate(cams, plus, cross_plane=True).position_m
                      - triangulate(cams, minus, cross_plane=True).position_m) / 0.02)
    # a picked nose, tail or reference point keeps its own covariance
    ga, gb = (g * (SHADE_STD_PX if all(k.startswith("light") for k in m.manual) else 0.0)
              for g, m in zip(grads, (a, b), strict=True))
    extra = np.outer(ga, ga) + np.outer(gb, gb) + SHADE_CORR * (np.outer(ga, gb)
                                                                + np.outer(gb, ga))
    cov = tri.covariance_m2 + extra
    return replace(tri, covariance_m2=cov, height_std_m=float(np.sqrt(cov[2, 2])),
                   y_plane_std_m=float(np.sqrt(cov[1, 1])))


def triangulate_pair(a: PhotoMeasurement, b: PhotoMeasurement) -> HeightResult | None:
    """The cross-runway triangulation of the reference points of `a` and `b` (on `a`'s
    ray, :func:`flyby.physics.height.triangulate`), its covariance with the two cameras'
    shared shading term (:func:`with_shared_shading`), or None where the cameras cannot
    triangulate."""
    if any(m.camera is None or m.detection is None or m.pose is None for m in (a, b)):
        return None
    try:
        tri = triangulate([a.camera, b.camera],
                          [a.detection.reference_px, b.detection.reference_px],
                          pixel_covs=[pair_pixel_cov(a), pair_pixel_cov(b)],
                          orientation_covs=[a.pose.covariance, b.pose.covariance],
                          cross_plane=True)
        return with_shared_shading(tri, a, b)
    except ValueError:
        return None

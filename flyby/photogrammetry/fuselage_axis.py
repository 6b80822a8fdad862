"""The fuselage in the aircraft's silhouette: axis, tips, diameter, reference point.

1. Fuselage axis: the colour difference ``D`` is resampled in a frame aligned with the
   current axis estimate (first the runway's direction, or the silhouette's principal
   axis); in each column the fuselage edges are found (sub-pixel) outward from the axis;
   columns whose width is the fuselage diameter (cylindrical part: not at the wing,
   engines, fin) give midpoints; a robust line through them is the new axis. Three passes.
2. Nose and tail: where the axis line leaves the silhouette (sub-pixel); which is which
   from the direction of flight, the fin or the taper
   (:func:`flyby.photogrammetry.nose_tail.nose_end`). Tips that fade over many pixels (motion blur)
   are not measured.
3. Reference point: ``reference_station_m / fuselage_length_m`` of the way from nose to tail,
   in 3D when a camera is given (perspective-correct, see
   :func:`flyby.physics.height.fuselage_from_endpoints`), else along the image line; covariances of
   tips and reference point from :data:`TIP_STD`, :data:`AXIS_STD`, :data:`TIP_OBLIQUE` and
   the axis fit's scatter.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from flyby.photogrammetry.detection_result import (
    AircraftDetection,
    DeclaredFuselage,
    not_found,
)
from flyby.photogrammetry.nose_tail import AxisFrame, nose_end
from flyby.physics.height import fuselage_from_endpoints

__all__ = ["TIP_STD", "AXIS_STD", "TIP_OBLIQUE", "SilhouetteCrop", "measure_fuselage"]

#: Standard deviations of a fuselage tip along the axis and of the axis across it, as
#: ``(constant [px], fraction of the apparent fuselage length [-])`` added in quadrature;
#: calibrated on rendered photos from 1368 to 5472 px wide (tip shapes seen obliquely,
#: anti-aliasing, blur, noise, JPEG): RMS errors 0.25-0.95 px along, 0.13-0.23 px across.
#: The along-axis errors are mostly outward (the blunt tail cone seen a few degrees off
#: the perpendicular): 0.1-0.5 px at the nose, 0.2-0.9 px at the tail for a fuselage
#: 370 px long in the simulated campaign's photos, hence the fraction 1.6e-3.
TIP_STD = (0.25, 1.6e-3)
AXIS_STD = (0.12, 2.5e-4)
#: Seen at an angle other than from the side, the outline of a rounded nose or tail cone
#: is off its tip on the axis: a standard deviation of this fraction of the apparent
#: diameter times the cosine of the angle between the line of sight and the axis is added
#: along the axis (rendered oblique views at 35-55 deg: tips 1-2 px off for a fuselage
#: 18 px thick).
TIP_OBLIQUE = 0.12


def _refine(vals, k, cols, limb: bool = True):
    """Sub-pixel 50 % crossing near the coarse edge index k (first sample outside) of each
    column of `vals` (samples walking outward): with `limb`, at half the contrast of the limb
    itself, the larger of the last two samples inside (the fuselage's edges across its
    axis); else at half the median of the samples 3-5 inside (the tips along the axis, as
    :data:`TIP_STD` was calibrated).

    The fuselage is shaded: lit by the sun from above, its upper limb meets the sky with
    more contrast than the side facing the camera a few pixels inside (rendered oblique
    view: 200 DN at the limb, 120 DN 5 px in). Half the contrast of samples 3-5 px inside
    put that edge 0.2 px outward and the midline 0.1-0.15 px off the axis towards the
    sunlit side, in every camera alike (none without the sun); at the limb's own level the
    offset is halved, and what is left is counted in the two-camera covariance
    (:data:`flyby.photogrammetry.pair_triangulation.SHADE_STD_PX`).
    """
    n = vals.shape[0]
    idx = np.clip(k[None, :] + np.arange(-5, 3)[:, None], 0, n - 1)
    w = vals[idx, cols[None, :]]
    lt = 0.5 * (np.maximum(w[3], w[4]) if limb else np.median(w[:3], axis=0))
    above = w >= lt
    cross = above[:-1] & ~above[1:]
    j = np.where(cross.any(axis=0), 6 - np.argmax(cross[::-1], axis=0), 4)
    ar = np.arange(len(cols))
    a, b = w[j, ar], w[j + 1, ar]
    frac = np.clip((a - lt) / np.maximum(a - b, 1e-6), 0.0, 1.0)
    return k - 5 + j + frac


def _edges(inside, d, r0, up):
    """Sub-pixel distance from row r0 to the silhouette edge in direction `up` (+-1)."""
    rows = inside[r0::-1] if up < 0 else inside[r0:]
    vals = d[r0::-1] if up < 0 else d[r0:]
    first_out = np.argmin(rows, axis=0)                 # first row outside
    ok = (~rows.all(axis=0)) & rows[0] & (first_out > 5)
    cols = np.arange(rows.shape[1])
    return np.where(ok, _refine(vals, first_out, cols), np.nan)


def _tip(profile, inside, c_start, step):
    """Sub-pixel 50 % crossing where the axis leaves the silhouette, from `c_start`."""
    c = c_start
    n = len(profile)
    while 0 <= c + step < n and inside[c + step]:
        c += step
    if not 0 <= c + step < n or abs(c - c_start) < 6:
        return None
    vals = profile[c_start:] if step > 0 else profile[c_start::-1]
    k = abs(c - c_start) + 1
    return c_start + step * float(_refine(vals[:, None], np.array([k]), np.array([0]),
                                          limb=False)[0])


@dataclass(frozen=True)
class SilhouetteCrop:
    """The aircraft's silhouette in a full-resolution crop of the image.

    Attributes
    ----------
    difference : ndarray (h, w)
        Colour difference from the background in the crop.
    mask : ndarray bool (h, w)
        The silhouette: `difference` beyond `threshold`.
    threshold : float
        The silhouette's threshold on `difference`.
    bbox : tuple (u0, v0, u1, v1)
        The crop in the image [px].
    mask_low : ndarray bool (h, w) or None
        The silhouette at a lower threshold (keeps a faint fin).
    """

    difference: np.ndarray
    mask: np.ndarray
    threshold: float
    bbox: tuple
    mask_low: np.ndarray | None = None


def measure_fuselage(crop: SilhouetteCrop, cam, fus: DeclaredFuselage, axis0=None,
                     side_angle_deg=None) -> AircraftDetection:
    """The fuselage of the silhouette `crop` (its mask, colour difference and threshold) of
    the declared fuselage `fus`: axis, tips, nose and tail, reference point, covariances."""
    dcrop, mask, thr, bbox, mask_low = (crop.difference, crop.mask, crop.threshold, crop.bbox,
                                        crop.mask_low)
    length_m, diam_m = fus.length_m, fus.diameter_m
    ref_m, nose_direction = fus.reference_station_m, fus.nose_direction
    u0, v0 = bbox[:2]
    vv, uu = np.nonzero(mask)
    m = np.array([uu.mean(), vv.mean()])
    if axis0 is not None and np.all(np.isfinite(axis0)):
        e = np.asarray(axis0, float) / np.linalg.norm(axis0)   # the runway's direction
    else:
        _, evecs = np.linalg.eigh(np.cov(np.stack([uu, vv])))
        e = evecs[:, 1]
    e = e * (1.0 if e[0] >= 0 else -1.0)
    size = int(np.ceil(np.hypot(*mask.shape))) + 4
    c0, r0 = size // 2, size // 2
    dsm = np.where(mask, dcrop, np.minimum(dcrop, thr * 0.99)).astype(np.float32)
    diam_px = np.nan
    for _ in range(3):
        nvec = np.array([-e[1], e[0]])
        mat = np.array([[e[0], nvec[0], m[0] - c0 * e[0] - r0 * nvec[0]],
                        [e[1], nvec[1], m[1] - c0 * e[1] - r0 * nvec[1]]], np.float32)
        rot = cv2.warpAffine(dsm, mat, (size, size), flags=cv2.INTER_LINEAR
                             | cv2.WARP_INVERSE_MAP, borderValue=0.0)
        inside = cv2.warpAffine(mask.astype(np.float32), mat, (size, size),
                                flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP) > 0.5
        top, bot = _edges(inside, rot, r0, -1), _edges(inside, rot, r0, +1)
        width, mid = top + bot, 0.5 * (bot - top)
        good = np.isfinite(width)
        if good.sum() < 10:
            return not_found("no fuselage found in the silhouette")
        expected = np.nanmax(np.where(good, np.arange(size), np.nan)) - np.nanmin(
            np.where(good, np.arange(size), np.nan))
        expected *= diam_m / length_m
        hist, edges = np.histogram(width[good], bins=np.arange(0.5 * expected, 2.0 * expected
                                                                + 2, 1.0))
        if hist.sum() == 0:
            return not_found("no fuselage of the expected diameter in the silhouette")
        k = int(np.argmax(hist))
        diam_px = float(np.median(width[good & (width >= edges[k] - 1) & (width < edges[k + 1]
                                                                         + 1)]))
        cols = np.nonzero(good & (np.abs(width - diam_px) < max(1.0, 0.04 * diam_px)))[0]
        if len(cols) < 8:
            return not_found("too little of the fuselage is visible")
        keep = np.ones(len(cols), bool)
        for _ in range(4):
            coef = np.polyfit(cols[keep] - c0, mid[cols][keep], 1)
            res = mid[cols] - np.polyval(coef, cols - c0)
            s = 1.4826 * np.median(np.abs(res[keep])) + 0.02
            keep = np.abs(res) < 3.0 * s
        m = m + coef[1] * nvec
        ang = np.arctan(coef[0])
        e = np.cos(ang) * e + np.sin(ang) * nvec
    axis_rms = float(np.sqrt(np.mean(res[keep] ** 2)))
    n_cols = int(keep.sum())
    band = rot[r0 - 1:r0 + 2].mean(axis=0)
    if not inside[r0, c0]:
        return not_found("the fuselage axis leaves the silhouette at its centre")
    right, left = _tip(band, inside[r0], c0, +1), _tip(band, inside[r0], c0, -1)
    if right is None or left is None:
        return not_found("aircraft cut by the crop")
    rise = max(_rise(band, right, left), _rise(band, left, right))
    if rise > max(5.0, 0.5 * diam_px):
        return not_found(f"no aircraft found sharp enough to measure: its tips fade over "
                          f"{rise:.0f} px (motion blur?)")
    inside_low = inside
    if mask_low is not None:
        inside_low = cv2.warpAffine(mask_low.astype(np.float32), mat, (size, size),
                                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP) > 0.5
    nose_right, evidence = nose_end(AxisFrame(inside, inside_low, r0, nvec, e), left, right,
                                    nose_direction, side_angle_deg)
    c_nose, c_tail = (right, left) if nose_right else (left, right)
    nose = m + (c_nose - c0) * e + [u0, v0]
    tail = m + (c_tail - c0) * e + [u0, v0]
    axis_dir = (nose - tail) / np.linalg.norm(nose - tail)
    length_px = float(np.linalg.norm(nose - tail))
    perp = np.array([-axis_dir[1], axis_dir[0]])
    s_along = float(np.hypot(TIP_STD[0], TIP_STD[1] * length_px))
    if side_angle_deg is not None and np.isfinite(diam_px):
        # seen obliquely, a rounded tip's outline is not its point on the axis
        s_along = float(np.hypot(s_along, TIP_OBLIQUE * np.cos(np.radians(side_angle_deg))
                                 * diam_px))
    s_cross = float(np.hypot(np.hypot(AXIS_STD[0], AXIS_STD[1] * length_px),
                             axis_rms / np.sqrt(max(n_cols, 1))))
    tip_cov = s_along ** 2 * np.outer(axis_dir, axis_dir) + s_cross ** 2 * np.outer(perp, perp)
    frac = ref_m / length_m
    if cam is not None:
        try:
            n3, t3, _ = fuselage_from_endpoints(cam, nose, tail, length_m)
            ref = cam.project(n3 + frac * (t3 - n3))
        except ValueError:
            ref = nose + frac * (tail - nose)
    else:
        ref = nose + frac * (tail - nose)
    ref_cov = ((1 - frac) ** 2 + frac ** 2) * s_along ** 2 * np.outer(axis_dir, axis_dir) \
        + s_cross ** 2 * np.outer(perp, perp)
    return AircraftDetection(True, "ok", nose, tail, ref, axis_dir, length_px, diam_px,
                             tip_cov, tip_cov.copy(), ref_cov, axis_rms, n_cols,
                             (int(bbox[0]), int(bbox[1]), int(bbox[2]), int(bbox[3])), mask,
                             evidence)


def _rise(band, tip, other):
    """Distance [px] over which the axis profile `band` rises from 20 % to 80 % of its
    middle level, going in from the sub-pixel `tip` towards the `other` tip."""
    lo_c, hi_c = sorted((int(round(tip)), int(round(other))))
    n = hi_c - lo_c
    if n < 8:
        return 0.0
    step = 1 if other > tip else -1
    t0 = int(round(tip))
    w = max(10, int(0.12 * n))
    near = band[max(min(t0, t0 + step * w), 0):max(t0, t0 + step * w) + 1]
    level = float(np.percentile(near, 90)) if near.size else 0.0
    c = int(round(tip)) - 6 * step
    c20 = c80 = None
    for k in range(n):
        i = c + k * step
        if not 0 <= i < len(band):
            continue
        if c20 is None and band[i] >= 0.2 * level:
            c20 = k
        if band[i] >= 0.8 * level:
            c80 = k
            break
    return 0.0 if c20 is None or c80 is None else float(c80 - c20)

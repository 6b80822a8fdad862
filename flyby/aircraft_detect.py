"""The aircraft in a tower photograph: silhouette, fuselage axis, nose, tail, reference point.

1. Coarse search on a reduced image: a smooth sky model (quadratic in u and v per colour
   channel, fitted robustly to the sky above the horizon) and the largest blob that differs
   from it.
2. In the full-resolution crop: the sky model again (fitted around the blob), the colour
   difference ``D`` from it, the silhouette ``D > 0.4 x contrast``.
3. Fuselage axis: ``D`` is resampled in a frame aligned with the current axis estimate
   (first the silhouette's principal axis); in each column the fuselage edges are found
   (sub-pixel) outward from the axis; columns whose width is the fuselage diameter
   (cylindrical part: not at the wing, engines, fin) give midpoints; a robust line through
   them is the new axis. Three passes.
4. Nose and tail: where the axis line leaves the silhouette (sub-pixel); the tail is the end
   with the fin (the silhouette reaches far above the axis there).
5. Reference point: ``reference_station_m / fuselage_length_m`` of the way from nose to tail,
   in 3D when a camera is given (perspective-correct, see
   :func:`flyby.height.fuselage_from_endpoints`), else along the image line.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from flyby.camera import as_camera
from flyby.height import fuselage_from_endpoints

__all__ = ["AircraftDetection", "detect_aircraft", "sky_model"]

#: Standard deviations of a fuselage tip along the axis and of the axis across it, as
#: ``(constant [px], fraction of the apparent fuselage length [-])`` added in quadrature;
#: calibrated on rendered photos from 1368 to 5472 px wide (tip shapes seen obliquely,
#: anti-aliasing, blur, noise, JPEG): RMS errors 0.25-0.95 px along, 0.13-0.23 px across.
#: The along-axis errors are mostly outward (the blunt tail cone seen a few degrees off
#: the perpendicular): 0.1-0.5 px at the nose, 0.2-0.9 px at the tail for a fuselage
#: 370 px long in the simulated campaign's photos, hence the fraction 1.6e-3.
TIP_STD = (0.25, 1.6e-3)
AXIS_STD = (0.12, 2.5e-4)


@dataclass(frozen=True)
class AircraftDetection:
    """What was found of the aircraft.

    Attributes
    ----------
    found : bool
    message : str
    nose_px, tail_px, reference_px : ndarray (2,) [px]
    axis_direction : ndarray (2,)   unit image vector from tail to nose.
    length_px, diameter_px : float   apparent fuselage length and diameter [px].
    nose_cov_px2, tail_cov_px2, reference_cov_px2 : ndarray (2, 2) [px^2]
    axis_rms_px : float   scatter of the fuselage midpoints about the axis [px].
    n_axis_columns : int   columns that defined the axis.
    bbox : tuple (u0, v0, u1, v1)   of the silhouette crop [px].
    mask : ndarray bool   silhouette within `bbox`.
    """

    found: bool
    message: str
    nose_px: np.ndarray
    tail_px: np.ndarray
    reference_px: np.ndarray
    axis_direction: np.ndarray
    length_px: float
    diameter_px: float
    nose_cov_px2: np.ndarray
    tail_cov_px2: np.ndarray
    reference_cov_px2: np.ndarray
    axis_rms_px: float
    n_axis_columns: int
    bbox: tuple[int, int, int, int]
    mask: np.ndarray


def _not_found(msg: str) -> AircraftDetection:
    nan2 = np.full(2, np.nan)
    return AircraftDetection(False, msg, nan2, nan2, nan2, nan2, np.nan, np.nan,
                             np.full((2, 2), np.nan), np.full((2, 2), np.nan),
                             np.full((2, 2), np.nan), np.nan, 0, (0, 0, 0, 0),
                             np.zeros((0, 0), bool))


def sky_model(image, region, degree: int = 2, iterations: int = 3) -> np.ndarray:
    """Smooth model of the sky (polynomial in u, v per channel) fitted where `region`.

    Parameters
    ----------
    image : ndarray (H, W, C) float or uint8
    region : ndarray (H, W) bool
        Pixels to fit (sky, and not the aircraft).

    Returns
    -------
    ndarray (H, W, C) float32
    """
    img = np.asarray(image, np.float32)
    if img.ndim == 2:
        img = img[..., None]
    h, w = img.shape[:2]
    reg = np.asarray(region, bool)
    if reg.shape != (h, w) or reg.sum() < 10:
        raise ValueError(f"region must be an (H, W) mask with >= 10 pixels, got {reg.shape}, "
                         f"{int(reg.sum())}")
    u = (np.arange(w, dtype=np.float32) / max(w, 1) - 0.5)
    v = (np.arange(h, dtype=np.float32) / max(h, 1) - 0.5)
    powers = [(i, k - i) for k in range(degree + 1) for i in range(k + 1)]   # u^i v^j
    vv, uu = np.divmod(np.flatnonzero(reg.ravel()), w)
    if len(uu) > 20000:
        step = len(uu) // 20000
        uu, vv = uu[::step], vv[::step]
    a = np.stack([u[uu] ** i * v[vv] ** j for i, j in powers], 1).astype(float)
    y = img[vv, uu].astype(float)
    keep = np.ones(len(uu), bool)
    for _ in range(iterations):                      # normal equations, outliers dropped
        ak = a[keep]
        coef = np.linalg.solve(ak.T @ ak + 1e-9 * np.eye(len(powers)), ak.T @ y[keep])
        res = np.linalg.norm(y - a @ coef, axis=1)
        keep = res < 3.0 * 1.4826 * np.median(res[keep]) + 2.0
    up = np.stack([u ** i for i in range(degree + 1)], 1)          # (w, degree + 1)
    vp = np.stack([v ** j for j in range(degree + 1)], 1)          # (h, degree + 1)
    out = np.empty((h, w, img.shape[2]), np.float32)
    for c in range(img.shape[2]):                    # separable: V @ M_c @ U^T
        m = np.zeros((degree + 1, degree + 1), np.float32)
        for t, (i, j) in enumerate(powers):
            m[j, i] = coef[t, c]
        out[..., c] = vp @ m @ up.T
    return out


def _diff(img, model):
    return np.sqrt(np.sum((np.asarray(img, np.float32) - model) ** 2, axis=2))


def _refine(vals, k, cols):
    """Sub-pixel 50 % crossing near the coarse edge index k (first sample outside) of each
    column of `vals` (samples walking outward): local contrast from 3-5 samples inside."""
    n = vals.shape[0]
    idx = np.clip(k[None, :] + np.arange(-5, 3)[:, None], 0, n - 1)
    w = vals[idx, cols[None, :]]
    lt = 0.5 * np.median(w[:3], axis=0)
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
    return c_start + step * float(_refine(vals[:, None], np.array([k]), np.array([0]))[0])


def detect_aircraft(image, *, fuselage_length_m: float, fuselage_diameter_m: float,
                    reference_station_m: float, camera=None, region=None,
                    nose_direction=None, min_length_px: float = 40.0) -> AircraftDetection:
    """Find the aircraft against the sky and the image of its reference point.

    Parameters
    ----------
    image : ndarray (H, W, 3) uint8, RGB
    fuselage_length_m, fuselage_diameter_m, reference_station_m : float [m]
    camera : CameraModel or site camera, optional
        With the refined orientation: restricts the search to the sky above the horizon and
        makes the reference point perspective-correct.
    region : ndarray (H, W) bool, optional
        Where to search (overrides the camera's horizon).
    nose_direction : float, optional
        Sign of the image u-component from tail to nose, when known (+1: nose right).
    min_length_px : float
        Shorter silhouettes are not the aircraft [px]. The fuselage must look at least
        about 12 px thick for its edges to be measured.

    Returns
    -------
    AircraftDetection
    """
    img = np.asarray(image)
    if img.ndim != 3 or img.shape[2] != 3:
        raise ValueError(f"image must be (H, W, 3) RGB, got shape {img.shape}")
    if not (fuselage_length_m > 0 and 0 < fuselage_diameter_m < fuselage_length_m):
        raise ValueError(f"fuselage_length_m, fuselage_diameter_m must be 0 < d < l, got "
                         f"{fuselage_length_m!r}, {fuselage_diameter_m!r}")
    if not 0 <= reference_station_m <= fuselage_length_m:
        raise ValueError(f"reference_station_m must be within [0, fuselage_length_m], "
                         f"got {reference_station_m!r}")
    h, w = img.shape[:2]
    cam = as_camera(camera) if camera is not None else None
    f = max(1, w // 684)
    small = cv2.resize(img, (w // f, h // f), interpolation=cv2.INTER_AREA)
    sh, sw = small.shape[:2]
    if region is not None:
        reg = np.asarray(region, bool)
        if reg.shape != (h, w):
            raise ValueError(f"region must have the image's shape {(h, w)}, got {reg.shape}")
        sky = cv2.resize(reg.astype(np.uint8), (sw, sh), interpolation=cv2.INTER_NEAREST) > 0
    elif cam is not None:                     # elevation on a sparse grid, interpolated
        g = 8
        vv, uu = np.mgrid[0:sh + g:g, 0:sw + g:g]
        d = cam.unproject(np.stack([(uu + 0.5) * f - 0.5, (vv + 0.5) * f - 0.5], -1))
        elev = np.nan_to_num(d[..., 2], nan=-1.0).astype(np.float32)
        elev = cv2.resize(elev, (elev.shape[1] * g, elev.shape[0] * g),
                          interpolation=cv2.INTER_LINEAR)
        off = (g - 1) // 2
        sky = elev[off:off + sh, off:off + sw] > np.sin(np.radians(0.15))
    else:
        sky = np.ones((sh, sw), bool)
    if sky.sum() < 100:
        return _not_found("no sky in the image to see the aircraft against")
    diff = _diff(small, sky_model(small, sky))
    noise = 1.4826 * float(np.median(np.abs(diff[sky] - np.median(diff[sky])))) + 0.5
    coarse = (diff > max(25.0, 6.0 * noise)) & sky
    coarse = cv2.morphologyEx(coarse.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3)))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(coarse, connectivity=8)
    if n < 2:
        return _not_found("no aircraft found against the sky")
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, bw, bh = stats[best, :4]
    if max(bw, bh) * f < min_length_px:
        return _not_found(f"no aircraft found against the sky (largest blob "
                          f"{max(bw, bh) * f} px)")
    pad = max(10, int(0.15 * max(bw, bh) * f))
    u0, v0 = max(x * f - pad, 0), max(y * f - pad, 0)
    u1, v1 = min((x + bw) * f + pad, w), min((y + bh) * f + pad, h)
    if x == 0 or y == 0 or x + bw >= sw or y + bh >= sh:
        return _not_found("aircraft cut by the image border")
    crop = img[v0:v1, u0:u1].astype(np.float32)
    cu0, cv0 = u0 // f, v0 // f
    cu1, cv1 = -(-u1 // f), -(-v1 // f)
    blob = cv2.resize((labels[cv0:cv1, cu0:cu1] == best).astype(np.uint8),
                      ((cu1 - cu0) * f, (cv1 - cv0) * f), interpolation=cv2.INTER_NEAREST)
    blob = blob[v0 - cv0 * f:v1 - cv0 * f, u0 - cu0 * f:u1 - cu0 * f]
    blob = cv2.dilate(blob, np.ones((2 * f + 5, 2 * f + 5), np.uint8)) > 0
    dcrop = _diff(crop, sky_model(crop, ~blob))
    ring = dcrop[~blob]
    noise = 1.4826 * float(np.median(np.abs(ring - np.median(ring)))) + 0.5
    thr0 = max(20.0, 6.0 * noise)
    contrast = float(np.median(dcrop[blob & (dcrop > thr0)])) if np.any(
        blob & (dcrop > thr0)) else thr0
    thr = max(thr0, 0.25 * contrast)
    mask = ndimage.binary_fill_holes(cv2.morphologyEx((dcrop > thr).astype(np.uint8),
                                                      cv2.MORPH_CLOSE, np.ones((3, 3))))
    lab, nl = ndimage.label(mask)
    if nl == 0:
        return _not_found("no aircraft found against the sky")
    mask = lab == 1 + int(np.argmax(ndimage.sum(mask, lab, range(1, nl + 1))))
    return _measure(dcrop, mask, thr, (u0, v0, u1, v1), cam, fuselage_length_m,
                    fuselage_diameter_m, reference_station_m, nose_direction)


def _measure(dcrop, mask, thr, bbox, cam, length_m, diam_m, ref_m, nose_direction):
    u0, v0 = bbox[:2]
    vv, uu = np.nonzero(mask)
    m = np.array([uu.mean(), vv.mean()])
    _, evecs = np.linalg.eigh(np.cov(np.stack([uu, vv])))
    e = evecs[:, 1] * (1.0 if evecs[0, 1] >= 0 else -1.0)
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
            return _not_found("no fuselage found in the silhouette")
        expected = np.nanmax(np.where(good, np.arange(size), np.nan)) - np.nanmin(
            np.where(good, np.arange(size), np.nan))
        expected *= diam_m / length_m
        hist, edges = np.histogram(width[good], bins=np.arange(0.5 * expected, 2.0 * expected
                                                                + 2, 1.0))
        if hist.sum() == 0:
            return _not_found("no fuselage of the expected diameter in the silhouette")
        k = int(np.argmax(hist))
        diam_px = float(np.median(width[good & (width >= edges[k] - 1) & (width < edges[k + 1]
                                                                         + 1)]))
        cols = np.nonzero(good & (np.abs(width - diam_px) < max(1.0, 0.04 * diam_px)))[0]
        if len(cols) < 8:
            return _not_found("too little of the fuselage is visible")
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
        return _not_found("the fuselage axis leaves the silhouette at its centre")
    right, left = _tip(band, inside[r0], c0, +1), _tip(band, inside[r0], c0, -1)
    if right is None or left is None:
        return _not_found("aircraft cut by the crop")
    # The tail is the end where the silhouette reaches high above the axis (the fin).
    up = -1 if nvec[1] > 0 else 1                       # row direction of image-up
    height_up = _reach(inside, r0, up)
    span = right - left
    lo = height_up[int(left):int(left + 0.3 * span)].max(initial=0)
    hi = height_up[int(right - 0.3 * span):int(right) + 1].max(initial=0)
    nose_right = lo > hi
    if nose_direction is not None:
        nose_right = (np.sign(nose_direction) * e[0]) > 0
    c_nose, c_tail = (right, left) if nose_right else (left, right)
    nose = m + (c_nose - c0) * e + [u0, v0]
    tail = m + (c_tail - c0) * e + [u0, v0]
    axis_dir = (nose - tail) / np.linalg.norm(nose - tail)
    length_px = float(np.linalg.norm(nose - tail))
    perp = np.array([-axis_dir[1], axis_dir[0]])
    s_along = float(np.hypot(TIP_STD[0], TIP_STD[1] * length_px))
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
                             (int(bbox[0]), int(bbox[1]), int(bbox[2]), int(bbox[3])), mask)


def _reach(inside, r0, up):
    """Per column, the farthest silhouette row from the axis row r0 towards image-up."""
    sub = inside[r0::-1] if up < 0 else inside[r0:]
    far = sub.shape[0] - 1 - np.argmax(sub[::-1], axis=0)
    return np.where(sub.any(axis=0), far, 0)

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
from flyby.crosschecks import DIAMETER_RATIO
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
#: Seen at an angle other than from the side, the outline of a rounded nose or tail cone
#: is off its tip on the axis: a standard deviation of this fraction of the apparent
#: diameter times the cosine of the angle between the line of sight and the axis is added
#: along the axis (rendered oblique views at 35-55 deg: tips 1-2 px off for a fuselage
#: 18 px thick).
TIP_OBLIQUE = 0.12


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
    nose_evidence : str   what told the nose from the tail: ``fin``, ``taper`` (the tail
        cone's, seen from the side), ``fin and taper``, ``direction of flight``, or
        ``ambiguous: ...`` (then the nose is a guess, to be settled by the pass).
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
    nose_evidence: str = ""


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
                    nose_direction=None, min_length_px: float = 40.0,
                    predicted_px=None) -> AircraftDetection:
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
    predicted_px : array_like (2,), optional
        Where the reference point is expected (from the other camera of the pass, or the
        flight log) [px]: with a camera, only candidates within about one fuselage length
        of it are considered, the nearest preferred.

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
    if cam is not None and region is None:
        return _detect_with_geometry(img, small, f, cam, fuselage_length_m,
                                     fuselage_diameter_m, reference_station_m, nose_direction,
                                     min_length_px, predicted_px)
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
    if x == 0 or y == 0 or x + bw >= sw or y + bh >= sh:
        return _not_found("aircraft cut by the image border")
    return _fine(img, labels == best, f, (x, y, bw, bh), cam, fuselage_length_m,
                 fuselage_diameter_m, reference_station_m, nose_direction, None)


def _fine(img, blob_small, f, box, cam, length_m, diam_m, ref_m, nose_direction, axis0,
          local: bool = False, diam_px: float = np.nan, rows: bool = False):
    """Silhouette in the full-resolution crop about the coarse blob, then :func:`_measure`.
    `local`: the background is a median of the crop (clutter: treeline, clouds) instead of
    the smooth sky model; where that is not smooth, inpainted under the aircraft from
    around it (Telea's), or with `rows` carried along the rows (:func:`_row_background`)."""
    h, w = img.shape[:2]
    x, y, bw, bh = box
    pad = max(10, int(0.15 * max(bw, bh) * f))
    tall = max(bh, 0.4 * bw) * f               # the aircraft's height in the image, at least
    pad_v = pad if not local else max(pad, int(0.5 * tall))
    u0, v0 = max(x * f - pad, 0), max(y * f - pad_v, 0)
    u1, v1 = min((x + bw) * f + pad, w), min((y + bh) * f + pad_v, h)
    crop_u8 = img[v0:v1, u0:u1]
    crop = crop_u8.astype(np.float32)
    cu0, cv0 = u0 // f, v0 // f
    cu1, cv1 = -(-u1 // f), -(-v1 // f)
    sub = blob_small[cv0:cv1, cu0:cu1].astype(np.uint8)
    blob = cv2.resize(sub, (sub.shape[1] * f, sub.shape[0] * f),
                      interpolation=cv2.INTER_NEAREST)
    blob = blob[v0 - cv0 * f:v1 - cv0 * f, u0 - cu0 * f:u1 - cu0 * f]
    blob = cv2.dilate(blob, np.ones((2 * f + 5, 2 * f + 5), np.uint8)) > 0
    dcrop = _diff(crop, sky_model(crop, ~blob))
    clutter = False
    if local:
        ring = dcrop[~blob]
        noise = 1.4826 * float(np.median(np.abs(ring - np.median(ring)))) + 0.5
        if np.mean(ring > max(20.0, 6.0 * min(noise, 3.0))) > 0.02:    # not a smooth sky
            # the background under the blob inpainted from around it (the treeline's edge
            # and bands carried on), the fuselage's difference from it
            hole = blob
            if np.isfinite(diam_px):          # the whole fuselage, even a dark belly
                kv = int(1.2 * diam_px) | 1
                hole = cv2.dilate(blob.astype(np.uint8), np.ones((kv, 5), np.uint8)) > 0
            dcrop = _diff(crop, _row_background(crop_u8, hole) if rows
                          else _inpainted_background(crop_u8, hole))
            clutter = True
    ring = dcrop[~blob]
    noise = 1.4826 * float(np.median(np.abs(ring - np.median(ring)))) + 0.5
    thr0 = max(12.0 if clutter else 20.0, 6.0 * noise)
    contrast = float(np.median(dcrop[blob & (dcrop > thr0)])) if np.any(
        blob & (dcrop > thr0)) else thr0
    thr = max(thr0, 0.25 * contrast)
    mask = ndimage.binary_fill_holes(cv2.morphologyEx((dcrop > thr).astype(np.uint8),
                                                      cv2.MORPH_CLOSE, np.ones((3, 3))))
    lab, nl = ndimage.label(mask)
    if nl == 0:
        return _not_found("no aircraft found against the sky")
    if local:            # the component the coarse blob found, not the largest one
        overlap = ndimage.sum(blob, lab, range(1, nl + 1))
        mask = lab == 1 + int(np.argmax(overlap))
    else:
        mask = lab == 1 + int(np.argmax(ndimage.sum(mask, lab, range(1, nl + 1))))
    low = ndimage.binary_fill_holes(dcrop > max(0.8 * thr0, 0.1 * contrast))
    lab_low, _ = ndimage.label(low | mask)
    ids = np.unique(lab_low[mask])
    mask_low = np.isin(lab_low, ids[ids > 0])
    side = None
    if cam is not None:
        d = cam.unproject(np.array([0.5 * (u0 + u1), 0.5 * (v0 + v1)]))
        side = float(np.degrees(np.arccos(min(abs(d[0]) / np.linalg.norm(d), 1.0))))
    return _measure(dcrop, mask, thr, (u0, v0, u1, v1), cam, length_m, diam_m, ref_m,
                    nose_direction, axis0, mask_low, side)


def _column_median(img_u8, k: int) -> np.ndarray:
    """Running median down each column over `k` rows (reflected at the ends), per channel
    [DN]. A step along a column (the horizon, the jagged top of a treeline) is left as it
    is; what is less than `k`/2 rows thick (the aircraft, a thin cloud) is removed."""
    k = max(3, int(k) | 1)
    a = np.ascontiguousarray(img_u8)
    if a.ndim == 2:
        a = a[..., None]
    h = a.shape[0]
    k = min(k, (2 * h - 1) | 1 if h > 1 else 1)
    r = k // 2
    pad = np.pad(a, ((r, r), (0, 0), (0, 0)), mode="reflect") if r else a
    win = np.lib.stride_tricks.sliding_window_view(pad, k, axis=0)   # (h, w, c, k)
    return np.partition(win, r, axis=-1)[..., r].astype(np.float32)


def _inpainted_background(crop_u8, blob):
    """Background of a crop where `blob` (dilated a little more) hides it, inpainted from
    the pixels around (Telea's method), elsewhere the crop itself [DN]."""
    hole = cv2.dilate(blob.astype(np.uint8), np.ones((7, 7), np.uint8))
    return cv2.inpaint(np.ascontiguousarray(crop_u8), hole, 5,
                       cv2.INPAINT_TELEA).astype(np.float32)


def _row_background(crop_u8, blob, side_px: int = 6):
    """Background of a crop where `blob` (dilated a little more) hides it, elsewhere the
    crop itself [DN]: along each row, the straight line between the medians of `side_px`
    pixels left and right of the hole (each a median over 5 rows). The scene behind a
    flyby is layered along the horizon (sky gradient, haze over the treeline, the
    treeline, the ground), so a row carries it across; an inpainting from all around
    (Telea's) brings the haze band under the fuselage up into its belly, which then stands
    out as part of the aircraft."""
    hole = cv2.dilate(blob.astype(np.uint8), np.ones((7, 7), np.uint8)) > 0
    out = crop_u8.astype(np.float32)
    h, w = hole.shape
    rows = np.nonzero(hole.any(axis=1))[0]
    if rows.size == 0:
        return out
    ends = np.zeros((rows.size, 2), int)
    sides = np.full((rows.size, 2, out.shape[2]), np.nan, np.float32)
    for k, r in enumerate(rows):
        cols = np.nonzero(hole[r])[0]
        a, b = int(cols[0]), int(cols[-1])
        ends[k] = a, b
        if a > 0:
            sides[k, 0] = np.median(out[r, max(a - side_px, 0):a], axis=0)
        if b < w - 1:
            sides[k, 1] = np.median(out[r, b + 1:min(b + 1 + side_px, w)], axis=0)
    # each side's value a median over 5 rows: one noisy row would stand out as a streak
    pad = np.pad(sides, ((2, 2), (0, 0), (0, 0)), mode="edge")
    sides = np.nanmedian(np.stack([pad[i:i + rows.size] for i in range(5)]), axis=0)
    for k, r in enumerate(rows):
        a, b = ends[k]
        lv, rv = sides[k]
        if not np.all(np.isfinite(lv)):
            lv = rv
        if not np.all(np.isfinite(rv)):
            rv = lv
        if not np.all(np.isfinite(lv)):
            continue
        t = (np.arange(a, b + 1) - (a - 0.5)) / (b - a + 2.0)
        out[r, a:b + 1] = lv[None, :] + t[:, None] * (rv - lv)[None, :]
    return out


def _median_background(crop_u8, size_px):
    """Background of a crop: the running median down the columns over about twice the
    aircraft's height in the image (`size_px`), computed at most 160 rows tall."""
    h, w = crop_u8.shape[:2]
    k = 2.2 * size_px + 5
    red = max(1, int(np.ceil(k / 161)))
    if red > 1:
        small = cv2.resize(crop_u8, (max(w // red, 1), max(h // red, 1)),
                           interpolation=cv2.INTER_AREA)
        bg = _column_median(small, k / red)
        return cv2.resize(bg, (w, h), interpolation=cv2.INTER_LINEAR)
    return _column_median(crop_u8, k)


def expected_fuselage_px(cam, uv, length_m: float, diam_m: float, y_m: float = 0.0):
    """Apparent length and diameter [px] and image direction (unit, tail to nose for flight
    towards +x) of a fuselage parallel to the runway where the ray through `uv` meets the
    vertical plane ``y = y_m``; NaN where it does not (behind the camera)."""
    d = cam.unproject(np.asarray(uv, float))
    nan = (np.nan, np.nan, np.full(2, np.nan))
    if abs(d[1]) < 1e-9:
        return nan
    t = (y_m - cam.position_m[1]) / d[1]
    if t <= 0:
        return nan
    p = cam.position_m + t * d
    ends = cam.project(np.array([p - [length_m / 2, 0, 0], p + [length_m / 2, 0, 0]]))
    if not np.all(np.isfinite(ends)):
        return nan
    v = ends[1] - ends[0]
    rng = float(np.linalg.norm(p - cam.position_m))
    return float(np.linalg.norm(v)), 0.5 * (cam.fx + cam.fy) * diam_m / rng, \
        v / np.linalg.norm(v)


#: Candidate silhouettes are searched at these multiples of the lowest threshold.
_LEVELS = (1.0, 1.8, 3.2, 5.6)


def _search_region(cam, f, sh, sw, max_lateral_m=60.0):
    """Pixels (reduced image) whose ray passes more than 1.5 m above the ground where it
    crosses the far side of the strip a flyby may use (``y = max_lateral_m``)."""
    g = 8
    vv, uu = np.mgrid[0:sh + g:g, 0:sw + g:g]
    d = cam.unproject(np.stack([(uu + 0.5) * f - 0.5, (vv + 0.5) * f - 0.5], -1))
    d = np.nan_to_num(d, nan=0.0)
    c = cam.position_m
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[..., 1] > 1e-6, (max_lateral_m - c[1]) / d[..., 1], np.inf)
        z = np.where(np.isfinite(t), c[2] + t * d[..., 2], np.where(d[..., 2] > 0, 1e3, -1e3))
    z = cv2.resize(np.clip(z, -1e3, 1e3).astype(np.float32), (z.shape[1] * g, z.shape[0] * g),
                   interpolation=cv2.INTER_LINEAR)
    off = (g - 1) // 2
    return z[off:off + sh, off:off + sw] > 1.5


def _candidate(labels, k, stats, f, cam, length_m, diam_m, dsmall, grad, sw, sh):
    """Shape evidence of component `k`: a dict, with ``reject`` saying why it is not the
    aircraft (empty when it may be)."""
    x, y, bw, bh, area = stats[k]
    sub = labels[y:y + bh, x:x + bw] == k
    vv, uu = np.nonzero(sub)
    uu, vv = uu + x, vv + y
    c_small = np.array([uu.mean(), vv.mean()])
    uv = (c_small + 0.5) * f - 0.5
    lp, dp, dirp = expected_fuselage_px(cam, uv, length_m, diam_m)
    out = dict(k=k, box=(x, y, bw, bh), area=int(area), centre=uv, axis=dirp, reject="",
               cut=bool(x == 0 or y == 0 or x + bw >= sw or y + bh >= sh))
    if not np.isfinite(lp):
        out["reject"] = "not where a flyby can be"
        return out
    along = (uu - c_small[0]) * dirp[0] + (vv - c_small[1]) * dirp[1]
    across = -(uu - c_small[0]) * dirp[1] + (vv - c_small[1]) * dirp[0]
    length = (np.percentile(along, 99.5) - np.percentile(along, 0.5) + 1.0) * f
    thick = (np.percentile(across, 99) - np.percentile(across, 1) + 1.0) * f
    # thickness of the body: the median width over the middle half of the length
    mid = np.abs(along) < 0.25 * length / f
    body = thick if mid.sum() < 3 else (np.percentile(across[mid], 95)
                                        - np.percentile(across[mid], 5) + 1.0) * f
    inside = dsmall[labels == k]
    edge = cv2.morphologyEx(sub.astype(np.uint8), cv2.MORPH_GRADIENT, np.ones((3, 3))) > 0
    ge = grad[y:y + bh, x:x + bw][edge]
    sharp = float(np.mean(ge) / max(np.median(inside), 1.0)) if ge.size else 0.0
    out.update(length=length, thick=thick, body=body, lp=lp, dp=dp, sharp=sharp,
               contrast=float(np.median(inside)),
               r_len=length / lp, r_body=body / max(dp, 1e-6))
    if out["r_len"] > 1.6:
        out["reject"] = f"{length:.0f} px long, {lp:.0f} px expected (too long)"
    elif out["r_len"] < (0.3 if out["cut"] else 0.55):
        out["reject"] = f"{length:.0f} px long, {lp:.0f} px expected (too short)"
    elif out["r_body"] < 0.4:
        out["reject"] = f"{body:.0f} px thick, {dp:.0f} px expected (too thin)"
    elif thick > 0.75 * lp + 2 * f:
        out["reject"] = f"{thick:.0f} px across for {lp:.0f} px long (not a fuselage)"
    elif sharp < 0.12:
        out["reject"] = f"soft edges (sharpness {sharp:.2f}: a cloud?)"
    return out


def _cut_aircraft(c) -> bool:
    """A candidate at the image border that looks like part of the aircraft: sharp, as
    thick as the fuselage, not too long."""
    return bool(c["cut"] and not c["reject"] and c["sharp"] >= 0.18 and c["r_body"] >= 0.7)


def _detect_with_geometry(img, small, f, cam, length_m, diam_m, ref_m, nose_direction,
                          min_length_px, predicted_px=None):
    """The aircraft among the candidate silhouettes by shape evidence (issue 13): the size a
    fuselage of the declared dimensions has where the pass geometry puts it, the direction
    of the runway, sharp edges; against a local median background, so that clouds, the
    treeline and the ground do not pass for the aircraft."""
    sh, sw = small.shape[:2]
    region = _search_region(cam, f, sh, sw)
    if region.sum() < 100:
        return _not_found("no part of the image where a flyby can be seen")
    vs = np.nonzero(region.any(axis=1))[0]
    us = np.nonzero(region.any(axis=0))[0]
    centre = np.array([us.mean(), vs.mean()]) * f
    lp, _, _ = expected_fuselage_px(cam, centre, length_m, diam_m)
    if not np.isfinite(lp):
        lp = 0.1 * img.shape[1]
    pred = None
    if predicted_px is not None:
        pred = np.asarray(predicted_px, float)
        lp_pred, _, _ = expected_fuselage_px(cam, pred, length_m, diam_m)
        if np.isfinite(lp_pred):
            lp = lp_pred
        yy, xx = np.mgrid[0:sh, 0:sw]
        near = np.hypot((xx + 0.5) * f - 0.5 - pred[0], (yy + 0.5) * f - 0.5 - pred[1])
        region = region & (near < 1.2 * lp)
        if region.sum() < 20:
            return _not_found("no aircraft found where the other camera puts it")
    half = cv2.resize(small, (max(sw // 2, 1), max(sh // 2, 1)), interpolation=cv2.INTER_AREA)
    bg = cv2.resize(_column_median(half, 0.45 * lp / f + 3), (sw, sh),
                    interpolation=cv2.INTER_LINEAR)           # at half size: 8 times faster
    dsmall = _diff(small, bg)
    grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY).astype(np.float32)
    grad = np.hypot(cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3),
                    cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3)) / 8.0
    vals = dsmall[region]
    noise = 1.4826 * float(np.median(np.abs(vals - np.median(vals)))) + 0.5
    base = max(10.0, 5.0 * noise)
    cands, seen = [], set()
    for level in _LEVELS:
        mask = ((dsmall > base * level) & region).astype(np.uint8)
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((3, 3), np.uint8))
        n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        for k in range(1, n):
            x, y, bw, bh, area = stats[k]
            if max(bw, bh) * f < 0.3 * min_length_px or area < 6:
                continue
            key = (x // 2, y // 2, bw // 2, bh // 2)
            if key in seen:
                continue
            seen.add(key)
            c = _candidate(labels, k, stats, f, cam, length_m, diam_m, dsmall, grad, sw, sh)
            c["labels"], c["level"] = labels, level
            cands.append(c)
    good = [c for c in cands if not c["reject"] and not c["cut"]]
    if not good:
        cut = [c for c in cands if _cut_aircraft(c)]
        if cut:
            return _not_found("aircraft cut by the image border")
        near = sorted((c for c in cands if "r_len" in c),
                      key=lambda c: abs(np.log(c["r_len"])))[:2]
        why = "; ".join(c["reject"] for c in near)
        return _not_found("no aircraft found" + (f" (nearest candidates: {why})" if why
                                                 else ""))

    def score(c):
        near = 0.0 if pred is None else np.linalg.norm(c["centre"] - pred) / (0.15 * c["lp"])
        return abs(np.log(c["r_len"])) / 0.2 + abs(np.log(c["r_body"])) / 0.3 \
            - min(c["sharp"], 0.6) / 0.2 + 0.5 * np.log(c["level"]) + near

    first = None
    for best in sorted(good, key=score)[:3]:     # the best candidate that measures
        args = (img, best["labels"] == best["k"], f, best["box"], cam, length_m, diam_m,
                ref_m, nose_direction, best["axis"])
        det = _fine(*args, local=True, diam_px=best["dp"])
        if det.found and _too_thick(cam, det, length_m, diam_m):
            # the haze over a treeline brought under the belly by the inpainting: the
            # background carried along the rows instead, kept if it gives a fuselage as
            # thick as declared
            again = _fine(*args, local=True, diam_px=best["dp"], rows=True)
            if again.found and not _too_thick(cam, again, length_m, diam_m):
                det = again
        if det.found:
            return det
        first = first or det.message
    if any(_cut_aircraft(c) for c in cands):
        return _not_found("aircraft cut by the image border")
    return _not_found(f"no aircraft found (the likeliest candidate: {first})")


def _too_thick(cam, det, length_m, diam_m) -> bool:
    """Whether the fuselage of `det` is thicker than a credible detection's
    (:data:`flyby.crosschecks.DIAMETER_RATIO`) at the range its length gives."""
    try:
        n3, t3, _ = fuselage_from_endpoints(cam, det.nose_px, det.tail_px, length_m)
    except ValueError:
        return False
    rng = float(np.linalg.norm(0.5 * (n3 + t3) - cam.position_m))
    if not (rng > 0 and np.isfinite(det.diameter_px)):
        return False
    return det.diameter_px > DIAMETER_RATIO[1] * 0.5 * (cam.fx + cam.fy) * diam_m / rng


def _measure(dcrop, mask, thr, bbox, cam, length_m, diam_m, ref_m, nose_direction,
             axis0=None, mask_low=None, side_angle_deg=None):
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
    rise = max(_rise(band, right, left), _rise(band, left, right))
    if rise > max(5.0, 0.5 * diam_px):
        return _not_found(f"no aircraft found sharp enough to measure: its tips fade over "
                          f"{rise:.0f} px (motion blur?)")
    # The tail is the end where the silhouette reaches high above the axis (the fin; seen
    # on a mask of lower threshold: a white fin against a hazy sky has little contrast).
    up = -1 if nvec[1] > 0 else 1                       # row direction of image-up
    span = right - left
    inside_low = inside
    if mask_low is not None:
        inside_low = cv2.warpAffine(mask_low.astype(np.float32), mat, (size, size),
                                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP) > 0.5
    height_up = _reach(inside_low, r0, up)
    lo = height_up[int(left):int(left + 0.3 * span)].max(initial=0)
    hi = height_up[int(right - 0.3 * span):int(right) + 1].max(initial=0)
    fin_known = abs(hi - lo) > 0.08 * span
    fin_right = hi > lo
    # The nose is blunt, the tail cone tapers: below the axis (away from the fin) the
    # silhouette is deeper near the nose tip than near the tail tip; seen from the side
    # only (obliquely, the nearer end looks the bigger).
    depth = _reach(inside, r0, -up)
    ends = []
    for a, b in ((left + 0.02 * span, left + 0.1 * span),
                 (right - 0.1 * span, right - 0.02 * span)):
        seg = depth[max(int(a), 0):max(int(b), int(a) + 1)]
        ends.append(float(np.median(seg)) if seg.size else np.nan)
    side_view = side_angle_deg is None or side_angle_deg > 70.0
    taper_known = bool(side_view and np.all(np.isfinite(ends))
                       and max(ends) > 1.25 * max(min(ends), 0.5))
    taper_right = ends[1] > ends[0]
    evidence = "direction of flight"
    if nose_direction is not None:
        nose_right = (np.sign(nose_direction) * e[0]) > 0
    elif fin_known and taper_known and fin_right == taper_right:
        nose_right, evidence = taper_right, "ambiguous: the fin stands at the blunt end"
    elif fin_known or taper_known:
        nose_right = (not fin_right) if fin_known else taper_right
        evidence = " and ".join(n for n, k in (("fin", fin_known), ("taper", taper_known))
                                if k)
    else:
        nose_right = taper_right
        evidence = "ambiguous: neither the fin nor the taper of the tail cone tells them apart"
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


def _reach(inside, r0, up):
    """Per column, the farthest silhouette row from the axis row r0 towards image-up."""
    sub = inside[r0::-1] if up < 0 else inside[r0:]
    far = sub.shape[0] - 1 - np.argmax(sub[::-1], axis=0)
    return np.where(sub.any(axis=0), far, 0)

"""The background behind the aircraft in a tower photograph, to tell the aircraft from it.

* :func:`sky_model`: a smooth sky (polynomial in u and v per colour channel), fitted
  robustly where there is no aircraft;
* :func:`column_median`: a running median down each column, which keeps the horizon and the
  jagged top of a treeline and removes what is thinner (the aircraft, a thin cloud);
* :func:`inpainted_background`, :func:`row_background`: the background under the aircraft
  filled from around it (Telea's inpainting) or carried along the rows (a scene layered
  along the horizon);
* :func:`colour_difference`: how far each pixel is from a background [DN].

Images in, images out (scikit-image's conventions: (row, col) arrays).
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["sky_model", "colour_difference", "column_median", "inpainted_background",
           "row_background"]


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


def colour_difference(img, model) -> np.ndarray:
    """Euclidean distance [DN] of each pixel of `img` (H, W, C) from `model` (H, W, C)."""
    return np.sqrt(np.sum((np.asarray(img, np.float32) - model) ** 2, axis=2))


def column_median(img_u8, k: float) -> np.ndarray:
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


def inpainted_background(crop_u8, blob):
    """Background of a crop where `blob` (dilated a little more) hides it, inpainted from
    the pixels around (Telea's method), elsewhere the crop itself [DN]."""
    hole = cv2.dilate(blob.astype(np.uint8), np.ones((7, 7), np.uint8))
    return cv2.inpaint(np.ascontiguousarray(crop_u8), hole, 5,
                       cv2.INPAINT_TELEA).astype(np.float32)


def row_background(crop_u8, blob, side_px: int = 6):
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


"""Candidate silhouettes of the aircraft in a tower photograph, and their shape evidence.

The reduced image is compared with a running median down its columns
(:func:`flyby.photogrammetry.sky_background.column_median`: the horizon and the treeline stay, what
is thinner than the aircraft goes) and thresholded at several levels
(:func:`segment_candidates`); each connected component is measured against the fuselage of
the declared dimensions where the pass geometry puts it (:func:`expected_fuselage_px`):
its length and body thickness along the runway's direction in the image, and the sharpness
of its edges (:func:`candidate_evidence`: a cloud is soft, the treeline too long or too
thick). :func:`candidate_score` ranks those that may be the aircraft.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from flyby.photogrammetry.sky_background import colour_difference, column_median

__all__ = ["LEVELS", "ReducedImage", "expected_fuselage_px", "search_region",
           "segment_candidates", "candidate_evidence", "candidate_score", "cut_aircraft"]


@dataclass(frozen=True)
class ReducedImage:
    """What the candidates are measured on in the reduced image.

    Attributes
    ----------
    difference : ndarray (sh, sw)
        Colour difference from the running column median [DN].
    gradient : ndarray (sh, sw)
        Grey-level gradient magnitude (Sobel, over 8) [DN/px].
    reduction : int
        Full-resolution px per reduced px.
    """

    difference: np.ndarray
    gradient: np.ndarray
    reduction: int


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
LEVELS = (1.0, 1.8, 3.2, 5.6)


def search_region(cam, f, sh, sw, max_lateral_m=60.0):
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


def segment_candidates(small, f, cam, region, lp, length_m, diam_m, min_length_px):
    """The candidate silhouettes of the reduced image `small` (reduction `f`) within
    `region`, at each of :data:`LEVELS`, for a fuselage about `lp` px long: a list of the
    dicts of :func:`candidate_evidence`, each with its ``labels`` image and ``level``."""
    sh, sw = small.shape[:2]
    half = cv2.resize(small, (max(sw // 2, 1), max(sh // 2, 1)), interpolation=cv2.INTER_AREA)
    bg = cv2.resize(column_median(half, 0.45 * lp / f + 3), (sw, sh),
                    interpolation=cv2.INTER_LINEAR)           # at half size: 8 times faster
    dsmall = colour_difference(small, bg)
    grey = cv2.cvtColor(small, cv2.COLOR_RGB2GRAY).astype(np.float32)
    grad = np.hypot(cv2.Sobel(grey, cv2.CV_32F, 1, 0, ksize=3),
                    cv2.Sobel(grey, cv2.CV_32F, 0, 1, ksize=3)) / 8.0
    vals = dsmall[region]
    noise = 1.4826 * float(np.median(np.abs(vals - np.median(vals)))) + 0.5
    base = max(10.0, 5.0 * noise)
    reduced = ReducedImage(dsmall, grad, f)
    cands, seen = [], set()
    for level in LEVELS:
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
            c = candidate_evidence(labels, k, stats, reduced, cam, length_m, diam_m)
            c["labels"], c["level"] = labels, level
            cands.append(c)
    return cands


def candidate_score(c, pred=None) -> float:
    """Rank of candidate `c` (lower is likelier the aircraft): its length and body thickness
    against the expected ones, its sharpness, its threshold level, and its distance from the
    predicted reference point `pred` [px] where there is one."""
    near = 0.0 if pred is None else np.linalg.norm(c["centre"] - pred) / (0.15 * c["lp"])
    return abs(np.log(c["r_len"])) / 0.2 + abs(np.log(c["r_body"])) / 0.3 \
        - min(c["sharp"], 0.6) / 0.2 + 0.5 * np.log(c["level"]) + near


def candidate_evidence(labels, k, stats, reduced: ReducedImage, cam, length_m, diam_m):
    """Shape evidence of component `k` (of `labels`, `stats` from
    ``cv2.connectedComponentsWithStats`` on the reduced image `reduced`) for a fuselage of
    `length_m`, `diam_m`: a dict, with ``reject`` saying why it is not the aircraft (empty
    when it may be)."""
    f, dsmall, grad = reduced.reduction, reduced.difference, reduced.gradient
    sh, sw = dsmall.shape[:2]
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


def cut_aircraft(c) -> bool:
    """A candidate at the image border that looks like part of the aircraft: sharp, as
    thick as the fuselage, not too long."""
    return bool(c["cut"] and not c["reject"] and c["sharp"] >= 0.18 and c["r_body"] >= 0.7)

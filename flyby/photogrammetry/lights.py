"""Marker and edge lights: detection with sub-pixel centroids, and robust matching.

Detection: a difference of Gaussians matched to the point-spread function keeps what is
small and bright; a threshold, connected components on a 4x max-pooled mask (fast on 20 MP),
and for every compact candidate an intensity-weighted centroid in a window centred on it,
after subtracting a local background (row + column median polish with the blob masked: it
follows gradients and the runway edge beside an edge light), with weights above a fraction
of the peak (thresholded centre of gravity: unbiased for symmetric blobs; saturated pixels
get one common level). Spots cut by the image border are flagged and not used.

Matching: rays of the surveyed lights from the known projection centre and rays of the spots
are related by a rotation, which preserves angles between rays. Pairs of lights and pairs of
spots with the same angle propose rotations (triad of the two rays); a rotation within
`max_rotation_deg` of the first guess that brings most lights onto spots wins. Then the
orientation is refined (:mod:`flyby.photogrammetry.pose`), lights are re-assigned by the Hungarian
method within a gate, and the worst outlier is dropped while its residual is large.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy.optimize import linear_sum_assignment

from flyby.photogrammetry.pose import PoseResult, refine_pose
from flyby.physics.camera import as_camera, look_at_orientation, orientation_from_rotation

__all__ = ["Spots", "LightMatch", "MatchGates", "detect_spots", "match_lights", "to_gray",
           "CENTROID_SIGMA_FLOOR_PX"]

#: Floor of the centroid standard deviation [px], from rendered photos (tests and
#: benchmarks/flyby_photogrammetry.py): the worst systematic centroid error of lights beside
#: the runway edge or on a marking, with blur and JPEG, is 0.02-0.03 px.
CENTROID_SIGMA_FLOOR_PX = 0.03


@dataclass(frozen=True)
class Spots:
    """Bright compact spots found in a photograph.

    Attributes
    ----------
    uv : ndarray (M, 2)   centroids [px], (column, row).
    flux : ndarray (M,)   background-subtracted sum [DN px^2].
    peak : ndarray (M,)   peak above background [DN].
    size_px : ndarray (M,)   RMS radius of the thresholded blob [px].
    edge : ndarray (M,) bool   window cut by the image border (centroid not trusted).
    noise_dn : float   robust noise of the difference-of-Gaussians image [DN].
    """

    uv: np.ndarray
    flux: np.ndarray
    peak: np.ndarray
    size_px: np.ndarray
    edge: np.ndarray
    noise_dn: float


@dataclass(frozen=True)
class LightMatch:
    """Surveyed lights matched to spots, and the pose refined from them.

    Attributes
    ----------
    light_index, spot_index : ndarray (K,) int   matched pairs.
    pose : PoseResult or None
    rejected_lights : ndarray int   matched at first but dropped as outliers.
    n_candidates : int   lights expected in the view.
    success : bool
    message : str
    """

    light_index: np.ndarray
    spot_index: np.ndarray
    pose: PoseResult | None
    rejected_lights: np.ndarray
    n_candidates: int
    success: bool
    message: str


def to_gray(image) -> np.ndarray:
    """uint8 gray image from an (H, W) or (H, W, 3) RGB array."""
    img = np.asarray(image)
    if img.ndim == 3 and img.shape[2] == 3:
        img = cv2.cvtColor(np.ascontiguousarray(img, dtype=np.uint8), cv2.COLOR_RGB2GRAY)
    elif img.ndim != 2:
        raise ValueError(f"image must be (H, W) or (H, W, 3), got shape {img.shape}")
    return np.ascontiguousarray(img, dtype=np.uint8)


def _centroid(gray, u, v, sigma, threshold_fraction):
    """Thresholded centroid of the blob at about (u, v), on a local background.

    The background is an additive row + column model (median polish) of the window, rows
    from the columns clear of the blob and columns from the rows clear of it: it follows
    gradients and straight steps, e.g. the runway edge right beside an edge light, which a
    plane or a median filter would not. Saturated pixels all get the same level (a clipped
    core on a step would otherwise lean to the darker side).
    """
    h, w = gray.shape
    rb = 3.0 * sigma + 1.5                          # blob mask radius
    big = int(np.ceil(rb)) + 4                      # window half-size
    iu, iv = int(round(u)), int(round(v))
    u0, u1, v0, v1 = iu - big, iu + big + 1, iv - big, iv + big + 1
    edge = u - rb < -0.5 or v - rb < -0.5 or u + rb > w - 0.5 or v + rb > h - 0.5
    u0, v0, u1, v1 = max(u0, 0), max(v0, 0), min(u1, w), min(v1, h)
    if u1 - u0 < rb + 3 or v1 - v0 < rb + 3:
        return None
    win = gray[v0:v1, u0:u1].astype(float)
    vv, uu = np.mgrid[v0:v1, u0:u1]
    blob = (uu - u) ** 2 + (vv - v) ** 2 <= rb * rb
    side = np.abs(np.arange(u0, u1) - u) > rb       # columns clear of the blob
    ends = np.abs(np.arange(v0, v1) - v) > rb       # rows clear of the blob
    if side.sum() < 2 or ends.sum() < 2:
        return None
    col = np.zeros(win.shape[1])
    for _ in range(2):                              # median polish on the clear strips
        row = np.median(win[:, side] - col[side], axis=1)
        col = np.median(win[ends] - row[ends, None], axis=0)
        col -= np.median(col[side])
    bg = row[:, None] + col[None, :]
    sub = np.where(blob, win - bg, 0.0)
    sat = blob & (win >= 250.0)                     # saturated: the plateau carries no
    if sat.any():                                   # background, give it one level
        sub[sat] = 255.0 - float(np.median(bg[blob]))
    peak = float(sub.max())
    if peak <= 0:
        return None
    wts = np.clip(sub - threshold_fraction * peak, 0.0, None)
    tot = wts.sum()
    cu, cv = (wts * uu).sum() / tot, (wts * vv).sum() / tot
    size = float(np.sqrt((wts * ((uu - cu) ** 2 + (vv - cv) ** 2)).sum() / tot))
    flux = float(np.clip(sub, 0, None).sum())
    return cu, cv, flux, peak, size, edge


def detect_spots(image, *, sigma_px: float = 1.6, threshold_dn: float | None = None,
                 max_radius_px: float | None = None, threshold_fraction: float = 0.3,
                 region=None) -> Spots:
    """Find bright compact spots (lights) with sub-pixel centroids.

    Parameters
    ----------
    image : ndarray (H, W) or (H, W, 3) uint8
    sigma_px : float
        Expected PSF standard deviation of a light [px]; sets the filter and window sizes.
    threshold_dn : float, optional
        Threshold of the difference-of-Gaussians image [DN]; default
        ``max(15, 8 x its robust noise)``.
    max_radius_px : float, optional
        Largest RMS radius of a spot [px] (default ``3 sigma_px + 2``).
    threshold_fraction : float
        Weights of the centroid start at this fraction of the peak [-].
    region : ndarray (H, W) bool, optional
        Only look where this is True.

    Returns
    -------
    Spots
    """
    if not sigma_px > 0:
        raise ValueError(f"sigma_px must be > 0, got {sigma_px!r}")
    if not 0 <= threshold_fraction < 1:
        raise ValueError(f"threshold_fraction must be in [0, 1), got {threshold_fraction!r}")
    gray = to_gray(image)
    h, w = gray.shape
    # Difference of Gaussians tuned to blobs of the PSF size (on a 2x binned image when the
    # PSF is wide enough): steps, wide stripes and the sky answer weakly; thin lines answer
    # but are elongated and rejected below.
    b = 2 if sigma_px >= 1.2 and min(h, w) >= 1000 else 1
    det = cv2.resize(gray, (w // b, h // b), interpolation=cv2.INTER_AREA) if b > 1 else gray
    s_det = sigma_px / b
    top = cv2.subtract(cv2.GaussianBlur(det, (0, 0), max(0.7 * s_det, 0.5)),
                       cv2.GaussianBlur(det, (0, 0), 2.5 * s_det), dtype=cv2.CV_16S)
    sample = top[::7, ::7].astype(float)
    noise = float(1.4826 * np.median(np.abs(sample - np.median(sample)))) + 0.5
    thr = max(15.0, 8.0 * noise) if threshold_dn is None else float(threshold_dn)
    mask = (top > thr).astype(np.uint8)
    if region is not None:
        reg = np.asarray(region, bool)
        if reg.shape != gray.shape:
            raise ValueError(f"region must have the image's shape {gray.shape}, "
                             f"got {reg.shape}")
        mask &= reg[: mask.shape[0] * b:b, : mask.shape[1] * b:b]
    f = 2                                            # pool again for connected components
    small = cv2.resize(mask * 255, (-(-mask.shape[1] // f), -(-mask.shape[0] // f)),
                       interpolation=cv2.INTER_AREA) > 0
    f *= b
    n, labels, stats, _ = cv2.connectedComponentsWithStats(small.astype(np.uint8),
                                                           connectivity=8)
    max_r = 3.0 * sigma_px + 2.0 if max_radius_px is None else float(max_radius_px)
    out = []
    for i in range(1, n):
        x, y, bw, bh = stats[i, :4]
        if max(bw, bh) * f > 8.0 * max_r + 2 * f:
            continue                            # markings, horizon, aircraft edges
        g = f // b
        sub = top[y * g:(y + bh) * g, x * g:(x + bw) * g]
        pv, pu = np.unravel_index(int(np.argmax(sub)), sub.shape)
        c = ((x * g + pu) * b + (b - 1) / 2.0, (y * g + pv) * b + (b - 1) / 2.0)
        res = None
        for _ in range(5):                     # re-centre the window on the centroid
            res = _centroid(gray, c[0], c[1], sigma_px, threshold_fraction)
            if res is None:
                break
            moved = abs(res[0] - c[0]) > 0.05 or abs(res[1] - c[1]) > 0.05
            c = (res[0], res[1])
            if not moved:
                break
        if res is None or res[4] > max_r:
            continue
        out.append(res)
    arr = np.array([r[:5] for r in out], float).reshape(-1, 5)
    return Spots(uv=arr[:, :2], flux=arr[:, 2], peak=arr[:, 3], size_px=arr[:, 4],
                 edge=np.array([r[5] for r in out], bool), noise_dn=noise)


def _triads(a, b):
    """Orthonormal frames (H, 3, 3) from ray pairs (H, 3), columns (bisector, normal, ...)."""
    e1 = a + b
    e1 /= np.linalg.norm(e1, axis=-1, keepdims=True)
    e2 = np.cross(a, b)
    e2 /= np.linalg.norm(e2, axis=-1, keepdims=True)
    return np.stack([e1, e2, np.cross(e1, e2)], axis=-1)


def _hypotheses(wr, sr, r_wc0, tol_rad, max_rot_rad, max_hyp=4000):
    """Rotations R_wc proposed by light pairs and spot pairs of equal angle."""
    i, j = np.triu_indices(len(wr), 1)
    a, b = np.triu_indices(len(sr), 1)
    aw = np.arccos(np.clip(np.sum(wr[i] * wr[j], 1), -1, 1))
    ac = np.arccos(np.clip(np.sum(sr[a] * sr[b], 1), -1, 1))
    ok = (aw > 20 * tol_rad)[:, None] & (np.abs(aw[:, None] - ac[None, :]) < tol_rad)
    li, si = np.nonzero(ok)
    if len(li) == 0:
        return np.zeros((0, 3, 3))
    first = np.argsort(np.abs(aw[li] - ac[si]), kind="stable")[:max_hyp]
    li, si = li[first], si[first]
    fw = _triads(np.concatenate([wr[i[li]], wr[j[li]]]), np.concatenate([wr[j[li]], wr[i[li]]]))
    fc = _triads(np.concatenate([sr[a[si]]] * 2), np.concatenate([sr[b[si]]] * 2))
    r = fw @ np.transpose(fc, (0, 2, 1))              # R_wc = Fw Fc^T
    ang = np.arccos(np.clip((np.einsum("hij,ij->h", r, r_wc0) - 1.0) / 2.0, -1, 1))
    return r[ang <= max_rot_rad]


def _score(cam, wr, hyps, spots_uv):
    """Per hypothesis: lights within 4 px of a spot, minus 1e-3 x their summed distance."""
    pc = np.einsum("nk,hkj->hnj", wr, hyps)            # camera-frame rays (H, N, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        pxy = pc[..., :2] / np.where(pc[..., 2:3] > 0, pc[..., 2:3], np.nan)
    pred = cam.normalized_to_pixel(pxy)
    d = np.linalg.norm(pred[:, :, None, :] - spots_uv[None, None, :, :], axis=3)
    dmin = np.min(np.where(np.isfinite(d), d, np.inf), axis=2)
    close = dmin < 4.0
    return close.sum(axis=1) - 1e-3 * np.where(close, dmin, 4.0).sum(axis=1)


def _assign(pred, spots_uv, gate, forbidden=None):
    """Hungarian assignment of predicted (N, 2) to spots (M, 2) within `gate` [px]."""
    d = np.linalg.norm(pred[:, None, :] - spots_uv[None, :, :], axis=2)
    d = np.where(np.isfinite(d), d, 1e9)
    if forbidden is not None:
        d = np.where(forbidden, 1e9, d)
    cost = np.where(d < gate, d, 1e6)
    r, c = linear_sum_assignment(cost)
    keep = cost[r, c] < gate
    return r[keep], c[keep]


@dataclass(frozen=True)
class MatchGates:
    """Which lights a match keeps (:func:`match_lights`).

    Attributes
    ----------
    gate_px : float
        Matching gate after the first refinement [px].
    edge_margin_px : float
        Lights predicted closer than this to the image border are not used [px].
    min_lights : int
        Fewer matched lights is a failure.
    outlier_px : float
        A matched light is dropped while its residual exceeds ``max(outlier_px,
        5 sigma_px)`` [px].
    """

    gate_px: float = 3.0
    edge_margin_px: float = 7.0
    min_lights: int = 4
    outlier_px: float = 0.3


def match_lights(spots: Spots | np.ndarray, lights_m, camera, *, max_rotation_deg: float = 8.0,
                 gates: MatchGates = MatchGates(), estimate_position: bool = False,
                 sigma_floor_px: float = CENTROID_SIGMA_FLOOR_PX) -> LightMatch:
    """Match surveyed lights to detected spots and refine the camera orientation.

    Parameters
    ----------
    spots : Spots or ndarray (M, 2)
        Detections (spots flagged at the image edge are not used) or plain centroids [px].
    lights_m : array_like (N, 3)
        Surveyed light positions, runway frame [m].
    camera : CameraModel or site camera
        Intrinsics, surveyed centre, first-guess orientation (a site camera without one is
        assumed to look at the runway origin, level, and `max_rotation_deg` is widened).
    max_rotation_deg : float
        Largest error of the first-guess orientation [deg].
    gates : MatchGates
        The matching gate, edge margin, least number of lights and outlier limit.
    estimate_position : bool
        Also refine the projection centre (see :func:`flyby.photogrammetry.pose.refine_pose`).
    sigma_floor_px : float
        Smallest pixel standard deviation behind the pose covariance [px]: centroid errors
        common to all lights (a residual background bias) do not show in the residuals.

    Returns
    -------
    LightMatch
    """
    gate_px, edge_margin_px = gates.gate_px, gates.edge_margin_px
    min_lights, outlier_px = gates.min_lights, gates.outlier_px
    lights = np.asarray(lights_m, float).reshape(-1, 3)
    if isinstance(spots, Spots):
        uv_all = spots.uv
        usable = np.nonzero(~spots.edge)[0]
    else:
        uv_all = np.asarray(spots, float).reshape(-1, 2)
        usable = np.arange(len(uv_all))
    if getattr(camera, "orientation_deg", 0) is None:
        cam0 = as_camera(camera, look_at_orientation(camera.position_m, [0.0, 0.0, 0.0]))
        cam0 = cam0.with_orientation(cam0.orientation_rad * [1.0, 0.0, 0.0])
        max_rotation_deg = max(max_rotation_deg, 25.0)
    else:
        cam0 = as_camera(camera)
    if cam0.image_size_px is None:
        raise ValueError(f"camera {cam0.name!r}: image_size_px is needed to match lights")
    empty = np.zeros(0, int)

    def fail(msg, n_cand=0):
        return LightMatch(empty, empty, None, empty, n_cand, False, msg)

    w, h = cam0.image_size_px
    corners = cam0.pixel_to_normalized(np.array([[-0.5, -0.5], [w - 0.5, h - 0.5],
                                                 [-0.5, h - 0.5], [w - 0.5, -0.5]]))
    half_diag = float(np.arctan(np.nanmax(np.linalg.norm(corners, axis=1))))
    wr = lights - cam0.position_m
    wr /= np.linalg.norm(wr, axis=1, keepdims=True)
    off_axis = np.arccos(np.clip(wr @ cam0.rotation_wc[:, 2], -1, 1))
    cand = np.nonzero(off_axis < half_diag + np.radians(max_rotation_deg))[0]
    if len(cand) < 2 or len(usable) < 2:
        return fail(f"too few lights: {len(cand)} expected in view, {len(usable)} spots",
                    len(cand))
    xy = cam0.pixel_to_normalized(uv_all[usable])
    sr = np.column_stack([xy, np.ones(len(xy))])
    sr /= np.linalg.norm(sr, axis=1, keepdims=True)
    tol = 4.0 / cam0.fx
    hyps = _hypotheses(wr[cand], sr, cam0.rotation_wc, tol, np.radians(max_rotation_deg))
    if len(hyps) == 0:
        return fail("too few lights: no pair of spots matches a pair of lights", len(cand))
    # Score: lights landing within 4 px of a spot, ties broken by the summed distance.
    score = np.concatenate([_score(cam0, wr[cand], hyps[k:k + 500], uv_all[usable])
                            for k in range(0, len(hyps), 500)])
    cam = cam0.with_orientation(orientation_from_rotation(hyps[int(np.argmax(score))]))
    gate = 6.0
    forbidden = np.zeros((len(cand), len(usable)), bool)
    accepted = None
    for _ in range(3 * len(cand) + 5):
        pred = cam.project(lights[cand])
        inside = cam.in_image(pred, edge_margin_px)
        r, c = _assign(np.where(inside[:, None], pred, np.nan), uv_all[usable], gate,
                       forbidden)
        if len(r) < max(min_lights, 2):
            return fail(f"too few lights matched: {len(r)} of {len(cand)} expected "
                        f"(need {min_lights})", len(cand))
        pose = refine_pose(cam, lights[cand[r]], uv_all[usable[c]],
                           estimate_position=estimate_position, pixel_sigma_floor=sigma_floor_px)
        cam = pose.camera(cam0)
        res = np.linalg.norm(pose.residuals_px, axis=1)
        worst = int(np.argmax(res))
        limit = max(outlier_px, 5.0 * float(np.median(res)) / 1.177)
        if res[worst] > limit and len(r) > max(min_lights, 3):
            forbidden[r[worst], c[worst]] = True        # this pair, not the light, is out
            continue
        same = accepted is not None and np.array_equal(r, accepted[0]) \
            and np.array_equal(c, accepted[1])
        accepted = (r, c, pose)
        if same:
            break
        gate = gate_px
    if accepted is None:
        return fail("too few lights: no consistent set of matched lights", len(cand))
    r, c, pose = accepted
    rejected = np.unique(cand[np.nonzero(forbidden.any(axis=1))[0]])
    li, si = cand[r], usable[c]
    order = np.argsort(li)
    return LightMatch(light_index=li[order], spot_index=si[order], pose=pose,
                      rejected_lights=np.setdiff1d(rejected, li), n_candidates=len(cand),
                      success=bool(pose is not None and pose.success), message="ok"
                      if pose is not None and pose.success else "pose did not converge")

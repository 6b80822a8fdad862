"""The aircraft in a tower photograph: silhouette, fuselage axis, nose, tail, reference point.

The detection in rooms of one job each:

* :mod:`flyby.photogrammetry.sky_background`: the background behind the aircraft (smooth sky model,
  running column median, inpainted or row-carried background under the aircraft);
* :mod:`flyby.photogrammetry.aircraft_candidates`: with a camera, the candidate silhouettes of the
reduced
  image and their shape evidence against the fuselage of the declared dimensions where the
  pass geometry puts it (size, body thickness, direction, sharp edges);
* :mod:`flyby.photogrammetry.silhouette`: the silhouette in the full-resolution crop about a
candidate; * :mod:`flyby.photogrammetry.fuselage_axis`: the fuselage axis, its tips and the
reference point, with
  covariances; :mod:`flyby.photogrammetry.nose_tail`: which tip is the nose;
* here, :func:`detect_aircraft`: without a camera the largest blob that differs from a
  smooth sky model; with one, the likeliest candidates in turn until one measures, again
  with the background carried along the rows if the first measurement gives a fuselage
  thicker than credible (the haze over a treeline pulled into a dark belly).
"""

from __future__ import annotations

import cv2
import numpy as np

from flyby.photogrammetry.aircraft_candidates import (
    candidate_score,
    cut_aircraft,
    expected_fuselage_px,
    search_region,
    segment_candidates,
)
from flyby.photogrammetry.crosschecks import DIAMETER_RATIO
from flyby.photogrammetry.detection_result import AircraftDetection, DeclaredFuselage, not_found
from flyby.photogrammetry.silhouette import CoarseBlob, measure_silhouette
from flyby.photogrammetry.sky_background import colour_difference, sky_model
from flyby.physics.camera import as_camera
from flyby.physics.height import fuselage_from_endpoints

__all__ = ["AircraftDetection", "detect_aircraft", "sky_model"]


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
        return not_found("no sky in the image to see the aircraft against")
    if cam is not None and region is None:
        fus = DeclaredFuselage(fuselage_length_m, fuselage_diameter_m, reference_station_m,
                               nose_direction)
        return _detect_with_geometry(img, small, f, cam, fus, min_length_px, predicted_px)
    diff = colour_difference(small, sky_model(small, sky))
    noise = 1.4826 * float(np.median(np.abs(diff[sky] - np.median(diff[sky])))) + 0.5
    coarse = (diff > max(25.0, 6.0 * noise)) & sky
    coarse = cv2.morphologyEx(coarse.astype(np.uint8), cv2.MORPH_CLOSE, np.ones((3, 3)))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(coarse, connectivity=8)
    if n < 2:
        return not_found("no aircraft found against the sky")
    best = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    x, y, bw, bh = stats[best, :4]
    if max(bw, bh) * f < min_length_px:
        return not_found(f"no aircraft found against the sky (largest blob "
                          f"{max(bw, bh) * f} px)")
    if x == 0 or y == 0 or x + bw >= sw or y + bh >= sh:
        return not_found("aircraft cut by the image border")
    fus = DeclaredFuselage(fuselage_length_m, fuselage_diameter_m, reference_station_m,
                           nose_direction)
    return measure_silhouette(img, CoarseBlob(labels == best, f, (x, y, bw, bh)), cam, fus,
                              None)


def _detect_with_geometry(img, small, f, cam, fus: DeclaredFuselage, min_length_px,
                          predicted_px=None):
    """The aircraft among the candidate silhouettes by shape evidence (issue 13): the size a
    fuselage of the declared dimensions `fus` has where the pass geometry puts it, the
    direction of the runway, sharp edges; against a local median background, so that
    clouds, the treeline and the ground do not pass for the aircraft."""
    length_m, diam_m = fus.length_m, fus.diameter_m
    sh, sw = small.shape[:2]
    region = search_region(cam, f, sh, sw)
    if region.sum() < 100:
        return not_found("no part of the image where a flyby can be seen")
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
            return not_found("no aircraft found where the other camera puts it")
    cands = segment_candidates(small, f, cam, region, lp, length_m, diam_m, min_length_px)
    good = [c for c in cands if not c["reject"] and not c["cut"]]
    if not good:
        cut = [c for c in cands if cut_aircraft(c)]
        if cut:
            return not_found("aircraft cut by the image border")
        near = sorted((c for c in cands if "r_len" in c),
                      key=lambda c: abs(np.log(c["r_len"])))[:2]
        why = "; ".join(c["reject"] for c in near)
        return not_found("no aircraft found" + (f" (nearest candidates: {why})" if why
                                                 else ""))

    first = None
    # the best candidate that measures
    for best in sorted(good, key=lambda c: candidate_score(c, pred))[:3]:
        args = (img, CoarseBlob(best["labels"] == best["k"], f, best["box"]), cam, fus,
                best["axis"])
        det = measure_silhouette(*args, local=True, diam_px=best["dp"])
        if det.found and not diameter_credible(cam, det, length_m, diam_m):
            # the haze over a treeline brought under the belly by the inpainting (too
            # thick), or a dark belly lost against the treeline (too thin: the axis then
            # stands too high): the background carried along the rows instead, kept if it
            # gives a fuselage as thick as declared
            again = measure_silhouette(*args, local=True, diam_px=best["dp"], rows=True)
            if again.found and diameter_credible(cam, again, length_m, diam_m):
                det = again
        if det.found:
            return det
        first = first or det.message
    if any(cut_aircraft(c) for c in cands):
        return not_found("aircraft cut by the image border")
    return not_found(f"no aircraft found (the likeliest candidate: {first})")


def diameter_ratio(cam, det, length_m, diam_m) -> float:
    """The apparent fuselage diameter of `det` over the declared one's at the range its
    length gives (NaN where that cannot be told)."""
    try:
        n3, t3, _ = fuselage_from_endpoints(cam, det.nose_px, det.tail_px, length_m)
    except ValueError:
        return float("nan")
    rng = float(np.linalg.norm(0.5 * (n3 + t3) - cam.position_m))
    if not (rng > 0 and np.isfinite(det.diameter_px)):
        return float("nan")
    return float(det.diameter_px / (0.5 * (cam.fx + cam.fy) * diam_m / rng))


def diameter_credible(cam, det, length_m, diam_m) -> bool:
    """Whether the fuselage of `det` is as thick as a credible detection's
    (:data:`flyby.photogrammetry.crosschecks.DIAMETER_RATIO`; True where it cannot be told)."""
    r = diameter_ratio(cam, det, length_m, diam_m)
    return not (r < DIAMETER_RATIO[0] or r > DIAMETER_RATIO[1])

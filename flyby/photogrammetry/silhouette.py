"""The aircraft's silhouette in the full-resolution crop about a coarse blob.

The background of the crop is the smooth sky model, or, in clutter (a treeline, clouds,
the ground: a crop whose ring about the blob is not smooth), the background under the
aircraft filled from around it (:func:`flyby.photogrammetry.sky_background.inpainted_background`) or
carried along the rows (:func:`flyby.photogrammetry.sky_background.row_background`, for a dark belly
against the haze over a treeline). The silhouette is the colour difference from it beyond
a threshold set by the crop's noise and the aircraft's contrast; a mask of lower threshold
keeps a faint fin. The fuselage is then measured in it
(:func:`flyby.photogrammetry.fuselage_axis.measure_fuselage`).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from scipy import ndimage

from flyby.photogrammetry.detection_result import (
    AircraftDetection,
    DeclaredFuselage,
    not_found,
)
from flyby.photogrammetry.fuselage_axis import SilhouetteCrop, measure_fuselage
from flyby.photogrammetry.sky_background import (
    colour_difference,
    inpainted_background,
    row_background,
    sky_model,
)

__all__ = ["CoarseBlob", "measure_silhouette"]


@dataclass(frozen=True)
class CoarseBlob:
    """A candidate silhouette as found in the reduced image.

    Attributes
    ----------
    mask_small : ndarray bool (h, w)
        The blob in the reduced image.
    reduction : int
        The reduction factor of that image (full-resolution px per reduced px).
    box : tuple (x, y, bw, bh)
        The blob's bounding box in the reduced image [reduced px].
    """

    mask_small: np.ndarray
    reduction: int
    box: tuple


def measure_silhouette(img, coarse: CoarseBlob, cam, fus: DeclaredFuselage, axis0,
                       local: bool = False, diam_px: float = np.nan,
                       rows: bool = False) -> AircraftDetection:
    """Silhouette in the full-resolution crop about the coarse blob `coarse` (its mask in
    the reduced image, the reduction and its bounding box) of the declared fuselage `fus`,
    then :func:`flyby.photogrammetry.fuselage_axis.measure_fuselage`.
    `local`: the background is a median of the crop (clutter: treeline, clouds) instead of
    the smooth sky model; where that is not smooth, inpainted under the aircraft from
    around it (Telea's), or with `rows` carried along the rows (:func:`row_background`)."""
    blob_small, f, (x, y, bw, bh) = coarse.mask_small, coarse.reduction, coarse.box
    h, w = img.shape[:2]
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
    dcrop = colour_difference(crop, sky_model(crop, ~blob))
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
            dcrop = colour_difference(crop, row_background(crop_u8, hole) if rows
                          else inpainted_background(crop_u8, hole))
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
        return not_found("no aircraft found against the sky")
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
    return measure_fuselage(SilhouetteCrop(dcrop, mask, thr, (u0, v0, u1, v1), mask_low), cam,
                            fus, axis0, side)


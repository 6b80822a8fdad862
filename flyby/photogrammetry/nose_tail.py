"""Which end of the fuselage is the nose (issue 13: from the direction of flight first).

Given the direction of flight (the log's track and the camera geometry, or the other camera
of the pass), the nose is the end it points to. Otherwise the silhouette tells: the fin
stands at the tail (seen on a mask of lower threshold: a white fin against a hazy sky has
little contrast), and, seen from the side, the blunt nose is deeper below the axis than the
tapering tail cone. When both speak and contradict each other, or neither speaks, the
answer is ``ambiguous`` and the pass must settle it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["AxisFrame", "nose_end"]


@dataclass(frozen=True)
class AxisFrame:
    """The silhouette resampled in the frame of the fuselage axis.

    Attributes
    ----------
    inside, inside_low : ndarray bool (n, n)
        The silhouette, and its mask of lower threshold, in the axis frame (the axis along
        row `r0`).
    r0 : int
        The axis row.
    nvec, e : ndarray (2,)
        Image directions across the axis (the frame's rows grow along it) and along it.
    """

    inside: np.ndarray
    inside_low: np.ndarray
    r0: int
    nvec: np.ndarray
    e: np.ndarray


def nose_end(frame: AxisFrame, left, right, nose_direction=None,
             side_angle_deg=None) -> tuple[bool, str]:
    """Whether the nose is the `right` tip (larger column) of the axis frame, and what told.

    Parameters
    ----------
    frame : AxisFrame
        The silhouette and its mask of lower threshold in the axis frame.
    left, right : float
        Sub-pixel columns of the two tips.
    nose_direction : float, optional
        Sign of the image u-component from tail to nose, when known (+1: nose right).
    side_angle_deg : float, optional
        Angle between the line of sight and the runway [deg] (90: seen from the side); the
        taper is used only beyond 70 deg.

    Returns
    -------
    bool, str
        Nose at `right`; the evidence: ``direction of flight``, ``fin``, ``taper``,
        ``fin and taper`` or ``ambiguous: ...``.
    """
    inside, inside_low, r0, nvec, e = (frame.inside, frame.inside_low, frame.r0, frame.nvec,
                                       frame.e)
    # The tail is the end where the silhouette reaches high above the axis (the fin; seen
    # on a mask of lower threshold: a white fin against a hazy sky has little contrast).
    up = -1 if nvec[1] > 0 else 1                       # row direction of image-up
    span = right - left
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
    return bool(nose_right), evidence


def _reach(inside, r0, up):
    """Per column, the farthest silhouette row from the axis row r0 towards image-up."""
    sub = inside[r0::-1] if up < 0 else inside[r0:]
    far = sub.shape[0] - 1 - np.argmax(sub[::-1], axis=0)
    return np.where(sub.any(axis=0), far, 0)

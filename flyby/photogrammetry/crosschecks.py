"""Cross-checks of the flyby heights: nothing wrong passes quietly with a small std (issue 13).

Three redundancies of the tower flyby, as the paper's Fig. 4 compares them:

* a detection is credible (:func:`detection_credibility`): the fuselage of the declared
  length, put where its apparent length says (the lateral offset of
  :func:`flyby.physics.height.height_from_length`), is over the runway strip and above the ground,
  looks as thick as the declared diameter at that range, and lies along the runway
  direction (within the pitch and crab of a flyby);
* the two cameras of a pass agree (:func:`heights_agree`): their single-camera heights
  within `k` of their combined standard deviation (plus what the aircraft can climb between
  the exposures);
* the cameras agree with the radio altimeter per pass (:func:`radio_outliers`), beyond
  3 sigma flagged, the radio's own constant offset (an antenna lever arm left out) taken
  out first by a robust centre.

Each returns ``"ok"`` or a short reason (the ``status`` of ``flybys.csv`` and of the points
of ``position_error.json``). Models only: arrays in, strings and arrays out.
"""

from __future__ import annotations

import math

import numpy as np

from flyby.physics.camera import as_camera

__all__ = ["MAX_LATERAL_M", "MIN_HEIGHT_M", "MAX_HEIGHT_M", "DIAMETER_RATIO", "MAX_AXIS_DEG",
           "PAIR_SIGMA", "CLIMB_RATE_MPS", "RADIO_SCATTER_FLOOR_M", "RADIO_STD_M",
           "PHOTO_RADIO_STD_M", "DIAMETER_BLUR_RATIO", "MAX_ONE_SIDED_PX", "MAX_AXIS_RMS_PX",
           "axis_scatter_credibility",
           "detection_credibility", "one_sided_width_px", "heights_agree", "radio_offset",
           "radio_outliers"]

#: A flyby passes over the runway: its lateral offset stays within this [m] of the centreline.
MAX_LATERAL_M = 60.0
#: Credible heights of the reference point above the runway [m].
MIN_HEIGHT_M, MAX_HEIGHT_M = 3.0, 300.0
#: The apparent fuselage diameter over the declared one at the range found, lowest and
#: highest credible (wing roots, nacelles and blur widen it; a cloud is no fuselage). The
#: lowest was 0.72; on the cluttered sets of seeds 101-103 (twin jet, scale 0.3) the good
#: detections measure 1.00-1.11, and a dark belly lost against the treeline 0.77-0.79
#: (the axis half the lost width too high: heights 0.25-0.39 m off, a two-camera std of
#: 0.05 m, which without the radio altimeter passed quietly): 0.9 between them.
DIAMETER_RATIO = (0.9, 1.45)
#: Up to this ratio of the declared diameter, a fuselage is widened evenly on both sides
#: (blur, anti-aliasing, JPEG): its axis, the midline, stays where it is. On the cluttered
#: tower-only sets of seeds 101-103 (twin jet, scale 0.3) the photos with a height measure
#: 1.00-1.065, their reference points within 0.1 px of the truth across the axis. Beyond
#: it, the extra width may all be on one side (the belly merged with the treeline below
#: it): held out, 202 pass 8 measured 1.14 and its axis stood 1.48 px low (a height 0.18 m
#: low with a std of 0.014 m), pass 15 1.19 and 1.69 px high (see
#: :func:`one_sided_width_px`).
DIAMETER_BLUR_RATIO = 1.07
#: Largest standard deviation across the axis from a fuselage wider than blur explains
#: (:func:`one_sided_width_px`) for a detection to be credible [px]. Seed 103 pass 4
#: (tower only) measured 1.35 of the declared diameter, 3.4 px: its axis stood 3.7 px low,
#: the height 0.44 m low; the radio altimeter had flagged it, and with a std that covers
#: the error (0.30 m) it would not any more. Diagnosed on 202: pass 15 measured 1.19,
#: 1.45 px, and stood 1.7 px off (the height 0.07 m off).
MAX_ONE_SIDED_PX = 2.0
#: Largest scatter of the fuselage's midpoints about the fitted axis
#: (``AircraftDetection.axis_rms_px``) for a detection to be credible [px]. Beyond it,
#: something else stands on the outline (wing roots, clutter) and the axis may be off by
#: more than the scatter says, in a way that does not average over the columns. Set on the
#: cluttered two-camera sets of seeds 101-103 (twin jet, scale 0.3): the photos with a
#: height scatter up to 0.48 px (101 pass 11, apron: the pair's height 0.02 m off, 0.5 std);
#: above it, 103 pass 9 (apron, 0.58 px: its axis 0.93 px off, the pair fused 0.109 m high
#: with a std of 0.036 m) and 101 pass 16 (apron alone, 0.77 px: 0.72 m high, std 0.36 m).
MAX_AXIS_RMS_PX = 0.5


def axis_scatter_credibility(axis_rms_px: float) -> str:
    """``"ok"`` or why a fuselage whose midpoints scatter `axis_rms_px` [px] about the fitted
    axis is not credible (:data:`MAX_AXIS_RMS_PX`; NaN: not known, ``"ok"``)."""
    if math.isfinite(axis_rms_px) and axis_rms_px > MAX_AXIS_RMS_PX:
        return (f"detection not credible: the fuselage's midpoints scatter {axis_rms_px:.2f} "
                f"px about its axis (more than {MAX_AXIS_RMS_PX:g} px): something else on "
                f"its outline")
    return "ok"


#: Largest angle between the fuselage axis and the runway direction in the image [deg]
#: (pitch, crab and roll of a flyby, seen obliquely).
MAX_AXIS_DEG = 14.0
#: Two cameras disagree beyond this many combined standard deviations.
PAIR_SIGMA = 3.0
#: Vertical speed allowed between the exposures of a pair [m/s].
CLIMB_RATE_MPS = 1.5
#: Floor of the radio altimeter's scatter about the cameras [m], one rule for a photo
#: (``flyby process --flight``, the radio over 1 s about the exposure) and for a pass
#: (``flyby static``, over the pass): the scatter itself is measured on the data
#: (:func:`radio_offset`: the robust scale of camera - radio beyond the cameras' own
#: stds); the floor only keeps a robust scatter that came out small by chance from
#: flagging good heights. On the rendered sets (radio noise 0.15 m at 20 Hz, averaged over
#: 1 s: 0.034 m) the scatter is measured below it; with 0.1 m a two-camera height 0.30 m
#: off (std 0.012 m) passed on seed 201. ``flyby static`` had its own floor of 0.3 m per
#: pass: a pass was flagged only beyond 0.9 m (3 sigma), whatever the measured scatter.
RADIO_SCATTER_FLOOR_M = 0.05
#: The floor of the scatter per pass (``flyby static``) and per photo (``flyby process``):
#: both :data:`RADIO_SCATTER_FLOOR_M`.
RADIO_STD_M = PHOTO_RADIO_STD_M = RADIO_SCATTER_FLOOR_M


def detection_credibility(camera, nose_px, tail_px, diameter_px: float, position_m, *,
                          fuselage_length_m: float, fuselage_diameter_m: float,
                          max_lateral_m: float = MAX_LATERAL_M) -> str:
    """``"ok"`` or why a detection is not the aircraft of the declared dimensions.

    Parameters
    ----------
    camera : CameraModel (refined orientation)
    nose_px, tail_px : array_like (2,)   detected fuselage tips [px].
    diameter_px : float   apparent fuselage diameter [px] (NaN: not checked).
    position_m : array_like (3,)   reference point from the fuselage length [m].
    fuselage_length_m, fuselage_diameter_m : float   declared [m].
    """
    cam = as_camera(camera)
    p = np.asarray(position_m, float)
    if not np.all(np.isfinite(p)):
        return "detection not credible: no position from its length"
    if abs(p[1]) > max_lateral_m:
        return (f"detection not credible: its apparent length puts the aircraft {p[1]:+.0f} m "
                f"off the centreline (more than {max_lateral_m:g} m)")
    if not MIN_HEIGHT_M <= p[2] <= MAX_HEIGHT_M:
        return (f"detection not credible: its apparent length puts the aircraft {p[2]:.1f} m "
                f"above the runway")
    rng = float(np.linalg.norm(p - cam.position_m))
    if math.isfinite(diameter_px) and diameter_px > 0:
        expected = 0.5 * (cam.fx + cam.fy) * fuselage_diameter_m / rng
        ratio = diameter_px / expected
        if not DIAMETER_RATIO[0] <= ratio <= DIAMETER_RATIO[1]:
            return (f"detection not credible: fuselage {diameter_px:.1f} px thick, "
                    f"{expected:.1f} px expected at {rng:.0f} m (ratio {ratio:.2f})")
    half = 0.5 * fuselage_length_m
    ends = cam.project(np.array([p - [half, 0, 0], p + [half, 0, 0]]))
    if np.all(np.isfinite(ends)):
        runway_dir = ends[1] - ends[0]
        axis = np.asarray(nose_px, float) - np.asarray(tail_px, float)
        c = abs(float(runway_dir @ axis)) / max(np.linalg.norm(runway_dir)
                                                * np.linalg.norm(axis), 1e-12)
        ang = math.degrees(math.acos(min(c, 1.0)))
        if ang > MAX_AXIS_DEG:
            return (f"detection not credible: fuselage axis {ang:.0f} deg off the runway "
                    f"direction (more than {MAX_AXIS_DEG:g} deg)")
    return "ok"


def one_sided_width_px(camera, diameter_px: float, position_m, *,
                       fuselage_diameter_m: float) -> float:
    """The standard deviation [px] across the axis of a midline that may be off by half the
    width the fuselage has beyond :data:`DIAMETER_BLUR_RATIO` of its declared diameter at
    the range of `position_m`: the extra may be all on one side, which side unknown
    (``+-excess / 2``, whose std is ``excess / 2``). 0 when not wider than that, or unknown.
    """
    cam = as_camera(camera)
    p = np.asarray(position_m, float)
    if not (math.isfinite(diameter_px) and diameter_px > 0 and np.all(np.isfinite(p))):
        return 0.0
    rng = float(np.linalg.norm(p - cam.position_m))
    expected = 0.5 * (cam.fx + cam.fy) * fuselage_diameter_m / rng
    return 0.5 * max(0.0, diameter_px - DIAMETER_BLUR_RATIO * expected)


def heights_agree(h1: float, s1: float, h2: float, s2: float, dt_s: float = 0.0,
                  k: float = PAIR_SIGMA) -> tuple[bool, float]:
    """Whether two single-camera heights [m] (stds `s1`, `s2`) of one pass agree within `k`
    combined standard deviations; and that limit [m]. `dt_s` [s] between the exposures
    adds what the aircraft can climb meanwhile (:data:`CLIMB_RATE_MPS`)."""
    lim = k * math.sqrt(s1 ** 2 + s2 ** 2) + CLIMB_RATE_MPS * abs(dt_s)
    return abs(h1 - h2) <= lim, lim


def radio_offset(camera_m, radio_m, camera_std_m=None, *, radio_std_m: float = RADIO_STD_M
                 ) -> tuple[float, float]:
    """The radio altimeter's constant offset from the cameras and its scatter about them
    [m], from 4 finite pairs or more (else 0 and `radio_std_m`).

    The offset is the median of camera - radio (weighted by ``1 / (std^2 + radio_std_m^2)``
    with `camera_std_m`); the scatter ``s_r`` the larger of `radio_std_m` and the robust
    scale of the differences: their 1.4826 MAD, or with `camera_std_m` the ``s_r`` at which
    the median of ``|d - offset| / sqrt(std^2 + s_r^2)`` is 0.6745 (the normal's), so that
    photos of a camera that measures heights less precisely do not count as radio noise.
    """
    d = np.asarray(camera_m, float) - np.asarray(radio_m, float)
    std = np.zeros_like(d) if camera_std_m is None else np.asarray(camera_std_m, float)
    ok = np.isfinite(d) & np.isfinite(std)
    d, std = d[ok], std[ok]
    if d.size < 4:
        return 0.0, float(radio_std_m)
    w = 1.0 / (std ** 2 + radio_std_m ** 2)
    order = np.argsort(d)
    cw = np.cumsum(w[order])
    centre = float(d[order][np.searchsorted(cw, 0.5 * cw[-1])])
    r = np.abs(d - centre)

    def med(s_r):
        return float(np.median(r / np.sqrt(std ** 2 + s_r ** 2)))

    lo, hi = float(radio_std_m), max(float(radio_std_m), 2.0 * float(r.max()))
    if med(lo) <= 0.6745:
        return centre, lo
    for _ in range(60):                        # med decreases as s_r grows
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if med(mid) > 0.6745 else (lo, mid)
    return centre, hi


def radio_outliers(camera_m, camera_std_m, radio_m, *, radio_std_m: float = RADIO_STD_M,
                   k: float = 3.0):
    """Per pass, ``"ok"`` or why the camera height disagrees with the radio altimeter.

    The differences camera - radio are centred on their (weighted) median when there are 4
    passes or more (a constant offset is the radio's lever arm, not the cameras' error), and
    compared with `k` times ``sqrt(camera_std^2 + s_r^2)``, ``s_r`` the larger of
    `radio_std_m` and the differences' robust scatter beyond the cameras' stds
    (:func:`radio_offset`). NaN inputs give ``"ok"`` (nothing to compare).

    Returns
    -------
    list of str, float
        The statuses, and the offset removed [m].
    """
    cam = np.asarray(camera_m, float)
    std = np.asarray(camera_std_m, float)
    rad = np.asarray(radio_m, float)
    d = cam - rad
    ok = np.isfinite(d) & np.isfinite(std)
    centre, s_r = radio_offset(cam[ok], rad[ok], std[ok], radio_std_m=radio_std_m)
    out = []
    for i in range(d.size):
        if not ok[i]:
            out.append("ok")
            continue
        lim = k * math.hypot(std[i], s_r)
        if abs(d[i] - centre) > lim:
            out.append(f"camera height {cam[i]:.2f} m disagrees with the radio altimeter "
                       f"{rad[i]:.2f} m by {d[i] - centre:+.2f} m (limit {lim:.2f} m, "
                       f"{k:g} sigma)")
        else:
            out.append("ok")
    return out, centre

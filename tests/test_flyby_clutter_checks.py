"""Cross-checks of the flyby heights and the robust static fit (issue 13)."""

from dataclasses import replace

import numpy as np
import pytest

from flyby.io.site import PhotoRecord
from flyby.photogrammetry.crosschecks import (
    PHOTO_RADIO_STD_M,
    RADIO_STD_M,
    detection_credibility,
    heights_agree,
    radio_offset,
    radio_outliers,
)
from flyby.photogrammetry.photo_measure import PhotoMeasurement
from flyby.photogrammetry.process import _lateral_disagreement, _pair, _radio_check
from flyby.physics.camera import CameraModel
from flyby.physics.height import HeightResult
from flyby.simulation.synthetic_passes import KT, TABLE1, quadratic
from flyby.static.flyby_passes import PhotoHeight
from flyby.static.position_error import fit_polynomial

L, D = 20.6, 2.8
CAM = CameraModel([0.0, -152.0, 31.0], np.radians([90.0, -2.0, 0.0]), 1320.0, 1320.0, 600.0,
                  400.0, np.zeros(5), (1200, 800), "tower")


def _tips(pos, length=L):
    return CAM.project(np.array([pos + [length / 2, 0, 0], pos - [length / 2, 0, 0]]))


def test_credible_detection_and_three_ways_not_to_be():
    pos = np.array([3.0, 6.0, 45.0])
    nose, tail = _tips(pos)
    rng = np.linalg.norm(pos - CAM.position_m)
    d_px = 1320.0 * D / rng
    ok = detection_credibility(CAM, nose, tail, d_px, pos, fuselage_length_m=L,
                               fuselage_diameter_m=D)
    assert ok == "ok"
    # a cloud streak 2.5 times the fuselage's apparent length: the length puts it 90 m
    # nearer the tower, off the runway strip
    far = CAM.position_m + (pos - CAM.position_m) * 0.4
    st = detection_credibility(CAM, nose, tail, d_px, far, fuselage_length_m=L,
                               fuselage_diameter_m=D)
    assert st.startswith("detection not credible") and "off the centreline" in st
    st = detection_credibility(CAM, nose, tail, 2.2 * d_px, pos, fuselage_length_m=L,
                               fuselage_diameter_m=D)
    assert "thick" in st and "expected" in st
    # a dark belly lost against the treeline: the fuselage 0.8 of its apparent diameter
    # (its axis, and the height, too high by a tenth of the diameter)
    st = detection_credibility(CAM, nose, tail, 0.8 * d_px, pos, fuselage_length_m=L,
                               fuselage_diameter_m=D)
    assert st.startswith("detection not credible") and "(ratio 0.80)" in st
    assert detection_credibility(CAM, nose, tail, 0.95 * d_px, pos, fuselage_length_m=L,
                                 fuselage_diameter_m=D) == "ok"
    c = 0.5 * (nose + tail)
    st = detection_credibility(CAM, c + [0, 60], c - [0, 60], d_px, pos,
                               fuselage_length_m=L, fuselage_diameter_m=D)
    assert "off the runway direction" in st
    st = detection_credibility(CAM, nose, tail, d_px, [0.0, 0.0, -4.0], fuselage_length_m=L,
                               fuselage_diameter_m=D)
    assert "above the runway" in st


def test_heights_agree_within_combined_std():
    assert heights_agree(45.0, 0.05, 45.1, 0.05)[0]
    agree, lim = heights_agree(45.0, 0.05, 45.5, 0.05)
    assert not agree and lim == pytest.approx(3 * np.hypot(0.05, 0.05))
    assert heights_agree(45.0, 0.05, 45.5, 0.05, dt_s=0.4)[0]       # it may climb meanwhile


def test_radio_outliers_beyond_3_sigma_after_its_offset():
    rng = np.random.default_rng(1)
    h = rng.uniform(27, 59, 16)
    radio = h + 1.2 + rng.normal(0, 0.1, 16)         # an antenna offset left out: not flagged
    cams = h + rng.normal(0, 0.05, 16)
    st, off = radio_outliers(cams, np.full(16, 0.05), radio)
    assert st == ["ok"] * 16 and off == pytest.approx(-1.2, abs=0.1)
    cams[[3, 11]] += [2.0, -9.0]
    st, _ = radio_outliers(cams, np.full(16, 0.05), radio)
    assert [i for i, s in enumerate(st) if s != "ok"] == [3, 11]
    assert "disagrees with the radio altimeter" in st[3] and "3 sigma" in st[3]


def test_radio_scatter_beyond_what_the_cameras_state():
    # a precise camera (0.02 m) and a vague one (0.5 m) over 16 passes, the radio 0.05 m:
    # the vague camera's errors are not the radio's noise
    rng = np.random.default_rng(3)
    h = np.repeat(rng.uniform(27, 59, 16), 2)
    std = np.tile([0.02, 0.5], 16)
    cams = h + rng.normal(0, 1, 32) * std
    radio = h - 0.7 + rng.normal(0, 0.05, 32)
    off, s_r = radio_offset(cams, radio, std, radio_std_m=0.01)
    assert off == pytest.approx(0.7, abs=0.05) and 0.03 < s_r < 0.09
    assert radio_offset(cams, radio, radio_std_m=0.01)[1] > 1.5 * s_r    # the MAD alone
    cams[[4, 5]] += 0.45                      # both cameras 0.45 m off in one pass
    st, _ = radio_outliers(cams, std, radio, radio_std_m=PHOTO_RADIO_STD_M)
    assert [i for i, s_ in enumerate(st) if s_ != "ok"] == [4]      # the vague one cannot tell
    assert radio_offset(cams[:3], radio[:3], std[:3], radio_std_m=0.3) == (0.0, 0.3)


def test_lateral_position_of_two_cameras_against_each_fuselage_length():
    recs = [PhotoRecord("a.jpg", "tower", 10.0), PhotoRecord("b.jpg", "apron", 10.0)]

    def photo(y, y_std):
        hr = HeightResult(np.array([0.0, y, 40.0]), np.eye(3) * 1e-4, 40.0, 0.01, "length",
                          y, y_std)
        return PhotoMeasurement("ok", height=hr, lateral_source="length")

    tri = HeightResult(np.array([0.0, -7.0, 40.0]), np.eye(3) * 1e-4, 40.0, 0.02,
                       "triangulation", -7.0, 0.14)
    assert _lateral_disagreement(recs, [photo(-7.5, 0.45), photo(-9.5, 2.1)], tri) is None
    why = _lateral_disagreement(recs, [photo(-12.4, 0.56), photo(-6.5, 1.75)], tri)
    assert why.startswith("cameras disagree on the lateral position: tower's fuselage")
    assert "-12.40 m" in why and "-7.00 m" in why
    assert _lateral_disagreement(recs, [photo(-12.4, 0.56), photo(-6.5, 1.75)], None) is None


def _photo(h, std, cam="tower"):
    hr = HeightResult(np.array([0.0, 0.0, h]), np.diag([1.0, 1.0, std ** 2]), h, std,
                      "length", 0.0, 1.0)
    return PhotoMeasurement("ok", height=hr, lateral_source="length")


def test_cameras_that_disagree_are_flagged_or_resolved_by_the_radio():
    recs = [PhotoRecord("a.jpg", "tower", 10.0), PhotoRecord("b.jpg", "apron", 10.0)]
    meas = [_photo(45.0, 0.05), _photo(51.0, 0.06)]
    out = _pair(recs, meas, 0.5)
    assert all(m.status.startswith("cameras disagree: tower 45.00 m, apron 51.00 m")
               for m in out)
    assert "no radio altimeter" in out[0].status
    out = _pair(recs, meas, 0.5, radio=lambda t0, t1: 45.1)
    assert out[0].status == "ok" and out[0].height.height_m == 45.0
    assert "sides with the other camera" in out[1].status
    out = _pair(recs, meas, 0.5, radio=lambda t0, t1: 48.0)
    assert all("sides with neither" in m.status for m in out)


def test_a_two_camera_height_the_radio_refuses_falls_back_to_the_photo_that_agrees():
    rng = np.random.default_rng(5)
    h = rng.uniform(27, 59, 8)
    recs = [PhotoRecord(f"p{k}_{c}.jpg", c, 100.0 * k) for k in range(8)
            for c in ("tower", "apron")]
    single = [_photo(h[k] + (0.4 if k == 2 and c == "tower" else 0.01), 0.02 if c == "tower"
                     else 0.4) for k in range(8) for c in ("tower", "apron")]
    fused = [replace(_photo(h[k] + (0.4 if k == 2 else 0.01), 0.02),
                     lateral_source="two cameras") for k in range(8) for _ in range(2)]

    def radio(t0, t1):
        return h[int(round(0.5 * (t0 + t1) / 100.0))]

    out = _radio_check(recs, fused, radio, single)
    bad = [r.file for r, m in zip(recs, out, strict=True) if m.status != "ok"]
    assert bad == ["p2_tower.jpg"]
    kept = out[recs.index(recs[5])]
    assert kept.lateral_source == "length" and kept.height.height_std_m == 0.4
    assert all(m.lateral_source == "two cameras" for k, m in enumerate(out) if k // 2 != 2)
    out = _radio_check(recs, fused, radio)           # nothing to fall back to
    assert [r.file for r, m in zip(recs, out, strict=True)
            if m.status != "ok"] == ["p2_tower.jpg", "p2_apron.jpg"]


def test_robust_fit_is_not_moved_by_a_few_bad_passes():
    rng = np.random.default_rng(7)
    v = np.array([k for _, k in TABLE1], float) * KT
    true = (15.0, -0.6, 0.011)
    dp = quadratic(true, v) + rng.normal(0, 2.0, v.size)
    clean = fit_polynomial(v, dp, 2, sigma_y=np.full(v.size, 2.0))
    assert clean.used.all()
    bad = dp.copy()
    bad[[2, 7, 13]] += [24.0, -30.0, 18.0]           # wrong heights of three passes
    fit = fit_polynomial(v, bad, 2, sigma_y=np.full(v.size, 2.0))
    assert set(np.where(~fit.used)[0]) == {2, 7, 13}
    assert len(fit.outlier_reasons) == 3 and "studentized residual" in fit.outlier_reasons[0]
    vv = np.linspace(120, 240, 30) * KT
    assert np.max(np.abs(fit.predict(vv) - quadratic(true, vv))) < 3.0
    unseen = PhotoHeight("x.jpg", "tower", 1.0, 45.0, 0.05)
    assert unseen.status == "ok"


def test_one_measured_radio_rule_for_passes_and_photos():
    """flyby static's passes (radio_outliers' default) and flyby process's photos share one
    floor of the measured radio scatter: a pass 0.5 m off among 15 that agree within a few
    cm is flagged (the old floor of 0.3 m per pass let anything under 0.9 m through)."""
    assert RADIO_STD_M == PHOTO_RADIO_STD_M <= 0.05
    rng = np.random.default_rng(21)
    h = rng.uniform(27.0, 59.0, 16)
    cams = h + rng.normal(0.0, 0.02, 16)
    radio = h - 0.4 + rng.normal(0.0, 0.03, 16)     # an antenna offset of 0.4 m
    cams[7] += 0.5
    st, off = radio_outliers(cams, np.full(16, 0.02), radio)
    assert [i for i, s in enumerate(st) if s != "ok"] == [7]
    assert "disagrees with the radio altimeter" in st[7]
    assert off == pytest.approx(0.4, abs=0.03)


def test_a_fuselage_wider_than_blur_widens_the_height_std_across_the_axis():
    """202 pass 8 (tower only): the belly merged with the treeline, the fuselage 1.14 of
    its declared diameter and the axis 1.5 px low; the height 0.18 m low with a std of
    0.014 m passed. Half the width beyond blur is a std across the axis that covers it."""
    from flyby.photogrammetry.aircraft_detect import AircraftDetection
    from flyby.photogrammetry.crosschecks import (
        DIAMETER_BLUR_RATIO,
        MAX_ONE_SIDED_PX,
        one_sided_width_px,
    )
    from flyby.photogrammetry.fuselage_axis import AXIS_STD, TIP_STD
    from flyby.photogrammetry.photo_measure import _widened_across
    from flyby.physics.height import Fuselage, height_from_length

    pos = np.array([-7.0, 5.3, 30.0])
    nose, tail = _tips(pos)
    rng = np.linalg.norm(pos - CAM.position_m)
    expected = 1320.0 * D / rng
    down = np.array([0.0, 1.5])                    # the whole axis 1.5 px low
    ax = (nose - tail) / np.linalg.norm(nose - tail)
    perp = np.array([-ax[1], ax[0]])
    s_a = np.hypot(TIP_STD[0], TIP_STD[1] * np.linalg.norm(nose - tail))
    s_c = np.hypot(AXIS_STD[0], AXIS_STD[1] * np.linalg.norm(nose - tail))
    cov = s_a ** 2 * np.outer(ax, ax) + s_c ** 2 * np.outer(perp, perp)
    det = AircraftDetection(True, "ok", nose + down, tail + down, 0.5 * (nose + tail) + down,
                            ax, float(np.linalg.norm(nose - tail)), 1.14 * expected, cov,
                            cov.copy(), cov.copy(), 0.43, 60, (0, 0, 1, 1),
                            np.zeros((0, 0), bool), "fin")

    def height(d):
        return height_from_length(CAM, d.nose_px, d.tail_px, Fuselage(L, 6.0),
                                  nose_cov=d.nose_cov_px2, tail_cov=d.tail_cov_px2)

    before = height(det)
    err = before.height_m - 30.0
    assert err < -0.1 and abs(err) > 5 * before.height_std_m      # what passed
    side = one_sided_width_px(CAM, det.diameter_px, before.position_m,
                              fuselage_diameter_m=D)
    assert side == pytest.approx(0.5 * (1.14 - DIAMETER_BLUR_RATIO) * expected, rel=0.02)
    after = height(_widened_across(det, side))
    assert after.height_m == pytest.approx(before.height_m, abs=1e-9)
    assert abs(err) < 2.5 * after.height_std_m
    # a fuselage as wide as blur makes it keeps its std
    assert one_sided_width_px(CAM, 1.05 * expected, before.position_m,
                              fuselage_diameter_m=D) == 0.0
    # 1.14 and 1.19 (202 pass 8 and 15) are measured with that std; 1.35 (103 pass 4, its
    # axis 3.7 px off) is no measurement (flyby.photogrammetry.photo_measure refuses it)
    far = np.array([0.0, 2.0, 31.0])                 # 154 m: 24 px expected
    exp24 = 1320.0 * D / np.linalg.norm(far - CAM.position_m)
    for ratio, credible in ((1.14, True), (1.19, True), (1.35, False)):
        s = one_sided_width_px(CAM, ratio * exp24, far, fuselage_diameter_m=D)
        assert (s <= MAX_ONE_SIDED_PX) == credible


def test_a_fuselage_whose_midpoints_scatter_is_not_credible():
    """103 pass 9 (apron): the midpoints scattered 0.58 px about the axis, which stood
    0.93 px off; the pair was fused 0.109 m high with a std of 0.036 m. A scatter beyond
    MAX_AXIS_RMS_PX gives no height; the scatter of the photos measured right passes."""
    from flyby.photogrammetry.crosschecks import MAX_AXIS_RMS_PX, axis_scatter_credibility

    st = axis_scatter_credibility(0.58)
    assert st.startswith("detection not credible") and "0.58 px" in st
    assert axis_scatter_credibility(0.77) != "ok"                  # 101 pass 16 (apron alone)
    for ok in (0.06, 0.2, 0.48, MAX_AXIS_RMS_PX, float("nan")):   # 101 pass 11: 0.48 px
        assert axis_scatter_credibility(ok) == "ok"

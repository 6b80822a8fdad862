"""The two-camera height's std with the sunlit side's shared error (issue 13)."""

from types import SimpleNamespace

import numpy as np
import pytest

import flyby.photogrammetry.pair_triangulation as pair
from flyby.photogrammetry.detection_result import AircraftDetection
from flyby.photogrammetry.photo_measure import PhotoMeasurement
from flyby.physics.height import triangulate
from flyby.simulation.synthetic_flybys import set_cameras

POINT = np.array([-9.5, 4.6, 45.0])


def _measurement(cam, rms_px=0.08, n_cols=25, manual=()):
    ref = cam.project(POINT)
    a, b = cam.project(np.array([POINT + [10.0, 0.0, 0.0], POINT - [10.0, 0.0, 0.0]]))
    ax = (a - b) / np.linalg.norm(a - b)
    diam = float(np.linalg.norm(cam.project(POINT + [0.0, 0.0, 1.4]) - ref) * 2)
    cov = 0.3 ** 2 * np.outer(ax, ax) + 0.13 ** 2 * np.outer([-ax[1], ax[0]], [-ax[1], ax[0]])
    det = AircraftDetection(True, "ok", a, b, ref, ax, float(np.linalg.norm(a - b)), diam,
                            cov, cov.copy(), cov.copy(), rms_px, n_cols, (0, 0, 1, 1),
                            np.zeros((0, 0), bool), "fin")
    return PhotoMeasurement("ok", camera=cam, pose=SimpleNamespace(covariance=np.zeros((3, 3))),
                            detection=det, manual=manual)


def _pair_of_cameras():
    cams = set_cameras(np.random.default_rng([102, 13]), 0.3, ("tower", "apron"))
    return _measurement(cams["tower"][0]), _measurement(cams["apron"][0])


def test_the_shared_shading_term_matches_a_simulation_of_it():
    """Monte Carlo of the modelled errors (each photo's independent pixel errors, and both
    midlines moved towards the fuselage's upper side, correlated): the stated height std
    is their scatter."""
    a, b = _pair_of_cameras()
    tri = pair.triangulate_pair(a, b)
    rng = np.random.default_rng(5)
    n = 3000
    covs = [pair.pair_pixel_cov(m) for m in (a, b)]
    ups = [pair.upward_perp(m, tri.position_m) for m in (a, b)]
    s = pair.SHADE_STD_PX
    shared = rng.multivariate_normal([0, 0], s ** 2 * np.array([[1, pair.SHADE_CORR],
                                                                [pair.SHADE_CORR, 1]]), n)
    h = []
    for k in range(n):
        px = [m.detection.reference_px + rng.multivariate_normal([0, 0], c) + shared[k, j]
              * ups[j] for j, (m, c) in enumerate(zip((a, b), covs, strict=True))]
        h.append(triangulate([a.camera, b.camera], px, cross_plane=True).height_m)
    assert np.std(h) == pytest.approx(tri.height_std_m, rel=0.06)


def test_the_shared_shading_term_cancels_in_part_between_the_cameras():
    """The oblique camera's error moves the point along the tower's ray, the tower's along
    the oblique one's: moved to the same side, their height parts have opposite signs, so
    the correlated term gives a smaller std than the same term counted independent, and a
    larger one than none."""
    a, b = _pair_of_cameras()
    with_corr = pair.triangulate_pair(a, b).height_std_m
    corr = pair.SHADE_CORR
    try:
        pair.SHADE_CORR = 0.0
        independent = pair.triangulate_pair(a, b).height_std_m
    finally:
        pair.SHADE_CORR = corr
    try:
        std = pair.SHADE_STD_PX
        pair.SHADE_STD_PX = 0.0
        none = pair.triangulate_pair(a, b).height_std_m
    finally:
        pair.SHADE_STD_PX = std
    assert none < with_corr < independent
    # a picked reference point keeps its own covariance: no shading term for it
    pa, pb = (_measurement(m.camera, manual=("reference",)) for m in (a, b))
    picked = pair.triangulate_pair(pa, pb)
    plain = triangulate([a.camera, b.camera], [pa.detection.reference_px,
                                               pb.detection.reference_px],
                        pixel_covs=[pa.detection.reference_cov_px2,
                                    pb.detection.reference_cov_px2], cross_plane=True)
    assert picked.height_std_m == pytest.approx(plain.height_std_m, rel=1e-6)


def test_the_upward_side_is_up_in_both_views():
    a, b = _pair_of_cameras()
    for m in (a, b):
        up = pair.upward_perp(m, POINT)
        moved = m.camera.project(POINT + [0.0, 0.0, 0.3]) - m.camera.project(POINT)
        assert float(up @ moved) > 0
        assert abs(float(up @ m.detection.axis_direction)) < 1e-9

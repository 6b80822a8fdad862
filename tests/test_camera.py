"""Camera model: conventions of the contract, round trips, Jacobians, OpenCV agreement."""

from types import SimpleNamespace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyby.physics.camera import (
    CameraModel,
    as_camera,
    distort,
    distort_jacobian,
    look_at_orientation,
    orientation_from_rotation,
    rotation_derivatives,
    rotation_from_orientation,
    undistort,
)

DIST = np.array([-0.06, 0.015, 0.0006, -0.0004, 0.002])


def east(dist=DIST, orientation_deg=(90.0, 2.0, 0.3)):
    return CameraModel([0.0, -152.0, 31.0], np.radians(orientation_deg), 6200.0, 6190.0,
                       2735.5, 1823.5, dist, (5472, 3648), "east")


angles = st.tuples(st.floats(-np.pi, np.pi), st.floats(-1.4, 1.4), st.floats(-np.pi, np.pi))


@settings(max_examples=200, deadline=None)
@given(angles)
def test_orientation_round_trip(a):
    r = rotation_from_orientation(a)
    assert np.allclose(r.T @ r, np.eye(3), atol=1e-12) and np.linalg.det(r) > 0
    back = orientation_from_rotation(r)
    assert np.allclose(rotation_from_orientation(back), r, atol=1e-12)
    assert np.allclose(np.angle(np.exp(1j * (back - np.array(a)))), 0.0, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.45, 0.45), st.floats(-0.3, 0.3))
def test_distortion_round_trip(x, y):
    xy = np.array([x, y])
    assert np.allclose(undistort(distort(xy, DIST), DIST), xy, atol=1e-12)


@settings(max_examples=150, deadline=None)
@given(angles.filter(lambda a: abs(a[1]) < 1.2), st.floats(-0.4, 0.4), st.floats(-0.28, 0.28),
       st.floats(5.0, 3000.0))
def test_projection_unprojection_round_trip(a, x, y, depth):
    cam = east().with_orientation(a)
    point = cam.position_m + depth * (cam.rotation_wc @ np.array([x, y, 1.0]))
    uv = cam.project(point)
    ray = cam.unproject(uv)
    d = (point - cam.position_m) / np.linalg.norm(point - cam.position_m)
    assert np.allclose(ray, d, atol=1e-10)
    assert np.allclose(cam.project(cam.position_m + 77.0 * ray), uv, atol=1e-7)


def test_contract_conventions():
    cam = east(dist=np.zeros(5), orientation_deg=(90.0, 0.0, 0.0))
    r = cam.rotation_wc
    assert np.allclose(r[:, 2], [0, 1, 0], atol=1e-15)       # yaw 90: looks along +y
    assert np.allclose(r[:, 0], [1, 0, 0], atol=1e-15)       # image right is +x
    assert np.allclose(r[:, 1], [0, 0, -1], atol=1e-15)      # image down is -z
    above = cam.project([0.0, 0.0, 31.0 + 10.0])
    assert above[1] < cam.cy and abs(above[0] - cam.cx) < 1e-9
    right = cam.project([10.0, 0.0, 31.0])
    assert right[0] > cam.cx
    pitched = cam.with_orientation(np.radians([90.0, 3.0, 0.0]))
    assert pitched.project([0.0, 0.0, 31.0])[1] > cam.cy      # pitch up: horizon drops
    assert np.degrees(np.arcsin(pitched.rotation_wc[2, 2])) == pytest.approx(3.0)
    rolled = cam.with_orientation(np.radians([90.0, 0.0, 5.0]))
    assert rolled.rotation_wc[2, 0] < 0                       # right side of image goes down
    assert rolled.project([50.0, 0.0, 31.0])[1] < cam.cy      # horizon rises on the right
    yawed = cam.with_orientation(np.radians([100.0, 0.0, 0.0]))
    assert yawed.rotation_wc[0, 2] < 0                        # from +x towards +y
    assert np.allclose(np.degrees(look_at_orientation([0, -152, 31], [0, 0, 45])),
                       [90.0, np.degrees(np.arctan2(14, 152)), 0.0])


def test_agrees_with_opencv_projectpoints():
    cam = east()
    pts = np.array([[0.0, 0.0, 45.0], [40.0, 22.5, 0.3], [-30.0, -22.5, 0.3], [60, 10, 20]])
    r_cw = cam.rotation_wc.T
    rvec = cv2.Rodrigues(r_cw)[0]
    tvec = -r_cw @ cam.position_m
    ref = cv2.projectPoints(pts, rvec, tvec, cam.camera_matrix, cam.distortion)[0][:, 0]
    assert np.allclose(cam.project(pts), ref, atol=1e-6)
    und = cv2.undistortPoints(ref.reshape(-1, 1, 2), cam.camera_matrix, cam.distortion,
                              criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50,
                                        1e-12))[:, 0]
    assert np.allclose(cam.pixel_to_normalized(ref), und, atol=1e-6)


def test_jacobians_against_finite_differences():
    cam = east()
    pts = np.array([[5.0, 0.0, 45.0], [40.0, 22.5, 0.3], [-30.0, -22.5, 0.3]])
    uv, d_or, d_pt, d_pos = cam.project_jacobians(pts)
    assert np.allclose(uv, cam.project(pts))
    h = 1e-7
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (cam.with_orientation(cam.orientation_rad + e).project(pts)
              - cam.with_orientation(cam.orientation_rad - e).project(pts)) / (2 * h)
        assert np.allclose(d_or[:, :, k], fd, rtol=1e-6, atol=1e-3)
        fd = (cam.project(pts + e * 1e3) - cam.project(pts - e * 1e3)) / (2 * h * 1e3)
        assert np.allclose(d_pt[:, :, k], fd, rtol=1e-6, atol=1e-5)
        fd = (cam.with_position(cam.position_m + e * 1e3).project(pts)
              - cam.with_position(cam.position_m - e * 1e3).project(pts)) / (2 * h * 1e3)
        assert np.allclose(d_pos[:, :, k], fd, rtol=1e-6, atol=1e-5)
    xy = np.array([[0.2, -0.1], [-0.3, 0.25]])
    j = distort_jacobian(xy, DIST)
    for k in range(2):
        e = np.zeros(2)
        e[k] = 1e-7
        fd = (distort(xy + e, DIST) - distort(xy - e, DIST)) / 2e-7
        assert np.allclose(j[:, :, k], fd, atol=1e-7)
    dr = rotation_derivatives([0.3, 0.2, -0.1])
    for k in range(3):
        e = np.zeros(3)
        e[k] = 1e-7
        fd = (rotation_from_orientation(np.array([0.3, 0.2, -0.1]) + e)
              - rotation_from_orientation(np.array([0.3, 0.2, -0.1]) - e)) / 2e-7
        assert np.allclose(dr[k], fd, atol=1e-8)


def test_scaled_camera_keeps_rays():
    cam = east()
    small = cam.scaled(0.25)
    assert small.image_size_px == (1368, 912)
    p = np.array([10.0, 3.0, 40.0])
    assert np.allclose((cam.project(p) + 0.5) * 0.25 - 0.5, small.project(p), atol=1e-9)


def test_points_behind_and_in_image():
    cam = east()
    assert np.all(np.isnan(cam.project([0.0, -300.0, 31.0])))
    assert cam.in_image([[0.0, 0.0], [5471.0, 3647.0]]).all()
    assert not cam.in_image([[-1.0, 5.0], [10.0, 3648.0]]).any()
    assert not cam.in_image([[3.0, 3.0]], margin=6.0)[0]


def test_from_site_duck_typed():
    site_cam = SimpleNamespace(name="east", position_m=np.array([0.0, -152.0, 31.0]),
                               fx=6200.0, fy=6200.0, cx=2736.0, cy=1824.0,
                               distortion=np.zeros(5), orientation_deg=[90.0, 2.0, 0.0],
                               image_size_px=(5472, 3648))
    cam = as_camera(site_cam)
    assert np.allclose(cam.orientation_deg, [90, 2, 0]) and cam.name == "east"
    assert np.allclose(as_camera(site_cam, [1.0, 0.0, 0.0]).orientation_rad, [1, 0, 0])
    assert as_camera(cam) is cam
    site_cam.orientation_deg = None
    with pytest.raises(ValueError, match="no orientation_deg"):
        as_camera(site_cam)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"position_m": [0, 0]}, "position_m"),
    ({"orientation_rad": [0, np.nan, 0]}, "orientation"),
    ({"fx": -1.0}, "fx"),
    ({"fy": 0.0}, "fy"),
    ({"cx": np.inf}, "cx"),
    ({"distortion": [0, 0, 0]}, "distortion"),
    ({"image_size_px": (0, 10)}, "image_size_px"),
])
def test_camera_validation(kwargs, match):
    base = dict(position_m=[0, -152, 31], orientation_rad=[1.57, 0, 0], fx=6200.0, fy=6200.0,
                cx=2736.0, cy=1824.0)
    base.update(kwargs)
    with pytest.raises(ValueError, match=match):
        CameraModel(**base)


def test_other_validation():
    cam = east()
    with pytest.raises(ValueError, match="points_m"):
        cam.project([1.0, 2.0])
    with pytest.raises(ValueError, match="pixels"):
        cam.unproject([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="behind the camera"):
        cam.project_jacobians([[0.0, -300.0, 31.0]])
    with pytest.raises(ValueError, match="image_size_px"):
        CameraModel([0, 0, 0], [0, 0, 0], 100.0, 100.0, 50.0, 50.0).in_image([1.0, 1.0])
    with pytest.raises(ValueError, match="factor"):
        cam.scaled(0.0)
    with pytest.raises(ValueError, match="rotation"):
        orientation_from_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="rotation"):
        orientation_from_rotation(np.eye(2))
    with pytest.raises(ValueError, match="target_m"):
        look_at_orientation([0, 0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match="orientation"):
        rotation_from_orientation([0.0, 0.0])


def test_undistort_marks_non_convergence():
    strong = np.array([0.9, 0.0, 0.0, 0.0, 0.0])
    out = undistort(np.array([[0.01, 0.0], [50.0, 0.0]]), strong, iterations=3)
    assert np.all(np.isfinite(out[0])) and np.all(np.isnan(out[1]))

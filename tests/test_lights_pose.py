"""Light detection, robust matching and camera orientation, on rendered photographs."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.optimize import least_squares

from flyby.photogrammetry.lights import Spots, detect_spots, match_lights, to_gray
from flyby.photogrammetry.pose import (
    estimate_pose,
    initial_orientation,
    orientation_from_rays,
    planar_pose,
    refine_pose,
)
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, default_lights, render_photo

NAMES, LIGHTS = default_lights()
DIST = (-0.04, 0.02, 0.0, 0.0, 0.0)


def east(orientation_deg=(90.0, 2.0, 0.4), scale=0.25):
    return CameraModel([0.0, -152.0, 31.0], np.radians(orientation_deg), 6200.0, 6200.0,
                       2735.5, 1823.5, DIST, (5472, 3648), "east").scaled(scale)


def usable(r, cam, margin=8.0):
    return sorted(i for i, s in enumerate(r.light_state)
                  if s == "visible" and cam.in_image(r.light_px[i], margin))


def nearest_errors(spots, r, idx):
    out = []
    for i in idx:
        d = np.linalg.norm(spots.uv - r.light_px[i], axis=1)
        out.append(spots.uv[np.argmin(d)] - r.light_px[i])
    return np.array(out)


@pytest.mark.parametrize(("scale", "seed"), [(0.25, 0), (0.25, 1), (0.5, 2)])
def test_centroids_within_a_tenth_of_a_pixel(scale, seed):
    cam = east(scale=scale)
    r = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=2.5), seed=seed)
    spots = detect_spots(r.image)
    idx = usable(r, cam)
    assert len(idx) >= 10
    err = nearest_errors(spots, r, idx)
    assert np.abs(err).max() < 0.1
    assert np.sqrt(np.mean(err ** 2)) < 0.03


def test_centroids_under_blur_haze_vignetting_jpeg():
    cam = east()
    nz = Nuisances(noise_std=2.0, blur_sigma_px=0.8, visibility_m=4000.0, vignetting=0.3,
                   jpeg_quality=85, exposure=1.1)
    r = render_photo(cam, LIGHTS, nuisances=nz, seed=5)
    spots = detect_spots(r.image, sigma_px=np.hypot(1.6, 0.8))
    err = nearest_errors(spots, r, usable(r, cam))
    assert np.sqrt(np.mean(err ** 2)) < 0.1


def test_detection_on_gray_input_and_region():
    cam = east()
    r = render_photo(cam, LIGHTS, seed=6)
    gray = to_gray(r.image)
    assert gray.ndim == 2
    all_spots = detect_spots(gray)
    region = np.zeros(gray.shape, bool)
    region[:, : gray.shape[1] // 2] = True
    left = detect_spots(gray, region=region)
    assert 0 < len(left.uv) < len(all_spots.uv)
    assert np.all(left.uv[:, 0] < gray.shape[1] // 2 + 8)


def test_pose_from_rendered_lights_with_a_poor_first_guess():
    errs = []
    for seed in range(3):
        rng = np.random.default_rng(seed)
        true = np.array([90.0, 2.0, 0.0]) + rng.uniform(-1, 1, 3) * [2.0, 0.8, 1.5]
        cam = east(true)
        r = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=2.0), seed=seed)
        guess = cam.with_orientation(cam.orientation_rad + np.radians(rng.uniform(-3, 3, 3)))
        m = match_lights(detect_spots(r.image), LIGHTS, guess)
        assert m.success, m.message
        assert set(usable(r, cam)) <= set(m.light_index) <= set(usable(r, cam, 7.0))
        errs.append(np.degrees(m.pose.orientation_rad - cam.orientation_rad))
        assert m.pose.reprojection_rms_px < 0.05
    assert np.abs(errs).max() < 0.005         # the target, here at 1/4 size


def test_pose_covariance_is_honest_on_rendered_photos():
    z = []
    for seed in range(10, 22):
        rng = np.random.default_rng(seed)
        cam = east(np.array([90.0, 2.0, 0.0]) + rng.uniform(-1, 1, 3) * [2.0, 0.8, 1.5])
        r = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=2.0), seed=seed)
        m = match_lights(detect_spots(r.image), LIGHTS, cam)
        z.append((m.pose.orientation_rad - cam.orientation_rad) / m.pose.std_rad)
    rms = np.sqrt(np.mean(np.square(z), axis=0))
    assert np.all(rms < 1.6) and np.all(rms > 0.2), rms


def test_pose_covariance_is_honest_with_pixel_noise():
    cam = east()
    uv = cam.project(LIGHTS)
    vis = cam.in_image(uv, 8)
    z = []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        noisy = uv[vis] + rng.normal(0.0, 0.1, (vis.sum(), 2))
        p = estimate_pose(cam, LIGHTS[vis], noisy)
        z.append((p.orientation_rad - cam.orientation_rad) / p.std_rad)
    rms = np.sqrt(np.mean(np.square(z), axis=0))
    assert np.all(np.abs(rms - 1.0) < 0.15), rms
    known = estimate_pose(cam, LIGHTS[vis], noisy, pixel_sigma=0.1)
    assert known.sigma_px == 0.1 and np.allclose(known.std_rad, p.std_rad, rtol=0.5)


def test_spurious_missing_and_occluded_lights():
    cam = east()
    base = render_photo(cam, LIGHTS, seed=7)
    vis = usable(base, cam)
    nz = Nuisances(noise_std=2.0, spurious_spots=12, missing_lights=(vis[0], vis[3]),
                   occluded_lights=(vis[1],))
    r = render_photo(cam, LIGHTS, nuisances=nz, seed=7)
    guess = cam.with_orientation(cam.orientation_rad + np.radians([2.5, -1.5, 2.0]))
    m = match_lights(detect_spots(r.image), LIGHTS, guess)
    assert m.success
    assert vis[0] not in m.light_index and vis[3] not in m.light_index
    assert vis[1] not in m.light_index                  # the half-hidden light is rejected
    assert set(vis) - {vis[0], vis[1], vis[3]} <= set(m.light_index)
    assert set(m.light_index) <= set(usable(r, cam, 7.0))
    assert np.abs(np.degrees(m.pose.orientation_rad - cam.orientation_rad)).max() < 0.005
    for si in m.spot_index:                             # no spurious spot was used
        assert np.min(np.linalg.norm(r.spurious_px - detect_spots(r.image).uv[si],
                                     axis=1)) > 1.0


def test_camera_without_first_guess_is_found():
    cam = east((91.5, 2.5, -0.8))
    r = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=2.0), seed=8)
    site = SimpleNamespace(name="east", position_m=cam.position_m, fx=cam.fx, fy=cam.fy,
                           cx=cam.cx, cy=cam.cy, distortion=cam.distortion,
                           orientation_deg=None, image_size_px=cam.image_size_px)
    m = match_lights(detect_spots(r.image), LIGHTS, site)
    assert m.success
    assert np.abs(np.degrees(m.pose.orientation_rad - cam.orientation_rad)).max() < 0.005


def test_too_few_lights_is_a_failure_not_a_crash():
    cam = east()
    r = render_photo(cam, LIGHTS, seed=9)
    spots = detect_spots(r.image)
    m = match_lights(Spots(spots.uv[:2], spots.flux[:2], spots.peak[:2], spots.size_px[:2],
                           spots.edge[:2], spots.noise_dn), LIGHTS, cam)
    assert not m.success and "too few" in m.message and m.pose is None
    m = match_lights(np.zeros((0, 2)), LIGHTS, cam)
    assert not m.success
    away = cam.with_orientation(cam.orientation_rad + np.radians([0.0, 40.0, 0.0]))
    m = match_lights(spots, LIGHTS, away, max_rotation_deg=3.0)
    assert not m.success


def test_starts_agree_and_gauss_newton_matches_scipy():
    cam = east()
    uv = cam.project(LIGHTS)
    vis = cam.in_image(uv, 8)
    rng = np.random.default_rng(3)
    noisy = uv[vis] + rng.normal(0.0, 0.05, (vis.sum(), 2))
    guess = cam.with_orientation(cam.orientation_rad + np.radians([3.0, -2.0, 2.0]))
    a_rays = initial_orientation(guess, LIGHTS[vis], noisy)
    a_ippe, centre = planar_pose(guess, LIGHTS[vis], noisy)
    assert np.abs(np.degrees(a_rays - cam.orientation_rad)).max() < 0.01
    assert np.abs(np.degrees(a_ippe - cam.orientation_rad)).max() < 0.3
    assert np.linalg.norm(centre - cam.position_m) < 3.0
    p1 = estimate_pose(guess, LIGHTS[vis], noisy, start="rays")
    p2 = estimate_pose(guess, LIGHTS[vis], noisy, start="ippe")
    assert np.allclose(p1.orientation_rad, p2.orientation_rad, atol=1e-10)
    ref = least_squares(lambda a: (cam.with_orientation(a).project(LIGHTS[vis]) - noisy).ravel(),
                        guess.orientation_rad, xtol=1e-15, ftol=1e-15, gtol=1e-15)
    assert np.allclose(p1.orientation_rad, ref.x, atol=1e-10)
    assert p1.success and p1.iterations < 20
    rms = np.sqrt(np.mean(np.sum(p1.residuals_px ** 2, axis=1)))
    assert p1.reprojection_rms_px == pytest.approx(rms)
    assert np.allclose(p1.camera(cam).orientation_rad, p1.orientation_rad)


def test_refining_the_centre_too():
    cam = east()
    uv = cam.project(LIGHTS)
    vis = cam.in_image(uv, 8)
    rng = np.random.default_rng(4)
    noisy = uv[vis] + rng.normal(0.0, 0.05, (vis.sum(), 2))
    off = cam.with_position(cam.position_m + [0.02, -0.03, 0.02])
    p = refine_pose(off, LIGHTS[vis], noisy, estimate_position=True, position_sigma_m=0.05)
    assert p.covariance.shape == (6, 6)
    assert np.all(np.linalg.eigvalsh(p.covariance) > 0)
    err = p.position_m - cam.position_m
    assert np.linalg.norm(err) < 0.8 * np.linalg.norm(off.position_m - cam.position_m)
    full = np.concatenate([p.orientation_rad - cam.orientation_rad, err])
    assert full @ np.linalg.solve(p.covariance, full) < 18.5           # chi2(6), 99.5 %
    fixed = refine_pose(off, LIGHTS[vis], noisy)
    assert np.allclose(fixed.position_m, off.position_m)


def test_orientation_from_rays_is_exact():
    rng = np.random.default_rng(1)
    r_true = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    r_true *= np.sign(np.linalg.det(r_true))
    c = rng.normal(size=(6, 3))
    assert np.allclose(orientation_from_rays(c @ r_true.T, c), r_true, atol=1e-12)


def test_pose_validation():
    cam = east()
    p = LIGHTS[:5]
    uv = cam.project(p)
    with pytest.raises(ValueError, match="points_m"):
        refine_pose(cam, p[:, :2], uv)
    with pytest.raises(ValueError, match="pixels"):
        refine_pose(cam, p, uv[:3])
    with pytest.raises(ValueError, match="finite"):
        refine_pose(cam, p, np.full_like(uv, np.nan))
    with pytest.raises(ValueError, match="at least 2"):
        refine_pose(cam, p[:1], uv[:1])
    with pytest.raises(ValueError, match="pixel_sigma"):
        refine_pose(cam, p, uv, pixel_sigma=0.0)
    with pytest.raises(ValueError, match="pixel_sigma_floor"):
        refine_pose(cam, p, uv, pixel_sigma_floor=-1.0)
    with pytest.raises(ValueError, match="position_sigma_m"):
        refine_pose(cam, p, uv, estimate_position=True, position_sigma_m=0.0)
    with pytest.raises(ValueError, match="at least 4"):
        planar_pose(cam, p[:3], uv[:3])
    with pytest.raises(ValueError, match="start"):
        estimate_pose(cam, p, uv, start="dlt")
    with pytest.raises(ValueError, match="world_dirs"):
        orientation_from_rays(np.ones((1, 3)), np.ones((1, 3)))
    with pytest.raises(ValueError, match="behind"):
        refine_pose(cam, np.array([[0.0, -400.0, 0.0], [1.0, -400.0, 0.0]]), uv[:2])


def test_detection_validation():
    img = np.zeros((50, 50, 3), np.uint8)
    with pytest.raises(ValueError, match="sigma_px"):
        detect_spots(img, sigma_px=0.0)
    with pytest.raises(ValueError, match="threshold_fraction"):
        detect_spots(img, threshold_fraction=1.0)
    with pytest.raises(ValueError, match="region"):
        detect_spots(img, region=np.ones((10, 10), bool))
    with pytest.raises(ValueError, match="image"):
        to_gray(np.zeros((5, 5, 4), np.uint8))
    with pytest.raises(ValueError, match="image_size_px"):
        match_lights(np.zeros((3, 2)), LIGHTS, CameraModel([0, -152, 31], [1.57, 0, 0],
                                                            100.0, 100.0, 50.0, 50.0))

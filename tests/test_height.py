"""Aircraft detection and the height of the reference point, on rendered photographs."""

import numpy as np
import pytest

from flyby.photogrammetry.aircraft_detect import detect_aircraft, sky_model
from flyby.photogrammetry.lights import detect_spots, match_lights
from flyby.physics.aircraft_mesh import twin_jet_mesh
from flyby.physics.camera import CameraModel
from flyby.physics.height import (
    Fuselage,
    fuselage_from_endpoints,
    height_from_length,
    height_from_plane,
    ray_plane_point,
    triangulate,
)
from flyby.simulation.render import Nuisances, default_lights, render_photo

NAMES, LIGHTS = default_lights()
LENGTH, DIAM, REF = 20.6, 2.8, 6.0
MESH = twin_jet_mesh(LENGTH, DIAM, REF)
DIST = (-0.03, 0.01, 0.0, 0.0, 0.0)
NZ = Nuisances(noise_std=2.0, blur_sigma_px=0.4, spurious_spots=2)


def camera(name, orientation_deg, scale=0.25):
    pos = {"east": [0.0, -152.0, 31.0], "west": [0.0, 160.0, 12.0]}[name]
    return CameraModel(pos, np.radians(orientation_deg), 6200.0, 6200.0, 2735.5, 1823.5, DIST,
                       (5472, 3648), name).scaled(scale)


EAST = camera("east", (90.3, 2.1, 0.3))
WEST = camera("west", (-89.6, 3.9, -0.2))


def measure(cam, position, attitude_deg, seed, nz=NZ):
    """Render, then lights -> pose -> aircraft, as `flyby process` does."""
    r = render_photo(cam, LIGHTS, aircraft=MESH, aircraft_position_m=position,
                     aircraft_attitude_rad=np.radians(attitude_deg), nuisances=nz, seed=seed)
    guess = cam.with_orientation(cam.orientation_rad + np.radians([1.5, -0.8, 1.0]))
    m = match_lights(detect_spots(r.image, sigma_px=np.hypot(1.6, nz.blur_sigma_px)), LIGHTS,
                     guess)
    assert m.success, m.message
    pcam = m.pose.camera(guess)
    det = detect_aircraft(r.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                          reference_station_m=REF, camera=pcam)
    assert det.found, det.message
    return r, m, pcam, det


GEOMETRIES = [([5.0, 0.0, 45.0], (1.0, 3.0, 0.0)), ([-35.0, 8.0, 42.0], (-1.5, 5.0, 180.0)),
              ([30.0, -12.0, 50.0], (0.5, 2.0, 0.5)), ([0.0, 15.0, 46.0], (2.0, 4.0, 179.0))]


@pytest.mark.parametrize(("k", "geometry"), list(enumerate(GEOMETRIES)))
def test_reference_point_pixel_on_rendered_photos(k, geometry):
    pos, att = geometry
    r, m, pcam, det = measure(EAST, pos, att, seed=k)
    assert np.linalg.norm(det.reference_px - r.reference_px) < 1.5
    assert np.linalg.norm(det.nose_px - r.nose_px) < 2.0
    assert np.linalg.norm(det.tail_px - r.tail_px) < 2.0
    assert det.length_px == pytest.approx(np.linalg.norm(r.nose_px - r.tail_px), rel=0.01)
    assert np.dot(det.axis_direction, r.nose_px - r.tail_px) > 0
    u0, v0, u1, v1 = det.bbox
    overlap = (det.mask & r.silhouette[v0:v1, u0:u1]).sum() / r.silhouette.sum()
    assert overlap > 0.97 and det.mask.sum() < 1.05 * r.silhouette.sum()


def test_height_one_camera_on_the_centreline():
    r, m, pcam, det = measure(EAST, [5.0, 0.0, 45.0], (1.0, 3.0, 0.0), seed=11)
    h = height_from_plane(pcam, det.reference_px, pixel_cov=det.reference_cov_px2,
                          orientation_cov=m.pose.covariance)
    assert abs(h.height_m - 45.0) < 0.3 and h.method == "plane"
    assert abs(h.position_m[0] - 5.0) < 0.5 and h.position_m[1] == pytest.approx(0.0)
    assert 0.0 < h.height_std_m < 0.3


def test_lateral_offset_from_the_fuselage_length():
    truth = np.array([-20.0, 12.0, 47.0])
    r, m, pcam, det = measure(EAST, truth, (0.5, 4.0, 180.0), seed=12)
    naive = height_from_plane(pcam, det.reference_px)
    assert abs(naive.height_m - truth[2]) > 0.8          # the centreline assumption fails
    h = height_from_length(pcam, det.nose_px, det.tail_px, Fuselage(LENGTH, REF),
                           nose_cov=det.nose_cov_px2, tail_cov=det.tail_cov_px2,
                           orientation_cov=m.pose.covariance)
    assert abs(h.height_m - truth[2]) < 0.3 and abs(h.y_plane_m - truth[1]) < 1.5
    assert np.degrees(h.pitch_rad) == pytest.approx(4.0, abs=0.5)
    assert h.method == "length"


def test_two_cameras_triangulate_a_lateral_offset():
    truth = np.array([10.0, -11.0, 44.0])
    att = (1.0, 3.0, 0.0)
    _, m1, c1, d1 = measure(EAST, truth, att, seed=13)
    _, m2, c2, d2 = measure(WEST, truth, att, seed=14)
    h = triangulate([c1, c2], [d1.reference_px, d2.reference_px],
                    pixel_covs=[d1.reference_cov_px2, d2.reference_cov_px2],
                    orientation_covs=[m1.pose.covariance, m2.pose.covariance])
    assert abs(h.height_m - truth[2]) < 0.15 and abs(h.y_plane_m - truth[1]) < 1.0
    assert np.linalg.norm(h.position_m - truth) < 0.5 and h.method == "triangulation"
    assert h.miss_distance_m < 0.2


def test_height_std_is_honest_over_seeds_and_geometries():
    rng = np.random.default_rng(20)
    z = []
    for k in range(6):
        truth = np.array([rng.uniform(-35, 35), rng.uniform(-15, 15), rng.uniform(40, 52)])
        att = (rng.uniform(-2, 2), rng.uniform(1, 6), 180.0 * (k % 2) + rng.uniform(-1, 1))
        _, m, pcam, det = measure(EAST, truth, att, seed=30 + k)
        h = height_from_length(pcam, det.nose_px, det.tail_px, Fuselage(LENGTH, REF),
                               nose_cov=det.nose_cov_px2, tail_cov=det.tail_cov_px2,
                               orientation_cov=m.pose.covariance)
        z.append((h.height_m - truth[2]) / h.height_std_m)
    rms = float(np.sqrt(np.mean(np.square(z))))
    assert 0.2 < rms < 2.0, z


def test_linearized_std_matches_monte_carlo():
    cam = camera("east", (90.0, 2.0, 0.0), scale=1.0)
    ref = np.array([3.0, 0.0, 45.0])
    uv = cam.project(ref)
    pix_cov = np.diag([0.6, 0.2]) ** 2
    ori_cov = np.diag(np.radians([0.002, 0.003, 0.002])) ** 2
    h = height_from_plane(cam, uv, pixel_cov=pix_cov, orientation_cov=ori_cov,
                          y_plane_std_m=0.5)
    assert np.allclose(h.position_m, ref, atol=1e-9)
    rng = np.random.default_rng(0)
    zs = []
    for _ in range(1000):
        c = cam.with_orientation(cam.orientation_rad + rng.multivariate_normal(np.zeros(3),
                                                                               ori_cov))
        p = ray_plane_point(c, uv + rng.multivariate_normal(np.zeros(2), pix_cov),
                            rng.normal(0.0, 0.5))
        zs.append(p[2])
    assert np.std(zs) == pytest.approx(h.height_std_m, rel=0.13)
    assert np.all(np.linalg.eigvalsh(h.covariance_m2) >= -1e-12)


def test_fuselage_from_endpoints_is_exact():
    cam = camera("east", (90.0, 2.0, 0.0), scale=1.0)
    nose, tail = np.array([16.0, 9.0, 46.0]), np.array([16.0 - 20.5, 9.0, 44.9])
    tail = nose + (tail - nose) / np.linalg.norm(tail - nose) * LENGTH
    n3, t3, y = fuselage_from_endpoints(cam, cam.project(nose), cam.project(tail), LENGTH)
    assert np.allclose(n3, nose, atol=1e-8) and np.allclose(t3, tail, atol=1e-8)
    assert y == pytest.approx(9.0, abs=1e-9)
    h = height_from_length(cam, cam.project(nose), cam.project(tail), Fuselage(LENGTH, REF))
    assert np.allclose(h.position_m, nose + REF / LENGTH * (tail - nose), atol=1e-8)
    assert h.height_std_m == 0.0


def test_triangulation_is_exact_and_its_std_honest():
    c1 = camera("east", (90.0, 2.0, 0.0), scale=1.0)
    c2 = camera("west", (-90.0, 4.0, 0.0), scale=1.0)
    p = np.array([-12.0, 7.0, 48.0])
    uv = [c1.project(p), c2.project(p)]
    h = triangulate([c1, c2], uv, pixel_covs=[0.5, 0.5])
    assert np.allclose(h.position_m, p, atol=1e-8) and h.miss_distance_m < 1e-8
    rng = np.random.default_rng(1)
    zs = [triangulate([c1, c2], [u + rng.normal(0, 0.5, 2) for u in uv]).position_m
          for _ in range(500)]
    assert np.std(np.array(zs)[:, 2]) == pytest.approx(h.height_std_m, rel=0.13)
    assert np.std(np.array(zs)[:, 1]) == pytest.approx(h.y_plane_std_m, rel=0.13)


def test_no_aircraft_and_cut_aircraft_are_reported():
    r = render_photo(EAST, LIGHTS, nuisances=NZ, seed=40)
    det = detect_aircraft(r.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                          reference_station_m=REF, camera=EAST)
    assert not det.found and "no aircraft" in det.message
    assert np.all(np.isnan(det.reference_px))
    edge = render_photo(EAST, LIGHTS, aircraft=MESH, aircraft_position_m=[62.0, 0.0, 45.0],
                        nuisances=NZ, seed=41)
    det = detect_aircraft(edge.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                          reference_station_m=REF, camera=EAST)
    assert not det.found and "border" in det.message
    # below the tower camera the aircraft is seen against the ground: found all the same
    # (issue 13: a local background, not the sky's), its tips within 2 px
    low = render_photo(EAST, LIGHTS, aircraft=MESH, aircraft_position_m=[0.0, 0.0, 20.0],
                       nuisances=NZ, seed=42)
    det = detect_aircraft(low.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                          reference_station_m=REF, camera=EAST)
    assert det.found, det.message
    assert np.linalg.norm(det.nose_px - low.nose_px) < 2.0
    assert np.linalg.norm(det.tail_px - low.tail_px) < 2.0


def test_detection_without_camera_and_with_region():
    r = render_photo(EAST, LIGHTS, aircraft=MESH, aircraft_position_m=[0.0, 0.0, 45.0],
                     nuisances=NZ, seed=43)
    region = np.zeros(r.image.shape[:2], bool)
    region[: int(EAST.cy)] = True
    det = detect_aircraft(r.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                          reference_station_m=REF, region=region, nose_direction=+1)
    assert det.found and np.linalg.norm(det.reference_px - r.reference_px) < 1.5
    flipped = detect_aircraft(r.image, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                              reference_station_m=REF, region=region, nose_direction=-1)
    assert flipped.nose_px[0] < flipped.tail_px[0]


def test_sky_model_fits_a_gradient():
    vv, uu = np.mgrid[0:60, 0:80]
    img = np.stack([100 + 0.5 * uu + 0.01 * vv ** 2, 150 - 0.3 * vv, 200 + 0 * uu], -1)
    mask = np.ones((60, 80), bool)
    img[20:30, 30:40] = 0.0
    mask[20:30, 30:40] = False
    model = sky_model(img, mask)
    assert np.abs(model[mask] - img[mask]).max() < 1e-3
    with pytest.raises(ValueError, match="region"):
        sky_model(img, np.zeros((60, 80), bool))


def test_height_validation():
    cam = camera("east", (90.0, 2.0, 0.0))
    uv = cam.project([0.0, 0.0, 45.0])
    with pytest.raises(ValueError, match="uv"):
        height_from_plane(cam, [1.0, np.nan])
    with pytest.raises(ValueError, match="pixel_cov"):
        height_from_plane(cam, uv, pixel_cov=np.ones((3, 3)))
    with pytest.raises(ValueError, match="orientation_cov"):
        height_from_plane(cam, uv, orientation_cov=-np.eye(3))
    with pytest.raises(ValueError, match="y_plane_std_m"):
        height_from_plane(cam, uv, y_plane_std_m=-1.0)
    with pytest.raises(ValueError, match="behind the camera"):
        ray_plane_point(cam, uv, -200.0)
    with pytest.raises(ValueError, match="fuselage_length_m"):
        fuselage_from_endpoints(cam, uv, uv + 5, 0.0)
    with pytest.raises(ValueError, match="coincide"):
        fuselage_from_endpoints(cam, uv, uv, LENGTH)
    with pytest.raises(ValueError, match="reference_station_m"):
        height_from_length(cam, uv, uv + 50, Fuselage(LENGTH, 30))
    with pytest.raises(ValueError, match="length_std_m"):
        height_from_length(cam, uv, uv + 50, Fuselage(LENGTH, REF, length_std_m=-1.0))
    with pytest.raises(ValueError, match="2 cameras"):
        triangulate([cam], [uv])
    with pytest.raises(ValueError, match="parallel"):
        triangulate([cam, cam], [uv, uv])
    img = np.zeros((50, 60, 3), np.uint8)
    with pytest.raises(ValueError, match="image"):
        detect_aircraft(img[..., 0], fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                        reference_station_m=REF)
    with pytest.raises(ValueError, match="fuselage_diameter_m"):
        detect_aircraft(img, fuselage_length_m=LENGTH, fuselage_diameter_m=30.0,
                        reference_station_m=REF)
    with pytest.raises(ValueError, match="reference_station_m"):
        detect_aircraft(img, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                        reference_station_m=-1.0)
    with pytest.raises(ValueError, match="region"):
        detect_aircraft(img, fuselage_length_m=LENGTH, fuselage_diameter_m=DIAM,
                        reference_station_m=REF, region=np.ones((5, 5), bool))


def test_cross_plane_triangulation_ignores_the_time_between_exposures():
    c1 = camera("east", (90.0, 2.0, 0.0), scale=1.0)
    c2 = camera("west", (-90.0, 4.0, 0.0), scale=1.0)
    p1 = np.array([-12.0, 7.0, 48.0])
    p2 = p1 + [9.0, 0.0, 0.0]                      # 0.12 s later at 75 m/s
    uv = [c1.project(p1), c2.project(p2)]
    skewed = triangulate([c1, c2], uv)
    assert abs(skewed.height_m - 48.0) > 0.05
    h = triangulate([c1, c2], uv, cross_plane=True, pixel_covs=[0.5, 0.5])
    assert np.allclose(h.position_m, p1, atol=1e-8)
    assert h.miss_distance_m == pytest.approx(9.0) and h.height_std_m > 0
    with pytest.raises(ValueError, match="cross-runway"):
        triangulate([c1, c1.with_position([50.0, -152.0, 31.0])], [uv[0], uv[0]],
                    cross_plane=True)

"""Synthetic tower photographs: truth consistency, the aircraft mesh, nuisances."""

import numpy as np
import pytest

from flyby.physics.aircraft_mesh import (
    PART_NAMES,
    body_to_runway,
    body_to_runway_matrix,
    twin_jet_mesh,
)
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, RunwayLayout, default_lights, render_photo

NAMES, LIGHTS = default_lights()
MESH = twin_jet_mesh()


def small_east(dist=(-0.04, 0.01, 0.0, 0.0, 0.0), roll_deg=0.4):
    return CameraModel([0.0, -152.0, 31.0], np.radians([90.0, 2.0, roll_deg]), 6200.0, 6200.0,
                       2735.5, 1823.5, dist, (5472, 3648), "east").scaled(0.25)


def test_default_lights_layout():
    assert len(NAMES) == len(LIGHTS) == len(set(NAMES))
    edge = [p for n, p in zip(NAMES, LIGHTS, strict=True) if n.startswith("E")]
    assert len(edge) == 22 and {abs(p[1]) for p in edge} == {22.5}
    assert np.allclose(sorted({p[0] for p in edge}), np.arange(-300, 301, 60))


def test_mesh_geometry():
    v = MESH.vertices_m
    fus = np.unique(MESH.faces[MESH.part == PART_NAMES.index("fuselage")])
    assert v[fus, 0].max() == pytest.approx(6.0, abs=1e-9)            # nose at +ref station
    assert v[fus, 0].min() == pytest.approx(6.0 - 20.6, abs=1e-9)     # tail tip
    assert np.abs(v[fus, 1]).max() == pytest.approx(1.4, rel=1e-6)    # radius
    assert np.allclose(MESH.nose_m, [6.0, 0, 0]) and np.allclose(MESH.tail_m, [-14.6, 0, 0])
    assert MESH.faces.max() < len(v) and MESH.faces.min() >= 0
    assert set(np.unique(MESH.part)) == set(range(len(PART_NAMES)))
    wing = np.unique(MESH.faces[MESH.part == PART_NAMES.index("wing")])
    assert np.ptp(v[wing, 1]) == pytest.approx(2 * 0.52 * 20.6, rel=1e-6)  # span
    assert v[:, 0].max() <= 6.0 + 1e-9                                # nothing ahead of nose
    fin = np.unique(MESH.faces[MESH.part == PART_NAMES.index("fin")])
    assert v[fin, 0].min() > MESH.tail_m[0]                          # fin ends before tail
    big = twin_jet_mesh(30.0, 4.0, 10.0)
    assert np.ptp(big.vertices_m[:, 0]) > np.ptp(v[:, 0]) * 1.4


def test_body_to_runway():
    assert np.allclose(body_to_runway_matrix([0, 0, 0]), np.diag([1, -1, -1]))
    p = body_to_runway(np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]), [5, 0, 45],
                       [0.0, 0.0, np.pi])
    assert np.allclose(p, [[4, 0, 45], [5, 1, 45], [5, 0, 44]], atol=1e-12)
    nose_up = body_to_runway_matrix([0.0, np.radians(10), 0.0]) @ [1.0, 0, 0]
    assert nose_up[2] == pytest.approx(np.sin(np.radians(10)))
    right_down = body_to_runway_matrix([np.radians(10), 0.0, 0.0]) @ [0, 1.0, 0]
    assert right_down[2] < 0 and right_down[1] < 0


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"fuselage_length_m": -1.0}, "fuselage_length_m"),
    ({"fuselage_diameter_m": 15.0}, "fuselage_diameter_m"),
    ({"reference_station_m": 25.0}, "reference_station_m"),
    ({"n_around": 4}, "n_around"),
])
def test_mesh_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        twin_jet_mesh(**kwargs)
    with pytest.raises(ValueError, match="attitude_rad"):
        body_to_runway_matrix([0.0, 1.0])
    with pytest.raises(ValueError, match="position_m"):
        body_to_runway(np.zeros((1, 3)), [0.0, 1.0], [0, 0, 0])


def test_truth_of_lights_and_aircraft():
    cam = small_east()
    r = render_photo(cam, LIGHTS, aircraft=MESH, aircraft_position_m=[5.0, 0.0, 45.0],
                     aircraft_attitude_rad=np.radians([1.0, 3.0, 0.0]), seed=2)
    assert r.image.shape == (912, 1368, 3) and r.image.dtype == np.uint8
    assert np.allclose(r.light_px, cam.project(LIGHTS))
    inside = cam.in_image(r.light_px)
    assert all((s == "outside") != ok for s, ok in zip(r.light_state, inside, strict=True))
    assert sum(s == "visible" for s in r.light_state) >= 10
    assert np.allclose(r.reference_px, cam.project([5.0, 0.0, 45.0]))
    assert r.nose_px[0] > r.reference_px[0] > r.tail_px[0]         # flying +x: nose right
    u, v = np.round(r.reference_px).astype(int)
    assert r.silhouette[v, u]
    area = r.silhouette.sum()                                       # ~ side view of a jet
    length_px = np.linalg.norm(r.nose_px - r.tail_px)
    assert 0.12 * length_px ** 2 < area < 0.35 * length_px ** 2
    sky = r.image[20, 20].astype(int)
    assert sky[2] > sky[0] + 30                                     # blue sky
    ground = r.image[-5, 5].astype(int)
    assert ground[1] > ground[2]                                    # green grass


def test_light_blob_centroid_is_truth():
    """Without noise or saturation the blob's centroid is the projected light, to 0.01 px."""
    cam = small_east()
    nz = Nuisances(noise_std=0.0, light_peak_dn=120.0)
    with_l = render_photo(cam, LIGHTS, nuisances=nz, seed=1).image.astype(float)
    without = render_photo(cam, LIGHTS[:0], nuisances=nz, seed=1).image.astype(float)
    diff = (with_l - without).sum(axis=2)
    r = render_photo(cam, LIGHTS, nuisances=nz, seed=1)
    checked = 0
    for uv, s in zip(r.light_px, r.light_state, strict=True):
        if s != "visible":
            continue
        iu, iv = np.round(uv).astype(int)
        win = diff[iv - 9:iv + 10, iu - 9:iu + 10]
        vv, uu = np.mgrid[iv - 9:iv + 10, iu - 9:iu + 10]
        c = np.array([(win * uu).sum(), (win * vv).sum()]) / win.sum()
        assert np.linalg.norm(c - uv) < 0.01
        checked += 1
    assert checked >= 10


def test_nuisances_change_the_photo_as_asked():
    cam = small_east()
    base = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0.0), seed=3)
    vis = [i for i, s in enumerate(base.light_state) if s == "visible"]
    nz = Nuisances(noise_std=0.0, missing_lights=(vis[0],), occluded_lights=(vis[1],),
                   spurious_spots=4)
    r = render_photo(cam, LIGHTS, nuisances=nz, seed=3)
    assert r.light_state[vis[0]] == "missing" and r.light_state[vis[1]] == "occluded"
    iu, iv = np.round(base.light_px[vis[0]]).astype(int)
    assert r.image[iv, iu].sum() < base.image[iv, iu].sum() - 200    # the light is gone
    assert r.spurious_px.shape == (4, 2)
    for u, v in r.spurious_px:
        assert r.image[int(round(v)), int(round(u))].max() > 150
    noisy = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=3.0), seed=3).image
    d = noisy.astype(float) - base.image
    assert 2.5 < d[100:300, 100:300].std() < 3.5 and abs(d[100:300].mean()) < 0.3
    blurred = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, blur_sigma_px=2.0),
                           seed=3).image
    iu, iv = np.round(base.light_px[vis[2]]).astype(int)
    assert blurred[iv, iu].sum() < base.image[iv, iu].sum()
    dim = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, exposure=0.5), seed=3)
    assert dim.image[20:100].mean() == pytest.approx(0.5 * base.image[20:100].mean(), rel=0.02)
    vig = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, vignetting=0.4), seed=3)
    assert vig.image[2, 2].mean() < 0.7 * base.image[2, 2].mean()
    assert abs(vig.image[456, 684].mean() - base.image[456, 684].mean()) < 3
    jpg = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, jpeg_quality=60), seed=3)
    err = np.abs(jpg.image.astype(float) - base.image)
    assert 0 < err.mean() < 3
    hazy = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, visibility_m=1500.0),
                        seed=3)
    texture = base.image[560:740, :, 1].astype(float).std(axis=1).mean()  # texture fades
    assert hazy.image[560:740, :, 1].astype(float).std(axis=1).mean() < 0.8 * texture


def test_aircraft_motion_blur_and_stripes():
    cam = small_east()
    kw = dict(aircraft=MESH, aircraft_position_m=[0.0, 0.0, 45.0], seed=4)
    sharp = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0), **kw)
    moving = render_photo(cam, LIGHTS, nuisances=Nuisances(noise_std=0, aircraft_motion_px=6),
                          **kw)
    assert np.array_equal(sharp.silhouette, moving.silhouette)
    assert np.abs(sharp.image.astype(int) - moving.image).max() > 50
    stripes = render_photo(cam, LIGHTS, runway=RunwayLayout(side_stripes=True),
                           nuisances=Nuisances(noise_std=0), seed=4)
    assert np.abs(stripes.image.astype(int) - sharp.image).sum() > 0


def test_aircraft_outside_the_view_gives_empty_truth():
    cam = small_east()
    r = render_photo(cam, LIGHTS, aircraft=MESH, aircraft_position_m=[400.0, 0.0, 45.0])
    assert not r.silhouette.any()
    assert not cam.in_image(r.reference_px)


@pytest.mark.parametrize(("nz", "match"), [
    (Nuisances(noise_std=-1.0), "noise_std"),
    (Nuisances(blur_sigma_px=-1.0), "blur_sigma_px"),
    (Nuisances(visibility_m=0.0), "visibility_m"),
    (Nuisances(exposure=0.0), "exposure"),
    (Nuisances(vignetting=1.0), "vignetting"),
    (Nuisances(jpeg_quality=0), "jpeg_quality"),
    (Nuisances(missing_lights=(99,)), "missing_lights"),
    (Nuisances(occluded_lights=(-1,)), "occluded_lights"),
    (Nuisances(spurious_spots=-2), "spurious_spots"),
    (Nuisances(light_sigma_px=0.0), "light_sigma_px"),
])
def test_render_validation(nz, match):
    with pytest.raises(ValueError, match=match):
        render_photo(small_east(), LIGHTS, nuisances=nz)


def test_render_argument_validation():
    with pytest.raises(ValueError, match="image_size_px"):
        render_photo(CameraModel([0, 0, 10], [0, 0, 0], 100.0, 100.0, 50, 50), LIGHTS)
    with pytest.raises(ValueError, match="lights_m"):
        render_photo(small_east(), [[0.0, np.nan, 0.0]])
    with pytest.raises(ValueError, match="aircraft_position_m"):
        render_photo(small_east(), LIGHTS, aircraft=MESH)

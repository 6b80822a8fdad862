"""Photographs of a simulated campaign: rendered at their true poses, processed to heights."""

import json
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flowangles.simulation.io import write_simulation
from flowangles.simulation.photos import (
    attitude_from_rotation,
    render_campaign_photos,
    scale_site_camera,
    site_from_document,
)
from flowangles.simulation.simulator import SimulationConfig, build_campaign, default_campaign
from flyby.io.site import read_photos, read_site
from flyby.photogrammetry.process import process_folder
from flyby.physics.aircraft_mesh import body_to_runway_matrix
from flyby.physics.camera import CameraModel

SCALE = 0.25


@pytest.fixture(scope="module")
def simulated(tmp_path_factory):
    """The tower passes of the small campaign (two photos each), written by the simulator."""
    t0 = time.perf_counter()
    cfg = SimulationConfig(small=True)
    specs = [s for s in default_campaign(cfg) if s.kind == "flyby"]
    campaign = build_campaign(cfg, specs)
    paths = write_simulation(tmp_path_factory.mktemp("sim"), campaign, photos=False)
    return campaign, paths, time.perf_counter() - t0


def test_heights_from_the_simulated_photos_match_the_truth(simulated, tmp_path):
    campaign, paths, t_sim = simulated
    t0 = time.perf_counter()
    rendered = render_campaign_photos(campaign, paths["flyby"], scale=SCALE, workers=2)
    t1 = time.perf_counter()
    res = process_folder(paths["flyby"], tmp_path, workers=2)
    t2 = time.perf_counter()
    truth = {Path(p["file"]).stem: p for p in
             json.loads(paths["truth"].read_text())["flyby"]["photos"]}
    n = len(campaign.photos)
    assert len(res.rows) == len(truth) == n >= 4
    dz, z = [], []
    for row in res.rows:
        t = truth[Path(row.file).stem]
        assert row.status == "ok" and row.method == "auto" and row.lights_used >= 10
        dz.append(row.height_m - t["reference_height_m"])
        z.append(dz[-1] / row.height_std_m)
        assert abs(row.y_m - t["reference_position_m"][1]) < 1.5               # m
        assert abs(row.x_m - t["reference_position_m"][0]) < 0.5               # m
    dz, z = np.array(dz), np.array(z)
    # 1368 x 912 px photos: the one-camera target (0.3 m RMS at 20 MP) is met with room
    assert np.max(np.abs(dz)) < 0.15 and np.sqrt(np.mean(dz ** 2)) < 0.1
    # the stated standard deviations are honest: normalized errors of order 1
    assert 0.3 < np.sqrt(np.mean(z ** 2)) < 2.5 and np.max(np.abs(z)) < 3.5
    assert {m.lateral_source for m in res.measurements} == {"length"}  # cameras side by side
    assert t_sim + (t1 - t0) + (t2 - t1) < 30.0
    assert len(rendered.photos) == n


def test_site_and_images_agree(simulated):
    campaign, paths, _ = simulated
    rendered = render_campaign_photos(campaign, paths["flyby"], scale=SCALE, workers=1,
                                      jpeg_quality=80)
    site = read_site(paths["flyby"])
    records = read_photos(paths["flyby"])
    assert [r.file for r in records] == [p.file for p in rendered.photos]
    assert all(r.file.endswith(".jpg") for r in records)
    assert rendered.renamed == {p.file: str(Path(p.file).with_suffix(".jpg"))
                                for p in campaign.photos if p.file.endswith(".png")}
    truth = {c["name"]: c for c in campaign.cameras_truth}
    for cam in site.cameras:
        t = truth[cam.name]
        assert cam.image_size_px == (1368, 912) == rendered.image_size_px[cam.name]
        assert cam.fx == pytest.approx(t["focal_px"] * SCALE)
        assert cam.cx == pytest.approx((t["principal_px"][0] + 0.5) * SCALE - 0.5)
        assert np.allclose(cam.distortion, t["distortion"])
    for rec, ph, pt in zip(records, rendered.photos, campaign.photos, strict=True):
        img = cv2.imread(str(paths["flyby"] / rec.file))
        assert img.shape == (912, 1368, 3)
        cam = CameraModel.from_site(site.camera(rec.camera), np.radians(
            truth[rec.camera]["orientation_deg"]))
        assert np.allclose(cam.project(pt.reference_position_m), ph.reference_px, atol=1e-9)
    csv_before = (paths["flyby"] / "photos.csv").read_text()
    again = render_campaign_photos(campaign, paths["flyby"], scale=SCALE, workers=1)
    assert read_site(paths["flyby"]).camera("east").fx == site.camera("east").fx  # idempotent
    assert again.renamed == rendered.renamed
    assert (paths["flyby"] / "photos.csv").read_text() == csv_before


@settings(max_examples=40, deadline=None)
@given(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1))
def test_attitude_from_rotation_inverts_the_mesh_rotation(roll, pitch, yaw):
    att = np.array([roll, pitch, yaw])
    r = body_to_runway_matrix(att)
    assert np.allclose(body_to_runway_matrix(attitude_from_rotation(r)), r, atol=1e-9)


def test_validation(simulated, tmp_path):
    campaign, paths, _ = simulated
    for kw, match in (({"scale": 0.0}, "scale must be in"), ({"scale": 1.5}, "scale must be"),
                      ({"jpeg_quality": 0}, "jpeg_quality"), ({"workers": 0}, "workers")):
        with pytest.raises(ValueError, match=match):
            render_campaign_photos(campaign, tmp_path, **kw)
    with pytest.raises(ValueError, match="orthonormal"):
        attitude_from_rotation(np.ones((3, 3)))
    site = site_from_document(campaign.site)
    cam = site.camera("east")
    full = CameraModel.from_site(cam, np.zeros(3))
    from dataclasses import replace
    odd = replace(cam, image_size_px=(1000, 700))
    with pytest.raises(ValueError, match="neither the full size"):
        scale_site_camera(odd, full, full.scaled(0.5))

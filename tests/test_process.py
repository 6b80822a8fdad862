"""`flyby process`: a folder of rendered photographs to flybys.csv, bad inputs as statuses."""

import json

import cv2
import numpy as np
import pytest

from flyby.clikit import build_parser, run_cli
from flyby.io.flybys_file import read_flybys_csv
from flyby.io.site import Camera, Light, PhotoRecord, Site, write_photos, write_site
from flyby.photogrammetry.overlay import write_overlays
from flyby.photogrammetry.process import measure_photo, process_folder, read_image
from flyby.physics.aircraft_mesh import twin_jet_mesh
from flyby.physics.camera import CameraModel
from flyby.simulation.render import Nuisances, default_lights, render_photo

NAMES, LIGHTS = default_lights()
LENGTH, DIAM, REF = 20.6, 2.8, 6.0
MESH = twin_jet_mesh(LENGTH, DIAM, REF)
NOMINAL = {"east": ([0.0, -152.0, 31.0], [90.0, 2.0, 0.0]),
           "west": ([0.0, 160.0, 12.0], [-90.0, 4.0, 0.0])}
TRUE_OFFSET_DEG = {"east": [0.7, -0.3, 0.4], "west": [-0.5, 0.2, -0.3]}
SCALE = 0.25


def true_camera(name):
    pos, ori = NOMINAL[name]
    return CameraModel(pos, np.radians(np.add(ori, TRUE_OFFSET_DEG[name])), 6200.0, 6200.0,
                       2735.5, 1823.5, [-0.03, 0.01, 0, 0, 0], (5472, 3648), name).scaled(SCALE)


def site_camera(name):
    cam = true_camera(name)
    return Camera(name, cam.position_m, cam.fx, cam.fy, cam.cx, cam.cy, cam.distortion,
                  np.array(NOMINAL[name][1], float), cam.image_size_px)


PASSES = [(10.0, np.array([4.0, -9.0, 45.0]), (1.0, 3.0, 0.0)),
          (60.0, np.array([-15.0, 6.0, 48.0]), (-1.0, 4.0, 180.0))]


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    d = tmp_path_factory.mktemp("flyby")
    site = Site(None, 83.0, 1012.0, 18.0, LENGTH, DIAM, REF,
                (site_camera("east"), site_camera("west")),
                tuple(Light(n, p) for n, p in zip(NAMES, LIGHTS, strict=True)))
    write_site(d, site)
    records = []
    nz = Nuisances(noise_std=2.0, spurious_spots=2, jpeg_quality=95)
    for k, (t, pos, att) in enumerate(PASSES):
        for j, name in enumerate(("east", "west")):
            r = render_photo(true_camera(name), LIGHTS, aircraft=MESH, aircraft_position_m=pos,
                             aircraft_attitude_rad=np.radians(att), nuisances=nz,
                             seed=10 * k + j)
            fname = f"p{k}_{name}.png"
            cv2.imwrite(str(d / fname), cv2.cvtColor(r.image, cv2.COLOR_RGB2BGR))
            records.append(PhotoRecord(fname, name, t + 0.05 * j))
    empty = render_photo(true_camera("east"), LIGHTS, nuisances=nz, seed=7).image
    cv2.imwrite(str(d / "empty.jpg"), cv2.cvtColor(empty, cv2.COLOR_RGB2BGR))
    dark = render_photo(true_camera("east"), LIGHTS, aircraft=MESH,
                        aircraft_position_m=[0.0, 0.0, 45.0], seed=8,
                        nuisances=Nuisances(missing_lights=tuple(range(len(LIGHTS))))).image
    cv2.imwrite(str(d / "nolights.png"), cv2.cvtColor(dark, cv2.COLOR_RGB2BGR))
    (d / "garbage.jpg").write_bytes(b"this is not a JPEG")
    records += [PhotoRecord("empty.jpg", "east", 100.0),
                PhotoRecord("nolights.png", "east", 110.0),
                PhotoRecord("garbage.jpg", "east", 120.0),
                PhotoRecord("absent.jpg", "east", 130.0),
                PhotoRecord("other.png", "north", 140.0)]
    write_photos(d, records)
    return d


def test_process_folder_heights_and_statuses(folder, tmp_path):
    res = process_folder(folder, tmp_path, workers=1)
    rows = {r.file: r for r in res.rows}
    assert len(rows) == 9 and res.n_ok == 4
    for k, (_, pos, _) in enumerate(PASSES):
        for name in ("east", "west"):
            r = rows[f"p{k}_{name}.png"]
            assert r.status == "ok" and r.method == "auto"
            assert abs(r.height_m - pos[2]) < 0.15
            assert abs(r.y_m - pos[1]) < 1.0
            assert 0 < r.height_std_m < 0.3 and r.lights_used >= 6 and r.reprojection_px < 0.2
    assert "no aircraft" in rows["empty.jpg"].status
    assert "too few lights" in rows["nolights.png"].status
    assert rows["garbage.jpg"].status == "unreadable image"
    assert rows["absent.jpg"].status == "missing file"
    assert "not in the site file" in rows["other.png"].status
    for name in ("empty.jpg", "nolights.png", "garbage.jpg", "absent.jpg", "other.png"):
        assert np.isnan(rows[name].height_m)
    back = {r.file: r for r in read_flybys_csv(res.flybys_csv)}
    assert back["p0_east.png"].height_m == pytest.approx(rows["p0_east.png"].height_m, abs=1e-5)
    details = json.loads(res.details_json.read_text())["photos"]
    assert {d["lateral_source"] for d in details if d["status"] == "ok"} == {"two cameras"}
    assert not (tmp_path / "overlays").exists()               # figures: the plotting room
    written = write_overlays(tmp_path, folder, res.photo_measurements)
    assert sorted(p.name for p in written) == sorted(
        p.name for p in (tmp_path / "overlays").glob("*_overlay.jpg"))
    assert len(written) == 6                                              # the readable ones
    with pytest.raises(ValueError, match="photos.csv"):
        write_overlays(tmp_path, folder, res.photo_measurements[:3])


def test_single_photos_use_the_fuselage_length_or_the_centreline(folder, tmp_path):
    res = process_folder(folder, tmp_path, workers=1, pair_window_s=0.0)
    ok = [m for m in res.measurements if m.status == "ok"]
    assert {m.lateral_source for m in ok} == {"length"}
    rows = {r.file: r for r in res.rows}
    assert abs(rows["p0_east.png"].height_m - 45.0) < 0.3
    cl = process_folder(folder, tmp_path, workers=1, pair_window_s=0.0, centreline=True)
    rows_cl = {r.file: r for r in cl.rows}
    assert abs(rows_cl["p0_east.png"].height_m - 45.0) > 0.5      # 9 m off the centreline
    assert rows_cl["p0_east.png"].y_m == 0.0


def test_cli_with_two_workers(folder, tmp_path, capsys):
    parser = build_parser("flyby", "test", "0", ["flyby.commands.process"])
    assert run_cli(parser, ["process", str(folder), "--out", str(tmp_path),
                            "--workers", "2"]) == 0
    out = capsys.readouterr().out
    assert "4 of 9 photographs with a height" in out and "missing file" in out
    assert (tmp_path / "flybys.csv").is_file()
    assert run_cli(parser, ["process", str(tmp_path / "nowhere")]) == 2


def test_measure_photo_checks_the_image_size():
    img = np.zeros((100, 120, 3), np.uint8)
    m = measure_photo(img, site_camera("east"), LIGHTS, fuselage_length_m=LENGTH,
                      fuselage_diameter_m=DIAM, reference_station_m=REF)
    assert m.status.startswith("image is 120x100 px")
    assert read_image("/nonexistent.png") is None


def test_process_validation(folder, tmp_path):
    with pytest.raises(ValueError, match="workers"):
        process_folder(folder, tmp_path, workers=0)
    with pytest.raises(ValueError, match="pair_window_s"):
        process_folder(folder, tmp_path, pair_window_s=-1.0)
    with pytest.raises(ValueError, match="light_sigma_px"):
        process_folder(folder, tmp_path, light_sigma_px=0.0)

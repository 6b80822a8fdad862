"""Intrinsics from rendered checkerboard photographs of a camera with known truth."""

import re
from pathlib import Path

import cv2
import numpy as np
import pytest
from site_fixture import site_toml

from flyby.clikit import build_parser, run_cli
from flyby.io.site import read_site
from flyby.photogrammetry.intrinsics import (
    board_points,
    calibrate_from_corners,
    find_corners,
    parse_pattern,
)
from flyby.photogrammetry.intrinsics_io import calibrate_folder
from flyby.physics.camera import CameraModel
from flyby.simulation.checkerboard import random_board_poses, render_checkerboard

TRUE = CameraModel([0, 0, 0], [0, 0, 0], 1120.0, 1122.5, 483.4, 357.9,
                   [-0.12, 0.05, 4e-4, -3e-4, 0.0], (960, 720), "checker")
PATTERN, SQUARE = "9x6", 0.04


@pytest.fixture(scope="module")
def checker_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("checker")
    uu, vv = np.meshgrid(np.arange(960.0), np.arange(720.0))
    nrm = TRUE.pixel_to_normalized(np.stack([uu, vv], -1))
    poses = random_board_poses(TRUE, PATTERN, SQUARE, 10, np.random.default_rng(3))
    truth = []
    for k, (r, t) in enumerate(poses):
        img = render_checkerboard(TRUE, (r, t), PATTERN, SQUARE, seed=k, normalized=nrm)
        cv2.imwrite(str(d / f"board_{k:02d}.png"), img)
        pc = board_points(PATTERN, SQUARE) @ r.T + t
        truth.append(TRUE.normalized_to_pixel(pc[:, :2] / pc[:, 2:]))
    cv2.imwrite(str(d / "blank.png"), np.full((720, 960), 128, np.uint8))
    return d, truth


def test_corners_are_sub_pixel(checker_dir):
    d, truth = checker_dir
    c = find_corners(cv2.imread(str(d / "board_00.png")), PATTERN)
    err = min(np.abs(c - truth[0]).max(), np.abs(c[::-1] - truth[0]).max())
    assert err < 0.15                                   # px, worst of 54 corners
    assert find_corners(cv2.imread(str(d / "blank.png")), PATTERN) is None


def test_intrinsics_recovered(checker_dir):
    d, _ = checker_dir
    res = calibrate_folder(d, PATTERN, SQUARE * 1000)
    assert res.success and len(res.files_used) == 10 and res.image_size_px == (960, 720)
    assert res.files_rejected == (("blank.png", "no 9x6 checkerboard found"),)
    assert res.rms_px < 0.1
    assert abs(res.fx - TRUE.fx) < 1.0 and abs(res.fy - TRUE.fy) < 1.0        # px (0.09 %)
    assert abs(res.cx - TRUE.cx) < 1.5 and abs(res.cy - TRUE.cy) < 1.5        # px
    assert abs(res.distortion[0] - TRUE.distortion[0]) < 0.003               # k1
    assert abs(res.distortion[1] - TRUE.distortion[1]) < 0.02                # k2
    for name, true in (("fx", TRUE.fx), ("fy", TRUE.fy), ("cx", TRUE.cx), ("cy", TRUE.cy)):
        assert abs(getattr(res, name) - true) < 5 * res.std[name]            # honest std
    assert res.distortion[4] == 0.0 and res.std["k3"] == 0.0                 # k3 held


README = Path(__file__).resolve().parents[1] / "README.md"


def _readme_accuracy() -> tuple[float, float, float]:
    """The accuracy the README quotes for ``flyby intrinsics`` on rendered checkerboards:
    the corners' RMS [px], the intrinsics fx, fy, cx, cy [px] and k1 [-]."""
    text = " ".join(README.read_text(encoding="utf-8").split())
    m = re.search(r"the corners are found within ([\d.]+) px RMS and the intrinsics within "
                  r"([\d.]+) px and ([\d.]+) in k1 \(`tests/test_intrinsics.py`\)", text)
    assert m, "README: the accuracy sentence of `flyby intrinsics` is gone or reworded"
    return float(m[1]), float(m[2]), float(m[3])


def test_the_accuracy_the_readme_quotes(checker_dir):
    """The README's figures, on the same known-truth camera: every corner of every board
    (RMS), and fx, fy, cx, cy and k1 of the calibration."""
    corners_rms, px, k1 = _readme_accuracy()
    d, truth = checker_dir
    err = []
    for k, true_px in enumerate(truth):
        c = find_corners(cv2.imread(str(d / f"board_{k:02d}.png")), PATTERN)
        assert c is not None, f"board_{k:02d}.png: no corners found"
        err.append(min((np.linalg.norm(c - true_px, axis=1),
                        np.linalg.norm(c[::-1] - true_px, axis=1)), key=np.max))
    assert np.sqrt(np.mean(np.concatenate(err) ** 2)) < corners_rms
    res = calibrate_folder(d, PATTERN, SQUARE * 1000)
    for name in ("fx", "fy", "cx", "cy"):
        assert abs(getattr(res, name) - getattr(TRUE, name)) < px, name
    assert abs(res.distortion[0] - TRUE.distortion[0]) < k1


def test_intrinsics_command_writes_a_site_camera(checker_dir, tmp_path, capsys):
    d, _ = checker_dir
    parser = build_parser("flyby", "test", "0", ["flyby.commands.intrinsics"])
    out = tmp_path / "site_camera.toml"
    assert run_cli(parser, ["intrinsics", str(d), "--pattern", "9x6", "--square-mm", "40",
                            "--name", "east", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "found in 10 photographs" in printed and "blank.png" in printed
    text = out.read_text()
    assert text.count("[[camera]]") == 1 and 'name = "east"' in text
    # the shared site of the tests, its camera the one just written (its position added)
    site_text = site_toml(cameras=()) + text + "position_m = [0.0, -152.0, 31.0]\n"
    (tmp_path / "site.toml").write_text(site_text)
    cam = read_site(tmp_path).camera("east")
    assert abs(cam.fx - TRUE.fx) < 1.0 and cam.image_size_px == (960, 720)
    assert abs(cam.distortion[0] - TRUE.distortion[0]) < 0.003
    assert run_cli(parser, ["intrinsics", str(d), "--pattern", "9by6", "--square-mm",
                            "40"]) == 2
    assert "pattern must be inner corners" in capsys.readouterr().err
    # written as one unit with its manifest; another camera's file in the folder is kept
    from flyby.io.result_set import read_manifest, verify

    assert verify(tmp_path, "intrinsics") == []
    assert run_cli(parser, ["intrinsics", str(d), "--pattern", "9x6", "--square-mm", "40",
                            "--name", "west", "--out", str(tmp_path / "west.toml")]) == 0
    assert verify(tmp_path, "intrinsics") == [] and out.read_text() == text
    man = read_manifest(tmp_path, "intrinsics")
    assert set(man["files"]) == {"west.toml"} and len(man["inputs"]) == 10
    assert not [p.name for p in tmp_path.iterdir() if p.name.endswith(".tmp")
                or p.name.endswith(".staging")]


def test_validation(checker_dir, tmp_path):
    d, truth = checker_dir
    with pytest.raises(ValueError, match="at least 3 inner corners"):
        parse_pattern("2x6")
    with pytest.raises(ValueError, match="square size must be > 0"):
        calibrate_folder(d, PATTERN, 0.0)
    with pytest.raises(FileNotFoundError, match="does not exist"):
        calibrate_folder(tmp_path / "none", PATTERN, 40.0)
    with pytest.raises(ValueError, match="no photographs"):
        calibrate_folder(tmp_path, PATTERN, 40.0)
    (tmp_path / "a.png").write_bytes(cv2.imencode(".png", np.zeros((10, 10), np.uint8))[1])
    (tmp_path / "b.png").write_bytes(cv2.imencode(".png", np.zeros((12, 10), np.uint8))[1])
    with pytest.raises(ValueError, match="calibrate each image size"):
        calibrate_folder(tmp_path, PATTERN, 40.0)
    (tmp_path / "b.png").unlink()
    with pytest.raises(ValueError, match="found in 0 photo"):
        calibrate_folder(tmp_path, PATTERN, 40.0)
    with pytest.raises(ValueError, match="at least 3 photographs"):
        calibrate_from_corners(truth[:2], PATTERN, SQUARE, (960, 720))
    from flyby.photogrammetry.intrinsics_io import write_camera_toml
    res = calibrate_from_corners(truth[:3], PATTERN, SQUARE, (960, 720))
    with pytest.raises(ValueError, match="camera name must be"):
        write_camera_toml(tmp_path / "c.toml", res, 'a"b')
    with pytest.raises(ValueError, match="corner_sets\\[1\\] must be 54"):
        calibrate_from_corners([truth[0], truth[1][:5], truth[2]], PATTERN, SQUARE, (960, 720))

"""Inputs a user made that the other cues of the photo contradict (issue 15).

A pick or a camera name can be well formed and still wrong: a fuselage picked on a cloud
150 px above the aircraft, or two cameras of the same sensor swapped in ``photos.csv``
(the header check of :mod:`flyby.io.photo_checks` cannot tell them apart). Neither may give a
height with status ``ok``: the other camera of the pass and the lights the named camera
should see contradict them.
"""

import csv
import shutil

import numpy as np
import pytest
from flyby_photos_fixture import P0, make_folder

from flyby.io.picks import PhotoPicks, write_picks
from flyby.photogrammetry.process import process_folder


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("cues_src")
    return d, make_folder(d)


@pytest.fixture()
def folder(rendered, tmp_path):
    src, truth = rendered
    d = tmp_path / "photos"
    shutil.copytree(src, d)
    return d, truth


def _rows(d, out):
    return {r.file: r for r in process_folder(d, out, workers=1).rows}


def test_a_pick_the_other_camera_contradicts_gives_no_height(folder, tmp_path):
    d, truth = folder
    good = _rows(d, tmp_path / "auto")
    assert good["p0_east.png"].status == "ok"
    assert abs(good["p0_east.png"].height_m - P0[0][2]) < 0.3
    r = truth["p0_east.png"]
    up = np.array([0.0, -150.0])                  # the fuselage picked on a cloud above it
    write_picks(d, {"p0_east.png": PhotoPicks("p0_east.png", nose_px=r.nose_px + up,
                                              tail_px=r.tail_px + up, picked_by="test")})
    rows = _rows(d, tmp_path / "picked")
    for name in ("p0_east.png", "p0_west.png"):
        assert rows[name].status.startswith("cameras disagree"), rows[name].status
        assert np.isnan(rows[name].height_m)
    assert rows["p0_east.png"].method == "manual"
    assert "east" in rows["p0_east.png"].status and "west" in rows["p0_east.png"].status


def test_cameras_of_one_sensor_swapped_in_photos_csv_give_no_height(folder, tmp_path):
    d, _ = folder
    listing = d / "photos.csv"
    with listing.open(newline="") as f:
        rows = list(csv.reader(f))
    swap = {"east": "west", "west": "east"}
    with listing.open("w", newline="") as f:      # same size, same intrinsics: only the
        csv.writer(f).writerows([rows[0]] + [[r[0], swap[r[1]], *r[2:]]   # lights can tell
                                             for r in rows[1:] if r[0].startswith("p0_")])
    got = _rows(d, tmp_path / "swapped")
    assert set(got) == {"p0_east.png", "p0_west.png"}
    for row in got.values():
        assert row.status != "ok" and np.isnan(row.height_m)
        assert "lights" in row.status

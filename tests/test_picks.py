"""The picks file (round trip, validation) and its precedence in `flyby process`."""

import json
import shutil

import numpy as np
import pytest
from flyby_photos_fixture import LOW, NAMES, P0, make_folder
from hypothesis import given, settings
from hypothesis import strategies as st

from flyby.io.picks import PICK_STD_PX, PhotoPicks, picks_path, read_picks, write_picks
from flyby.photogrammetry.process import process_folder


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    d = tmp_path_factory.mktemp("picks_src")
    return d, make_folder(d)


@pytest.fixture()
def folder(rendered, tmp_path):
    src, truth = rendered
    d = tmp_path / "photos"
    shutil.copytree(src, d)
    return d, truth


# --- the file ---------------------------------------------------------------------------

def test_round_trip(tmp_path):
    picks = {"a.jpg": PhotoPicks("a.jpg", nose_px=[812.4, 431.0], tail_px=(655.1, 447.9),
                                 lights={"M01": [402.7, 701.3]}, picked_by="jdoe",
                                 picked_at="2024-05-03T09:41:12+00:00"),
             "b.jpg": PhotoPicks("b.jpg", reference_px=[1.0, 2.0], pick_std_px=1.5),
             "empty.jpg": PhotoPicks("empty.jpg")}
    path = write_picks(tmp_path, picks)
    assert path == tmp_path / "picks.json" == picks_path(tmp_path)
    doc = json.loads(path.read_text())
    assert doc["format"] == "flyby picks" and doc["version"] == 1
    assert set(doc["photos"]) == {"a.jpg", "b.jpg"}                 # empty entries dropped
    back = read_picks(tmp_path, light_names=NAMES, photo_files=["a.jpg", "b.jpg", "c.jpg"])
    assert set(back) == {"a.jpg", "b.jpg"}
    a = back["a.jpg"]
    assert np.allclose(a.nose_px, [812.4, 431.0]) and np.allclose(a.tail_px, [655.1, 447.9])
    assert a.reference_px is None and np.allclose(a.lights["M01"], [402.7, 701.3])
    assert a.picked_by == "jdoe" and a.picked_at.startswith("2024-05-03")
    assert a.pick_std_px == PICK_STD_PX and back["b.jpg"].pick_std_px == 1.5
    assert read_picks(tmp_path / "nowhere") == {}                    # no file: no picks
    assert not list(tmp_path.glob(".picks.json.*"))                  # no temporary left


@settings(max_examples=30, deadline=None)
@given(st.lists(st.tuples(st.floats(-10, 6000), st.floats(-10, 4000)), min_size=1, max_size=4))
def test_round_trip_keeps_pixels_to_a_thousandth(tmp_path_factory, pts):
    d = tmp_path_factory.mktemp("hyp")
    names = NAMES[:len(pts)]
    p = PhotoPicks("x.png", nose_px=pts[0], lights=dict(zip(names, pts, strict=True)))
    back = read_picks(write_picks(d, {"x.png": p}))["x.png"]
    assert np.allclose(back.nose_px, pts[0], atol=5e-4)
    assert all(np.allclose(back.lights[n], q, atol=5e-4) for n, q in zip(names, pts,
                                                                         strict=True))


def _write(tmp_path, doc):
    (tmp_path / "picks.json").write_text(doc if isinstance(doc, str) else json.dumps(doc))


def _doc(entry):
    return {"format": "flyby picks", "version": 1, "photos": {"a.jpg": entry}}


@pytest.mark.parametrize(("doc", "match"), [
    ("{\"format\": ", "malformed JSON at line 1"),
    ([1, 2], "must be a JSON object"),
    ({"format": "other", "version": 1, "photos": {}}, "format must be 'flyby picks'"),
    ({"format": "flyby picks", "version": 7, "photos": {}}, "version 7 is not supported"),
    ({"format": "flyby picks", "version": 1, "photos": {}, "extra": 1}, "unknown key 'extra'"),
    ({"format": "flyby picks", "version": 1, "photos": []}, "photos must be an object"),
    (_doc([1, 2]), "photo 'a.jpg': must be an object"),
    (_doc({"nose": [1, 2]}), "unknown key 'nose'; did you mean 'nose_px'"),
    (_doc({"nose_px": [1, 2, 3]}), "nose_px must be a pixel"),
    (_doc({"tail_px": ["1", 2]}), "tail_px must be a pixel"),
    (_doc({"reference_px": [1, float("nan")]}), "reference_px must be a pixel"),
    (_doc({"lights": [1, 2]}), "lights must be an object"),
    (_doc({"lights": {"M99": [1, 2]}}), "light 'M99' is not a \\[\\[light\\]\\]"),
    (_doc({"lights": {"M01": [1]}}), "light 'M01' must be a pixel"),
    (_doc({"nose_px": [1, 2], "pick_std_px": 0}), "pick_std_px must be"),
    (_doc({"nose_px": [1, 2], "picked_by": 3}), "picked_by must be a string"),
    ({"format": "flyby picks", "version": 1, "photos": {"z.jpg": {"nose_px": [1, 2]}}},
     "photo 'z.jpg' is not listed in photos.csv"),
])
def test_validation(tmp_path, doc, match):
    _write(tmp_path, doc)
    with pytest.raises(ValueError, match=match):
        read_picks(tmp_path, light_names=NAMES, photo_files=["a.jpg"])


def test_validation_of_the_objects(tmp_path):
    with pytest.raises(ValueError, match="file must be"):
        PhotoPicks("")
    with pytest.raises(ValueError, match="kind must be one of"):
        PhotoPicks("a.jpg").point("wing")
    with pytest.raises(ValueError, match="picks\\['b.jpg'\\] must be the PhotoPicks"):
        write_picks(tmp_path, {"b.jpg": PhotoPicks("a.jpg", nose_px=[1, 2])})
    (tmp_path / "dir" / "picks.json").mkdir(parents=True)
    with pytest.raises(IsADirectoryError, match="is a folder"):
        read_picks(tmp_path / "dir")


def test_invalid_picks_stop_process_with_the_reason(folder, tmp_path):
    d, _ = folder
    _write(d, _doc({"nose_px": [1, 2]}))
    with pytest.raises(ValueError, match="photo 'a.jpg' is not listed in photos.csv"):
        process_folder(d, tmp_path, workers=1)


# --- precedence in flyby process --------------------------------------------------------

def _rows(d, out, **kw):
    return {r.file: r for r in process_folder(d, out, workers=1, **kw).rows}


def test_manual_aircraft_points_where_the_detection_fails(folder, tmp_path):
    d, truth = folder
    rng = np.random.default_rng(4)
    r = truth["low_east.png"]
    auto = _rows(d, tmp_path / "auto")
    assert "no aircraft" in auto["low_east.png"].status and auto["low_east.png"].method == "auto"
    picks = {"low_east.png": PhotoPicks("low_east.png",
                                        nose_px=r.nose_px + rng.normal(0, 0.3, 2),
                                        tail_px=r.tail_px + rng.normal(0, 0.3, 2),
                                        picked_by="test")}
    write_picks(d, picks)
    rows = _rows(d, tmp_path / "manual")
    low = rows["low_east.png"]
    assert low.status == "ok" and low.method == "manual"
    assert abs(low.height_m - LOW[0][2]) < 0.3 and abs(low.y_m - LOW[0][1]) < 2.0
    assert 0.02 < low.height_std_m < 0.5
    assert abs(low.height_m - LOW[0][2]) < 4 * low.height_std_m
    assert rows["p0_east.png"].method == "auto"                      # photos without picks
    assert _rows(d, tmp_path / "off", use_picks=False)["low_east.png"].method == "auto"


def test_a_picked_reference_point_replaces_the_detected_one(folder, tmp_path):
    d, truth = folder
    auto = _rows(d, tmp_path / "auto", pair_window_s=0.0)["p0_east.png"]
    ref = truth["p0_east.png"].reference_px + [0.0, 5.0]            # 5 px lower
    write_picks(d, {"p0_east.png": PhotoPicks("p0_east.png", reference_px=ref)})
    man = _rows(d, tmp_path / "manual", pair_window_s=0.0)["p0_east.png"]
    assert man.method == "manual" and man.status == "ok"
    # 5 px at f = 1550 px and ~165 m: the ray through the pick is ~0.5 m lower
    assert 0.35 < auto.height_m - man.height_m < 0.7
    assert abs(man.y_m - auto.y_m) < 0.05                           # offset still from length


def test_manual_lights_orient_a_bumped_camera(folder, tmp_path):
    d, truth = folder
    r = truth["bumped.png"]
    visible = [i for i, s in enumerate(r.light_state) if s == "visible"][:6]
    rng = np.random.default_rng(5)
    lights = {NAMES[i]: r.light_px[i] + rng.normal(0, 0.3, 2) for i in visible}
    write_picks(d, {"bumped.png": PhotoPicks("bumped.png", lights=lights)})
    rows = _rows(d, tmp_path / "manual", pair_window_s=0.0)
    b, e = rows["bumped.png"], rows["p0_east.png"]
    assert b.status == "ok" and b.method == "manual" and b.lights_used == 6
    assert abs(b.height_m - P0[0][2]) < 0.3 and abs(b.height_m - e.height_m) < 0.2
    details = json.loads((tmp_path / "manual" / "flybys_details.json").read_text())["photos"]
    used = next(p for p in details if p["file"] == "bumped.png")["picks_used"]
    assert used == sorted(f"light {n}" for n in lights)
    # a light picked under the wrong name is reported, not used
    wrong = dict(lights)
    far = next(i for i, s in enumerate(r.light_state) if s == "visible" and i not in visible)
    wrong[NAMES[far]] = lights[NAMES[visible[0]]] + [0.0, 40.0]
    write_picks(d, {"bumped.png": PhotoPicks("bumped.png", lights=wrong)})
    bad = _rows(d, tmp_path / "wrong", pair_window_s=0.0)["bumped.png"]
    assert bad.status.startswith("the pick of light") and "wrong light?" in bad.status
    assert np.isnan(bad.height_m) and bad.method == "manual"
    # one picked light and no automatic match is too few
    first = NAMES[visible[0]]
    write_picks(d, {"bumped.png": PhotoPicks("bumped.png", lights={first: lights[first]})})
    one = _rows(d, tmp_path / "one", pair_window_s=0.0)["bumped.png"]
    assert "pick at least 2 lights" in one.status


def test_overlays_show_manual_points(folder, tmp_path):
    d, truth = folder
    r = truth["low_east.png"]
    write_picks(d, {"low_east.png": PhotoPicks("low_east.png", nose_px=r.nose_px,
                                               tail_px=r.tail_px)})
    from flyby.photogrammetry.overlay import write_overlays
    from flyby.photogrammetry.process import read_image
    write_overlays(tmp_path, d, process_folder(d, tmp_path, workers=1).photo_measurements)
    ov = read_image(tmp_path / "overlays" / "low_east_overlay.jpg")
    assert ov is not None and ov.shape == (912, 1368, 3)
    u, v = np.round(r.nose_px).astype(int)
    c = ov.astype(int)
    orange = (c[..., 0] > 170) & (c[..., 0] - c[..., 2] > 90) & (c[..., 1] > 80) \
        & (c[..., 1] < 210)
    assert orange[v - 12:v + 13, u - 12:u + 13].sum() > 10          # the manual nose marker
    assert orange[v + 40:v + 65, u - 12:u + 13].sum() == 0          # not on the ground


def test_process_command_reports_and_can_ignore_the_picks(folder, tmp_path, capsys):
    from flyby.clikit import build_parser, run_cli
    d, truth = folder
    r = truth["low_east.png"]
    write_picks(d, {"low_east.png": PhotoPicks("low_east.png", nose_px=r.nose_px,
                                               tail_px=r.tail_px)})
    parser = build_parser("flyby", "test", "0", ["flyby.commands.process"])
    assert run_cli(parser, ["process", str(d), "--out", str(tmp_path), "--workers", "1"]) == 0
    assert "3 of 4 photographs with a height (1 from manual picks)" in capsys.readouterr().out
    assert run_cli(parser, ["process", str(d), "--out", str(tmp_path), "--workers", "1",
                            "--no-picks"]) == 0
    out = capsys.readouterr().out
    assert "2 of 4 photographs with a height\n" in out and "low_east.png: no aircraft" in out


def test_validation_of_measure_and_overlay(folder):
    from flyby.io.site import read_site
    from flyby.photogrammetry.overlay import draw_overlay
    from flyby.photogrammetry.photo_measure import PhotoMeasurement, measure_photo
    from flyby.photogrammetry.process import read_image
    d, _ = folder
    site = read_site(d)
    img = read_image(d / "p0_east.png")
    with pytest.raises(ValueError, match="light_names"):
        measure_photo(img, site.camera("east"), site.light_positions, fuselage_length_m=20.6,
                      fuselage_diameter_m=2.8, reference_station_m=6.0,
                      picks=PhotoPicks("p0_east.png", lights={"M01": [1.0, 2.0]}))
    with pytest.raises(ValueError, match="image must be \\(H, W, 3\\)"):
        draw_overlay(img[..., 0], PhotoMeasurement("x"), site.light_positions)


# --- picks that cannot be points of the photo (issue 15) -------------------------------

@pytest.mark.parametrize("entry, match", [
    ({"nose_px": [-1e6, 5]}, r"photo 'p0_east.png': nose_px \[-1e\+06, 5\] is not a pixel of "
                             r"any photograph"),
    ({"reference_px": [1e7, 400]}, r"photo 'p0_east.png': reference_px \[1e\+07, 400\] is "
                                   r"not a pixel"),
    ({"tail_px": [1369.0, 400]}, r"photo 'p0_east.png': tail_px \[1369, 400\] lies outside "
                                 r"the photograph \(1368 x 912 px\)"),
    ({"lights": {"M01": [400, -3]}}, r"photo 'p0_east.png': light 'M01' \[400, -3\] lies "
                                     r"outside"),
    ({"nose_px": [700, 400], "tail_px": [700.5, 400.5]}, r"nose_px and tail_px are 0.71 px "
                                                         r"apart"),
    ({"nose_px": [800, 400], "tail_px": [600, 400], "reference_px": [740, 460]},
     r"reference_px \[740, 460\] is not on the fuselage between nose_px and tail_px \(60 px "
     r"off"),
    ({"nose_px": [800, 400], "tail_px": [600, 400], "reference_px": [500, 400]},
     r"at 1.50 of the way from nose to tail"),
])
def test_picks_outside_the_photo_are_refused_by_name(folder, tmp_path, capsys, entry, match):
    from flyby.cli import main

    d, _ = folder
    _write(d, {"format": "flyby picks", "version": 1, "photos": {"p0_east.png": entry}})
    assert main(["process", str(d), "--out", str(tmp_path / "out"), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "picks.json: photo 'p0_east.png'" in err
    with pytest.raises(ValueError, match=match):
        read_picks(d, light_names=NAMES, photo_files=["p0_east.png"])
    assert not (tmp_path / "out" / "flybys.csv").exists()


def test_picks_on_the_border_and_on_the_fuselage_are_kept(folder):
    d, _ = folder
    ok = {"nose_px": [1367.4, 911.2], "tail_px": [1167.0, 905.0],
          "reference_px": [1309.0, 909.8], "lights": {"M01": [-0.5, 0.0]}}
    _write(d, {"format": "flyby picks", "version": 1, "photos": {"p0_east.png": ok}})
    got = read_picks(d, light_names=NAMES, photo_files=["p0_east.png"])["p0_east.png"]
    assert np.allclose(got.nose_px, [1367.4, 911.2])
    # without the photo, only the absolute bound applies
    (d / "p0_east.png").unlink()
    _write(d, {"format": "flyby picks", "version": 1,
               "photos": {"p0_east.png": {"nose_px": [5000, 5]}}})
    assert read_picks(d, photo_files=["p0_east.png"])["p0_east.png"].nose_px[0] == 5000

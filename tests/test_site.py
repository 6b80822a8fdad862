"""site.toml, photos.csv and the TOML helpers: reading, validation, round trips."""

import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyby.io.site import (
    Camera,
    PhotoRecord,
    read_photos,
    read_site,
    write_photos,
    write_site,
)
from flyby.io.tomlfile import (
    MISSING,
    MissingFileError,
    NumberRange,
    check_keys,
    dumps_toml,
    get_bool,
    get_float,
    get_int,
    get_list,
    get_str,
    get_table,
    get_vec3,
    load_toml,
    require_keys,
)

SITE = """\
[runway]
elevation_m = 83.0

[atmosphere]
qnh_hpa = 1012.0
t0_degc = 18.0

[aircraft]
fuselage_length_m = 20.6
fuselage_diameter_m = 2.8
reference_station_m = 6.0

[[camera]]
name = "west"
position_m = [0.0, -152.0, 31.0]
focal_px = 6200.0
principal_px = [2736.0, 1824.0]
distortion = [0.01, -0.02, 0.0, 0.0, 0.003]
orientation_deg = [90.0, 2.0, 0.0]

[[camera]]
name = "east"
position_m = [10.0, -150.0, 30.0]
focal_px = [5000, 5010]
image_size_px = [4001, 3001]
distortion = [0.01, 0.0, 0.0, 0.0]

[[light]]
name = "L01"
position_m = [-150.0, 22.5, 0.3]

[[light]]
name = "L02"
position_m = [150.0, 22.5, 0.3]
"""


def site_dir(tmp_path, text=SITE):
    (tmp_path / "site.toml").write_text(text)
    return tmp_path


def test_read_site(tmp_path):
    s = read_site(site_dir(tmp_path))
    assert s.path == tmp_path / "site.toml"
    assert s.runway_elevation_m == 83.0 and s.qnh_pa == 101200.0
    assert s.t0_k == pytest.approx(291.15, abs=1e-12)
    assert s.fuselage_length_m == 20.6 and s.reference_station_m == 6.0
    assert s.camera_names == ("west", "east") and s.light_names == ("L01", "L02")
    w, e = s.cameras
    assert (w.fx, w.fy, w.cx, w.cy) == (6200.0, 6200.0, 2736.0, 1824.0)
    np.testing.assert_array_equal(w.position_m, [0.0, -152.0, 31.0])
    np.testing.assert_array_equal(w.orientation_deg, [90.0, 2.0, 0.0])
    assert w.image_size_px is None
    assert (e.fx, e.fy) == (5000.0, 5010.0)
    assert (e.cx, e.cy) == (2000.0, 1500.0)            # centre of a 4001 x 3001 image
    np.testing.assert_array_equal(e.distortion, [0.01, 0, 0, 0, 0])   # k3 = 0 added
    assert e.orientation_deg is None and e.image_size_px == (4001, 3001)
    np.testing.assert_array_equal(s.camera("east").camera_matrix,
                                  [[5000, 0, 2000], [0, 5010, 1500], [0, 0, 1]])
    assert s.light_positions.shape == (2, 3)
    assert read_site(tmp_path / "site.toml").camera_names == s.camera_names   # by file path
    with pytest.raises(ValueError, match=r"no camera 'north'; cameras: west, east"):
        s.camera("north")


def test_site_round_trip(tmp_path):
    s = read_site(site_dir(tmp_path))
    out = write_site(tmp_path / "copy", s)        # a new folder
    assert out == tmp_path / "copy" / "site.toml"
    s2 = read_site(out)
    for name in ("runway_elevation_m", "qnh_hpa", "t0_degc", "fuselage_length_m",
                 "fuselage_diameter_m", "reference_station_m", "tower_pressure_hpa"):
        assert getattr(s2, name) == getattr(s, name)
    for a, b in zip(s.cameras, s2.cameras, strict=True):
        assert (a.name, a.fx, a.fy, a.cx, a.cy, a.image_size_px) == (
            b.name, b.fx, b.fy, b.cx, b.cy, b.image_size_px)
        np.testing.assert_array_equal(a.distortion, b.distortion)
        np.testing.assert_array_equal(a.position_m, b.position_m)
    assert s2.cameras[1].orientation_deg is None and s2.radio_antenna_m is None
    np.testing.assert_array_equal(s2.light_positions, s.light_positions)


def test_radio_antenna(tmp_path):
    text = SITE.replace("reference_station_m = 6.0", "reference_station_m = 6.0\n"
                                                      "radio_antenna_m = [-4.0, 0.0, 1.2]")
    s = read_site(site_dir(tmp_path, text))
    np.testing.assert_array_equal(s.radio_antenna_m, [-4.0, 0.0, 1.2])
    s2 = read_site(write_site(tmp_path / "again", s))
    np.testing.assert_array_equal(s2.radio_antenna_m, [-4.0, 0.0, 1.2])
    with pytest.raises(ValueError, match=r"\[aircraft\]: radio_antenna_m must be \[x, y, z\]"):
        read_site(site_dir(tmp_path, text.replace("[-4.0, 0.0, 1.2]", "-4.0")))


def test_tower_barometer(tmp_path):
    text = SITE.replace("t0_degc = 18.0", "t0_degc = 18.0\ntower_pressure_hpa = 1002.1\n"
                                          "tower_elevation_m = 110.0")
    s = read_site(site_dir(tmp_path, text))
    assert (s.tower_pressure_hpa, s.tower_elevation_m) == (1002.1, 110.0)
    bad = SITE.replace("t0_degc = 18.0", "t0_degc = 18.0\ntower_pressure_hpa = 1002.1")
    with pytest.raises(ValueError, match="tower_pressure_hpa and tower_elevation_m go together"):
        read_site(site_dir(tmp_path, bad))


@pytest.mark.parametrize("old, new, match", [
    ("focal_px = [5000, 5010]", "focal_px = -5",
     r"site.toml: \[\[camera\]\] 2 \('east'\): focal_px must be a positive number or "
     r"\[fx, fy\], got -5"),
    ("focal_px = [5000, 5010]", "focal_px = [5000, -1]", r"focal_px must be a positive number"),
    ("focal_px = [5000, 5010]", "focal = 5000",
     r"\[\[camera\]\] 2 \('east'\): unknown key 'focal'; did you mean 'focal_px'\?"),
    ("focal_px = 6200.0\n", "",
     r"\[\[camera\]\] 1 \('west'\): focal_px is required"),
    ("image_size_px = [4001, 3001]", "image_size_px = [4001, 3001]\nprincipal_px = [5000, 10]",
     r"principal_px \[5000, 10\] lies outside the image of 4001 x 3001 px"),
    ("image_size_px = [4001, 3001]", "image_size_px = [4001.5, 3001]",
     r"image_size_px must be a list of 2 of int items"),
    ("image_size_px = [4001, 3001]", "image_size_px = [0, 3001]",
     r"image_size_px must be \[width, height\] in pixels"),
    ("image_size_px = [4001, 3001]", "", r"\[\[camera\]\] 2 \('east'\): principal_px is required"),
    ("distortion = [0.01, 0.0, 0.0, 0.0]", "distortion = [0.01]",
     r"distortion must be \[k1, k2, p1, p2, k3\] \(4 or 5 numbers\), got \[0.01\]"),
    ("position_m = [10.0, -150.0, 30.0]", "position_m = [10.0, -150.0]",
     r"\[\[camera\]\] 2 \('east'\): position_m must be \[x, y, z\] \(3 numbers\)"),
    ('name = "east"', 'name = "west"', r"camera name 'west' is used twice"),
    ('name = "L02"', 'name = "L01"', r"light name 'L01' is used twice"),
    ("qnh_hpa = 1012.0", "qnh_hpa = 101200.0",
     r"\[atmosphere\]: qnh_hpa must be a pressure in hPa in \[850, 1100\] \(not Pa, not "
     r"inHg\), got 101200.0"),
    ("t0_degc = 18.0", "t0_degc = 291.15", r"t0_degc must be a temperature in degC"),
    ("t0_degc = 18.0", 't0_degc = "warm"', r"t0_degc must be a temperature in degC"),
    ("reference_station_m = 6.0", "reference_station_m = 30.0",
     r"reference_station_m must be a distance aft of the nose within the fuselage \[0, 20.6\]"),
    ("fuselage_diameter_m = 2.8", "fuselage_diameter_m = 0",
     r"\[aircraft\]: fuselage_diameter_m must be a positive number, got 0"),
    ("elevation_m = 83.0", "elevation_m = true", r"\[runway\]: elevation_m must be a number"),
    ("[runway]\nelevation_m = 83.0\n", "", r"site.toml: the \[runway\] table is required"),
    ("[runway]", "[runways]", r"site.toml: top level: unknown key 'runways'; did you mean "
                              r"'runway'\?"),
])
def test_site_errors(tmp_path, old, new, match):
    assert old in SITE
    with pytest.raises(ValueError, match=match):
        read_site(site_dir(tmp_path, SITE.replace(old, new, 1)))


def test_site_counts(tmp_path):
    no_cam = SITE[:SITE.index("[[camera]]")] + SITE[SITE.index("[[light]]"):]
    with pytest.raises(ValueError, match=r"no \[\[camera\]\] defined"):
        read_site(site_dir(tmp_path, no_cam))
    one_light = SITE[:SITE.rindex("[[light]]")]
    with pytest.raises(ValueError, match=r"1 \[\[light\]\] defined; at least 2 are needed"):
        read_site(site_dir(tmp_path, one_light))
    with pytest.raises(MissingFileError, match=r"site.toml does not exist"):
        read_site(tmp_path / "elsewhere")


def test_malformed_toml_names_file_and_line(tmp_path):
    p = tmp_path / "site.toml"
    p.write_text("[runway]\nelevation_m = 83.0\nelevation_m = 84.0\n")
    with pytest.raises(ValueError, match=r"site.toml: malformed TOML at line 3, column \d+: "
                                         r"Cannot overwrite a value\n    elevation_m = 84.0"):
        load_toml(p)
    p.write_text("[runway]\nelevation_m = \n")
    with pytest.raises(ValueError, match=r"site.toml: malformed TOML at line 2"):
        read_site(tmp_path)
    p.write_text('[runway]\nname = "abc\n')
    with pytest.raises(ValueError, match=r"site.toml: malformed TOML at line 2, column \d+: "
                                         r"Illegal character"):
        load_toml(p)
    p.write_text('[runway]\nname = [1,')
    with pytest.raises(ValueError, match=r"site.toml: malformed TOML: Invalid value \(at end of "
                                         r"document\)"):
        load_toml(p)
    p.write_bytes(b"[runway]\nname = \"\xff\"\n")
    with pytest.raises(ValueError, match=r"site.toml: line 2: not UTF-8"):
        load_toml(p)


def test_getters():
    t = {"a": 1, "b": "x", "v": [1, 2.5, 3], "l": ["p", 3], "flag": True}
    assert get_float(t, "a", "[w]") == 1.0 and isinstance(get_float(t, "a", "[w]"), float)
    assert get_float(t, "zz", "[w]", None, default=None) is None
    with pytest.raises(ValueError, match=r"f.toml: \[w\]: flag must be a number, got True"):
        get_float(t, "flag", "[w]", "f.toml")
    with pytest.raises(ValueError, match=r"\[w\]: a must be a number in \[2, 3\], got 1"):
        get_float(t, "a", "[w]", within=NumberRange(2, 3))
    with pytest.raises(ValueError, match=r"\[w\]: zz is required"):
        get_float(t, "zz", "[w]")
    np.testing.assert_array_equal(get_vec3(t, "v", "[w]"), [1, 2.5, 3])
    with pytest.raises(ValueError, match=r"b = 'x' is not one of y, z"):
        get_str(t, "b", "[w]", choices=["y", "z"])
    with pytest.raises(ValueError, match=r"l must be a list of str items"):
        get_list(t, "l", "[w]", of=str)
    assert get_int({"n": 3}, "n", "[w]", lo=1) == 3 and get_int({}, "n", "[w]", None, 7) == 7
    with pytest.raises(ValueError, match=r"\[w\]: n must be an integer >= 1, got 0"):
        get_int({"n": 0}, "n", "[w]", lo=1)
    assert get_bool(t, "flag", "[w]") is True and get_bool({}, "flag", "[w]", None, False) is False
    with pytest.raises(ValueError, match=r"\[w\]: a must be true or false, got 1"):
        get_bool(t, "a", "[w]")
    with pytest.raises(ValueError, match=r"\[w\]: b must be a non-empty string, got ' '"):
        get_str({"b": " "}, "b", "[w]")
    with pytest.raises(ValueError, match=r"\[w\]: b must be a table, got 'x'"):
        get_table(t, "b", "[w]")
    assert get_list({}, "l", "[w]", None, []) == [] and repr(MISSING) == "MISSING"
    require_keys(t, ["a", "b"], "[w]")
    with pytest.raises(ValueError, match=r"f.toml: \[w\]: zz is required"):
        require_keys(t, ["a", "zz"], "[w]", "f.toml")
    with pytest.raises(ValueError, match=r"unknown key 'flg'; did you mean 'flag'\? "
                                         r"\(allowed: flag, a\)"):
        check_keys({"flg": 1}, ["flag", "a"], "[w]")


scalars = (st.integers(-2**62, 2**62) | st.floats(allow_nan=False) | st.booleans()
           | st.text(max_size=8))
keys = st.text(min_size=1, max_size=6)
leaf = st.dictionaries(keys, scalars | st.lists(scalars, max_size=3), max_size=4)


@settings(max_examples=100, deadline=None)
@given(doc=st.dictionaries(keys, leaf | st.lists(leaf, min_size=1, max_size=2)
                           | st.dictionaries(keys, leaf, max_size=2), max_size=4))
def test_dumps_toml_round_trip(doc):
    assert tomllib.loads(dumps_toml(doc)) == doc


def tmp_path_like():
    from pathlib import PurePosixPath
    return PurePosixPath("a/b")


def test_dumps_toml_specials():
    doc = {"x": {"inf": math.inf, "arr": np.array([1.0, 2.0]), "n": np.int64(3),
                 "skip": None, "t": (1, 2)}}
    back = tomllib.loads(dumps_toml(doc))
    assert back == {"x": {"inf": math.inf, "arr": [1.0, 2.0], "n": 3, "t": [1, 2]}}
    with pytest.raises(ValueError, match="TOML has no null"):
        dumps_toml({"x": {"l": [1, None]}})
    assert "nan" in dumps_toml({"x": {"v": math.nan}})
    assert dumps_toml({"x": {"p": tmp_path_like()}}) == '[x]\np = "a/b"\n'
    with pytest.raises(ValueError, match="TOML keys must be strings, got 3"):
        dumps_toml({"x": {3: 1}})
    with pytest.raises(ValueError, match="dumps_toml needs a mapping, got list"):
        dumps_toml([1])
    with pytest.raises(ValueError, match="cannot write"):
        dumps_toml({"x": {"o": object()}})


# ---------------------------------------------------------------------- photos.csv

def test_photos_round_trip(tmp_path):
    site = read_site(site_dir(tmp_path))
    recs = [PhotoRecord("img/a,1.jpg", "west", 12.25), PhotoRecord("b.png", "east", 1e-3 + 100)]
    p = write_photos(tmp_path, recs)
    assert p == tmp_path / "photos.csv"
    assert read_photos(tmp_path, site) == recs
    assert recs[0].resolve(tmp_path) == tmp_path / "img" / "a,1.jpg"


@pytest.mark.parametrize("text, match", [
    ("", r"photos.csv: is empty"),
    ("file,cam,time\na.jpg,west,1\n", r"photos.csv: line 1: the header lacks column\(s\) camera"),
    ("file,camera,time\n", r"photos.csv: lists no photographs"),
    ("file,camera,time\na.jpg,west,noon\n",
     r"photos.csv: line 2: time must be a number of seconds, got 'noon'"),
    ("file,camera,time\na.jpg,west,nan\n", r"line 2: time must be finite"),
    ("file,camera,time\na.jpg,,1\n", r"photos.csv: line 2: empty camera"),
    ("file,camera,time\na.jpg,west\n", r"line 2: has 2 fields, the header 3"),
    ("file,camera,time\na.jpg,west,1\nb.jpg,west,2\na.jpg,east,3\n",
     r"photos.csv: line 4: photo 'a.jpg' is listed twice \(first at line 2\)"),
    ("file,camera,time\na.jpg,north,1\n",
     r"photos.csv: line 2: camera 'north' is not in the site's cameras \(west, east\)"),
])
def test_photos_errors(tmp_path, text, match):
    site = read_site(site_dir(tmp_path))
    (tmp_path / "photos.csv").write_text(text)
    with pytest.raises(ValueError, match=match):
        read_photos(tmp_path, site)


def test_photos_extra_columns_and_no_site(tmp_path):
    (tmp_path / "photos.csv").write_text(" time , file,camera,note\n 3.5, a.jpg , any, x\n")
    assert read_photos(tmp_path) == [PhotoRecord("a.jpg", "any", 3.5)]
    with pytest.raises(MissingFileError, match="photo list .*photos.csv does not exist"):
        read_photos(tmp_path / "sub")


def test_camera_defaults():
    c = Camera("c", np.zeros(3), 1.0, 1.0, 0.0, 0.0)
    np.testing.assert_array_equal(c.distortion, np.zeros(5))

"""Hostile or malformed files give a clear error naming the file, never a traceback (issue 15):
deep nesting, bytes that are not UTF-8, digit separators read as numbers, oversized files."""

import json
import re

import numpy as np
import pytest

import flyby.io.atomic as atomic
from flowangles.calibration.io import read_position_error
from flowangles.windbox.io import read_estimates
from flyby.io.flightdata import read_flight_data
from flyby.io.picks import read_picks
from flyby.io.tomlfile import load_toml


def test_deeply_nested_json_and_toml(tmp_path):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100000 + "]" * 100000)
    for reader in (read_estimates, read_position_error, read_picks):
        with pytest.raises(ValueError, match=r"deep.json: .*nested too deeply"):
            reader(deep)
    toml = tmp_path / "deep.toml"
    toml.write_text("a = " + "[" * 100000 + "]" * 100000 + "\n")
    with pytest.raises(ValueError, match=r"deep.toml: .*nested too deeply"):
        load_toml(toml)


def test_latin1_byte_names_the_file_and_line(tmp_path):
    p = tmp_path / "estimates.json"
    p.write_bytes(b'{"parameters":\n {"K_alpha": "caf\xe9"}}')
    with pytest.raises(ValueError, match=r"estimates.json: line 2: not UTF-8 text"):
        read_estimates(p)


def test_malformed_json_names_line_and_column(tmp_path):
    p = tmp_path / "estimates.json"
    p.write_text('{"parameters": {\n "K_alpha": }')
    with pytest.raises(ValueError, match=r"estimates.json: malformed JSON at line 2, column"):
        read_estimates(p)


def test_oversized_json_is_refused_before_parsing(tmp_path, monkeypatch):
    p = tmp_path / "big.json"
    p.write_text(json.dumps({"parameters": {}}) + " " * 2000)
    monkeypatch.setattr(atomic, "MAX_JSON_BYTES", 1000)
    with pytest.raises(ValueError, match=r"big.json: .* larger than"):
        atomic.read_json(p)


def test_digit_separator_is_not_a_number(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("t,pda\n0.0,1_230\n0.1,1230\n0.2,1231\n")
    with pytest.raises(ValueError, match=r"d.csv: line 2, column 'pda': cannot read '1_230'"):
        read_flight_data(p)
    p.write_text("t,pda\n0.0,1230\n0.1,1230\n0.2,1231\n")
    assert np.allclose(read_flight_data(p)["pda"], [1230, 1230, 1231])


def test_mach_and_probe_sensitivity_out_of_any_aircraft(tmp_path):
    from flowangles.campaign import read_campaign

    p = tmp_path / "m.csv"
    p.write_text("t,mach\n0.0,0.4\n0.1,5.0\n0.2,0.4\n")
    with pytest.raises(ValueError, match=r"m.csv: channel 'mach' = 5 at line 3 .* not the Mach"):
        read_flight_data(p)
    p.write_text("t,pda\n0.0,1\n0.1,1\n")
    (tmp_path / "campaign.toml").write_text(
        '[aircraft]\nprobe_position_m = [8.6, 0, 0.5]\n[probe]\nk_alpha_per_deg = 1e308\n'
        '[[maneuver]]\nfile = "m.csv"\nkind = "dynamic"\n')
    with pytest.raises(ValueError, match=r"\[probe\]: k_alpha_per_deg must be a sensitivity"):
        read_campaign(tmp_path)


def test_position_error_no_static_source_has(tmp_path):
    p = tmp_path / "position_error.json"
    p.write_text(json.dumps({"noseboom": {"coefficients": [1e5, 0.0, 0.0]}}))
    with pytest.raises(ValueError, match=r"position_error.json: .* 1e\+05 Pa within 30-300"):
        read_position_error(p)
    p.write_text(json.dumps({"noseboom": {"coefficients": [-10.0, 0.25, 0.0085]}}))
    assert read_position_error(p) == (-10.0, 0.25, 0.0085)


FLYBYS_HEADER = ("file,camera,time,height_m,height_std_m,x_m,y_m,method,lights_used,"
                 "reprojection_px,status\n")


def _flybys(tmp_path, row: str, name: str = "flybys.csv"):
    from flyby.io.flybys_file import read_flybys_csv

    p = tmp_path / name
    p.write_text(FLYBYS_HEADER + row + "\n")
    return read_flybys_csv(p)


@pytest.mark.parametrize("reader", ["flight", "photos", "flybys"])
def test_a_cell_over_128_kb_names_the_file_and_line(tmp_path, reader):
    from flyby.io.flybys_file import read_flybys_csv
    from flyby.io.site import read_photos

    big = "1" * 200_000
    p = tmp_path / "t.csv"
    text = {"flight": f"t,pda\n0,1\n0.1,{big}\n",
            "photos": f"file,camera,time\na.jpg,east,{big}\n",
            "flybys": FLYBYS_HEADER + f"a.jpg,east,1,30,0.1,0,0,auto,8,0.3,{big}\n"}[reader]
    p.write_text(text)
    read = {"flight": read_flight_data, "photos": read_photos, "flybys": read_flybys_csv}
    with pytest.raises(ValueError, match=r"t.csv: line [23]: cannot be read as CSV \(a cell "
                                         r"of more than 131072 characters\)"):
        read[reader](p)


def test_too_many_columns_and_long_cells_are_refused(tmp_path):
    p = tmp_path / "wide.csv"
    p.write_text("t," + ",".join(f"c{i}" for i in range(5000)) + "\n")
    with pytest.raises(ValueError, match=r"wide.csv: line 1: 5001 cells, more than the 4096"):
        read_flight_data(p)
    p.write_text("t,pda\n0,1\n0.1," + "2" * 5000 + "\n")
    with pytest.raises(ValueError, match=r"wide.csv: line 3, column 2: a cell of 5000 "):
        read_flight_data(p)
    p.write_text("0 1\n0.1 " + "2" * 5000 + "\n")
    with pytest.raises(ValueError, match=r"wide.csv: line 2: 2 fields, the longest of 5000"):
        read_flight_data(p, {"t": {"column": 1}, "pda": {"column": 2}})


def test_values_no_flight_gives_are_refused_at_read(tmp_path):
    p = tmp_path / "d.csv"
    p.write_text("t,pda\n0,1\n0.1,1e308\n")
    with pytest.raises(ValueError, match=r"d.csv: channel 'pda' = 1e\+308 Pa at line 3 .* "
                                         r"beyond 300000"):
        read_flight_data(p)
    p.write_text("t,pdyn,ax\n0,1000,0\n0.1,1000,1e13\n")
    with pytest.raises(ValueError, match=r"channel 'ax' = 1e\+13 m/s\^2 at line 3"):
        read_flight_data(p)
    with pytest.raises(ValueError, match=r"flybys.csv, line 2, column 'height_std_m': 1e-300 "
                                         r"is outside 1e-06 to 10000"):
        _flybys(tmp_path, "a.jpg,east,1,30,1e-300,0,0,auto,8,0.3,ok")
    with pytest.raises(ValueError, match=r"flybys.csv, line 2, column 'lights_used': must be "
                                         r"a whole number .* got 'inf'"):
        _flybys(tmp_path, "a.jpg,east,1,30,0.1,0,0,auto,inf,0.3,ok")
    with pytest.raises(ValueError, match=r"flybys.csv, line 2: time must be a number, got "
                                         r"'abc'"):
        _flybys(tmp_path, "a.jpg,east,abc,30,0.1,0,0,auto,8,0.3,ok")
    with pytest.raises(ValueError, match=r"flybys.csv, line 2: status ok without a height_m"):
        _flybys(tmp_path, "a.jpg,east,1,,,0,0,auto,8,0.3,ok")
    assert _flybys(tmp_path, "a.jpg,east,1,30,0.1,0,0,auto,8,0.3,ok")[0].lights_used == 8


def test_utf8_bom_is_read_and_latin1_named_the_same_everywhere(tmp_path):
    from flyby.io.site import read_photos

    bom = b"\xef\xbb\xbf"
    (tmp_path / "f.csv").write_bytes(bom + FLYBYS_HEADER.encode()
                                     + b"a.jpg,east,1,30,0.1,0,0,auto,8,0.3,ok\n")
    (tmp_path / "photos.csv").write_bytes(bom + b"file,camera,time\na.jpg,east,1\n")
    (tmp_path / "d.csv").write_bytes(bom + b"t,pda\n0,1\n0.1,2\n")
    (tmp_path / "a.toml").write_bytes(bom + b"a = 1\n")
    (tmp_path / "e.json").write_bytes(bom + b'{"a": 1}')
    from flyby.io.flybys_file import read_flybys_csv

    assert read_flybys_csv(tmp_path / "f.csv")[0].file == "a.jpg"
    assert read_photos(tmp_path)[0].file == "a.jpg"
    assert list(read_flight_data(tmp_path / "d.csv").names) == ["t", "pda"]
    assert load_toml(tmp_path / "a.toml") == {"a": 1}
    assert atomic.read_json(tmp_path / "e.json") == {"a": 1}
    (tmp_path / "f.csv").write_bytes(FLYBYS_HEADER.encode() + b"caf\xe9.jpg,east,1,,,,,,,,x\n")
    (tmp_path / "photos.csv").write_bytes(b"file,camera,time\ncaf\xe9.jpg,east,1\n")
    with pytest.raises(ValueError, match=r"f.csv: line 2: not UTF-8 text \(byte 0xe9 at "
                                         r"column 4"):
        read_flybys_csv(tmp_path / "f.csv")
    with pytest.raises(ValueError, match=r"photos.csv: line 2: not UTF-8 text \(byte 0xe9"):
        read_photos(tmp_path)


def test_a_million_element_array_gives_a_short_message(tmp_path, monkeypatch):
    import flyby.io.input_limits as input_limits

    p = tmp_path / "picks.json"
    p.write_text(json.dumps({"format": "flyby picks", "version": 1,
                             "photos": {"a.jpg": {"nose_px": list(range(10**6))}}}))
    with pytest.raises(ValueError, match=r"nose_px must be a pixel .* \(1000000 elements\)"
                       ) as err:
        read_picks(p)
    assert len(str(err.value)) < 300
    pe = tmp_path / "position_error.json"
    pe.write_text(json.dumps({"noseboom": {"coefficients": list(range(10**6))}}))
    with pytest.raises(ValueError, match=r"coefficients must be .* elements\)") as err:
        read_position_error(pe)
    assert len(str(err.value)) < 300
    monkeypatch.setattr(input_limits, "MAX_ARRAY_LEN", 1000)
    with pytest.raises(ValueError, match=r"photos\.a\.jpg\.nose_px is an array of 1000000 "
                                         r"elements, more than the 1000 accepted"):
        read_picks(p)
    t = tmp_path / "a.toml"
    t.write_text("[probe]\nx = [" + ",".join(["1"] * 2000) + "]\n")
    with pytest.raises(ValueError, match=r"a.toml: probe.x is an array of 2000 elements"):
        load_toml(t)
    assert input_limits.clip("x" * 5000).endswith("[3000 more characters not shown]")


def test_cli_messages_are_cut(tmp_path, capsys, monkeypatch):
    from flyby.cli import main

    def run(args):
        raise ValueError("bad: " + "x" * 10**6)

    import flyby.commands.atmosphere as atm

    monkeypatch.setattr(atm, "run", run)
    assert main(["atmosphere", "--height-m", "10"]) == 2
    err = capsys.readouterr().err
    assert "error: bad: xxx" in err and len(err) < 2200 and "more characters not shown" in err


def _site_folder(d, cams, photos):
    """A flyby folder: cameras (name, (w, h) declared or None, principal), photos (file,
    camera, (w, h)) written as small PNG."""
    import cv2

    from flyby.io.site import Camera, Light, PhotoRecord, Site, write_photos, write_site
    from flyby.simulation.render import default_lights

    names, lights = default_lights()
    cameras = tuple(Camera(n, np.array([0.0, -152.0, 31.0]), 100.0, 100.0, *pp, np.zeros(5),
                           np.array([90.0, 2.0, 0.0]), size) for n, size, pp in cams)
    write_site(d, Site(None, 83.0, 1012.0, 18.0, 20.6, 2.8, 6.0, cameras,
                       tuple(Light(n, p) for n, p in zip(names, lights, strict=True))))
    for file, _, (w, h) in photos:
        cv2.imwrite(str(d / file), np.zeros((h, w, 3), np.uint8))
    write_photos(d, [PhotoRecord(f, c, 10.0 + k) for k, (f, c, _) in enumerate(photos)])


def _process(d, out, capsys, monkeypatch):
    import cv2

    from flyby.cli import main

    def no_decoding(*a, **k):
        raise AssertionError("a photo was decoded before the checks")

    monkeypatch.setattr(cv2, "imdecode", no_decoding)
    status = main(["process", str(d), "--out", str(out), "--workers", "1"])
    return status, capsys.readouterr().err


def test_camera_names_that_do_not_match_the_photos_are_refused(tmp_path, capsys, monkeypatch):
    d = tmp_path / "f"
    d.mkdir()
    _site_folder(d, [("east", (64, 48), (32, 24)), ("west", (80, 60), (40, 30))],
                 [("a.png", "east", (64, 48)), ("b.png", "east", (80, 60))])
    status, err = _process(d, tmp_path / "out", capsys, monkeypatch)
    assert status == 2
    assert ("photos.csv: photo 'b.png' (80 x 60 px) is listed as camera 'east''s, but camera "
            "'east' takes photos of 64 x 48 px; it could be camera 'west''s") in err
    assert not (tmp_path / "out").exists()
    _site_folder(d, [("east", None, (32, 24)), ("north", None, (300, 200))],
                 [("a.png", "east", (64, 48)), ("b.png", "north", (64, 48))])
    status, err = _process(d, tmp_path / "out", capsys, monkeypatch)
    assert status == 2 and "photo 'b.png' (64 x 48 px) is listed as camera 'north''s, but the " \
        "principal point [300, 200] px of camera 'north' is not near its centre [32, 24]; it " \
        "could be camera 'east''s" in err


def test_a_huge_photo_is_refused_from_its_header_before_decoding(tmp_path, capsys, monkeypatch):
    import struct
    import zlib

    d = tmp_path / "f"
    d.mkdir()
    _site_folder(d, [("east", None, (32, 24))], [("a.png", "east", (64, 48))])

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(
            ">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 2, 0, 0, 0)
    (d / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
                              + chunk(b"IDAT", zlib.compress(b"\0" * 100000)) +
                              chunk(b"IEND", b""))
    (d / "a.png").rename(d / "a.jpg")           # named .jpg: the header decides
    (d / "photos.csv").write_text("file,camera,time\na.jpg,east,10\n")
    status, err = _process(d, tmp_path / "out", capsys, monkeypatch)
    assert status == 2
    assert "a.jpg: photograph of 30000 x 30000 px (900 Mpx, read from its header) is larger " \
           "than the 110 Mpx accepted; it was not decoded" in err
    # through the Python API too: read_image checks the header before it decodes
    import cv2

    from flyby.photogrammetry.process import process_folder

    def no_decoding(*a, **k):
        raise AssertionError("a photo was decoded before the checks")

    monkeypatch.setattr(cv2, "imdecode", no_decoding)
    with pytest.raises(ValueError, match=r"a.jpg: photograph of 30000 x 30000 px .* it was "
                                         r"not decoded"):
        process_folder(d, tmp_path / "api", workers=1)
    assert not (tmp_path / "api" / "flybys.csv").exists()


@pytest.mark.parametrize("fmt", [".png", ".jpg", ".tif", ".bmp", ".webp", ".ppm", ".ras",
                                 ".hdr", ".pfm", ".pam"])
def test_image_size_from_the_header(tmp_path, fmt):
    """Every format OpenCV decodes by default: its size known before it is decoded."""
    import cv2

    from flyby.io.image_header import image_size

    p = tmp_path / f"a{fmt}"
    dtype = np.float32 if fmt in (".hdr", ".pfm") else np.uint8
    assert cv2.imwrite(str(p), np.zeros((37, 53, 3), dtype))
    assert image_size(p) == (53, 37)
    if fmt in (".ppm", ".hdr", ".pfm", ".pam"):           # text headers: the size comes first
        return
    p.write_bytes(p.read_bytes()[:20])
    assert image_size(p) is None                        # truncated before the size
    p.write_bytes(b"\xff\xd8\xff\xe1\x00\x02\xff\xc0")   # truncated at the frame header
    assert image_size(p) is None


@pytest.fixture
def static_folder(tmp_path):
    from test_static_command import BASIC, NB, SITE

    from flyby.io.flightdata import write_flight_csv
    from flyby.simulation.synthetic_passes import synthetic_flyby_passes

    photos, log = synthetic_flyby_passes(np.random.default_rng(21), noseboom=NB, basic=BASIC)
    folder = tmp_path / "flyby"
    folder.mkdir()
    (folder / "site.toml").write_text(SITE)
    write_flight_csv(tmp_path / "log.csv", log)
    return folder, tmp_path / "log.csv", photos


def _static(folder, log, rows, capsys):
    from flyby.cli import main
    from flyby.io.flybys_file import write_flybys_csv

    write_flybys_csv(folder / "flybys.csv", rows)
    status = main(["static", str(folder), "--flight", str(log), "--out", str(folder / "out")])
    return status, capsys.readouterr()


def _rows(photos, **change):
    from flyby.io.flybys_file import FlybyRow

    return [FlybyRow(p.file, p.camera, p.time, change.get("h", lambda p: p.height_m)(p),
                     p.height_std_m, change.get("x", lambda p: 0.0)(p), 0.0, "auto", 10, 0.3,
                     "ok") for p in photos]


@pytest.mark.parametrize("change, match", [
    ({"h": lambda p: -46.0}, r"flybys.csv, line 2: \d+ of the \d+ heights are outside the "
                             r"3-300 m .* height_m = -46 m\); height_m \+ the runway elevation "
                             r"\(83 m\) would be credible"),
    ({"h": lambda p: -400.0 + 800.0 * (p.time % 7) / 7, "x": lambda p: p.height_m},
     r"heights are outside .*\); the columns height_m and x_m look swapped"),
])
def test_flybys_whose_heights_cannot_be_are_refused_before_the_fit(static_folder, capsys,
                                                                   change, match):
    folder, log, photos = static_folder
    status, out = _static(folder, log, _rows(photos, **change), capsys)
    assert status == 2
    assert re.search(match, out.err), out.err
    assert not (folder / "out" / "position_error.json").exists()


def test_a_pass_whose_photos_disagree_is_flagged_not_averaged(static_folder, capsys):
    from dataclasses import replace

    from flyby.static.flyby_passes import group_passes

    folder, log, photos = static_folder
    rows = _rows(photos)
    labels = group_passes([r.time for r in rows], 10.0)
    one = np.flatnonzero(labels == 1)           # pass02: one photo 96 m off the others
    rows[one[0]] = replace(rows[one[0]], height_m=rows[one[0]].height_m + 96.0)
    for i in np.flatnonzero(labels == 2):       # pass03: the west camera 96 m above the east
        if rows[i].camera == "west":
            rows[i] = replace(rows[i], height_m=rows[i].height_m + 96.0)
    k = int(np.flatnonzero(labels == 4)[0])     # pass05: one photo beyond 300 m
    rows[k] = replace(rows[k], height_m=400.0)
    status, out = _static(folder, log, rows, capsys)
    assert status == 0, out.err
    assert "pass03: no height from any photo: disagrees with pass03_" in out.out
    assert "pass02:" not in out.out and "pass05:" not in out.out, out.out
    from flyby.io.flyby_checks import check_flyby_rows
    from flyby.io.flybys_file import read_flybys_csv
    from flyby.io.site import read_site

    flagged = {r.file: r.status for r in check_flyby_rows(
        read_flybys_csv(folder / "flybys.csv"), read_site(folder), "f") if r.status != "ok"}
    assert set(flagged) == {rows[one[0]].file, rows[k].file} | {
        rows[i].file for i in np.flatnonzero(labels == 2)}
    assert re.search(r"disagrees with pass02_\S+ of its pass \(9\d\.\d m apart, more than "
                     r"2\.\d m\)", flagged[rows[one[0]].file])
    assert flagged[rows[k].file] == "height 400 m is outside the credible 3-300 m"


@pytest.mark.parametrize("old, new, match", [
    ("focal_px = 6200.0", "focal_px = 1e308", r"\[\[camera\]\] 1 \('east'\): focal_px must be "
                                              r"1 to 1e\+06 px"),
    ("focal_px = 6200.0", "focal_px = 1e-300", r"focal_px must be 1 to 1e\+06 px"),
    ("position_m = [0.0, -152.0, 31.0]", "position_m = [0.0, -1e308, 31.0]",
     r"\[\[camera\]\] 1 \('east'\): position_m \[0.0, -1e\+308, 31.0\] is beyond 100000"),
    ("principal_px = [2736.0, 1824.0]", "image_size_px = [1000000, 1000000]",
     r"image_size_px must be \[width, height\] in pixels, at most 110 Mpx"),
    ("fuselage_length_m = 20.6", "fuselage_length_m = 1e6", r"a fuselage 1e\+06 m long"),
    ("fuselage_diameter_m = 2.8", "fuselage_diameter_m = 15", r"at most half as thick"),
])
def test_site_values_no_site_has_are_refused(tmp_path, old, new, match):
    from test_static_command import SITE

    from flyby.io.site import read_site

    assert old in SITE
    (tmp_path / "site.toml").write_text(SITE.replace(old, new, 1))
    with pytest.raises(ValueError, match=r"site.toml: .*" + match):
        read_site(tmp_path)


def test_a_lever_arm_no_aircraft_has_is_refused(tmp_path):
    from flowangles.campaign import read_campaign

    (tmp_path / "m.csv").write_text("t,pda\n0.0,1\n0.1,1\n")
    (tmp_path / "campaign.toml").write_text(
        '[aircraft]\nprobe_position_m = [8600, 0, 500]\n'
        '[[maneuver]]\nfile = "m.csv"\nkind = "dynamic"\n')
    with pytest.raises(ValueError, match=r"campaign.toml: \[aircraft\]: probe_position_m "
                                         r"\[8600.0, 0.0, 500.0\] is beyond 100 m .* \(in mm"):
        read_campaign(tmp_path)

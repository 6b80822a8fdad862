"""Fuzzing every reader of the suite with malformed and hostile files (issue 15).

Each reader is given (1) files mutated by hypothesis from a valid one (bytes deleted,
replaced, or hostile tokens inserted: non-UTF-8 bytes, a BOM, NUL, NaN/inf, 1e308, 1e-300,
digit separators, brackets, quotes, path traversal, very long numbers), and (2) a corpus of
hostile files generated here (empty, binary noise, a PNG or ZIP header, a 200 KB line, a
100 000-deep nesting, a million-element array, a truncated copy). Whatever the bytes, a
reader either returns or raises a :class:`ValueError` (or ``FileNotFoundError``) that names
the file and is shorter than 2 000 characters: never another exception (a traceback at the
command line), never a hang. Kept small and fast (a few dozen examples per reader, no
deadline, < 30 s in all).
"""

from __future__ import annotations

import hashlib
import io
import json
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
import scipy.io
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from site_fixture import site_toml

from flowangles.calibration.io import read_position_error
from flowangles.campaign import read_campaign
from flowangles.timehistories import read_timehistories
from flowangles.windbox.io import read_estimates
from flyby.io.flightdata import read_flight_data
from flyby.io.flybys_file import read_flybys_csv
from flyby.io.picks import read_picks
from flyby.io.result_set import check_result_file
from flyby.io.site import read_photos, read_site

SITE = site_toml(cameras=("east",), lights=(("L01", -150.0, 22.5), ("L02", 150.0, 22.5))).encode()
CAMPAIGN = b"""[campaign]
name = "fuzz"
[aircraft]
probe_position_m = [8.6, 0.0, 0.5]
[probe]
k_alpha_per_deg = 0.079
k_beta_per_deg = 0.079
[channels]
pda = { column = "PDA", unit = "hPa" }
[[maneuver]]
file = "dyn_01.csv"
kind = "dynamic"
"""
FLIGHT = b"t,pda,pdb,pdyn,ax,az,theta,mach\n" + b"".join(
    b"%.2f,%.1f,%.1f,4000,0.1,-9.81,0.05,0.3\n" % (0.1 * i, 100 + i, -3 + i % 2)
    for i in range(6))
ASCII = b"".join(b"%.2f %.1f %.1f\n" % (0.1 * i, 100 + i, 4000) for i in range(6))
PHOTOS = b"file,camera,time\npass01_east.jpg,east,100.0\npass02_east.jpg,east,160.5\n"
FLYBYS = (b"file,camera,time,height_m,height_std_m,x_m,y_m,method,lights_used,"
          b"reprojection_px,status\npass01_east.jpg,east,100,31.2,0.3,12,-4,auto,8,0.4,ok\n"
          b"pass02_east.jpg,east,160.5,,,,,auto,0,,aircraft not found\n")
PICKS = json.dumps({"format": "flyby picks", "version": 1, "photos": {
    "pass01_east.jpg": {"nose_px": [812.4, 431.0], "tail_px": [655.1, 447.9],
                        "reference_px": [766.0, 436.0], "lights": {"L01": [402.7, 701.3]},
                        "pick_std_px": 0.5, "picked_by": "jdoe"}}}, indent=1).encode()
ESTIMATES = json.dumps({"parameters": {
    "K_alpha": {"value": 0.0819, "std": 0.0002, "unit": "1/deg"},
    "bias_pda": {"value": 131.0, "std": 2.0, "unit": "Pa"}},
    "fit": {"cost": 1.0, "iterations": 5}}, indent=1).encode()
POSITION_ERROR = json.dumps({"noseboom": {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa",
                                          "coefficients": [-10.0, 0.25, 0.0085]}}).encode()


def _mat() -> bytes:
    buf = io.BytesIO()
    scipy.io.savemat(buf, {"t": np.arange(6) * 0.1, "pda": 100.0 + np.arange(6)})
    return buf.getvalue()


def _npz() -> bytes:
    buf = io.BytesIO()
    np.savez(buf, t=np.arange(6) * 0.1, maneuver=np.zeros(6, int),
             maneuver_names=np.array(["dyn_01"]), measured_pda=np.ones(6),
             estimated_pda=np.ones(6))
    return buf.getvalue()


def _write(folder: Path, name: str, data: bytes) -> Path:
    p = folder / name
    p.write_bytes(data)
    return p


# reader: (file name, valid bytes, read(folder, path)); the other files it needs are valid
def _campaign(d: Path, p: Path):
    _write(d, "dyn_01.csv", FLIGHT.replace(b"pda", b"PDA", 1))
    return read_campaign(d)


def _picks(d: Path, p: Path):
    return read_picks(d, light_names=["L01", "L02"],
                      photo_files=["pass01_east.jpg", "pass02_east.jpg"])


MANIFEST = json.dumps({"format": "airdata result manifest", "version": 1,
                       "command": "calibrate", "campaign": None, "inputs": [],
                       "files": {"estimates.json": {
                           "sha256": hashlib.sha256(ESTIMATES).hexdigest(),
                           "size": len(ESTIMATES)}}}, indent=2).encode()


def _manifest(d: Path, p: Path):
    _write(d, "estimates.json", ESTIMATES)
    return check_result_file(d / "estimates.json", "calibrate")   # None: unreadable


READERS = {
    "flight_csv": ("dyn_01.csv", FLIGHT, lambda d, p: read_flight_data(p)),
    "headerless_ascii": ("dyn_01.txt", ASCII, lambda d, p: read_flight_data(
        p, {"t": {"column": 1}, "pda": {"column": 2}, "pdyn": {"column": 3}})),
    "matlab": ("dyn_01.mat", _mat(), lambda d, p: read_flight_data(p)),
    "campaign_toml": ("campaign.toml", CAMPAIGN, _campaign),
    "site_toml": ("site.toml", SITE, lambda d, p: read_site(d)),
    "photos_csv": ("photos.csv", PHOTOS, lambda d, p: read_photos(d)),
    "picks": ("picks.json", PICKS, _picks),
    "flybys_csv": ("flybys.csv", FLYBYS, lambda d, p: read_flybys_csv(p)),
    "estimates_json": ("estimates.json", ESTIMATES, lambda d, p: read_estimates(p)),
    "position_error_json": ("position_error.json", POSITION_ERROR,
                            lambda d, p: read_position_error(p)),
    "timehistories_npz": ("fit_timehistories.npz", _npz(), lambda d, p: read_timehistories(p)),
    "manifest": ("manifest_calibrate.json", MANIFEST, _manifest),
}

HOSTILE_TOKENS = [b"\xe9", b"\xef\xbb\xbf", b"\x00", b"\xff\xfe", b"nan", b"inf", b"-inf",
                  b"1e308", b"1e-300", b"-1e6", b"1_230", b"[" * 60, b"{" * 60, b'"', b"'''",
                  b",", b";", b"=", b"\n", b"\r", b"\t", b"../../", b"/etc/hostname",
                  b"9" * 400, "caf\u00e9 \u2013 \U0001f600".encode(), b"$x^2$", b"<script>"]


def _clean(exc: BaseException, path: Path) -> bool:
    msg = str(exc)
    return isinstance(exc, (ValueError, FileNotFoundError)) and path.name in msg \
        and len(msg) < 2000


def _read(reader: str, d: Path, data: bytes) -> None:
    name, _, read = READERS[reader]
    p = _write(d, name, data)
    try:
        read(d, p)
    except (ValueError, FileNotFoundError) as exc:
        assert _clean(exc, p), f"{reader}: {type(exc).__name__}: {str(exc)[:500]}"


def test_the_valid_files_are_read(tmp_path):
    """The seeds of the fuzzing are valid: a mutation is what makes a file bad."""
    for reader in READERS:
        d = tmp_path / reader
        d.mkdir()
        if reader not in ("site_toml",):
            _write(d, "site.toml", SITE)
        _read(reader, d, READERS[reader][1])
        name, data, read = READERS[reader]
        assert read(d, d / name) is not None


@st.composite
def mutated(draw, data: bytes):
    out = bytearray(data)
    for _ in range(draw(st.integers(1, 4))):
        at = draw(st.integers(0, len(out)))
        op = draw(st.sampled_from(["insert", "delete", "replace", "truncate"]))
        if op == "insert":
            out[at:at] = draw(st.sampled_from(HOSTILE_TOKENS))
        elif op == "delete":
            del out[at:at + draw(st.integers(1, 16))]
        elif op == "replace" and at < len(out):
            out[at] = draw(st.integers(0, 255))
        elif op == "truncate":
            del out[at:]
    return bytes(out)


@pytest.mark.parametrize("reader", sorted(READERS))
def test_mutated_files_give_a_clear_error_or_are_read(tmp_path_factory, reader):
    d = tmp_path_factory.mktemp(reader)
    _write(d, "site.toml", SITE)

    @settings(max_examples=25, deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
    @given(data=mutated(READERS[reader][1]))
    def check(data):
        _read(reader, d, data)

    check()


def _zip() -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("a.npy", b"not an array")
    return buf.getvalue()


CORPUS = {
    "empty": lambda valid: b"",
    "bom_only": lambda valid: b"\xef\xbb\xbf",
    "nul_bytes": lambda valid: b"\x00" * 4096,
    "binary_noise": lambda valid: np.random.default_rng(15).bytes(4096),
    "png_header": lambda valid: b"\x89PNG\r\n\x1a\n" + b"\x00" * 64,
    "zip": lambda valid: _zip(),
    "latin1": lambda valid: valid.replace(b"e", b"\xe9", 3),
    "long_line": lambda valid: valid + b"1" * 200_000 + b"\n",
    "deep_nesting": lambda valid: b"a = " + b"[" * 100_000 + b"]" * 100_000,
    "million_array": lambda valid: b"[" + b"1," * 1_000_000 + b"1]",
    "truncated": lambda valid: valid[: len(valid) // 2],
    "doubled": lambda valid: valid + valid,
    "crlf": lambda valid: valid.replace(b"\n", b"\r\n"),
    "bom": lambda valid: b"\xef\xbb\xbf" + valid,
}


@pytest.mark.parametrize("hostile", sorted(CORPUS))
def test_a_corpus_of_hostile_files_for_every_reader(tmp_path, hostile):
    for reader, (_, valid, _) in READERS.items():
        d = tmp_path / reader
        d.mkdir()
        _write(d, "site.toml", SITE)
        _read(reader, d, CORPUS[hostile](valid))


@pytest.mark.parametrize("reader", ["flight_csv", "photos_csv", "flybys_csv", "site_toml",
                                    "campaign_toml", "picks", "estimates_json"])
def test_a_bom_is_read_as_without(tmp_path, reader):
    """A UTF-8 byte-order mark is dropped by every text reader alike."""
    name, valid, read = READERS[reader]
    d = tmp_path / "plain"
    d.mkdir()
    _write(d, "site.toml", SITE)
    _write(d, name, valid)
    plain = read(d, d / name)
    _write(d, name, b"\xef\xbb\xbf" + valid)
    assert repr(read(d, d / name)) == repr(plain)


BAD = ["empty", "nul_bytes", "binary_noise", "png_header", "zip", "long_line", "deep_nesting",
       "million_array"]
LOG = b"t,pst,pst_nb,ptot,oat\n" + b"".join(
    b"%.1f,100000,100010,104000,288\n" % (95 + 0.5 * i) for i in range(150))


def _commands(d: Path, out: Path) -> dict[str, tuple[str, list[str]]]:
    """command: (the file made hostile, argv of the command line)."""
    camp, fly = str(d / "campaign"), str(d / "flyby")
    return {
        "calibrate": ("campaign/campaign.toml", ["calibrate", camp, "--out", str(out)]),
        "windbox": ("campaign/campaign.toml", ["windbox", camp, "--out", str(out)]),
        "diagnose": ("campaign/campaign.toml", ["diagnose", camp, "--out", str(out)]),
        "report": ("campaign/campaign.toml", ["report", camp, "--out", str(out)]),
        "process site": ("flyby/site.toml", ["process", fly, "--out", str(out)]),
        "process photos": ("flyby/photos.csv", ["process", fly, "--out", str(out)]),
        "process picks": ("flyby/picks.json", ["process", fly, "--out", str(out)]),
        "pick --list": ("flyby/picks.json", ["pick", fly, "--list"]),
        "static flybys": ("flyby/flybys.csv", ["static", fly, "--flight", str(d / "log.csv"),
                                               "--flybys", str(d / "flyby" / "flybys.csv"),
                                               "--out", str(out)]),
        "static log": ("log.csv", ["static", fly, "--flight", str(d / "log.csv"), "--out",
                                   str(out)]),
    }


@pytest.mark.parametrize("hostile", BAD)
def test_commands_given_hostile_files_exit_2_with_one_line(tmp_path, capsys, hostile):
    """Through the command lines: exit status 2 and a one-line message naming the file, no
    traceback, nothing written into --out."""
    from flowangles.cli import main as flowangles_main
    from flyby.cli import main as flyby_main

    for k, (command, (rel, argv)) in enumerate(_commands(tmp_path, tmp_path / "x").items()):
        d = tmp_path / f"c{k}"
        for sub, files in (("campaign", {"campaign.toml": CAMPAIGN,
                                         "dyn_01.csv": FLIGHT.replace(b"pda", b"PDA", 1)}),
                           ("flyby", {"site.toml": SITE, "photos.csv": PHOTOS, "picks.json": PICKS,
                                      "flybys.csv": FLYBYS}),
                           ("", {"log.csv": LOG, "position_error.json": POSITION_ERROR})):
            (d / sub).mkdir(parents=True, exist_ok=True)
            for name, data in files.items():
                _write(d / sub, name, data)
        target = d / rel
        target.write_bytes(CORPUS[hostile](target.read_bytes()))
        out = d / "out"
        argv = [a.replace(str(tmp_path / "x"), str(out)).replace(str(tmp_path), str(d))
                for a in _commands(tmp_path, tmp_path / "x")[command][1]]
        main = flyby_main if argv[0] in ("process", "pick", "static") else flowangles_main
        assert main(argv) == 2, (command, capsys.readouterr())
        err = capsys.readouterr().err.strip()
        assert err.startswith(("flyby ", "flowangles ")) and "Traceback" not in err
        assert target.name in err and len(err) < 2300 and err.count("\n") <= 1, (command, err)
        assert not re.search(r"[\x00-\x08\x0b-\x1f\x7f]", err), (command, err)
        assert not (out.is_dir() and [p for p in out.iterdir() if not p.name.startswith(".")])

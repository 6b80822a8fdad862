"""Hostile or malformed files give a clear error naming the file, never a traceback (issue 15):
deep nesting, bytes that are not UTF-8, digit separators read as numbers, oversized files."""

import json

import numpy as np
import pytest

from flowangles.calibration_io import read_position_error
from flowangles.windbox_io import read_estimates
from flyby import atomic
from flyby.flightdata import read_flight_data
from flyby.picks import read_picks
from flyby.tomlfile import load_toml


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

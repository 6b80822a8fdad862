"""`flyby static` end to end on synthetic passes: files in, position_error.json and figures out."""

import json

import numpy as np
import pytest
from site_fixture import site_toml

from flyby.cli import main
from flyby.io.flightdata import write_flight_csv
from flyby.io.flybys_file import FlybyRow, write_flybys_csv
from flyby.simulation.synthetic_passes import quadratic, synthetic_flyby_passes

SITE = site_toml(lights=[(f"L{i:02d}", x, y) for i, (x, y) in enumerate(
    (x, y) for x in (-120, -60, 0, 60, 120) for y in (-22.5, 22.5))])
NB, BASIC = (15.0, -0.6, 0.011), (1.0, 0.0, 1e-4)
KT = 1852 / 3600


@pytest.fixture
def flyby_folder(tmp_path):
    photos, log = synthetic_flyby_passes(np.random.default_rng(21), noseboom=NB, basic=BASIC)
    folder = tmp_path / "flyby"
    folder.mkdir()
    (folder / "site.toml").write_text(SITE)
    rows = [FlybyRow(p.file, p.camera, p.time, p.height_m, p.height_std_m, 0.0, 0.0, "auto",
                     10, 0.3, "ok") for p in photos]
    rows[3] = FlybyRow(rows[3].file, rows[3].camera, rows[3].time, status="aircraft not found")
    write_flybys_csv(folder / "flybys.csv", rows)
    write_flight_csv(tmp_path / "log.csv", log)
    return folder, tmp_path / "log.csv"


def test_static_command_writes_contract_json_and_figures(flyby_folder, tmp_path, capsys):
    folder, log = flyby_folder
    out = tmp_path / "out"
    assert main(["static", str(folder), "--flight", str(log), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "16 of 16 passes used" in text and "noseboom: needs" in text
    doc = json.loads((out / "position_error.json").read_text())
    nb = doc["noseboom"]
    assert nb["speed"] == "vcas" and nb["speed_unit"] == "m/s" and nb["unit"] == "Pa"
    v = np.linspace(120, 240, 20) * KT
    fitted = quadratic(nb["coefficients"], v)
    assert np.max(np.abs(fitted - quadratic(NB, v))) < 5.0
    assert np.max(np.abs(quadratic(doc["basic"]["coefficients"], v) - quadratic(BASIC, v))) < 3.0
    assert len(doc["points"]) == 16
    for name in ("heights_by_source", "static_pressures", "position_error_noseboom"):
        assert (out / f"{name}.png").stat().st_size > 5000
        assert (out / f"{name}.svg").read_text().lstrip().startswith("<?xml")


def test_missing_channel_is_named(flyby_folder, tmp_path, capsys):
    folder, _ = flyby_folder
    bad = tmp_path / "bad.csv"
    bad.write_text("t,pst,ptot,oat\n0,1e5,1.01e5,290\n1,1e5,1.01e5,290\n")
    assert main(["static", str(folder), "--flight", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "pst_nb" in err and "bad.csv" in err and "static position error" in err


def test_photos_outside_log_are_flagged_not_fitted(flyby_folder, tmp_path, capsys):
    folder, log = flyby_folder
    from flyby.io.flightdata import read_flight_data

    fd = read_flight_data(log, max_gap_factor=None)
    short = {k: v[fd.t < 1000.0] for k, v in fd.channels.items()}
    short["flaps"] = fd.extra["flaps"][fd.t < 1000.0]
    write_flight_csv(tmp_path / "short.csv", short)
    assert main(["static", str(folder), "--flight", str(tmp_path / "short.csv"),
                 "--out", str(tmp_path / "o")]) == 0
    out = capsys.readouterr().out
    assert "outside the flight log" in out
    doc = json.loads((tmp_path / "o" / "position_error.json").read_text())
    flagged = [p for p in doc["points"] if p["status"] != "ok"]
    assert flagged and all(p["dp_noseboom"] is None for p in flagged)


def test_bad_arguments(flyby_folder, capsys):
    folder, log = flyby_folder
    assert main(["static", str(folder), "--flight", str(log), "--level", "2"]) == 2
    assert "--level must be in (0, 1)" in capsys.readouterr().err
    assert main(["static", str(folder), "--flight", str(log), "--flybys", "nope.csv"]) == 2
    assert "nope.csv" in capsys.readouterr().err

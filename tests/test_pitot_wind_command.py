"""``flowangles windbox`` on a pitot-static aircraft (issue 18): the airspeed-only mode, chosen
by itself when the wind boxes record no pda/pdb, from a CSV, a PX4 ULog and an ArduPilot
DataFlash log of the 6-DOF simulator's wind box (Eq. 11 error on pdyn: C_p0 20 Pa, C_p1 0.08;
see tests/test_pitot_wind.py), and the exit status 1 of a box cut too short to trust the scale.
"""

import json

import numpy as np
import pytest
from test_pitot_wind import C_P0, C_P1, simulated_box

from flowangles.cli import main
from flyby.io.flightdata import write_flight_csv

PROBE = ("pda", "pdb", "ptot", "pst_nb", "mach", "de", "da", "dr", "flaps")


def _toml(folder, file, window=None, extra=""):
    cut = "" if window is None else f"t_start = {window[0]}\nt_end = {window[1]}\n"
    (folder / "campaign.toml").write_text(f"""[campaign]
name = "UAV airspeed and wind"

[aircraft]
probe_position_m = [8.6, 0.0, 0.5]     # the pitot
gps_antenna_m = [1.5, 0.0, -2.0]
{extra}
[[maneuver]]
file = "{file}"
kind = "windbox"
name = "loiter"
{cut}""")
    return folder


@pytest.fixture(scope="module")
def box():
    ch, gt, wind, _ = simulated_box(21)
    return {k: v for k, v in ch.items() if k not in PROBE} | {"gps_time": gt}, wind


def _run(folder, out, *argv):
    code = main(["windbox", str(folder), "--out", str(out), "--no-figures", *argv])
    return code, json.loads((out / "windbox.json").read_text())


def test_csv_without_probe_gets_the_airspeed_mode(tmp_path, box, capsys):
    ch, wind = box
    folder = tmp_path / "camp"
    folder.mkdir()
    write_flight_csv(folder / "loiter.csv", ch)
    code, doc = _run(_toml(folder, "loiter.csv"), tmp_path / "out")
    out = capsys.readouterr().out
    assert code == 0 and doc["mode"] == "airspeed_only" and doc["status"] == "ok"
    assert "no wind-box maneuver records pda and pdb" in out and "heading coverage" in out
    p = doc["parameters"]
    assert set(p) == {"C_p0", "C_p1", "K_V", "wind_n", "wind_e"}
    assert abs(p["C_p1"]["value"] - C_P1) < 3.5 * p["C_p1"]["std"]
    assert abs(p["C_p0"]["value"] - C_P0) < 3.5 * p["C_p0"]["std"]
    assert abs(p["wind_n"]["value"] - wind[0]) < 3.5 * p["wind_n"]["std"] + 0.01
    assert doc["scale_committed"] and doc["airspeed"]["form"] == "pdyn"
    assert doc["maneuvers"][0]["name"] == "loiter"
    assert doc["observability"]["terms"]["C_p1"]["determined"]
    assert any("sideslip: not used" in n for n in doc["notes"])
    a = np.load(tmp_path / "out" / "pitot_wind_timehistories.npz")
    assert set(a.files) == {"loiter/t", "loiter/wind_n", "loiter/wind_e",
                            "loiter/residual_airspeed"}
    manifest = json.loads((tmp_path / "out" / "manifest_windbox.json").read_text())
    assert "--airspeed-only" not in manifest["argv"] and "--sideslip" in manifest["argv"]


def test_half_a_box_exits_1_not_enough_turning(tmp_path, box, capsys):
    ch, _ = box
    folder = tmp_path / "half"
    folder.mkdir()
    write_flight_csv(folder / "loiter.csv", ch)
    t0 = ch["t"][0]
    code, doc = _run(_toml(folder, "loiter.csv", (t0, t0 + 160.0)), tmp_path / "out",
                     "--sideslip", "zero")
    out = capsys.readouterr().out
    assert code == 1 and doc["status"] == "not enough turning" and not doc["success"]
    assert not doc["scale_committed"] and "sideslip_offset_deg" in doc["parameters"]
    assert "not successful: not enough turning" in out and "heading coverage" in doc["message"]


@pytest.mark.parametrize("fmt", ["ulg", "bin"])
def test_from_an_autopilot_log(tmp_path, box, fmt):
    """The same box as a .ulg (differential_pressure, vehicle_air_data, sensor_gps) and a
    .bin (ARSP, BARO, GPS) by the tests' writers: C_p1 and the wind as from the CSV."""
    import test_dataflash
    import test_ulog

    ch, wind = box
    folder = tmp_path / fmt
    folder.mkdir()
    (test_ulog if fmt == "ulg" else test_dataflash).write_log(folder / f"flight.{fmt}", ch)
    code, doc = _run(_toml(folder, f"flight.{fmt}"), tmp_path / "out")
    assert code == 0 and doc["mode"] == "airspeed_only" and doc["airspeed"]["form"] == "pdyn"
    p = doc["parameters"]
    assert abs(p["C_p1"]["value"] - C_P1) < 3.5 * p["C_p1"]["std"]
    assert abs(p["wind_e"]["value"] - wind[1]) < 0.05
    csv_dir = tmp_path / "csv"
    csv_dir.mkdir()
    write_flight_csv(csv_dir / "loiter.csv", ch)
    _, ref = _run(_toml(csv_dir, "loiter.csv"), tmp_path / "ref")
    r = ref["parameters"]
    # the logs hold the differential pressure at a fifth of the samples (PX4's and
    # ArduPilot's 10 Hz of a 50 Hz IMU): an estimate of other noise, within one std
    assert abs(p["C_p1"]["value"] - r["C_p1"]["value"]) < r["C_p1"]["std"]


def test_airspeed_only_asked_for_on_a_probe_campaign_and_missing_channels(tmp_path, box,
                                                                          capsys):
    ch, _ = box
    folder = tmp_path / "probe"
    folder.mkdir()
    write_flight_csv(folder / "loiter.csv", dict(ch, pda=np.zeros_like(ch["t"]),
                                                 pdb=np.zeros_like(ch["t"])))
    code, doc = _run(_toml(folder, "loiter.csv"), tmp_path / "out", "--airspeed-only",
                     "--airspeed-offset", "hold")
    assert code == 0 and doc["held"] == {"C_p0": 0.0} and "--airspeed-only" in " ".join(
        doc["notes"])
    bare = tmp_path / "bare"
    bare.mkdir()
    write_flight_csv(bare / "loiter.csv", {k: v for k, v in ch.items()
                                           if k not in ("pdyn", "vtas")})
    assert main(["windbox", str(_toml(bare, "loiter.csv")), "--out", str(tmp_path / "o2"),
                 "--no-figures"]) == 2
    err = capsys.readouterr().err
    assert "loiter.csv" in err and "'loiter'" in err and "vtas" in err


def test_figures(tmp_path, box, capsys):
    """Without --no-figures: the airspeeds against time and the residual against the heading
    flown, one PNG per maneuver."""
    ch, _ = box
    folder = tmp_path / "fig"
    folder.mkdir()
    write_flight_csv(folder / "loiter.csv", ch)
    assert main(["windbox", str(_toml(folder, "loiter.csv")), "--out", str(tmp_path / "o")]) \
        == 0
    png = tmp_path / "o" / "windbox_airspeed_loiter.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and "wrote 1 figures" in \
        capsys.readouterr().out
    manifest = json.loads((tmp_path / "o" / "manifest_windbox.json").read_text())
    assert "windbox_airspeed_loiter.png" in json.dumps(manifest)


def test_probe_campaigns_found_without_reading_their_files(tmp_path, box):
    """A wind box whose header (or channel map) names pda and pdb goes to the Kalman filter
    without the file being read for the choice; one without them is read to be sure."""
    from flowangles.campaign import read_campaign
    from flowangles.windbox.pitot_wind_io import airspeed_only

    ch, _ = box
    folder = tmp_path / "hdr"
    folder.mkdir()
    (folder / "loiter.csv").write_text("# a recorder's comment\nt;pda;pdb;vtas\n1;2;3;4\n")
    camp = read_campaign(_toml(folder, "loiter.csv"))
    assert not airspeed_only(camp)          # the file (one row, unreadable) was never read
    write_flight_csv(folder / "loiter.csv", ch)
    assert airspeed_only(read_campaign(folder))
    _toml(folder, "loiter.csv", extra='[channels]\npda = "pdyn"\npdb = "pst"\n')
    assert not airspeed_only(read_campaign(folder))

"""The report of a pitot-static aircraft's campaign (issue 18): the airspeed-only wind box.

`flowangles report CAMPAIGN --out DIR` on a UAV campaign of wind boxes only runs the
airspeed-only mode of `flowangles windbox` (no calibrate, no diagnose: they do not apply) and
reports the airspeed scale and offset and the wind with the verdict on the turning; a box cut
too short to trust the scale is flagged on the summary page. The wind box is the 6-DOF
simulator's (tests/test_pitot_wind.py: Eq. 11 error C_p0 20 Pa, C_p1 0.08).
"""

import re

import pytest
from test_pitot_wind import simulated_box
from test_pitot_wind_command import PROBE, _toml

from flowangles.cli import main
from flowangles.report import read_report_inputs
from flyby.io.flightdata import write_flight_csv


@pytest.fixture(scope="module")
def box():
    ch, gt, wind, _ = simulated_box(21)
    return {k: v for k, v in ch.items() if k not in PROBE} | {"gps_time": gt}


def _text(path):
    h = re.sub(r"data:[^\"]+", "", path.read_text(encoding="utf-8"))
    return [s.strip() for s in re.sub(r"<[^>]+>", "\n", h).split("\n") if s.strip()]


def _campaign(tmp_path, box, window=None):
    folder = tmp_path / "camp"
    folder.mkdir()
    write_flight_csv(folder / "loiter.csv", box)
    return _toml(folder, "loiter.csv", window)


def test_the_report_of_a_uav_campaign(tmp_path, box, capsys):
    camp = _campaign(tmp_path, box)
    out = tmp_path / "out"
    assert main(["report", str(camp), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "step calibrate" not in printed and "step diagnose" not in printed
    assert not (out / "estimates.json").exists() and (out / "windbox.json").is_file()
    lines = _text(out / "report.html")
    assert "Airspeed and wind (pitot-static system, GPS)" in lines
    i = lines.index("The answers")
    answers = lines[i:i + 40]
    assert "C_p1" in answers and "windbox (airspeed only)" in answers
    assert "the scale is determined: use it" in answers
    assert any(s.startswith("From GPS velocity and the recorded airspeed: C_p1 =") for s in lines)
    assert "Observability of each term" in lines
    inp = read_report_inputs(camp, out)
    assert inp.results["windbox"].airspeed_only and inp.results["windbox"].scale_committed
    # flow angles and the diagnosis do not apply to a campaign of wind boxes only
    k = lines.index("Flow angles (output error method)")
    assert lines[k + 1] == "not applicable"


def test_not_enough_turning_is_flagged_on_the_summary_page(tmp_path, box, capsys):
    t0 = float(box["t"][0])
    camp = _campaign(tmp_path, box, window=(t0, t0 + 90.0))          # a quarter of the box
    out = tmp_path / "out"
    assert main(["report", str(camp), "--out", str(out)]) == 0     # the report is written
    assert "step windbox failed (exit status 1)" in capsys.readouterr().out
    lines = _text(out / "report.html")
    flags = lines[lines.index("Flags raised"):]
    assert any("airspeed only: not enough turning: the scale is NOT to be used" in s
               for s in flags[:20])


def test_options_of_the_probe_are_said_to_be_unused(tmp_path, box, capsys):
    camp = _campaign(tmp_path, box)
    out = tmp_path / "out"
    assert main(["windbox", str(camp), "--out", str(out), "--no-figures", "--delays",
                 "fixed", "--paper-form"]) == 0
    said = capsys.readouterr().out
    assert "note: --delays, --paper-form: not used by the airspeed-only mode" in said
    assert main(["windbox", str(camp), "--out", str(tmp_path / "o2"), "--no-figures"]) == 0
    assert "not used by the airspeed-only mode" not in capsys.readouterr().out

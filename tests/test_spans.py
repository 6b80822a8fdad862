"""Maneuver spans proposed from a long log (issue 18): a log of the 6-DOF simulator flown on
one clock, with known spans: a dynamic maneuver (elevator 3-2-1-1 at 4 s, rudder doublet at
26 s, aileron doublet at 40 s), a level acceleration run (110 s) and a wind box (414 s, four
90-deg turns), all at 8000 ft and 200 KIAS, heading north, wind 8 m/s from 240 deg, 20 Hz,
GPS 5 Hz; and the whole chain of a UAV user: a .ulg of it, the spans proposed, pasted into
campaign.toml, ``flowangles windbox`` in its airspeed-only mode."""

import tomllib

import numpy as np
import pytest

from flowangles.cli import main
from flowangles.spans import SpanOptions, propose_spans, spans_toml
from flyby.io.flightdata import write_flight_csv

T_DYN, T_ACC, T_WBX, T_END = 1000.0, 1055.05, 1165.1, 1579.1


@pytest.fixture(scope="module")
def log():
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.config import ManeuverSpec

    cfg = sim.SimulationConfig(seed=3, rate_hz=20.0, windbox_rate_hz=20.0, gps_all=True)
    wind = {"wind_speed": 8.0, "wind_from_deg": 240.0}
    specs = [ManeuverSpec("dyn", "dynamic", 8000.0, 200.0, duration=55.0, start_time=T_DYN,
                          **wind),
             ManeuverSpec("acc", "accel", 8000.0, 200.0, duration=110.0, start_time=T_ACC,
                          params={"dv": 15.0}, **wind),
             ManeuverSpec("wbx", "windbox", 8000.0, 200.0, duration=414.0, start_time=T_WBX,
                          params={"turn_rate": 2.5, "dv": 15.0, "beta_deg": 6.0,
                                  "leg_s": 40.0}, **wind)]
    chs = [m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)]
    keys = set.intersection(*(set(c) for c in chs))
    return {k: np.concatenate([c[k] for c in chs]) for k in keys}


def _overlap(s, a, b):
    return max(0.0, min(s.t_end, b) - max(s.t_start, a)) / (b - a)


def test_known_spans_are_found(log):
    spans = propose_spans(log)
    dyn = [s for s in spans if s.kind == "dynamic"]
    assert [(s.what, s.detail.split(" on ")[1][:2]) for s in dyn] == [
        ("multistep", "de"), ("doublet", "dr"), ("doublet", "da")]
    for s, t_in in zip(dyn, (4.0, 26.0, 40.0), strict=True):   # input start inside its span
        assert s.t_start < T_DYN + t_in < s.t_start + 3.0 and s.t_end <= T_ACC + 1.0
    box, = [s for s in spans if s.what == "windbox"]
    assert _overlap(box, T_WBX, T_END) > 0.95 and box.t_start > T_ACC + 100.0
    assert "4 turns" in box.detail
    turns = [s for s in spans if s.what == "turn"]
    assert len(turns) == 4 and all(T_WBX < s.t_start < s.t_end < T_END for s in turns)
    assert all(70 < float(s.detail.split()[2]) < 95 for s in turns)       # "+78 deg" ...
    acc = [s for s in spans if s.what == "straight" and _overlap(s, T_ACC, T_WBX) > 0.9]
    assert len(acc) == 1 and "airspeed varies by" in acc[0].detail
    assert not [s for s in spans if s.what == "loiter"]


def test_no_inputs_no_turns_on_a_straight_steady_leg(log):
    """The acceleration run alone: one straight leg, no pulse (the speed and trim change
    slowly), no turn."""
    sel = (log["t"] >= T_ACC + 2) & (log["t"] <= T_WBX - 2)
    spans = propose_spans({k: v[sel] for k, v in log.items()})
    assert [s.what for s in spans] == ["straight"]


def test_rates_stand_in_for_missing_controls(log):
    dyn = {k: v[log["t"] < T_ACC] for k, v in log.items() if k not in ("de", "da", "dr")}
    spans = [s for s in propose_spans(dyn, SpanOptions(floor_deg=1.0, edge_rate_deg_s=5.0))
             if s.kind == "dynamic"]
    assert spans and all("deg/s" in s.detail for s in spans)
    assert any(s.t_start < T_DYN + 4.0 < s.t_end for s in spans)


def test_loiter_from_the_gps_track_without_heading():
    """A circle flown twice (no psi: the GPS track): one loiter of about 720 deg."""
    t = np.arange(0.0, 300.0, 0.2)
    rate = np.radians(3.0) * np.clip((t - 50.0) / 5.0, 0, 1) * np.clip((290.0 - t) / 5.0, 0, 1)
    trk = np.cumsum(rate) * 0.2
    ch = {"t": t, "gps_vn": 30 * np.cos(trk) + 4.0, "gps_ve": 30 * np.sin(trk)}
    spans = propose_spans(ch)
    loiter, = [s for s in spans if s.what == "loiter"]
    assert 45 < loiter.t_start < 60 and 280 < loiter.t_end < 295
    assert abs(float(loiter.detail.split()[2]) - 705) < 40 and loiter.kind == "windbox"


def test_command_prints_entries_a_campaign_reads(tmp_path, log, capsys):
    from flowangles.campaign import read_campaign

    write_flight_csv(tmp_path / "long.csv", log)
    assert main(["spans", str(tmp_path / "long.csv"), "--what", "windbox,doublet"]) == 0
    text = capsys.readouterr().out
    man = tomllib.loads(text)["maneuver"]
    assert [m["name"] for m in man] == ["doublet_01", "doublet_02", "windbox_01"]
    (tmp_path / "campaign.toml").write_text(
        '[campaign]\nname = "spans"\n[aircraft]\nprobe_position_m = [8.6, 0, 0.5]\n'
        + spans_toml([s for s in propose_spans(log) if s.what == "windbox"], "long.csv"))
    camp = read_campaign(tmp_path)
    fd = camp.load("windbox_01", allow_nan=("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve",
                                             "gps_vd"))
    assert fd.t[0] > T_ACC + 100 and fd.t[-1] == pytest.approx(T_END, abs=0.1)
    assert main(["spans", str(tmp_path / "long.csv"), "--out", str(tmp_path / "s.toml")]) == 0
    assert "wrote" in capsys.readouterr().out and (tmp_path / "s.toml").is_file()


def test_bad_input_is_named(tmp_path, capsys):
    with pytest.raises(ValueError, match="neither 'psi' nor 'gps_vn'"):
        propose_spans({"t": np.arange(30.0)})
    with pytest.raises(ValueError, match="'t' is missing"):
        propose_spans({"psi": np.zeros(30)})
    with pytest.raises(ValueError, match="5 samples"):
        propose_spans({"t": np.arange(5.0), "psi": np.zeros(5)})
    assert main(["spans", str(tmp_path / "none.csv")]) == 2
    assert "none.csv" in capsys.readouterr().err
    with pytest.raises(SystemExit, match="2"):
        main(["spans", str(tmp_path / "none.csv"), "--what", "circle"])
    assert "expected some of turn" in capsys.readouterr().err


def test_from_a_ulog_to_the_airspeed_and_wind(tmp_path, log, capsys):
    """The long log as a PX4 ULog (tests/test_ulog.py's writer: no control surfaces, so the
    inputs come from the rates): the wind box proposed, pasted into campaign.toml, and the
    airspeed-only wind box run on it: the scale committed, the wind within 0.1 m/s, C_p1 the
    simulator's noseboom position error linearized over the box (as tests/test_windbox.py)."""
    import json

    import test_ulog

    from flowangles.simulation.sensors import SensorEffects, position_error
    from flyby.physics.airdata import cas_from_impact_pressure

    test_ulog.write_log(tmp_path / "flight.ulg", log)
    assert main(["spans", str(tmp_path / "flight.ulg"), "--what", "windbox"]) == 0
    entries = capsys.readouterr().out
    man, = tomllib.loads(entries)["maneuver"]
    assert man["kind"] == "windbox" and man["file"].endswith("flight.ulg")
    (tmp_path / "campaign.toml").write_text(
        '[campaign]\nname = "UAV"\n[aircraft]\nprobe_position_m = [8.6, 0.0, 0.5]\n'
        'gps_antenna_m = [1.5, 0.0, -2.0]\n' + entries.replace(man["file"], "flight.ulg"))
    code = main(["windbox", str(tmp_path), "--out", str(tmp_path / "out"), "--no-figures"])
    doc = json.loads((tmp_path / "out" / "windbox.json").read_text())
    assert code == 0 and doc["mode"] == "airspeed_only" and doc["scale_committed"]
    p = doc["parameters"]
    w = 8.0 * np.array([-np.cos(np.radians(240.0)), -np.sin(np.radians(240.0))])
    assert abs(p["wind_n"]["value"] - w[0]) < 0.1 and abs(p["wind_e"]["value"] - w[1]) < 0.1
    box = (log["t"] >= man["t_start"]) & (log["t"] <= man["t_end"])
    pm = log["pdyn"][box]
    c1, _ = np.polyfit(pm, pm + position_error(SensorEffects().dp_noseboom,
                                               cas_from_impact_pressure(pm)), 1)
    assert abs(p["C_p1"]["value"] - (c1 - 1)) < 4 * p["C_p1"]["std"] + 0.002

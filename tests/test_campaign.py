"""campaign.toml: reading, validation, loading maneuvers with merged channel maps, writing."""

import math

import numpy as np
import pytest

from flowangles.campaign import (
    MANEUVER_KINDS,
    PARAMETER_NAMES,
    Campaign,
    check_parameter_name,
    parameter_unit,
    read_campaign,
    write_campaign,
    write_campaign_toml,
)
from flyby.io.flightdata import ChannelMap, write_flight_csv
from flyby.io.tomlfile import MissingFileError

TOML = """\
[campaign]
name = "Five-hole probe calibration, flight 2"

[aircraft]
probe_position_m = [8.6, 0.0, 0.5]
gps_antenna_m = [1.5, 0.0, -2.0]

[probe]
k_alpha_per_deg = 0.079
k_beta_per_deg = 0.079

[atmosphere]
qnh_hpa = 1012.0
t0_degc = 18.0

[channels]
pda = { column = "PDA_ALPHA", unit = "hPa" }
theta = { column = "THETA", unit = "deg" }

[model]
estimate = ["K_alpha", "K_beta", "bias_pda", "tau_psi", "K_alpha_mach1"]

[[maneuver]]
file = "dyn_01.csv"
kind = "dynamic"

[[maneuver]]
file = "data/wb.csv"
kind = "windbox"
name = "box"
t_start = 0.5
t_end = 1.5
channels = { theta = { column = "THETA2", unit = "rad" } }
"""


def make_campaign(tmp_path, text=TOML):
    t = np.arange(0, 2.0001, 0.1)
    write_flight_csv(tmp_path / "dyn_01.csv", {"t": t, "PDA_ALPHA": np.full(t.size, 1.5),
                                               "THETA": np.full(t.size, 3.0)})
    write_flight_csv(tmp_path / "data" / "wb.csv", {"t": t, "PDA_ALPHA": np.full(t.size, 2.0),
                                                    "THETA2": np.full(t.size, 0.05)})
    (tmp_path / "campaign.toml").write_text(text)
    return tmp_path


def test_read_campaign(tmp_path):
    c = read_campaign(make_campaign(tmp_path))
    assert c.name == "Five-hole probe calibration, flight 2"
    assert c.folder == tmp_path and c.path == tmp_path / "campaign.toml"
    np.testing.assert_array_equal(c.aircraft.probe_position_m, [8.6, 0.0, 0.5])
    np.testing.assert_array_equal(c.aircraft.imu_position_m, np.zeros(3))     # default
    np.testing.assert_array_equal(c.aircraft.gps_antenna_m, [1.5, 0.0, -2.0])
    assert c.probe.k_alpha_per_deg == 0.079 and c.atmosphere.qnh_hpa == 1012.0
    assert c.estimate == ("K_alpha", "K_beta", "bias_pda", "tau_psi", "K_alpha_mach1")
    dyn, box = c.maneuvers
    assert (dyn.name, dyn.kind, dyn.file) == ("dyn_01", "dynamic", tmp_path / "dyn_01.csv")
    assert (box.name, box.file) == ("box", tmp_path / "data" / "wb.csv")
    assert c.maneuvers_of("windbox") == (box,) and c.maneuvers_of("sideslip") == ()
    assert read_campaign(tmp_path / "campaign.toml").maneuvers == c.maneuvers


def test_load_merges_channel_maps_and_cuts_window(tmp_path):
    c = read_campaign(make_campaign(tmp_path))
    dyn = c.load("dyn_01")
    np.testing.assert_allclose(dyn["pda"], 150.0)                       # hPa -> Pa
    np.testing.assert_allclose(dyn["theta"], math.radians(3.0))         # deg -> rad
    box = c.load(c.maneuver("box"))
    np.testing.assert_allclose(box["pda"], 200.0)                       # campaign's map
    np.testing.assert_allclose(box["theta"], 0.05)                      # maneuver's own map
    assert box.t[0] == pytest.approx(0.5) and box.t[-1] == pytest.approx(1.5)
    assert box.n == 11
    assert c.channel_map("box")["theta"].column == "THETA2"
    with pytest.raises(ValueError, match=r"campaign.toml: no maneuver 'bx'; did you mean "
                                         r"'box'\? \(maneuvers: dyn_01, box\)"):
        c.load("bx")


def test_defaults_without_optional_tables(tmp_path):
    text = ('[aircraft]\nprobe_position_m = [8, 0, 0]\n'
            '[[maneuver]]\nfile = "dyn_01.csv"\nkind = "sideslip"\n')
    make_campaign(tmp_path, text)
    c = read_campaign(tmp_path)
    assert c.name == tmp_path.name and c.atmosphere is None and c.estimate is None
    assert c.probe.k_alpha_per_deg is None and c.aircraft.gps_antenna_m is None
    assert len(c.channels) == 0
    fd = c.load("dyn_01")
    assert "PDA_ALPHA" in fd.extra and "pda" not in fd.channels


@pytest.mark.parametrize("old, new, match", [
    ('kind = "windbox"', 'kind = "wind-box"',
     r"\[\[maneuver\]\] 2 \('data/wb.csv'\): kind = 'wind-box' is not one of dynamic, "
     r"sideslip, accel, windbox, flyby; did you mean 'windbox'\?"),
    ('name = "box"', 'nmae = "box"', r"\[\[maneuver\]\] 2 \('data/wb.csv'\): unknown key "
                                     r"'nmae'; did you mean 'name'\?"),
    ('name = "box"', 'name = "dyn_01"', r"\[\[maneuver\]\] 1 and 2 are both named 'dyn_01'"),
    ("t_end = 1.5", "t_end = 0.2", r"t_start must be before t_end, got 0.5 and 0.2"),
    ('"K_alpha", "K_beta"', '"K_alfa", "K_beta"',
     r"\[model\] estimate: unknown parameter 'K_alfa'; did you mean 'K_alpha'\?"),
    ('"tau_psi"', '"tau_wobble"', r"unknown parameter 'tau_wobble'"),
    ('"K_alpha_mach1"', '"K_alpha"', r"\[model\] estimate names K_alpha twice"),
    ('estimate = ["K_alpha", "K_beta", "bias_pda", "tau_psi", "K_alpha_mach1"]', "estimate = []",
     r"\[model\]: estimate must be a list of str items \(not empty\)"),
    ("[model]", "[model]\nfix = []", r"\[model\]: unknown key 'fix'"),
    ("k_alpha_per_deg = 0.079", "k_alpha_per_deg = -0.079",
     r"\[probe\]: k_alpha_per_deg must be a sensitivity in 1/deg .*, got -0.079"),
    ("qnh_hpa = 1012.0", "qnh_hpa = 29.92", r"qnh_hpa must be a pressure in hPa"),
    ("probe_position_m = [8.6, 0.0, 0.5]", "probe_position_m = 8.6",
     r"\[aircraft\]: probe_position_m must be \[x, y, z\] \(3 numbers\), got 8.6"),
    ("probe_position_m = [8.6, 0.0, 0.5]", "probe_pos_m = [8.6, 0.0, 0.5]",
     r"\[aircraft\]: unknown key 'probe_pos_m'; did you mean 'probe_position_m'\?"),
    ('[aircraft]\nprobe_position_m = [8.6, 0.0, 0.5]\ngps_antenna_m = [1.5, 0.0, -2.0]\n', '',
     r"the \[aircraft\] table is required"),
    ("[channels]", "[channel]", r"top level: unknown key 'channel'; did you mean 'channels'\?"),
    ('theta = { column = "THETA", unit = "deg" }', 'theta = { column = "THETA", unit = "Pa" }',
     r"\[channels\]: theta: channel 'theta' holds an angle but its unit 'Pa'"),
    ('{ theta = { column = "THETA2", unit = "rad" } }', '{ pdb = { column = "PDA_ALPHA" } }',
     r"channels 'pda' and 'pdb' both read column 'PDA_ALPHA'"),
    ('[campaign]\nname = "Five', '[campaign]\ntitle = "Five', r"\[campaign\]: unknown key 'title'"),
])
def test_campaign_errors(tmp_path, old, new, match):
    assert old in TOML
    make_campaign(tmp_path, TOML.replace(old, new, 1))
    with pytest.raises(ValueError, match=match):
        read_campaign(tmp_path)


def test_missing_files_are_all_named(tmp_path):
    make_campaign(tmp_path, TOML.replace("dyn_01.csv", "dyn_99.csv").replace("data/wb.csv",
                                                                              "data/wb2.csv"))
    with pytest.raises(MissingFileError, match=r"campaign.toml: maneuver file\(s\) not found: "
                                               r".*dyn_99.csv, .*data/wb2.csv"):
        read_campaign(tmp_path)
    assert read_campaign(tmp_path, check_files=False).maneuvers[0].name == "dyn_99"
    with pytest.raises(MissingFileError, match=r"TOML file .*campaign.toml does not exist"):
        read_campaign(tmp_path / "nowhere")
    (tmp_path / "campaign.toml").write_text('[aircraft]\nprobe_position_m = [0, 0, 0]\n')
    with pytest.raises(ValueError, match=r"no \[\[maneuver\]\] listed"):
        read_campaign(tmp_path)
    (tmp_path / "campaign.toml").write_text('[aircraft]\nprobe_position_m = [0, 0, 0]\n'
                                            '[maneuver]\nfile = "dyn_01.csv"\n')
    with pytest.raises(ValueError, match=r"maneuver must be an array of tables written "
                                         r"\[\[maneuver\]\]"):
        read_campaign(tmp_path)


def test_parameter_names():
    assert len(PARAMETER_NAMES) == 17 and "bias_r" in PARAMETER_NAMES
    for name in ["tau_psi", "tau_pda", "K_alpha_mach1", "bias_pda_flap2", "tau_q_2"]:
        assert check_parameter_name(name) == name
    for bad in ["tau_", "K_gamma", "K_alpha_", "bias_pdc", "K_alpha-mach"]:
        with pytest.raises(ValueError, match=f"unknown parameter '{bad}'"):
            check_parameter_name(bad)
    assert parameter_unit("K_alpha_mach1") == "1/deg"
    assert parameter_unit("tau_psi") == "s" and parameter_unit("bias_q") == "rad/s"
    assert parameter_unit("bias_alpha") == "rad" and parameter_unit("f_beta") == "-"


def test_write_campaign_toml_round_trip(tmp_path):
    man = [{"file": "dyn_01.csv", "kind": "dynamic"},
           {"file": "data/wb.csv", "kind": "windbox", "name": "box", "t_start": 0.5,
            "channels": {"theta": {"column": "THETA2"}}}]
    p = write_campaign_toml(tmp_path, "sim", {"probe_position_m": np.array([8.6, 0.0, 0.5]),
                                              "imu_position_m": [0.1, 0.0, 0.0]},
                            {"k_alpha_per_deg": 0.079, "k_beta_per_deg": 0.08}, man,
                            atmosphere={"qnh_hpa": 1013.25, "t0_degc": 15.0},
                            channels=ChannelMap.from_dict({"pda": {"column": "PDA_ALPHA",
                                                               "unit": "hPa"}}),
                            model=["K_alpha", "K_beta"])
    make_campaign(tmp_path, p.read_text())
    c = read_campaign(tmp_path)
    assert c.name == "sim" and c.estimate == ("K_alpha", "K_beta")
    np.testing.assert_array_equal(c.aircraft.imu_position_m, [0.1, 0.0, 0.0])
    assert c.maneuvers[1].t_start == 0.5 and c.maneuvers[1].t_end is None
    np.testing.assert_allclose(c.load("box")["theta"], 0.05)
    np.testing.assert_allclose(c.load("dyn_01")["pda"], 150.0)
    # a Campaign written elsewhere would name files outside its folder: refused, by name
    with pytest.raises(ValueError, match=r"\[\[maneuver\]\] 1 .*dyn_01.csv' is absolute; "
                                         "files must be given relative to the folder"):
        write_campaign(tmp_path / "copy", c)
    assert not (tmp_path / "copy").exists()
    # written again into its folder it keeps the same meaning
    write_campaign(tmp_path / "again.toml", c)
    c2 = read_campaign(tmp_path / "again.toml", check_files=False)
    assert [m.file for m in c2.maneuvers] == [m.file for m in c.maneuvers]
    assert (c2.name, c2.estimate, c2.probe, c2.atmosphere) == (c.name, c.estimate, c.probe,
                                                                c.atmosphere)
    assert c2.channels.to_dict() == c.channels.to_dict()
    assert c2.maneuvers[1].channels.to_dict() == c.maneuvers[1].channels.to_dict()


def test_write_campaign_validates_before_writing(tmp_path):
    with pytest.raises(ValueError, match=r"kind = 'loop' is not one of"):
        write_campaign_toml(tmp_path, "x", {"probe_position_m": [0, 0, 0]}, None,
                            [{"file": "a.csv", "kind": "loop"}])
    assert not (tmp_path / "campaign.toml").exists()
    with pytest.raises(ValueError, match="unknown maneuver kind 'loop'"):
        Campaign("x", tmp_path, None, None, None, None, None, ()).maneuvers_of("loop")
    assert "flyby" in MANEUVER_KINDS


def test_flyby_log_may_have_gaps_between_passes(tmp_path):
    from flowangles.campaign import read_campaign, write_campaign_toml
    from flyby.io.flightdata import write_flight_csv

    t = np.concatenate([np.arange(0, 10, 0.1), np.arange(200, 210, 0.1)])
    write_flight_csv(tmp_path / "log.csv", {"t": t, "pst": np.full(t.size, 1e5)})
    write_flight_csv(tmp_path / "dyn.csv", {"t": t, "pst": np.full(t.size, 1e5)})
    write_campaign_toml(tmp_path, "gaps", {"probe_position_m": [8.6, 0, 0.5]}, {},
                        [{"file": "log.csv", "kind": "flyby"},
                         {"file": "dyn.csv", "kind": "dynamic"}])
    c = read_campaign(tmp_path)
    assert c.load("log").n == t.size
    with pytest.raises(ValueError, match="gap in t"):
        c.load("dyn")


def test_window_validates_only_its_span(tmp_path):
    """A gap, a NaN and a restarted clock outside [t_start, t_end] do not refuse the maneuver
    (the real ATTAS files carry such defects elsewhere); inside the span they do."""
    t = np.r_[np.arange(0, 10, 0.1), np.arange(12, 20, 0.1), np.arange(0, 0.5, 0.1)]
    pda = np.ones(t.size)
    pda[150] = np.nan
    write_flight_csv(tmp_path / "long.csv", {"t": t, "pda": pda})
    text = ('[aircraft]\nprobe_position_m = [8.6, 0.0, 0.5]\n[[maneuver]]\nfile = "long.csv"\n'
            'kind = "dynamic"\nt_start = 1.0\nt_end = 9.0\n')
    (tmp_path / "campaign.toml").write_text(text)
    fd = read_campaign(tmp_path).load("long")
    assert fd.t[0] == pytest.approx(1.0) and fd.t[-1] == pytest.approx(9.0)
    (tmp_path / "campaign.toml").write_text(text.replace("t_end = 9.0", "t_end = 13.0"))
    with pytest.raises(ValueError, match=r"long.csv: gap in t of 2.1 s"):
        read_campaign(tmp_path).load("long")
    (tmp_path / "campaign.toml").write_text(text.replace("t_start = 1.0", "t_start = 13.0")
                                            .replace("t_end = 9.0", "t_end = 19.0"))
    with pytest.raises(ValueError, match=r"channel 'pda' has 1 missing"):
        read_campaign(tmp_path).load("long")
    (tmp_path / "campaign.toml").write_text(text.replace("t_start = 1.0", "t_start = 0.2"))
    with pytest.raises(ValueError, match=r"the window t = \[0.2, 9\] s falls into the file "
                                         r"twice .* at line 184"):
        read_campaign(tmp_path).load("long")

"""Recorder conventions mapped, not edited (issue 19): a file without a clock column (the row
number is the time), accelerometers that record the load-factor increment n_z - 1 in g,
scale and offset of any column; each from campaign.toml to the channels in SI."""

import numpy as np
import pytest

from flowangles.campaign import read_campaign
from flyby.io.channelmap import ChannelMap
from flyby.io.flightdata import read_flight_data

G = 9.80665


def _ascii(path, rows):
    path.write_text("\n".join(" ".join(f"{v:.6f}" for v in r) for r in rows) + "\n")
    return path


def test_no_clock_and_load_factor_increment(tmp_path):
    n = 50
    dnz = 0.1 * np.sin(np.arange(n) / 5.0)
    rows = np.c_[np.full(n, 0.02), np.zeros(n), dnz, np.full(n, 1.5)]   # nx, ny, dnz, p [deg/s]
    f = _ascii(tmp_path / "rec.txt", rows)
    cmap = ChannelMap.from_dict({"t": {"rate_hz": 10}, "ax": {"column": 1, "convention":
                                 "load_factor"}, "ay": {"column": 2, "unit": "g"},
                                 "az": {"column": 3, "convention": "load_factor_increment"},
                                 "p": {"column": 4, "unit": "deg/s"}})
    fd = read_flight_data(f, cmap)
    np.testing.assert_allclose(fd.t, np.arange(n) / 10.0)
    np.testing.assert_allclose(fd["az"], -(dnz + 1.0) * G, rtol=1e-6)   # level: -g
    np.testing.assert_allclose(fd["ax"], 0.02 * G, rtol=1e-6)
    np.testing.assert_allclose(fd["p"], np.radians(1.5), rtol=1e-6)
    # the explicit form is the same
    same = ChannelMap.from_dict({"t": {"rate_hz": 10},
                                 "az": {"column": 3, "unit": "g", "scale": -1, "offset": -1}})
    np.testing.assert_allclose(read_flight_data(f, same)["az"], fd["az"])
    assert ChannelMap.from_dict(cmap.to_dict()).to_dict() == cmap.to_dict()


def test_rate_hz_of_a_maneuver_entry(tmp_path):
    _ascii(tmp_path / "rec.txt", np.c_[np.arange(30) * 0.1, np.ones(30)])
    (tmp_path / "campaign.toml").write_text(
        '[aircraft]\nprobe_position_m = [8.6, 0.0, 0.5]\n[channels]\npda = 2\n'
        '[[maneuver]]\nfile = "rec.txt"\nkind = "dynamic"\nrate_hz = 25.0\n')
    fd = read_campaign(tmp_path).load("rec")
    np.testing.assert_allclose(fd.t, np.arange(30) / 25.0)
    assert "column_1" in fd.extra     # the first column, unmapped, is kept


@pytest.mark.parametrize("entry, match", [
    ({"az": {"column": 3, "convention": "nz"}}, r"az: convention must be one of load_factor"),
    ({"p": {"column": 3, "convention": "load_factor"}}, r"is for ax, ay, az, not 'p'"),
    ({"az": {"column": 3, "convention": "load_factor", "unit": "g"}}, r"sets unit itself"),
    ({"az": {"column": 3, "scale": "x"}}, r"az: scale must be a finite number, got 'x'"),
    ({"az": {"column": 3, "scale": 0}}, r"az: scale must not be 0"),
    ({"t": {"rate_hz": 0}}, r"t: rate_hz must be a sampling rate"),
    ({"t": {"rate_hz": 10, "column": 1}}, r"rate_hz stands alone"),
    ({"h": {"rate_hz": 10}}, r"it belongs to t, not 'h'"),
])
def test_convention_errors_name_the_channel(entry, match):
    with pytest.raises(ValueError, match=match):
        ChannelMap.from_dict(entry, source="[channels]")


def test_a_probe_campaign_whose_files_hold_vanes_calibrates_the_vanes_and_says_so(tmp_path):
    """campaign.toml declares [probe] K values, the recorder wrote vane angles and no pda/pdb:
    what is recorded decides (the vanes), with a note naming the maneuver and the file."""
    from flowangles.calibration.io import load_maneuvers
    from flowangles.campaign import read_campaign
    from flowangles.simulation.config import SimulationConfig
    from flowangles.simulation.io import write_simulation
    from flowangles.simulation.sensors import SensorEffects
    from flowangles.simulation.simulator import build_campaign

    cfg = SimulationConfig(seed=5, small=True, effects=SensorEffects(vanes="replace"))
    write_simulation(tmp_path, build_campaign(cfg), photos=False)
    toml = tmp_path / "campaign" / "campaign.toml"
    if "[probe]" not in toml.read_text():
        toml.write_text(toml.read_text().replace(
            "[[maneuver]]", "[probe]\nk_alpha_per_deg = 0.079\nk_beta_per_deg = 0.079\n\n"
            "[[maneuver]]", 1))
    notes: list = []
    man, _ = load_maneuvers(read_campaign(tmp_path / "campaign"), ["dynamic"], notes)
    assert all("alpha" in ch and "pda" not in ch for ch in man.values())
    assert notes and "records the vane angles alpha, beta and no pda/pdb" in notes[0]
    assert "the [probe] K of campaign.toml is not used" in notes[0]

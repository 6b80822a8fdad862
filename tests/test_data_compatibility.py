"""Data-compatibility checks (flowangles.calibration.data_compatibility) on simulated campaigns.

Clean data of the 6-DOF simulator give no finding; each unit mistake, a splice and a stuck
channel reproduced on them give the right finding, through the checks, ``load_maneuvers``
and ``flowangles calibrate``. The thresholds were set on seeds 1, 3, 5-10 and 2003 of the
small campaign (and on the ATTAS recordings); these tests use seeds 11-16, which took no part
in setting them.
"""

from __future__ import annotations

import math
import re
import shutil

import numpy as np
import pytest

from flowangles.calibration.data_compatibility import (
    KINDS,
    CompatibilityResult,
    check_compatibility,
    euler_rates,
)
from flowangles.calibration.io import load_maneuvers
from flowangles.campaign import read_campaign
from flowangles.cli import main
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import SimulationConfig, default_campaign, simulate_maneuvers
from flyby.io.flightdata import read_flight_data, write_flight_csv

DEG = math.pi / 180
SETTINGS = {   # seed and options of the clean campaigns simulated in memory
    "seed 12": dict(seed=12),
    "seed 13, moderate turbulence": dict(seed=13, turbulence="moderate"),
    "seed 14, severe turbulence, vanes": dict(seed=14, turbulence="severe",
                                               effects=SensorEffects(vanes="replace")),
    "seed 15, wind 10 m/s from 270, GPS": dict(seed=15, maneuver_wind=(10.0, 270.0),
                                               gps_all=True),
    "seed 16, no noise": dict(seed=16, effects=SensorEffects(noise=False)),
}


def _simulated(**options) -> dict[str, dict[str, np.ndarray]]:
    cfg = SimulationConfig(small=True, **options)
    specs = [s for s in default_campaign(cfg) if s.kind != "flyby"]
    return {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, cfg)}


@pytest.fixture(scope="module")
def simulated():
    """The clean campaigns of SETTINGS, in memory."""
    return {name: _simulated(**opts) for name, opts in SETTINGS.items()}


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """``flowangles simulate --small --no-photos --seed 11`` written and read back."""
    out = tmp_path_factory.mktemp("sim")
    assert main(["simulate", "--out", str(out), "--small", "--no-photos", "--seed", "11",
                 "--quiet"]) == 0
    return read_campaign(out / "campaign")


@pytest.fixture(scope="module")
def dyn(written):
    """The first dynamic maneuver read back: its channels [SI] and the file's lines."""
    fd = written.load(written.maneuver("dyn_01"))
    return {k: np.array(v) for k, v in fd.channels.items()}, fd.lines


def _check(ch, **kw) -> CompatibilityResult:
    return check_compatibility(ch, source="dyn_01.csv", imu_position_m=(0.3, 0.0, 0.1), **kw)


def _decimated(ch, k):
    return {c: v[::k] for c, v in ch.items()}


# ------------------------------------------------------------------ no false alarm

@pytest.mark.parametrize("setting", list(SETTINGS))
def test_clean_simulated_maneuvers_give_no_finding_at_50_25_and_10_hz(simulated, setting):
    for name, ch in simulated[setting].items():
        for k in (1, 2, 5):
            res = _check(_decimated(ch, k))
            assert res.findings == (), (name, k, [f.message for f in res.findings])
            assert res.ok and res.errors == () and res.stuck == ()


def test_clean_maneuvers_interpolated_to_100_hz_give_no_finding(simulated):
    for name, ch in simulated["seed 13, moderate turbulence"].items():
        t = np.arange(ch["t"][0], ch["t"][-1], 0.01)
        res = _check({c: np.interp(t, ch["t"], v) for c, v in ch.items()})
        assert res.findings == (), (name, [f.message for f in res.findings])


def test_clean_campaign_read_back_gives_no_finding(written):
    """Every file of the written campaign, the flyby log with its gaps between passes and
    the 20 Hz wind box with GPS included; and a record of 5 s."""
    for m in written.maneuvers:
        fd = written.load(m)
        res = check_compatibility(fd.channels, source=str(m.file), rows=fd.lines,
                                  imu_position_m=written.aircraft.imu_position_m)
        assert res.findings == (), [f.message for f in res.findings]
        assert set(res.checks) >= {"stuck", "Euler rates", "airspeed", "altitude", "jumps"}
    fd = written.load(written.maneuver("dyn_02"))
    short = fd.select(fd.t[0] + 5.0, fd.t[0] + 10.0)
    assert _check(short.channels).findings == ()


def test_load_maneuvers_of_a_clean_campaign_has_no_note(written):
    notes = []
    man, kinds = load_maneuvers(written, ["dynamic", "sideslip", "accel"], notes=notes)
    assert set(man) == {"dyn_01", "dyn_02", "ssl_01", "acc_01"} and notes == []
    assert load_maneuvers(written, ["dynamic"])[0].keys() == {"dyn_01", "dyn_02"}


def test_heading_through_180_deg_is_no_jump(dyn):
    ch, _ = dyn
    ch = dict(ch)
    psi = ch["psi"] - np.median(ch["psi"]) + math.pi
    assert psi.min() < math.pi < psi.max()
    ch["psi"] = (psi + math.pi) % (2 * math.pi) - math.pi   # wraps from +180 to -180 deg
    assert np.abs(np.diff(ch["psi"])).max() > 6.0
    assert _check(ch).findings == ()


# ------------------------------------------------------------------ unit mistakes

def _one(res, kind, channels):
    found = [f for f in res.findings if f.kind == kind]
    assert len(found) == 1, [f.message for f in res.findings]
    assert set(found[0].channels) == set(channels), found[0].message
    assert found[0].message.startswith("dyn_01.csv: ")
    return found[0]


def test_rates_in_deg_per_s_read_as_rad_per_s(dyn):
    ch, _ = dyn
    res = _check({**ch, **{c: ch[c] / DEG for c in "pqr"}})
    f = _one(res, "unit", "pqr")
    assert f.factor == pytest.approx(1 / DEG)
    assert 'deg/s read as rad/s' in f.message and 'unit = "deg/s"' in f.message
    assert res.errors == (f,)


def test_angles_in_deg_read_as_rad(simulated):
    ch = simulated["seed 12"]["dyn_01"]
    res = _check({**ch, **{c: ch[c] / DEG for c in ("phi", "theta", "psi")}})
    f = _one(res, "unit", ("phi", "theta", "psi"))
    assert "degrees read as radians" in f.message and 'unit = "deg"' in f.message
    only_theta = _check({**ch, "theta": ch["theta"] / DEG})
    assert _one(only_theta, "unit", ("theta",)).factor == pytest.approx(1 / DEG)


def test_angles_in_radians_declared_as_degrees(dyn):
    ch, _ = dyn
    res = _check({**ch, **{c: ch[c] * DEG for c in ("phi", "theta", "psi")}})
    f = _one(res, "unit", ("phi", "theta", "psi"))
    assert f.factor == pytest.approx(DEG) and 'unit = "rad"' in f.message


def test_h_in_ft_read_as_m(dyn, simulated):
    for ch in (dyn[0], simulated["seed 13, moderate turbulence"]["dyn_02"]):
        f = _one(_check({**ch, "h": ch["h"] / 0.3048}), "unit", ("h",))
        assert f.factor == pytest.approx(1 / 0.3048)
        assert "ft read as m" in f.message and 'unit = "ft"' in f.message


def test_accelerations_in_g_read_as_m_per_s2(dyn):
    ch, _ = dyn
    res = _check({**ch, **{c: ch[c] / 9.80665 for c in ("ax", "ay", "az")}})
    f = [f for f in res.findings if f.kind == "unit"]
    assert len(f) == 1 and f[0].channels[0] == "az" and f[0].factor == pytest.approx(
        1 / 9.80665)
    assert "g read as m/s^2" in f[0].message and 'unit = "g"' in f[0].message
    assert re.search(r"averages 0\.1\d* g instead of about 1 g", f[0].message)


def test_vtas_in_kt_read_as_m_per_s(dyn, simulated):
    for ch in (dyn[0], simulated["seed 14, severe turbulence, vanes"]["ssl_01"]):
        f = _one(_check({**ch, "vtas": ch["vtas"] / 0.514444}), "unit", ("vtas",))
        assert f.factor == pytest.approx(1.943844, rel=1e-5)
        assert "kt read as m/s" in f.message and 'unit = "kt"' in f.message


def test_pdyn_in_hpa_read_as_pa(dyn):
    ch, _ = dyn
    f = _one(_check({**ch, "pdyn": ch["pdyn"] / 100.0}), "unit", ("pdyn",))
    assert f.factor == pytest.approx(0.01) and 'unit = "hPa"' in f.message


# ------------------------------------------------------------------ jumps, stuck

def _spliced(first, second, at):
    """Two records glued at sample `at` of the first, time re-stamped at the same rate."""
    out = {c: np.concatenate([first[c][:at], second[c][at:]]) for c in first if c in second}
    out["t"] = first["t"][0] + np.arange(out["t"].size) * np.median(np.diff(first["t"]))
    return out


def test_spliced_record_is_refused_at_its_row(tmp_path, written):
    a = written.load(written.maneuver("dyn_01")).channels
    b = written.load(written.maneuver("dyn_02")).channels
    write_flight_csv(tmp_path / "glued.csv", _spliced(a, b, 600))
    fd = read_flight_data(tmp_path / "glued.csv")   # the validation of the reader passes
    res = check_compatibility(fd.channels, source="glued.csv", rows=fd.lines)
    f = _one_jump(res)
    assert f.sample == 600 and f.time == pytest.approx(fd.t[600])
    # header on line 1: sample 599 is on line 601, sample 600 on line 602
    assert "between row 601 and row 602" in f.message and "glued" in f.message
    assert "h" in f.channels and len(f.channels) >= 2


def _one_jump(res):
    jumps = [f for f in res.findings if f.kind == "jump"]
    assert len(jumps) == 1, [f.message for f in res.findings]
    return jumps[0]


def test_part_of_a_maneuver_cut_out_is_a_jump(simulated):
    ch = simulated["seed 13, moderate turbulence"]["dyn_01"]
    for k in (1, 5):
        c = _decimated(ch, k)
        n = c["t"].size
        f = _one_jump(_check(_spliced(c, {k2: v[n // 6:] for k2, v in c.items()}, n // 3)))
        assert f.sample == n // 3


def test_heading_step_of_60_deg_per_sample_is_a_jump(dyn):
    ch, _ = dyn
    psi = ch["psi"].copy()
    psi[700:] += np.pi                      # a heading flip of 180 deg over 3 samples
    psi[700:703] -= np.array([2, 1, 0]) * np.pi / 3
    f = _one_jump(_check({**ch, "psi": psi}))
    assert f.channels == ("psi",) and f.sample == 700
    assert "between sample 700 and sample 703 (t = 36013.98 to 36014.04 s, 3 samples)" in \
        f.message and re.search("psi by -?180 deg", f.message)


def test_many_jumps_are_counted_after_the_first_three(dyn):
    ch, _ = dyn
    theta = ch["theta"].copy()
    for i in range(200, 1400, 200):         # six steps of 2 deg
        theta[i:] += 2 * DEG
    jumps = [f for f in _check({**ch, "theta": theta}).findings if f.kind == "jump"]
    assert [f.sample for f in jumps[:3]] == [200, 400, 600]
    assert len(jumps) == 4 and jumps[3].sample == 800 and jumps[3].channels == ("theta",)
    assert "3 more jumps of theta, the first between sample 800 and sample 801" in \
        jumps[3].message


def test_specific_force_off_by_no_unit_is_inconsistent_not_an_error(dyn):
    ch, _ = dyn
    res = _check({**ch, **{c: ch[c] / 2.2 for c in ("ax", "ay", "az")}})
    f = _one(res, "inconsistent", ("ax", "ay", "az"))
    assert f.factor == pytest.approx(1 / 2.2, rel=0.05) and "no unit explains it" in f.message
    assert res.errors == ()


def test_a_spike_is_no_jump(dyn):
    ch, _ = dyn
    v = ch["vtas"].copy()
    v[500] += 3.0                           # one sample off, as the ATTAS stall records
    assert _check({**ch, "vtas": v}).findings == ()


def test_stuck_radio_altimeter_is_left_out_not_an_error(dyn):
    ch, _ = dyn
    assert np.ptp(ch["h"]) > 20.0                    # the maneuver climbs and descends
    res = _check({**ch, "h_rad": np.full(ch["t"].size, 2517.2)})
    f = _one(res, "stuck", ("h_rad",))
    assert res.errors == () and res.stuck == ("h_rad",)
    assert "holds 2517.2 over 100 %" in f.message and "while h moves by" in f.message
    assert "left out" in f.message


def test_a_quiet_constant_channel_is_not_stuck(dyn):
    """Constant where nothing it depends on moves: a level, steady record is no finding."""
    ch, _ = dyn
    t = ch["t"]
    level = {"t": t, "h": np.full(t.size, 2500.0), "h_rad": np.full(t.size, 2417.0),
             "vtas": np.full(t.size, 120.0), "mach": np.full(t.size, 0.36)}
    assert _check(level).findings == ()


# ------------------------------------------------------------------ through the loader and CLI

def _campaign_copy(written, tmp_path, change):
    """The written campaign, copied with the dynamic files changed by `change`."""
    folder = tmp_path / "campaign"
    shutil.copytree(written.folder, folder)
    for m in written.maneuvers_of("dynamic"):
        ch = dict(written.load(m).channels)
        write_flight_csv(folder / m.file.name, change(ch), precision=12)
    return read_campaign(folder)


def test_load_maneuvers_refuses_a_unit_mistake_naming_the_file(written, tmp_path):
    camp = _campaign_copy(written, tmp_path, lambda c: {**c, "h": c["h"] / 0.3048})
    with pytest.raises(ValueError, match=r"dyn_01\.csv: h looks like ft read as m .*"
                                         r'unit = "ft"'):
        load_maneuvers(camp, ["dynamic"])


def test_load_maneuvers_leaves_a_stuck_channel_out_with_a_note(written, tmp_path):
    camp = _campaign_copy(written, tmp_path,
                          lambda c: {**c, "h_rad": np.full(c["t"].size, 2517.2)})
    notes = []
    man, _ = load_maneuvers(camp, ["dynamic"], notes=notes)
    assert all("h_rad" not in ch and "h" in ch for ch in man.values())
    assert len(notes) == 2 and "maneuver 'dyn_01'" in notes[0]
    assert "h_rad holds 2517.2" in notes[0] and "left out" in notes[0]
    assert load_maneuvers(camp, ["dynamic"])[0].keys() == man.keys()   # notes optional


def test_load_maneuvers_refuses_a_stuck_input(written, tmp_path):
    camp = _campaign_copy(written, tmp_path, lambda c: {**c, "az": np.full(c["t"].size, -9.7)})
    with pytest.raises(ValueError, match=r"az holds -9\.7 .* the analysis 'flow-angle "
                                         r"calibration' needs it"):
        load_maneuvers(camp, ["dynamic"])


def test_reader_refuses_heading_in_degrees_read_as_radians(written, tmp_path):
    camp = _campaign_copy(written, tmp_path, lambda c: {**c, "psi": c["psi"] / DEG})
    with pytest.raises(ValueError, match=r"channel 'psi' = .* exceeds 2 pi .* map it with "
                                         r'unit = "deg"'):
        load_maneuvers(camp, ["dynamic"])


def test_calibrate_exits_2_naming_the_file_and_the_rates(written, tmp_path, capsys):
    camp = _campaign_copy(written, tmp_path, lambda c: {**c, **{k: c[k] / DEG for k in "pqr"}})
    rc = main(["calibrate", str(camp.folder), "--out", str(tmp_path / "out"), "--quiet",
               "--no-figures", "--kinds", "dynamic"])
    err = capsys.readouterr().err
    assert rc == 2
    assert "flowangles calibrate: error: file " in err and "dyn_01.csv: p, q, r look like " \
        "deg/s read as rad/s" in err and 'unit = "deg/s"' in err
    assert not (tmp_path / "out" / "estimates.json").exists()


# ------------------------------------------------------------------ API

def test_result_and_findings_api(dyn):
    ch, lines = dyn
    res = _check({**ch, "vtas": ch["vtas"] / 0.514444}, rows=lines)
    assert isinstance(res, CompatibilityResult) and not res.ok and res.source == "dyn_01.csv"
    f = res.findings[0]
    assert f.kind in KINDS and res.message == f.message
    assert f.to_dict() == {"kind": "unit", "channels": ["vtas"], "message": f.message,
                           "factor": f.factor, "sample": None, "time": None}
    with pytest.raises(AttributeError):
        f.kind = "jump"


def test_euler_rates_match_finite_differences_of_a_rotation():
    t = np.linspace(0.0, 2.0, 2001)
    phi, theta, psi = 0.3 * np.sin(t), 0.2 * np.cos(2 * t), 0.5 * t
    # body rates from the Euler-angle rates (inverse of Eq. A)
    dphi, dtheta, dpsi = (np.gradient(a, t) for a in (phi, theta, psi))
    p = dphi - dpsi * np.sin(theta)
    q = dtheta * np.cos(phi) + dpsi * np.sin(phi) * np.cos(theta)
    r = -dtheta * np.sin(phi) + dpsi * np.cos(phi) * np.cos(theta)
    for got, want in zip(euler_rates(p, q, r, phi, theta), (dphi, dtheta, dpsi), strict=True):
        np.testing.assert_allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("channels,kw,match", [
    ({"x": np.zeros(5)}, {}, "must hold the time 't'"),
    ({"t": np.array([0.0, 1.0])}, {}, "at least 3 samples"),
    ({"t": np.array([0.0, 1.0, 1.0, 2.0])}, {}, r"increase strictly; t\[2\] = 1 s"),
    ({"t": np.arange(5.0), "h": np.zeros(4)}, {}, r"channels\['h'\] has shape \(4,\)"),
    ({"t": np.arange(5.0)}, {"imu_position_m": (0, 0)}, "imu_position_m must be 3"),
    ({"t": np.arange(5.0)}, {"g": 1.0}, "g must be the gravity"),
    ({"t": np.arange(5.0)}, {"rows": [1, 2]}, "one row number per sample"),
])
def test_bad_arguments_are_clear_errors(channels, kw, match):
    with pytest.raises(ValueError, match=match):
        check_compatibility(channels, source="x", **kw)


def test_missing_channels_skip_their_checks():
    t = np.arange(0.0, 10.0, 0.02)
    res = check_compatibility({"t": t, "vtas": np.full(t.size, 120.0)}, source="x")
    assert res.ok
    assert res.checks["Euler rates"].startswith("skipped")
    assert res.checks["specific force"].startswith("skipped")

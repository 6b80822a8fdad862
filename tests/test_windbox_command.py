"""``flowangles windbox``: campaign folder in, windbox.json, time histories and figures out.

Campaigns are written from the synthetic wind box of tests/windbox_fixture.py (240 s, 5 Hz
data, GPS at 1 Hz held between fixes with a gps_time column, as the simulator writes it), with
the difference-pressure biases of the simulator's probe (131 and 200 Pa).
"""

import json
from pathlib import Path

import numpy as np
import pytest
from windbox_fixture import GEOMETRY, synthetic_windbox

from flowangles.campaign import read_campaign, write_campaign_toml
from flowangles.cli import main
from flowangles.timehistories import read_timehistories
from flowangles.windbox.airdata_navigation import gps_fixes
from flowangles.windbox.calibration import WindboxConfig, calibrate_windbox
from flowangles.windbox.io import (
    WindboxInputs,
    WindboxMethod,
    load_windboxes,
    read_estimates,
    run_windbox,
    timehistory_arrays,
    windbox_config,
)
from flowangles.windbox.plots import (
    plot_delay_profile,
    plot_innovations,
    plot_time_histories,
    plot_track,
)
from flyby.io.flightdata import write_flight_csv

BIASES = {"bias_pda": 131.0, "bias_pdb": 200.0}


def _held(ch):
    """Hold GPS between fixes and write the fix times, like the simulator's recorder."""
    out = dict(ch)
    fix = np.isfinite(ch["gps_n"])
    last = np.maximum.accumulate(np.where(fix, np.arange(fix.size), 0))
    for c in ("gps_n", "gps_e", "gps_d"):
        out[c] = ch[c][last]
    out["gps_time"] = ch["t"][last]
    return out


def _campaign(folder: Path, gps=True, antenna=True, kind="windbox", seed=21, port=None):
    ch, truth, _ = synthetic_windbox(240.0, 5.0, 1.0, seed=seed, truth=dict(BIASES),
                                     tau_alpha=0.13, tau_beta=0.13)
    ch = _held(ch)
    if not gps:
        ch = {k: v for k, v in ch.items() if not k.startswith("gps")}
    folder.mkdir(parents=True, exist_ok=True)
    write_flight_csv(folder / "wbx_01.csv", ch)
    aircraft = {"probe_position_m": list(GEOMETRY["probe_position_m"])}
    if antenna:
        aircraft["gps_antenna_m"] = list(GEOMETRY["gps_antenna_m"])
    if port is not None:
        aircraft["static_port_position_m"] = list(port)
    write_campaign_toml(folder, "test", aircraft, {"k_alpha_per_deg": 0.079,
                                                    "k_beta_per_deg": 0.079},
                        [{"file": "wbx_01.csv", "kind": kind}])
    return truth


def _estimates(path: Path, k_alpha=0.0819, **extra):
    params = {"K_alpha": {"value": k_alpha, "std": 0.0002, "unit": "1/deg"},
              "bias_pda": {"value": BIASES["bias_pda"], "std": 2.0, "unit": "Pa"},
              "bias_pdb": {"value": BIASES["bias_pdb"], "std": 2.0, "unit": "Pa"}, **extra}
    path.write_text(json.dumps({"parameters": params}))
    return path


@pytest.fixture(scope="module")
def camp(tmp_path_factory):
    folder = tmp_path_factory.mktemp("camp")
    return folder, _campaign(folder)


@pytest.fixture(scope="module")
def held_run(camp, tmp_path_factory):
    """The command with an estimates.json found in --out, delays by the profile."""
    folder, _ = camp
    out = tmp_path_factory.mktemp("out")
    _estimates(out / "estimates.json")
    rc = main(["windbox", str(folder), "--out", str(out), "--delay-grid", "0,0.1,0.2,0.3"])
    return rc, out


def test_command_writes_the_contract_files(held_run, camp, capsys):
    rc, out = held_run
    _, truth = camp
    assert rc == 0
    doc = json.loads((out / "windbox.json").read_text())
    p = doc["parameters"]
    assert set(p) == {"C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1", "wind_n", "wind_e",
                      "wind_d"}
    assert p["C_A1"]["unit"] == "deg" and p["C_p0"]["unit"] == "Pa" and p["C_p1"]["unit"] == "-"
    # the output error's biases held: Eq. 12 recovers the truth (1 % on C_A1 and C_B1)
    assert abs(p["C_A1"]["value"] / truth["C_A1"] - 1) < 0.01
    assert abs(p["C_B1"]["value"] / truth["C_B1"] - 1) < 0.01
    assert abs(p["wind_e"]["value"] - truth["wind_e"]) < 0.3
    assert doc["inputs"]["held"] == BIASES and doc["inputs"]["delays"] == "profile"
    assert any("bias_pda held at 131.0 Pa from estimates.json" in n for n in doc["notes"])
    assert [m["name"] for m in doc["maneuvers"]] == ["wbx_01"]
    assert doc["maneuvers"][0]["fixed"]["bias_pdb"]["value"] == 200.0
    prof = doc["maneuvers"][0]["delay_profiles"]
    assert [q["channel"] for q in prof] == ["pda", "pdb"] and prof[0]["tau"] == [0, .1, .2, .3]
    assert abs(prof[1]["tau_best"] - 0.13) < 3 * prof[1]["tau_std"]     # the recording delay
    assert doc["maneuvers"][0]["time_delays"]["tau_beta"] == prof[1]["tau_best"]
    assert isinstance(doc["innovations"]["wbx_01"]["nis"]["consistent"], bool)
    # cross-check 1/C_A1 against K_alpha with both uncertainties
    c = doc["cross_check"]["K_alpha"]
    inv = 1.0 / p["C_A1"]["value"]
    assert c["windbox"]["value"] == pytest.approx(inv)
    assert c["windbox"]["std"] == pytest.approx(p["C_A1"]["std"] * inv**2)
    assert c["difference"] == pytest.approx(inv - 0.0819)
    assert c["difference_std"] == pytest.approx(np.hypot(c["windbox"]["std"], 0.0002))
    assert c["z"] == pytest.approx(c["difference"] / c["difference_std"])
    assert "output_error" not in doc["cross_check"]["K_beta"]     # not in estimates.json
    figs = sorted(f.name for f in out.glob("*.png"))
    assert figs == ["windbox_track.png", "windbox_wbx_01_delay_profile.png",
                    "windbox_wbx_01_innovations.png", "windbox_wbx_01_timehistories.png"]
    assert all((out / f).stat().st_size > 10_000 for f in figs)
    assert not list(out.glob(".*.tmp"))                 # atomic writes leave nothing behind


def test_timehistories_per_maneuver_and_for_the_report(held_run, camp):
    _, out = held_run
    folder, truth = camp
    with np.load(out / "windbox_timehistories.npz", allow_pickle=False) as z:
        a = {k: z[k] for k in z.files}
    n = a["wbx_01/t"].size
    assert n == 1201 and a["wbx_01/innov_t"].size == 241      # 5 Hz data, 1 Hz GPS fixes
    for k in ("gps_n", "gps_e", "gps_d", "nav_n", "nav_e", "nav_d", "alpha_deg", "beta_deg",
              "vtas"):
        assert a[f"wbx_01/{k}"].shape == (n,), k
    fix = np.isfinite(a["wbx_01/gps_n"])
    assert fix.sum() == 241                              # held GPS reduced to its fixes
    res = a["wbx_01/gps_n"][fix] - a["wbx_01/nav_n"][fix]
    assert np.sqrt(np.mean(res**2)) < 0.6                # the track within the GPS noise
    rms = np.sqrt(np.mean((a["wbx_01/alpha_deg"] - np.degrees(truth["alpha"])) ** 2))
    assert rms < 0.03
    s = a["wbx_01/innov_std_n"][5:]
    assert 0.9 < np.mean(np.abs(a["wbx_01/innov_n"][5:]) < 2 * s) / 0.954 < 1.05
    th = read_timehistories(out / "windbox_timehistories.npz")   # the report's reader
    assert th.maneuvers == ("wbx_01",)
    assert set(th.channels) == {"gps_n", "gps_e", "gps_d", "vtas"}
    np.testing.assert_array_equal(th.estimated["gps_e"], a["wbx_01/nav_e"])
    raw = np.genfromtxt(folder / "wbx_01.csv", delimiter=",", names=True)
    np.testing.assert_allclose(th.measured["vtas"], raw["vtas"])


def test_paper_form_without_biases_gives_a_low_c_a1(camp, tmp_path, capsys):
    """Eq. 12 without the biases: -bias_pda / pdyn is left to C_A0 + C_A1 pda / pdyn and
    C_A1 comes out low (by 4 % on the simulator's boxes, issue 7; 1 % on this one)."""
    folder, truth = camp
    _estimates(tmp_path / "estimates.json")
    rc = main(["windbox", str(folder), "--out", str(tmp_path), "--paper-form", "--delays",
               "none", "--no-figures"])
    assert rc == 0
    text = capsys.readouterr().out
    assert "paper's Eq. 12: no difference-pressure biases" in text
    doc = json.loads((tmp_path / "windbox.json").read_text())
    assert doc["inputs"]["held"] == {"bias_pda": 0.0, "bias_pdb": 0.0}
    # C_A1 absorbs part of -bias_pda / (K pdyn) (alpha falls as pdyn rises in level flight)
    rel = doc["parameters"]["C_A1"]["value"] / truth["C_A1"] - 1
    assert rel < -0.005
    assert doc["parameters"]["C_A0"]["value"] < truth["C_A0"] - 0.1   # and C_A0 its mean
    assert not list(tmp_path.glob("*.png"))


@pytest.mark.parametrize("mode", ["fixed", "auto"])
def test_fixed_delays_come_from_the_estimates(camp, tmp_path, mode):
    """--delays fixed, and the default auto when estimates.json holds the delays."""
    folder, _ = camp
    est = _estimates(tmp_path / "oe.json", tau_alpha={"value": 0.02, "std": 0.01, "unit": "s"},
                     tau_beta={"value": 0.03, "std": 0.01, "unit": "s"})
    out = tmp_path / "out"
    r = run_windbox(folder, out, WindboxInputs(est), WindboxMethod(delays=mode))
    assert r.document["inputs"]["delays"] == "fixed"
    m = r.result.maneuvers[0]
    assert (m.tau_alpha, m.tau_beta) == (0.02, 0.03) and not m.profiles
    assert r.estimates_path == est and r.document["inputs"]["estimates"] == str(est)
    assert any("tau_alpha 0.020 s" in n for n in r.notes)


def test_without_estimates_the_paper_form_is_used_and_said(camp, tmp_path):
    folder, _ = camp
    cfg, notes = windbox_config(read_campaign(folder), None, "none")
    assert cfg.start == {} and cfg.delay_grid is None and cfg.tau_alpha == 0.0
    assert any("no output error biases" in n for n in notes)
    assert cfg.gps_antenna_m == GEOMETRY["gps_antenna_m"] and cfg.k_alpha_per_deg == 0.079


@pytest.mark.parametrize("argv, match", [
    (["--delays", "fixed"], "--delays fixed takes the delays of the output error method, but "
                            "no estimates.json was found"),
    (["--estimates", "nowhere.json"], "no such file"),
])
def test_command_errors(camp, tmp_path, capsys, argv, match):
    folder, _ = camp
    argv = [a.replace("nowhere.json", str(tmp_path / "nowhere.json")) for a in argv]
    assert main(["windbox", str(folder), "--out", str(tmp_path / "o"), *argv]) == 2
    assert match in capsys.readouterr().err


def test_campaign_problems_are_named(tmp_path, capsys):
    _campaign(tmp_path / "nogps", gps=False)
    assert main(["windbox", str(tmp_path / "nogps"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "channels 'gps_n', 'gps_e', 'gps_d' are missing" in err and "'windbox' needs" in err
    _campaign(tmp_path / "noant", antenna=False)
    assert main(["windbox", str(tmp_path / "noant"), "--out", str(tmp_path / "o")]) == 2
    assert "[aircraft] gps_antenna_m is needed" in capsys.readouterr().err
    _campaign(tmp_path / "dyn", kind="dynamic")
    with pytest.raises(ValueError, match="no maneuver of kind 'windbox' .*dynamic"):
        load_windboxes(read_campaign(tmp_path / "dyn"))
    with pytest.raises(ValueError, match="delays must be one of"):
        windbox_config(read_campaign(tmp_path / "noant"), delays="maybe")


def test_read_estimates_validation(tmp_path):
    p = tmp_path / "e.json"
    p.write_text("{not json")
    with pytest.raises(ValueError, match="e.json: malformed JSON at line 1"):
        read_estimates(p)
    p.write_text(json.dumps({"fit": {}}))
    with pytest.raises(ValueError, match="key 'parameters' missing"):
        read_estimates(p)
    p.write_text(json.dumps({"parameters": {"K_alpha": 0.08}}))
    with pytest.raises(ValueError, match=r"parameters.K_alpha must be"):
        read_estimates(p)
    # a bool is not a number (the report and the wind box read estimates.json alike), and a
    # huge bad value is shown briefly
    p.write_text(json.dumps({"parameters": {"K_alpha": {"value": True}}}))
    with pytest.raises(ValueError, match=r"'value' must be a number, got True"):
        read_estimates(p)
    p.write_text(json.dumps({"parameters": {"K_alpha": {"value": list(range(10**5))}}}))
    with pytest.raises(ValueError, match=r"100000 elements") as err:
        read_estimates(p)
    assert len(str(err.value)) < 400


def test_gps_fixes_from_gps_time():
    t = np.arange(12) * 0.1
    gt = np.array([0.0] * 3 + [0.3] * 3 + [0.58] * 3 + [np.nan] * 3)  # last fix off the grid
    ch = {"t": t, "gps_n": np.repeat([1.0, 2.0, 3.0, 3.0], 3), "gps_vn": np.repeat([5.0, 6.0,
                                                                                    7.0, 7.0], 3)}
    out = gps_fixes(ch, gt, "m")
    np.testing.assert_array_equal(np.flatnonzero(np.isfinite(out["gps_n"])), [0, 3, 6])
    np.testing.assert_array_equal(out["gps_vn"][[0, 3, 6]], [5.0, 6.0, 7.0])
    assert gps_fixes(ch, None)["gps_n"] is not ch["gps_n"]
    with pytest.raises(ValueError, match="'gps_time' has shape"):
        gps_fixes(ch, gt[:5], "m")


def test_held_gps_gives_the_result_of_the_nan_form(camp):
    folder, _ = camp
    held = load_windboxes(read_campaign(folder))[0]
    ch, _, _ = synthetic_windbox(240.0, 5.0, 1.0, seed=21, truth=dict(BIASES),
                                 tau_alpha=0.13, tau_beta=0.13)
    cfg = WindboxConfig(**GEOMETRY, start=dict(BIASES))
    a = calibrate_windbox([held], cfg).maneuvers[0]
    b = calibrate_windbox([ch], cfg).maneuvers[0]
    assert a.t.size == b.t.size == 241
    for n in ("C_A1", "C_B1", "wind_n"):
        assert a.estimates[n].value == pytest.approx(b.estimates[n].value, rel=1e-6)


def test_plots_draw_every_box(held_run, camp):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    folder, _ = camp
    mans = load_windboxes(read_campaign(folder))
    cfg = WindboxConfig(**GEOMETRY, start=dict(BIASES))
    res = calibrate_windbox(mans, cfg)
    art = plot_track(res, ax=Figure().add_subplot())
    assert len(art) == 5             # GPS, reconstruction, start; the wind arrow and its label
    assert len(plot_time_histories(res.maneuvers[0], fig=Figure())) == 6
    axes = plot_innovations(res.maneuvers[0], fig=Figure())
    assert len(axes) == 3 and axes[0].get_ylim()[1] < 5.0      # scaled past the prior
    with pytest.raises(ValueError, match="has no delay profile"):
        plot_delay_profile(res.maneuvers[0], fig=Figure())
    arrays = timehistory_arrays(res)
    assert "measured_vtas" not in arrays and "wbx_01/innov_e" in arrays


def test_innovation_findings_name_what_the_filter_left_out():
    from flowangles.windbox.io import innovation_findings

    white = {"name": "wb", "time_delays": {}, "innovations": {
        "whiteness": {"white": True, "fraction_outside": 0.01, "bound": 0.03},
        "nis": {"consistent": True, "mean": 6.0, "upper": 6.1}}}
    assert innovation_findings([white]) == []
    coloured = {**white, "innovations": {
        "whiteness": {"white": False, "fraction_outside": 0.2, "bound": 0.03},
        "nis": {"consistent": False, "mean": 7.5, "upper": 6.1}}}
    found = innovation_findings([coloured])
    assert [f["effect"] for f in found] == ["time_delay", "turbulence"]
    assert "--delays profile" in found[0]["explanation"]
    with_delays = {**coloured, "time_delays": {"tau_alpha": 0.13}}
    assert innovation_findings([with_delays])[0]["effect"] == "turbulence"
    # delays at zero (none modelled, as windbox.json writes them) still point at a delay
    zero = {**coloured, "time_delays": {"tau_alpha": 0.0, "tau_beta": 0.0}}
    assert innovation_findings([zero])[0]["effect"] == "time_delay"


def test_position_error_and_static_ports_reach_the_filter(tmp_path, capsys):
    """--position-error's basic fit and [aircraft] static_port_position_m reach the filter's
    config (windbox_config), move C_p as a 300 Pa static error must, and windbox.json's
    inputs name both."""
    from flowangles.windbox.io import windbox_config

    folder = tmp_path / "camp"
    _campaign(folder, port=(3.0, 0.0, 0.6))
    cfg, notes = windbox_config(read_campaign(folder), basic_position_error=(300.0, 0, 0))
    assert cfg.pst_position_error == (300.0, 0.0, 0.0)
    assert cfg.static_port_position_m == (3.0, 0.0, 0.6)
    assert any("static_port_position_m" in n for n in notes)
    pe = tmp_path / "position_error.json"
    pe.write_text(json.dumps({"basic": {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa",
                                        "coefficients": [300.0, 0.0, 0.0]}}))
    docs = []
    for extra in ([], ["--position-error", str(pe)]):
        out = tmp_path / f"out{len(docs)}"
        assert main(["windbox", str(folder), "--out", str(out), "--delays", "none",
                     "--no-figures", *extra]) in (0, 1)
        docs.append(json.loads((out / "windbox.json").read_text()))
    capsys.readouterr()
    before, after = (d["inputs"] for d in docs)
    assert before["position_error"] is None
    assert after["position_error"] == {"file": str(pe), "basic_coefficients": [300.0, 0.0, 0.0]}
    assert before["static_port_position_m"] == after["static_port_position_m"] == [3.0, 0.0, 0.6]
    c0, c1 = ({k: d["parameters"][k] for k in ("C_p0", "C_p1")} for d in docs)
    moved = max(abs(c1[k]["value"] - c0[k]["value"]) / c0[k]["std"] for k in c0)
    assert moved > 3.0, moved

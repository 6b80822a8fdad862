"""The report of a campaign whose flow angles come from vanes (channels ``alpha``, ``beta``,
calibrated by ``f_alpha``, ``f_beta``, ``bias_alpha``, ``bias_beta``) instead of the five-hole
probe's ``pda``, ``pdb``: it speaks of vanes, uses the recorded Mach number, quotes no
manufacturer's K without a ``[probe]`` table and concludes on what was estimated.

Small files written here (a campaign.toml without ``[probe]``, flight data with ``mach``,
estimates.json and diagnosis.json as ``flowangles calibrate``/``diagnose`` write them), and one
run of the simulator's small vane campaign through ``flowangles calibrate``.
"""

import json
import math
import re

import numpy as np
import pytest

from flowangles.report import Report, build_report, collect_report
from flowangles.report.sections import fmt_pm
from flyby.io.atomic import write_json
from flyby.io.flightdata import write_flight_csv

CAMPAIGN = """[campaign]
name = "Vane calibration, flight 7"

[aircraft]
probe_position_m = [13.08, -0.01, -0.027]

{probe}
[[maneuver]]
file = "elv1.csv"
kind = "dynamic"
name = "elv1"

[[maneuver]]
file = "rud1.csv"
kind = "dynamic"
name = "rud1"

[[maneuver]]
file = "wbx1.csv"
kind = "windbox"
name = "wbx1"
"""


def _e(v, s, u):
    return {"value": v, "std": s, "unit": u}


PARAMS = {"f_alpha": _e(0.986363, 0.018, "-"), "bias_alpha": _e(0.000616, 0.00082, "rad"),
          "f_beta": _e(0.976114, 0.0063, "-"), "bias_beta": _e(-0.0054315, 0.0024, "rad"),
          "tau_alpha": _e(-0.011423, 0.0062, "s"), "tau_beta": _e(-0.0062396, 0.0035, "s"),
          "tau_psi": _e(0.03405, 0.0053, "s"),
          "bias_ax": _e(0.006675, 0.0047, "m/s^2"), "bias_ay": _e(-0.003251, 0.0082, "m/s^2"),
          "bias_az": _e(0.09105, 0.0038, "m/s^2"),
          "bias_p": _e(0.00101902, 7.3e-05, "rad/s"), "bias_q": _e(0.00341168, 3.9e-05,
                                                                   "rad/s"),
          "bias_r": _e(0.000989731, 3.4e-05, "rad/s")}


def _flight(t0, mach, rng, windbox=False):
    t = t0 + np.arange(0.0, 20.0, 0.04)
    s = (t - t0) / 20.0
    ch = {"t": t, "ax": rng.normal(0, 0.1, t.size), "ay": np.zeros(t.size),
          "az": np.full(t.size, -9.81), "p": np.zeros(t.size), "q": np.zeros(t.size),
          "r": np.zeros(t.size), "phi": np.zeros(t.size), "theta": np.full(t.size, 0.05),
          "psi": np.zeros(t.size), "alpha": np.radians(3 + 2 * np.sin(6 * np.pi * s)),
          "beta": np.radians(1.5 * np.sin(9 * s)), "vtas": np.full(t.size, 130.0),
          "h": np.full(t.size, 4800.0), "mach": mach + 0.01 * s}  # Mach recorded, no ptot
    if windbox:
        ch["gps_n"], ch["gps_e"] = 100.0 * s, 50.0 * s
    return ch


def _campaign(folder, probe=""):
    rng = np.random.default_rng(33)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "campaign.toml").write_text(CAMPAIGN.format(probe=probe), encoding="utf-8")
    for name, t0, mach, wbx in (("elv1", 0.0, 0.39, False), ("rud1", 100.0, 0.41, False),
                                ("wbx1", 200.0, 0.40, True)):
        write_flight_csv(folder / f"{name}.csv", _flight(t0, mach, rng, wbx))
    return folder


def _results(folder, params=PARAMS):
    folder.mkdir(parents=True, exist_ok=True)
    # what `flowangles calibrate` writes: its start value of K as "manufacturer", even
    # for vanes and without a [probe] table in campaign.toml
    write_json(folder / "estimates.json", {
        "parameters": params,
        "maneuvers": [{"name": n, "mach": m, "parameters": {"u0": _e(130.0, 0.1, "m/s")}}
                      for n, m in (("elv1", 0.39), ("rud1", 0.41))],
        "fit": {"cost": -60068.9, "iterations": 7, "success": True, "message": "converged",
                "samples": 1000, "residual_rms": {"alpha": 0.0016, "beta": 0.002}},
        "manufacturer": {"K_alpha": 0.079, "K_beta": 0.079}})
    write_json(folder / "diagnosis.json", {
        "initial_cost": -38534.4, "final_cost": -61317.2,
        "starting_model": ["f_alpha", "f_beta", "bias_alpha", "bias_beta", "bias_ax",
                           "bias_ay", "bias_az"],
        "findings": [{"effect": "gyro_bias", "channel": "q", "value": 0.00342, "std": 4.4e-05,
                      "unit": "rad/s", "parameters": {"bias_q": _e(0.00342, 4.4e-05, "rad/s")},
                      "explanation": "the q sensor reads 0.196 deg/s too much."},
                     {"effect": "time_delay", "channel": "phi", "value": -0.0167,
                      "std": 0.0009, "unit": "s", "parameters": {"tau_phi": _e(-0.0167,
                                                                              0.0009, "s")},
                      "explanation": "phi leads the model by 0.0167 s."}]})
    return folder


def report_text(rep: Report) -> str:
    """Every word of the report model: texts, commands, tables and figure captions."""
    out = [rep.title, rep.campaign]
    for s in rep.sections:
        out += [s.title, *s.text, *s.commands, *(f.caption for f in s.figures)]
        for t in s.tables:
            out += [t.title, t.note, *t.columns, *(c for r in t.rows for c in r)]
    return "\n".join(out)


def _no_difference_pressures(text):
    hits = re.findall(r".{0,60}\bpd[ab]\b.{0,60}", text, flags=re.IGNORECASE)
    assert not hits, hits


@pytest.fixture(scope="module")
def vanes(tmp_path_factory):
    root = tmp_path_factory.mktemp("vanes")
    camp, res = _campaign(root / "campaign"), _results(root / "results")
    return {"campaign": camp, "results": res, "report": collect_report(camp, res)}


def test_vane_report_speaks_of_vanes_not_of_pda_pdb(vanes):
    rep = vanes["report"]
    _no_difference_pressures(report_text(rep))
    assert "Flow angles from vanes" in " ".join(rep.section("test_program").text)
    assert "Five-hole probe tip" not in report_text(rep)
    wb = rep.section("windbox")           # Eq. 11-12 need pda, pdb: not a command that fails
    assert wb.status == "not applicable" and not wb.commands
    assert "vanes" in " ".join(wb.text)
    fa = rep.section("flow_angles")
    assert fa.tables[0].title.startswith("Calibration parameters (vanes: alpha_m = f_alpha")
    dg = " ".join(rep.section("diagnosis").text)
    assert "starting model (f_alpha, f_beta, bias_alpha, bias_beta, bias_ax" in dg
    assert "Eq. 4" not in dg


def test_vane_conclusions_give_the_estimates_with_their_std(vanes):
    concl = " ".join(vanes["report"].section("conclusions").text)
    est = json.loads((vanes["results"] / "estimates.json").read_text())["parameters"]
    for ang, sensor in (("alpha", "angle-of-attack"), ("beta", "sideslip")):
        f, b = est[f"f_{ang}"], est[f"bias_{ang}"]
        pct = fmt_pm(100 * (f["value"] - 1), 100 * f["std"])
        assert (f"The scale factor f_{ang} of the {sensor} vane is "
                f"{fmt_pm(f['value'], f['std'])} ({pct} % from unity)") in concl
        assert (f"The {sensor} vane has a bias bias_{ang} of "
                f"{fmt_pm(math.degrees(b['value']), math.degrees(b['std']), 'deg')}") in concl
    assert "f_alpha of the angle-of-attack vane is 0.986 ± 0.018 (-1.4 ± 1.8 % from unity)" \
        in concl                                    # the numbers above, written out once
    assert "bias bias_beta of -0.31 ± 0.14 deg" in concl
    assert "The recorded angle-of-attack vane (alpha) signal leads by 11 ± 6 ms" in concl
    assert "The recorded heading (psi) signal lags by 34 ± 5 ms" in concl
    gyro = ", ".join(f"bias_{a} = " + fmt_pm(math.degrees(est[f"bias_{a}"]["value"]),
                                              math.degrees(est[f"bias_{a}"]["std"]), "deg/s")
                     for a in "pqr")
    assert f"The gyro biases are {gyro}." in concl
    assert "bias_p = 0.058 ± 0.004 deg/s, bias_q = 0.1955 ± 0.0022 deg/s" in concl
    assert "The accelerometer biases are bias_ax = 0.007 ± 0.005 m/s^2" in concl
    assert "already estimates bias_q" in concl and "does not estimate tau_phi" in concl
    assert "sensitivity" not in concl and "K_alpha" not in concl


def test_no_manufacturer_k_without_a_probe_table(vanes):
    text = report_text(vanes["report"])
    assert "anufacturer" not in text, re.findall(r".{0,60}anufacturer.{0,60}", text)


def test_k_quoted_only_from_campaign_toml_also_for_the_probe(tmp_path):
    """A five-hole-probe estimates.json carries calibrate's start value as "manufacturer":
    without [probe] in campaign.toml the report quotes no manufacturer's value; with one,
    it quotes that of campaign.toml."""
    params = {"K_alpha": _e(0.0819, 0.0002, "1/deg"), "K_beta": _e(0.0822, 0.0003, "1/deg"),
              "bias_pda": _e(131.0, 2.0, "Pa"), "bias_pdb": _e(200.0, 2.5, "Pa")}
    res = _results(tmp_path / "results", params)
    rep = collect_report(_campaign(tmp_path / "bare"), res)
    assert "anufacturer" not in report_text(rep)
    assert "The sensitivity K_alpha is 0.08190 ± 0.00020 /deg." in " ".join(
        rep.section("conclusions").text)
    rep = collect_report(_campaign(tmp_path / "probe", "[probe]\nk_alpha_per_deg = 0.08\n"
                                   "k_beta_per_deg = 0.08\n"), res)
    concl = " ".join(rep.section("conclusions").text)
    assert "+2.4 % against the manufacturer's 0.08 /deg" in concl
    assert "0.079" not in report_text(rep)


def test_recorded_mach_is_used(vanes):
    rep = vanes["report"]
    text = report_text(rep)
    assert "no Mach number" not in text and "without Mach number" not in text
    assert "between Mach 0.39 and 0.42" in " ".join(rep.section("conclusions").text)
    fa = rep.section("flow_angles")
    assert "k_vs_mach" in {f.key for f in fa.figures}
    assert {"overview", "k_vs_mach"} <= {f.key for f in rep.figures}


def test_no_mach_recorded_says_so_for_the_vanes(tmp_path):
    camp = _campaign(tmp_path / "campaign")
    for n in ("elv1", "rud1", "wbx1"):
        lines = (camp / f"{n}.csv").read_text().splitlines()
        col = lines[0].split(",").index("mach")
        (camp / f"{n}.csv").write_text("\n".join(",".join(c for i, c in enumerate(ln.split(","))
                                                          if i != col) for ln in lines) + "\n")
    rep = collect_report(camp, _results(tmp_path / "results"))
    fa = " ".join(rep.section("flow_angles").text)
    assert "The scale factors f_alpha and f_beta against Mach are not drawn: the flight data " \
           "of the maneuvers have no Mach number" in fa


def test_html_of_a_vane_campaign(vanes, tmp_path):
    out = build_report(vanes["campaign"], vanes["results"], tmp_path,
                       created="2024-05-01T12:00:00+00:00")
    html = out["html"].read_text(encoding="utf-8")
    body = re.sub(r"<[^>]+>", " ", re.sub(r"<(style|script)\b.*?</\1>|<img[^>]*>", " ", html,
                                          flags=re.S))
    _no_difference_pressures(body)
    assert "f_alpha" in body and "anufacturer" not in body and "no Mach number" not in body
    assert out["pdf"].stat().st_size > 1000


def test_simulated_vane_campaign_end_to_end(tmp_path, capsys):
    """The simulator's small campaign with vanes, calibrated with gyro biases and tau_psi."""
    from flowangles.cli import main

    assert main(["simulate", "--out", str(tmp_path), "--small", "--vanes", "replace",
                 "--no-photos"]) == 0
    camp, res = tmp_path / "campaign", tmp_path / "results"
    assert "[probe]" not in (camp / "campaign.toml").read_text()
    assert main(["calibrate", str(camp), "--out", str(res), "--add",
                 "bias_p,bias_q,bias_r,tau_psi"]) == 0
    capsys.readouterr()
    est = json.loads((res / "estimates.json").read_text())["parameters"]
    rep = collect_report(camp, res)
    text = report_text(rep)
    _no_difference_pressures(text)
    assert "anufacturer" not in text and "no Mach number" not in text
    concl = " ".join(rep.section("conclusions").text)
    for k in ("f_alpha", "f_beta"):
        assert f"{k} of the" in concl and fmt_pm(est[k]["value"], est[k]["std"]) in concl
    assert "bias_alpha of" in concl and "bias_beta of" in concl
    assert "The gyro biases are bias_p = " in concl
    assert "The recorded heading (psi) signal" in concl


def test_converged_but_implausible_fit_is_not_called_unconverged(tmp_path):
    """estimates.json of a converged fit that failed the plausibility checks (f_alpha at a
    bound: the vane campaign without gyro biases)."""
    res = _results(tmp_path / "results")
    doc = json.loads((res / "estimates.json").read_text())
    doc["fit"].update(success=False, converged=True,
                      message="f_alpha = 0.2 is held at a bound of its range")
    write_json(res / "estimates.json", doc)
    rep = collect_report(_campaign(tmp_path / "campaign"), res)
    concl = " ".join(rep.section("conclusions").text)
    assert ("The output error fit converged but its result is not plausible (f_alpha = 0.2 is "
            "held at a bound of its range); its estimates are not a calibration.") in concl
    assert "converged but NOT plausible: f_alpha = 0.2" in " ".join(
        rep.section("flow_angles").text)
    assert "did not converge" not in concl


def test_a_value_that_rounds_to_zero_has_no_sign():
    assert fmt_pm(-0.3, 500.0, "ms") == "0 ± 500 ms"
    assert fmt_pm(-0.00001, 0.002) == "0.0000 ± 0.0020"
    assert fmt_pm(-0.04, 0.05) == "-0.04 ± 0.05"

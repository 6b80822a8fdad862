"""`flowangles report`: the report model from small synthetic result files, the HTML loaded
in headless Chromium, the PDF rendered page by page with pdftoppm."""

import hashlib
import json
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from report_browser import dump_dom, pdf_pages, screenshot
from site_fixture import site_toml

from flowangles.calibration.estimates_file import ParameterEstimate
from flowangles.campaign import write_campaign_toml
from flowangles.report import (
    FigureSpec,
    Report,
    Section,
    Table,
    TimeHistories,
    build_report,
    collect_report,
    read_report_inputs,
    read_timehistories,
    write_timehistories,
)
from flowangles.report.flow_sections import ratio_estimate
from flowangles.report.plots import polynomial_bands
from flowangles.report.render_html import render_html
from flowangles.report.sections import fmt_pm
from flyby.io.atomic import write_json
from flyby.io.flightdata import write_flight_csv
from flyby.io.flybys_file import FlybyRow, write_flybys_csv
from flyby.physics.airdata import impact_pressure_from_mach
from flyby.physics.atmosphere import isa_pressure, isa_temperature
from flyby.simulation.synthetic_passes import synthetic_flyby_passes
from flyby.static.flyby_passes import RunwayAtmosphere, build_pass_points
from flyby.static.position_error_file import SourceFit, read_position_error_file
from flyby.static.static_calibration import calibrate_static

K_TRUE, BIAS_PDA, BIAS_PDB = 0.0819, 131.0, 200.0
SITE = site_toml()


def _maneuver(rng, kind, t0, duration, rate, alt_m, mach):
    """Flight data of one maneuver: alpha/beta excursions seen by the probe (Eq. 4)."""
    t = t0 + np.arange(0, duration, 1 / rate)
    s = (t - t0) / duration
    alpha = np.radians(3 + 2 * np.sin(2 * np.pi * 3 * s))
    beta = np.radians(6 * np.sin(np.pi * s) if kind == "sideslip" else 1.5 * np.sin(9 * s))
    pst = np.full(t.size, isa_pressure(alt_m))
    m = mach + 0.01 * s
    qc = impact_pressure_from_mach(m, pst)
    ch = {"t": t, "ax": rng.normal(0, 0.1, t.size), "ay": np.zeros(t.size),
          "az": np.full(t.size, -9.81), "p": np.zeros(t.size), "q": np.zeros(t.size),
          "r": np.zeros(t.size), "phi": np.zeros(t.size), "theta": alpha,
          "psi": np.zeros(t.size), "vtas": 340 * m, "ptot": pst + qc, "pst": pst,
          "pst_nb": pst + 20, "pdyn": qc, "mach": m, "oat": np.full(t.size,
                                                                    isa_temperature(alt_m)),
          "h": np.full(t.size, alt_m), "alpha": alpha, "beta": beta,
          "pda": K_TRUE * qc * np.degrees(alpha) + BIAS_PDA,
          "pdb": K_TRUE * qc * np.degrees(beta) + BIAS_PDB}
    if kind == "windbox":
        leg = np.floor(4 * s).astype(int) % 4
        ch["gps_n"] = np.cumsum(np.choose(leg, [1, 0, -1, 0]) * 150.0 / rate)
        ch["gps_e"] = np.cumsum(np.choose(leg, [0, 1, 0, -1]) * 150.0 / rate)
        ch["psi"] = np.choose(leg, [0.0, np.pi / 2, np.pi, 3 * np.pi / 2])
        ch["gps_n"][1::2] = np.nan                    # GPS at half the data rate
        ch["gps_e"][1::2] = np.nan
    return ch


def _campaign(folder, rng, windbox=True, name="Synthetic <b>probe</b> & flight 2"):
    spec = [("dyn_01", "dynamic", 100.0, 20.0, 20, 2743.2, 0.30),
            ("dyn_02", "dynamic", 200.0, 20.0, 20, 4876.8, 0.45),
            ("ss_01", "sideslip", 300.0, 20.0, 20, 2743.2, 0.35)]
    if windbox:
        spec.append(("wb_01", "windbox", 400.0, 80.0, 5, 2438.4, 0.33))
    folder.mkdir(parents=True, exist_ok=True)
    for n, kind, t0, dur, rate, alt, mach in spec:
        write_flight_csv(folder / f"{n}.csv", _maneuver(rng, kind, t0, dur, rate, alt, mach))
    write_campaign_toml(folder, name, {"probe_position_m": [8.6, 0, 0.5]},
                        {"k_alpha_per_deg": 0.079, "k_beta_per_deg": 0.079},
                        [{"file": f"{n}.csv", "kind": k} for n, k, *_ in spec],
                        atmosphere={"qnh_hpa": 1012.0, "t0_degc": 18.0})
    return folder


def _static(flyby, results, rng):
    photos, log = synthetic_flyby_passes(rng, noseboom=(15.0, -0.6, 0.011))
    rows = [FlybyRow(p.file, p.camera, p.time, p.height_m, p.height_std_m, 0.0, 0.0, "auto",
                     8, 0.4, "ok") for p in photos]
    rows[1] = FlybyRow(rows[1].file, rows[1].camera, rows[1].time, status="aircraft not found")
    write_flybys_csv(results / "flybys.csv", rows)
    pts = build_pass_points([r.photo_height() for r in rows], log,
                            RunwayAtmosphere(83.0, 101200.0, 291.15))
    cal = calibrate_static(pts)
    write_json(results / "position_error.json", {**cal.to_json(), "provenance": {
        "command": "flyby static flyby --flight log.csv --out results"}})
    return cal


def _e(v, s, u):
    return {"value": v, "std": s, "unit": u}


def _results(results, campaign, rng, with_windbox=True):
    est = {"parameters": {"K_alpha": _e(0.0819, 0.0002, "1/deg"),
                          "K_beta": _e(0.0822, 0.0003, "1/deg"),
                          "bias_pda": _e(131.0, 2.0, "Pa"), "bias_pdb": _e(200.0, 2.5, "Pa"),
                          "tau_alpha": _e(0.13, 0.004, "s"), "tau_beta": _e(0.128, 0.005, "s"),
                          "tau_q": _e(0.01, 0.006, "s")},
           "maneuvers": [{"name": n, "parameters": {"u0": _e(110.0, 0.1, "m/s")}}
                         for n in ("dyn_01", "dyn_02", "ss_01")],
           "fit": {"cost": -1234.5, "iterations": 7, "success": True, "message": "converged",
                   "samples": 1200, "residual_rms": {"pda": 3.1, "pdb": 2.9},
                   "theil_u": {"pda": 0.02, "pdb": 0.03},
                   "high_correlations": [{"a": "K_alpha", "b": "bias_pda", "rho": 0.91}]}}
    write_json(results / "estimates.json", est)
    t, man, meas, estd, nd = [], [], {"pda": [], "pdb": []}, {"pda": [], "pdb": []}, \
        {"pda": [], "pdb": []}
    for n in ("dyn_01", "dyn_02", "ss_01"):
        fd = np.genfromtxt(campaign / f"{n}.csv", delimiter=",", names=True)
        t.append(fd["t"])
        man += [n] * fd.size
        for c in ("pda", "pdb"):
            meas[c].append(fd[c])
            estd[c].append(fd[c] + rng.normal(0, 3.0, fd.size))
            nd[c].append(np.interp(fd["t"] + 0.13, fd["t"], fd[c]))
    cat = {k: {c: np.concatenate(v) for c, v in d.items()} for k, d in
           (("m", meas), ("e", estd), ("n", nd))}
    write_timehistories(results / "fit_timehistories.npz", TimeHistories.from_samples(
        np.concatenate(t), man, cat["m"], cat["e"], cat["n"], "estimated without time delays"))
    if with_windbox:
        wb = {"parameters": {"C_A0": _e(0.4, 0.01, "deg"), "C_A1": _e(12.03, 0.02, "deg"),
                             "C_B0": _e(0.1, 0.01, "deg"), "C_B1": _e(12.02, 0.03, "deg"),
                             "C_p0": _e(5.0, 1.0, "Pa"), "C_p1": _e(0.01, 0.002, "-"),
                             "wind_n": _e(-4.0, 0.2, "m/s"), "wind_e": _e(6.0, 0.2, "m/s"),
                             "wind_d": _e(0.0, 0.1, "m/s")},
              "maneuvers": [{"name": "wb_01", "parameters": {"C_A1": _e(12.03, 0.02, "deg"),
                                                             "C_B1": _e(12.02, 0.03, "deg")},
                             "innovations": {"nis": {"consistent": True},
                                             "whiteness": {"white": True}},
                             "heading_change_deg": 360.0, "success": True}],
              "consistency": {"coefficients": {"chi2": 1.2, "dof": 6, "p": 0.97}}}
        write_json(results / "windbox.json", wb)
    dg = {"initial_cost": 5000.0, "final_cost": 1200.0,
          "findings": [{"effect": "time_delay", "channel": "pda", "value": 0.13, "std": 0.004,
                        "unit": "s", "cost_before": 5000.0, "cost_after": 2100.0,
                        "explanation": "The recorded pda lags the model."},
                       {"effect": "bias", "channel": "pdb", "value": 200.0, "std": 3.0,
                        "unit": "Pa", "cost_before": 2100.0, "cost_after": 1200.0,
                        "explanation": "pdb reads <200 Pa> high."}]}
    write_json(results / "diagnosis.json", dg)
    return est


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """A campaign, a flyby folder, every result file, and the report built from them."""
    import matplotlib.image as mpimg

    root = tmp_path_factory.mktemp("report")
    rng = np.random.default_rng(7)
    camp = _campaign(root / "sim" / "campaign", rng)
    flyby = root / "sim" / "flyby"
    flyby.mkdir()
    (flyby / "site.toml").write_text(SITE)
    res = root / "results"
    res.mkdir()
    cal = _static(flyby, res, rng)
    est = _results(res, camp, rng)
    img = np.zeros((120, 180, 3))
    img[..., 2] = np.linspace(0.2, 0.8, 180)[None, :]
    img[50:60, 40:140] = (1.0, 0.2, 0.1)
    mpimg.imsave(res / "pass01_east_1_overlay.png", img)
    written = build_report(camp, res, res, flyby, created="2024-05-01T12:00:00+00:00")
    return {"root": root, "campaign": camp, "flyby": flyby, "results": res, "cal": cal,
            "est": est, "written": written}


def test_every_section_complete_and_numbers_come_from_the_files(full):
    rep = collect_report(full["campaign"], full["results"], full["flyby"])
    assert [s.key for s in rep.sections] == ["summary", "test_program", "flyby", "flow_angles",
                                             "windbox",
                                             "diagnosis", "estimates", "conclusions",
                                             "reproducibility"]
    assert all(s.status == "complete" for s in rep.sections), [(s.key, s.status)
                                                               for s in rep.sections]
    concl = " ".join(rep.section("conclusions").text)
    assert "K_alpha is 0.08190 ± 0.00020 /deg, +3.7 % against the manufacturer's 0.079" in concl
    assert "angle-of-attack (pda) signal lags by 130 ± 4 ms" in concl
    # cross-check: 1/12.03 = 0.08313, std 0.02/12.03^2 = 1.4e-4; z = (0.08313-0.0819)/2.4e-4
    z = (1 / 12.03 - 0.0819) / math.hypot(0.02 / 12.03**2, 0.0002)
    assert f"{z:.1f} std apart" in concl and z > 3 and "differ significantly" in concl
    assert "diagnosis found 2 missing effect(s): time delay on pda (0.130 ± 0.004 s)" in concl
    figs = {f.key for f in rep.figures}
    assert {"envelope", "photo", "heights", "static_pressures", "position_error_noseboom",
            "position_error_basic", "fit_dyn_01", "fit_dyn_02", "overview", "sideslips",
            "k_vs_mach", "wb_track", "wb_angles", "dg_cost"} <= figs
    fa = rep.section("flow_angles").tables[0]
    assert ("tau_alpha", "0.130 ± 0.004", "-", "s", "") in fa.rows


def test_k_against_mach_draws_the_points_of_the_result_objects(full):
    """The K-against-Mach figure takes frozen KPoints built from EstimatesFile and
    WindboxFile, and draws one bar per point at its value."""
    import matplotlib.pyplot as plt

    from flowangles.report.flow_sections import k_points
    from flowangles.report.inputs import read_report_inputs
    from flowangles.report.plots import KPoint, plot_k_vs_mach
    from flowangles.report.sections import Context

    ctx = Context.from_inputs(read_report_inputs(full["campaign"], full["results"],
                                                 full["flyby"]))
    pts = k_points(ctx, "K_alpha")
    assert pts and all(isinstance(p, KPoint) for p in pts)
    oe = next(p for p in pts if p.label == "output error, all maneuvers")
    k = ctx.res("estimates").parameters["K_alpha"]
    assert (oe.value, oe.std) == (k.value, k.std) and oe.mach_lo <= oe.mach <= oe.mach_hi
    assert any(p.label.startswith("wind box 1/") for p in pts), [p.label for p in pts]
    fig, ax = plt.subplots()
    art = plot_k_vs_mach(pts, 0.079, "K_alpha", ax=ax)
    assert [float(a.lines[0].get_ydata()[0]) for a in art[:len(pts)]] == [p.value for p in pts]
    plt.close(fig)


def test_the_report_opens_with_the_answers_and_the_flags(full):
    rep = collect_report(full["campaign"], full["results"], full["flyby"])
    first = rep.sections[0]
    assert first.key == "summary"
    rows = {r[0]: r for r in first.tables[0].rows}
    assert rows["K_alpha"][1:4] == ("0.08190 ± 0.00020", "1/deg", "calibrate (output error)")
    assert rows["tau_alpha"][1] == "0.130 ± 0.004"
    assert rows["finding: bias on pdb"][1] == "200.0 ± 3.0"
    assert rows["1/C_A1 (wind box, Eq. 12)"][4].endswith("std apart")
    pe = json.loads((full["results"] / "position_error.json").read_text())
    assert rows["position error dp, noseboom static source"][4] == pe["noseboom"]["verdict"]
    flagged = [msg for step, msg in first.tables[1].rows if step == "flyby static"]
    for src in ("noseboom", "basic"):
        for reason in pe[src]["outliers"]:
            assert f"{src}: outlier {reason}" in flagged, (reason, flagged)


def test_every_flag_a_result_file_carries_reaches_the_summary(tmp_path):
    rng = np.random.default_rng(5)
    camp = _campaign(tmp_path / "campaign", rng)
    res = tmp_path / "results"
    res.mkdir()
    _results(res, camp, rng)
    est = json.loads((res / "estimates.json").read_text())
    est["parameters"]["K_beta"]["at_bound"] = True
    est["fit"].update(success=False, problems=[{"kind": "theil", "name": "pdb", "value": 0.7,
                                                "message": "pdb: Theil's U 0.70 > 0.5"}])
    est["provenance"] = {"notes": ["dyn_02: channel az left out (saturated)"]}
    write_json(res / "estimates.json", est)
    wb = json.loads((res / "windbox.json").read_text())
    wb["findings"] = [{"effect": "turbulence", "explanation": "wb_01: mean NIS 9.6 above 6.1"}]
    write_json(res / "windbox.json", wb)
    dg = json.loads((res / "diagnosis.json").read_text())
    dg["symptoms"] = [{"explanation": "scale_az +19 % is beyond what an accelerometer has"}]
    dg["ambiguous"] = [{"explanation": "lag or delay on pda"}]
    write_json(res / "diagnosis.json", dg)
    rep = collect_report(camp, res)
    flags = rep.section("summary").tables[1].rows
    said = "\n".join(f"{a}: {b}" for a, b in flags)
    for expected in ("calibrate: not a calibration", "calibrate: K_beta is at a bound",
                     "calibrate: pdb: Theil's U 0.70 > 0.5",
                     "calibrate: dyn_02: channel az left out (saturated)",
                     "windbox: wb_01: mean NIS 9.6", "diagnose: symptom: scale_az +19 %",
                     "diagnose: ambiguous: lag or delay on pda", "Tower flyby: not run"):
        assert expected in said, said
    rows = {r[0]: r for r in rep.section("summary").tables[0].rows}
    assert rows["K_beta"][4] == "at a bound"


def test_test_program_is_computed_from_the_flight_data(full):
    rep = collect_report(full["campaign"], full["results"], full["flyby"])
    by_kind = {r[0]: r for r in rep.section("test_program").tables[0].rows}
    assert by_kind["dynamic"][1] == "2" and by_kind["dynamic"][3] == "0.30 – 0.46"
    assert by_kind["dynamic"][4] == "9000 – 16000"     # FL90 and FL160
    table1 = rep.section("test_program").tables[2]
    assert table1.columns[0] == "flaps [deg]" and len(table1.rows) == 4
    assert sum(c == "×" for r in table1.rows for c in r) == 16   # the 16 passes of Table 1
    row14 = next(r for r in table1.rows if r[0] == "14")
    assert [table1.columns[i] for i, c in enumerate(row14) if c == "×"] == ["120", "140",
                                                                           "160", "190"]


def test_bands_redrawn_from_json_equal_the_fit_objects(full):
    """The JSON carries what the figure needs: the bands drawn from it are the fit's."""
    cal = full["cal"]
    pe = read_position_error_file(full["results"] / "position_error.json")
    v = np.linspace(60.0, 125.0, 7)
    for src in ("noseboom", "basic"):
        y, half, _ = polynomial_bands(pe.fits[src], v)
        lo, hi = cal.speed_fits[src].confidence_band(v, cal.level)
        np.testing.assert_allclose(y, 0.5 * (lo + hi), rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(half, 0.5 * (hi - lo), rtol=1e-8)


def test_drawn_bands_cover_the_true_curve_and_new_passes_at_their_level():
    """Known truth: over 600 simulated sets of 16 passes, the 95 % confidence band drawn from
    the JSON holds the true dp(V) curve, and the prediction band a new pass, 95 % of the time
    at each speed (binomial 3-sigma: +-0.027)."""
    from flyby.static.position_error import NO_OUTLIERS, fit_polynomial
    from flyby.static.static_calibration import _fit_json

    rng = np.random.default_rng(20261222)
    c_true = np.array([-150.0, 4.0, -0.02])                      # dp [Pa], V [m/s]
    v = np.linspace(62.0, 124.0, 5)
    truth = np.polynomial.polynomial.polyval(v, c_true)
    n_sets, sigma = 600, 6.0
    inside_conf = np.zeros(v.size)
    inside_pred = np.zeros(v.size)
    for _ in range(n_sets):
        x = rng.uniform(60.0, 125.0, 16)
        y = np.polynomial.polynomial.polyval(x, c_true) + rng.normal(0.0, sigma, x.size)
        fit = fit_polynomial(x, y, degree=2, outliers=NO_OUTLIERS)
        doc = json.loads(json.dumps(_fit_json(fit, "vcas", "m/s", "Pa", 0.95)))
        yfit, half_conf, half_pred = polynomial_bands(SourceFit.from_dict("noseboom", doc, "t"),
                                                      v, y - fit.predict(x))
        inside_conf += np.abs(yfit - truth) <= half_conf
        new = truth + rng.normal(0.0, sigma, v.size)
        inside_pred += np.abs(yfit - new) <= half_pred
    tol = 3 * np.sqrt(0.95 * 0.05 / n_sets)
    np.testing.assert_allclose(inside_conf / n_sets, 0.95, atol=tol)
    np.testing.assert_allclose(inside_pred / n_sets, 0.95, atol=tol)


def test_missing_results_are_listed_as_not_run_with_their_command(tmp_path):
    rng = np.random.default_rng(3)
    camp = _campaign(tmp_path / "campaign", rng)
    res = tmp_path / "results"
    res.mkdir()
    _results(res, camp, rng, with_windbox=False)
    (res / "diagnosis.json").unlink()
    rep = collect_report(camp, res)
    st = {s.key: s.status for s in rep.sections}
    assert st["flyby"] == "not run" and st["windbox"] == "not run"
    assert st["diagnosis"] == "not run" and st["flow_angles"] == "complete"
    assert rep.section("windbox").commands == (f"flowangles windbox {camp} --out {res}",)
    assert rep.section("diagnosis").commands == (f"flowangles diagnose {camp} --out {res}",)
    assert rep.section("flyby").commands[0] == f"flyby process PHOTO_DIR --out {res}"
    assert rep.section("windbox").figures == () and rep.section("diagnosis").tables == ()
    concl = " ".join(rep.section("conclusions").text)
    assert "Not run, hence not concluded on: Tower flyby, Wind box" in concl
    assert "wind box gives" not in concl and "diagnosis found" not in concl
    page = render_html(replace(rep, sections=tuple(replace(s, figures=()) for s in
                                                   rep.sections)))   # text only: fast
    assert page.count('data-status="not run"') == 3
    assert "flowangles diagnose" in page


def test_flybys_without_static_calibration_is_partial(tmp_path):
    rng = np.random.default_rng(10)
    camp = _campaign(tmp_path / "sim" / "campaign", rng, windbox=False)
    (camp / "flyby_log.csv").write_text("t,pst\n0,1e5\n1,1e5\n")
    fly = tmp_path / "sim" / "flyby"
    fly.mkdir()
    (fly / "site.toml").write_text(SITE)
    write_flybys_csv(fly / "flybys.csv", [FlybyRow("a.png", "east", 10.0, 45.2, 0.3),
                                          FlybyRow("b.png", "west", 10.5, status="no lights")])
    rep = collect_report(camp, tmp_path / "results")          # flyby folder found as sibling
    sec = rep.section("flyby")
    assert sec.status == "partial"
    assert sec.commands == (f"flyby static {fly} --flight {camp / 'flyby_log.csv'} --out "
                            f"{tmp_path / 'results'}",)
    assert "2 photographs evaluated: 1 with a height (0 from manual picks); without: 1 × no " \
           "lights." in sec.text
    assert sec.text[0].startswith("Site: runway elevation 83.0 m, QNH 1012.0 hPa")
    assert [f.key for f in sec.figures] == ["photo_heights"]


def test_windbox_not_applicable_without_windbox_maneuvers(tmp_path):
    camp = _campaign(tmp_path / "c", np.random.default_rng(4), windbox=False)
    rep = collect_report(camp, tmp_path / "nothing_yet")
    assert rep.section("windbox").status == "not applicable"
    assert rep.section("flow_angles").status == "not run"
    assert rep.section("flow_angles").commands == (
        f"flowangles calibrate {camp} --out {tmp_path / 'nothing_yet'}",)
    assert rep.section("estimates").status == "not run"


def test_no_mach_in_the_flight_data_omits_the_mach_figures_and_says_so(tmp_path):
    camp = tmp_path / "c"
    camp.mkdir()
    t = np.arange(0, 10, 0.1)
    write_flight_csv(camp / "m.csv", {"t": t, "pda": 100 + t, "pdb": 200 - t,
                                      "pdyn": np.full(t.size, 5000.0)})
    write_campaign_toml(camp, "bare", {"probe_position_m": [8.6, 0, 0.5]}, None,
                        [{"file": "m.csv", "kind": "dynamic"}])
    res = tmp_path / "r"
    res.mkdir()
    write_json(res / "estimates.json", {"parameters": {"K_alpha": _e(0.08, 0.001, "1/deg")}})
    rep = collect_report(camp, res)
    assert "envelope" not in {f.key for f in rep.figures}
    assert "k_vs_mach" not in {f.key for f in rep.figures}
    assert "1 maneuver(s) without Mach number" in " ".join(rep.section("test_program").text)
    assert "K against Mach is not drawn" in " ".join(rep.section("flow_angles").text)
    assert rep.section("test_program").tables[0].rows[0][3] == "-"
    assert "overview" in {f.key for f in rep.figures}      # the recorded signals, measured only


def test_html_is_self_contained_and_escaped(full):
    page = full["written"]["html"].read_text(encoding="utf-8")
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:|//)""", page)
    assert "url(" not in page and "@import" not in page
    assert "Synthetic &lt;b&gt;probe&lt;/b&gt; &amp; flight 2" in page
    assert "<b>probe</b>" not in page and "&lt;200 Pa&gt;" in page
    n_fig = int(re.search(r'data-expected-figures="(\d+)"', page).group(1))
    assert page.count('<img src="data:image/png;base64,') == n_fig >= 14
    assert "could not be drawn" not in page


def test_reproducibility_lists_sha256_of_every_input(full):
    rep = collect_report(full["campaign"], full["results"], full["flyby"], "flowangles report x")
    rows = {r[0]: r for r in rep.section("reproducibility").tables[1].rows}
    for role in ("campaign", "maneuver:dyn_01", "site", "flybys", "position_error",
                 "estimates", "windbox", "diagnosis", "fit_timehistories", "photo"):
        path = rows[role][1]
        assert rows[role][3] == hashlib.sha256(Path(path).read_bytes()).hexdigest(), role
    cmds = {r[0]: r for r in rep.section("reproducibility").tables[2].rows}
    assert cmds["position_error"][3] == "flyby static flyby --flight log.csv --out results"
    assert cmds["report"][1] == "flowangles report x"
    versions = dict(rep.section("reproducibility").tables[0].rows)
    assert versions["numpy"] == np.__version__


def test_timehistories_round_trip_and_validation(tmp_path):
    t = np.arange(6.0)
    th0 = TimeHistories.from_samples(t, ["a"] * 3 + ["b"] * 3, {"pda": t * 2},
                                     {"pda": t * 2 + 1}, {"pda": t}, "delays zero", mach=t / 10)
    th = read_timehistories(write_timehistories(tmp_path / "th.npz", th0))
    assert th.maneuvers == ("a", "b") and th.channels == ("pda",)
    np.testing.assert_array_equal(th.estimated["pda"][th.rows("b")], [7, 9, 11])
    assert th.nodelay_label == "delays zero" and th.nodelay_names == ("a", "b")
    with pytest.raises(ValueError, match="same channels"):
        TimeHistories.from_samples(t, ["a"] * 6, {"pda": t}, {"pdb": t})
    with pytest.raises(ValueError, match="'measured_pda' has shape"):
        TimeHistories.from_samples(t, ["a"] * 6, {"pda": t[:3]}, {"pda": t})
    with pytest.raises(ValueError, match="'maneuver' has shape"):
        TimeHistories.from_samples(t, ["a"] * 5, {"pda": t}, {"pda": t})
    with pytest.raises(TypeError, match="FitHistories.from_samples"):
        write_timehistories(tmp_path / "x.npz", {"t": t})
    np.savez(tmp_path / "y.npz", t=t, maneuver=np.array(["a"] * 6))
    with pytest.raises(ValueError, match="no channel with both"):
        read_timehistories(tmp_path / "y.npz")
    (tmp_path / "z.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="not a readable .npz"):
        read_timehistories(tmp_path / "z.npz")


@pytest.mark.parametrize("name, content, match", [
    ("estimates.json", "{\"parameters\": {", "estimates.json: malformed JSON at line 1"),
    ("estimates.json", json.dumps({"parameters": {"K_alpha": {"value": "0.08"}}}),
     r"parameters.K_alpha: 'value' must be a number, got '0.08'"),
    ("estimates.json", json.dumps({"parameters": {"K_alpha": {"value": 0.08, "std": "x"}}}),
     "'std' must be a number or null"),
    ("estimates.json", json.dumps({"fit": {}}), "key 'parameters' missing"),
    ("windbox.json", json.dumps([1, 2]), "expected a JSON object"),
    ("diagnosis.json", json.dumps({"findings": {}}), "'findings' must be a list"),
    ("diagnosis.json", json.dumps({"findings": [{"channel": "pda"}]}), r"findings\[0\]"),
    ("position_error.json", json.dumps({"noseboom": {"coefficients": [1, 2],
                                                     "covariance": [[1]]}, "points": []}),
     "noseboom.covariance must be 2x2"),
    ("position_error.json", json.dumps({"points": 3}), "'points' must be a list"),
])
def test_bad_result_files_name_file_and_key(tmp_path, name, content, match):
    camp = _campaign(tmp_path / "c", np.random.default_rng(5), windbox=False)
    res = tmp_path / "r"
    res.mkdir()
    (res / name).write_text(content)
    with pytest.raises(ValueError, match=match):
        read_report_inputs(camp, res)


def test_photo_is_reduced_and_a_broken_one_is_named(tmp_path):
    import matplotlib.image as mpimg

    from flowangles.report import read_photo

    mpimg.imsave(tmp_path / "big_overlay.png", np.random.default_rng(0).random((900, 2400)))
    img = read_photo(tmp_path / "big_overlay.png", max_px=600)
    assert img.shape == (225, 600, 3) and img.dtype == np.uint8
    (tmp_path / "bad_overlay.png").write_bytes(b"\x89PNG broken")
    with pytest.raises(ValueError, match="bad_overlay.png: not a readable image"):
        read_photo(tmp_path / "bad_overlay.png")


def test_bad_folders(tmp_path):
    camp = _campaign(tmp_path / "c", np.random.default_rng(6), windbox=False)
    (tmp_path / "file").write_text("x")
    with pytest.raises(ValueError, match="results_dir: .* is a file"):
        read_report_inputs(camp, tmp_path / "file")
    with pytest.raises(ValueError, match="flyby_dir: no such folder"):
        read_report_inputs(camp, tmp_path, tmp_path / "nope")
    with pytest.raises(ValueError, match="out_dir: .* is a file"):
        build_report(camp, tmp_path, tmp_path / "file")
    with pytest.raises(FileNotFoundError):
        read_report_inputs(tmp_path / "no_campaign", tmp_path)


def test_format_and_ratio():
    assert fmt_pm(0.081923, 0.000213, "1/deg") == "0.08192 ± 0.00021 1/deg"
    assert fmt_pm(131.04, 2.0) == "131.0 ± 2.0" and fmt_pm(None) == "-"
    assert fmt_pm(12.5, None, "-") == "12.5"
    assert fmt_pm(0.13, 0.004, "s") == "0.130 ± 0.004 s"      # 400: one digit
    assert fmt_pm(1234.0, 360.0) == "1200 ± 400"
    c = ParameterEstimate("C_A1", 12.03, 0.02, "deg")
    inv, s = ratio_estimate(c)
    h = 1e-6
    deriv = (1 / (12.03 + h) - 1 / (12.03 - h)) / (2 * h)
    assert inv == pytest.approx(1 / 12.03) and s == pytest.approx(abs(deriv) * 0.02, rel=1e-6)


def test_command_line_writes_both_files_and_prints_the_path(tmp_path, capsys):
    from flyby.clikit import build_parser, run_cli

    camp = _campaign(tmp_path / "campaign", np.random.default_rng(8), windbox=False)
    res = tmp_path / "results"
    res.mkdir()
    write_json(res / "diagnosis.json", {"initial_cost": 10.0, "final_cost": 10.0,
                                        "findings": []})
    parser = build_parser("flowangles", "", "0", ["flowangles.commands.report"])
    out = tmp_path / "out"
    rc = run_cli(parser, ["report", str(camp), "--results", str(res), "--out", str(out)])
    assert rc == 0
    assert capsys.readouterr().out.strip().endswith(str(out / "report.html"))
    assert (out / "report.pdf").read_bytes()[:5] == b"%PDF-"
    page = (out / "report.html").read_text()
    assert f"flowangles report {camp} --out {out} --results {res}" in page
    assert "No finding: the starting model explains the data." in page
    assert not list(out.glob(".*.tmp"))                       # atomic writes left nothing
    rc = run_cli(parser, ["report", str(tmp_path / "missing"), "--out", str(out)])
    assert rc == 2 and "error" in capsys.readouterr().err


def test_unreadable_maneuver_is_listed_not_fatal(tmp_path):
    camp = _campaign(tmp_path / "campaign", np.random.default_rng(9), windbox=False)
    text = (camp / "ss_01.csv").read_text().splitlines()
    (camp / "ss_01.csv").write_text("\n".join(text[:100] + text[300:]) + "\n")   # a 10 s gap
    rep = collect_report(camp, tmp_path / "results")
    tp = rep.section("test_program")
    bad = next(t for t in tp.tables if t.key == "program_unreadable")
    assert bad.rows[0][:2] == ("ss_01", "sideslip") and "gap" in bad.rows[0][2]
    assert [r[0] for r in tp.tables[1].rows] == ["dyn_01", "dyn_02"]
    assert "1 more could not be read" in tp.text[0]


def test_html_in_headless_chromium(full, tmp_path):
    dom = dump_dom(full["written"]["html"])
    body = re.search(r"<body[^>]*>", dom).group(0)
    assert 'data-check="ok"' in body, body
    n_fig = int(re.search(r'data-expected-figures="(\d+)"', body).group(1))
    assert f'data-images="{n_fig}"' in body
    n_tab = int(re.search(r'data-expected-tables="(\d+)"', body).group(1))
    assert f'data-tables="{n_tab}"' in body and n_tab >= 15
    png = screenshot(full["written"]["html"], tmp_path / "first.png")
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.shape[0] >= 1000 and img[..., :3].std() > 0.05


def test_browser_check_detects_a_broken_figure_and_a_missing_table(tmp_path):
    sec = Section("a", "A", "complete", ("text",), (Table("T", ("col",), (("1",),), key="t"),),
                  (FigureSpec("f", "a line", lambda fig: fig.add_subplot().plot([0, 1]),
                              (3, 2)),))
    page = render_html(Report("title", "campaign", "today", (sec,)))
    (tmp_path / "ok.html").write_text(page)
    assert 'data-check="ok"' in dump_dom(tmp_path / "ok.html")
    broken = re.sub(r"base64,[^\"]+", "base64,AAAA", page).replace(
        '<table class="report-table"', "<table")
    (tmp_path / "broken.html").write_text(broken)
    body = re.search(r"<body[^>]*>", dump_dom(tmp_path / "broken.html")).group(0)
    assert 'data-check="fail: 1 figure(s) not rendered; 0 of 1 tables"' in body, body


def test_pdf_every_page_rendered_and_not_blank(full, tmp_path):
    pages = pdf_pages(full["written"]["pdf"], tmp_path / "pages")
    rep = collect_report(full["campaign"], full["results"], full["flyby"])
    assert len(pages) >= len(rep.sections) + 1 + len(rep.figures) // 2
    stds = [float(p.std()) for p in pages]
    dark = [float((p < 200).mean()) for p in pages]
    assert min(stds) > 8.0, stds
    assert min(dark) > 0.004, dark


def test_pdf_check_detects_a_blank_page(tmp_path):
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    with PdfPages(tmp_path / "b.pdf") as pdf:
        pdf.savefig(Figure(figsize=(8.27, 11.69)))
    pages = pdf_pages(tmp_path / "b.pdf", tmp_path / "bp")
    assert len(pages) == 1 and pages[0].std() < 1.0


def test_a_huge_overlay_is_refused_from_its_header_before_decoding(tmp_path):
    import struct
    import zlib

    from flowangles.report import read_photo

    ihdr = struct.pack(">IIBBBBB", 30000, 30000, 8, 2, 0, 0, 0)
    png = (b"\x89PNG\r\n\x1a\n" + struct.pack(">I", len(ihdr)) + b"IHDR" + ihdr
           + struct.pack(">I", zlib.crc32(b"IHDR" + ihdr)))
    (tmp_path / "big_overlay.png").write_bytes(png)
    with pytest.raises(ValueError, match=r"big_overlay.png: overlay photograph of 30000 x "
                                         r"30000 px .* it was not decoded"):
        read_photo(tmp_path / "big_overlay.png")

"""``flowangles calibrate``: campaign folder in, estimates.json, time histories, figures out."""

import json

import numpy as np
import pytest

from flowangles.campaign import write_campaign_toml
from flowangles.cli import main
from flowangles.simulation.synthetic_fpr import FlightConditions, synthetic_campaign
from flyby.io.flightdata import write_flight_csv

IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}
AIRCRAFT = {"probe_position_m": [8.6, 0.0, 0.5], "imu_position_m": [0.0, 0.0, 0.0]}
PROBE = {"k_alpha_per_deg": 0.079, "k_beta_per_deg": 0.079}


def _campaign(folder, seed=0, n=2, duration=20.0, model=None, drop=(), truth=None,
              kinds=None, **kw):
    """A campaign folder of synthetic maneuvers (known truth) written as CSV files."""
    man, tr = synthetic_campaign(np.random.default_rng(seed), n_maneuvers=n,
                                 duration_s=duration, noise=IMU, truth=truth, **kw)
    folder.mkdir(parents=True, exist_ok=True)
    entries = []
    for i, (name, ch) in enumerate(man.items()):
        write_flight_csv(folder / f"{name}.csv", {k: v for k, v in ch.items() if k not in drop},
                         precision=12)
        entries.append({"file": f"{name}.csv", "kind": (kinds or ["dynamic"] * n)[i],
                        "name": name})
    write_campaign_toml(folder, "synthetic", AIRCRAFT, PROBE, entries, model=model)
    return man, tr


@pytest.fixture(scope="module")
def run_default(tmp_path_factory):
    """The default run on a 2-maneuver campaign, its output folder and the printed lines."""
    root = tmp_path_factory.mktemp("cal")
    _, tr = _campaign(root / "camp")
    import contextlib
    import io

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = main(["calibrate", str(root / "camp"), "--out", str(root / "out")])
    return rc, root / "out", buf.getvalue(), tr


def test_default_run_writes_contract_files(run_default):
    rc, out, printed, tr = run_default
    assert rc == 0, printed
    doc = json.loads((out / "estimates.json").read_text())
    assert set(doc["parameters"]) == {"K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha",
                                      "tau_beta", "tau_q", "bias_ax", "bias_ay", "bias_az"}
    for name, e in doc["parameters"].items():
        assert set(e) >= {"value", "std", "std_cr", "unit"}, name
        assert e["std"] > 0 and e["std_cr"] > 0
    assert doc["parameters"]["K_alpha"]["unit"] == "1/deg"
    assert doc["parameters"]["tau_q"]["unit"] == "s"
    fit = doc["fit"]
    assert fit["success"] is True and fit["iterations"] >= 1 and np.isfinite(fit["cost"])
    assert set(fit["residual_rms"]) >= {"pda", "pdb", "vtas", "phi", "theta", "psi", "h"}
    prov = doc["provenance"]
    assert prov["campaign"].endswith("campaign.toml")
    assert [m["name"] for m in prov["maneuvers"]] == ["m0", "m1"]
    assert prov["options"]["estimate"][0] == "K_alpha" and prov["options"]["method"] == \
        "output-error"
    # near the truth: K within 1 %, delays within 5 ms
    for k in ("K_alpha", "K_beta"):
        assert abs(doc["parameters"][k]["value"] / tr[k] - 1) < 0.01
    for k in ("tau_alpha", "tau_beta"):
        assert abs(doc["parameters"][k]["value"] - tr[k]) < 0.005
    # progress per iteration, and the summary
    assert "iteration  1: cost" in printed and "wrote" in printed
    for png in ("fit_m0.png", "fit_m1.png", "overview.png", "k_vs_mach.png"):
        assert (out / png).stat().st_size > 10_000, png
    assert not list(out.glob(".*tmp"))


def test_timehistories_file_layout(run_default):
    _, out, _, _ = run_default
    with np.load(out / "fit_timehistories.npz", allow_pickle=False) as z:
        m = z["maneuver"]
        assert list(dict.fromkeys(m)) == ["m0", "m1"]
        assert z["t"].size == m.size and z["t"].dtype == np.float64
        for c in ("pda", "pdb"):
            for kind in ("measured", "estimated", "nodelay"):  # nodelay: paper Fig. 8
                assert z[f"{kind}_{c}"].shape == m.shape
        for k in ("mach", "alpha_deg", "beta_deg"):
            assert z[k].shape == m.shape
        # the reconstructed angle is what pda measures (Eq. 4 with the estimates)
        doc = json.loads((out / "estimates.json").read_text())
        p = doc["parameters"]
        sel = m == "m0"
        resid = z["measured_pda"][sel] - z["estimated_pda"][sel]
        assert np.sqrt(np.nanmean(resid**2)) < 20.0
        assert np.nanmax(np.abs(z["alpha_deg"])) < 15.0 and p["K_alpha"]["value"] > 0
    from flowangles.timehistories import read_timehistories

    th = read_timehistories(out / "fit_timehistories.npz")
    assert th.maneuvers == ("m0", "m1") and "pda" in th.channels and th.mach is not None


def test_model_table_then_command_line_options(tmp_path):
    _campaign(tmp_path / "c", seed=1, n=1, model=["K_alpha", "K_beta", "bias_pda", "bias_pdb",
                                                  "tau_alpha", "tau_beta"])
    out = tmp_path / "o"
    assert main(["calibrate", str(tmp_path / "c"), "--out", str(out), "--quiet",
                 "--no-figures"]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    assert set(doc["parameters"]) == {"K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha",
                                      "tau_beta"}
    assert not list(out.glob("*.png"))
    assert main(["calibrate", str(tmp_path / "c"), "--out", str(out), "--quiet", "--no-figures",
                 "--add", "bias_ax,bias_ay", "--fix", "tau_beta=0.13", "bias_pdb"]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    assert set(doc["parameters"]) == {"K_alpha", "K_beta", "bias_pda", "tau_alpha", "bias_ax",
                                      "bias_ay"}
    assert doc["provenance"]["options"]["fixed"] == {"tau_beta": 0.13}
    assert main(["calibrate", str(tmp_path / "c"), "--out", str(out), "--quiet", "--no-figures",
                 "--estimate", "K_alpha", "K_beta", "bias_pda", "bias_pdb"]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    assert set(doc["parameters"]) == {"K_alpha", "K_beta", "bias_pda", "bias_pdb"}


def test_position_error_file_corrects_pdyn(tmp_path):
    """pdyn recorded with a noseboom static error: the position_error.json restores K."""
    man, tr = synthetic_campaign(np.random.default_rng(2), n_maneuvers=1, duration_s=20.0)
    from flyby.physics.airdata import cas_from_impact_pressure

    coeffs = [-10.0, 0.25, 0.0085]
    ch = dict(man["m0"])
    v = cas_from_impact_pressure(ch["pdyn"])
    ch["pdyn"] = ch["pdyn"] - (coeffs[0] + coeffs[1] * v + coeffs[2] * v**2)
    (tmp_path / "c").mkdir()
    write_flight_csv(tmp_path / "c" / "m0.csv", ch, precision=12)
    write_campaign_toml(tmp_path / "c", "pe", AIRCRAFT, PROBE,
                        [{"file": "m0.csv", "kind": "dynamic"}])
    pe = tmp_path / "position_error.json"
    pe.write_text(json.dumps({"noseboom": {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa",
                                           "coefficients": coeffs}}))
    k = {}
    for label, extra in (("raw", []), ("fixed", ["--position-error", str(pe)])):
        assert main(["calibrate", str(tmp_path / "c"), "--out", str(tmp_path / label),
                     "--quiet", "--no-figures", *extra]) == 0
        doc = json.loads((tmp_path / label / "estimates.json").read_text())
        k[label] = doc["parameters"]["K_alpha"]["value"]
    assert k["raw"] / tr["K_alpha"] - 1 > 0.01
    assert abs(k["fixed"] / tr["K_alpha"] - 1) < 0.003
    assert doc["provenance"]["options"]["position_error"]["noseboom_coefficients"] == coeffs


def test_biases_per_maneuver_and_mach_bands(tmp_path):
    man, tr = _campaign(tmp_path / "c", seed=3, n=3, duration=15.0,
                        truth={"bias_pdb": 200.0},
                        conditions=FlightConditions(speed_range=(150.0, 200.0)))
    mach = np.concatenate([m["mach"] for m in man.values()])
    edge = float(np.round(np.median(mach), 3))
    out = tmp_path / "o"
    assert main(["calibrate", str(tmp_path / "c"), "--out", str(out), "--quiet",
                 "--no-figures", "--biases-per-maneuver", "--mach-bands", f"{edge}"]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    p = doc["parameters"]
    assert {"K_alpha_mach1", "K_alpha_mach2", "K_beta_mach1", "K_beta_mach2"} <= set(p)
    assert "K_alpha" not in p
    assert p["K_alpha_mach1"]["mach"] < edge < p["K_alpha_mach2"]["mach"]
    assert p["K_alpha_mach1"]["band"] == [None, edge]
    for k in ("K_alpha_mach1", "K_alpha_mach2", "K_beta_mach1", "K_beta_mach2"):
        assert abs(p[k]["value"] / 0.0819 - 1) < 0.01, k
    assert p["bias_pda"]["per_maneuver"] is True
    per = [m["parameters"]["bias_pda"]["value"] for m in doc["maneuvers"]]
    assert len(per) == 3 and np.mean(per) == pytest.approx(p["bias_pda"]["value"])
    assert all(abs(b - tr["bias_pda"]) < 15 for b in per)


def test_non_convergence_exits_1_and_writes_result(tmp_path, capsys):
    _campaign(tmp_path / "c", seed=4, n=1, duration=10.0)
    rc = main(["calibrate", str(tmp_path / "c"), "--out", str(tmp_path / "o"), "--max-iter",
               "1", "--quiet", "--no-figures"])
    assert rc == 1
    assert "did not converge" in capsys.readouterr().err
    doc = json.loads((tmp_path / "o" / "estimates.json").read_text())
    assert doc["fit"]["success"] is False and "maximum number" in doc["fit"]["message"]


@pytest.mark.parametrize("args,drop,match", [
    ([], ("pda", "pdb"), r"'pda'.* missing; the analysis 'flow-angle calibration'"),
    (["--kinds", "windbox"], (), "no maneuver of kind windbox"),
    (["--estimate", "K_gamma"], (), "unknown parameter 'K_gamma'"),
    (["--fix", "bias_p"], (), "'bias_p' is not estimated"),
    (["--fix", "tau_q=fast"], (), "expected a number"),
    (["--mach-bands", "0.9"], (), r"band 2 \(Mach 0.9 to above\) holds 0 samples"),
    (["--mach-bands", "0.5,0.4"], (), "mach_bands must be increasing"),
    (["--max-iter", "0"], (), "--max-iter must be >= 1"),
    (["--position-error", "PE"], (), "needs a 'noseboom' object"),
])
def test_bad_input_is_a_clear_error(tmp_path, capsys, args, drop, match):
    _campaign(tmp_path / "c", seed=5, n=1, duration=8.0, drop=drop)
    (tmp_path / "PE").write_text(json.dumps({"basic": {}}))
    args = [str(tmp_path / "PE") if a == "PE" else a for a in args]
    rc = main(["calibrate", str(tmp_path / "c"), "--out", str(tmp_path / "o"), "--quiet",
               "--no-figures", *args])
    err = capsys.readouterr().err
    assert rc == 2
    import re

    assert re.search(match, err), err
    if drop:
        assert "m0.csv" in err


def test_argument_errors(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["calibrate", str(tmp_path), "--method", "kalman"])
    assert "invalid choice" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["calibrate", str(tmp_path), "--kinds", "dynamic,loops"])
    assert "kinds must be among" in capsys.readouterr().err
    assert main(["calibrate", str(tmp_path / "none")]) == 2
    assert "campaign.toml" in capsys.readouterr().err


def test_two_step_method_on_simulated_campaign(tmp_path, capsys):
    sim = tmp_path / "sim"
    assert main(["simulate", "--out", str(sim), "--small", "--gps-all", "--quiet",
                 "--k-alpha", "0.0819", "--k-beta", "0.0819"]) == 0
    out = tmp_path / "out"
    truth = json.loads((sim / "truth.json").read_text())
    (tmp_path / "pe.json").write_text(json.dumps(truth["position_error"]))
    assert main(["calibrate", str(sim / "campaign"), "--method", "two-step", "--still-air",
                 "--position-error", str(tmp_path / "pe.json"),
                 "--no-figures", "--quiet", "--out", str(out)]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    assert doc["provenance"]["options"]["method"] == "two-step"
    p = doc["parameters"]
    for k in ("K_alpha", "K_beta"):
        assert abs(p[k]["value"] - 0.0819) < 0.01 * 0.0819
    assert abs(p["bias_pda"]["value"] - 131.0) < max(5.0, 3 * p["bias_pda"]["std"])
    assert abs(p["tau_alpha"]["value"] - 0.13) < 0.01
    # Without GPS velocities the two-step method is refused with a clear message.
    assert main(["simulate", "--out", str(tmp_path / "nogps"), "--small", "--quiet"]) == 0
    capsys.readouterr()
    assert main(["calibrate", str(tmp_path / "nogps" / "campaign"), "--method", "two-step",
                 "--quiet", "--no-figures", "--out", str(tmp_path / "o2")]) == 2
    assert "gps" in capsys.readouterr().err.lower()


def test_scale_factors_from_model_table_and_add(tmp_path):
    """``scale_az`` named in [model] estimate and ``scale_q`` added by --add: both in
    estimates.json with unit "-", the simulated scale_az = 0.01 within 3 std."""
    default = ["K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta", "tau_q",
               "bias_ax", "bias_ay", "bias_az"]
    _campaign(tmp_path / "c", seed=20, model=default + ["scale_az"], truth={"scale_az": 0.01})
    out = tmp_path / "o"
    assert main(["calibrate", str(tmp_path / "c"), "--out", str(out), "--quiet",
                 "--no-figures", "--add", "scale_q"]) == 0
    doc = json.loads((out / "estimates.json").read_text())
    assert set(doc["parameters"]) == set(default) | {"scale_az", "scale_q"}
    az, q = doc["parameters"]["scale_az"], doc["parameters"]["scale_q"]
    assert az["unit"] == "-" and q["unit"] == "-"
    assert abs(az["value"] - 0.01) < 3 * az["std"] and az["std"] < 0.005
    assert abs(q["value"]) < 3 * q["std"]


def _fake_result(names, lengths, outputs, rng):
    """The attributes of a CalibrationResult that its time histories read."""
    from types import SimpleNamespace

    edges = np.cumsum([0, *lengths])
    n = int(edges[-1])
    return SimpleNamespace(
        maneuver_names=tuple(names), segments=tuple(zip(edges[:-1], edges[1:], strict=True)),
        t=np.concatenate([np.arange(k) * 0.05 for k in lengths]), outputs=tuple(outputs),
        estimation=SimpleNamespace(outputs=rng.normal(size=(n, len(outputs)))),
        mach=np.full(n, 0.4), reconstructed={"alpha": np.full(n, 0.05), "beta": np.zeros(n)})


def test_fit_histories_layout_nodelay_and_errors(tmp_path):
    """The time histories object: the measured signals as recorded (NaN where a maneuver does
    not record a channel), the fit without delays only where it was made, the file layout,
    and the figures drawn from it without touching the caller's backend."""
    import matplotlib
    from matplotlib.figure import Figure

    from flowangles.calibration.estimates_file import EstimatesFile
    from flowangles.calibration.fit_histories import fit_histories
    from flowangles.calibration.plots import plot_delay_comparison, write_figures
    from flowangles.timehistories import read_timehistories

    rng = np.random.default_rng(4)
    res = _fake_result(["a", "b"], [60, 80], ["pda", "pdb"], rng)
    raw = {"a": {"pda": rng.normal(size=60), "pdb": rng.normal(size=60)},
           "b": {"pda": rng.normal(size=80)}}                       # b records no pdb
    nod = _fake_result(["a"], [60], ["pda"], rng)
    fit = fit_histories(res, raw, nod)
    assert fit.names == ("a", "b") and fit.channels == ("pda", "pdb")
    np.testing.assert_array_equal(fit.measured["pda"][fit.rows("b")], raw["b"]["pda"])
    assert np.all(np.isnan(fit.measured["pdb"][fit.rows("b")]))
    np.testing.assert_array_equal(fit.estimated["pdb"], res.estimation.outputs[:, 1])
    np.testing.assert_array_equal(fit.nodelay_of("a", "pda"), nod.estimation.outputs[:, 0])
    assert fit.nodelay_of("b", "pda") is None and fit.nodelay_of("a", "pdb") is None
    np.testing.assert_allclose(fit.alpha_deg, np.degrees(0.05))
    a = fit.arrays()
    assert list(a) == ["t", "maneuver", "mach", "alpha_deg", "beta_deg", "measured_pda",
                       "estimated_pda", "nodelay_pda", "measured_pdb", "estimated_pdb",
                       "nodelay_label", "maneuvers", "channels"]
    assert str(a["nodelay_label"]) == "fit without time delays (Eq. 4), 1 maneuvers"
    assert "nodelay_label" not in fit_histories(res, raw).arrays()
    np.savez(tmp_path / "fit.npz", **a)
    back = read_timehistories(tmp_path / "fit.npz")
    assert back.maneuvers == ("a", "b") and set(back.channels) == {"pda", "pdb"}
    with pytest.raises(ValueError, match=r"maneuvers lacks \['b'\], maneuvers of the result"):
        fit_histories(res, {"a": raw["a"]})
    with pytest.raises(ValueError, match=r"nodelay: maneuvers \['c'\] are not in the result"):
        fit_histories(res, raw, _fake_result(["c"], [10], ["pda"], rng))
    with pytest.raises(ValueError, match=r"maneuver 'x' is not in the time histories \(a, b\)"):
        plot_delay_comparison(fit, "x", fig=Figure())
    est = EstimatesFile.from_document({
        "parameters": {"K_alpha": {"value": 0.08, "std": 0.001, "unit": "1/deg"}},
        "fit": {"cost": 1.0, "iterations": 3, "residual_rms": {}}, "manufacturer":
        {"K_alpha": 0.079, "K_beta": 0.079}})
    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        written = write_figures(tmp_path, fit, est, {"a": "dynamic", "b": "sideslip"})
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    assert list(written) == ["fit_a.png", "overview.png", "sideslips.png", "k_vs_mach.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in written.values())


def test_calibration_config_options_and_their_errors(tmp_path):
    """The model names from the default, ``--estimate``, ``--add`` and ``--fix``; any other
    CalibrationConfig field as an option; an unknown option named."""
    from flowangles.calibration.io import calibration_config, model_names
    from flowangles.campaign import read_campaign

    man, _ = _campaign(tmp_path / "c", n=1, duration=10.0)
    camp = read_campaign(tmp_path / "c")
    names, held = model_names(camp, man, add=["bias_p,bias_q"], fix=["tau_q=0.05", "bias_az"])
    assert names[:2] == ("K_alpha", "K_beta") and names[-2:] == ("bias_p", "bias_q")
    assert "tau_q" not in names and "bias_az" not in names and held == {"tau_q": 0.05}
    cfg = calibration_config(camp, man, fix=["tau_q=0.05"], mach_bands=[0.5], still_air=True,
                             max_iter=7, input_noise=False, position_error=[1.0, 0.0, 0.0])
    assert cfg.mach_bands == (0.5,) and cfg.still_air and cfg.max_iter == 7
    assert not cfg.input_noise and cfg.start == {"tau_q": 0.05}
    assert cfg.pst_nb_position_error == (1.0, 0.0, 0.0) and cfg.colored
    assert cfg.probe_position_m == (8.6, 0.0, 0.5)
    with pytest.raises(ValueError, match=r"options: still_aire not among the CalibrationConfig"):
        calibration_config(camp, man, still_aire=True)
    with pytest.raises(ValueError, match=r"options: start not among"):
        calibration_config(camp, man, start={"K_alpha": 0.08})
    with pytest.raises(ValueError, match=r"--fix: 'tau_psi' is not estimated"):
        model_names(camp, man, fix=["tau_psi"])
    with pytest.raises(ValueError, match=r"--fix tau_q: expected a number after '=', got 'x'"):
        model_names(camp, man, fix=["tau_q=x"])

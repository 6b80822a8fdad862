"""Model discrepancy diagnosis (flowangles.diagnosis.search, flowangles diagnose) on simulated
campaigns with one concealed effect: the effect and its channel are named first, its size is
within 3 standard deviations of the truth and the cost drops; clean data yields no finding.

Campaigns: the simulator's small campaign (2 dynamic maneuvers of 30 s, one sideslip of 61 s,
realistic sensor noise), K constant and no delays unless concealed. Each diagnosis takes a
few seconds.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from flowangles.diagnosis.search import DiagnosisConfig, diagnose
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import SimulationConfig, default_campaign, simulate_maneuvers
from flyby.io.atomic import to_jsonable

CLEAN = dict(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,), tau_alpha=0.0, tau_beta=0.0,
             tau_q=0.0, dp_noseboom=(0.0, 0.0, 0.0))


def _campaign(seed=7, **effects):
    eff = replace(SensorEffects(**CLEAN), **effects)
    cfg = SimulationConfig(seed=seed, effects=eff, small=True)
    specs = [s for s in default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, cfg)}
    conf = DiagnosisConfig(probe_position_m=tuple(eff.declared("probe")),
                           imu_position_m=tuple(eff.declared("imu")))
    return man, conf


@pytest.fixture(scope="module")
def delayed():
    """pda recorded 0.1 s late (the paper's Fig. 8 -> 9 case)."""
    man, conf = _campaign(tau_alpha=0.1)
    events = []
    return diagnose(man, conf, events.append), events


def _within_3_std(f, truth):
    return abs(f.value - truth) <= 3 * f.std


def test_clean_data_yields_no_finding():
    man, conf = _campaign(seed=7)
    res = diagnose(man, conf)
    assert res.findings == () and res.ambiguous == () and res.unexplained == ()
    assert res.final_cost == res.initial_cost
    doc = res.to_diagnosis_json()
    assert doc["findings"] == []
    assert doc["summary"] == ["the starting model explains the data: no finding"]
    # upwash is collinear with K on pda/pdb: reported as absorbed, not tested
    assert {(a["effect"], a["channel"], a["by"]) for a in res.absorbed} == {
        ("upwash", "pda", "K_alpha"), ("upwash", "pdb", "K_beta")}


def test_time_delay_on_pda_is_named_sized_and_lowers_the_cost(delayed):
    res, events = delayed
    assert len(res.findings) == 1
    f = res.findings[0]
    assert (f.effect, f.channel, f.unit) == ("time_delay", "pda", "s")
    assert _within_3_std(f, 0.1) and f.std < 0.002
    assert f.cost_after < f.cost_before - 1000 and res.final_cost == f.cost_after
    assert f.rms_after["pda"] < 0.2 * f.rms_before["pda"]
    assert "pda lags the model by 0.1" in f.explanation and "residual RMS" in f.explanation
    assert "sensor_lag:pda" in f.preferred_over  # its confusable partner, refitted and worse
    # progress reports the finding when it is accepted, before the end
    kinds = [e["event"] for e in events]
    assert kinds.index("finding") < kinds.index("end")
    # the cross-correlation of recording and starting model peaks at the delay
    lags, xc = np.array(f.evidence["lags"]), np.array(f.evidence["xcorr"])
    assert abs(lags[np.argmax(xc)] - 0.1) <= 0.021


def test_diagnosis_json_has_the_contract_form(delayed):
    res, _ = delayed
    doc = json.loads(json.dumps(to_jsonable(res.to_diagnosis_json()), allow_nan=False))
    assert doc["initial_cost"] > doc["final_cost"]
    (f,) = doc["findings"]
    for key in ("effect", "channel", "value", "std", "unit", "cost_before", "cost_after",
                "explanation"):
        assert key in f
    assert f["parameters"]["tau_alpha"]["std"] >= f["parameters"]["tau_alpha"]["std_cr"]
    before = {(r["channel"], r["maneuver"]): r for r in doc["localisation"]["before"]}
    after = {(r["channel"], r["maneuver"]): r for r in doc["localisation"]["after"]}
    # the mismatch lived in pda in the dynamic maneuvers (fast inputs excite a delay; the
    # slow sideslip hardly) and is gone after the finding
    assert before[("pda", "dyn_01")]["above_floor"] and before[("pda", "dyn_02")]["above_floor"]
    assert not before[("pda", "ssl_01")]["above_floor"]
    assert not any(r["above_floor"] for r in after.values())
    assert not before[("theta", "dyn_01")]["above_floor"]
    step = doc["steps"][0]
    assert step["chosen"] == "time_delay:pda"
    assert min(c["p_value"] for c in step["candidates"]) < step["significance_level"]


def test_lever_arm_error_along_x():
    man, conf = _campaign(probe_position_error=(0.3, 0.0, 0.0))
    res = diagnose(man, conf)
    f = res.findings[0]
    assert (f.effect, f.channel) == ("lever_arm", "x")
    assert _within_3_std(f, 0.3) and f.std < 0.05
    assert "behind its declared position" in f.explanation


def test_gyro_bias():
    man, conf = _campaign(bias_gyro=(0.002, 0.0, 0.0))
    res = diagnose(man, conf)
    f = res.findings[0]
    assert (f.effect, f.channel, f.unit) == ("gyro_bias", "p", "rad/s")
    assert _within_3_std(f, 0.002)


def test_sensor_lag_is_told_from_a_delay():
    """A first-order lag of 0.08 s on pda is named as a lag, not as the delay it resembles
    (the multistep's harmonics tell them apart), and nothing is left ambiguous."""
    man, conf = _campaign(lag_alpha=0.08)
    res = diagnose(man, conf)
    assert [(f.effect, f.channel) for f in res.findings] == [("sensor_lag", "pda")], \
        res.summary()
    assert _within_3_std(res.findings[0], 0.08)
    assert not res.ambiguous


def test_config_validation():
    with pytest.raises(ValueError, match="alpha must be within"):
        DiagnosisConfig(probe_position_m=(8.6, 0, 0.5), alpha=0.7)
    with pytest.raises(ValueError, match="wald_threshold must be positive"):
        DiagnosisConfig(probe_position_m=(8.6, 0, 0.5), wald_threshold=0.0)
    with pytest.raises(ValueError, match="collinear must be within"):
        DiagnosisConfig(probe_position_m=(8.6, 0, 0.5), collinear=1.0)
    with pytest.raises(ValueError, match="max_refits must be >= 1"):
        DiagnosisConfig(probe_position_m=(8.6, 0, 0.5), max_refits=0)
    with pytest.raises(ValueError, match=r"effects: unknown \['gust'\]"):
        DiagnosisConfig(probe_position_m=(8.6, 0, 0.5), effects=("gust",))
    with pytest.raises(ValueError, match="config must be a DiagnosisConfig"):
        diagnose({}, {"probe_position_m": (8.6, 0, 0.5)})


def test_plots_draw_the_numbers_of_the_result(delayed):
    import matplotlib.pyplot as plt

    from flowangles.diagnosis.plots import (
        main_channel,
        plot_cost_steps,
        plot_finding,
        plot_localisation,
    )

    res, _ = delayed
    assert main_channel(res.findings[0]) == "pda"
    fig, axes = plt.subplots(1, 2)
    assert len(plot_finding(res, 0, axes)) > 4
    (line,) = plot_cost_steps(res, axes[0])
    np.testing.assert_allclose(line.get_ydata(), [res.initial_cost, res.findings[0].cost_after])
    arts = plot_localisation(res, axes[1], after=True)
    # the numbers written in the cells are the final model's residual RMS over its floor
    cells = {(round(t.get_position()[1]), round(t.get_position()[0])): float(t.get_text())
             for t in arts[1:]}
    chans, mans = list(res.outputs), list(res.maneuvers)
    for r in res.localisation_after:
        want = r.excess_model if np.isfinite(r.excess_model) else r.excess
        got = cells[chans.index(r.channel), mans.index(r.maneuver)]
        assert got == pytest.approx(want, abs=0.051), (r.channel, r.maneuver)
    with pytest.raises(ValueError, match="k must index one of the 1 findings, got 3"):
        plot_finding(res, 3, axes)
    plt.close(fig)


def test_figures_are_written_without_touching_the_callers_backend(delayed, tmp_path):
    import matplotlib

    from flowangles.diagnosis.plots import write_figures

    before = matplotlib.get_backend()
    matplotlib.use("svg")
    try:
        written = write_figures(tmp_path, delayed[0])
        assert matplotlib.get_backend() == "svg"
    finally:
        matplotlib.use(before)
    assert {"cost", "localisation", "finding_1"} <= set(written)
    assert all(p.stat().st_size > 1000 for p in written.values())
    assert written["cost"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_command_writes_diagnosis_json(tmp_path, capsys):
    from flowangles.cli import main
    from flowangles.simulation.io import write_simulation
    from flowangles.simulation.simulator import build_campaign

    eff = replace(SensorEffects(**CLEAN), tau_beta=0.08)
    cfg = SimulationConfig(seed=3, effects=eff, small=True)
    specs = [s for s in default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    write_simulation(tmp_path / "sim", build_campaign(cfg, specs), photos=False)
    out = tmp_path / "diag"
    assert main(["diagnose", str(tmp_path / "sim" / "campaign"), "--out", str(out),
                 "--kinds", "dynamic,sideslip"]) == 0
    text = capsys.readouterr().out
    assert "finding: time_delay on pdb" in text
    doc = json.loads((out / "diagnosis.json").read_text())
    assert doc["findings"][0]["effect"] == "time_delay"
    assert doc["findings"][0]["channel"] == "pdb"
    assert abs(doc["findings"][0]["value"] - 0.08) <= 3 * doc["findings"][0]["std"]
    assert "diagnose" in doc["provenance"]["command"]
    # the corrections used, named as in estimates.json (the simulator declares its ports)
    assert doc["provenance"]["position_error"] is None
    assert doc["provenance"]["static_port_position_m"] == [3.0, 0.0, 0.6]
    assert doc["provenance"]["geometric_height"] is True
    assert (out / "diagnosis_finding_1_time_delay_pdb.png").stat().st_size > 1000
    assert (out / "diagnosis_localisation.png").exists()
    assert main(["diagnose", str(tmp_path / "nowhere"), "--out", str(out)]) == 2


def test_a_finding_no_instrument_can_have_is_a_symptom():
    """An accelerometer scale factor of +19 % (issue 19) is beyond the plausible few %: the
    diagnosis reports it as a symptom with its likely causes, not as physics; 3 % passes."""
    from types import SimpleNamespace

    from flowangles.diagnosis.effects import PLAUSIBLE, Candidate
    from flowangles.diagnosis.search import _implausible

    cand = Candidate("scale_factor", "az", ("scale_az",), "-")

    def fit(names, params):
        r = SimpleNamespace(names=tuple(names), params=np.asarray(params, float),
                            std=np.full(len(names), 0.01), free=np.ones(len(names), bool))
        return SimpleNamespace(result=r)

    before = fit(["K_alpha"], [0.08])
    sym = _implausible(cand, fit(["K_alpha", "scale_az"], [0.08, 0.19]), before)
    assert sym is not None and sym["effect"] == "scale_factor" and sym["value"] == 0.19
    assert "symptom, not physics" in sym["explanation"] and "accel_bias" in sym["explanation"]
    assert sym["plausible"] == PLAUSIBLE["scale_factor"][0]
    assert _implausible(cand, fit(["K_alpha", "scale_az"], [0.08, 0.03]), before) is None


def test_a_scale_factor_against_1_g_elsewhere_is_a_symptom():
    """1 g in the steady stretches bounds the accelerometers' scale factor to about 2 %
    (issue 19): the simulator's az scale factor of 3 % is read from them within 1 %, a refit
    of 4.5 % (within the instruments' few %) where they show 0 % is a symptom naming 1 g, and
    the 3 % they show passes."""
    from types import SimpleNamespace

    from flowangles.diagnosis.effects import Candidate
    from flowangles.diagnosis.physical_bounds import steady_one_g
    from flowangles.diagnosis.search import _implausible

    man, _ = _campaign(seed=8, scale_accel=(0.0, 0.0, 0.03))
    one_g = steady_one_g(list(man.items()))
    assert one_g.axes == ("az",) and one_g.seconds > 20
    assert abs(one_g.scale - 0.03) < 0.01
    plain = steady_one_g(list(_campaign(seed=9)[0].items()))
    assert abs(plain.scale) < 0.01

    def fit(names, params):
        r = SimpleNamespace(names=tuple(names), params=np.asarray(params, float),
                            std=np.full(len(names), 0.002), free=np.ones(len(names), bool))
        return SimpleNamespace(result=r)

    cand = Candidate("scale_factor", "az", ("scale_az",), "-")
    before = fit(["K_alpha"], [0.08])
    sym = _implausible(cand, fit(["K_alpha", "scale_az"], [0.08, 0.045]), before, plain)
    assert sym is not None and sym["observed"] == plain.scale
    assert "read |a| = " in sym["explanation"] and "symptom, not physics" in sym["explanation"]
    assert _implausible(cand, fit(["K_alpha", "scale_az"], [0.08, 0.03]), before, one_g) is None
    # an axis that carries no gravity in the steady stretches is not bounded by them
    cx = Candidate("scale_factor", "ax", ("scale_ax",), "-")
    assert _implausible(cx, fit(["K_alpha", "scale_ax"], [0.08, 0.045]), before, plain) is None


def test_refits_in_two_worker_processes_equal_the_serial_ones(delayed, monkeypatch):
    """The refits of each step forked into 2 processes (flowangles.diagnosis.pool): the same
    findings, estimates, standard deviations, refit verdicts and events as in one process."""
    import flowangles.diagnosis.pool as diagnosis_pool

    serial, events = delayed
    man, conf = _campaign(tau_alpha=0.1)
    par_events, forked = [], []
    refits = diagnosis_pool.RefitPool.refits

    def counted(self, fit, jobs):
        forked.append(self._pool is not None and len(jobs) > 1)
        return refits(self, fit, jobs)

    monkeypatch.setattr(diagnosis_pool.RefitPool, "refits", counted)
    par = diagnose(man, replace(conf, workers=2), par_events.append)
    assert any(forked)
    assert [(f.effect, f.channel, f.value, f.std) for f in par.findings] == [
        (f.effect, f.channel, f.value, f.std) for f in serial.findings]
    np.testing.assert_array_equal(par.final.params, serial.final.params)
    np.testing.assert_array_equal(par.final.std, serial.final.std)
    assert [[(c.key, a["accepted"], a["wald"]) for c, a in s["refits"]] for s in par.steps] == [
        [(c.key, a["accepted"], a["wald"]) for c, a in s["refits"]] for s in serial.steps]
    assert [e["event"] for e in par_events] == [e["event"] for e in events]
    with pytest.raises(ValueError, match="workers must be >= 1"):
        replace(conf, workers=0)


def test_the_static_corrections_reach_the_fitted_channels():
    """DiagnosisConfig's basic position error and static ports give prepare_data calibrate's
    channels (``correct_static``): h and vtas of the c.g., not the ports' as recorded."""
    from flowangles.diagnosis.effect_models import Installation, prepare_data
    from flowangles.model.maneuver_channels import AirDataCorrections, correct_static

    man, conf = _campaign(seed=5)
    corr = dict(pst_position_error=(40.0, 0.0, 0.0), static_port_position_m=(3.0, 0.0, 0.6),
                geometric_height=True)
    conf = replace(conf, **corr)
    assert (conf.pst_position_error, conf.static_port_position_m, conf.geometric_height) == (
        (40.0, 0.0, 0.0), (3.0, 0.0, 0.6), True)
    inst = Installation(conf.probe_position_m, conf.imu_position_m)
    raw = prepare_data(man, inst)
    data = prepare_data(man, inst, corrections=AirDataCorrections(**corr))
    for name in ("h", "vtas"):
        j = data.outputs.index(name)
        want = np.concatenate([correct_static(n, {k: np.asarray(v, float) for k, v in m.items()},
                                              *corr.values())[name] for n, m in man.items()])
        keep = np.isfinite(data.z[:, j])
        assert np.allclose(data.z[keep, j], want[keep], rtol=0, atol=1e-9)
        # 40 Pa of position error: about 3.5 m of h; the ports' offset moves vtas too
        assert np.max(np.abs(data.z[keep, j] - raw.z[keep, j])) > (1.0 if name == "h"
                                                                   else 1e-3)


def test_command_passes_the_campaign_ports_and_the_basic_fit(tmp_path, monkeypatch):
    """diagnose reads --position-error's basic fit and [aircraft] static_port_position_m as
    calibrate does (commands.calibrate.read_position_error_fits) into DiagnosisConfig."""
    import flowangles.diagnosis.search as search
    from flowangles.cli import main
    from flowangles.simulation.io import write_simulation
    from flowangles.simulation.simulator import build_campaign

    cfg = SimulationConfig(seed=3, effects=SensorEffects(**CLEAN), small=True)
    specs = [s for s in default_campaign(cfg) if s.kind == "dynamic"][:1]
    write_simulation(tmp_path / "sim", build_campaign(cfg, specs), photos=False)
    pe = tmp_path / "position_error.json"
    fit = {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa"}
    pe.write_text(json.dumps({"noseboom": {**fit, "coefficients": [1.0, 0.0, 0.0]},
                              "basic": {**fit, "coefficients": [5.0, 0.1, 0.0]}}))
    seen = []

    class Stop(BaseException):
        """Not an Exception: past the command's error handling."""

    def fake(maneuvers, config, progress=None):
        seen.append(config)
        raise Stop

    monkeypatch.setattr(search, "diagnose", fake)
    with pytest.raises(Stop):
        main(["diagnose", str(tmp_path / "sim" / "campaign"), "--out", str(tmp_path / "d"),
              "--kinds", "dynamic", "--position-error", str(pe), "--no-figures"])
    (c,) = seen
    assert c.pst_nb_position_error == (1.0, 0.0, 0.0)
    assert c.pst_position_error == (5.0, 0.1, 0.0)
    assert c.static_port_position_m == (3.0, 0.0, 0.6)     # the simulator's campaign.toml
    assert c.geometric_height is True                       # every maneuver records oat


def test_finding_figure_stays_readable_on_a_whole_campaign():
    """40 maneuvers side by side: at most MAX_MANEUVER_LABELS names along the top; a score
    and a likelihood ratio of one size drawn from zero (not a log axis of one decade), each bar
    labelled with its number."""
    from types import SimpleNamespace

    import matplotlib.pyplot as plt

    from flowangles.diagnosis.plots import MAX_MANEUVER_LABELS, plot_evidence, plot_residuals

    n, per = 40, 50
    names = [f"dyn_{i + 1:02d}" for i in range(n)]
    rng = np.random.default_rng(0)
    finding = SimpleNamespace(
        effect="mach_dependence", channel="pda", unit="1/deg", value=-0.0056, evidence={},
        residuals_before=rng.normal(0, 10, (n * per, 1)),
        residuals_after=rng.normal(0, 9, (n * per, 1)),
        rms_before={"pda": 10.4}, rms_after={"pda": 9.9},
        tests={"score": 43.5, "lr": 42.0})
    result = SimpleNamespace(
        findings=[finding], outputs=("pda",), maneuvers=tuple(names),
        segments=tuple((i * per, (i + 1) * per) for i in range(n)),
        t=np.concatenate([np.arange(per) * 0.1 for _ in range(n)]))
    fig, (a0, a1) = plt.subplots(1, 2)
    plot_residuals(result, 0, a0)
    labels = [t.get_text().strip() for t in a0.texts]
    assert 2 <= len(labels) <= MAX_MANEUVER_LABELS and labels[0] == "dyn_01"
    arts = plot_evidence(result, 0, a1)
    assert a1.get_yscale() == "linear" and a1.get_ylim()[0] == 0.0
    assert [a.get_text() for a in arts if hasattr(a, "get_text")] == ["43.5", "42"]
    # decades apart: a log axis
    finding.tests = {"score": 5000.0, "lr": 12.0}
    a1.cla()
    plot_evidence(result, 0, a1)
    assert a1.get_yscale() == "log"
    plt.close(fig)

"""Flow-angle calibration of several maneuvers (fpr_model + calibration)."""

import dataclasses
import json

import numpy as np
import pytest

from flowangles.calibration import CalibrationConfig, calibrate, synthetic_campaign
from flowangles.fpr_model import FprModel

CFG = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))
QUIET = {"ax": 0.0, "ay": 0.0, "az": 0.0, "p": 0.0, "q": 0.0, "r": 0.0}
IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}


@pytest.fixture(scope="module")
def campaign():
    return synthetic_campaign(np.random.default_rng(0), n_maneuvers=2, duration_s=30.0,
                              noise=IMU)


def test_recovers_truth(campaign):
    """Realistic noise incl. IMU: K within 1 % and 3 std, delays within 5 ms, biases 3 std.

    Accelerometer biases: within 0.01 m/s^2 (their corrected std is optimistic, see below).
    """
    man, tr = campaign
    res = calibrate(man, CFG)
    assert res.success, res.message
    for name in res.estimated:
        err = res.value(name) - tr[name]
        if name.startswith("bias_a"):
            assert abs(err) < 0.01, (name, err)
        else:
            assert abs(err) < 3 * res.std(name), (name, err, res.std(name))
    for k in ("K_alpha", "K_beta"):
        assert abs(res.value(k) / tr[k] - 1) < 0.01
    for k in ("tau_alpha", "tau_beta"):
        assert abs(res.value(k) - tr[k]) < 0.005
    rms = dict(zip(res.outputs, res.estimation.rms, strict=True))
    # 5 Pa sensor noise plus the integrated IMU noise (white IMU alone gives 5.0 Pa)
    assert 4.9 < rms["pda"] < 12 and 4.9 < rms["pdb"] < 12


def test_sensitivities_match_finite_differences():
    """Analytic (and gyro finite-difference) sensitivities equal central differences."""
    man, _ = synthetic_campaign(np.random.default_rng(1), n_maneuvers=2, duration_s=8.0,
                                gps_antenna_m=(1.5, 0.0, -2.0), wind_ned=(5.0, -3.0, 0.0))
    outputs = ("pda", "pdb", "vtas", "phi", "theta", "psi", "h", "gps_vn", "gps_ve", "gps_vd")
    shared = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta", "tau_q",
              "bias_ax", "bias_ay", "bias_az", "bias_q", "tau_psi", "tau_gps_vd")
    # delays off the sample grid (at t - tau = t0 the interpolant has a kink)
    start = {"K_alpha": 0.08, "K_beta": 0.078, "tau_alpha": 0.1037, "tau_beta": 0.1213,
             "tau_q": 0.0417, "bias_ax": 0.01, "bias_q": 1e-4, "tau_psi": 0.0313,
             "tau_gps_vd": 0.0219}
    model = FprModel(list(man.items()), outputs, shared, start, (8.6, 0, 0.5), (0.3, 0, 0.1),
                     (1.5, 0, -2.0))
    th = model.theta0
    y, jac = model(th)
    dense = np.zeros(y.shape + (th.size,))
    dense[:, :, : len(shared)] = jac.shared
    for seg, ((a, b), blk) in enumerate(zip(jac.segments, jac.local, strict=True)):
        dense[a:b, :, model.offsets[seg] : model.offsets[seg + 1]] = blk
    scale = np.nanstd(model.z, axis=0)
    for i, name in enumerate(model.names):
        h = 1e-7 * max(1.0, abs(th[i])) if not name.startswith("tau") else 1e-6
        tp, tm = th.copy(), th.copy()
        tp[i] += h
        tm[i] -= h
        num = (model.evaluate(tp, False)[0] - model.evaluate(tm, False)[0]) / (2 * h)
        err = np.abs(num - dense[:, :, i]) / scale
        tol = 1e-4 * max(1.0, np.max(np.abs(dense[:, :, i]) / scale))
        assert err.max() < tol, (name, err.max(), tol)


PROBE = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta")


def _z_scores(noise, seeds=20):
    """RMS of (estimate - truth) / std over seeds and the probe parameters (accel biases are
    estimated too but not scored: under integrated IMU noise their corrected std stays some
    4x optimistic, a known limit of the residual-autocorrelation correction for parameters
    whose sensitivities are slow ramps)."""
    z_std, z_cr = [], []
    for s in range(seeds):
        man, tr = synthetic_campaign(np.random.default_rng(100 + s), n_maneuvers=1,
                                     duration_s=20.0, noise=noise)
        res = calibrate(man, dataclasses.replace(CFG, estimate=(
            "K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta",
            "bias_ax", "bias_ay", "bias_az")))
        assert res.success, res.message
        e = res.estimation
        for n in PROBE:
            i = e.names.index(n)
            z_std.append((e.params[i] - tr[n]) / e.std[i])
            z_cr.append((e.params[i] - tr[n]) / e.std_cr[i])
    return np.sqrt(np.mean(np.square(z_std))), np.sqrt(np.mean(np.square(z_cr)))


def test_honest_std_white_noise():
    """Noise-free IMU: normalized errors over 20 seeds x 6 parameters have RMS in [0.6, 1.6]."""
    rms_std, rms_cr = _z_scores(QUIET)
    assert 0.6 < rms_std < 1.6 and 0.6 < rms_cr < 1.6


def test_honest_std_integrated_imu_noise():
    """Noisy IMU (4x the realistic level): std_cr understates >2.5x, corrected std is honest."""
    loud = {k: 4 * v for k, v in IMU.items()}
    rms_std, rms_cr = _z_scores(loud)
    assert rms_cr > 2.5
    assert 0.6 < rms_std < 1.6


def test_estimates_json(campaign):
    man, _ = campaign
    res = calibrate(man, dataclasses.replace(CFG, estimate=("K_alpha", "K_beta", "bias_pda",
                                                             "bias_pdb", "tau_alpha")))
    out = res.to_estimates_json()
    json.dumps(out, allow_nan=False)
    assert set(out["parameters"]) == {"K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha"}
    assert out["parameters"]["K_alpha"]["unit"] == "1/deg"
    assert out["parameters"]["bias_pda"]["unit"] == "Pa"
    assert out["parameters"]["tau_alpha"]["unit"] == "s"
    for entry in out["parameters"].values():
        assert entry["std"] > 0 and entry["std_cr"] > 0
    fit = out["fit"]
    assert fit["success"] and fit["iterations"] >= 1 and np.isfinite(fit["cost"])
    assert set(fit["residual_rms"]) >= {"pda", "pdb"} and "theil_u" in fit
    assert [m["name"] for m in out["maneuvers"]] == ["m0", "m1"]
    assert out["maneuvers"][0]["parameters"]["u0"]["unit"] == "m/s"


def test_gps_and_wind():
    """With GPS velocities the wind of each maneuver is estimated, and bias_pdb is sharper."""
    man, tr = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2, duration_s=30.0,
                                 noise=IMU, gps_antenna_m=(1.5, 0.0, -2.0),
                                 wind_ned=(6.0, -4.0, 0.0))
    plain = calibrate({k: {c: v for c, v in m.items() if not c.startswith("gps")}
                       for k, m in man.items()}, CFG)
    res = calibrate(man, dataclasses.replace(CFG, gps_antenna_m=(1.5, 0.0, -2.0)))
    assert res.success, res.message
    assert abs(res.value("wind_n[m0]") - 6.0) < 0.05 and abs(res.value("wind_e[m1]") + 4.0) < 0.05
    assert abs(res.value("bias_pdb") - tr["bias_pdb"]) < 3 * res.std("bias_pdb")
    assert res.std("bias_pdb") < plain.std("bias_pdb")


def test_position_error_correction_of_pdyn(campaign):
    """A noseboom static error of dp raises pdyn by -dp; the correction restores K."""
    man, tr = campaign
    from flyby.airdata import cas_from_impact_pressure

    coeffs = (-10.0, 0.25, 0.0085)
    biased = {}
    for k, m in man.items():
        v = cas_from_impact_pressure(m["pdyn"])
        biased[k] = {**m, "pdyn": m["pdyn"] - (coeffs[0] + coeffs[1] * v + coeffs[2] * v**2)}
    raw = calibrate(biased, CFG)
    fixed = calibrate(biased, dataclasses.replace(CFG, pst_nb_position_error=coeffs))
    assert raw.value("K_alpha") / tr["K_alpha"] - 1 > 0.01
    assert abs(fixed.value("K_alpha") / tr["K_alpha"] - 1) < 0.002


def test_non_convergence_and_unidentifiable():
    man, _ = synthetic_campaign(np.random.default_rng(3), n_maneuvers=1, duration_s=10.0)
    res = calibrate(man, dataclasses.replace(CFG, max_iter=1))
    assert not res.success and "maximum number of iterations" in res.message
    n = 600
    level = {"t": np.arange(n) * 0.02, "ax": np.zeros(n), "ay": np.zeros(n),
             "az": np.full(n, -9.80665), "p": np.zeros(n), "q": np.zeros(n), "r": np.zeros(n),
             "pdyn": np.full(n, 7000.0), "pda": np.full(n, 700.0), "pdb": np.full(n, 200.0),
             "vtas": np.full(n, 125.0)}
    res = calibrate({"level": level}, CFG)
    assert not res.success and "not identifiable" in res.message
    assert "tau_alpha" in res.message or "K_alpha" in res.message


def _one(**drop):
    man, _ = synthetic_campaign(np.random.default_rng(4), n_maneuvers=1, duration_s=6.0)
    m = dict(man["m0"])
    for k in drop:
        m.pop(k)
    return {"m0": m}


@pytest.mark.parametrize("maneuvers,config,match", [
    (_one(az=1), CFG, "maneuver 'm0' lacks channel 'az'"),
    (_one(pdyn=1), CFG, "lacks channel 'pdyn'"),
    (_one(t=1), CFG, "lacks channel 't'"),
    (_one(vtas=1), CFG, "needs 'vtas'"),
    ({}, CFG, "at least one maneuver"),
    (_one(), dataclasses.replace(CFG, estimate=("K_gamma",)), "unknown parameter 'K_gamma'"),
    (_one(), dataclasses.replace(CFG, estimate=("f_alpha",)), "needs output channel 'alpha'"),
    (_one(), dataclasses.replace(CFG, outputs=("pda", "speed")), "outputs must"),
    (_one(), dataclasses.replace(CFG, outputs=("vtas",)), "pda/pdb or alpha/beta"),
    (_one(), dataclasses.replace(CFG, probe_position_m=(1.0, 2.0)), "probe_position_m"),
    (_one(), dataclasses.replace(CFG, gps_antenna_m=(1.0, 2.0)), "gps_antenna_m"),
    (_one(), dataclasses.replace(CFG, bounds={"tau_alpha": (-1.0, 1.0)}), "delay_margin_s"),
    (_one(), dataclasses.replace(CFG, min_duration_s=60.0), "too short"),
    (_one(), dataclasses.replace(CFG, pst_nb_position_error=(1.0,)), "pst_nb_position_error"),
    (_one(), "config", "config must be a CalibrationConfig"),
])
def test_validation(maneuvers, config, match):
    with pytest.raises(ValueError, match=match):
        calibrate(maneuvers, config)


def test_channel_shape_and_time_checked():
    m = dict(_one()["m0"])
    m["pda"] = m["pda"][:-1]
    with pytest.raises(ValueError, match="channel 'pda' has shape"):
        calibrate({"m0": m}, CFG)
    m = dict(_one()["m0"])
    m["t"] = m["t"][::-1].copy()
    with pytest.raises(ValueError, match="strictly increasing"):
        calibrate({"m0": m}, CFG)
    m = dict(_one()["m0"])
    m["q"] = m["q"].copy()
    m["q"][3] = np.nan
    with pytest.raises(ValueError, match="channel 'q' has non-finite"):
        calibrate({"m0": m}, CFG)


def test_simulated_campaign_truth():
    """The flight simulator's small campaign (2 dynamic + 1 sideslip, realistic sensors):
    K within 0.5 %, delays tau_alpha/tau_beta within 2 ms, pressure biases within 5 Pa or
    3 std (no GPS: the sideslip bias rests on integrated accelerations)."""
    sim = pytest.importorskip("flowangles.simulator")
    from flowangles.sensors import SensorEffects

    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    cfg = sim.SimulationConfig(seed=7, effects=eff, small=True)
    specs = [s for s in sim.default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
    res = calibrate(man, CalibrationConfig(
        probe_position_m=tuple(eff.declared("probe")),
        imu_position_m=tuple(eff.declared("imu")), pst_nb_position_error=eff.dp_noseboom))
    assert res.success, res.message
    assert abs(res.value("K_alpha") / 0.0819 - 1) < 0.005
    assert abs(res.value("K_beta") / eff.k_beta_per_deg[0] - 1) < 0.005
    assert abs(res.value("tau_alpha") - eff.tau_alpha) < 0.002
    assert abs(res.value("tau_beta") - eff.tau_beta) < 0.002
    for name, true in (("bias_pda", eff.bias_pda), ("bias_pdb", eff.bias_pdb)):
        assert abs(res.value(name) - true) < max(5.0, 3 * res.std(name)), name

"""Flow-angle calibration of several maneuvers (fpr_model + calibration)."""

import dataclasses
import json

import numpy as np
import pytest

from flowangles.calibration.calibrator import DEFAULT_PROBE, CalibrationConfig, calibrate
from flowangles.model.fpr_model import FprModel
from flowangles.simulation.synthetic_fpr import (
    FlightConditions,
    ProbeInstallation,
    synthetic_campaign,
)

CFG = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))
QUIET = {"ax": 0.0, "ay": 0.0, "az": 0.0, "p": 0.0, "q": 0.0, "r": 0.0}
IMU = {"ax": 0.015, "ay": 0.015, "az": 0.015, "p": 5e-4, "q": 5e-4, "r": 5e-4}


@pytest.fixture(scope="module")
def campaign():
    return synthetic_campaign(np.random.default_rng(0), n_maneuvers=2, duration_s=30.0,
                              noise=IMU)


def test_recovers_truth(campaign):
    """Realistic noise incl. IMU: every parameter within 3.5 std, K within 1 %, delays
    within 5 ms."""
    man, tr = campaign
    res = calibrate(man, CFG)
    assert res.success, res.message
    for name in res.estimated:
        err = res.value(name) - tr[name]
        assert abs(err) < 3.5 * res.std(name), (name, err, res.std(name))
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
                                installation=ProbeInstallation(gps_antenna_m=(1.5, 0.0, -2.0)),
                                conditions=FlightConditions(wind_ned=(5.0, -3.0, 0.0)))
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


SCORED = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta", "tau_q",
          "bias_ax", "bias_ay", "bias_az")  # the default model


def _z_scores(noise, seeds=20):
    """(estimate - truth) / std per parameter over seeds: with the corrected std, the
    Cramer-Rao bound, and the Morelli-Klein correction alone (dict of arrays each)."""
    z = {"std": {}, "cr": {}, "mk": {}}
    for s in range(seeds):
        man, tr = synthetic_campaign(np.random.default_rng(100 + s), n_maneuvers=1,
                                     duration_s=20.0, noise=noise)
        res = calibrate(man, CFG)
        assert res.success, res.message
        e = res.estimation
        assert res.estimated == SCORED
        for n in SCORED:
            i = e.names.index(n)
            for key, std in (("std", e.std), ("cr", e.std_cr),
                             ("mk", e.std_parts["residual_colour"])):
                z[key].setdefault(n, []).append((e.params[i] - tr[n]) / std[i])
    return {k: {n: np.array(v) for n, v in d.items()} for k, d in z.items()}


def _rms(a):
    return float(np.sqrt(np.mean(np.square(a))))


def test_honest_std_white_noise():
    """Noise-free IMU: normalized errors over 20 seeds have RMS in [0.6, 1.6] for each
    parameter with the corrected std, and overall with the Cramer-Rao bound."""
    z = _z_scores(QUIET)
    for n in SCORED:
        assert 0.6 < _rms(z["std"][n]) < 1.6, (n, _rms(z["std"][n]))
        assert np.abs(z["std"][n]).max() < 3.5, n
    assert 0.6 < _rms(np.concatenate(list(z["cr"].values()))) < 1.6


def test_honest_std_integrated_imu_noise():
    """Noisy IMU (4x the realistic level), 20 seeds: the Cramer-Rao bound understates every
    parameter (RMS z > 2.5), Morelli-Klein alone the accelerometer biases (RMS z > 3, the
    random-walk ramps the fit absorbs); the corrected std (larger of Morelli-Klein and the
    propagated IMU noise) is honest for each: RMS z in [0.6, 1.6], no |z| above 3.5."""
    loud = {k: 4 * v for k, v in IMU.items()}
    z = _z_scores(loud)
    for n in SCORED:
        assert _rms(z["cr"][n]) > 2.5, n
        assert 0.6 < _rms(z["std"][n]) < 1.6, (n, _rms(z["std"][n]))
        assert np.abs(z["std"][n]).max() < 3.5, n
    for n in ("bias_ay", "bias_az"):
        assert _rms(z["mk"][n]) > 3.0, n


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
    # std is the larger of its two corrections; the IMU noise it assumed is stated
    for entry in out["parameters"].values():
        assert entry["std"] == pytest.approx(max(entry["std_residual"],
                                                 entry["std_input_noise"]), rel=1e-9)
    assert set(fit["imu_noise"]) == {"ax", "ay", "az", "p", "q", "r"}
    assert fit["imu_noise"]["ay"] == pytest.approx(IMU["ay"], rel=0.1)
    assert "Morelli-Klein" in fit["std_method"]
    plain = calibrate(man, dataclasses.replace(CFG, estimate=("K_alpha", "bias_pda"),
                                               colored=False)).to_estimates_json()
    assert plain["parameters"]["K_alpha"]["std"] == plain["parameters"]["K_alpha"]["std_cr"]
    assert "std_residual" not in plain["parameters"]["K_alpha"]
    assert plain["fit"]["imu_noise"] is None


def test_gps_and_wind():
    """With GPS velocities the wind of each maneuver is estimated; bias_pdb is then no sharper
    (a free wind per maneuver and a sideslip bias are one in straight flight: their
    information is the same within 10 %, Cramer-Rao and stated std alike)."""
    man, tr = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2, duration_s=30.0,
                                 noise=IMU,
                                 installation=ProbeInstallation(gps_antenna_m=(1.5, 0.0, -2.0)),
                                 conditions=FlightConditions(wind_ned=(6.0, -4.0, 0.0)))
    plain = calibrate({k: {c: v for c, v in m.items() if not c.startswith("gps")}
                       for k, m in man.items()}, CFG)
    res = calibrate(man, dataclasses.replace(CFG, gps_antenna_m=(1.5, 0.0, -2.0)))
    assert res.success, res.message
    assert abs(res.value("wind_n[m0]") - 6.0) < 0.05 and abs(res.value("wind_e[m1]") + 4.0) < 0.05
    assert abs(res.value("bias_pdb") - tr["bias_pdb"]) < 3 * res.std("bias_pdb")
    i, j = (r.estimation.names.index("bias_pdb") for r in (res, plain))
    assert res.estimation.std_cr[i] == pytest.approx(plain.estimation.std_cr[j], rel=0.1)
    assert res.std("bias_pdb") == pytest.approx(plain.std("bias_pdb"), rel=0.1)


def test_position_error_correction_of_pdyn(campaign):
    """A noseboom static error of dp raises pdyn by -dp; the correction restores K."""
    man, tr = campaign
    from flyby.physics.airdata import cas_from_impact_pressure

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
    # constant pdyn and pda: the delays (tau_q first) and K are what the data cannot tell
    assert any(p in res.message for p in ("tau_q", "tau_alpha", "K_alpha"))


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
    (_one(), dataclasses.replace(CFG, imu_noise={"ax": -1.0}), "imu_noise must map"),
    (_one(), dataclasses.replace(CFG, estimate=("K_alpha_mach1",)), "is made from 'K_alpha'"),
    (_one(), dataclasses.replace(CFG, estimate=("bias_pda",), mach_bands=(0.4,)),
     "neither is estimated"),
    (_one(), dataclasses.replace(CFG, mach_bands=(0.4, 0.3)), "mach_bands must be increasing"),
    (_one(), dataclasses.replace(CFG, estimate=("K_alpha", "K_alpha")), "more than once"),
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
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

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


@pytest.fixture(scope="module")
def k_law_flights():
    """Simulated dynamic maneuvers at Mach 0.25, 0.36, 0.44 and 0.60 with the simulator's
    default K law (K_alpha 0.0819 up to Mach 0.5, falling to 0.0781 at 0.6; K_beta 0.0819)."""
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects()
    cfg = sim.SimulationConfig(seed=7, effects=eff, n_dynamic=4)
    specs = [s for s in sim.default_campaign(cfg) if s.kind == "dynamic"]
    man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
    config = CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                               imu_position_m=tuple(eff.declared("imu")),
                               pst_nb_position_error=eff.dp_noseboom)
    return man, config


def test_mach_bands_recover_the_k_law(k_law_flights):
    """K per Mach band (the paper's separate Mach 0.6 analysis): within 0.5 % of the law."""
    man, config = k_law_flights
    res = calibrate(man, dataclasses.replace(config, mach_bands=(0.5,)))
    assert res.success, res.message
    assert abs(res.value("K_alpha_mach1") / 0.0819 - 1) < 0.005
    assert abs(res.value("K_alpha_mach2") / 0.0781 - 1) < 0.005
    for k in ("K_beta_mach1", "K_beta_mach2"):
        assert abs(res.value(k) / 0.0819 - 1) < 0.005, k
    assert res.value("K_alpha_mach1") - res.value("K_alpha_mach2") > 10 * np.hypot(
        res.std("K_alpha_mach1"), res.std("K_alpha_mach2"))
    doc = res.to_estimates_json()["parameters"]
    assert doc["K_alpha_mach2"]["mach_range"][0] > 0.59 and doc["K_alpha_mach1"]["band"] == [
        None, 0.5]
    # one K for all lies in between, 3 % off the law at Mach 0.6
    one = calibrate(man, config)
    assert res.value("K_alpha_mach2") < one.value("K_alpha") < res.value("K_alpha_mach1")
    assert one.value("K_alpha") > 0.0781 * 1.03


def test_mach_band_without_samples_is_named(k_law_flights):
    man, config = k_law_flights
    with pytest.raises(ValueError, match=r"band 2 \(Mach 0.5 to 0.58\) holds 0 samples"):
        calibrate(man, dataclasses.replace(config, mach_bands=(0.5, 0.58)))
    with pytest.raises(ValueError, match="lacks channel 'mach'"):
        calibrate({"m": {k: v for k, v in man["dyn_01"].items() if k not in ("mach", "pst",
                                                                           "pst_nb")}},
                  dataclasses.replace(config, mach_bands=(0.5,)))


def test_vane_variant_recovers_truth():
    """Vanes instead of the five-hole probe (alpha, beta channels): scale factors within
    0.5 %, angle biases within 3.5 std and 0.02 deg (alpha; 0.05 deg for beta, whose absolute
    value rests on integrated accelerations without GPS), delays within 2 ms (simulated,
    realistic sensors)."""
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    truth = {"f_alpha": 1.05, "f_beta": 0.97, "bias_alpha": 0.01, "bias_beta": -0.004,
             "tau_alpha": 0.05, "tau_beta": 0.05}
    eff = SensorEffects(vanes="replace", vane_f_alpha=1.05, vane_f_beta=0.97,
                        vane_bias_alpha=0.01, vane_bias_beta=-0.004, tau_vane=0.05)
    cfg = sim.SimulationConfig(seed=5, effects=eff, small=True)
    specs = [s for s in sim.default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
    assert "pda" not in man["dyn_01"] and "alpha" in man["dyn_01"]
    res = calibrate(man, CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                                           imu_position_m=tuple(eff.declared("imu"))))
    assert res.success, res.message
    assert set(res.estimated) >= set(truth) and "K_alpha" not in res.estimated
    for f in ("f_alpha", "f_beta"):
        assert abs(res.value(f) / truth[f] - 1) < 0.005, f
    for b, tol in (("bias_alpha", 0.02), ("bias_beta", 0.05)):
        assert abs(res.value(b) - truth[b]) < np.radians(tol), b
        assert abs(res.value(b) - truth[b]) < 3.5 * res.std(b), b
    for d in ("tau_alpha", "tau_beta"):
        assert abs(res.value(d) - truth[d]) < 0.002, d
    doc = res.to_estimates_json()["parameters"]
    assert doc["f_alpha"]["unit"] == "-" and doc["bias_beta"]["unit"] == "rad"


@pytest.mark.parametrize("axis", range(6))
def test_input_noise_pulse_acts_as_initial_conditions(axis):
    """A pulse on one input (ax..az, p..r) at sample s changes every later output as the
    equivalent initial-condition change of flowangles.estimation.input_noise predicts (to 2 % of the
    response), the height with its offset."""
    from flowangles.estimation.input_noise import noise_to_initial_conditions
    from flowangles.model.rotations import euler_rate_matrix

    man, _ = synthetic_campaign(np.random.default_rng(6), n_maneuvers=1, duration_s=12.0)
    outputs = ("pda", "pdb", "vtas", "phi", "theta", "psi", "h")
    model = FprModel(list(man.items()), outputs, ("K_alpha", "K_beta", "bias_pda", "bias_pdb"),
                     {"K_alpha": 0.0819, "K_beta": 0.0819, "bias_pda": 131.0,
                      "bias_pdb": 200.0}, (8.6, 0.0, 0.5))
    th = model.theta0
    y0, jac = model(th)
    s, amp = 200, (0.5 if axis < 3 else 0.01)
    dt = 0.02
    pert = np.zeros(6)
    pert[axis] = amp
    (model.a_imu if axis < 3 else model.omega_m)[s, axis % 3] += amp
    model._cache_key = None
    y1 = model.evaluate(th, False)[0]
    path = model._states(th)[0]
    # prediction from the unperturbed path
    model.a_imu[s, axis % 3] -= amp if axis < 3 else 0.0
    model.omega_m[s, axis % 3] -= amp if axis >= 3 else 0.0
    model._cache_key = None
    path = model._states(th)[0]
    tmap, h_row = noise_to_initial_conditions(path, 0, 0, len(model.t))
    l0 = euler_rate_matrix(np.array(th[len(model.shared) + 3]), np.array(th[len(model.shared) + 4]))
    loc = jac.local[0]
    j_ic = np.concatenate([loc[:, :, 0:3], loc[:, :, 3:6] @ l0], axis=2)
    pred = j_ic @ (tmap[s] @ pert * dt)
    pred[:, outputs.index("h")] += h_row[s] @ pert * dt
    later = slice(s + 3, None)
    dy = (y1 - y0)[later]
    for j, c in enumerate(outputs):
        scale = np.abs(dy[:, j]).max()
        if scale > 1e-9:
            assert np.abs(dy[:, j] - pred[later, j]).max() < 0.02 * scale, (c, axis)


def test_gyro_biases_when_asked():
    """Gyro biases added to the default model are recovered within 3.5 std (and 1e-4 rad/s),
    the rest of the model stays within 3.5 std."""
    truth = {"bias_p": 1.0e-3, "bias_q": -5.0e-4, "bias_r": 8.0e-4}
    man, tr = synthetic_campaign(np.random.default_rng(12), n_maneuvers=2, duration_s=20.0,
                                 noise=IMU, truth=truth)
    estimate = DEFAULT_PROBE + tuple(truth)
    res = calibrate(man, dataclasses.replace(CFG, estimate=estimate))
    assert res.success, res.message
    for name in estimate:
        assert abs(res.value(name) - tr[name]) < 3.5 * res.std(name), name
    for name in truth:
        assert abs(res.value(name) - tr[name]) < 1e-4, name
    without = calibrate(man, CFG)  # the unmodelled gyro biases spoil the fit
    assert without.estimation.cost > res.estimation.cost + 100


def test_still_air_holds_the_wind():
    """GPS velocities in still air: with still_air there are no wind parameters, and the
    fit is as good as with them (the estimated wind is then near zero)."""
    man, tr = synthetic_campaign(np.random.default_rng(13), n_maneuvers=1, duration_s=12.0,
                                 installation=ProbeInstallation(gps_antenna_m=(1.5, 0.0, -2.0)))
    cfg = dataclasses.replace(CFG, gps_antenna_m=(1.5, 0.0, -2.0))
    still = calibrate(man, dataclasses.replace(cfg, still_air=True))
    windy = calibrate(man, cfg)
    assert still.success and windy.success
    assert not any(n.startswith("wind_") for n in still.estimation.names)
    assert abs(windy.value("wind_n[m0]")) < 0.05 and abs(windy.value("wind_e[m0]")) < 0.05
    assert "gps_vn" in still.outputs
    assert abs(still.value("K_alpha") / tr["K_alpha"] - 1) < 0.005


def test_scale_factor_sensitivities_match_finite_differences():
    """Analytic accelerometer scale-factor sensitivities (and the gyro ones by central
    differences) equal central differences of the model, with biases, scale factors and an
    IMU away from the c.g. all nonzero."""
    man, _ = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2, duration_s=8.0,
                                installation=ProbeInstallation(gps_antenna_m=(1.5, 0.0, -2.0)),
                                conditions=FlightConditions(wind_ned=(5.0, -3.0, 0.0)))
    outputs = ("pda", "pdb", "vtas", "phi", "theta", "psi", "h", "gps_vn", "gps_ve", "gps_vd")
    shared = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "bias_ax", "bias_az",
              "bias_q", "scale_ax", "scale_ay", "scale_az", "scale_p", "scale_q", "scale_r")
    start = {"tau_alpha": 0.1037, "bias_ax": 0.01, "bias_az": 0.05, "bias_q": 1e-4,
             "scale_ax": 0.02, "scale_ay": -0.01, "scale_az": 0.01, "scale_p": 0.01,
             "scale_q": -0.02, "scale_r": 0.005}
    model = FprModel(list(man.items()), outputs, shared, start, (8.6, 0, 0.5), (0.3, 0.1, 0.1),
                     (1.5, 0, -2.0))
    th = model.theta0
    _, jac = model(th)
    scale = np.nanstd(model.z, axis=0)
    for i, name in enumerate(model.shared):
        h = 1e-7 * max(1.0, abs(th[i]))
        tp, tm = th.copy(), th.copy()
        tp[i] += h
        tm[i] -= h
        num = (model.evaluate(tp, False)[0] - model.evaluate(tm, False)[0]) / (2 * h)
        big = np.max(np.abs(jac.shared[:, :, i]) / scale)
        assert big > 1e-4, name  # every parameter acts on the outputs
        err = np.abs(num - jac.shared[:, :, i]) / scale
        assert err.max() < 1e-4 * max(1.0, big), (name, err.max(), big)


def test_accelerometer_scale_factor_recovered():
    """A simulated scale_az = 0.01 (1 % of the vertical specific force) is recovered within
    3 std, with a std below a third of it, the rest within 3.5 std; estimates.json gives it
    unit "-"; left out of the model, the scale factor spoils the fit."""
    truth = {"scale_az": 0.01}
    man, tr = synthetic_campaign(np.random.default_rng(20), n_maneuvers=2, duration_s=20.0,
                                 noise=IMU, truth=truth)
    estimate = DEFAULT_PROBE + ("scale_az",)
    res = calibrate(man, dataclasses.replace(CFG, estimate=estimate))
    assert res.success, res.message
    assert abs(res.value("scale_az") - 0.01) < 3 * res.std("scale_az")
    assert res.std("scale_az") < 0.0033
    for name in estimate:
        assert abs(res.value(name) - tr[name]) < 3.5 * res.std(name), name
    entry = res.to_estimates_json()["parameters"]["scale_az"]
    assert entry["unit"] == "-" and entry["value"] == pytest.approx(res.value("scale_az"))
    held = calibrate(man, dataclasses.replace(CFG, start={"scale_az": 0.0}))
    assert "scale_az" in held.estimation.names and "scale_az" not in held.estimated
    assert held.estimation.cost > res.estimation.cost + 100


def test_white_noise_levels_clean_pool_ignores_motion_in_the_band():
    """A segment whose band holds motion (a tone at 70 % of Nyquist, as the vertical
    acceleration of a dynamic maneuver at 10 Hz) raises the pooled level of every segment
    alike ("all"); "clean" keeps the quiet segments' level (within 5 %), and equals "all"
    where the segments are alike."""
    from flowangles.estimation.residual_colour import white_noise_levels

    rng = np.random.default_rng(3)
    n = 1200
    x = rng.normal(0.0, 0.015, (3 * n, 2))
    x[:n, 0] += 0.02 * np.sin(np.pi * 0.7 * np.arange(n))
    segs = [(0, n), (n, 2 * n), (2 * n, 3 * n)]
    every = white_noise_levels(x, segs)
    clean = white_noise_levels(x, segs, pool="clean")
    assert every[0] > 1.2 * 0.015
    np.testing.assert_allclose(clean, 0.015, rtol=0.05)
    assert clean[1] == pytest.approx(every[1], rel=1e-12)
    with pytest.raises(ValueError, match="pool must be"):
        white_noise_levels(x, segs, pool="min")


def test_imu_noise_levels_at_10_hz_not_the_motion():
    """At 10 Hz the band of the IMU noise levels (3-5 Hz) holds the dynamic maneuvers' motion:
    pooled over every maneuver the vertical acceleration read 1.4-1.5 times its noise and q
    1.3-1.5 times (seeds 500-503); from the quiet maneuvers every level is within 25 % of
    the simulator's (seed 10)."""
    import flowangles.simulation.simulator as sim
    from flowangles.calibration.calibrator import _imu_noise_levels
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    cfg = sim.SimulationConfig(seed=10, effects=eff, small=True, rate_hz=10.0)
    specs = [s for s in sim.default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
    man = [(m.spec.name, m.channels) for m, _ in sim.simulate_maneuvers(specs, cfg)]
    model = FprModel(man, ("pda", "pdb", "vtas", "theta"), ("K_alpha",), {"K_alpha": 0.08},
                     tuple(eff.declared("probe")), tuple(eff.declared("imu")))
    lev = _imu_noise_levels(model)
    for c, true in (("ax", eff.noise_accel), ("ay", eff.noise_accel), ("az", eff.noise_accel),
                    ("p", eff.noise_gyro), ("q", eff.noise_gyro), ("r", eff.noise_gyro)):
        assert 0.8 * true < lev[c] < 1.25 * true, (c, lev[c] / true)
    from flowangles.estimation.input_noise import input_noise_levels
    assert input_noise_levels(model)["az"] > 1.3 * eff.noise_accel   # the motion counted

"""The two-step method: flight-path smoother (step 1) and Eq. 5 fitted to it (step 2).

Data: the flight-test simulator's two short dynamic maneuvers with GPS in every maneuver
(``--gps-all``), a constant K (0.0819/deg), the simulator's probe biases (131, 200 Pa), delays
(0.13, 0.13, 0.05 s) and IMU noise; and the kinematic fixture of flowangles.simulation.synthetic_fpr
where the true flow angles are known exactly. Targets of issue 7 on them: biases of pda and
pdb within 2 Pa, K within 0.5 %, errors within 3 std.
"""

import dataclasses
import json

import numpy as np
import pytest

import flowangles.calibration.two_step_filter as tsf
from flowangles.calibration.calibrator import DEFAULT_PROBE, CalibrationConfig
from flowangles.calibration.two_step import STEP1_PARAMETERS, two_step_calibrate
from flowangles.calibration.two_step_filter import FlightPathFilterConfig, reconstruct_flight_path
from flowangles.calibration.two_step_fit import Eq5Model, propagated_covariance
from flowangles.model.probe import DEG
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.synthetic_fpr import (
    FlightConditions,
    ProbeInstallation,
    synthetic_campaign,
)

EFF = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
TRUTH = {"K_alpha": 0.0819, "K_beta": 0.0819, "bias_pda": 131.0, "bias_pdb": 200.0,
         "tau_alpha": 0.13, "tau_beta": 0.13, "tau_q": 0.05, "bias_ax": 0.03,
         "bias_ay": -0.02, "bias_az": 0.04}
GPS = (1.5, 0.0, -2.0)


@pytest.fixture(scope="module")
def simulated():
    from flowangles.simulation.simulator import (
        SimulationConfig,
        default_campaign,
        simulate_maneuvers,
    )
    cfg = SimulationConfig(small=True, gps_all=True, effects=EFF, seed=5)
    specs = [s for s in default_campaign(cfg) if s.kind == "dynamic"]
    man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, cfg)}
    cc = CalibrationConfig(probe_position_m=tuple(EFF.declared("probe")),
                           imu_position_m=tuple(EFF.declared("imu")),
                           gps_antenna_m=tuple(EFF.declared("gps")),
                           pst_nb_position_error=tuple(EFF.dp_noseboom), still_air=True)
    return man, cc, two_step_calibrate(man, cc)


def test_simulator_targets(simulated):
    _, _, r = simulated
    assert r.success, r.message
    assert set(r.estimated) | set(r.imu_biases) == set(DEFAULT_PROBE)
    for n in DEFAULT_PROBE:
        assert abs(r.value(n) - TRUTH[n]) < 3 * r.std(n), (n, r.value(n), r.std(n))
    for n in ("bias_pda", "bias_pdb"):
        assert abs(r.value(n) - TRUTH[n]) < 2.0 and r.std(n) < 2.0, n
    for n in ("K_alpha", "K_beta"):
        assert abs(r.value(n) / TRUTH[n] - 1) < 0.005 and r.std(n) / TRUTH[n] < 0.002, n
    for fp in r.flight_paths:
        assert not any(k.startswith("wind") for k in fp.parameters)      # still air: held
        assert np.all(fp.smoothed_std <= fp.filtered_std * (1 + 1e-9))
        nis = fp.nis_statistics
        assert abs(nis["mean"] / nis["expected"] - 1) < 0.1, nis
        # the measurement noise re-estimated by the smoother (EM) is the simulator's
        assert fp.noise_std["theta"] == pytest.approx(EFF.noise_attitude, rel=0.1)
        assert fp.noise_std["gps_vn"] == pytest.approx(EFF.noise_gps_velocity, rel=0.15)


def test_estimates_json_has_the_calibrate_format(simulated):
    _, _, r = simulated
    d = json.loads(json.dumps(r.to_estimates_json(), allow_nan=False, default=float))
    assert set(d) >= {"parameters", "maneuvers", "fit", "manufacturer"}
    assert d["method"] == "two-step"
    assert set(d["parameters"]) == set(DEFAULT_PROBE)
    for n, e in d["parameters"].items():
        assert set(e) >= {"value", "std", "std_cr", "unit"}, n
    assert d["parameters"]["K_alpha"]["unit"] == "1/deg"
    assert d["parameters"]["bias_az"]["unit"] == "m/s^2"
    assert d["parameters"]["bias_pda"]["std"] == pytest.approx(r.std("bias_pda"))
    assert [m["name"] for m in d["maneuvers"]] == ["dyn_01", "dyn_02"]
    assert set(d["fit"]["residual_rms"]) == {"pda", "pdb"}
    fpm = d["flight_path"]["maneuvers"][0]
    assert set(fpm["parameters"]) == set(STEP1_PARAMETERS) and fpm["nis"]["expected"] > 5
    assert d["flight_path"]["consistency"]["dof"] == 3
    # the honest std is at least the Cramer-Rao bound and the residual-based one
    for k in ("propagated", "residuals", "cramer_rao"):
        assert len(d["fit"]["std_parts"][k]) == len(r.estimated)
    i = r.estimation.names.index("bias_pdb")
    assert r.estimation.std[i] >= r.estimation.std_cr[i]


def test_wind_estimated_makes_the_pdb_bias_honestly_uncertain(simulated):
    """With the wind estimated per maneuver the cross-track wind is hardly observable without
    the probe: the sideslip of each maneuver carries an unknown offset, and the propagated
    standard deviation of bias_pdb says so (it grows tenfold and still covers the error)."""
    man, cc, still = simulated
    noise = {"ax": 0.02, "ay": 0.01, "az": 0.015, "p": 6e-4, "q": 5e-4, "r": 5e-4}
    r = two_step_calibrate(man, dataclasses.replace(cc, still_air=False, imu_noise=noise))
    # the process noise is the data's (the simulator's 0.015 m/s^2, 5e-4 rad/s), not the
    # declared 0.02 and 6e-4
    for c in ("ax", "ay", "az"):
        assert r.imu_noise[c] == pytest.approx(EFF.noise_accel, rel=0.06), c
    for c in ("p", "q", "r"):
        assert r.imu_noise[c] == pytest.approx(EFF.noise_gyro, rel=0.06), c
    assert all("wind_e" in fp.parameters for fp in r.flight_paths)
    assert r.std("bias_pdb") > 10 * still.std("bias_pdb")
    assert abs(r.value("bias_pdb") - TRUTH["bias_pdb"]) < 3 * r.std("bias_pdb")


@pytest.fixture(scope="module")
def kinematic():
    """Exact kinematics: noise-free pda/pdb without delays give the true flow angles."""
    noise = {"ax": 0.03, "ay": 0.03, "az": 0.03, "p": 1e-3, "q": 1e-3, "r": 1e-3, "pda": 0.0,
             "pdb": 0.0, "pdyn": 0.0, "vtas": 0.05, "phi": 5e-4, "theta": 5e-4, "psi": 5e-4}
    tr = {"tau_alpha": 0.0, "tau_beta": 0.0, "tau_q": 0.0}
    man, truth = synthetic_campaign(np.random.default_rng(3), 2, 30.0, truth=tr, noise=noise,
                                    installation=ProbeInstallation(gps_antenna_m=GPS),
                                    conditions=FlightConditions(wind_ned=(4.0, -3.0, 0.0)))
    fcfg = FlightPathFilterConfig(sigma_accel=0.03, sigma_gyro=1e-3, sigma_vtas=0.05,
                                  wind_std=(20.0, 20.0, 0.0))
    return man, truth, fcfg


def test_smoothed_flow_angles_against_the_truth(kinematic):
    man, truth, fcfg = kinematic
    for name, ch in man.items():
        fp = reconstruct_flight_path(ch, name=name, probe_position_m=(8.6, 0, 0.5),
                                     gps_antenna_m=GPS, config=fcfg)
        a = np.radians((ch["pda"] - truth["bias_pda"]) / (truth["K_alpha"] * ch["pdyn"]))
        b = np.radians((ch["pdb"] - truth["bias_pdb"]) / (truth["K_beta"] * ch["pdyn"]))
        ea, eb = fp.alpha - a, fp.beta - b
        assert np.sqrt(np.mean(ea**2)) < np.radians(0.01) and abs(np.mean(eb)) < np.radians(
            0.1)
        # errors within the smoother's own standard deviations (they are strongly
        # correlated in time, so the rms ratio is loose)
        assert 0.2 < np.sqrt(np.mean((ea / fp.alpha_std) ** 2)) < 2.5
        assert np.sqrt(np.mean((eb / fp.beta_std) ** 2)) < 2.5
        for i, c in enumerate("xyz"):
            bias = fp.parameters[f"bias_a{c}"]
            assert abs(bias - truth[f"bias_a{c}"]) < 4 * np.sqrt(fp.covariance[i, i])
        assert fp.parameters["wind_n"] == pytest.approx(4.0, abs=0.3)
        assert np.all(fp.smoothed_std <= fp.filtered_std * (1 + 1e-9))


def test_error_model_against_finite_differences(kinematic):
    """The error states' transition F and measurement matrix H against perturbing the
    reference trajectory: x(ref + d) - x(ref) = F d, z(ref) - z(ref + d) = H d."""
    man, _, _ = kinematic
    ch = {k: v[:400] for k, v in man["m0"].items()}
    d = tsf._prepare(ch, "m0", (0, 0, 0), GPS, True)
    d.update(sigma_accel=0.03, sigma_gyro=1e-3)
    ref = tsf._start(d)
    ref.b_a, ref.b_g, ref.wind = np.array([0.02, -0.01, 0.03]), np.array([1e-4, -2e-4, 1e-4]), \
        np.array([3.0, -2.0, 0.0])
    out = tsf._integrate(d, ref)
    F, _, z, H = tsf._system(d, ref, *out, [0, 1])
    dx = 0.25 * np.array([0.3, -0.2, 0.1, 2e-3, -1e-3, 3e-3, 0.01, -0.02, 0.015, 2e-4, 1e-4,
                          -3e-4, 0.5, -0.4])              # small: second-order terms 1e-3
    pert = tsf._Reference(ref.v0 + dx[:3], tsf._rodrigues(dx[3:6]) @ ref.c0, ref.b_a + dx[6:9],
                          ref.b_g + dx[9:12], ref.wind + np.r_[dx[12:], 0.0])
    out2 = tsf._integrate(d, pert)
    e = np.zeros((400, 14))
    e[0] = dx
    for k in range(399):
        e[k + 1] = F[k] @ e[k]
    dv = out2[1] - out[1]
    psi = tsf._vee(out2[0] @ np.swapaxes(out[0], 1, 2))
    np.testing.assert_allclose(dv, e[:, :3], atol=1e-3 * np.abs(dv).max())
    np.testing.assert_allclose(psi, e[:, 3:6], atol=1e-3 * np.abs(psi).max())
    _, _, z2, _ = tsf._system(d, pert, *out2, [0, 1])
    lin = np.einsum("nij,nj->ni", H, e)
    ok = np.isfinite(z)
    np.testing.assert_allclose((z - z2)[ok], lin[ok], atol=1e-3 * np.abs(lin[ok]).max())


def test_eq5_jacobian_against_finite_differences():
    rng = np.random.default_rng(1)
    n = 300
    t = np.concatenate([np.arange(150) * 0.02, 10 + np.arange(150) * 0.02])
    starts = np.array([0, 150])
    a = 3 + 2 * np.sin(1.3 * t + rng.uniform(0, 6))
    b = 2 * np.sin(0.9 * t + rng.uniform(0, 6))
    q = 8000 + 500 * np.sin(t)
    band = (np.arange(n) >= 150).astype(int)
    names = ["K_alpha_mach1", "K_alpha_mach2", "K_beta", "bias_pda", "bias_pdb", "tau_alpha",
             "tau_beta", "tau_q"]
    m = Eq5Model(t, starts, a, b, q, names, band, "cubic")
    th = np.array([0.081, 0.079, 0.082, 130.0, 200.0, 0.11, 0.07, 0.05])
    y, jac = m(th)
    assert np.allclose(y[:150, 0] - 130.0, 0.081 * np.interp(t[:150] - 0.05, t[:150], q[:150])
                       * np.interp(t[:150] - 0.11, t[:150], a[:150]), rtol=1e-3, atol=0.5)
    for j, h in enumerate([1e-6, 1e-6, 1e-6, 1e-3, 1e-3, 1e-6, 1e-6, 1e-6]):
        tp, tm = th.copy(), th.copy()
        tp[j] += h
        tm[j] -= h
        fd = (m(tp)[0] - m(tm)[0]) / (2 * h)
        np.testing.assert_allclose(jac[:, :, j], fd, atol=1e-5 * max(1.0, np.abs(fd).max()),
                                   err_msg=names[j])


def test_propagated_covariance_equals_the_brute_force_sum():
    """sum_ij B_i cov(e_i, e_j) B_j' by the recursion equals the sum over the full error
    covariance built from cov(e_i, e_j) = A_i ... A_j-1 P_j."""
    rng = np.random.default_rng(2)
    K, n, p = 7, 3, 2
    P = np.stack([(lambda g: g @ g.T + np.eye(n))(rng.normal(size=(n, n))) for _ in range(K)])
    A = 0.5 * rng.normal(size=(K - 1, n, n))
    t = np.linspace(0.0, 6.0, 25)
    fp = type("FP", (), {"t": t, "t_filter": np.arange(K, dtype=float), "smoothed_cov": P,
                         "smoother_gain": A})
    js, w, dy = rng.normal(size=(25, 2, p)), rng.uniform(0.5, 2, (25, 2)), rng.normal(
        size=(25, 2, n))
    full = np.zeros((K * n, K * n))
    for i in range(K):
        for j in range(i, K):
            c = P[j]
            for k in range(j - 1, i - 1, -1):
                c = A[k] @ c
            full[i * n:(i + 1) * n, j * n:(j + 1) * n] = c
            full[j * n:(j + 1) * n, i * n:(i + 1) * n] = c.T
    interp = np.zeros((25, K))                       # samples from steps, linear
    for s, ts in enumerate(t):
        j = min(int(ts), K - 2)
        interp[s, j], interp[s, j + 1] = j + 1 - ts, ts - j
    hs = np.einsum("nip,ni,nic->npc", js, w, dy)
    bigb = np.einsum("sk,spc->pkc", interp, hs).reshape(p, K * n)
    np.testing.assert_allclose(propagated_covariance(js, w, dy, fp), bigb @ full @ bigb.T,
                               rtol=1e-10)


def test_held_gps_with_gps_time_equals_the_fixes_alone(kinematic):
    man, _, fcfg = kinematic
    ch = {k: v[:600] for k, v in man["m1"].items()}
    fix = np.zeros(600, bool)
    fix[::10] = True
    sparse = dict(ch, **{c: np.where(fix, ch[c], np.nan) for c in ("gps_vn", "gps_ve",
                                                                    "gps_vd")})
    last = np.maximum.accumulate(np.where(fix, np.arange(600), 0))
    held = dict(ch, gps_time=ch["t"][last], **{c: ch[c][last] for c in ("gps_vn", "gps_ve",
                                                                          "gps_vd")})
    kw = {"gps_antenna_m": GPS, "config": dataclasses.replace(fcfg, passes=2)}
    a = reconstruct_flight_path(sparse, **kw)
    b = reconstruct_flight_path(held, **kw)
    np.testing.assert_allclose(a.alpha, b.alpha, rtol=0, atol=1e-12)


def test_mach_bands_in_the_estimates(kinematic):
    man, truth, fcfg = kinematic
    cfg = CalibrationConfig(probe_position_m=(8.6, 0, 0.5), gps_antenna_m=GPS,
                            mach_bands=(float(np.median(np.concatenate(
                                [m["mach"] for m in man.values()]))),),
                            estimate=("K_alpha", "K_beta", "bias_pda", "bias_pdb"))
    r = two_step_calibrate(man, cfg, dataclasses.replace(fcfg, passes=2))
    assert r.estimated == ("K_alpha_mach1", "K_alpha_mach2", "K_beta_mach1", "K_beta_mach2",
                           "bias_pda", "bias_pdb") and not r.imu_biases
    d = r.to_estimates_json()
    assert d["parameters"]["K_alpha_mach2"]["band"][1] is None
    for n in r.estimated[:4]:
        assert abs(r.value(n) - 0.0819) < 3 * r.std(n) + 2e-5, n


@pytest.mark.parametrize("change, match", [
    ({"gps_antenna_m": None}, "gps_antenna_m is needed"),
    ({"biases_per_maneuver": True}, "biases_per_maneuver is not offered"),
    ({"estimate": ("K_alpha", "f_alpha")}, r"estimate: the two-step method estimates"),
    ({"estimate": ("bias_pda",)}, "estimate must include K_alpha or K_beta"),
    ({"min_duration_s": 100.0}, "shorter than min_duration_s=100"),
    ({"bounds": {"tau_alpha": (-1.0, 1.0)}}, "reach beyond delay_margin_s"),
    ({"mach_bands": (0.01,)}, "band 1 holds no sample"),
])
def test_config_validation(kinematic, change, match):
    man, _, _ = kinematic
    cfg = CalibrationConfig(**{"probe_position_m": (8.6, 0, 0.5), "gps_antenna_m": GPS,
                               **change})
    with pytest.raises(ValueError, match=match):
        two_step_calibrate(man, cfg)


def test_argument_and_channel_validation(kinematic):
    man, _, _ = kinematic
    cfg = CalibrationConfig(probe_position_m=(8.6, 0, 0.5), gps_antenna_m=GPS)
    ch = man["m0"]
    with pytest.raises(ValueError, match="config must be a CalibrationConfig"):
        two_step_calibrate(man, {"gps_antenna_m": GPS})
    with pytest.raises(ValueError, match="at least one maneuver"):
        two_step_calibrate({}, cfg)
    with pytest.raises(ValueError, match="'m0': channel 'pdb' is missing"):
        two_step_calibrate({"m0": {k: v for k, v in ch.items() if k != "pdb"}}, cfg)
    with pytest.raises(ValueError, match="channel 'pda' must hold"):
        two_step_calibrate({"m0": dict(ch, pda=ch["pda"][:-1])}, cfg)
    with pytest.raises(ValueError, match=r"channel\(s\) gps_ve missing"):
        reconstruct_flight_path({k: v for k, v in ch.items() if k != "gps_ve"})
    with pytest.raises(ValueError, match="found 0 fixes"):
        reconstruct_flight_path(dict(ch, gps_vn=np.full_like(ch["t"], np.nan)))
    with pytest.raises(ValueError, match="channels .'p', 'q', 'r'. have non-finite"):
        reconstruct_flight_path(dict(ch, q=np.where(ch["t"] > ch["t"][9], ch["q"], np.nan)))
    for bad, match in [({"sigma_gyro": 0.0}, "sigma_gyro must be positive"),
                       ({"wind_std": (1.0, 1.0)}, "wind_std must be 3 numbers"),
                       ({"passes": 0}, "passes must be an integer"),
                       ({"estimate_noise": 1}, "estimate_noise must be True or False"),
                       ({"filter_rate_hz": -1.0}, "filter_rate_hz must be positive")]:
        with pytest.raises(ValueError, match=match):
            reconstruct_flight_path(ch, config=FlightPathFilterConfig(**bad))


def test_noise_from_the_data_or_as_configured(simulated):
    """The smoother's noise comes from the maneuver, whatever it is configured with (here
    4x and 1/4 of the simulator's); with noise_from_data off it takes the configured
    levels; estimates.json reports the levels and their source."""
    man, cc, _ = simulated
    off = FlightPathFilterConfig(sigma_accel=0.06, sigma_gyro=1.25e-4, sigma_attitude=2e-3,
                                 sigma_gps_velocity=0.0125)
    r = two_step_calibrate(man, cc, off)
    fp = r.flight_paths[0]
    assert fp.noise_source == "data"
    assert fp.process_noise_std["az"] == pytest.approx(EFF.noise_accel, rel=0.08)
    assert fp.process_noise_std["q"] == pytest.approx(EFF.noise_gyro, rel=0.08)
    assert fp.noise_std["theta"] == pytest.approx(EFF.noise_attitude, rel=0.1)
    assert fp.noise_std["gps_vn"] == pytest.approx(EFF.noise_gps_velocity, rel=0.15)
    d = r.to_estimates_json()["flight_path"]["maneuvers"][0]
    assert d["noise_source"] == "data" and set(d["process_noise_std"]) == set("ax ay az p q r"
                                                                              .split())
    fixed = two_step_calibrate(man, cc, dataclasses.replace(off, noise_from_data=False))
    assert fixed.flight_paths[0].noise_source == "configured"
    assert fixed.imu_noise["ay"] == 0.06 and fixed.imu_noise["r"] == 1.25e-4


def test_stated_std_honest_over_seeds():
    """Small version of ``benchmarks/calibration_honest_std.py --method two-step``: over 4
    seeds (40-43, used neither for the std factors nor for their proof) of the simulator's
    small campaign with GPS in every maneuver at twice its sensor noise, the pooled RMS of
    z = (estimate - truth) / std of the 10 parameters lies within 0.6-1.5: a std twice too
    small (RMS near 2) or twice too large (near 0.5) fails."""
    from flowangles.simulation.simulator import (
        SimulationConfig,
        default_campaign,
        simulate_maneuvers,
    )
    fields = ("noise_pda", "noise_pdb", "noise_pdyn", "noise_ptot", "noise_pst_nb",
              "noise_accel", "noise_gyro", "noise_attitude", "noise_qc_adc", "noise_pst",
              "noise_gps_velocity", "noise_gps_position")
    eff = dataclasses.replace(EFF, **{f: 2.0 * getattr(EFF, f) for f in fields})
    z = []
    for seed in range(40, 44):
        cfg = SimulationConfig(small=True, gps_all=True, effects=eff, seed=seed)
        specs = [s for s in default_campaign(cfg) if s.kind in ("dynamic", "sideslip")]
        man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, cfg)}
        r = two_step_calibrate(man, CalibrationConfig(
            probe_position_m=tuple(eff.declared("probe")),
            imu_position_m=tuple(eff.declared("imu")), gps_antenna_m=tuple(eff.declared("gps")),
            pst_nb_position_error=tuple(eff.dp_noseboom), still_air=True))
        z += [(r.value(n) - TRUTH[n]) / r.std(n) for n in DEFAULT_PROBE]
    rms = float(np.sqrt(np.mean(np.square(z))))
    assert 0.6 < rms < 1.5, (rms, np.round(z, 2))


def test_pdyn_rate_noise_matches_monte_carlo():
    """The variance of the delay derivative of smoothed white noise (the fake tau_q
    information of a noisy pdyn) against the sample variance of 200 000 smoothed draws."""
    from scipy.signal import savgol_filter

    from flowangles.calibration.two_step_fit import pdyn_rate_noise
    from flowangles.model.delays import DelayOperator

    rng = np.random.default_rng(14)
    dt, sigma = 0.02, 10.0
    t = np.arange(200_000) * dt
    x = rng.normal(0.0, sigma, t.size)
    for window, tau in ((51, 0.05), (151, -0.13), (1, 0.0)):
        s = savgol_filter(x, window, 3) if window >= 5 else x
        d = DelayOperator(t, tau, None, "cubic").derivative(s)[1000:-1000]
        v = pdyn_rate_noise(sigma, dt, window, tau, "cubic")
        assert v == pytest.approx(np.var(d), rel=0.03), (window, tau)
    assert pdyn_rate_noise(sigma, dt, 151, 0.0, "cubic") < 0.1 * pdyn_rate_noise(
        sigma, dt, 51, 0.0, "cubic")


def test_tau_q_std_counts_the_pdyn_noise(simulated):
    """Without the pdyn noise's part of the tau_q information the covariance is the plain
    one; with the recorded noise (1x: a little fake information) the std move by less than
    5 %; at 20x the tau_q std grows most, the delays correlated with it (and K) follow."""
    from flowangles.calibration.two_step import _pdyn_rate_var
    from flowangles.calibration.two_step_fit import fit_covariance

    man, cc, r = simulated
    e = r.estimation
    model = Eq5Model(r.t, np.array([a for a, _ in r.segments]), r.reconstructed["alpha"] / DEG,
                     r.reconstructed["beta"] / DEG, _smoothed_pdyn(man, cc, r), e.names,
                     np.zeros(r.t.size, int), "cubic")
    plain, _ = fit_covariance(model, e, r.segments, r.flight_paths, True)
    zero, _ = fit_covariance(model, e, r.segments, r.flight_paths, True, np.zeros(r.t.size))
    np.testing.assert_allclose(zero, plain, rtol=1e-12, equal_nan=True)
    items = [(n, _corrected(man[n], cc)) for n in r.maneuver_names]
    var = _pdyn_rate_var(items, e.params, list(e.names), "cubic", cc.pdyn_smoothing_s)
    s0 = np.sqrt(np.diag(plain))
    s1 = np.sqrt(np.diag(fit_covariance(model, e, r.segments, r.flight_paths, True, var)[0]))
    s20 = np.sqrt(np.diag(fit_covariance(model, e, r.segments, r.flight_paths, True,
                                         var * 400.0)[0]))
    k = e.names.index("tau_q")
    free = np.flatnonzero(e.free)
    assert np.all(s1[free] >= s0[free] * (1 - 1e-9))
    np.testing.assert_allclose(s1[free], s0[free], rtol=0.05)
    assert s20[k] > 1.5 * s0[k]
    assert np.argmax(s20[free] / s0[free]) == list(free).index(k)


def _corrected(ch, cc):
    from flowangles.model.maneuver_channels import correct_pdyn
    return correct_pdyn("m", {k: np.asarray(v) for k, v in ch.items()}, cc.pst_nb_position_error)


def _smoothed_pdyn(man, cc, r):
    from flowangles.calibration.two_step import _smooth
    return np.concatenate([_smooth(np.asarray(_corrected(man[n], cc)["pdyn"], float),
                                   np.asarray(man[n]["t"], float), cc.pdyn_smoothing_s)
                           for n in r.maneuver_names])


def test_position_error_undone_at_the_corrected_airspeed():
    """``correct_pdyn`` inverts ``pdyn = qc - dp(V(qc))`` (flyby static's V: that of the
    true impact pressure) to 1e-6 Pa; V of the recorded pdyn would be 1.6 Pa off at 6 kPa."""
    from flowangles.model.maneuver_channels import correct_pdyn
    from flyby.physics.airdata import cas_from_impact_pressure

    c = np.array(EFF.dp_noseboom)
    qc = np.array([1500.0, 6000.0, 15000.0])
    v = cas_from_impact_pressure(qc)
    pdyn = qc - (c[0] + c[1] * v + c[2] * v**2)
    out = correct_pdyn("m", {"t": np.arange(3.0), "pdyn": pdyn}, c)["pdyn"]
    np.testing.assert_allclose(out, qc, atol=1e-6)


def test_a_parameter_held_at_its_bound_gets_a_status_and_a_message(simulated):
    """tau_q bounded to (0.2, 0.3) s, its truth 0.05 s: held at 0.2, marked at_bound in
    estimates.json, a problem or warning of the fit naming tau_q and the message saying its
    std is not a confidence interval (issue 14: at 5x noise tau_q sits at +-0.5 s)."""
    man, cc, _ = simulated
    r = two_step_calibrate(man, dataclasses.replace(cc, bounds={"tau_q": (0.2, 0.3)}))
    assert r.value("tau_q") == pytest.approx(0.2)
    assert "held at a bound: tau_q = 0.2" in r.message and "not a confidence" in r.message
    doc = r.to_estimates_json()
    assert doc["parameters"]["tau_q"]["at_bound"] is True
    assert "held at a bound: tau_q" in doc["fit"]["message"] or doc["fit"]["problems"]
    flagged = doc["fit"]["problems"] + doc["fit"]["warnings"]
    assert any(p["name"] == "tau_q" and p["kind"] in ("at_bound", "undetermined")
               for p in flagged), flagged

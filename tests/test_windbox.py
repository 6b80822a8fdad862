"""Wind-box calibration: model Jacobians, truth recovery on synthetic wind boxes, validation.

Synthetic data from tests/windbox_fixture.py (kinematic trajectory, Eq. 11-12 inverted with
known coefficients). Targets of issue 7 at reduced duration (300 s, 10 Hz data, 5 Hz GPS, two
boxes at 8000 and 16000 ft): C_A1 and C_B1 within 1 %, C_A0 and C_B0 within 0.05 deg, wind
within 0.3 m/s, C_p0 and C_p1 within 3 std, NIS inside its chi-square bounds.
"""

import dataclasses
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from windbox_fixture import synthetic_windbox

from flowangles.windbox.airdata_navigation import (
    STATE_NAMES,
    airdata_solution,
    airspeed_ratio,
    antenna_offset,
    dcm_body_to_ned,
    navigation_inputs,
)
from flowangles.windbox.calibration import (
    DEFAULT_STATE_NOISE,
    WindboxConfig,
    WindboxManeuver,
    calibrate_windbox,
)
from flowangles.windbox.error_state import GpsNoise, ProcessNoise, error_state_system

DEG = np.pi / 180.0
FT = 0.3048


def _cfg(geo, **kw):
    kw.setdefault("sigma_gps_m", 0.5)
    return WindboxConfig(gps_antenna_m=geo["gps_antenna_m"],
                         probe_position_m=geo["probe_position_m"], **kw)


@pytest.fixture(scope="module")
def boxes():
    out = []
    for i, h_ft in enumerate((8000.0, 16000.0)):
        ch, tr, geo = synthetic_windbox(300.0, 10.0, 5.0, altitude_m=h_ft * FT, seed=10 + i,
                                        truth={"wind_n": -6.0 + 4 * i, "wind_e": 8.0 + 3 * i})
        out.append((f"wb{int(h_ft)}", ch, tr, geo))
    return out


@pytest.fixture(scope="module")
def result(boxes):
    mans = [WindboxManeuver(n, ch) for n, ch, _, _ in boxes]
    return calibrate_windbox(mans, _cfg(boxes[0][3]))


@pytest.fixture(scope="module")
def small_nav():
    ch, tr, geo = synthetic_windbox(240.0, 10.0, 5.0, seed=3, gps_velocity=True)
    sl = slice(700, 760)          # inside the first turn: bank, rates, sideslip ramp
    sub = {k: v[sl] for k, v in ch.items()}
    return navigation_inputs(sub, **geo), tr


def _theta(tr):
    return np.array([tr[n] for n in STATE_NAMES[3:]])


# ------------------------------------------------------------------------- model derivatives


def test_dcm_matches_scipy_and_its_derivatives_finite_differences():
    rng = np.random.default_rng(0)
    e = rng.uniform([-1.0, -1.2, -3.0], [1.0, 1.2, 3.0], size=(20, 3))
    C, dC = dcm_body_to_ned(e[:, 0], e[:, 1], e[:, 2], derivatives=True)
    ref = Rotation.from_euler("ZYX", e[:, ::-1]).as_matrix()
    np.testing.assert_allclose(C, ref, atol=1e-14)
    h = 1e-6
    for i in range(3):
        ep, em = e.copy(), e.copy()
        ep[:, i] += h
        em[:, i] -= h
        fd = (dcm_body_to_ned(*ep.T) - dcm_body_to_ned(*em.T)) / (2 * h)
        np.testing.assert_allclose(dC[:, i], fd, atol=1e-9)


def test_airspeed_ratio_compressible_and_first_order():
    pst = np.array([75000.0, 55000.0])
    pm = np.array([6000.0, 9000.0])
    pc = pm * 1.02 + 30.0
    r, d_pc, d_pm = airspeed_ratio(pc, pm, pst)
    h = 1e-3
    np.testing.assert_allclose(d_pc, (airspeed_ratio(pc + h, pm, pst)[0]
                                      - airspeed_ratio(pc - h, pm, pst)[0]) / (2 * h), rtol=1e-6)
    np.testing.assert_allclose(d_pm, (airspeed_ratio(pc, pm + h, pst)[0]
                                      - airspeed_ratio(pc, pm - h, pst)[0]) / (2 * h), rtol=1e-6)
    r0, d0, _ = airspeed_ratio(pc, pm)
    np.testing.assert_allclose(r0, np.sqrt(pc / pm), rtol=1e-14)
    # at low Mach the compressible ratio tends to the incompressible one
    assert airspeed_ratio(60.0, 50.0, 1e5)[0] == pytest.approx(np.sqrt(1.2), rel=1e-4)
    assert abs(r[1] - r0[1]) > 1e-5          # but differs at Mach 0.45
    with pytest.raises(ValueError, match="must be positive"):
        airspeed_ratio(-1.0, 50.0)
    with pytest.raises(ValueError, match="subsonic"):
        airspeed_ratio(1e5, 5e4, 5e4)


def test_airdata_jacobians_against_finite_differences(small_nav):
    nav, tr = small_nav
    theta = _theta(tr) + 0.01
    theta[9:11] = (50.0, -30.0)
    ad = airdata_solution(nav, theta)
    steps = np.array([1e-4] * 3 + [1e-5, 1e-5, 1e-5, 1e-5, 1e-3, 1e-7, 1e-3, 1e-3, 1e-7, 1e-7,
                                   1e-7] + [1e-4] * 3)
    for j, h in enumerate(steps):
        tp, tm = theta.copy(), theta.copy()
        tp[j] += h
        tm[j] -= h
        fd = (airdata_solution(nav, tp, False).velocity
              - airdata_solution(nav, tm, False).velocity) / (2 * h)
        np.testing.assert_allclose(ad.d_theta[:, :, j], fd, atol=1e-6 * max(1.0, np.abs(fd).max()),
                                   err_msg=STATE_NAMES[3 + j])
    _check_input_jacobians(nav, theta, ad)
    # without temperature (vtas scaled by the Mach ratio) and without static pressure and body
    # rates (incompressible ratio) the model differentiates consistently too
    for kw in ({"oat": None}, {"oat": None, "pst": None, "omega": None}):
        nav2 = _replace(nav, **kw)
        ad2 = airdata_solution(nav2, theta)
        _check_input_jacobians(nav2, theta, ad2)
        for j in (7, 8):   # C_p0, C_p1
            h = (1e-3, 1e-7)[j - 7]
            tp, tm = theta.copy(), theta.copy()
            tp[j] += h
            tm[j] -= h
            fd = (airdata_solution(nav2, tp, False).velocity
                  - airdata_solution(nav2, tm, False).velocity) / (2 * h)
            np.testing.assert_allclose(ad2.d_theta[:, :, j], fd, rtol=1e-5, atol=1e-8)
    assert np.all(ad.d_inputs[:, :, 3] == 0)            # vtas unused with pst and oat
    assert np.all(airdata_solution(_replace(nav, oat=None), theta).d_inputs[:, :, 4] == 0)


def _check_input_jacobians(nav, theta, ad):
    names = ("pda", "pdb", "pdyn", "vtas", "oat", "euler", "euler", "euler")
    steps = (1e-3, 1e-3, 1e-3, 1e-5, 1e-4, 1e-7, 1e-7, 1e-7)
    for j, (name, h) in enumerate(zip(names, steps, strict=True)):
        if getattr(nav, name) is None:
            continue

        def vel(sign, j=j, name=name, h=h):
            val = getattr(nav, name).copy()
            if name == "euler":
                val[:, j - 5] += sign * h
            else:
                val = val + sign * h
            return airdata_solution(_replace(nav, **{name: val}), theta, False).velocity
        fd = (vel(1) - vel(-1)) / (2 * h)
        np.testing.assert_allclose(ad.d_inputs[:, :, j], fd,
                                   atol=1e-6 * max(1.0, np.abs(fd).max()), err_msg=name)


def _replace(nav, **kw):
    import dataclasses
    return dataclasses.replace(nav, **kw)


def test_antenna_offset_jacobians(small_nav):
    nav, _ = small_nav
    b, lever = np.array([0.01, -0.02, 0.03]), np.array([1.5, 0.2, -2.0])
    r, dr_db, dr_dl, v, dv_db, dv_dl = antenna_offset(nav.euler, b, lever, nav.omega)
    h = 1e-6
    for j in range(3):
        e = np.eye(3)[j] * h
        rp = antenna_offset(nav.euler, b + e, lever, nav.omega)
        rm = antenna_offset(nav.euler, b - e, lever, nav.omega)
        np.testing.assert_allclose(dr_db[:, :, j], (rp[0] - rm[0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(dv_db[:, :, j], (rp[3] - rm[3]) / (2 * h), atol=1e-8)
        lp = antenna_offset(nav.euler, b, lever + e, nav.omega)
        lm = antenna_offset(nav.euler, b, lever - e, nav.omega)
        np.testing.assert_allclose(dr_dl[:, :, j], (lp[0] - lm[0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(dv_dl[:, :, j], (lp[3] - lm[3]) / (2 * h), atol=1e-8)
    assert antenna_offset(nav.euler, b, lever)[3] is None


def test_error_state_transition_and_measurement_linearize_the_navigation(small_nav):
    nav, tr = small_nav
    theta = _theta(tr)
    noise = ProcessNoise(np.full(17, 3600.0), np.full(17, 1e-3), np.ones(8), 1e-3)
    gps = GpsNoise(0.5, 0.05)
    s0 = error_state_system(nav, theta, noise, gps)
    T = np.diff(s0.t)
    B = s0.F[:, :3, 3:] / np.exp(-0.5 * T[:, None] / 3600.0)[:, None, :]
    rng = np.random.default_rng(1)
    delta = rng.standard_normal(17) * np.array([0.1] * 3 + [0.01] * 4 + [1, 1e-4, 1, 1]
                                                + [1e-4] * 3 + [0.01] * 3)
    s1 = error_state_system(nav, theta + delta, noise, gps)
    dpos = np.diff(s1.position[s1.index] - s0.position[s0.index], axis=0)
    np.testing.assert_allclose(dpos, B @ delta, atol=1e-4 * np.abs(dpos).max())
    # z(theta) - z(theta + delta) = H [p_nav(theta + delta) - p_nav(theta); delta]
    x = np.concatenate([s1.position[s1.index] - s0.position[s0.index],
                        np.broadcast_to(delta, (s0.t.size, 17))], axis=1)
    lin = np.einsum("kij,kj->ki", s0.H, x)
    np.testing.assert_allclose(s0.z - s1.z, lin, atol=2e-3 * np.abs(lin).max())
    assert s0.z.shape[1] == 6 and s0.R.shape[1:] == (6, 6)
    # Gauss-Markov blocks and positive process noise
    np.testing.assert_allclose(np.diagonal(s0.F[:, 3:, 3:], axis1=1, axis2=2),
                               np.exp(-T[:, None] / 3600.0) * np.ones(17))
    assert all(np.linalg.eigvalsh(q).min() > 0 for q in s0.Q)


# ------------------------------------------------------------------- truth recovery (targets)


def test_targets_on_two_wind_boxes(result, boxes):
    assert result.success, result.message
    for m, (name, _, tr, _) in zip(result.maneuvers, boxes, strict=True):
        e = m.estimates
        assert m.name == name and m.passes <= 4
        assert abs(e["C_A1"].value / tr["C_A1"] - 1) < 0.01, (name, e["C_A1"])
        assert abs(e["C_B1"].value / tr["C_B1"] - 1) < 0.01, (name, e["C_B1"])
        assert abs(e["C_A0"].value - tr["C_A0"]) < 0.05
        assert abs(e["C_B0"].value - tr["C_B0"]) < 0.05
        for w in ("wind_n", "wind_e", "wind_d"):
            assert abs(e[w].value - tr[w]) < 0.3, (name, w, e[w])
        for c in ("C_p0", "C_p1"):
            assert abs(e[c].value - tr[c]) < 3 * e[c].std, (name, c, e[c])
        # standard deviations small enough to make the targets meaningful
        assert e["C_A1"].std / tr["C_A1"] < 0.006 and e["C_B1"].std / tr["C_B1"] < 0.003
        assert e["C_A0"].std < 0.03 and e["C_B0"].std < 0.02 and e["wind_n"].std < 0.1
        nis = m.nis_statistics
        assert nis["consistent"], nis
        assert nis["lower"] < nis["mean"] < nis["upper"] and nis["expected"] == 3.0
        assert m.whiteness["white"], m.whiteness["fraction_outside"]
        assert np.all(m.smoothed_std <= m.filtered_std * (1 + 1e-9) + 1e-12)
        # reconstruction: GPS track within its noise, flow angles close to the truth
        res = m.gps - m.gps_reconstructed
        assert np.sqrt(np.mean(res**2)) < 0.6
        # the track at the data rate passes through the reconstruction at the fixes
        np.testing.assert_allclose(m.nav_antenna[m.fix_index], m.gps_reconstructed, atol=1e-9)
        np.testing.assert_array_equal(m.t_data[m.fix_index], m.t)
        assert np.sqrt(np.mean((m.alpha - tr["alpha"]) ** 2)) < 0.02 * DEG
        assert np.sqrt(np.mean((m.beta - tr["beta"]) ** 2)) < 0.02 * DEG


def test_combination_is_information_weighted(result):
    names = ("C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1")
    idx = [STATE_NAMES[3:].index(n) for n in names]
    infos, terms = [], []
    for m in result.maneuvers:
        info = np.linalg.inv(m.covariance[np.ix_(idx, idx)])
        infos.append(info)
        terms.append(info @ np.array([m.estimates[n].value for n in names]))
    cov = np.linalg.inv(sum(infos))
    x = cov @ sum(terms)
    np.testing.assert_allclose([result.parameters[n].value for n in names], x, rtol=1e-10)
    np.testing.assert_allclose(result.covariance, cov, rtol=1e-8)
    for n in names:   # the combination is better than either box
        assert result.parameters[n].std < min(m.estimates[n].std for m in result.maneuvers)
    cons = result.consistency["coefficients"]
    assert cons["dof"] == 6 and cons["p_value"] > 0.01
    # the two boxes have different winds: the wind "combination" says they disagree
    assert result.consistency["wind"]["p_value"] < 1e-6
    assert result.k_alpha.value == pytest.approx(1 / result.parameters["C_A1"].value)
    assert result.k_alpha.std == pytest.approx(
        result.parameters["C_A1"].std / result.parameters["C_A1"].value ** 2)


def test_windbox_json_follows_the_contract(result):
    d = json.loads(json.dumps(result.to_windbox_json()))
    assert set(d) >= {"parameters", "maneuvers", "innovations"}
    assert set(d["parameters"]) == {"C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1", "wind_n",
                                    "wind_e", "wind_d"}
    assert d["parameters"]["C_A1"]["unit"] == "deg" and d["parameters"]["C_p0"]["unit"] == "Pa"
    assert d["parameters"]["C_p1"]["unit"] == "-" and d["parameters"]["wind_e"]["unit"] == "m/s"
    assert [m["name"] for m in d["maneuvers"]] == ["wb8000", "wb16000"]
    m0 = d["maneuvers"][0]
    assert m0["parameters"]["C_A1"]["value"] == pytest.approx(
        result.maneuvers[0].estimates["C_A1"].value)
    assert set(m0["states"]) == {"bias_phi", "bias_theta", "bias_psi", "antenna_x",
                                 "antenna_y", "antenna_z"}
    assert m0["innovations"]["nis"]["consistent"] is True
    assert d["cross_check"]["K_alpha"]["unit"] == "1/deg"


def test_gps_velocity_sharpens_the_estimate():
    ch, tr, geo = synthetic_windbox(240.0, 10.0, 2.0, seed=4, gps_velocity=True)
    with_v = calibrate_windbox([ch], _cfg(geo)).maneuvers[0]
    without = calibrate_windbox([ch], _cfg(geo, use_gps_velocity=False)).maneuvers[0]
    assert with_v.innovations.shape[1] == 6 and without.innovations.shape[1] == 3
    for n in ("C_A0", "C_A1", "C_B0", "C_B1"):
        e = with_v.estimates[n]
        # 0.80-0.90 since the velocity noise is chosen by the likelihood (it was below 0.85
        # with the default 1e-3 m^2/s, which made the positions alone worth less)
        assert e.std < 0.92 * without.estimates[n].std, n
        assert abs(e.value - tr[n]) < 3 * e.std, (n, e)
    assert with_v.nis_statistics["consistent"]


def test_delay_profile_finds_the_recording_delays():
    ch, tr, geo = synthetic_windbox(240.0, 10.0, 2.0, seed=5, tau_alpha=0.13, tau_beta=0.13)
    plain = calibrate_windbox([ch], _cfg(geo)).maneuvers[0]
    r = calibrate_windbox([ch], _cfg(geo, delay_grid=(0.0, 0.1, 0.2, 0.3))).maneuvers[0]
    pa, pb = r.profiles
    assert (pa.channel, pb.channel) == ("pda", "pdb")
    assert abs(pb.tau_best - 0.13) < 3 * pb.tau_std and pb.tau_std < 0.03
    assert abs(pa.tau_best - 0.13) < 3 * pa.tau_std
    assert r.tau_alpha == pa.tau_best and r.tau_beta == pb.tau_best
    assert r.loglik > plain.loglik + 10.0
    assert pa.coefficient("C_A1").shape == (4,) and not pb.on_edge
    assert r.profiles[0].significant and r.profiles[1].significant
    # modelling the delays does not make the estimates worse, and std grows by the tau share
    # (against the same delays held: the model without them gets a larger GPS noise by EM)
    assert abs(r.estimates["C_B1"].value - tr["C_B1"]) < 3 * r.estimates["C_B1"].std
    same = calibrate_windbox([ch], _cfg(geo, noise_from_data=False)).maneuvers[0]
    fixed = calibrate_windbox([ch], _cfg(geo, tau_alpha=r.tau_alpha,
                                         tau_beta=r.tau_beta)).maneuvers[0]
    assert r.estimates["C_B1"].std >= 0.999 * fixed.estimates["C_B1"].std
    assert same.loglik < r.loglik


def test_sample_and_hold_gps_and_wrapped_heading_give_the_same_answer():
    ch, _, geo = synthetic_windbox(240.0, 5.0, 1.0, seed=6)
    base = calibrate_windbox([ch], _cfg(geo)).maneuvers[0]
    held = dict(ch)
    for c in ("gps_n", "gps_e", "gps_d"):
        g = ch[c].copy()
        for k in range(1, g.size):
            if np.isnan(g[k]):
                g[k] = g[k - 1]
        held[c] = g
    held["psi"] = np.unwrap(ch["psi"])
    other = calibrate_windbox([held], _cfg(geo)).maneuvers[0]
    assert other.t.size == base.t.size
    for n in ("C_A1", "C_B0", "wind_e"):
        assert other.estimates[n].value == pytest.approx(base.estimates[n].value, rel=1e-9)


# --------------------------------------------------------------------------------- messages


def test_clear_messages_for_unusable_maneuvers():
    ch, _, geo = synthetic_windbox(240.0, 5.0, 1.0, seed=7)
    no_gps = {k: v for k, v in ch.items() if not k.startswith("gps")}
    with pytest.raises(ValueError, match="'box': channel 'gps_n' is missing"):
        calibrate_windbox([WindboxManeuver("box", no_gps)], _cfg(geo))
    nan_gps = dict(ch, gps_n=np.full_like(ch["t"], np.nan))
    with pytest.raises(ValueError, match="needs GPS positions.*found 0 fixes"):
        calibrate_windbox([nan_gps], _cfg(geo))
    straight = dict(ch, psi=np.full_like(ch["t"], 0.3))
    with pytest.raises(ValueError, match="heading changes by only 0 deg"):
        calibrate_windbox([straight], _cfg(geo))


@pytest.mark.parametrize("change, match", [
    ({"k_alpha_per_deg": -0.079}, "k_alpha_per_deg must be positive"),
    ({"sigma_gps_m": 0.0}, "sigma_gps_m must be positive"),
    ({"velocity_psd": -1.0}, "velocity_psd must be >= 0"),
    ({"max_passes": 0}, "max_passes must be a positive integer"),
    ({"whiteness_lags": 2.5}, "whiteness_lags must be a positive integer"),
    ({"estimate_pressure_biases": "yes"}, "estimate_pressure_biases must be True or False"),
    ({"confidence": 1.5}, "confidence must be in"),
    ({"state_noise": {"wind_x": (1, 1, 1)}}, "unknown state 'wind_x'"),
    ({"state_noise": {"C_A1": (1.0, 0.1)}}, r"state_noise\['C_A1'\] must be"),
    ({"start": {"C_A9": 1.0}}, "config.start: 'C_A9'"),
    ({"delay_grid": (0.1, 0.0, 0.2)}, "delay_grid must be"),
])
def test_config_validation(change, match):
    ch, _, geo = synthetic_windbox(100.0, 2.0, 1.0, seed=8, n_legs=2)
    with pytest.raises(ValueError, match=match):
        calibrate_windbox([ch], _cfg(geo, **change))


def test_argument_and_channel_validation():
    ch, _, geo = synthetic_windbox(100.0, 2.0, 1.0, seed=9, n_legs=2)
    with pytest.raises(ValueError, match="config must be a WindboxConfig"):
        calibrate_windbox([ch], config={"sigma_gps_m": 1.0})
    with pytest.raises(ValueError, match="non-empty sequence"):
        calibrate_windbox([], _cfg(geo))
    with pytest.raises(ValueError, match="non-empty sequence"):
        calibrate_windbox(ch, _cfg(geo))
    with pytest.raises(ValueError, match=r"maneuvers\[0\] must be"):
        calibrate_windbox([np.zeros(3)], _cfg(geo))
    cases = [
        (dict(ch, pda=ch["pda"][:-1]), "channel 'pda' has shape"),
        (dict(ch, vtas=np.where(ch["t"] > ch["t"][5], ch["vtas"], np.nan)),
         "channel 'vtas' has non-finite"),
        (dict(ch, pdyn=-ch["pdyn"]), "channel 'pdyn' must be positive"),
        (dict(ch, t=ch["t"][::-1]), "'t' must be finite and strictly increasing"),
        (dict(ch, t=ch["t"][:5]), "'t' must be 1-D with >= 10 samples"),
    ]
    for bad, match in cases:
        with pytest.raises(ValueError, match=match):
            navigation_inputs(bad, name="m1")
    with pytest.raises(ValueError, match="channels must be a mapping"):
        navigation_inputs([1, 2, 3])
    with pytest.raises(ValueError, match="tau_alpha must be a finite delay"):
        navigation_inputs(ch, tau_alpha=np.inf)
    with pytest.raises(ValueError, match="gps_antenna_m must be 3 finite numbers"):
        navigation_inputs(ch, gps_antenna_m=(1.0, 2.0))
    nav = navigation_inputs(ch, **geo)
    with pytest.raises(ValueError, match="theta must have 17 entries"):
        airdata_solution(nav, np.zeros(3))
    with pytest.raises(ValueError, match="tau must be 17 non-negative"):
        ProcessNoise(np.ones(3), np.ones(17), np.ones(8), 0.0)
    with pytest.raises(ValueError, match="tau must be positive"):
        ProcessNoise(np.zeros(17), np.ones(17), np.ones(8), 0.0)
    with pytest.raises(ValueError, match="sigma_inputs must be 8 non-negative"):
        ProcessNoise(np.ones(17), np.ones(17), -np.ones(8), 0.0)
    with pytest.raises(ValueError, match="theta_ref must have 17"):
        error_state_system(nav, np.zeros(15), ProcessNoise(np.ones(17), np.ones(17),
                                                           np.ones(8), 0.0), GpsNoise(1.0))
    assert set(DEFAULT_STATE_NOISE) == set(STATE_NAMES[3:])


# ------------------------------------------------------------------ the flight-test simulator


@pytest.fixture(scope="module")
def simulated_box():
    from flowangles.simulation.simulator import (
        SimulationConfig,
        default_campaign,
        simulate_maneuvers,
    )
    cfg = SimulationConfig(small=True)
    specs = [s for s in default_campaign(cfg) if s.kind == "windbox"]
    (m, _), = simulate_maneuvers(specs, cfg)
    eff = cfg.effects
    wb = WindboxConfig(gps_antenna_m=tuple(eff.declared("gps")),
                       probe_position_m=tuple(eff.declared("probe")),
                       sigma_attitude_rad=eff.noise_attitude, sigma_pda_pa=eff.noise_pda,
                       sigma_pdb_pa=eff.noise_pdb, sigma_gps_m=eff.noise_gps_position,
                       sigma_gps_velocity_mps=eff.noise_gps_velocity)
    return m, eff, wb


def test_simulator_wind_box_with_the_output_error_biases_and_delays(simulated_box):
    """The simulator's probe follows Eq. 5 (K = 0.0819/deg, pda/pdb biases, 0.13 s delays);
    with the biases and delays of the output error method held fixed, Eq. 12 recovers 1/K."""
    from flowangles.simulation.sensors import position_error
    from flyby.physics.airdata import cas_from_impact_pressure
    m, eff, wb = simulated_box
    cfg = dataclasses.replace(wb, start={"bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb},
                              tau_alpha=eff.tau_alpha, tau_beta=eff.tau_beta)
    r = calibrate_windbox([WindboxManeuver(m.spec.name, m.channels)], cfg).maneuvers[0]
    e, k = r.estimates, eff.k_alpha_per_deg[0]
    assert abs(e["C_A1"].value * k - 1) < 0.01 and abs(e["C_B1"].value * eff.k_beta_per_deg[0]
                                                       - 1) < 0.01
    assert abs(e["C_A0"].value - np.degrees(eff.misalignment_alpha)) < 0.05
    assert abs(e["C_B0"].value - np.degrees(eff.misalignment_beta)) < 0.05
    for i, w in enumerate(("wind_n", "wind_e", "wind_d")):
        assert abs(e[w].value - m.truth["wind_ned"][i]) < 0.3
    # Eq. 11 truth: the noseboom static error, linearized over the box's dynamic pressures
    pm = m.channels["pdyn"]
    c1, c0 = np.polyfit(pm, pm + position_error(eff.dp_noseboom, cas_from_impact_pressure(pm)), 1)
    assert abs(e["C_p0"].value - c0) < 3 * e["C_p0"].std
    assert abs(e["C_p1"].value - (c1 - 1)) < 3 * e["C_p1"].std
    assert r.fixed == {"bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb}
    assert abs(r.nis_statistics["mean"] / r.nis_statistics["expected"] - 1) < 0.05


def test_simulator_wind_box_in_the_papers_form_absorbs_the_pda_bias(simulated_box):
    """Without the difference-pressure biases (the paper's Eq. 12) the term -bias_pda/(K pdyn)
    is left to C_A0 + C_A1 pda/pdyn: in level flight alpha ~ 1/pdyn, so C_A1 comes out low by
    several percent (like the least-squares projection of that term predicts), and C_B0 takes
    about -bias_pdb / (K pdyn)."""
    m, eff, wb = simulated_box
    r = calibrate_windbox([WindboxManeuver(m.spec.name, m.channels)], wb).maneuvers[0]
    k = eff.k_alpha_per_deg[0]
    q, pda = m.channels["pdyn"], m.channels["pda"]
    shift, slope = np.linalg.lstsq(np.stack([np.ones_like(q), pda / q], axis=1),
                                   -eff.bias_pda / (k * q), rcond=None)[0]
    rel = r.estimates["C_A1"].value * k - 1
    assert rel < -0.02 and 0.5 < rel / (k * slope) < 2.0
    assert r.estimates["C_A0"].value == pytest.approx(shift, abs=0.05)
    assert r.estimates["C_B0"].value == pytest.approx(np.mean(-eff.bias_pdb / (k * q)), rel=0.15)


def test_drift_of_the_states_chosen_by_the_likelihood():
    """Calm air takes the smallest Gauss-Markov drive; a wind wandering by metres per second
    (ten times the default drive) keeps the default (issue 14: the std follow the data)."""
    from flowangles.windbox.calibration import DRIFT_SCALES

    calm, _, geo = synthetic_windbox(240.0, 10.0, 2.0, seed=4)
    windy, _, _ = synthetic_windbox(240.0, 10.0, 2.0, seed=4, wind_drift_std=(2.0, 2.0, 0.5))
    rc = calibrate_windbox([calm], WindboxConfig(**geo)).maneuvers[0]
    rw = calibrate_windbox([windy], WindboxConfig(**geo)).maneuvers[0]
    assert rc.noise["drift_scale"] == min(DRIFT_SCALES)
    assert rw.noise["drift_scale"] == 1.0
    ll = rw.noise["drift_loglik"]
    assert ll["1"] > ll["0.1"] + 100
    assert rc.estimates["wind_n"].std < 0.5 * rw.estimates["wind_n"].std
    declared = calibrate_windbox([calm], WindboxConfig(**geo, noise_from_data=False))
    assert declared.maneuvers[0].noise["drift_scale"] == 1.0


def test_measured_std_factors_by_gps_rate():
    """The measured factors of the std (issue 14): by whether GPS is at every sample, stated
    per box, and applied to its std."""
    from flowangles.windbox.calibration import STD_FACTORS, std_factors

    assert std_factors(10, 20) == STD_FACTORS["gps_every_sample"]
    assert std_factors(4, 20) == STD_FACTORS["gps_slower"]
    assert all(v >= 1.0 for t in STD_FACTORS.values() for v in t.values())
    ch, _, geo = synthetic_windbox(240.0, 5.0, 5.0, seed=6)
    r = calibrate_windbox([ch], WindboxConfig(**geo)).maneuvers[0]
    assert r.noise["std_factors"] == STD_FACTORS["gps_every_sample"]
    i = list(STATE_NAMES[3:]).index("C_p1")
    smoother = r.smoothed_std[r.t.size // 2, i + 3]
    assert r.estimates["C_p1"].std == pytest.approx(1.90 * smoother, rel=1e-9)


def test_gps_at_every_sample_filtered_on_averaged_blocks():
    """GPS at every sample of a 25 Hz box: the filter steps at 5 Hz on block averages of the
    fixes (five times fewer steps) and agrees with the filter at every fix within a fifth of
    the std; the GPS noise per fix comes out as the truth's either way; the std carry the
    factors of their own regime."""
    from flowangles.windbox.calibration import STD_FACTORS
    from flowangles.windbox.error_state import average_blocks

    z = np.arange(12.0)[:, None] * np.ones((1, 2))
    z[3, 1] = np.nan
    avg, cnt = average_blocks(z, 5)            # fixes 0-2 -> step 0, 3-7 -> 5, 8-11 -> 10
    assert cnt[:, 0].tolist() == [3, 5, 4] and cnt[:, 1].tolist() == [3, 4, 4]
    assert avg[:, 0] == pytest.approx([1.0, 5.0, 9.5]) and avg[1, 1] == pytest.approx(5.5)
    ch, tr, geo = synthetic_windbox(240.0, 25.0, 25.0, seed=8)
    thin = calibrate_windbox([ch], WindboxConfig(**geo)).maneuvers[0]
    full = calibrate_windbox([ch], WindboxConfig(**geo, gps_step_hz=None)).maneuvers[0]
    assert thin.t.size * 5 == pytest.approx(full.t.size, abs=5)
    assert thin.noise["std_factors"] == STD_FACTORS["gps_averaged"]
    assert full.noise["std_factors"] == STD_FACTORS["gps_every_sample"]
    for n in ("C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1", "wind_n", "wind_e"):
        a, b = thin.estimates[n], full.estimates[n]
        sa = a.std / STD_FACTORS["gps_averaged"].get(n, 1.0)
        sb = b.std / STD_FACTORS["gps_every_sample"].get(n, 1.0)
        assert abs(a.value - b.value) < 0.2 * sb and sa == pytest.approx(sb, rel=0.15), n
        assert abs(a.value - tr[n]) < 3.5 * a.std, (n, a, tr[n])
    for r in (thin, full):
        assert r.noise["gps_position"] == pytest.approx(0.5, rel=0.1)
        assert r.nis_statistics["consistent"], r.nis_statistics

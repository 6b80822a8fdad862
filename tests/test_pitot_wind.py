"""Airspeed scale and offset and the wind from GPS and a pitot-static airspeed (issue 18).

Data from the 6-DOF simulator's wind box of the small campaign (414 s, four 90-deg turns,
wind 8 m/s from 240 deg, accelerations and +-6 deg sideslips on the legs), the noseboom's
position error switched off and an Eq. 11 error put on its recorded ``pdyn`` (C_p0 = 20 Pa,
C_p1 = 0.08: about 4 % on the airspeed), or a scale and offset on ``vtas``. The estimator
fits neither the simulator's flight nor its sensors; more seeds in benchmarks/pitot_wind.py.
"""

import numpy as np
import pytest

from flowangles.windbox.pitot_wind import (
    PitotWindConfig,
    calibrate_pitot_wind,
    fit_pitot_wind,
    heading_coverage,
    pitot_wind_data,
)

C_P0, C_P1, K_V, V_0 = 20.0, 0.08, 1.04, 0.5


def simulated_box(seed: int, turbulence: str = "none"):
    """The recorded channels with the airspeed errors, gps_time apart, the true wind, the
    sensor effects."""
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    # the static sources exact (no position error, the basic ports at the c.g.): the truth
    # of the Eq. 11 error put on pdyn (and of K_V, V_0 on vtas) is then exact
    eff = SensorEffects(dp_noseboom=(0.0, 0.0, 0.0), dp_basic=(0.0, 0.0, 0.0),
                        static_port_position=(0.0, 0.0, 0.0))
    cfg = sim.SimulationConfig(seed=seed, effects=eff, small=True, turbulence=turbulence)
    specs = [s for s in sim.default_campaign(cfg) if s.kind == "windbox"]
    m, _ = sim.simulate_maneuvers(specs, cfg)[0]
    ch = dict(m.channels)
    ch["pdyn"] = (ch["pdyn"] - C_P0) / (1.0 + C_P1)            # Eq. 11 inverted
    ch["vtas"] = (ch["vtas"] - V_0) / K_V
    gt = ch.pop("gps_time")
    return ch, gt, m.truth["wind_ned"], eff


@pytest.fixture(scope="module")
def boxes():
    return [simulated_box(seed) for seed in (11, 12, 13)]


def _cfg(eff, **kw):
    return PitotWindConfig(gps_antenna_m=eff.gps_antenna, pitot_position_m=eff.probe_position,
                           **kw)


def test_eq11_scale_offset_and_wind_within_their_std_over_seeds(boxes):
    z = []
    for ch, gt, wind, eff in boxes:
        f = fit_pitot_wind([pitot_wind_data(ch, "wbx", gt)], _cfg(eff))
        assert f.form == "pdyn" and f.status == "ok" and f.scale_committed and f.success
        p = f.parameters
        truth = {"C_p0": C_P0, "C_p1": C_P1, "wind_n": wind[0], "wind_e": wind[1]}
        z += [(p[k].value - v) / p[k].std for k, v in truth.items()]
        assert abs(p["C_p1"].value - C_P1) < 0.003 and abs(p["wind_n"].value - wind[0]) < 0.05
        assert p["C_p1"].std < 0.002 and p["wind_e"].std < 0.05
        assert f.observability["heading_coverage_deg"] > 350
        assert f.observability["heading_change_deg"] == pytest.approx(360 + 40, abs=20)
    z = np.array(z)
    assert np.max(np.abs(z)) < 3.5 and 0.3 < np.sqrt(np.mean(z**2)) < 2.0


def test_airspeed_form_scale_at_the_flown_speed(boxes):
    """vtas alone, at speeds within 3 %: the offset is held (one number with the scale) and
    K_V is the ratio at the flown speeds, K_V + V_0 / mean(vtas)."""
    ch, gt, wind, eff = boxes[0]
    cg = PitotWindConfig(gps_antenna_m=eff.gps_antenna)    # the simulator's vtas: at the c.g.
    f = fit_pitot_wind([pitot_wind_data(ch, "wbx", gt, form="vtas")], cg)
    assert f.form == "vtas" and f.held == {"V_0": 0.0} and "held" in f.observability[
        "terms"]["V_0"]
    k_eff = K_V + V_0 / np.mean(ch["vtas"])
    assert abs(f.parameters["K_V"].value - k_eff) < 3.5 * f.parameters["K_V"].std
    assert abs(f.parameters["wind_e"].value - wind[1]) < 0.05
    est = fit_pitot_wind([pitot_wind_data(ch, "wbx", gt, form="vtas")],
                         PitotWindConfig(gps_antenna_m=eff.gps_antenna, offset="estimate"))
    assert "V_0" in est.parameters and est.parameters["V_0"].std > f.parameters["K_V"].std


@pytest.mark.parametrize("span, coverage", [((0.0, 38.0), 10.0), ((0.0, 160.0), 150.0),
                                            ((0.0, 230.0), 200.0)])
def test_not_enough_turning_is_said_and_the_scale_not_committed(boxes, span, coverage):
    """A straight leg, a quarter and a half of the box (the heading coverage below 270 deg):
    the status says so and the scale is not committed; the straight leg also by the std."""
    ch, gt, wind, eff = boxes[1]
    t = ch["t"] - ch["t"][0]
    keep = (t >= span[0]) & (t <= span[1])
    d = pitot_wind_data({k: v[keep] for k, v in ch.items()}, "cut", gt[keep])
    f = fit_pitot_wind([d], _cfg(eff))
    assert f.status == "not enough turning" and not f.scale_committed
    assert "not enough turning" in f.message and "not committed" in f.message
    assert f.observability["heading_coverage_deg"] < coverage
    assert not f.observability["terms"]["K_V"]["determined"]
    if span[1] < 40:
        assert f.parameters["K_V"].std > 0.005 and "std of K_V" in f.message


def test_combined_maneuvers_share_the_scale_each_its_own_wind(boxes):
    """A full box and a straight leg together: each alone has its status, the combined
    scale is nearly the full box's (the leg adds little: its wind is its own)."""
    ch, gt, wind, eff = boxes[2]
    t = ch["t"] - ch["t"][0]
    leg = t <= 38.0
    full = pitot_wind_data(ch, "full", gt)
    straight = pitot_wind_data({k: v[leg] for k, v in ch.items()}, "leg", gt[leg])
    r = calibrate_pitot_wind([full, straight], _cfg(eff))
    assert [m.status for m in r.maneuvers] == ["ok", "not enough turning"]
    assert r.combined.maneuvers == ("full", "leg") and r.success
    a, c = r.maneuvers[0].parameters["C_p1"], r.combined.parameters["C_p1"]
    assert abs(c.value - a.value) < 0.5 * a.std and c.std <= a.std * 1.01


def test_sideslip_assumption_adds_an_offset_seen_only_with_turning(boxes):
    """beta = 0 (coordinated flight) with its offset: determined on the box (its truth, the
    simulator's sideslip legs averaging out, near zero), not on a straight leg."""
    ch, gt, wind, eff = boxes[0]
    f = fit_pitot_wind([pitot_wind_data(ch, "wbx", gt)], _cfg(eff, sideslip="zero"))
    b = f.parameters["sideslip_offset_deg"]
    assert abs(b.value) < 3 * b.std and b.std < 0.5 and f.sideslip == "zero"
    assert f.noise["sigma_sideslip_deg"] > 1.0        # the +-6 deg legs break the assumption
    assert f.observability["terms"]["sideslip_offset_deg"]["determined"]
    t = ch["t"] - ch["t"][0]
    leg = t <= 38.0
    s = fit_pitot_wind([pitot_wind_data({k: v[leg] for k, v in ch.items()}, "leg", gt[leg])],
                       _cfg(eff, sideslip="zero"))
    assert not s.observability["terms"]["sideslip_offset_deg"]["determined"]
    with pytest.raises(ValueError, match="'beta'"):
        fit_pitot_wind([pitot_wind_data(ch, "wbx", gt)], _cfg(eff, sideslip="measured"))


def test_in_turbulence_the_offset_is_held_and_the_scale_at_the_flown_speed_kept():
    """Moderate turbulence (Dryden, 3 m/s): gusts change the recorded airspeed and are left
    in |v_gps - wind|, so the slope against the speed that splits offset from scale is
    attenuated (errors in variables): the offset is held, saying why, and K_V (the scale at
    the mean condition) stays within its std of the truth."""
    from flowangles.windbox.airdata_navigation import true_airspeed

    ch, gt, wind, eff = simulated_box(14, "moderate")
    d = pitot_wind_data(ch, "wbx", gt)
    f = fit_pitot_wind([d], _cfg(eff))
    assert f.held == {"C_p0": 0.0} and "gusts make" in f.observability["terms"]["C_p0"]["why"]
    assert f.observability["gust_share_of_speed_variance"] > 0.05
    assert 3.0 < f.noise["gust_sigma_across_mps"] < 6.0      # sqrt(2) x 3 m/s
    m = {c: np.array([np.mean(getattr(d, c))]) for c in ("pdyn", "pst", "oat")}
    k = (true_airspeed(C_P0 + (1 + C_P1) * m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])[0]
         / true_airspeed(m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])[0])[0]
    assert abs(f.parameters["K_V"].value - k) < 3.5 * f.parameters["K_V"].std
    assert f.status == "ok" and abs(f.parameters["wind_n"].value - wind[0]) < 0.5


def test_slowly_varying_wind_as_a_random_walk():
    """The kinematic wind box of tests/windbox_fixture.py (480 s) with a wind wandering by
    3.5 and 5 m/s peak to peak (Gauss-Markov, 300 s): the random-walk wind follows it better
    than a constant one, and the airspeed residuals come down to a fifth. (A wind that drifts
    on a straight leg trades with the scale: C_p1 is then worth +-0.005, not +-0.0005.)"""
    from windbox_fixture import synthetic_windbox

    ch, truth, geo = synthetic_windbox(480.0, 5.0, 5.0, seed=3, wind_drift_std=(2.0, 2.0, 0.0),
                                       drift_tau=300.0)
    ch = {k: v for k, v in ch.items() if not k.startswith(("gps_n", "gps_e", "gps_d"))}
    v = np.gradient(truth["position"], ch["t"], axis=0)
    rng = np.random.default_rng(0)
    for j, c in enumerate(("gps_vn", "gps_ve", "gps_vd")):
        ch[c] = v[:, j] + 0.05 * rng.standard_normal(v.shape[0])
    d = pitot_wind_data(ch, "drift")
    const = fit_pitot_wind([d], PitotWindConfig())
    walk = fit_pitot_wind([d], PitotWindConfig(wind_drift=0.05, wind_knot_s=30.0))
    wt = truth["wind_t"][:, :2]
    err = {k: np.sqrt(np.mean((f.wind - wt) ** 2)) for k, f in (("c", const), ("w", walk))}
    assert err["w"] < 0.7 * err["c"] and err["w"] < 0.7
    assert walk.noise["sigma_airspeed_mps"] < 0.3 * const.noise["sigma_airspeed_mps"]


def test_heading_coverage():
    assert heading_coverage(np.linspace(0, 2 * np.pi, 100)) == pytest.approx(360 * 99 / 100,
                                                                              abs=0.1)
    assert heading_coverage(np.full(5, 1.0)) == 0.0
    assert heading_coverage(np.radians([350.0, 10.0, 80.0])) == pytest.approx(90.0)
    assert heading_coverage(np.radians(np.r_[np.arange(0, 91), np.arange(180, 271)])) == \
        pytest.approx(270.0)


def test_bad_input_is_named():
    t = np.arange(50.0)
    ch = {"t": t, "gps_vn": np.ones(50), "gps_ve": np.sin(t)}
    with pytest.raises(ValueError, match="'m1'.*vtas"):
        pitot_wind_data(ch, "m1")
    with pytest.raises(ValueError, match="'gps_ve' is missing"):
        pitot_wind_data({"t": t, "gps_vn": t, "vtas": t}, "m2")
    with pytest.raises(ValueError, match="pst, oat missing"):
        pitot_wind_data(dict(ch, pdyn=t), "m3", form="pdyn")
    with pytest.raises(ValueError, match="3 GPS fixes"):
        pitot_wind_data({"t": t, "gps_vn": np.repeat([1.0, 2, 3], [20, 20, 10]),
                         "gps_ve": np.zeros(50), "vtas": t}, "m4")
    for kw, match in (({"sideslip": "left"}, "sideslip must be"),
                      ({"offset": "no"}, "offset must be"),
                      ({"min_heading_coverage_deg": 400.0}, "min_heading_coverage_deg"),
                      ({"max_scale_std": 0.0}, "max_scale_std"),
                      ({"wind_drift": -1.0}, "wind_drift"), ({"wind_knot_s": 0.1},
                                                             "wind_knot_s")):
        with pytest.raises(ValueError, match=match):
            PitotWindConfig(**kw)
    with pytest.raises(ValueError, match="no maneuver"):
        fit_pitot_wind([])


def test_bartlett_sandwich_by_fft_equals_the_sum_over_lags():
    from flowangles.windbox.pitot_wind import _bartlett_middle, _first_zero

    rng = np.random.default_rng(1)
    g = np.cumsum(rng.standard_normal((300, 4)), axis=0) * 0.1 + rng.standard_normal((300, 4))
    r = np.cumsum(rng.standard_normal(300))
    span = int(np.clip(2 * _first_zero(r), 2, 150))
    ref = g.T @ g
    for lag in range(1, span + 1):
        c = g[lag:].T @ g[:-lag]
        ref = ref + (1 - lag / (span + 1)) * (c + c.T)
    assert span > 10
    np.testing.assert_allclose(_bartlett_middle([(g, [r])]), ref, rtol=1e-12,
                               atol=1e-12 * np.abs(ref).max())


def test_measured_sideslip_gives_the_vane_offset():
    """A sideslip vane (the simulator's, 0.8 deg bias) as the reference: the offset is the
    vane's bias, the sideslip residuals the vane's noise; with beta = 0 assumed instead the
    box's +-6 deg sideslip legs stay in the residuals."""
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects(dp_noseboom=(0.0, 0.0, 0.0), dp_basic=(0.0, 0.0, 0.0),
                        static_port_position=(0.0, 0.0, 0.0), vanes="add",
                        vane_bias_beta=np.radians(0.8))
    cfg = sim.SimulationConfig(seed=15, effects=eff, small=True)
    m, _ = sim.simulate_maneuvers([s for s in sim.default_campaign(cfg)
                                   if s.kind == "windbox"], cfg)[0]
    ch = dict(m.channels)
    d = pitot_wind_data(ch, "wbx", ch.pop("gps_time"))
    meas = fit_pitot_wind([d], _cfg(eff, sideslip="measured"))
    zero = fit_pitot_wind([d], _cfg(eff, sideslip="zero"))
    b = meas.parameters["sideslip_offset_deg"]
    assert abs(b.value + 0.8) < 3.5 * b.std + 0.003 and b.std < 0.01
    assert meas.noise["sigma_sideslip_deg"] < 0.1 < 1.0 < zero.noise["sigma_sideslip_deg"]
    assert abs(meas.parameters["wind_e"].value - m.truth["wind_ned"][1]) < 0.02

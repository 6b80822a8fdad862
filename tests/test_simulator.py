"""The flight-test simulator: consistency with the FPR kinematics, sensor effects one by one,
determinism, pilot inputs, turbulence, the written folder and the command line."""

import json
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

import flowangles.simulation.pilot_inputs as pi
from flowangles.simulation.aircraft import dcm_body_from_ned
from flowangles.simulation.sensors import SensorEffects, k_of_mach
from flowangles.simulation.simulator import (
    DYNAMIC_TABLE,
    FLYBY_TABLE,
    ManeuverSpec,
    SimulationConfig,
    default_campaign,
    flight_condition,
    simulate_maneuvers,
)
from flowangles.simulation.turbulence import dryden_gusts, turbulence_sigma
from flyby.physics.airdata import cas_from_impact_pressure, impact_pressure_from_mach
from flyby.physics.atmosphere import GAMMA, R_AIR

DYN = ManeuverSpec("dyn_t", "dynamic", 16000.0, 220.0, -6.0, 20.0, 30.0,
                   params={"de_deg": 2.5, "dr_deg": 2.5, "da_deg": 2.0, "t_elevator": 2.0,
                           "t_rudder": 9.0, "t_aileron": 15.0})
IDEAL_CG = SensorEffects.ideal(imu_position=(0.0, 0.0, 0.0))


def fly(effects=None, specs=(DYN,), **cfg):
    config = SimulationConfig(effects=effects or SensorEffects(), **cfg)
    return simulate_maneuvers(list(specs), config)


@pytest.fixture(scope="module")
def base():
    return fly()[0][0].channels


# ----------------------------------------------------------------- consistency with the FPR
@pytest.mark.parametrize("kind", ["dynamic", "sideslip", "windbox"])
def test_noise_free_inputs_through_fpr_kinematics_reproduce_the_states(kind):
    """Integrating the recorded ax..r (IMU at the c.g., ideal sensors) with the FPR model of
    flowangles.model.kinematics gives back the simulated u, v, w, Euler angles and height."""
    from flowangles.model.kinematics import integrate_rk4, reconstruct
    cfg = SimulationConfig(small=True, effects=IDEAL_CG)
    spec = [s for s in default_campaign(cfg) if s.kind == kind][0]
    (m, truth_at), = simulate_maneuvers([spec], cfg)
    c = m.channels
    t = c["t"] - c["t"][0]
    s = truth_at(t)
    a = np.column_stack([c["ax"], c["ay"], c["az"]])
    om = np.column_stack([c["p"], c["q"], c["r"]])
    x0 = s.x[0]
    fp = reconstruct(t, a, om, x0[None, 0:3], x0[None, 6:9], np.array([x0[11]]))
    tol_v, tol_e, tol_h = (0.005, 2e-5, 0.01) if kind != "windbox" else (0.005, 2e-5, 0.3)
    assert np.max(np.abs(fp.velocity - s.x[:, 0:3])) < tol_v            # [m/s]
    de = fp.euler - s.x[:, 6:9]
    de[:, 2] = (de[:, 2] + np.pi) % (2 * np.pi) - np.pi
    assert np.max(np.abs(de)) < tol_e                                    # [rad]
    assert np.max(np.abs(fp.height - s.x[:, 11])) < tol_h                # [m]
    assert np.allclose(c["phi"], s.x[:, 6]) and np.allclose(c["psi"], s.x[:, 8])
    if kind == "dynamic":  # the textbook RK4 of the same equations agrees as well
        xr = integrate_rk4(t, np.r_[x0[0:3], x0[6:9], x0[11]], a, om)
        assert np.max(np.abs(xr[:, 0:3] - s.x[:, 0:3])) < tol_v


def test_probe_outputs_follow_eq5_exactly():
    """pda(t) = K(M) pdyn(t - tau_q) alpha_deg(t - tau_alpha) + bias, alpha and pdyn at the
    probe from V + omega x r (recomputed here from the states)."""
    eff = replace(IDEAL_CG, bias_pda=131.0, bias_pdb=200.0, tau_alpha=0.13, tau_beta=0.11,
                  tau_q=0.05)
    (m, truth_at), = fly(eff)
    c = m.channels
    t = c["t"] - c["t"][0]
    r = np.array(eff.probe_position)

    def at_probe(tq):
        s = truth_at(np.maximum(tq, 0.0))
        v = s.v_air + np.cross(s.x[:, 3:6], r)
        speed = np.linalg.norm(v, axis=1)
        qc = impact_pressure_from_mach(speed / np.sqrt(GAMMA * R_AIR * s.temperature),
                                       s.pressure)
        return np.arctan2(v[:, 2], v[:, 0]), np.arcsin(v[:, 1] / speed), qc, s

    alpha, _, _, _ = at_probe(t - 0.13)
    _, beta, _, _ = at_probe(t - 0.11)
    _, _, qc_d, s_q = at_probe(t - 0.05)
    k_a = k_of_mach(eff.k_alpha_per_deg, eff.k_alpha_mach, s_q.mach)
    assert np.allclose(c["pda"], k_a * qc_d * np.degrees(alpha) + 131.0, rtol=1e-10, atol=1e-8)
    assert np.allclose(c["pdb"], 0.0819 * qc_d * np.degrees(beta) + 200.0, rtol=1e-10,
                       atol=1e-8)
    _, _, qc0, s0 = at_probe(t)
    # the probe senses the static pressure at its own height: rho g (down of r below c.g.)
    phi, theta = s0.x[:, 6], s0.x[:, 7]
    down = -np.sin(theta) * r[0] + np.sin(phi) * np.cos(theta) * r[1] + np.cos(phi) * np.cos(
        theta) * r[2]
    p_probe = s0.pressure * (1 + 9.80665 * down / (R_AIR * s0.temperature))
    assert np.allclose(c["ptot"], p_probe + qc0, rtol=1e-12)
    assert np.allclose(c["pdyn"], c["ptot"] - c["pst_nb"], rtol=1e-12, atol=1e-7)
    assert np.ptp(np.degrees(alpha)) > 3.0 and np.ptp(np.degrees(beta)) > 3.0


def test_delay_shifts_the_record():
    """A delay tau > 0 means y_recorded(t) = y(t - tau): with tau_alpha = tau_q = 0.2 s the
    whole pda lags by 10 samples at 50 Hz."""
    e0 = replace(IDEAL_CG, tau_q=0.0)
    p0 = fly(e0)[0][0].channels["pda"]
    p1 = fly(replace(e0, tau_alpha=0.2, tau_q=0.2))[0][0].channels["pda"]
    assert np.allclose(p1[10:], p0[:-10], rtol=1e-9, atol=1e-9)
    assert np.max(np.abs(p1 - p0)) > 50.0


def test_static_sources_and_air_data():
    # sources at the c.g. height (probe and ports on the c.g.'s horizontal through the attitude
    # would not be): here both at the c.g. so that only the position errors remain
    eff = replace(IDEAL_CG, dp_noseboom=(-10.0, 0.25, 0.0085), dp_basic=(1.0, 0.0, 2e-4),
                  probe_position=(0.0, 0.0, 0.0), static_port_position=(0.0, 0.0, 0.0))
    (m, truth_at), = fly(eff)
    c = m.channels
    s = truth_at(c["t"] - c["t"][0])
    vcas = cas_from_impact_pressure(impact_pressure_from_mach(s.mach, s.pressure))
    assert np.allclose(c["pst_nb"] - s.pressure, -10 + 0.25 * vcas + 0.0085 * vcas ** 2,
                       atol=1e-6)
    assert np.allclose(c["pst"] - s.pressure, 1.0 + 2e-4 * vcas ** 2, atol=1e-6)
    assert 50.0 < np.mean(c["pst_nb"] - s.pressure) < 200.0         # tens to ~150 Pa
    assert np.allclose(c["mach"], s.mach, atol=2e-5)                 # basic error: tiny
    assert np.allclose(c["vtas"], s.vtas, atol=0.01)
    assert np.allclose(c["oat"], s.temperature)


def test_static_sources_sense_the_pressure_at_their_height():
    """A source 1 m below the c.g. reads rho g more than the c.g.'s static pressure."""
    base = replace(IDEAL_CG, dp_noseboom=(0.0, 0.0, 0.0), dp_basic=(0.0, 0.0, 0.0),
                   static_port_position=(0.0, 0.0, 0.0))
    low = replace(base, static_port_position=(0.0, 0.0, 1.0))
    (m0, truth_at), = fly(base)
    (m1, _), = fly(low)
    s = truth_at(m0.channels["t"] - m0.channels["t"][0])
    rho_g = s.pressure / (R_AIR * s.temperature) * 9.80665
    expected = rho_g * np.cos(s.x[:, 6]) * np.cos(s.x[:, 7])
    assert np.allclose(m1.channels["pst"] - m0.channels["pst"], expected, rtol=1e-9)
    assert 5.0 < np.mean(expected) < 13.0         # rho g at the maneuver's altitude [Pa/m]


# ----------------------------------------------------------------- each effect, exactly
CASES = [
    ({"tau_alpha": 0.2}, {"pda"}),
    ({"tau_beta": 0.0}, {"pdb"}),
    ({"tau_q": 0.1}, {"pda", "pdb"}),
    ({"lag_alpha": 0.05}, {"pda"}),
    ({"bias_pda": 150.0}, {"pda"}),
    ({"k_alpha_per_deg": (0.08,), "k_alpha_mach": (0.0,)}, {"pda"}),
    ({"k_beta_per_deg": (0.07, 0.09), "k_beta_mach": (0.3, 0.6)}, {"pdb"}),
    ({"misalignment_alpha": 0.01}, {"pda"}),
    ({"upwash": 0.05}, {"pda"}),
    ({"sidewash": 0.05}, {"pdb"}),
    ({"probe_position": (7.6, 0.1, 0.7)}, {"pda", "pdb", "ptot", "pdyn", "pst_nb"}),
    ({"static_port_position": (2.0, 0.0, 1.0)}, {"pst", "h", "mach", "vtas"}),
    ({"probe_position_error": (0.4, 0.0, 0.0)}, set()),      # only the declared value
    ({"imu_position": (1.5, 0.2, 0.3)}, {"ax", "ay", "az"}),
    ({"bias_accel": (0.03, -0.02, 0.1)}, {"az"}),
    ({"scale_accel": (0.01, 0.0, 0.0)}, {"ax"}),
    ({"bias_gyro": (0.001, 0.0, 0.0)}, {"p"}),
    ({"scale_gyro": (0.0, 0.02, 0.0)}, {"q"}),
    ({"bias_attitude": (0.0, 0.002, 0.0)}, {"theta"}),
    ({"noise_pda": 0.0}, {"pda"}),
    ({"noise_accel": 0.0}, {"ax", "ay", "az"}),
    ({"dp_noseboom": (0.0, 0.0, 0.0)}, {"pst_nb", "pdyn"}),
    ({"dp_basic": (20.0, 0.0, 0.0)}, {"pst", "h", "mach", "vtas"}),
    ({"noise_oat": 0.0}, {"oat", "vtas"}),
    ({"tau_pdyn": 0.1}, {"pdyn"}),
]


def _changed(a, b):
    assert set(a) == set(b)
    return {k for k in a if not np.array_equal(a[k], b[k])}


@pytest.mark.parametrize("change, expected", CASES)
def test_each_effect_changes_exactly_its_channels(base, change, expected):
    ch = fly(replace(SensorEffects(), **change))[0][0].channels
    assert _changed(base, ch) == expected


def test_lever_arm_error_is_declared_not_recorded(base):
    from flowangles.simulation.io import campaign_tables
    from flowangles.simulation.simulator import build_campaign
    eff = replace(SensorEffects(), probe_position_error=(0.4, 0.0, -0.1))
    camp = build_campaign(SimulationConfig(effects=eff), specs=[DYN])
    assert np.allclose(campaign_tables(camp)["aircraft"]["probe_position_m"], [9.0, 0.0, 0.4])
    assert _changed(base, camp.maneuvers[0].channels) == set()


def test_vanes_and_gps_channels(base):
    add = fly(replace(SensorEffects(), vanes="add", vane_f_alpha=1.05,
                      vane_bias_alpha=0.01))[0][0].channels
    assert set(add) - set(base) == {"alpha", "beta"}
    assert all(np.array_equal(add[k], base[k]) for k in base)
    rep = fly(replace(SensorEffects(), vanes="replace"))[0][0].channels
    assert "pda" not in rep and "pdb" not in rep and "alpha" in rep
    eff = replace(IDEAL_CG, gps_rate=5.0)
    (m, truth_at), = fly(eff, gps_all=True)
    c = m.channels
    t = c["t"] - c["t"][0]
    fixes = np.flatnonzero(np.r_[True, np.diff(c["gps_time"]) > 0])
    assert np.allclose(np.diff(c["t"][fixes]), 0.2)
    assert np.all(c["gps_time"][fixes] == c["t"][fixes])
    s = truth_at(t[fixes])
    lever = np.einsum("nji,j->ni", dcm_body_from_ned(s.x[:, 6], s.x[:, 7], s.x[:, 8]),
                      np.array(eff.gps_antenna))
    assert np.allclose(c["gps_n"][fixes], s.x[:, 9] + lever[:, 0], atol=1e-9)
    assert np.allclose(c["gps_d"][fixes], -s.x[:, 11] + lever[:, 2], atol=1e-9)
    moved = fly(replace(eff, gps_antenna=(3.0, 0.0, -2.0)), gps_all=True)[0][0].channels
    assert {k for k in c if not np.array_equal(c[k], moved[k])} == {
        "gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd"}


def test_turbulence_changes_the_flight_and_is_seeded(base):
    a = fly(turbulence="light")[0][0].channels
    b = fly(turbulence="light")[0][0].channels
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not np.array_equal(a["q"], base["q"]) and not np.array_equal(a["pda"], base["pda"])


# ----------------------------------------------------------------- noise and determinism
def test_determinism_and_noise_level(base):
    again = fly()[0][0].channels
    assert all(np.array_equal(again[k], base[k]) for k in base)
    other = fly(seed=7)[0][0].channels
    assert not np.array_equal(other["pda"], base["pda"])
    quiet = replace(SensorEffects(), noise=False, quantization=False)
    clean = fly(quiet)[0][0].channels
    assert np.array_equal(clean["pda"], fly(quiet, seed=7)[0][0].channels["pda"])
    noisy = fly(replace(quiet, noise=True))[0][0].channels
    for ch, sigma in (("pda", 3.0), ("ax", 0.015), ("q", 5e-4), ("theta", 5e-4)):
        assert np.std(noisy[ch] - clean[ch]) == pytest.approx(sigma, rel=0.1)
    assert np.allclose(base["pda"] / 0.25, np.round(base["pda"] / 0.25))   # quantized


def test_accelerometer_bias_and_lever_arm(base):
    eff = replace(IDEAL_CG, bias_accel=(0.03, -0.02, 0.04))
    c0 = fly(IDEAL_CG)[0][0].channels
    c1 = fly(eff)[0][0].channels
    for ch, b in zip(("ax", "ay", "az"), (0.03, -0.02, 0.04), strict=True):
        assert np.allclose(c1[ch] - c0[ch], b, atol=1e-12)
    assert np.mean(c0["az"][:50]) == pytest.approx(-9.81 * np.cos(c0["theta"][0]), abs=0.01)


# ----------------------------------------------------------------- maneuvers and campaign
def test_default_campaign_composition():
    specs = default_campaign(SimulationConfig())
    kinds = [s.kind for s in specs]
    assert [kinds.count(k) for k in ("dynamic", "sideslip", "accel", "windbox", "flyby")] == [
        32, 6, 2, 2, 16]
    cfg = SimulationConfig()
    dyn = [s for s in specs if s.kind == "dynamic"]
    machs = [flight_condition(s, cfg.atmosphere, 83.0)[2] for s in dyn]
    assert min(machs) == pytest.approx(0.25, abs=0.01) and max(machs) == pytest.approx(0.6,
                                                                                       abs=0.01)
    assert {s.pressure_altitude_ft for s in dyn} == {9000.0, 16000.0, 24000.0}
    assert {s.flaps_deg for s in dyn} == {14.0, -6.0} and len(DYNAMIC_TABLE) == 32
    assert all(140 <= s.kias <= 260 for s in dyn)
    boxes = [s for s in specs if s.kind == "windbox"]
    assert [b.pressure_altitude_ft for b in boxes] == [8000.0, 16000.0]
    assert all(650 <= b.duration <= 750 for b in boxes)
    flybys = [(s.flaps_deg, s.kias) for s in specs if s.kind == "flyby"]
    assert flybys == [(float(f), float(k)) for f, k in FLYBY_TABLE] and len(flybys) == 16
    t = [s.start_time for s in specs]
    assert all(b > a for a, b in zip(t, t[1:], strict=False))


def test_steady_sideslip_reaches_its_target():
    cfg = SimulationConfig(small=True, effects=IDEAL_CG)
    spec = [s for s in default_campaign(cfg) if s.kind == "sideslip"][0]
    (m, truth_at), = simulate_maneuvers([spec], cfg)
    beta = np.degrees(truth_at(np.arange(0, spec.duration, 0.5)).beta)
    assert beta.max() == pytest.approx(spec.params["beta_deg"], abs=0.3)
    assert beta.min() == pytest.approx(-spec.params["beta_deg"], abs=0.3)


def test_pilot_inputs():
    ts, vs = pi.multistep_3211(1.0, 0.5, 2.0, ramp=0.1)
    t = np.arange(0, 6, 0.001)
    y = np.interp(t, ts, vs)
    assert np.trapezoid(y, t) == pytest.approx(2.0 * (1.5 - 1.0 + 0.5 - 0.5), abs=0.01)
    assert y.max() == 2.0 and y.min() == -2.0 and y[-1] == 0.0
    ts, vs = pi.doublet(0.0, 1.0, 1.0)
    assert np.trapezoid(np.interp(t, ts, vs), t) == pytest.approx(0.0, abs=1e-9)
    prog, duration = pi.windbox_program(120.0, 0.0)
    assert 650 <= duration <= 750
    sched = pi.schedule_array([prog], np.array([0.0, duration]), np.array([[120.0, 1.0, 0.0,
                                                                            0.0]]))
    assert sched[0, -1, pi.SCHEDULE.index("psi_ref")] == pytest.approx(2 * np.pi)
    with pytest.raises(ValueError, match="equal length"):
        pi.step_sequence(0.0, [1.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="ramp must be positive"):
        pi.step_sequence(0.0, [0.1], [1.0], ramp=0.2)
    with pytest.raises(ValueError, match="strictly increasing"):
        pi.hold_ramps([(1.0, 0.0), (1.0, 1.0)])
    with pytest.raises(ValueError, match="unknown schedule channel"):
        pi.Program({"flap": ((0.0,), (1.0,))})
    with pytest.raises(ValueError, match="unknown gain"):
        pi.Program({}, {"k_zz": 1.0})
    with pytest.raises(ValueError, match="leg_s must be"):
        pi.windbox_program(100.0, 0.0, leg_s=5.0)


def test_pilot_law_on_arrays_and_floats_and_its_limits():
    """The pilot model is one frozen controller: on numpy columns (a batch) it gives what it
    gives row by row on Python floats, and it keeps the surfaces and the thrust in range."""
    from dataclasses import FrozenInstanceError

    from flowangles.simulation.aircraft import SCALAR_MATH

    rng = np.random.default_rng(8)
    n = 50
    x = rng.normal(0.0, 0.3, (n, 12))
    x[:, 11] = rng.uniform(1000.0, 5000.0, n)
    x[:, 9:11] = rng.normal(0.0, 500.0, (n, 2))
    sched = rng.normal(0.0, 0.2, (n, len(pi.SCHEDULE)))
    sched[:, pi.SCHEDULE.index("thrust")] = rng.uniform(-2e4, 6e4, n)
    gains = rng.uniform(0.0, 3.0, (n, len(pi.GAINS)))
    base = rng.normal(0.0, 0.1, (n, len(pi.BASE)))
    vtas, beta, hdot = rng.uniform(90, 200, n), rng.normal(0, 0.05, n), rng.normal(0, 5, n)
    law = pi.PilotLaw(tuple(sched.T), tuple(gains.T), tuple(base.T), 4e4)
    cols = np.column_stack(law(np, tuple(x.T), vtas, beta, hdot))
    for i in range(n):
        row = pi.PilotLaw(sched[i].tolist(), gains[i].tolist(), base[i].tolist(), 4e4)(
            SCALAR_MATH, x[i].tolist(), float(vtas[i]), float(beta[i]), float(hdot[i]))
        np.testing.assert_allclose(row, cols[i], rtol=1e-13, atol=1e-13)
    assert np.all(np.abs(cols[:, :3]) <= pi.SURFACE_MAX) and np.any(
        np.abs(cols[:, :3]) == pi.SURFACE_MAX)                    # the limit is reached
    assert np.all((cols[:, 3] >= 0.0) & (cols[:, 3] <= 4e4))
    assert {0.0, 4e4} <= set(cols[:, 3])
    with pytest.raises(FrozenInstanceError):
        law.thrust_max = 1.0


def test_dryden_turbulence_intensity():
    rng = np.random.default_rng(3)
    g = dryden_gusts(rng, 200_000, 0.05, 120.0, 3000.0, 1.5)
    assert np.std(g, axis=0) == pytest.approx([1.5, 1.5, 1.5], rel=0.1)
    # longitudinal scale 533 m: correlation time L/V = 4.4 s
    lag = int(4.4 / 0.05)
    rho = np.corrcoef(g[:-lag, 0], g[lag:, 0])[0, 1]
    assert rho == pytest.approx(np.exp(-1.0), abs=0.1)
    assert np.all(dryden_gusts(rng, 10, 0.1, 100.0, 100.0, 0.0) == 0)
    assert turbulence_sigma("Moderate") == 3.0 and turbulence_sigma("2.5") == 2.5
    with pytest.raises(ValueError, match="turbulence level must be one of"):
        turbulence_sigma("stormy")
    with pytest.raises(ValueError, match="within 0-20 m/s"):
        turbulence_sigma(-1.0)
    with pytest.raises(ValueError, match="dryden_gusts needs"):
        dryden_gusts(rng, 0, 0.1, 100.0, 100.0, 1.0)


def test_configuration_errors():
    with pytest.raises(ValueError, match="kind must be one of"):
        ManeuverSpec("x", "loop", 9000.0, 200.0)
    with pytest.raises(ValueError, match="duration must be"):
        ManeuverSpec("x", "dynamic", 9000.0, 200.0, duration=1.0)
    with pytest.raises(ValueError, match="kias must be"):
        ManeuverSpec("x", "dynamic", 9000.0, 50.0)
    with pytest.raises(ValueError, match="seed must be an integer"):
        SimulationConfig(seed=-1)
    with pytest.raises(ValueError, match="rate_hz must be"):
        SimulationConfig(rate_hz=0.0)
    with pytest.raises(ValueError, match="turbulence level"):
        SimulationConfig(turbulence="gusty")
    with pytest.raises(ValueError, match="qnh must be within"):
        SimulationConfig(qnh_hpa=10.0)
    with pytest.raises(ValueError, match="names must be unique"):
        simulate_maneuvers([DYN, DYN], SimulationConfig())
    with pytest.raises(ValueError, match="vanes must be one of"):
        SensorEffects(vanes="both")
    with pytest.raises(ValueError, match="noise_pda must be >= 0"):
        SensorEffects(noise_pda=-1.0)
    with pytest.raises(ValueError, match="imu_position needs 3 values"):
        SensorEffects(imu_position=(1.0, 2.0))
    with pytest.raises(ValueError, match="same non-zero length"):
        SensorEffects(k_alpha_per_deg=(0.08,))
    with pytest.raises(ValueError, match="must increase"):
        SensorEffects(k_alpha_mach=(0.0, 0.6, 0.5))
    with pytest.raises(ValueError, match="gps_rate must be positive"):
        SensorEffects(gps_rate=0.0)
    with pytest.raises(ValueError, match="cannot trim"):
        simulate_maneuvers([ManeuverSpec("slow", "dynamic", 30000.0, 95.0)], SimulationConfig())


# ----------------------------------------------------------------- files and command line
@pytest.fixture(scope="module")
def written(tmp_path_factory):
    out = tmp_path_factory.mktemp("sim") / "out"
    proc = subprocess.run([sys.executable, "-m", "flowangles", "simulate", "--out", str(out),
                           "--small", "--quiet"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert "simulated 2 dynamic" in proc.stdout
    return out


def test_written_folder_reads_back(written):
    from flowangles.campaign import read_campaign
    from flyby.io.site import read_photos, read_site
    from flyby.static.static_io import read_flight_log
    camp = read_campaign(written / "campaign")
    assert camp.probe.k_alpha_per_deg == 0.079
    assert np.allclose(camp.aircraft.probe_position_m, [8.6, 0.0, 0.5])
    assert camp.atmosphere.qnh_hpa == 1012.0
    kinds = [m.kind for m in camp.maneuvers]
    assert kinds == ["dynamic", "dynamic", "sideslip", "accel", "windbox", "flyby"]
    truth = json.loads((written / "truth.json").read_text())
    for m in camp.maneuvers:
        if m.kind == "flyby":
            continue
        fd = camp.load(m)
        assert fd.has("t", "ax", "ay", "az", "p", "q", "r", "phi", "theta", "psi", "vtas",
                      "ptot", "pst", "pst_nb", "pdyn", "pda", "pdb", "mach", "oat", "h")
        assert fd.rate == pytest.approx(20.0 if m.kind == "windbox" else 50.0)
        assert fd.has("gps_n", "gps_vd") == (m.kind == "windbox")
    log = read_flight_log(written / "campaign" / "flyby_log.csv")
    assert log.has("h_rad", "pst", "pst_nb", "ptot", "oat") and "flaps" in log.extra
    site = read_site(written / "flyby")
    assert site.runway_elevation_m == 83.0 and len(site.cameras) == 2 and len(site.lights) >= 20
    photos = read_photos(written / "flyby", site)
    assert [p.file for p in photos] == [p["file"] for p in truth["flyby"]["photos"]]
    for p, tp in zip(photos, truth["flyby"]["photos"], strict=True):
        assert log.t[0] <= p.time <= log.t[-1]
        assert 40.0 < tp["reference_height_m"] < 50.0              # about 150 ft
        assert abs(tp["reference_position_m"][0]) < 25.0            # abeam the tower
    assert truth["parameters"]["tau_alpha"] == 0.13 and truth["parameters"]["bias_pdb"] == 200.0
    assert len(truth["maneuvers"]) == 11  # 2 dynamic, sideslip, accel, wind box, 6 flybys


def test_command_line_errors(tmp_path, capsys):
    from flowangles.cli import main
    from flowangles.commands.simulate import parse_effect
    assert main(["simulate", "--out", str(tmp_path), "--effect", "bogus=1"]) == 2
    assert "unknown effect 'bogus'" in capsys.readouterr().err
    assert main(["simulate", "--out", str(tmp_path), "--delay-alpha", "-1"]) == 2
    assert "--delay-alpha must be within 0-2 s" in capsys.readouterr().err
    assert main(["simulate", "--out", str(tmp_path), "--turbulence", "gusty"]) == 2
    assert main(["simulate", "--out", str(tmp_path), "--maneuvers", "-3"]) == 2
    eff = SensorEffects()
    assert parse_effect("bias_pda=150", eff).bias_pda == 150.0
    assert parse_effect("imu_position=1,0,0", eff).imu_position == (1.0, 0.0, 0.0)
    assert parse_effect("noise=off", eff).noise is False
    with pytest.raises(ValueError, match="must be NAME=VALUE"):
        parse_effect("bias_pda", eff)
    with pytest.raises(ValueError, match="expected a number"):
        parse_effect("bias_pda=lots", eff)
    with pytest.raises(ValueError, match="expected true/false"):
        parse_effect("noise=maybe", eff)
    with pytest.raises(ValueError, match="needs 3 values"):
        parse_effect("bias_accel=1,2", eff)


def test_number_of_dynamic_maneuvers():
    specs = default_campaign(SimulationConfig(small=True, n_dynamic=3))
    assert [s.kind for s in specs].count("dynamic") == 3
    many = [s for s in default_campaign(SimulationConfig(n_dynamic=40)) if s.kind == "dynamic"]
    assert len(many) == 40 and len({s.name for s in many}) == 40
    assert not [s for s in default_campaign(SimulationConfig(n_dynamic=0)) if s.kind == "dynamic"]
    with pytest.raises(ValueError, match="n_dynamic must be an integer"):
        SimulationConfig(n_dynamic=-1)


def test_radio_altimeter_and_photo_truth():
    from flowangles.simulation.simulator import NOSE_TIP, REFERENCE_STATION, build_campaign
    cfg = SimulationConfig(small=True, effects=IDEAL_CG)
    spec = [s for s in default_campaign(cfg) if s.kind == "flyby"][0]
    camp = build_campaign(cfg, specs=[spec])
    (m,) = camp.maneuvers
    c = m.channels
    assert set(camp.flyby_log) == set(c) and np.array_equal(camp.flyby_log["t"], c["t"])
    ra = np.array(cfg.effects.radalt_position)
    (_, truth_at), = simulate_maneuvers([spec], cfg)
    s = truth_at(c["t"] - c["t"][0])
    down = np.einsum("nji,j->ni", dcm_body_from_ned(s.x[:, 6], s.x[:, 7], s.x[:, 8]), ra)[:, 2]
    assert np.allclose(c["h_rad"], s.x[:, 11] - 83.0 - down, atol=1e-9)
    assert 40.0 < np.mean(c["h_rad"]) < 50.0
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    for p in camp.photos:
        assert np.allclose(p.reference_position_m, p.cg_position_m + p.rotation @ ref_body)
        assert np.allclose(p.rotation @ p.rotation.T, np.eye(3), atol=1e-12)
        assert p.reference_height_m == p.reference_position_m[2]
        assert abs(p.reference_position_m[0]) < 0.3 * 62.0      # shutter within 0.25 s
        assert abs(p.heading_runway) < 0.02                       # along the centreline
    assert [p.camera for p in camp.photos] == ["east", "west"]


# ----------------------------------------------------------------- figures of the notebook
def test_simulation_plots_draw_the_recorded_channels(base):
    """Each panel shows the channel it names, in the window, in engineering units; the
    indicated angles are pd / (K pdyn) in degrees (Eq. 3)."""
    from matplotlib.figure import Figure

    import flowangles.simulation.plots as sp
    from flyby.physics.atmosphere import G0
    t = base["t"] - base["t"][0]
    keep = (t >= 1.0) & (t <= 9.0)
    lines = sp.plot_elevator_multistep(base, 0.079, window=(1.0, 9.0), fig=Figure())
    assert [ln.axes.get_ylabel() for ln in lines] == [
        "elevator [deg]", "indicated alpha [deg]", "q [deg/s]", "theta [deg]", "n_z [g]"]
    assert all(np.array_equal(ln.get_xdata(), t[keep]) for ln in lines)
    assert np.allclose(lines[0].get_ydata(), np.degrees(base["de"][keep]), rtol=1e-12)
    assert np.allclose(lines[1].get_ydata(), base["pda"][keep] / (0.079 * base["pdyn"][keep]),
                       rtol=1e-12)
    assert np.allclose(lines[4].get_ydata(), -base["az"][keep] / G0, rtol=1e-12)
    assert abs(np.mean(lines[4].get_ydata()[:20]) - 1.0) < 0.02          # level flight: 1 g
    lat = sp.plot_rudder_doublet(base, 0.08, fig=Figure())
    assert [ln.get_label() for ln in lat] == ["dr", "da", "pdb / (K pdyn)", "r", "p", "phi",
                                              "a_y"]
    assert np.allclose(lat[2].get_ydata(), base["pdb"] / (0.08 * base["pdyn"]), rtol=1e-12)
    no_surfaces = {k: v for k, v in base.items() if k not in ("de", "da", "dr")}
    assert len(sp.plot_elevator_multistep(no_surfaces, 0.079, fig=Figure())) == 4
    pres = sp.plot_difference_pressures(base, fig=Figure())
    assert np.allclose(pres[3].get_ydata(), base["pda"] / base["pdyn"], rtol=1e-12)
    ssl = sp.plot_steady_sideslip(base, 0.08, window=(2.0, 10.0), fig=Figure())
    heading = [ln for ln in ssl if ln.get_label() == "psi - psi_0"][0].get_ydata()
    assert np.allclose(heading, np.degrees(base["psi"][(t >= 2) & (t <= 10)] - base["psi"][0]))
    # GPS held between fixes: one point per fix
    tt = np.arange(20) / 10.0
    gps = {"t": tt, "gps_time": np.floor(tt * 5 + 1e-9) / 5, "gps_n": 1000.0 * tt,
           "gps_e": -500.0 * tt}
    track, start, end = sp.plot_ground_track(gps, ax=Figure().subplots())
    assert np.allclose(track.get_ydata(), tt[::2]) and np.allclose(track.get_xdata(), -tt[::2] / 2)
    assert start.get_ydata()[0] == 0.0 and end.get_ydata()[0] == pytest.approx(1.8)


def test_simulation_plots_validation(base):
    from matplotlib.figure import Figure

    import flowangles.simulation.plots as sp
    from flyby.io.flightdata import FlightData
    with pytest.raises(ValueError, match=r"window must be \(t_start, t_end\)"):
        sp.plot_difference_pressures(base, window=(1.0,), fig=Figure())
    with pytest.raises(ValueError, match="t_start < t_end and hold at least two samples"):
        sp.plot_difference_pressures(base, window=(5.0, 1.0), fig=Figure())
    with pytest.raises(ValueError, match="t_start < t_end and hold at least two samples"):
        sp.plot_difference_pressures(base, window=(100.0, 200.0), fig=Figure())
    with pytest.raises(ValueError, match="plot_ground_track needs the channels gps_n, gps_e"):
        sp.plot_ground_track(base, ax=Figure().subplots())
    fd = FlightData.from_channels({k: v for k, v in base.items() if k != "pda"})
    with pytest.raises(ValueError, match="channel 'pda' is missing.*plot_elevator_multistep"):
        sp.plot_elevator_multistep(fd, 0.079, fig=Figure())
    with pytest.raises(ValueError, match="k_alpha must be positive"):
        sp.plot_elevator_multistep(base, 0.0, fig=Figure())
    with pytest.raises(ValueError, match="panels must hold at least one"):
        sp.plot_panels(np.arange(3.0), [], fig=Figure())
    with pytest.raises(ValueError, match="curve 'y' has shape"):
        sp.plot_panels(np.arange(3.0), [("y [-]", [("y", np.zeros(4))])], fig=Figure())


def test_side_mounted_vane_cross_coupling_and_lag():
    """A vane on the side of the fuselage (issue 19): its reading is f alpha + c beta + bias
    of the local angles at its position; with a lag of 0.15 s it is the continuous first-order
    lag of that reading (within the interpolation error of the calibration model's exact
    recursion at 10 Hz, and not the half-sample lead of a zero-order hold)."""
    from flowangles.model.probe import vane_lag

    side = (4.5, -1.4, 0.3)
    eff = replace(IDEAL_CG, vanes="replace", probe_position=side, vane_f_alpha=1.06,
                  vane_bias_alpha=0.008, vane_c_alpha_beta=0.22)
    (m, truth_at), = fly(eff, rate_hz=10.0)
    c = m.channels
    t = c["t"] - c["t"][0]
    s = truth_at(t)
    v = s.v_air + np.cross(s.x[:, 3:6], np.array(side))
    alpha, beta = np.arctan2(v[:, 2], v[:, 0]), np.arcsin(v[:, 1] / np.linalg.norm(v, axis=1))
    reading = 1.06 * alpha + 0.22 * beta + 0.008
    assert np.allclose(c["alpha"], reading, rtol=0, atol=1e-12)
    assert np.ptp(np.degrees(beta)) > 3.0
    lagged = fly(replace(eff, lag_vane_alpha=0.15), rate_hz=10.0)[0][0].channels["alpha"]
    model = vane_lag(reading, 0.15, 0.1)[0]
    err = np.max(np.abs(lagged - model))
    assert err < 0.05 * np.max(np.abs(lagged - reading)), err      # 0.0004 of 0.017 rad
    a = np.exp(-0.1 / 0.15)
    zoh = np.empty_like(reading)
    zoh[0] = reading[0]
    for i in range(1, zoh.size):
        zoh[i] = a * zoh[i - 1] + (1 - a) * reading[i]
    assert np.max(np.abs(lagged - zoh)) > 5 * err
    # the lag's response: a lag of T on a slow signal delays it by about T
    k = int(np.argmax(np.correlate(np.diff(lagged), np.diff(reading), "full"))) - (t.size - 2)
    assert k in (1, 2)
    assert "beta" in c and np.array_equal(
        fly(replace(eff, lag_vane_alpha=0.15), rate_hz=10.0)[0][0].channels["beta"], c["beta"])

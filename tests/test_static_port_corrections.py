"""The basic static system's h and vtas made those of the c.g. (issue 14, sixth session).

:func:`flowangles.model.maneuver_channels.correct_static` on a constructed flight (a test day
off standard, ports ahead of and below the c.g., a position error; every channel made by the
physics the air data computer uses) recovers the c.g.'s geometric height changes and its true
airspeed; and a simulated low-noise campaign's K_alpha comes out closer to the truth with the
corrections than without.
"""

from __future__ import annotations

import numpy as np
import pytest

from flowangles.model.maneuver_channels import correct_static
from flyby.physics.airdata import (
    impact_pressure_from_mach,
    mach_from_impact_pressure,
    mach_from_tas,
    tas_from_mach,
)
from flyby.physics.atmosphere import G0, LAPSE, R_AIR, height_to_pressure, pressure_altitude

QNH, T0_DAY = 101200.0, 291.15          # 1012 hPa, 18 degC: 3 K warmer than standard
DP_BASIC = (1.0, 0.02, 2.0e-4)          # [Pa] against CAS [m/s]
PORT = (3.0, 0.4, 0.6)                  # ports ahead of, right of and below the c.g. [m]


def _flight(n: int = 2001):
    """A 40 s pull-up and roll: true c.g. height, airspeed and attitude, and what the air data
    computer records from the ports (pst with the hydrostatic offset and the position error;
    h its pressure altitude; mach from the true impact pressure and pst; vtas from mach and
    the outside air temperature)."""
    from flyby.physics.airdata import cas_from_impact_pressure

    t = np.linspace(0.0, 40.0, n)
    h = 1500.0 + 35.0 * np.sin(2 * np.pi * t / 40.0) + 0.3 * t
    theta = 0.05 + 0.12 * np.sin(2 * np.pi * t / 20.0)
    phi = 0.4 * np.sin(2 * np.pi * t / 13.0)
    vtas = 110.0 + 8.0 * np.cos(2 * np.pi * t / 25.0)
    temp = T0_DAY + LAPSE * h
    p_cg = height_to_pressure(h, QNH, T0_DAY)
    qc = impact_pressure_from_mach(mach_from_tas(vtas, temp), p_cg)
    down = (-np.sin(theta) * PORT[0] + np.sin(phi) * np.cos(theta) * PORT[1]
            + np.cos(phi) * np.cos(theta) * PORT[2])
    v = cas_from_impact_pressure(qc)
    pst = (p_cg + p_cg / (R_AIR * temp) * G0 * down
           + DP_BASIC[0] + DP_BASIC[1] * v + DP_BASIC[2] * v * v)
    mach = mach_from_impact_pressure(qc, pst)
    ch = {"t": t, "phi": phi, "theta": theta, "pst": pst, "h": pressure_altitude(pst),
          "mach": mach, "vtas": tas_from_mach(mach, temp), "oat": temp}
    return ch, h, vtas


def test_corrections_recover_the_cg_height_and_airspeed_exactly():
    ch, h_true, v_true = _flight()
    dh_true = h_true - h_true[0]
    out = correct_static("c1", ch, DP_BASIC, PORT, geometric_height=True)
    dh = out["h"] - out["h"][0]
    assert np.max(np.abs(dh - dh_true)) < 2e-4                  # m, of 75 m flown
    assert np.max(np.abs(out["vtas"] - v_true)) < 1e-6          # m/s
    # as recorded, and with each correction left out, the error is of the size issue 14 found
    raw = ch["h"] - ch["h"][0]
    assert np.max(np.abs(raw - dh_true)) > 0.3
    part = correct_static("c1", ch, DP_BASIC, PORT)             # pressure altitude only
    assert 0.2 < np.max(np.abs(part["h"] - part["h"][0] - dh_true)) < 0.5
    assert np.max(np.abs(correct_static("c1", ch, None, PORT)["vtas"] - v_true)) > 1e-3
    # without mach the airspeed's Mach comes from vtas and oat: the same answer
    no_mach = {k: v for k, v in ch.items() if k != "mach"}
    out2 = correct_static("c1", no_mach, DP_BASIC, PORT, geometric_height=True)
    assert np.max(np.abs(out2["vtas"] - v_true)) < 1e-6 and "mach" not in out2


def test_corrections_only_where_their_data_are_given():
    ch, _, _ = _flight(201)
    assert correct_static("c1", ch) is ch
    with pytest.raises(ValueError, match="'oat'.*geometric_height"):
        correct_static("c1", {k: v for k, v in ch.items() if k != "oat"}, None, None, True)
    with pytest.raises(ValueError, match="static_port_position_m"):
        correct_static("c1", ch, None, (3.0, 0.0))
    with pytest.raises(ValueError, match="pst_position_error"):
        correct_static("c1", ch, (1.0, np.nan, 0.0))
    with pytest.raises(ValueError, match="'theta'"):
        correct_static("c1", {k: v for k, v in ch.items() if k != "theta"}, None, PORT)
    # the user's own datum of h (here QNH-referenced) is kept: only the correction is added
    qnh_h = {**ch, "h": ch["h"] + 95.0}
    a, b = correct_static("c1", qnh_h, DP_BASIC, PORT), correct_static("c1", ch, DP_BASIC, PORT)
    assert np.allclose(a["h"] - b["h"], 95.0)


def _low_noise_errors(seeds, noise: float = 0.1) -> dict[str, np.ndarray]:
    """K_alpha and bias_pda errors of the small simulated campaign at `noise` times the
    sensor noise, without and with the basic static system's corrections."""
    import dataclasses

    import flowangles.simulation.simulator as sim
    from flowangles.calibration.calibrator import CalibrationConfig, calibrate
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects(k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    eff = dataclasses.replace(eff, **{f: getattr(eff, f) * noise for f in (
        "noise_pda", "noise_pdb", "noise_pdyn", "noise_ptot", "noise_pst_nb", "noise_accel",
        "noise_gyro", "noise_attitude", "noise_qc_adc", "noise_pst")})
    err: dict[str, list] = {}
    for seed in seeds:
        cfg = sim.SimulationConfig(seed=seed, effects=eff, small=True)
        specs = [x for x in sim.default_campaign(cfg) if x.kind in ("dynamic", "sideslip")]
        man = {m.spec.name: m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)}
        base = CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                                 imu_position_m=tuple(eff.declared("imu")),
                                 pst_nb_position_error=eff.dp_noseboom)
        for key, cc in (("raw", base), ("corrected", dataclasses.replace(
                base, pst_position_error=eff.dp_basic, geometric_height=True,
                static_port_position_m=eff.static_port_position))):
            res = calibrate(man, cc)
            err.setdefault(key, []).append((res.value("K_alpha") - 0.0819,
                                            res.value("bias_pda") - eff.bias_pda))
    return {k: np.asarray(v) for k, v in err.items()}


def test_low_noise_campaign_k_alpha_closer_to_truth_with_the_corrections():
    """0.1x noise, seeds 10-13 (about 3 s CPU): the model error of h (pitch-following port
    height, pressure against geometric height) had K_alpha and bias_pda err by 4.5e-5 and
    0.5 Pa RMS; with the corrections 9e-6 and 0.07 Pa (what the noise leaves)."""
    e = _low_noise_errors(range(10, 14))
    rms = {k: np.sqrt(np.mean(v ** 2, axis=0)) for k, v in e.items()}
    assert rms["corrected"][0] < 0.4 * rms["raw"][0], rms          # K_alpha [1/deg]
    assert rms["corrected"][1] < 0.4 * rms["raw"][1], rms          # bias_pda [Pa]
    assert rms["corrected"][0] < 2e-5 and rms["corrected"][1] < 0.2, rms


def test_campaign_key_and_basic_position_error_reach_the_config(tmp_path):
    """``[aircraft] static_port_position_m`` and position_error.json's ``basic`` fit are read
    into the CalibrationConfig; geometric height only where every maneuver records oat."""
    import json

    from flowangles.calibration.io import (
        calibration_config,
        read_basic_position_error,
        read_position_error,
    )
    from flowangles.campaign import read_campaign

    (tmp_path / "campaign.toml").write_text(
        '[aircraft]\nprobe_position_m = [8.6, 0.0, 0.5]\n'
        'static_port_position_m = [3.0, 0.0, 0.6]\n'
        '[[maneuver]]\nfile = "m.csv"\nkind = "dynamic"\n')
    (tmp_path / "m.csv").write_text("t,ax\n0,0\n")
    camp = read_campaign(tmp_path)
    assert np.allclose(camp.aircraft.static_port_position_m, (3.0, 0.0, 0.6))
    man = {"m": {"t": np.zeros(3), "pda": np.zeros(3), "pdb": np.zeros(3), "oat": np.ones(3)}}
    pe = tmp_path / "position_error.json"
    fit = {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa"}
    pe.write_text(json.dumps({"noseboom": {**fit, "coefficients": [2.0, 0.0, 1e-4]},
                              "basic": {**fit, "coefficients": [1.0, 0.0]}}))
    cfg = calibration_config(camp, man, position_error=read_position_error(pe),
                             basic_position_error=read_basic_position_error(pe))
    assert cfg.static_port_position_m == (3.0, 0.0, 0.6) and cfg.geometric_height
    assert cfg.pst_position_error == (1.0, 0.0, 0.0)
    assert cfg.pst_nb_position_error == (2.0, 0.0, 1e-4)
    man["m"].pop("oat")
    assert not calibration_config(camp, man).geometric_height
    pe.write_text(json.dumps({"noseboom": {**fit, "coefficients": [2.0]}}))
    assert read_basic_position_error(pe) is None
    pe.write_text(json.dumps({"noseboom": {**fit, "coefficients": [2.0]},
                              "basic": {**fit, "unit": "hPa", "coefficients": [2.0]}}))
    with pytest.raises(ValueError, match="basic.unit"):
        read_basic_position_error(pe)

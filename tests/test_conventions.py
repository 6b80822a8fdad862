"""Conventions other software uses (FVSysID's g = 9.80 and beta = atan2(v, u)), initial
conditions held, the delay margin: from campaign.toml to the estimator."""

import dataclasses

import numpy as np
import pytest

from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.campaign import read_campaign, write_campaign
from flowangles.model.kinematic_equations import Conventions, flow_angles
from flowangles.simulation.synthetic_fpr import synthetic_campaign
from tests.test_campaign import TOML, make_campaign


@pytest.mark.parametrize("sideslip", ["asin", "atan2"])
def test_flow_angle_jacobian_matches_finite_differences(sideslip):
    v = np.array([[120.0, 9.0, 7.0], [80.0, -15.0, -4.0]])
    _, _, _, jac = flow_angles(v, sideslip)
    for k in range(3):
        dv = np.zeros(3)
        dv[k] = 1e-5
        num = (np.stack(flow_angles(v + dv, sideslip)[:3], -1)
               - np.stack(flow_angles(v - dv, sideslip)[:3], -1)) / 2e-5
        np.testing.assert_allclose(jac[..., k], num, rtol=1e-6, atol=1e-10)
    beta = flow_angles(v, sideslip)[1]
    want = np.arctan2(v[:, 1], v[:, 0]) if sideslip == "atan2" else np.arcsin(
        v[:, 1] / np.linalg.norm(v, axis=1))
    np.testing.assert_allclose(beta, want, rtol=1e-14)


def test_conventions_validation():
    with pytest.raises(ValueError, match=r"gravity_m_s2 must be a gravity on earth"):
        Conventions(gravity_m_s2=32.17)
    with pytest.raises(ValueError, match=r"sideslip must be one of \('asin', 'atan2'\)"):
        Conventions(sideslip="atan")
    with pytest.raises(ValueError, match="sideslip must be one of"):
        flow_angles(np.ones((2, 3)), "acos")


def test_gravity_of_the_data_is_the_gravity_of_the_model():
    """Data whose gravity is 9.80 give bias_az off by the difference (0.0067 m/s^2) under
    standard gravity and the truth (within 3 std) under Conventions(9.80)."""
    man, tr = synthetic_campaign(np.random.default_rng(11), n_maneuvers=2, duration_s=20.0,
                                 noise={"pda": 3.0, "pdb": 3.0, "vtas": 0.1, "h": 0.5})
    # the synthetic specific forces were made with 9.80665: add the difference so that the
    # data are those of a world with g = 9.80 seen through the same kinematics
    for ch in man.values():
        g_b = np.stack([-np.sin(ch["theta"]), np.cos(ch["theta"]) * np.sin(ch["phi"]),
                        np.cos(ch["theta"]) * np.cos(ch["phi"])], 1)
        for i, c in enumerate(("ax", "ay", "az")):
            ch[c] = ch[c] + (9.80665 - 9.80) * g_b[:, i]
    cfg = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))
    std = calibrate(man, cfg)
    fvs = calibrate(man, dataclasses.replace(cfg, conventions=Conventions(9.80)))
    assert abs(fvs.value("bias_az") - tr["bias_az"]) < 3 * fvs.std("bias_az")
    assert abs(std.value("bias_az") - tr["bias_az"]) > 0.004


def test_hold_initial_holds_and_validates():
    man, _ = synthetic_campaign(np.random.default_rng(12), n_maneuvers=2, duration_s=10.0)
    name = next(iter(man))
    cfg = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5), estimate=("K_alpha", "K_beta"),
                            hold_initial={name: {"u0": 125.0, "theta0": None}})
    res = calibrate(man, cfg)
    assert res.value(f"u0[{name}]") == 125.0
    assert res.value(f"theta0[{name}]") == man[name]["theta"][0]
    assert not res.estimation.free[res.estimation.names.index(f"u0[{name}]")]
    with pytest.raises(ValueError, match=r"hold_initial: no maneuver 'nope'"):
        calibrate(man, dataclasses.replace(cfg, hold_initial={"nope": {"u0": 1.0}}))
    with pytest.raises(ValueError, match=r"unknown initial condition 'q0'"):
        calibrate(man, dataclasses.replace(cfg, hold_initial={name: {"q0": 1.0}}))


def test_campaign_model_keys_round_trip(tmp_path):
    text = TOML.replace("[model]\n", '[model]\ngravity_m_s2 = 9.80\nsideslip = "atan2"\n'
                        "delay_margin_s = 0.1\n").replace(
        'kind = "dynamic"\n', 'kind = "dynamic"\nhold_initial = { u0 = 129.4, phi0 = "first" }\n')
    c = read_campaign(make_campaign(tmp_path, text))
    assert c.conventions == Conventions(9.80, "atan2") and c.delay_margin_s == 0.1
    assert c.maneuvers[0].hold_initial == {"u0": 129.4, "phi0": None}
    write_campaign(tmp_path / "again.toml", c)
    again = read_campaign(tmp_path / "again.toml", check_files=False)
    assert again.conventions == c.conventions and again.delay_margin_s == 0.1
    assert again.maneuvers[0].hold_initial == c.maneuvers[0].hold_initial


@pytest.mark.parametrize("line, match", [
    ("gravity_m_s2 = 32.2", r"\[model\]: gravity_m_s2 must be a gravity in m/s\^2"),
    ('sideslip = "flank"', r"\[model\]: sideslip = 'flank' is not one of asin, atan2"),
    ("delay_margin_s = 0", r"\[model\]: delay_margin_s must be a time in s in \[0.02, 5\]"),
])
def test_campaign_model_key_errors(tmp_path, line, match):
    make_campaign(tmp_path, TOML.replace("[model]\n", f"[model]\n{line}\n"))
    with pytest.raises(ValueError, match=match):
        read_campaign(tmp_path)


def test_hold_initial_key_errors(tmp_path):
    bad = TOML.replace('kind = "dynamic"\n', 'kind = "dynamic"\nhold_initial = { u0 = "x" }\n')
    make_campaign(tmp_path, bad)
    with pytest.raises(ValueError, match=r"hold_initial: u0 must be a number .* or \"first\""):
        read_campaign(tmp_path)
    make_campaign(tmp_path, TOML.replace('kind = "dynamic"\n',
                                         'kind = "dynamic"\nhold_initial = { r0 = 1 }\n'))
    with pytest.raises(ValueError, match=r"hold_initial: unknown key 'r0'"):
        read_campaign(tmp_path)

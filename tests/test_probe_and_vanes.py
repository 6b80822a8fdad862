"""The five-hole probe and vanes recorded together, calibrated in one fit (issue 19).

The 6-DOF simulator records the probe's pda, pdb and two vanes at the probe's position, each
sensor with its own delay (the probe 0.13 s, the vanes 0.04 s and 0.07 s) and the vanes with
scale factors and biases; the calibration fits all four channels on one flight-path
reconstruction: the probe keeps the contract's tau_alpha, tau_beta, the vanes get
tau_vane_alpha, tau_vane_beta (one delay per sensor). Data from the simulator's sensor models,
not the FPR model; truth within 4 std.
"""

from dataclasses import replace

import numpy as np
import pytest

from flowangles.calibration.calibrator import CalibrationConfig, calibrate, default_model
from flowangles.calibration.checks import select_outputs
from flowangles.model.fpr_layout import delay_name
from flowangles.simulation.config import SimulationConfig
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import default_campaign, simulate_maneuvers

TRUTH = {"f_alpha": 1.04, "bias_alpha": 0.008, "f_beta": 0.97, "bias_beta": -0.004,
         "tau_vane_alpha": 0.04, "tau_vane_beta": 0.07}


def test_one_delay_per_sensor():
    both = ("pda", "pdb", "alpha", "beta", "vtas")
    assert [delay_name(c, both) for c in both] == ["tau_alpha", "tau_beta", "tau_vane_alpha",
                                                   "tau_vane_beta", "tau_vtas"]
    assert delay_name("alpha", ("alpha", "beta")) == "tau_alpha"      # vanes alone
    assert delay_name("alpha", ("pdb", "alpha")) == "tau_alpha"       # no pda: no clash
    vane, outs = select_outputs({"pda", "pdb", "alpha", "beta", "vtas", "t"}, None, False)
    assert not vane and {"pda", "pdb", "alpha", "beta"} <= set(outs)
    est = default_model(vane, outs)
    assert {"K_alpha", "tau_alpha", "f_alpha", "tau_vane_alpha", "tau_vane_beta"} <= set(est)
    assert "tau_vane_alpha" not in default_model(True, ("alpha", "beta", "vtas"))


@pytest.fixture(scope="module")
def joint():
    eff = replace(SensorEffects(), vanes="add", vane_f_alpha=TRUTH["f_alpha"],
                  vane_bias_alpha=TRUTH["bias_alpha"], vane_f_beta=TRUTH["f_beta"],
                  vane_bias_beta=TRUTH["bias_beta"], tau_vane=0.04, tau_vane_beta=0.03,
                  k_alpha_per_deg=(0.0819,), k_alpha_mach=(0.0,))
    sim = SimulationConfig(seed=23, effects=eff, small=True)
    specs = [s for s in default_campaign(sim) if s.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, sim)}
    assert all({"pda", "pdb", "alpha", "beta"} <= set(m) for m in man.values())
    config = CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                               imu_position_m=tuple(eff.declared("imu")),
                               pst_nb_position_error=eff.dp_noseboom)
    return calibrate(man, config), eff


def test_probe_and_vanes_are_calibrated_together(joint):
    res, eff = joint
    assert res.success, res.message
    assert {"pda", "pdb", "alpha", "beta"} <= set(res.outputs)
    truth = {**TRUTH, "K_alpha": 0.0819, "tau_alpha": eff.tau_alpha, "tau_beta": eff.tau_beta,
             "bias_pda": eff.bias_pda, "bias_pdb": eff.bias_pdb}
    z = {n: (res.value(n) - v) / res.std(n) for n, v in truth.items()}
    assert all(abs(v) < 4 for v in z.values()), z
    # each sensor its own delay, told apart to a few ms
    assert abs(res.value("tau_alpha") - res.value("tau_vane_alpha")) > 0.05
    assert res.std("tau_vane_alpha") < 0.01 and res.std("tau_vane_beta") < 0.01
    doc = res.to_estimates_json()
    assert doc["parameters"]["tau_vane_beta"]["unit"] == "s"
    assert np.isfinite(doc["parameters"]["f_beta"]["std"])


def test_vanes_at_a_place_of_their_own():
    """Vanes on the forward fuselage, the probe on the noseboom: with `vane_position_m` the
    vanes' angles come from the velocity at the vanes (V + omega x r_vane) and the truth is
    recovered; taken at the probe's position instead, the rate terms are wrong and the vanes'
    delays absorb them (lever arm and delay are confusable partners): 15-25 std off."""
    vane_at = (4.5, -1.3, 0.4)
    eff = replace(SensorEffects(), vanes="add", vane_position=vane_at,
                  vane_f_alpha=TRUTH["f_alpha"], vane_bias_alpha=TRUTH["bias_alpha"],
                  vane_f_beta=TRUTH["f_beta"], vane_bias_beta=TRUTH["bias_beta"],
                  tau_vane=0.04, tau_vane_beta=0.03, k_alpha_per_deg=(0.0819,),
                  k_alpha_mach=(0.0,))
    np.testing.assert_allclose(eff.declared("vane"), vane_at)
    sim = SimulationConfig(seed=29, effects=eff, small=True)
    specs = [s for s in default_campaign(sim) if s.kind in ("dynamic", "sideslip")]
    man = {m.spec.name: m.channels for m, _ in simulate_maneuvers(specs, sim)}
    base = CalibrationConfig(probe_position_m=tuple(eff.declared("probe")),
                             imu_position_m=tuple(eff.declared("imu")),
                             pst_nb_position_error=eff.dp_noseboom)
    res = calibrate(man, replace(base, vane_position_m=vane_at))
    assert res.success, res.message
    z = {n: (res.value(n) - v) / res.std(n) for n, v in TRUTH.items()}
    assert all(abs(v) < 4 for v in z.values()), z
    wrong = calibrate(man, base)
    for n in ("tau_vane_alpha", "tau_vane_beta"):
        assert abs(wrong.value(n) - TRUTH[n]) > 8 * wrong.std(n)
    j = [res.outputs.index(c) for c in ("alpha", "beta")]
    assert np.all(wrong.estimation.rms[j] > res.estimation.rms[j])
    with pytest.raises(ValueError, match="vane_position_m must be 3 finite numbers"):
        calibrate(man, replace(base, vane_position_m=(1.0, 2.0)))


def test_the_campaign_declares_where_the_vanes_are(tmp_path):
    from flowangles.campaign import read_campaign, write_campaign_toml

    def campaign(folder, **aircraft):
        folder.mkdir()
        (folder / "dyn_01.csv").write_text("t,ax\n0,0\n")
        return write_campaign_toml(folder, "c", {"probe_position_m": [8.6, 0.0, 0.5],
                                                 **aircraft}, None,
                                   [{"file": "dyn_01.csv", "kind": "dynamic"}])

    camp = read_campaign(campaign(tmp_path / "a", vane_position_m=[4.5, -1.3, 0.4]))
    np.testing.assert_allclose(camp.aircraft.vane_position_m, [4.5, -1.3, 0.4])
    assert read_campaign(campaign(tmp_path / "b")).aircraft.vane_position_m is None
    with pytest.raises(ValueError, match=r"\[aircraft\]: vane_position_m .* beyond"):
        read_campaign(campaign(tmp_path / "c", vane_position_m=[4500.0, 0.0, 0.0]))

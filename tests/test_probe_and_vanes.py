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

from flowangles.calibration import CalibrationConfig, calibrate, default_model
from flowangles.calibration_checks import select_outputs
from flowangles.fpr_layout import delay_name
from flowangles.sensors import SensorEffects
from flowangles.simulation_config import SimulationConfig
from flowangles.simulator import default_campaign, simulate_maneuvers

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

"""A pandas DataFrame per maneuver gives what the equivalent dict of arrays gives.

The estimators take per maneuver a mapping of channel name to 1-D array; a DataFrame (its
columns) is taken alike, converted once, and a column that is not numbers is refused with an
error naming the maneuver and the column (README, Python API).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from flowangles import (
    CalibrationConfig,
    DiagnosisConfig,
    calibrate,
    channels_from_table,
    diagnose,
)
from flowangles.simulation.synthetic_fpr import synthetic_campaign

PROBE = (8.6, 0.0, 0.5)


@pytest.fixture(scope="module")
def campaign():
    maneuvers, _ = synthetic_campaign(np.random.default_rng(11), n_maneuvers=2, duration_s=20.0)
    return maneuvers, {n: pd.DataFrame(m) for n, m in maneuvers.items()}


def test_calibrate_gives_the_same_estimates_from_dataframes(campaign):
    arrays, frames = campaign
    config = CalibrationConfig(probe_position_m=PROBE, imu_position_m=(0.0, 0.0, 0.0))
    a, b = calibrate(arrays, config), calibrate(frames, config)
    assert a.success and b.success
    assert a.estimation.names == b.estimation.names
    for name in a.estimation.names:
        assert b.value(name) == a.value(name), name
        assert b.std(name) == a.std(name), name
    assert b.to_estimates_json() == a.to_estimates_json()


def test_diagnose_gives_the_same_findings_from_dataframes():
    arrays, _ = synthetic_campaign(np.random.default_rng(12), n_maneuvers=2, duration_s=20.0,
                                   truth={"scale_az": 0.02, "tau_alpha": 0.0, "tau_beta": 0.0})
    frames = {n: pd.DataFrame(m) for n, m in arrays.items()}
    config = DiagnosisConfig(probe_position_m=PROBE, noise_draws=0)
    a, b = diagnose(arrays, config), diagnose(frames, config)
    found = [(f.effect, f.channel) for f in a.findings]
    assert found == [("scale_factor", "az")]                 # the concealed effect, and only it
    assert [(f.effect, f.channel, f.value, f.std) for f in b.findings] == [
        (f.effect, f.channel, f.value, f.std) for f in a.findings]
    assert b.final_cost == a.final_cost


def test_channels_from_table_reads_a_dataframe_as_its_dict(campaign):
    arrays, frames = campaign
    dyn = arrays["m0"]
    table = pd.DataFrame({("PITCH" if c == "theta" else c): (np.degrees(v) if c == "theta"
                                                               else v) for c, v in dyn.items()})
    got = channels_from_table(table, rename={"theta": "PITCH"}, units={"theta": "deg"})
    assert sorted(got) == sorted(dyn)
    np.testing.assert_allclose(got["theta"], dyn["theta"], rtol=1e-14)
    np.testing.assert_array_equal(got["pda"], dyn["pda"])


def test_a_column_that_is_not_numbers_is_named(campaign):
    _, frames = campaign
    bad = dict(frames)
    q = frames["m1"]["q"].astype(object)
    q.iloc[5] = "n/a"
    bad["m1"] = frames["m1"].assign(q=q)
    config = CalibrationConfig(probe_position_m=PROBE, imu_position_m=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match=r"maneuver 'm1': channel 'q' must be numbers.*n/a"):
        calibrate(bad, config)
    with pytest.raises(ValueError, match=r"maneuver 'm1': channel 'q' must be numbers"):
        diagnose(bad, DiagnosisConfig(probe_position_m=PROBE, noise_draws=0))
    arrays = {n: dict(f) for n, f in frames.items()}
    arrays["m0"]["t"] = ["start"] + list(arrays["m0"]["t"][1:])
    with pytest.raises(ValueError, match=r"maneuver 'm0': channel 't' must be numbers"):
        calibrate(arrays, config)


def test_calibrate_windbox_gives_the_same_estimates_from_a_dataframe():
    from flowangles import WindboxConfig, calibrate_windbox
    from flowangles.simulation.config import SimulationConfig
    from flowangles.simulation.simulator import default_campaign, simulate_maneuvers

    sim = SimulationConfig(seed=5, small=True)
    [spec] = [s for s in default_campaign(sim) if s.kind == "windbox"]
    [(box, _)] = simulate_maneuvers([spec], sim)
    config = WindboxConfig(gps_antenna_m=tuple(sim.effects.declared("gps")),
                           probe_position_m=tuple(sim.effects.declared("probe")))
    frame = pd.DataFrame(box.channels)
    a, b = calibrate_windbox([box.channels], config), calibrate_windbox([frame], config)
    assert a.success and b.success
    assert {n: (e.value, e.std) for n, e in b.parameters.items()} == {
        n: (e.value, e.std) for n, e in a.parameters.items()}
    bad = frame.assign(pdb=frame["pdb"].astype(object))
    bad.loc[7, "pdb"] = "--"
    with pytest.raises(ValueError, match=r"maneuver 'windbox_1': channel 'pdb' must be numbers"):
        calibrate_windbox([bad], config)
    with pytest.raises(ValueError, match="must be a non-empty sequence of wind boxes, got "
                                         "DataFrame"):
        calibrate_windbox(frame, config)

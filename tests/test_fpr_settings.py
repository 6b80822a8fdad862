"""FprModel's grouped settings (issue 16): the groups and the former flat signature build the
same model; a wrong argument is a TypeError naming it."""

import numpy as np
import pytest

from flowangles.model import DelaySettings, DynamicPressureInput, FprOptions, SensorInstallation
from flowangles.model.fpr_model import FprModel
from flowangles.model.fpr_settings import LocalTerms
from flowangles.simulation.synthetic_fpr import synthetic_campaign

OUTPUTS = ("pda", "pdb", "vtas", "phi", "theta", "psi", "h")
SHARED = ("K_alpha", "K_beta", "bias_pda", "tau_alpha", "tau_q", "bias_ax")


@pytest.fixture(scope="module")
def maneuvers():
    man, _ = synthetic_campaign(np.random.default_rng(3), n_maneuvers=2, duration_s=10.0)
    return list(man.items())


def _outputs(model):
    th = model.theta0 + 1e-3
    y, jac = model(th)
    return y, jac.full


def test_groups_keywords_and_positional_arguments_build_the_same_model(maneuvers):
    start = {"K_alpha": 0.08, "K_beta": 0.078}
    old = FprModel(maneuvers, OUTPUTS, SHARED, start, (8.6, 0.0, 0.5), (0.3, 0.0, 0.1), None,
                   False, "linear", 0.7, 0.5, local_biases=("bias_pdb",))
    kw = FprModel(maneuvers, OUTPUTS, SHARED, start, probe_position_m=(8.6, 0.0, 0.5),
                  imu_position_m=(0.3, 0.0, 0.1), delay_method="linear", delay_margin_s=0.7,
                  pdyn_smoothing_s=0.5, local_biases=("bias_pdb",))
    grouped = FprModel(
        maneuvers, OUTPUTS, SHARED, start, SensorInstallation((8.6, 0.0, 0.5), (0.3, 0.0, 0.1)),
        options=FprOptions(delays=DelaySettings("linear", 0.7),
                           dynamic_pressure=DynamicPressureInput(smoothing_s=0.5),
                           local=LocalTerms(local_biases=("bias_pdb",))))
    assert old.options == kw.options == grouped.options
    assert old.installation == kw.installation == grouped.installation
    assert old.names == grouped.names and "bias_pdb[" + old.maneuver_names[0] + "]" in old.names
    y0, j0 = _outputs(old)
    for m in (kw, grouped):
        y, j = _outputs(m)
        np.testing.assert_array_equal(y, y0)
        np.testing.assert_array_equal(j, j0)
    # and a different setting gives a different model (the routing is not ignored)
    other = FprModel(maneuvers, OUTPUTS, SHARED, start, (8.6, 0.0, 0.5), (0.3, 0.0, 0.1),
                     delay_margin_s=0.7, pdyn_smoothing_s=0.5, local_biases=("bias_pdb",))
    assert other.options.delays.method == "cubic"
    assert not np.array_equal(_outputs(other)[0], y0)


@pytest.mark.parametrize("kwargs, words", [
    ({"delay_metod": "linear"}, "delay_metod"),
    ({"delays": DelaySettings(), "delay_margin_s": 0.3}, "delays= and delay_margin_s="),
    ({"local": {"still_air": True}}, "local must be a LocalTerms"),
    ({"options": {"delays": None}}, "options must be an FprOptions"),
])
def test_a_wrong_argument_is_a_type_error_naming_it(maneuvers, kwargs, words):
    with pytest.raises(TypeError, match=words):
        FprModel(maneuvers, OUTPUTS, SHARED, {}, (8.6, 0.0, 0.5), **kwargs)


def test_the_probe_given_twice_or_not_at_all_is_an_error(maneuvers):
    with pytest.raises(TypeError, match="probe_position_m"):
        FprModel(maneuvers, OUTPUTS, SHARED, {})
    with pytest.raises(TypeError, match="multiple values for argument 'probe_position_m'"):
        FprModel(maneuvers, OUTPUTS, SHARED, {}, (8.6, 0, 0.5), probe_position_m=(8, 0, 0))
    with pytest.raises(TypeError, match="give one or the other"):
        FprModel(maneuvers, OUTPUTS, SHARED, {}, SensorInstallation((8.6, 0, 0.5)),
                 imu_position_m=(0, 0, 0))
    with pytest.raises(TypeError, match="multiple values for argument 'imu_position_m'"):
        FprModel(maneuvers, OUTPUTS, SHARED, {}, (8.6, 0, 0.5), (0, 0, 0),
                 imu_position_m=(0, 0, 0))

"""No "success" with garbage: the plausibility checks of a converged calibration on the 6-DOF
simulator's small campaign, clean and with the input mistakes of issue 15."""

import numpy as np
import pytest

from flowangles.calibration.calibrator import calibrate
from flowangles.calibration.fit_plausibility import (
    PHYSICAL_RANGES,
    colour_excess,
    fit_problems,
    fit_warnings,
)
from flowangles.calibration.io import calibration_config, load_maneuvers
from flowangles.campaign import read_campaign
from flowangles.simulation.config import SimulationConfig
from flowangles.simulation.io import write_simulation
from flowangles.simulation.simulator import build_campaign


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    out = tmp_path_factory.mktemp("plaus")
    write_simulation(out, build_campaign(SimulationConfig(seed=17, small=True)), photos=False)
    camp = read_campaign(out / "campaign")
    man, _ = load_maneuvers(camp, ["dynamic", "sideslip"])
    return camp, man


def _problems(camp, man):
    r = calibrate(man, calibration_config(camp, man))
    return r, {(p.kind, p.name) for p in fit_problems(r) + fit_warnings(r)}


def test_clean_campaign_has_no_problem(small):
    r, probs = _problems(*small)
    assert r.success and probs == set()
    assert colour_excess(r) < 2.0


def test_turbulence_is_said_not_passed_with_a_small_std(tmp_path):
    """Light Dryden turbulence: errors 3-5 times the stated std (benchmarks/
    calibration_honest_std.py --turbulence light), so the calibration must say so."""
    out = tmp_path / "turb"
    write_simulation(out, build_campaign(SimulationConfig(seed=18, small=True,
                                                          turbulence="light")), photos=False)
    camp = read_campaign(out / "campaign")
    man, _ = load_maneuvers(camp, ["dynamic", "sideslip"])
    r, probs = _problems(camp, man)
    assert ("coloured_residuals", "std") in probs, probs
    assert colour_excess(r) > 10.0


@pytest.mark.parametrize("mistake, expected", [
    ("swapped", {("theil", "pda"), ("theil", "pdb"), ("residual_floor", "pda")}),
    ("pdyn_x100", {("at_bound", "K_alpha"), ("at_bound", "K_beta")}),
    ("pure_noise", {("theil", "pda"), ("theil", "pdb")}),
])
def test_mistakes_are_named(small, mistake, expected):
    camp, man = small
    rng = np.random.default_rng(0)
    change = {"swapped": lambda ch: {**ch, "pda": ch["pdb"], "pdb": ch["pda"]},
              "pdyn_x100": lambda ch: {**ch, "pdyn": 100 * ch["pdyn"]},
              "pure_noise": lambda ch: {**ch, "pda": rng.normal(0, 5, ch["t"].size),
                                        "pdb": rng.normal(0, 5, ch["t"].size)}}[mistake]
    r, probs = _problems(camp, {k: change(v) for k, v in man.items()})
    assert expected <= probs, probs
    assert fit_problems(r), "a mistake must fail the calibration, not only warn"


def test_physical_ranges_hold_the_paper_and_the_attas_values():
    """The paper's K (0.079/deg), ATTAS's vane factors (0.976-0.986), delays of 0.13 s and
    the gyro biases of 3.4e-3 rad/s are plausible."""
    from flowangles.calibration.fit_plausibility import _physical_range

    for name, v in (("K_alpha", 0.079), ("K_beta_mach2", 0.0781), ("f_beta", 0.976),
                    ("tau_psi", 0.034), ("tau_alpha", 0.13), ("bias_q", 3.4e-3),
                    ("bias_pdb", 200.0), ("bias_az", 0.09), ("bias_alpha", 6.4e-4)):
        lo, hi = _physical_range(name)
        assert lo <= v <= hi, name
    assert _physical_range("u0[dyn_01]") is None and "K_" in PHYSICAL_RANGES


def test_a_barely_determined_parameter_beyond_its_range_is_a_warning_not_a_failure():
    """tau_q = 0.31 +- 0.45 s (short maneuvers at constant dynamic pressure) is undetermined:
    a warning; tau_q = 0.9 +- 0.01 s is a result no instrument gives: a failure."""
    from types import SimpleNamespace

    def result(value, std):
        est = SimpleNamespace(names=["K_alpha", "tau_q"], params=np.array([0.08, value]),
                              std=np.array([1e-4, std]), at_bound=np.array([False, False]),
                              theil=np.array([]), rms=np.array([]))
        return SimpleNamespace(estimation=est, estimated=("K_alpha", "tau_q"), outputs=(),
                               segments=())

    loose, tight = result(0.31, 0.45), result(0.9, 0.01)
    assert [(w.kind, w.name) for w in fit_warnings(loose)] == [("undetermined", "tau_q")]
    assert fit_problems(loose) == ()
    assert [(p.kind, p.name) for p in fit_problems(tight)] == [("implausible", "tau_q")]
    assert fit_warnings(tight) == ()
    assert "hold it" in fit_warnings(loose)[0].message

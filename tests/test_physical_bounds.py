"""What the data show elsewhere about the accelerometers (flowangles.diagnosis.physical_bounds).

The longitudinal axis carries little gravity in level flight; a take-off roll or an
acceleration run bounds its scale factor (issue 19). Proven on a take-off roll built from
kinematics alone (not the simulator, not the FPR model: known truth, any noise), and on the
6-DOF simulator's campaign with its sensor models (acceleration runs, seeds 11 and 12; the
thresholds were set on seeds 5-8).
"""

from dataclasses import replace

import numpy as np
import pytest

from flowangles.diagnosis.physical_bounds import (
    ALONG_PATH_TOLERANCE,
    AlongPath,
    OneG,
    along_path_scale,
    steady_one_g,
)

G = 9.80665


def _takeoff_roll(scale_x, bias_x, seed, rest_s=20.0, roll_s=28.0, accel=2.2, rate=50.0,
                  theta_deg=0.6):
    """At rest, then a straight roll at constant acceleration on a level runway, as an
    accelerometer with scale factor `scale_x` and bias `bias_x` records it."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, rest_s + roll_s, 1.0 / rate)
    a = np.where(t < rest_s, 0.0, accel)
    v = np.where(t < rest_s, 0.0, accel * (t - rest_s))
    th = np.radians(theta_deg)
    fx = a * np.cos(th) + G * np.sin(th)               # on the runway alpha = theta
    fz = a * np.sin(th) - G * np.cos(th)
    ch = {"t": t, "ax": (1 + scale_x) * fx + bias_x + rng.normal(0, 0.05, t.size),
          "ay": rng.normal(0, 0.05, t.size), "az": fz + rng.normal(0, 0.05, t.size),
          "p": rng.normal(0, 0.002, t.size), "q": rng.normal(0, 0.002, t.size),
          "r": rng.normal(0, 0.002, t.size), "theta": th + rng.normal(0, 0.001, t.size),
          "vtas": v + rng.normal(0, 0.1, t.size), "h": rng.normal(0, 0.05, t.size)}
    return [("takeoff", ch)]


def test_a_take_off_roll_gives_the_longitudinal_scale_factor():
    z = []
    for seed in range(20):
        truth = [0.04, -0.03, 0.0, 0.1][seed % 4]
        ev = along_path_scale(_takeoff_roll(truth, 0.05, seed))
        assert isinstance(ev, AlongPath) and ev.maneuvers == ("takeoff",)
        assert ev.span > 2.0 and abs(ev.bias - 0.05) < 0.01
        z.append((ev.scale - truth) / ev.std)
    z = np.asarray(z)
    assert np.max(np.abs(z)) < 3.5
    assert 0.5 < np.sqrt(np.mean(z**2)) < 1.6          # the stated std is honest


def test_no_acceleration_no_bound():
    rest = _takeoff_roll(0.05, 0.0, 1, roll_s=0.0)
    assert along_path_scale(rest) is None               # no span: scale and bias confused
    one_g = steady_one_g(rest)
    assert one_g is not None and one_g.along is None
    assert one_g.bounds("ax", 0.19)                     # nothing shows otherwise
    assert one_g.observed("ax") is None and one_g.observed("az") == one_g.scale
    no_vtas = [(n, {k: v for k, v in ch.items() if k != "vtas"})
               for n, ch in _takeoff_roll(0.05, 0.0, 1)]
    assert along_path_scale(no_vtas) is None


def test_the_bound_refuses_what_the_roll_contradicts():
    one_g = steady_one_g(_takeoff_roll(0.0, 0.02, 3))
    assert one_g is not None and one_g.along is not None
    s = one_g.along.scale
    assert one_g.bounds("ax", s + 0.5 * ALONG_PATH_TOLERANCE)
    assert not one_g.bounds("ax", 0.19)                 # the +19 % of issue 19
    assert one_g.observed("ax") == s
    assert "changing airspeed" in one_g.describe("ax") and "takeoff" in one_g.describe("ax")
    assert "|a| =" in one_g.describe("az")
    bare = OneG(0.0, 0.001, 10.0, ("m",), ("az",))
    assert bare.bounds("ax", 0.19) and bare.describe("ax") == bare.text


@pytest.mark.slow
@pytest.mark.parametrize("seed, scale_x", [(11, 0.03), (12, -0.05)])
def test_acceleration_runs_of_the_simulator_bound_ax(seed, scale_x):
    """The 6-DOF simulator's acceleration runs and sideslips with its sensor models (airspeed
    with its position error, noise): the scale factor read within the tolerance, the +19 %
    refused."""
    from flowangles.simulation.config import SimulationConfig
    from flowangles.simulation.sensors import SensorEffects
    from flowangles.simulation.simulator import default_campaign, simulate_maneuvers

    eff = replace(SensorEffects(), scale_accel=(scale_x, 0.0, 0.0))
    cfg = SimulationConfig(seed=seed, effects=eff, small=False)
    specs = [s for s in default_campaign(cfg) if s.kind in ("accel", "sideslip")]
    man = [(m.spec.name, m.channels) for m, _ in simulate_maneuvers(specs, cfg)]
    one_g = steady_one_g(man)
    ev = one_g.along
    assert ev is not None and ev.span > 1.0
    assert abs(ev.scale - scale_x) < ALONG_PATH_TOLERANCE
    assert one_g.bounds("ax", scale_x) and not one_g.bounds("ax", 0.19)


def test_the_diagnosis_names_the_roll_when_it_refuses_an_ax_scale_factor():
    from types import SimpleNamespace

    from flowangles.diagnosis.effects import Candidate
    from flowangles.diagnosis.search import _implausible

    one_g = steady_one_g(_takeoff_roll(0.0, 0.02, 4))

    def fit(names, params):
        r = SimpleNamespace(names=tuple(names), params=np.asarray(params, float),
                            std=np.full(len(names), 0.002), free=np.ones(len(names), bool))
        return SimpleNamespace(result=r)

    cand = Candidate("scale_factor", "ax", ("scale_ax",), "-")
    before = fit(["K_alpha"], [0.08])
    sym = _implausible(cand, fit(["K_alpha", "scale_ax"], [0.08, 0.045]), before, one_g)
    assert sym is not None and sym["observed"] == one_g.along.scale
    assert "changing airspeed" in sym["explanation"] and "symptom, not physics" in \
        sym["explanation"]
    assert _implausible(cand, fit(["K_alpha", "scale_ax"], [0.08, 0.01]), before, one_g) is None
    caz = Candidate("scale_factor", "az", ("scale_az",), "-")
    sz = _implausible(caz, fit(["K_alpha", "scale_az"], [0.08, 0.045]), before, one_g)
    assert sz is not None and "read |a| = " in sz["explanation"]

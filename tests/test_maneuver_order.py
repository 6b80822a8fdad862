"""The order of maneuvers and their clocks do not matter (issue: Ail1, Elv1, Rud1 listed out
of time order diverged): the delay operator looks times up within each segment, the input
midpoints of a segment's first steps never reach into another segment, and the calibration of
concatenated maneuvers gives the same estimates in any order."""

import numpy as np
import pytest

import flowangles.model.kinematics as km
from flowangles.calibration.calibrator import CalibrationConfig, calibrate
from flowangles.model.delays import DelayOperator
from flowangles.model.kinematic_equations import input_midpoints
from flowangles.simulation.synthetic_fpr import synthetic_campaign


def _smooth_inputs(rng, n):
    t = np.arange(n) * 0.04
    a = np.stack([rng.normal(0, 1, 4) @ np.sin(np.outer(rng.uniform(0.1, 1, 4), t)
                                                 + rng.uniform(0, 6, (4, 1)))
                  for _ in range(3)], 1) + [0.0, 0.0, -9.8]
    om = 0.05 * np.stack([rng.normal(0, 1, 4) @ np.sin(np.outer(rng.uniform(0.1, 1, 4), t))
                          for _ in range(3)], 1)
    return t, a, om


def test_midpoints_stay_inside_their_segment():
    """Row 1 (the step from sample 0 to 1) is linear: sample -1 of the array is not used."""
    x = np.arange(10.0)[:, None] ** 2
    first = np.zeros(10, bool)
    first[[0, 5]] = True
    mid = input_midpoints(x, first, np.roll(first, -1))
    assert mid[1, 0] == pytest.approx(0.5 * (0 + 1))      # not the cubic through x[-1] = 81
    assert mid[6, 0] == pytest.approx(0.5 * (25 + 36))    # not through x[4] of the other segment
    assert mid[3, 0] == pytest.approx((9 * (4 + 9) - 1 - 16) / 16)   # inside: the cubic


@pytest.mark.parametrize("order", [(0, 1, 2), (1, 0, 2), (2, 1, 0)])
def test_segments_alone_equal_segments_concatenated(order):
    """Each segment's attitude and input integrals are its own, whatever precedes it (1e-12)."""
    rng = np.random.default_rng(5)
    segs = [_smooth_inputs(rng, n) for n in (300, 420, 350)]
    t = np.concatenate([segs[i][0] + 30.0 * i for i in order])
    a = np.concatenate([segs[i][1] for i in order])
    om = np.concatenate([segs[i][2] for i in order])
    starts = np.r_[0, np.cumsum([len(segs[i][0]) for i in order])[:-1]]
    both = km.kinematic_integrals(t, a, om, starts)
    for i, s in zip(order, starts, strict=True):
        alone = km.kinematic_integrals(*segs[i])
        n = len(segs[i][0])
        assert np.abs(both.q_rel[s:s + n] - alone.q_rel).max() < 1e-12
        assert np.abs(both.int_a[s:s + n] - alone.int_a).max() < 1e-10


@pytest.mark.parametrize("offsets", [(0.0, 50.0), (50.0, 0.0), (0.0, 0.0), (0.0, 3.0)],
                         ids=["increasing", "backwards", "restarting", "overlapping"])
def test_delay_within_each_segment_whatever_the_clocks(offsets):
    """A delayed segment equals the segment delayed alone, for clocks that run backwards,
    restart at zero or overlap between segments."""
    tt = np.arange(200) * 0.04
    y1, y2 = np.sin(0.7 * tt), np.cos(1.3 * tt)
    t = np.concatenate([tt + offsets[0], tt + offsets[1]])
    d = DelayOperator(t, 0.034, starts=[0, 200]).apply(np.concatenate([y1, y2]))
    np.testing.assert_allclose(d[:200], DelayOperator(tt, 0.034).apply(y1), atol=1e-14)
    np.testing.assert_allclose(d[200:], DelayOperator(tt, 0.034).apply(y2), atol=1e-14)


def test_calibration_does_not_depend_on_maneuver_order():
    """Three maneuvers on one clock (10-40 s, 0-25 s, 60-90 s as Ail1, Elv1, Rud1), with
    delays: every estimate equal in both orders to 1e-6 of its std, the truth recovered."""
    man, tr = synthetic_campaign(np.random.default_rng(3), n_maneuvers=3, duration_s=25.0,
                                 dt=0.04, noise={"pda": 3.0, "pdb": 3.0, "vtas": 0.1})
    names = list(man)
    for name, start in zip(names, (10.0, 0.0, 60.0), strict=True):
        man[name]["t"] = man[name]["t"] - man[name]["t"][0] + start
    cfg = CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5))
    res = [calibrate({n: man[n] for n in order}, cfg)
           for order in (names, [names[1], names[0], names[2]])]
    assert all(r.success for r in res), [r.message for r in res]
    for p in res[0].estimated:
        assert abs(res[0].value(p) - res[1].value(p)) < 1e-6 * res[0].std(p), p
        assert abs(res[0].value(p) - tr[p]) < 4 * res[0].std(p), p
    assert res[0].estimation.cost == pytest.approx(res[1].estimation.cost, abs=1e-6)

"""Delays of the wind-box pressures: the signal moved and not the noise, and the profile test
(:mod:`flowangles.windbox.delays`)."""

import numpy as np
import pytest

from flowangles.windbox.delays import advance_signal, delay_test


def test_advance_signal_moves_the_signal_and_leaves_the_noise():
    rng = np.random.default_rng(2)
    t = np.arange(0.0, 60.0, 0.04)
    signal = 200.0 * np.sin(0.8 * t) + 50.0 * np.sin(2.1 * t)
    noise = rng.normal(0.0, 3.0, t.size)
    tau = 0.13                                   # recorded late: y(t) = s(t - tau) + noise
    y = np.interp(t - tau, t, signal) + noise
    out = advance_signal(t, y, tau)
    inner = slice(50, -50)
    # the signal is back in place to a fraction of the noise, and the noise where it was,
    # but for its part below 1 Hz (a fifth of it)
    clean = advance_signal(t, y - noise, tau)
    assert np.std((clean - signal)[inner]) < 0.05 * 3.0
    assert np.std((out - signal)[inner] - noise[inner]) < 0.25 * 3.0
    whole = np.interp(t + tau, t, y)               # the record moved, noise and all
    assert np.std((whole - signal)[inner] - noise[inner]) > 0.8 * 3.0
    assert np.array_equal(advance_signal(t, y, 0.0), y)
    with pytest.raises(ValueError, match="shorter than"):
        advance_signal(t[:5], y[:5], 0.1)


def _profile(rng, tau, truth, curvature, rough):
    """A log-likelihood of curvature `curvature` [1/s^2] whose peak scatters about the true
    delay as the information says (std 1/sqrt(2 curvature)), with a roughness of `rough`."""
    peak = truth + rng.standard_normal() / np.sqrt(2 * curvature) if curvature else truth
    return -curvature * (tau - peak) ** 2 + rough * rng.standard_normal(tau.size)


@pytest.mark.parametrize("curvature, rough", [(2e4, 0.5), (5e3, 3.0)])
def test_delay_test_finds_a_peak_within_its_std(curvature, rough):
    tau = np.arange(-0.1, 0.301, 0.05)
    z = []
    for seed in range(100):
        r = delay_test(tau, _profile(np.random.default_rng(seed), tau, 0.13, curvature, rough))
        assert r.significant and not r.on_edge
        z.append((r.tau - 0.13) / r.std)
    assert 0.8 < np.sqrt(np.mean(np.square(z))) < 1.2


def test_delay_test_finds_none_where_there_is_none():
    """A profile peaked at zero or flat with roughness of several units: no delay in 200
    profiles (0.999 tests); a peak beyond the grid is on its edge."""
    tau = np.arange(-0.1, 0.301, 0.05)
    hits = 0
    for seed in range(200):
        rng = np.random.default_rng(100 + seed)
        curv = (0.0, 300.0, 3e4)[seed % 3]
        hits += delay_test(tau, _profile(rng, tau, 0.0, curv, 5.0)).significant
    assert hits == 0
    edge = delay_test(tau, _profile(np.random.default_rng(1), tau, 0.6, 2e3, 0.1))
    assert edge.on_edge and edge.tau == pytest.approx(0.3)
    for bad, msg in ((dict(tau=tau[:3], loglik=tau[:3]), ">= 4 increasing"),
                     (dict(tau=tau + 0.2, loglik=tau), "include zero"),
                     (dict(tau=tau, loglik=tau, confidence=1.0), "confidence")):
        with pytest.raises(ValueError, match=msg):
            delay_test(**bad)

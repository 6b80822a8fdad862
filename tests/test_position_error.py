"""Position error fits: truth recovered, bands cover at their level, outliers flagged."""

import numpy as np
import pytest

import flyby.physics.reference_pressure as rp
from flyby.physics.atmosphere import height_to_pressure
from flyby.static.position_error import (
    NO_OUTLIERS,
    altimetry_tolerance_pa,
    assess_source,
    fit_polynomial,
)

KT = 1852 / 3600
TRUE = np.array([20.0, -0.9, 0.012])  # dp = c0 + c1 V + c2 V^2 [Pa], V in m/s


def _flybys(rng, n=16, noise=4.0):
    v = np.linspace(120, 240, n) * KT
    return v, TRUE[0] + TRUE[1] * v + TRUE[2] * v**2 + rng.normal(0, noise, n)


def test_matches_polyfit_and_recovers_truth():
    rng = np.random.default_rng(1)
    v, dp = _flybys(rng)
    fit = fit_polynomial(v, dp, 2, outliers=NO_OUTLIERS)
    np.testing.assert_allclose(fit.coefficients, np.polyfit(v, dp, 2)[::-1], rtol=1e-9)
    assert np.all(np.abs(fit.coefficients - TRUE) < 3 * fit.std)
    vv = np.linspace(120, 240, 30) * KT
    truth = TRUE[0] + TRUE[1] * vv + TRUE[2] * vv**2
    assert np.max(np.abs(fit.predict(vv) - truth)) < 5.0  # the 5 Pa target


def test_weights_equal_to_scaled_polyfit():
    rng = np.random.default_rng(2)
    v, dp = _flybys(rng)
    s = np.linspace(2, 6, v.size)
    fit = fit_polynomial(v, dp, 2, sigma_y=s, outliers=NO_OUTLIERS)
    np.testing.assert_allclose(fit.coefficients, np.polyfit(v, dp, 2, w=1 / s)[::-1], rtol=1e-9)


@pytest.mark.parametrize("absolute", [False, True])
def test_bands_cover_truth_at_their_level(absolute):
    rng = np.random.default_rng(3)
    vv = np.array([125.0, 180.0, 235.0]) * KT
    truth = TRUE[0] + TRUE[1] * vv + TRUE[2] * vv**2
    n_runs, conf_hits, pred_hits = 400, 0, 0
    for _ in range(n_runs):
        v, dp = _flybys(rng)
        fit = fit_polynomial(v, dp, 2, sigma_y=np.full(v.size, 4.0),
                             absolute_sigma=absolute, outliers=NO_OUTLIERS)
        lo, hi = fit.confidence_band(vv)
        conf_hits += np.sum((lo <= truth) & (truth <= hi))
        new = truth + rng.normal(0, 4.0, vv.size)
        lo, hi = fit.prediction_band(vv)
        pred_hits += np.sum((lo <= new) & (new <= hi))
    n = n_runs * vv.size
    # 95 % bands; binomial std of the rate over 1200 trials is 0.6 %.
    assert abs(conf_hits / n - 0.95) < 0.025
    assert abs(pred_hits / n - 0.95) < 0.025


def test_outlier_flagged_with_reason():
    rng = np.random.default_rng(4)
    v, dp = _flybys(rng)
    dp[5] += 60.0
    fit = fit_polynomial(v, dp, 2)
    assert not fit.used[5] and fit.used.sum() == v.size - 1
    assert "point 5" in fit.outlier_reasons[0] and "studentized residual" in fit.outlier_reasons[0]
    assert np.all(np.abs(fit.coefficients - TRUE) < 3 * fit.std)


def test_clean_data_flags_nothing():
    fit = fit_polynomial(*_flybys(np.random.default_rng(5)), 2)
    assert fit.used.all() and fit.outlier_reasons == ()


def test_verdicts():
    rng = np.random.default_rng(6)
    v, dp = _flybys(rng)
    nb = assess_source(fit_polynomial(v, dp, 2), "noseboom", v, 99000.0, 290.0)
    assert nb.needs_correction and "needs its speed-dependent correction" in nb.text
    basic = fit_polynomial(v, rng.normal(0, 2.0, v.size), 2)
    vb = assess_source(basic, "basic", v, 99000.0, 290.0)
    assert not vb.needs_correction and vb.within_tolerance
    assert "no correction needed" in vb.text and "within" in vb.text


def test_altimetry_tolerance():
    # 30 ft at 100 kt, sea level ISA: rho g = 12.01 Pa/m -> 109.9 Pa.
    tol = altimetry_tolerance_pa(100 * KT, 101325.0, 288.15)
    assert tol == pytest.approx(1.225 * 9.80665 * 9.144, rel=1e-4)


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(x=[1, 2, 3], y=[1, 2]), "same length"),
    (dict(x=[1, 2, 3], y=[1, 2, 3], degree=2), "needs at least 4 points"),
    (dict(x=[1, 2, np.nan, 4], y=[1, 2, 3, 4]), "must be finite"),
    (dict(x=[1, 2, 3, 4], y=[1, 2, 3, 4], sigma_y=[1, 0, 1, 1]), "sigma_y must be positive"),
    (dict(x=[1, 2, 3, 4], y=[1, 2, 3, 4], degree=-1), "degree must be"),
])
def test_fit_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        fit_polynomial(**kwargs)


def test_band_level_validation():
    fit = fit_polynomial(*_flybys(np.random.default_rng(7)), 2)
    with pytest.raises(ValueError, match="level must be in"):
        fit.confidence_band([60.0], level=1.5)


def test_reference_pressure_eq1():
    p = rp.pressure_from_height_above_runway(45.0, 83.0, 101200.0, 291.15)
    assert p == pytest.approx(101200.0 * (1 - 2.23253e-5 * 128.0) ** 5.25588, rel=1e-7)


def test_barometer_consistent_with_eq1():
    elev, hb, qnh, t0 = 83.0, 30.0, 101200.0, 291.15
    pb = height_to_pressure(elev + hb, qnh, t0)
    tb = t0 - 0.0065 * (elev + hb)
    h = np.array([10.0, 45.0, 60.0])
    np.testing.assert_allclose(rp.pressure_from_tower_barometer(h, pb, hb, tb),
                               height_to_pressure(elev + h, qnh, t0), rtol=1e-12)
    with pytest.raises(ValueError, match="barometer_pressure must be positive"):
        rp.pressure_from_tower_barometer(h, -1.0, hb, tb)
    with pytest.raises(ValueError, match="temperature must be positive"):
        rp.pressure_from_tower_barometer(h, pb, hb, 0.0)


def test_radio_altimeter_lever_arm():
    antenna = [5.0, 0.0, 1.4]      # under the fuselage, z down
    ref = [6.0, 0.0, 0.0]          # on the fuselage axis
    level = rp.reference_point_height_from_radio(40.0, 0.0, 0.0, antenna, ref)
    assert level == pytest.approx(41.4)
    pitched = rp.reference_point_height_from_radio(40.0, 0.0, np.radians(5.0), antenna, ref)
    assert pitched == pytest.approx(40.0 + 1.0 * np.sin(np.radians(5)) + 1.4 * np.cos(
        np.radians(5)))
    with pytest.raises(ValueError, match="3-vectors"):
        rp.reference_point_height_from_radio(40.0, 0.0, 0.0, [1, 2], ref)

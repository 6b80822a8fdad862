"""Impact pressure, airspeeds and Mach number: closed forms, published values, round trips."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import flyby.physics.airdata as ad
from flyby.physics.atmosphere import A0, P0, RHO0, isa_density, isa_pressure, isa_temperature


def test_subsonic_closed_form():
    m = np.linspace(0.05, 0.99, 20)
    p = 60000.0
    expected = p * ((1 + 0.2 * m**2) ** 3.5 - 1)
    np.testing.assert_allclose(ad.impact_pressure_from_mach(m, p), expected, rtol=1e-12)


def test_rayleigh_pitot_published_value():
    # NACA Report 1135 normal-shock table: pt2/p1 = 5.6404 at Mach 2, 1.8929 at Mach 1.
    assert ad.impact_pressure_from_mach(2.0, 1.0) + 1 == pytest.approx(5.6404, abs=1e-4)
    assert ad.impact_pressure_from_mach(1.0, 1.0) + 1 == pytest.approx(1.8929, abs=1e-4)


def test_continuous_at_mach_one():
    below = ad.impact_pressure_from_mach(1 - 1e-9, 1e5)
    above = ad.impact_pressure_from_mach(1 + 1e-9, 1e5)
    assert above == pytest.approx(below, rel=1e-7)


def test_cas_equals_tas_at_sea_level_standard():
    v = np.array([60.0, 120.0, 250.0, 400.0])
    qc = ad.impact_pressure_from_mach(v / A0, P0)
    np.testing.assert_allclose(ad.cas_from_impact_pressure(qc), v, rtol=1e-12)


def test_compressibility_series():
    # Textbook expansion: qc = q * (1 + M^2/4 + M^4/40 + M^6/1600 + ...), q = 0.5 gamma p M^2.
    m = np.array([0.05, 0.1, 0.2, 0.3])
    q = 0.5 * 1.4 * 1e5 * m**2
    series = q * (1 + m**2 / 4 + m**4 / 40 + m**6 / 1600)
    np.testing.assert_allclose(ad.impact_pressure_from_mach(m, 1e5), series, rtol=1e-6)
    v = 100 * 1852 / 3600  # 100 kt CAS
    qc = ad.impact_pressure_from_cas(v)
    assert qc == pytest.approx(P0 * ((1 + 0.2 * (v / A0) ** 2) ** 3.5 - 1), rel=1e-12)


def test_tas_eas():
    h = 4876.8  # FL160
    t = isa_temperature(h)
    rho = isa_density(h)
    vtas = ad.tas_from_mach(0.5, t)
    assert vtas == pytest.approx(0.5 * np.sqrt(1.4 * 287.05307 * t), rel=1e-6)
    assert ad.mach_from_tas(vtas, t) == pytest.approx(0.5, rel=1e-12)
    veas = ad.eas_from_tas(vtas, rho)
    assert veas == pytest.approx(vtas * np.sqrt(rho / RHO0), rel=1e-12)
    assert ad.tas_from_eas(veas, rho) == pytest.approx(vtas, rel=1e-12)
    # 0.5 rho V^2 == 0.5 gamma p M^2
    assert ad.dynamic_pressure(rho, vtas) == pytest.approx(
        ad.dynamic_pressure_from_mach(isa_pressure(h), 0.5), rel=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=0.0, max_value=3.0), st.floats(min_value=5000.0, max_value=110000.0))
def test_mach_round_trip(m, p):
    qc = ad.impact_pressure_from_mach(m, p)
    assert ad.mach_from_impact_pressure(qc, p) == pytest.approx(m, abs=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=0.0, max_value=900.0))
def test_cas_round_trip(v):
    assert ad.cas_from_impact_pressure(ad.impact_pressure_from_cas(v)) == pytest.approx(v,
                                                                                         abs=1e-7)


def test_arrays_mixed_sub_and_supersonic():
    m = np.array([0.2, 0.8, 1.2, 2.2])
    qc = ad.impact_pressure_from_mach(m, 30000.0)
    np.testing.assert_allclose(ad.mach_from_impact_pressure(qc, 30000.0), m, rtol=1e-10)


@pytest.mark.parametrize(("func", "args", "match"), [
    (ad.impact_pressure_from_mach, (-0.1, 1e5), "mach must be >= 0"),
    (ad.impact_pressure_from_mach, (0.5, 0.0), "p must be positive"),
    (ad.mach_from_impact_pressure, (-5.0, 1e5), "qc must be >= 0"),
    (ad.impact_pressure_from_cas, (np.nan,), "vcas must be finite"),
    (ad.cas_from_impact_pressure, (-1.0,), "qc must be >= 0"),
    (ad.tas_from_mach, (0.5, -10.0), "temperature must be positive"),
    (ad.mach_from_tas, (-1.0, 250.0), "vtas must be >= 0"),
    (ad.eas_from_tas, (100.0, 0.0), "rho must be positive"),
    (ad.tas_from_eas, (-1.0, 1.0), "veas must be >= 0"),
    (ad.dynamic_pressure, (-1.0, 100.0), "rho must be positive"),
    (ad.dynamic_pressure_from_mach, (1e5, -1.0), "mach must be >= 0"),
])
def test_validation(func, args, match):
    with pytest.raises(ValueError, match=match):
        func(*args)

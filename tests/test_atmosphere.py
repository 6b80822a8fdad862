"""ICAO standard atmosphere and the paper's Eq. 1-2, against published values."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import flyby.physics.atmosphere as atm

# ICAO Doc 7488 (Manual of the ICAO Standard Atmosphere), geopotential altitude [m]:
# pressure [Pa] given to the table's 6 significant figures, temperature [K], density [kg/m^3].
ICAO_TABLE = [
    (-1000.0, 113929.0, 294.65, 1.34700),
    (0.0, 101325.0, 288.15, 1.22500),
    (1000.0, 89874.6, 281.65, 1.11164),
    (3000.0, 70108.5, 268.65, 0.909122),
    (5000.0, 54019.9, 255.65, 0.736116),
    (8000.0, 35599.8, 236.15, 0.525168),
    (11000.0, 22632.1, 216.65, 0.363918),
    (15000.0, 12044.6, 216.65, 0.193674),
    (20000.0, 5474.89, 216.65, 0.0880349),
]


@pytest.mark.parametrize(("h", "p", "t", "rho"), ICAO_TABLE)
def test_icao_table(h, p, t, rho):
    assert atm.isa_pressure(h) == pytest.approx(p, rel=6e-6)
    assert atm.isa_temperature(h) == pytest.approx(t, abs=1e-9)
    assert atm.isa_density(h) == pytest.approx(rho, rel=6e-6)


def test_tropopause_to_a_hundredth_of_a_pascal():
    assert abs(atm.isa_pressure(11000.0) - 22632.06) < 0.01
    assert atm.isa_temperature(11000.0) == pytest.approx(216.65, abs=1e-12)
    assert abs(atm.isa_pressure(20000.0) - 5474.89) < 0.01


def test_sea_level_constants():
    assert atm.RHO0 == pytest.approx(1.225, abs=1e-5)
    assert atm.A0 == pytest.approx(340.294, abs=1e-3)
    assert atm.speed_of_sound(288.15) == pytest.approx(atm.A0, rel=1e-12)


def test_eq2_numbers_follow_from_constants():
    # The paper's Eq. 2 (1012 hPa, 18 degC): 2.23253e-5 and 5.25588.
    a, n = atm.eq2_coefficients(273.15 + 18.0)
    assert round(a, 10) == 2.23253e-5
    assert round(n, 5) == 5.25588


def test_eq1_closed_form_and_standard_day():
    h = np.linspace(-500.0, 3000.0, 11)
    p = atm.height_to_pressure(h, 101200.0, 291.15)
    expected = 101200.0 * (1 - 0.0065 / 291.15 * h) ** (atm.G0 / (atm.R_AIR * 0.0065))
    np.testing.assert_allclose(p, expected, rtol=1e-12)
    # On a standard day Eq. 1 is the ISA troposphere.
    np.testing.assert_allclose(atm.height_to_pressure(h, atm.P0, atm.T0), atm.isa_pressure(h),
                               rtol=1e-12)


def test_eq2_example_flyby():
    # 45 m above a runway at 83 m on the paper's test day.
    p = atm.height_to_pressure(128.0, 101200.0, 291.15)
    assert p == pytest.approx(101200.0 * (1 - 2.23253e-5 * 128.0) ** 5.25588, rel=1e-7)


@settings(max_examples=200, deadline=None)
@given(st.floats(min_value=atm.H_MIN, max_value=atm.H_MAX))
def test_pressure_altitude_round_trip(h):
    assert atm.pressure_altitude(atm.isa_pressure(h)) == pytest.approx(h, abs=1e-6)


@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=-1000, max_value=5000), st.floats(min_value=95000, max_value=105000),
       st.floats(min_value=250, max_value=320))
def test_eq1_round_trip(h, p0, t0):
    p = atm.height_to_pressure(h, p0, t0)
    assert atm.pressure_to_height(p, p0, t0) == pytest.approx(h, abs=1e-6)


def test_pressure_continuous_at_tropopause():
    below = atm.isa_pressure(11000.0 - 1e-6)
    above = atm.isa_pressure(11000.0 + 1e-6)
    assert above == pytest.approx(below, rel=1e-9)


def test_vectorised_and_scalar_types():
    h = np.array([0.0, 11000.0, 15000.0])
    assert atm.isa_pressure(h).shape == (3,)
    assert isinstance(atm.isa_pressure(1000.0), float)


def test_temperature_offset_changes_density_not_pressure():
    assert atm.isa_temperature(2000.0, dt=10.0) == pytest.approx(atm.isa_temperature(2000.0) + 10)
    assert atm.isa_density(2000.0, dt=10.0) < atm.isa_density(2000.0)


def test_geopotential_round_trip():
    z = np.array([0.0, 5000.0, 20000.0])
    np.testing.assert_allclose(atm.geometric_from_geopotential(atm.geopotential_from_geometric(z)),
                               z, atol=1e-8)
    assert atm.geopotential_from_geometric(11000.0) < 11000.0


@pytest.mark.parametrize(("func", "args", "match"), [
    (atm.isa_pressure, (25000.0,), "h must be within"),
    (atm.isa_temperature, (-3000.0,), "h must be within"),
    (atm.isa_pressure, (np.nan,), "h must be finite"),
    (atm.pressure_altitude, (-5.0,), "p must be a positive"),
    (atm.pressure_altitude, (500.0,), "p must be within"),
    (atm.speed_of_sound, (0.0,), "temperature must be a positive"),
    (atm.height_to_pressure, (100.0, -1.0, 288.0), "p0 must be a positive"),
    (atm.height_to_pressure, (100.0, 101325.0, 0.0), "t0 must be a positive"),
    (atm.pressure_to_height, (0.0, 101325.0, 288.0), "p must be a positive"),
])
def test_validation(func, args, match):
    with pytest.raises(ValueError, match=match):
        func(*args)

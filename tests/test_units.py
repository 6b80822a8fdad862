"""Units: exact constants, aliases, errors and the to_si/from_si round trip."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from flyby.io.units import (
    ALIASES,
    SI_UNITS,
    UNITS,
    canonical_unit,
    check_quantity,
    convert,
    from_si,
    quantity_of,
    si_unit,
    to_si,
    units_of,
)

CONTRACT_UNITS = ["Pa", "hPa", "mbar", "kPa", "psi", "inHg", "m", "ft", "m/s", "kt", "km/h",
                  "rad", "deg", "rad/s", "deg/s", "m/s^2", "g", "K", "degC", "s", "ms"]


@pytest.mark.parametrize("unit, value, si", [
    ("Pa", 1.0, 1.0), ("hPa", 1013.25, 101325.0), ("mbar", 1.0, 100.0), ("kPa", 1.0, 1000.0),
    ("psi", 1.0, 6894.757293168), ("inHg", 1.0, 3386.389), ("m", 2.0, 2.0),
    ("ft", 1.0, 0.3048), ("m/s", 3.0, 3.0), ("kt", 3600.0, 1852.0), ("km/h", 36.0, 10.0),
    ("rad", 1.0, 1.0), ("deg", 180.0, math.pi), ("rad/s", 1.0, 1.0), ("deg/s", 90.0, math.pi / 2),
    ("m/s^2", 1.0, 1.0), ("g", 1.0, 9.80665), ("K", 288.15, 288.15), ("degC", 15.0, 288.15),
    ("s", 1.0, 1.0), ("ms", 250.0, 0.25), ("degF", 32.0, 273.15), ("degF", 212.0, 373.15),
])
def test_exact_conversions(unit, value, si):
    # exact constants: agreement to 1 ulp-level relative 1e-15
    assert to_si(value, unit) == pytest.approx(si, rel=1e-15, abs=1e-12)


def test_every_contract_unit_is_known_and_si_units_are_identity():
    for u in CONTRACT_UNITS:
        assert canonical_unit(u) == u
    for q, u in SI_UNITS.items():
        assert quantity_of(u) == q
        assert UNITS[u].scale == 1.0 and UNITS[u].offset == 0.0


def test_aliases_and_case():
    assert canonical_unit("knots") == "kt"
    assert canonical_unit("feet") == "ft"
    assert canonical_unit("°C") == "degC"
    assert canonical_unit(" HPA ") == "hPa"
    assert canonical_unit("DEG/S") == "deg/s"
    assert canonical_unit("MS") == "ms"
    for dimless in ["-", "", "1", "none"]:
        assert quantity_of(dimless) == "dimensionless"
    for alias, target in ALIASES.items():
        assert target in UNITS, alias


def test_to_si_returns_float64_copy():
    x = np.array([1, 2, 3])
    y = to_si(x, "Pa")
    assert y.dtype == np.float64
    y[0] = 99.0
    assert x[0] == 1


def test_unknown_unit_lists_known_ones():
    with pytest.raises(ValueError, match=r"unknown unit 'furlong'; known units: Pa, hPa"):
        to_si(1.0, "furlong")
    with pytest.raises(ValueError, match="unit must be a string"):
        quantity_of(3)


def test_quantities():
    assert quantity_of("deg/s") == "angular_rate"
    assert quantity_of("kt") == "speed"
    assert si_unit("pressure") == "Pa"
    assert set(units_of("temperature")) == {"K", "degC", "degF"}
    with pytest.raises(ValueError, match="unknown quantity 'colour'"):
        si_unit("colour")


def test_convert_and_check_quantity():
    assert float(convert(1.0, "inHg", "hPa")) == pytest.approx(33.86389, rel=1e-14)
    with pytest.raises(ValueError, match=r"cannot convert 'deg' \(angle\) to 'Pa'"):
        convert(1.0, "deg", "Pa")
    assert check_quantity("hPa", "pressure", "pda") == "hPa"
    with pytest.raises(ValueError, match=r"campaign.toml: channel 'pda' holds a pressure but "
                                         r"its unit 'deg' is an angle unit; use one of: Pa"):
        check_quantity("deg", "pressure", "pda", where="campaign.toml")


@settings(max_examples=200, deadline=None)
@given(unit=st.sampled_from(sorted(UNITS)),
       values=st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=5))
def test_round_trip(unit, values):
    x = np.array(values)
    back = from_si(to_si(x, unit), unit)
    # affine map and its inverse: relative 1e-12 of the magnitude (offsets up to 273 K)
    np.testing.assert_allclose(back, x, rtol=1e-12, atol=1e-9)

"""Units of measurement: conversion of recorded values to SI and back.

Flight-data recorders, campaign files and reports use many units (hPa, knots, feet,
degrees, g). Inside the suite everything is SI with angles in radians; this module is the
single place where a unit name becomes a conversion. Each unit is affine,
``si = value * scale + offset`` (the offset only for the temperature scales).

The unit names of the contract are canonical (``Pa, hPa, mbar, kPa, psi, inHg; m, ft; m/s,
kt, km/h; rad, deg; rad/s, deg/s; m/s^2, g; K, degC; s, ms``); common spellings are aliases
("knots", "feet", "°C", "m/s2", ...), and a name that matches no unit exactly is looked up
again ignoring case ("HPA" is hPa). ``"-"``, ``""``, ``"1"`` and ``"none"`` are dimensionless.

Examples
--------
>>> to_si([1013.25], "hPa")
array([101325.])
>>> float(from_si(to_si(250.0, "kt"), "kt"))
250.0
>>> quantity_of("deg/s")
'angular_rate'
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flyby.physics.atmosphere import G0
from flyby.physics.unit_factors import FT, INHG, KT, PSI

__all__ = [
    "UNITS",
    "ALIASES",
    "SI_UNITS",
    "Unit",
    "canonical_unit",
    "check_quantity",
    "convert",
    "from_si",
    "quantity_of",
    "si_unit",
    "to_si",
    "units_of",
]

# the factors (feet, knots, psi, inHg) are flyby.physics.unit_factors', g the atmosphere's


@dataclass(frozen=True)
class Unit:
    """One unit: ``si = value * scale + offset``.

    Attributes
    ----------
    name : str
        Canonical name, e.g. ``"hPa"``.
    quantity : str
        Physical quantity, a key of :data:`SI_UNITS`.
    scale, offset : float
        Affine map to the SI unit of the quantity.
    """

    name: str
    quantity: str
    scale: float
    offset: float = 0.0


SI_UNITS: dict[str, str] = {
    "pressure": "Pa",
    "length": "m",
    "speed": "m/s",
    "angle": "rad",
    "angular_rate": "rad/s",
    "acceleration": "m/s^2",
    "temperature": "K",
    "time": "s",
    "dimensionless": "-",
}

_DEG = math.pi / 180.0

UNITS: dict[str, Unit] = {u.name: u for u in [
    Unit("Pa", "pressure", 1.0),
    Unit("hPa", "pressure", 100.0),
    Unit("mbar", "pressure", 100.0),
    Unit("kPa", "pressure", 1000.0),
    Unit("bar", "pressure", 1.0e5),
    Unit("psi", "pressure", PSI),
    Unit("inHg", "pressure", INHG),
    Unit("m", "length", 1.0),
    Unit("km", "length", 1000.0),
    Unit("ft", "length", FT),
    Unit("m/s", "speed", 1.0),
    Unit("kt", "speed", KT),
    Unit("km/h", "speed", 1.0 / 3.6),
    Unit("ft/s", "speed", FT),
    Unit("ft/min", "speed", FT / 60.0),
    Unit("mph", "speed", 1609.344 / 3600.0),
    Unit("rad", "angle", 1.0),
    Unit("deg", "angle", _DEG),
    Unit("rad/s", "angular_rate", 1.0),
    Unit("deg/s", "angular_rate", _DEG),
    Unit("m/s^2", "acceleration", 1.0),
    Unit("ft/s^2", "acceleration", FT),
    Unit("g", "acceleration", G0),
    Unit("K", "temperature", 1.0),
    Unit("degC", "temperature", 1.0, 273.15),
    Unit("degF", "temperature", 5.0 / 9.0, 273.15 - 32.0 * 5.0 / 9.0),
    Unit("s", "time", 1.0),
    Unit("ms", "time", 1.0e-3),
    Unit("min", "time", 60.0),
    Unit("-", "dimensionless", 1.0),
]}

ALIASES: dict[str, str] = {
    "pa": "Pa", "pascal": "Pa", "N/m^2": "Pa", "N/m2": "Pa",
    "hectopascal": "hPa", "mb": "mbar", "millibar": "mbar",
    "in Hg": "inHg", "inhg": "inHg", "lbf/in^2": "psi",
    "meter": "m", "metre": "m", "meters": "m", "metres": "m",
    "feet": "ft", "foot": "ft",
    "mps": "m/s", "m s^-1": "m/s", "m/sec": "m/s",
    "kts": "kt", "kn": "kt", "knot": "kt", "knots": "kt",
    "kmh": "km/h", "kph": "km/h", "km/hr": "km/h",
    "fps": "ft/s", "fpm": "ft/min",
    "radian": "rad", "radians": "rad",
    "degree": "deg", "degrees": "deg", "°": "deg",
    "rad/sec": "rad/s", "deg/sec": "deg/s", "°/s": "deg/s", "dps": "deg/s",
    "m/s2": "m/s^2", "m/s**2": "m/s^2", "m/s²": "m/s^2", "m s^-2": "m/s^2",
    "ft/s2": "ft/s^2", "g0": "g",
    "kelvin": "K", "°C": "degC", "deg C": "degC", "C": "degC", "celsius": "degC",
    "°F": "degF", "deg F": "degF", "F": "degF", "fahrenheit": "degF",
    "sec": "s", "second": "s", "seconds": "s",
    "msec": "ms", "millisecond": "ms", "milliseconds": "ms", "minute": "min",
    "": "-", "1": "-", "none": "-", "dimensionless": "-",
}


def _folded() -> dict[str, str]:
    """Case-folded names, leaving out any that two different units would share."""
    out: dict[str, str] = {}
    clash: set[str] = set()
    for name, target in [*((u, u) for u in UNITS), *ALIASES.items()]:
        key = name.casefold()
        if key in out and out[key] != target:
            clash.add(key)
        out[key] = target
    return {k: v for k, v in out.items() if k not in clash}


_FOLDED = _folded()


def canonical_unit(unit: str) -> str:
    """Canonical name of `unit` (an alias or another capitalisation of a known unit).

    Raises
    ------
    ValueError
        If `unit` is not a string or not a known unit; the message lists the known ones.
    """
    if not isinstance(unit, str):
        raise ValueError(f"unit must be a string such as 'hPa', got {unit!r}")
    name = unit.strip()
    if name in UNITS:
        return name
    if name in ALIASES:
        return ALIASES[name]
    folded = _FOLDED.get(name.casefold())
    if folded is not None:
        return folded
    raise ValueError(f"unknown unit {unit!r}; known units: {', '.join(UNITS)} "
                     f"(and aliases such as 'knots', 'feet', 'degrees')")


def _unit(unit: str) -> Unit:
    return UNITS[canonical_unit(unit)]


def quantity_of(unit: str) -> str:
    """Physical quantity of `unit`: ``"pressure"``, ``"length"``, ``"speed"``, ``"angle"``,
    ``"angular_rate"``, ``"acceleration"``, ``"temperature"``, ``"time"`` or
    ``"dimensionless"``."""
    return _unit(unit).quantity


def si_unit(quantity: str) -> str:
    """The SI unit (as written in this suite) of `quantity`, e.g. ``"Pa"`` for pressure."""
    try:
        return SI_UNITS[quantity]
    except KeyError:
        raise ValueError(f"unknown quantity {quantity!r}; known: {', '.join(SI_UNITS)}") from None


def to_si(values: ArrayLike, unit: str) -> NDArray[np.float64]:
    """Convert `values` given in `unit` to the SI unit of their quantity.

    Parameters
    ----------
    values : array_like
        Numbers in `unit`.
    unit : str
        Unit name (canonical, alias or other capitalisation).

    Returns
    -------
    ndarray of float64
        The values in SI ([Pa], [m], [m/s], [rad], [rad/s], [m/s^2], [K], [s] or [-]).

    Examples
    --------
    >>> to_si([0.0, 100.0], "degC")
    array([273.15, 373.15])
    """
    u = _unit(unit)
    x = np.asarray(values, dtype=np.float64)
    if u.scale == 1.0 and u.offset == 0.0:
        return x.copy()
    return x * u.scale + u.offset


def from_si(values: ArrayLike, unit: str) -> NDArray[np.float64]:
    """Convert SI `values` to `unit` (inverse of :func:`to_si`).

    Examples
    --------
    >>> from_si([0.3048], "ft")
    array([1.])
    """
    u = _unit(unit)
    x = np.asarray(values, dtype=np.float64)
    if u.scale == 1.0 and u.offset == 0.0:
        return x.copy()
    return (x - u.offset) / u.scale


def convert(values: ArrayLike, from_unit: str, to_unit: str) -> NDArray[np.float64]:
    """Convert `values` from `from_unit` to `to_unit` (both of the same quantity).

    Examples
    --------
    >>> float(convert(1.0, "inHg", "hPa"))
    33.86389
    """
    a, b = _unit(from_unit), _unit(to_unit)
    if a.quantity != b.quantity:
        raise ValueError(f"cannot convert {from_unit!r} ({a.quantity}) to {to_unit!r} "
                         f"({b.quantity})")
    return from_si(to_si(values, a.name), b.name)


def check_quantity(unit: str, quantity: str, channel: str | None = None,
                   where: str | None = None) -> str:
    """Check that `unit` measures `quantity`; return its canonical name.

    Parameters
    ----------
    unit : str
        The unit given for a channel.
    quantity : str
        The quantity the channel holds (a key of :data:`SI_UNITS`).
    channel : str, optional
        Channel name, for the message.
    where : str, optional
        Prefix of the message (file, table), e.g. ``"campaign.toml: [channels]"``.

    Raises
    ------
    ValueError
        Naming the channel, the unit given and the units that would fit.

    Examples
    --------
    >>> check_quantity("hPa", "pressure", "pda")
    'hPa'
    """
    name = canonical_unit(unit)
    got = UNITS[name].quantity
    if got != quantity:
        fits = [u.name for u in UNITS.values() if u.quantity == quantity]
        head = f"{where}: " if where else ""
        what = f"channel {channel!r}" if channel else "the value"
        def a(q: str) -> str:
            return ("an " if q[0] in "aeiou" else "a ") + q.replace("_", " ")

        raise ValueError(f"{head}{what} holds {a(quantity)} but its unit {unit!r} is "
                         f"{a(got)} unit; use one of: {', '.join(fits)}")
    return name


def units_of(quantity: str) -> list[str]:
    """Canonical unit names of `quantity`."""
    si_unit(quantity)
    return [u.name for u in UNITS.values() if u.quantity == quantity]

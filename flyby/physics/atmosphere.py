"""ICAO standard atmosphere (ICAO Doc 7488) to 20 km and the paper's test-day Eq. 1-2.

All altitudes are geopotential metres unless a name says otherwise; all functions accept
scalars or numpy arrays. Two layers: the troposphere (lapse rate -6.5 K/km, 0 to 11 km) and
the isothermal lower stratosphere (216.65 K, 11 to 20 km). Altitudes down to -2 km are
accepted (the troposphere law extended downward, as in the ICAO tables).
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "G0", "R_STAR", "M0", "R_AIR", "GAMMA", "P0", "T0", "RHO0", "A0", "LAPSE", "H_TROPOPAUSE",
    "T_TROPOPAUSE", "P_TROPOPAUSE", "R_EARTH", "H_MIN", "H_MAX", "P_MIN", "P_MAX",
    "isa_temperature", "isa_pressure", "isa_density", "speed_of_sound",
    "pressure_altitude", "geopotential_from_geometric", "geometric_from_geopotential",
    "eq2_coefficients", "height_to_pressure", "pressure_to_height",
]

G0 = 9.80665            # standard gravity [m/s^2]
R_STAR = 8314.32        # universal gas constant of ICAO Doc 7488 [J/(kmol K)]
M0 = 28.9644            # molar mass of dry air at sea level [kg/kmol]
R_AIR = R_STAR / M0     # specific gas constant of dry air, 287.05307 J/(kg K)
GAMMA = 1.4             # ratio of specific heats [-]
P0 = 101325.0           # sea-level standard pressure [Pa]
T0 = 288.15             # sea-level standard temperature [K]
LAPSE = -0.0065         # temperature gradient of the troposphere [K/m]
H_TROPOPAUSE = 11000.0  # [m] geopotential
T_TROPOPAUSE = T0 + LAPSE * H_TROPOPAUSE                                  # 216.65 K
P_TROPOPAUSE = P0 * (T_TROPOPAUSE / T0) ** (-G0 / (R_AIR * LAPSE))        # 22632.06 Pa
RHO0 = P0 / (R_AIR * T0)                                                 # 1.225 kg/m^3
A0 = float(np.sqrt(GAMMA * R_AIR * T0))                                  # 340.294 m/s
R_EARTH = 6356766.0     # nominal Earth radius of the geopotential conversion [m]
H_MIN = -2000.0         # lowest altitude accepted [m]
H_MAX = 20000.0         # highest altitude accepted [m]

_N = -G0 / (R_AIR * LAPSE)  # 5.25588, the exponent of Eq. 1-2


def _check_altitude(h, name="h"):
    h = np.asarray(h, dtype=float)
    if not np.all(np.isfinite(h)):
        raise ValueError(f"{name} must be finite, got {h[~np.isfinite(h)].ravel()[:3]}")
    if np.any(h < H_MIN) or np.any(h > H_MAX):
        bad = h[(h < H_MIN) | (h > H_MAX)].ravel()[0]
        raise ValueError(f"{name} must be within [{H_MIN:.0f}, {H_MAX:.0f}] m "
                         f"(ICAO standard atmosphere as coded), got {bad:g} m")
    return h


def _check_positive(x, name, unit):
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)) or np.any(x <= 0):
        bad = x[~(np.isfinite(x) & (x > 0))].ravel()[0]
        raise ValueError(f"{name} must be a positive {unit}, got {bad:g}")
    return x


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def isa_temperature(h, dt=0.0):
    """Static temperature of the standard atmosphere [K] at geopotential altitude `h` [m].

    `dt` [K] is an ISA deviation added to the whole profile (a hot or cold day).
    """
    h = _check_altitude(h)
    t = np.where(h <= H_TROPOPAUSE, T0 + LAPSE * h, T_TROPOPAUSE)
    return _out(t + dt)


def isa_pressure(h):
    """Static pressure of the standard atmosphere [Pa] at geopotential altitude `h` [m].

    Pressure is a function of geopotential altitude alone (that is what pressure altitude
    means); a temperature deviation changes the geometric height of an isobar, not its value.
    """
    h = _check_altitude(h)
    tropo = P0 * (1.0 + LAPSE * np.minimum(h, H_TROPOPAUSE) / T0) ** _N
    strato = P_TROPOPAUSE * np.exp(-G0 * (h - H_TROPOPAUSE) / (R_AIR * T_TROPOPAUSE))
    return _out(np.where(h <= H_TROPOPAUSE, tropo, strato))


def isa_density(h, dt=0.0):
    """Air density [kg/m^3] from the ideal gas law at ISA pressure and ISA+`dt` temperature."""
    return _out(np.asarray(isa_pressure(h)) / (R_AIR * np.asarray(isa_temperature(h, dt))))


def speed_of_sound(temperature):
    """Speed of sound [m/s] in dry air at static temperature `temperature` [K]."""
    temperature = _check_positive(temperature, "temperature", "temperature in K")
    return _out(np.sqrt(GAMMA * R_AIR * temperature))


P_MAX = float(P0 * (1.0 + LAPSE * H_MIN / T0) ** _N)
P_MIN = float(isa_pressure(H_MAX))


def pressure_altitude(p):
    """Pressure altitude [m] (geopotential) of static pressure `p` [Pa]; inverse of isa_pressure."""
    p = _check_positive(p, "p", "pressure in Pa")
    if np.any(p > P_MAX * (1 + 1e-12)) or np.any(p < P_MIN * (1 - 1e-12)):
        bad = p[(p > P_MAX) | (p < P_MIN)].ravel()[0]
        raise ValueError(f"p must be within [{P_MIN:.1f}, {P_MAX:.1f}] Pa "
                         f"({H_MAX:.0f} to {H_MIN:.0f} m), got {bad:g} Pa")
    tropo = T0 / LAPSE * ((p / P0) ** (1.0 / _N) - 1.0)
    strato = H_TROPOPAUSE - R_AIR * T_TROPOPAUSE / G0 * np.log(p / P_TROPOPAUSE)
    return _out(np.where(p >= P_TROPOPAUSE, tropo, strato))


def geopotential_from_geometric(z):
    """Geopotential altitude [m] of geometric height `z` [m] above mean sea level."""
    z = np.asarray(z, dtype=float)
    return _out(R_EARTH * z / (R_EARTH + z))


def geometric_from_geopotential(h):
    """Geometric height [m] of geopotential altitude `h` [m]."""
    h = np.asarray(h, dtype=float)
    return _out(R_EARTH * h / (R_EARTH - h))


def eq2_coefficients(t0):
    """Coefficients of the paper's Eq. 2 for a test-day sea-level temperature `t0` [K].

    Returns ``(a, n)`` with ``p = p0 * (1 - a*h)**n``: ``a = 0.0065 / t0`` [1/m] and
    ``n = g0 / (R * 0.0065)``. For t0 = 291.15 K (18 degC): a = 2.23253e-5, n = 5.25588.
    """
    t0 = _check_positive(t0, "t0", "temperature in K")
    return _out(-LAPSE / t0), float(_N)


def height_to_pressure(h, p0, t0):
    """Static pressure [Pa] at altitude `h` [m] above sea level on the test day (Eq. 1).

    ``p = p0 * (1 - (0.0065 / t0) * h) ** 5.25588`` with `p0` the QNH [Pa] and `t0` the
    sea-level temperature [K] of the test day (the standard lapse rate is assumed).
    """
    h = _check_altitude(h)
    p0 = _check_positive(p0, "p0", "pressure in Pa")
    a, n = eq2_coefficients(t0)
    return _out(p0 * (1.0 - a * h) ** n)  # Eq. 1


def pressure_to_height(p, p0, t0):
    """Altitude [m] above sea level of static pressure `p` [Pa] on the test day: Eq. 1 inverted."""
    p = _check_positive(p, "p", "pressure in Pa")
    p0 = _check_positive(p0, "p0", "pressure in Pa")
    a, n = eq2_coefficients(t0)
    return _out((1.0 - (p / p0) ** (1.0 / n)) / a)

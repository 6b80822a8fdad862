"""Air-data relations: impact pressure, calibrated, equivalent and true airspeed, Mach number.

Subsonic flow obeys the isentropic (Saint-Venant) relation; above Mach 1 a pitot probe sits
behind a normal shock and reads the Rayleigh pitot formula. Calibrated airspeed is the speed
that gives the measured impact pressure at sea-level standard conditions.
"""

from __future__ import annotations

import numpy as np

from flyby.physics.atmosphere import A0, GAMMA, P0, R_AIR, RHO0

__all__ = [
    "impact_pressure_from_mach", "mach_from_impact_pressure", "impact_pressure_from_cas",
    "cas_from_impact_pressure", "tas_from_mach", "mach_from_tas", "eas_from_tas",
    "tas_from_eas", "dynamic_pressure", "dynamic_pressure_from_mach",
]

_G = GAMMA
_E = _G / (_G - 1.0)  # 3.5


def _arr(x, name, *, positive=False, nonneg=False, unit=""):
    x = np.asarray(x, dtype=float)
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name} must be finite, got {x[~np.isfinite(x)].ravel()[:3]}")
    if positive and np.any(x <= 0):
        raise ValueError(f"{name} must be positive{unit}, got {x[x <= 0].ravel()[0]:g}")
    if nonneg and np.any(x < 0):
        raise ValueError(f"{name} must be >= 0{unit}, got {x[x < 0].ravel()[0]:g}")
    return x


def _out(x):
    return float(x) if np.ndim(x) == 0 else x


def _qc_over_p(mach):
    """Impact to static pressure ratio qc/p: isentropic below Mach 1, Rayleigh pitot above."""
    m2 = mach * mach
    sub = np.expm1(_E * np.log1p(0.5 * (_G - 1.0) * m2))
    with np.errstate(divide="ignore", invalid="ignore"):
        sup = (0.5 * (_G + 1.0) * m2) ** _E * (
            (_G + 1.0) / (2.0 * _G * m2 - (_G - 1.0))) ** (1.0 / (_G - 1.0)) - 1.0
    return np.where(mach <= 1.0, sub, sup)


def _mach_from_ratio(excess):
    """Invert `_qc_over_p` given ``excess = qc / p``: closed form below Mach 1, Newton above."""
    # expm1/log1p on the excess keep full precision for tiny impact pressures.
    sub = np.sqrt(2.0 / (_G - 1.0) * np.expm1(np.log1p(excess) / _E))
    ratio = excess + 1.0
    ratio_sonic = (0.5 * (_G + 1.0)) ** _E
    m = np.where(ratio > ratio_sonic, np.maximum(sub, 1.0), sub)
    sup_mask = ratio > ratio_sonic
    if np.any(sup_mask):
        r = ratio[sup_mask] if np.ndim(ratio) else ratio
        ms = np.asarray(m[sup_mask] if np.ndim(m) else m, dtype=float)
        # Rayleigh: r = C * M^7 / (7 M^2 - 1)^2.5 for gamma = 1.4; Newton on log r.
        for _ in range(50):
            f = np.log1p(_qc_over_p(ms)) - np.log(r)
            h = 1e-7 * ms
            df = (np.log1p(_qc_over_p(ms + h)) - np.log1p(_qc_over_p(ms - h))) / (2 * h)
            step = f / df
            ms = ms - step
            if np.all(np.abs(step) < 1e-14 * ms):
                break
        if np.ndim(m):
            m = m.copy()
            m[sup_mask] = ms
        else:
            m = ms
    return m


def impact_pressure_from_mach(mach, p):
    """Impact pressure qc = pt - p [Pa] at Mach `mach` [-] and static pressure `p` [Pa]."""
    mach = _arr(mach, "mach", nonneg=True)
    p = _arr(p, "p", positive=True, unit=" (pressure in Pa)")
    return _out(p * _qc_over_p(mach))


def mach_from_impact_pressure(qc, p):
    """Mach number [-] from impact pressure `qc` [Pa] and static pressure `p` [Pa]."""
    qc = _arr(qc, "qc", nonneg=True, unit=" (impact pressure in Pa)")
    p = _arr(p, "p", positive=True, unit=" (pressure in Pa)")
    return _out(_mach_from_ratio(np.asarray(qc / p)))


def impact_pressure_from_cas(vcas):
    """Impact pressure [Pa] of calibrated airspeed `vcas` [m/s] (sea-level standard)."""
    vcas = _arr(vcas, "vcas", nonneg=True, unit=" (m/s)")
    return _out(P0 * _qc_over_p(vcas / A0))


def cas_from_impact_pressure(qc):
    """Calibrated airspeed [m/s] from impact pressure `qc` [Pa]."""
    qc = _arr(qc, "qc", nonneg=True, unit=" (impact pressure in Pa)")
    return _out(A0 * _mach_from_ratio(np.asarray(qc / P0)))


def tas_from_mach(mach, temperature):
    """True airspeed [m/s] from Mach `mach` [-] and static temperature `temperature` [K]."""
    mach = _arr(mach, "mach", nonneg=True)
    temperature = _arr(temperature, "temperature", positive=True, unit=" (K)")
    return _out(mach * np.sqrt(_G * R_AIR * temperature))


def mach_from_tas(vtas, temperature):
    """Mach number [-] from true airspeed `vtas` [m/s] and static temperature [K]."""
    vtas = _arr(vtas, "vtas", nonneg=True, unit=" (m/s)")
    temperature = _arr(temperature, "temperature", positive=True, unit=" (K)")
    return _out(vtas / np.sqrt(_G * R_AIR * temperature))


def eas_from_tas(vtas, rho):
    """Equivalent airspeed [m/s]: ``vtas * sqrt(rho / rho0)``, `rho` the density [kg/m^3]."""
    vtas = _arr(vtas, "vtas", nonneg=True, unit=" (m/s)")
    rho = _arr(rho, "rho", positive=True, unit=" (kg/m^3)")
    return _out(vtas * np.sqrt(rho / RHO0))


def tas_from_eas(veas, rho):
    """True airspeed [m/s] from equivalent airspeed `veas` [m/s] and density [kg/m^3]."""
    veas = _arr(veas, "veas", nonneg=True, unit=" (m/s)")
    rho = _arr(rho, "rho", positive=True, unit=" (kg/m^3)")
    return _out(veas * np.sqrt(RHO0 / rho))


def dynamic_pressure(rho, v):
    """Dynamic pressure ``0.5 * rho * v**2`` [Pa] (incompressible; not the impact pressure)."""
    rho = _arr(rho, "rho", positive=True, unit=" (kg/m^3)")
    v = _arr(v, "v")
    return _out(0.5 * rho * v * v)


def dynamic_pressure_from_mach(p, mach):
    """Dynamic pressure ``0.5 * gamma * p * M**2`` [Pa] from static pressure and Mach."""
    p = _arr(p, "p", positive=True, unit=" (pressure in Pa)")
    mach = _arr(mach, "mach", nonneg=True)
    return _out(0.5 * _G * p * mach * mach)

"""Dryden turbulence (MIL-F-8785C): body-axis gust velocities as filtered white noise.

The longitudinal gust has the first-order spectrum ``sigma_u^2 2 L_u/(pi V) / (1 + (L_u w/V)^2)``,
the lateral and vertical gusts the second-order one with the zero at ``V/(sqrt(3) L)``. Scales
and intensities: above 2000 ft ``L_u = L_v = 2 L_w = 1750 ft`` with the intensity of the
level; below 1000 ft the low-altitude model with ``L_w = h`` and
``sigma_u / sigma_w = 1 / (0.177 + 0.000823 h)^0.4`` (h in ft), linear in between. Rotational
gusts are neglected (the aircraft is small against the scale lengths).

The filters are discretized by the bilinear transform and their output is scaled to the exact
standard deviation of the spectrum (the discrete variance from the impulse response), then a
run-in of five time constants is discarded so the series starts stationary.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.signal import bilinear, lfilter

__all__ = ["TURBULENCE_LEVELS", "turbulence_sigma", "dryden_scales", "dryden_gusts"]

FT = 0.3048
TURBULENCE_LEVELS = {"none": 0.0, "light": 1.5, "moderate": 3.0, "severe": 6.0}
"""Vertical gust standard deviation sigma_w [m/s] of each named level at altitude."""


def turbulence_sigma(level: str | float) -> float:
    """sigma_w [m/s] of a named level (:data:`TURBULENCE_LEVELS`) or a number >= 0."""
    if isinstance(level, str):
        key = level.strip().lower()
        if key in TURBULENCE_LEVELS:
            return TURBULENCE_LEVELS[key]
        try:
            level = float(key)
        except ValueError:
            raise ValueError(f"turbulence level must be one of {', '.join(TURBULENCE_LEVELS)} "
                             f"or a gust standard deviation in m/s, got {level!r}") from None
    value = float(level)
    if not np.isfinite(value) or value < 0 or value > 20:
        raise ValueError(f"turbulence sigma must be within 0-20 m/s, got {level!r}")
    return value


def dryden_scales(h: float, sigma_w: float) -> tuple[NDArray, NDArray]:
    """Scale lengths ``(L_u, L_v, L_w)`` [m] and intensities ``(s_u, s_v, s_w)`` [m/s] at
    height above ground `h` [m]."""
    hft = max(float(h) / FT, 10.0)
    lo_l = np.array([hft / (0.177 + 0.000823 * hft) ** 1.2] * 2 + [hft]) * FT
    ratio = 1.0 / (0.177 + 0.000823 * hft) ** 0.4
    lo_s = sigma_w * np.array([ratio, ratio, 1.0])
    hi_l = np.array([1750.0, 1750.0, 875.0]) * FT
    hi_s = np.full(3, sigma_w)
    if hft <= 1000.0:
        return lo_l, lo_s
    if hft >= 2000.0:
        return hi_l, hi_s
    w = (hft - 1000.0) / 1000.0
    lo_l1 = np.array([1000.0 / (0.177 + 0.823) ** 1.2] * 2 + [1000.0]) * FT
    lo_s1 = sigma_w * np.array([1.0, 1.0, 1.0])
    return (1 - w) * lo_l1 + w * hi_l, (1 - w) * lo_s1 + w * hi_s


def dryden_gusts(rng: np.random.Generator, n: int, dt: float, vtas: float, h: float,
                 sigma_w: float) -> NDArray:
    """Gust velocities (n, 3) in body axes [m/s] at sample interval `dt` [s].

    Parameters
    ----------
    rng : numpy Generator
    n : int
        Number of samples.
    dt : float
        Sample interval [s].
    vtas : float
        Airspeed the frozen field is flown through [m/s].
    h : float
        Height above ground [m] (selects the scales).
    sigma_w : float
        Intensity [m/s]; 0 returns zeros.
    """
    if n < 1 or dt <= 0 or vtas <= 0:
        raise ValueError(f"dryden_gusts needs n >= 1, dt > 0, vtas > 0; got {n}, {dt}, {vtas}")
    out = np.zeros((n, 3))
    if sigma_w == 0:
        return out
    lengths, sigmas = dryden_scales(h, sigma_w)
    fs = 1.0 / dt
    for i in range(3):
        tau = lengths[i] / vtas
        if i == 0:
            num, den = [1.0], [tau, 1.0]
        else:
            num, den = [np.sqrt(3.0) * tau, 1.0], [tau * tau, 2 * tau, 1.0]
        b, a = bilinear(num, den, fs)
        impulse = lfilter(b, a, np.r_[1.0, np.zeros(int(40 * tau * fs) + 64)])
        gain = sigmas[i] / np.sqrt(np.sum(impulse ** 2))
        run_in = int(5 * tau * fs) + 1
        white = rng.standard_normal(n + run_in)
        out[:, i] = gain * lfilter(b, a, white)[run_in:]
    return out

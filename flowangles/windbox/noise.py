"""The wind-box filter's noise from the data, not from our simulator's settings.

Two sources, each estimated where the data hold it:

- the recorded inputs of the air-data navigation (``pda, pdb, pdyn, vtas, oat`` and the Euler
  angles): their white-noise level from the second differences of each channel
  (:func:`flowangles.estimation.imu_noise.floor_sigma`; heading unwrapped first), which the process
  noise carries through the navigation's Jacobians;
- the GPS position and velocity noise (the measurement covariance R): started from the
  second differences of the GPS-minus-navigation measurements at the fixes (the navigation's
  errors are smooth there), then by expectation
  maximisation with the Rauch-Tung-Striebel smoother, ``sigma^2 = mean((z - H x_s)^2 +
  (H P_s H')_ii)`` over the fixes and the components of each group (Shumway & Stoffer's EM
  step for R), iterated with the filter's feedback passes.
"""

from __future__ import annotations

import numpy as np

from flowangles.estimation.imu_noise import floor_sigma
from flowangles.estimation.residual_analysis import noise_floor

__all__ = ["gps_noise_em", "gps_noise_start", "input_noise_from_data"]

_FLOOR_MIN = 0.05
"""Floors below this fraction of the declared level are taken as that fraction: a channel
quantized coarsely, or smoothed by its recorder, has second differences below its noise."""


def input_noise_from_data(channels, declared: np.ndarray) -> np.ndarray:
    """White-noise standard deviations (8,) of ``pda, pdb, pdyn, vtas, oat, phi, theta, psi``
    of a wind box from its recorded channels (contract names, SI; before any delay is undone);
    `declared` (8,) stands where a channel is absent (``oat``) and bounds the floor below."""
    declared = np.asarray(declared, dtype=float)

    def get(name):
        return None if name not in channels else np.asarray(channels[name], dtype=float)

    psi = get("psi")
    series = [get("pda"), get("pdb"), get("pdyn"), get("vtas"), get("oat"), get("phi"),
              get("theta"), None if psi is None else np.unwrap(psi)]
    out = declared.copy()
    for i, x in enumerate(series):
        if x is None:
            continue
        s = floor_sigma(np.asarray(x, dtype=float))
        if np.isfinite(s) and s > 0:
            out[i] = max(s, _FLOOR_MIN * declared[i])
    # one attitude level for the three angles (the filter takes one)
    out[5:] = float(np.sqrt(np.mean(out[5:] ** 2)))
    return out


def gps_noise_em(z: np.ndarray, H: np.ndarray, xs: np.ndarray, Ps: np.ndarray,
                 R: np.ndarray, current: tuple, n_position: int = 3,
                 count: np.ndarray | None = None) -> tuple[float, float | None]:
    """EM estimate of the GPS position and velocity noise from smoothed errors.

    Parameters
    ----------
    z : ndarray, shape (K, m)
        Measurements (GPS minus air-data navigation), NaN where missing.
    H : ndarray, shape (K, m, n)
    xs, Ps : ndarray, shapes (K, n), (K, n, n)
        Smoothed error states and covariances.
    R : ndarray, shape (K, m, m)
        The measurement covariance the filter used: the GPS noise of `current` plus what
        else the system puts there (the recorded inputs' noise in the air-data velocity at
        the fix), which is subtracted so that only the GPS part is estimated.
    current : (float, float or None)
        The GPS position and velocity noise [m, m/s] in `R`.
    n_position : int
        The first `n_position` components are positions, the rest velocities.
    count : ndarray, shape (K,), optional
        Fixes averaged into each measurement (their noise variance divided by it; the
        per-fix levels are estimated).

    Returns
    -------
    sigma_position [m], sigma_velocity [m/s] (None without velocity components)
    """
    c = np.ones(z.shape[0]) if count is None else np.asarray(count, dtype=float)
    resid = (z - (H @ xs[:, :, None])[:, :, 0]) * np.sqrt(c)[:, None]
    spread = np.sum((H @ Ps) * H, axis=2) * c[:, None]
    R = R * c[:, None, None]
    gps = np.full(z.shape[1], float(current[0]) ** 2)
    if z.shape[1] > n_position and current[1] is not None:
        gps[n_position:] = float(current[1]) ** 2
    other = np.diagonal(R, axis1=1, axis2=2) - gps
    e2 = resid ** 2 + spread - other
    ok = np.isfinite(e2)

    def group(cols):
        sel = ok[:, cols]
        v = e2[:, cols][sel]
        if not v.size:
            return float("nan")
        # at least a tenth of the level the mean would give without the other noise (the
        # other noise subtracted, a GPS noise far below it can come out negative)
        total = (resid ** 2 + spread)[:, cols][sel]
        return float(np.sqrt(max(np.mean(v), 1e-2 * np.mean(total))))

    pos = group(slice(0, n_position))
    vel = group(slice(n_position, None)) if z.shape[1] > n_position else None
    return pos, vel


def gps_noise_start(z: np.ndarray, R: np.ndarray, current: tuple, n_position: int = 3,
                    count: np.ndarray | None = None) -> tuple[float, float | None]:
    """A start for :func:`gps_noise_em`: the white-noise level of each component of the
    measurements `z` (K, m) from its second differences, the non-GPS part of `R` (the noise
    of `current`, as in :func:`gps_noise_em`) subtracted, averaged per group; per fix when
    `count` fixes are averaged into each measurement."""
    c = np.ones(z.shape[0]) if count is None else np.asarray(count, dtype=float)
    R = R * c[:, None, None]
    cm = float(np.median(c))                # the steady count (the last block may be short)
    gps = np.full(z.shape[1], float(current[0]) ** 2)
    if z.shape[1] > n_position and current[1] is not None:
        gps[n_position:] = float(current[1]) ** 2
    other = np.mean(np.diagonal(R, axis1=1, axis2=2), axis=0) - gps
    var = cm * np.array([noise_floor(z[:, j]) ** 2 for j in range(z.shape[1])]) - other

    def group(v, fallback):
        v = v[np.isfinite(v)]
        return float(np.sqrt(np.mean(v))) if v.size and np.mean(v) > 0 else fallback

    pos = group(var[:n_position], float(current[0]))
    vel = None if current[1] is None or z.shape[1] <= n_position else group(
        var[n_position:], float(current[1]))
    return pos, vel

"""Savitzky-Golay smoothing and differentiation of sampled signals (numpy only).

The same filter as :func:`scipy.signal.savgol_filter` with ``mode="interp"``: inside, the
least-squares polynomial of degree `polyorder` through each window of `window` samples,
evaluated (or differentiated) at the window's centre, which is a convolution; within half a
window of either end, the polynomial fitted to the first (last) window, evaluated at those
samples. Kept here because importing :mod:`scipy.signal` costs about a second, most of what
a small calibration takes (the result equals scipy's to rounding: ``tests/test_kinematics.py``).
"""

from __future__ import annotations

from math import factorial

import numpy as np

__all__ = ["savgol_filter"]


def _fit_matrix(positions: np.ndarray, polyorder: int) -> np.ndarray:
    """Least-squares polynomial coefficients (polyorder + 1, n) from n samples at positions."""
    vander = np.vander(positions, polyorder + 1, increasing=True)
    return np.linalg.pinv(vander)


def savgol_filter(x: np.ndarray, window: int, polyorder: int, deriv: int = 0,
                  delta: float = 1.0, axis: int = 0) -> np.ndarray:
    """Smoothed samples (or their `deriv`-th derivative) of `x` along `axis`.

    Parameters
    ----------
    x : array_like
        Samples; at least `window` along `axis`.
    window : int
        Odd number of samples per polynomial fit.
    polyorder : int
        Degree of the polynomial, below `window`.
    deriv : int
        Order of the derivative (0: smoothing).
    delta : float
        Sample spacing [s], for derivatives.
    axis : int
        Axis of the samples.
    """
    x = np.moveaxis(np.asarray(x, dtype=float), axis, 0)
    n = x.shape[0]
    if window % 2 != 1 or window < 1 or polyorder >= window or n < window:
        raise ValueError(f"window must be odd, above polyorder={polyorder} and at most the "
                         f"{n} samples, got {window}")
    half = window // 2
    scale = factorial(deriv) / delta**deriv
    pos = np.arange(-half, half + 1, dtype=float)
    fit = _fit_matrix(pos, polyorder)            # coefficients from the window's samples
    weights = fit[deriv] * scale                 # the derivative at the centre
    flat = x.reshape(n, -1)
    out = np.empty_like(flat)
    # interior: y[k] = sum_j w[j] x[k - half + j]
    windows = np.lib.stride_tricks.sliding_window_view(flat, window, axis=0)
    out[half:n - half] = windows @ weights
    # ends: the polynomial of the first (last) window at its first (last) half samples
    deriv_poly = np.polynomial.polynomial.polyder(np.eye(polyorder + 1), deriv) \
        if deriv else np.eye(polyorder + 1)
    for rows, at in ((slice(0, window), pos[:half]), (slice(n - window, n), pos[half + 1:])):
        coef = fit @ flat[rows]                                      # (polyorder + 1, m)
        vals = np.vander(at, deriv_poly.shape[0], increasing=True) @ deriv_poly @ coef
        if rows.start == 0:
            out[:half] = vals * scale
        else:
            out[n - half:] = vals * scale
    return np.moveaxis(out.reshape(x.shape), 0, axis)

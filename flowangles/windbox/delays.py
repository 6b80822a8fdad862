"""Recording delays of the wind-box pressures: how a record is shifted, and whether a
likelihood profile holds a delay.

:func:`advance_signal` undoes a delay by moving the signal and not the noise: the record is
split into its smooth part (Savitzky-Golay, cubic over about 1 s) and the rest, and only the
smooth part is moved. Moving the whole record re-pairs the pressure's white noise with the GPS
noise at the fixes at every sample of shift (the profile turns rough), and at a fraction of a
sample the interpolation averages two noise samples: less noise, and coloured, which a
likelihood rewards as if the delay fitted better (on a delay-free 25 Hz wind box it put a
0.09 s delay 60 log-likelihood units above none). With the noise held in place the profile is
smooth, at any delay.

A profile of the filter's log-likelihood over whole-sample delays of one pressure has two
parts: the smooth rise and fall of a delay the signal holds, and a roughness: each shift by a
sample pairs the pressure's white noise at the GPS fixes with other GPS noise, which moves the
log-likelihood by a random amount (about ``sqrt(K rho)``, ``K`` fixes, ``rho`` the pressure's
share of the velocity innovation variance: tens of units on a 700 s box). Picking the best grid
point picks that noise. :func:`delay_test` fits a parabola to the whole profile by least squares
instead, so that the roughness is averaged and measured by the scatter about the fit; the delay
is the vertex, its variance the curvature's (``1 / (-2 a)``, the likelihood's information) plus
the regression's, and it counts only when its rise above zero delay passes the chi-square(1)
test at `confidence` and stands above the regression's standard deviation of that rise by the
normal quantile of the same confidence. Arrays in, a result out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from flowangles.model.savitzky_golay import savgol_filter

__all__ = ["DelayTest", "advance_signal", "delay_test"]

SMOOTH_WINDOW_S = 1.0
"""Window of the cubic Savitzky-Golay smoothing that separates a pressure's signal from its
white noise [s] (at least 9 samples): flat to about 1 Hz, where a wind box's flow angles live."""


def advance_signal(t: np.ndarray, y: np.ndarray, tau: float,
                   window_s: float = SMOOTH_WINDOW_S) -> np.ndarray:
    """The record `y` at times `t` [s] with a delay `tau` [s] undone in its signal alone:
    ``y + s(t + tau) - s(t)``, ``s`` the smooth part of `y` (held beyond the record's ends);
    the white noise stays where it was recorded."""
    if tau == 0.0:
        return np.asarray(y, dtype=float)
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    dt = float(np.median(np.diff(t)))
    n = max(9, int(round(window_s / dt)) | 1)
    if y.size < n:
        raise ValueError(f"a record of {y.size} samples is shorter than the {n}-sample "
                         "smoothing window of the delay")
    s = savgol_filter(y, n, 3)
    return y + np.interp(t + tau, t, s) - s


@dataclass(frozen=True)
class DelayTest:
    """Outcome of :func:`delay_test`: the delay [s] and its std (NaN without a peak), whether
    the peak lies beyond the grid (``on_edge``), the likelihood-ratio statistic ``lr`` of the
    fitted peak against zero delay, the regression std of half of it (``rise_std``), the
    scatter of the profile about the parabola and whether the delay is significant."""

    tau: float
    std: float
    on_edge: bool
    lr: float
    rise_std: float
    scatter: float
    significant: bool


def delay_test(tau: np.ndarray, loglik: np.ndarray, confidence: float = 0.999) -> DelayTest:
    """Delay from a log-likelihood profile and whether the data hold it.

    Parameters
    ----------
    tau : ndarray, shape (n,)
        Increasing delays [s], n >= 4, zero within their range.
    loglik : ndarray, shape (n,)
        Log-likelihood at each.
    confidence : float
        Of the chi-square and of the roughness test, in (0, 1).

    Returns
    -------
    DelayTest
    """
    tau = np.asarray(tau, dtype=float)
    ll = np.asarray(loglik, dtype=float)
    if tau.ndim != 1 or tau.size < 4 or ll.shape != tau.shape or np.any(np.diff(tau) <= 0):
        raise ValueError(f"tau and loglik must be >= 4 increasing delays and their "
                         f"log-likelihoods, got shapes {tau.shape}, {ll.shape}")
    if not (tau[0] <= 0.0 <= tau[-1]):
        raise ValueError(f"the delays must include zero in their range, got {tau[0]:g} to "
                         f"{tau[-1]:g} s")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    scale = float(np.max(np.abs(tau))) or 1.0
    x = tau / scale
    X = np.stack([x * x, x, np.ones_like(x)], axis=1)
    coef, *_ = np.linalg.lstsq(X, ll, rcond=None)
    a, b, _ = coef
    resid = ll - X @ coef
    dof = max(1, tau.size - 3)
    scatter = float(np.sqrt(resid @ resid / dof))
    cov = scatter**2 * np.linalg.inv(X.T @ X)
    j = int(np.argmax(ll))
    if a >= 0:
        return DelayTest(float(tau[j]), float("nan"), j in (0, tau.size - 1), 0.0,
                         float("nan"), scatter, False)
    v = -b / (2 * a)
    on_edge = not (x[0] <= v <= x[-1])
    v = float(np.clip(v, x[0], x[-1]))
    rise = a * v * v + b * v            # fitted peak minus fitted value at zero delay
    g = np.array([v * v, v, 0.0])
    rise_std = float(np.sqrt(g @ cov @ g))
    d = np.array([b / (2 * a * a), -1.0 / (2 * a), 0.0])        # d vertex / d (a, b, c)
    var = (-1.0 / (2 * a) + (0.0 if on_edge else d @ cov @ d)) * scale**2
    significant = bool(2 * rise > stats.chi2.ppf(confidence, 1)
                       and rise > stats.norm.ppf(confidence) * rise_std)
    return DelayTest(v * scale, float(np.sqrt(var)), on_edge, float(2 * rise), rise_std,
                     scatter, significant)

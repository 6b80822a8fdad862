"""The factors on the wind-box filter's noise and standard deviations.

:data:`DRIFT_SCALES` and :data:`VELOCITY_PSD_SCALES` (the factors on the Gauss-Markov drives
and on the unmodelled velocity noise among which the likelihood chooses), :data:`STD_FACTORS`
(measured factors on the smoother's standard deviations, :func:`std_factors` those of a box)
and :func:`gps_block` (GPS fixes per filter step). Re-exported by
:mod:`flowangles.windbox.calibration`.
"""

from __future__ import annotations

import numpy as np

from flowangles.windbox.airdata_navigation import NavInputs

__all__ = ["DRIFT_SCALES", "STD_FACTORS", "VELOCITY_PSD_SCALES", "gps_block", "std_factors"]

DRIFT_SCALES = (1.0, 0.1, 0.01)
"""Factors on the Gauss-Markov drives of
:data:`~flowangles.windbox.config.DEFAULT_STATE_NOISE` among which the data choose (by the
filter's log-likelihood in :func:`~flowangles.windbox.calibration.calibrate_windbox`): the
defaults let the wind wander by about 0.1 m/s over a box, as real air does; in calm air the
likelihood prefers less, and the default's std would be about twice the errors."""

VELOCITY_PSD_SCALES = (1.0, 0.1, 0.01)
"""Factors on ``WindboxConfig.velocity_psd`` (the unmodelled white velocity noise of the
air-data navigation: turbulence, model error) among which the data choose, jointly with
:data:`DRIFT_SCALES` (issue 14): the default 1e-3 m^2/s is 8 times the recorded inputs'
own velocity noise at 20 Hz (attitude 5e-4 rad at 100 m/s: 1.3e-4 m^2/s) and 40 times at
100 Hz; in calm air it made the wind's std 1.4 times its error and the likelihood gains
10-18 from a tenth of it."""

STD_FACTORS = {
    "gps_slower": {"C_A1": 1.10, "C_B0": 1.15, "wind_d": 1.08},
    "gps_every_sample": {"C_A0": 1.47, "C_A1": 1.49, "C_B0": 1.30, "C_B1": 1.29, "C_p0": 1.44,
                         "C_p1": 1.90, "wind_d": 1.47},
    "gps_averaged": {"C_A0": 1.11, "C_A1": 1.20, "C_B0": 1.12, "C_B1": 1.10, "C_p0": 1.24,
                     "C_p1": 1.66, "wind_d": 1.24}}
"""Measured factors on the smoother's standard deviations of the contract's parameters (each
box's; the combination follows; 1 for those not named): the RMS of (estimate - truth) / std
over the boxes of ``benchmarks/windbox_settings.py`` (6-DOF simulator), seeds 0-19, where it
lay beyond 1.05 -- pooled over noise 0.3x-5x, 10-100 Hz, GPS 1-10 Hz (``gps_slower``), and at
25 Hz with GPS at every sample (``gps_every_sample``, a box whose fixes are at least half its
samples: the recorded inputs' noise at a fix is then counted twice, in the velocity
measurement and in the position's process noise, and the filter is over-confident);
proven on seeds 20-39. ``gps_averaged``: the filter stepping on block averages of the fixes
(GPS at every sample, :func:`gps_block`; the per-fix filter's factors without it), measured
on seeds 0-39 of the 25 Hz setting (``benchmarks/windbox_settings.py --settings gps_every25
--seeds 40``; seeds 0-19 alone gave 1.19-1.92, 20-39 0.96-1.34: twenty boxes are too few),
proven on seeds 40-89. ``windbox.json`` states them."""


def std_factors(n_fixes: int, n_samples: int, block: int = 1) -> dict[str, float]:
    """The :data:`STD_FACTORS` of a box with `n_fixes` GPS fixes in `n_samples` samples whose
    filter steps at every `block`-th fix."""
    if block > 1:
        return dict(STD_FACTORS["gps_averaged"])
    return dict(STD_FACTORS["gps_every_sample" if 2 * n_fixes >= n_samples else "gps_slower"])


def gps_block(nav: NavInputs, step_hz: float | None) -> int:
    """Fixes per filter step: with GPS at (nearly) every sample (fixes at least 90 % of the
    samples) ``round(fix rate / step_hz)``, else 1."""
    n_fix = int(np.sum(np.all(np.isfinite(nav.gps), axis=1)))
    if step_hz is None or n_fix < 0.9 * nav.t.size or n_fix < 2:
        return 1
    rate = (n_fix - 1) / float(nav.t[-1] - nav.t[0])
    return max(1, int(round(rate / step_hz)))

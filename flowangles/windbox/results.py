"""Results of the wind-box calibration (:func:`flowangles.windbox.calibrate_windbox`) and
their ``windbox.json`` form (contract).

:class:`Estimate` (value, standard deviation, unit), :class:`DelayProfile` (log-likelihood
over a recording delay), :class:`ManeuverResult` (one wind box: smoothed and filtered
histories, innovations and their statistics) and :class:`WindboxResult` (the combination of
the boxes). Plain data; no file IO (see :mod:`flowangles.windbox.io`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.windbox.airdata_navigation import STATE_NAMES, STATE_UNITS

__all__ = ["PARAMETERS", "DelayProfile", "Estimate", "ManeuverResult", "WindboxResult",
           "innovation_summary"]

PARAMETERS = ("C_A0", "C_A1", "C_B0", "C_B1", "C_p0", "C_p1", "wind_n", "wind_e", "wind_d")
"""The contract's parameters of ``windbox.json`` (Eq. 11-12 and the wind)."""
_NAMES = STATE_NAMES[3:]
_UNITS = dict(zip(STATE_NAMES, STATE_UNITS, strict=True))


@dataclass(frozen=True)
class Estimate:
    """An estimate with its standard deviation and unit."""

    value: float
    std: float
    unit: str

    def to_dict(self) -> dict:
        return {"value": float(self.value), "std": float(self.std), "unit": self.unit}


@dataclass(frozen=True)
class DelayProfile:
    """Log-likelihood profile over the delay of ``channel`` (``pda`` or ``pdb``).

    ``values`` and ``stds`` (n, 17) are the estimates of the 17 non-position states at each
    delay of ``tau`` (n,) [s]; ``tau_best``/``tau_std`` from a parabola fitted to the whole
    profile (``tau_std`` NaN without a peak; ``on_edge`` when the peak lies beyond the grid).
    ``lr`` is the likelihood-ratio statistic of the fitted peak against zero delay; the delay
    is ``significant`` by :func:`flowangles.windbox.delays.delay_test` (otherwise the filter
    keeps the delay at zero and none is reported).
    """

    channel: str
    tau: np.ndarray
    loglik: np.ndarray
    values: np.ndarray
    stds: np.ndarray
    tau_best: float
    tau_std: float
    on_edge: bool
    lr: float = float("nan")
    significant: bool = True

    def coefficient(self, name: str) -> np.ndarray:
        """Values of one state over the grid, e.g. ``profile.coefficient("C_A1")``."""
        return self.values[:, _NAMES.index(name)]


@dataclass(frozen=True)
class ManeuverResult:
    """Result of one wind box.

    ``estimates`` holds the estimated non-position states (smoothed, mid-maneuver), ``fixed``
    those held at their start values (the pressure biases, unless estimated), ``covariance``
    the (17, 17) covariance in the order of ``STATE_NAMES[3:]`` (zero for fixed states). Time
    histories at the ``K`` GPS fixes ``t``: ``smoothed``/``smoothed_std`` and
    ``filtered``/``filtered_std`` (K, 20) of the total states of ``STATE_NAMES`` (c.g.
    position NED [m], then the 17), ``gps`` measured and
    ``gps_reconstructed`` antenna positions (K, 3), ``innovations`` and ``innovation_std``
    (K, m), ``nis`` (K,); ``fix_index`` (K,) the samples of ``t_data`` that hold the fixes. At
    the data rate ``t_data``: ``alpha``, ``beta`` [rad] from Eq. 12, ``vtas`` [m/s] and the c.g.
    ``velocity`` over ground (N, 3) with the final estimates, and ``nav_antenna`` (N, 3) the
    reconstructed antenna position, NED [m] (the air-data navigation with the smoothed
    corrections, which are interpolated between fixes; at the fixes ``gps_reconstructed``).
    ``noise``: the white-noise standard deviations the filter used (``source`` says whether
    from the data or declared): ``pda``, ``pdb``, ``pdyn`` [Pa], ``vtas`` [m/s], ``oat`` [K],
    ``attitude`` [rad], ``gps_position`` [m], ``gps_velocity`` [m/s], ``drift_scale`` the factor
    on the Gauss-Markov drives the likelihood chose (``drift_loglik`` per factor, at the
    chosen velocity noise), ``velocity_psd`` [m^2/s] the unmodelled velocity noise chosen
    with it (``velocity_psd_loglik`` per factor of the default, at the chosen drift),
    ``std_factors`` the measured factors its std carry (:data:`flowangles.windbox.STD_FACTORS`).
    """

    name: str
    estimates: dict[str, Estimate]
    fixed: dict[str, float]
    covariance: np.ndarray
    t: np.ndarray
    smoothed: np.ndarray
    smoothed_std: np.ndarray
    filtered: np.ndarray
    filtered_std: np.ndarray
    gps: np.ndarray
    gps_reconstructed: np.ndarray
    innovations: np.ndarray
    innovation_std: np.ndarray
    nis: np.ndarray
    nis_statistics: dict
    whiteness: dict
    loglik: float
    t_data: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    vtas: np.ndarray
    velocity: np.ndarray
    nav_antenna: np.ndarray
    fix_index: np.ndarray
    tau_alpha: float
    tau_beta: float
    profiles: tuple[DelayProfile, ...]
    heading_change_deg: float
    passes: int
    success: bool
    message: str
    noise: dict | None = None

    @property
    def parameters(self) -> dict[str, Estimate]:
        """The contract's parameters (C_A0 ... C_p1, wind_n/e/d)."""
        return {k: self.estimates[k] for k in PARAMETERS}


@dataclass(frozen=True)
class WindboxResult:
    """Combined result of :func:`calibrate_windbox`.

    ``parameters``: information-weighted combination over the wind boxes of C_A0 ... C_p1 and
    the average wind; ``covariance`` (6, 6) of the coefficients; ``consistency`` per group
    (``coefficients``, ``wind``) the chi-square of the boxes' deviations from the combination,
    its degrees of freedom and p-value; ``k_alpha``/``k_beta`` = 1/C_A1, 1/C_B1 [1/deg] for the
    comparison with the output error method.
    """

    parameters: dict[str, Estimate]
    covariance: np.ndarray
    maneuvers: tuple[ManeuverResult, ...]
    consistency: dict
    k_alpha: Estimate
    k_beta: Estimate
    success: bool
    message: str

    def to_windbox_json(self) -> dict:
        """The ``windbox.json`` dict of the contract (plain Python types)."""
        def man(m: ManeuverResult) -> dict:
            return {"name": m.name,
                    "parameters": {k: e.to_dict() for k, e in m.parameters.items()},
                    "states": {k: e.to_dict() for k, e in m.estimates.items()
                               if k not in PARAMETERS},
                    "fixed": {k: {"value": v, "unit": _UNITS[k]} for k, v in m.fixed.items()},
                    "time_delays": {"tau_alpha": m.tau_alpha, "tau_beta": m.tau_beta},
                    "delay_profiles": [
                        {"channel": p.channel, "tau": p.tau.tolist(), "loglik": p.loglik.tolist(),
                         "C_A1" if p.channel == "pda" else "C_B1":
                             p.coefficient("C_A1" if p.channel == "pda" else "C_B1").tolist(),
                         "tau_best": p.tau_best, "tau_std": p.tau_std, "on_edge": p.on_edge,
                         "lr": p.lr, "significant": p.significant}
                        for p in m.profiles],
                    "innovations": innovation_summary(m),
                    "heading_change_deg": m.heading_change_deg, "passes": m.passes,
                    "n_fixes": int(m.t.size), "noise": m.noise,
                    "success": m.success, "message": m.message}
        return {"parameters": {k: e.to_dict() for k, e in self.parameters.items()},
                "maneuvers": [man(m) for m in self.maneuvers],
                "innovations": {m.name: innovation_summary(m) for m in self.maneuvers},
                "cross_check": {"K_alpha": self.k_alpha.to_dict(),
                                "K_beta": self.k_beta.to_dict()},
                "consistency": self.consistency,
                "success": self.success, "message": self.message}


def innovation_summary(m: ManeuverResult) -> dict:
    """NIS, whiteness, rms and log-likelihood of a box's innovations (plain types)."""
    w = m.whiteness
    return {"nis": {k: m.nis_statistics[k] for k in
                    ("mean", "lower", "upper", "expected", "n_steps", "fraction_outside",
                     "consistent")},
            "whiteness": {"bound": w["bound"], "fraction_outside": w["fraction_outside"],
                          "allowed_fraction": w["allowed_fraction"], "white": w["white"]},
            "rms": np.sqrt(np.nanmean(m.innovations**2, axis=0)).tolist(),
            "loglik": m.loglik}

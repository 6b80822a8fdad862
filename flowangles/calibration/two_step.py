"""The two-step method: flight-path reconstruction by Kalman filter and smoother, then Eq. 5.

Step 1 (:mod:`flowangles.calibration.two_step_filter`): per maneuver, the kinematic equations
driven by the measured IMU signals, their noise as process noise, the recorded attitude, true
airspeed and GPS velocities as measurements, a Rauch-Tung-Striebel smoother: the flow angles at the
probe over the whole maneuver, with the accelerometer and gyro biases and the wind.

Step 2: Eq. 5 fitted to the smoothed flow angles by least squares (all maneuvers at once)::

    pda = K_alpha * pdyn(t - tau_q) * alpha_deg(t - tau_alpha) + bias_pda       # Eq. 5
    pdb = K_beta  * pdyn(t - tau_q) * beta_deg(t - tau_beta)  + bias_pdb

with the maximum-likelihood estimator of :mod:`flowangles.estimation.output_error` (residual
variances by relaxation, delays by interpolation, K per Mach band optional), whose standard
deviations are corrected for coloured residuals (Morelli & Klein): the errors of the smoothed flow
angles are correlated in time and show in the residuals, the white-residual Cramer-Rao bound would
not cover them. The accelerometer (and gyro) biases come from step 1, information-weighted over
the maneuvers. Output error ignores the IMU noise (it integrates it into the states); the
smoother weighs it against the measurements.

:func:`two_step_calibrate` takes the same maneuvers and :class:`~flowangles.calibration.calibrator.
CalibrationConfig` as :func:`flowangles.calibration.calibrator.calibrate` and returns a
:class:`TwoStepResult` whose :meth:`~TwoStepResult.to_estimates_json` has the format of
``estimates.json``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from scipy import stats
from scipy.signal import savgol_filter

from flowangles.calibration.calibrator import DEFAULT_PROBE, CalibrationConfig, corrected_channels
from flowangles.calibration.checks import mach_of, vector3
from flowangles.calibration.estimates_json import estimates_document
from flowangles.calibration.fit_result import ManeuverFit
from flowangles.calibration.two_step_filter import (
    FlightPathEstimate,
    FlightPathFilterConfig,
    reconstruct_flight_path,
)
from flowangles.calibration.two_step_fit import Eq5Model, fit_covariance, pdyn_rate_noise
from flowangles.estimation.output_error import estimate_output_error
from flowangles.estimation.residual_analysis import noise_floor
from flowangles.model.fpr_layout import band_name, unit_of
from flowangles.model.probe import DEG

__all__ = ["STD_FACTORS", "STEP1_PARAMETERS", "STEP2_PARAMETERS", "TwoStepResult",
           "two_step_calibrate"]

STEP2_PARAMETERS = ("K_alpha", "K_beta", "bias_pda", "bias_pdb", "tau_alpha", "tau_beta",
                    "tau_q")
"""Parameters of Eq. 5 fitted in the second step."""
STEP1_PARAMETERS = ("bias_ax", "bias_ay", "bias_az", "bias_p", "bias_q", "bias_r")
"""IMU biases estimated by the flight-path smoother (first step)."""
_BOUNDS = {"K_": (1e-3, 1.0), "tau_": (-0.5, 0.5)}
STD_FACTORS = {"K_beta": 1.17}
"""Measured factors on the std of these parameters (the others 1): the RMS of
(estimate - truth) / std over seeds 100-139 of the simulator's small campaign (GPS in every
maneuver, still air, noise from the data) pooled over the sensor noise at 0.3x, 1x and 5x
(``benchmarks/calibration_honest_std.py --method two-step --first-seed 100 --seeds 40 --noise
N``), where outside 0.9-1.1 without a factor: K_beta 1.19 / 1.21 / 1.12 (the smoothed
sideslip's errors, not fully held by the propagation). bias_pdb, 0.78 / 0.73 / 0.74 there,
carries none: a factor 0.75 from those seeds failed on the held-out seeds 300-349 (1.57 and
1.48 at 0.3x and 1x, 1.18 and 1.11 without it; its errors are heavy-tailed). Since issue 14's
fourth session the noseboom position error is undone with V of the corrected pdyn (a K floor
of 2e-5 gone) and the tau_q std counts the pdyn noise in its sensitivity
(:func:`~flowangles.calibration.two_step_fit.fit_covariance`), so tau_q (1.0 / 1.0 / 0.75),
bias_ax and bias_az need none (they had 2.27, 1.17, 1.20).
Proven on seeds 300-349. ``estimates.json`` states them."""


@dataclass(frozen=True, kw_only=True)
class TwoStepResult(ManeuverFit):
    """Result of :func:`two_step_calibrate`, shaped like
    :class:`~flowangles.calibration.calibrator.CalibrationResult`.

    Attributes
    ----------
    estimation : OutputErrorResult
        The Eq. 5 fit (second step) over the shared parameters.
    estimated : tuple of str
        Parameters of the fit that were estimated (Mach bands expanded).
    flight_paths : tuple of FlightPathEstimate
        First step, per maneuver.
    imu_biases : dict of str to (float, float)
        Step-1 IMU biases (value, std) combined over the maneuvers (information weighted),
        those of ``config.estimate`` only; ``imu_consistency`` the chi-square of the maneuvers'
        scatter about the combination with its degrees of freedom and p-value.
    std_parts : dict of str to ndarray
        Standard deviations of the estimated Eq. 5 parameters: ``propagated`` (the smoother's
        errors and the pressure noise), ``residuals`` (Morelli & Klein), ``cramer_rao``; the
        ``std`` of ``estimation`` is the larger of the first two (in its ``std_parts`` as
        ``residual_colour`` and ``input_noise``).
    imu_noise : dict of str to float
        White noise of ``ax`` ... ``r`` the first step took as process noise [SI] (RMS over
        the maneuvers; from the data unless ``filter_config.noise_from_data`` is off).
    maneuver_names, outputs, t, segments, measured, manufacturer, mach, reconstructed,
    per_maneuver, mach_bands
        As in CalibrationResult (``reconstructed``: the smoothed ``alpha``, ``beta`` [rad],
        ``alpha_std``, ``beta_std``, ``vtas`` [m/s], ``phi``, ``theta``, ``psi`` [rad]).
    """

    flight_paths: tuple[FlightPathEstimate, ...]
    imu_biases: dict
    imu_consistency: dict
    std_parts: dict
    imu_noise: dict

    def value(self, name: str) -> float:
        """Estimate of a parameter (Eq. 5's, or a step-1 IMU bias)."""
        if name in self.imu_biases:
            return float(self.imu_biases[name][0])
        return float(self.estimation.params[self._index(name)])

    def std(self, name: str) -> float:
        """Standard deviation of a parameter (coloured-residual corrected for Eq. 5's)."""
        if name in self.imu_biases:
            return float(self.imu_biases[name][1])
        return float(self.estimation.std[self._index(name)])

    def to_estimates_json(self) -> dict:
        """``estimates.json`` content: the format of CalibrationResult's, plus ``method`` and
        ``flight_path`` (step 1 per maneuver: IMU biases and wind with std, noise, NIS)."""
        doc = estimates_document(self)
        for n, (v, s) in self.imu_biases.items():
            doc["parameters"][n] = {"value": v, "std": s, "std_cr": s, "unit": unit_of(n),
                                    "from": "flight-path smoother (step 1)"}
        doc["method"] = "two-step"
        doc["std_factors"] = {
            **{n: f for n, f in STD_FACTORS.items()
               if n in self.imu_biases or n in self.estimated},
            "explanation": "the std of these parameters is the larger of the propagated and "
                           "the residual one (fit.std_parts, without the factor) times the "
                           "factor, measured as the RMS of (estimate - truth)/std over "
                           "simulated campaigns at 0.3x to 5x the sensor noise "
                           "(benchmarks/calibration_honest_std.py --method two-step); 1 for "
                           "the parameters not named"}
        doc["fit"]["std_parts"] = {k: [float(x) for x in v] for k, v in self.std_parts.items()}
        doc["flight_path"] = {
            "consistency": dict(self.imu_consistency),
            "maneuvers": [{
                "name": fp.name,
                "parameters": {n: {"value": v, "std": float(np.sqrt(fp.covariance[i, i])),
                                   "unit": unit_of(n)}
                               for i, (n, v) in enumerate(fp.parameters.items())},
                "noise_std": dict(fp.noise_std),
                "process_noise_std": dict(fp.process_noise_std),
                "noise_source": fp.noise_source,
                "nis": {k: fp.nis_statistics[k] for k in ("mean", "lower", "upper",
                                                           "expected", "consistent")},
                "alpha_std_deg": float(np.degrees(np.median(fp.alpha_std))),
                "beta_std_deg": float(np.degrees(np.median(fp.beta_std)))}
                for fp in self.flight_paths]}
        return doc


def _window(t: np.ndarray, window_s: float) -> int:
    """Samples of the Savitzky-Golay window over `window_s` [s] (odd; below 5: no smoothing)."""
    dt = float(np.median(np.diff(t)))
    return min(int(round(window_s / dt)) | 1, t.size if t.size % 2 else t.size - 1)


def _smooth(x: np.ndarray, t: np.ndarray, window_s: float) -> np.ndarray:
    win = _window(t, window_s)
    return savgol_filter(x, win, 3) if win >= 5 else x


def _pdyn_rate_var(items, theta, names, method, window_s) -> np.ndarray:
    """Per sample, the variance of the tau_q sensitivity's pdyn-noise part (Pa^2/s^2): each
    maneuver's pdyn noise from its second differences, through the smoothing and the delay
    derivative (:func:`~flowangles.calibration.two_step_fit.pdyn_rate_noise`)."""
    tau = float(theta[names.index("tau_q")]) if "tau_q" in names else 0.0
    out = []
    for _, ch in items:
        t = np.asarray(ch["t"], float)
        sig = noise_floor(np.asarray(ch["pdyn"], float))
        v = pdyn_rate_noise(sig, float(np.median(np.diff(t))), _window(t, window_s), tau,
                            method) if np.isfinite(sig) else 0.0
        out.append(np.full(t.size, v))
    return np.concatenate(out)


def _combine(fps, names):
    """Information-weighted combination of step-1 constants over the maneuvers."""
    xs, infos = [], []
    for fp in fps:
        keys = list(fp.parameters)
        idx = [keys.index(n) for n in names]
        xs.append(np.array([fp.parameters[n] for n in names]))
        infos.append(np.linalg.inv(fp.covariance[np.ix_(idx, idx)]))
    cov = np.linalg.inv(np.sum(infos, axis=0))
    x = cov @ np.sum([i @ v for i, v in zip(infos, xs, strict=True)], axis=0)
    chi2 = float(sum((v - x) @ i @ (v - x) for i, v in zip(infos, xs, strict=True)))
    dof = len(names) * (len(fps) - 1)
    p = float(stats.chi2.sf(chi2, dof)) if dof else float("nan")
    out = {n: (float(x[i]), float(np.sqrt(cov[i, i]))) for i, n in enumerate(names)}
    return out, {"names": list(names), "chi2": chi2, "dof": dof, "p_value": p}


def _check(config: CalibrationConfig, items) -> tuple:
    if not isinstance(config, CalibrationConfig):
        raise ValueError(f"config must be a CalibrationConfig, got {type(config).__name__}")
    if config.gps_antenna_m is None:
        raise ValueError("config.gps_antenna_m is needed: the two-step method measures the "
                         "GPS velocities at the antenna")
    if config.biases_per_maneuver:
        raise ValueError("config.biases_per_maneuver is not offered by the two-step method")
    estimate = tuple(config.estimate) if config.estimate is not None else DEFAULT_PROBE
    bad = [p for p in estimate if p not in STEP2_PARAMETERS + STEP1_PARAMETERS]
    if bad:
        raise ValueError(f"estimate: the two-step method estimates {STEP2_PARAMETERS} (Eq. 5) "
                         f"and {STEP1_PARAMETERS} (flight path); got {bad}")
    if not {"K_alpha", "K_beta"} & set(estimate):
        raise ValueError(f"estimate must include K_alpha or K_beta, got {estimate}")
    if not items:
        raise ValueError("maneuvers must hold at least one maneuver, got none")
    for n, ch in items:
        if not isinstance(ch, Mapping) or "t" not in ch:
            raise ValueError(f"maneuver {n!r} must be a mapping of channels with 't', got "
                             f"{type(ch).__name__}")
        t = np.asarray(ch["t"], dtype=float)
        for c in ("pda", "pdb", "pdyn"):
            if c not in ch:
                raise ValueError(f"maneuver {n!r}: channel {c!r} is missing; the two-step "
                                 "method fits Eq. 5 to pda, pdb and pdyn (vanes not offered)")
            a = np.asarray(ch[c], dtype=float)
            if a.shape != t.shape or not np.all(np.isfinite(a)):
                raise ValueError(f"maneuver {n!r}: channel {c!r} must hold {t.size} finite "
                                 f"samples like 't', got shape {a.shape}")
        if t.size < 2 or t[-1] - t[0] < config.min_duration_s:
            raise ValueError(f"maneuver {n!r}: {t[-1] - t[0] if t.size > 1 else 0:.1f} s long,"
                             f" shorter than min_duration_s={config.min_duration_s:g} s")
    return estimate, vector3("probe_position_m", config.probe_position_m), vector3(
        "imu_position_m", config.imu_position_m), vector3("gps_antenna_m", config.gps_antenna_m)


def _bound_note(est) -> str:
    """What the message says of free parameters held at a bound: their std is the
    linearised one at the bound, not a confidence interval (the likelihood's optimum lies
    beyond, its errors are clipped by the bound: tau_q at 5x noise, RMS z 0.71 over seeds
    300-349, issue 14)."""
    held = [f"{n} = {v:.4g}" for n, v, b in zip(est.names, est.params, est.at_bound,
                                                 strict=True) if b]
    if not held:
        return ""
    return (f"; held at a bound: {', '.join(held)} (its std is not a confidence interval: "
            "the likelihood's optimum lies beyond the bound)")


def two_step_calibrate(maneuvers, config: CalibrationConfig,
                       filter_config: FlightPathFilterConfig | None = None) -> TwoStepResult:
    """Calibrate the five-hole probe by the two-step method (smoother, then Eq. 5).

    Parameters
    ----------
    maneuvers : mapping of str to mapping, or sequence of mappings
        Per maneuver its channels (contract names, SI): ``t, ax..az, p..r, phi, theta, psi,
        gps_vn, gps_ve, gps_vd`` (NaN between fixes, or held with a ``gps_time`` key),
        ``pda, pdb, pdyn``, ``vtas`` (recommended: makes the wind observable), ``mach`` or
        ``pst`` for Mach bands. A sequence is named ``m0, m1, ...``.
    config : CalibrationConfig
        Geometry (``gps_antenna_m`` required), start values, ``estimate`` (of
        :data:`STEP2_PARAMETERS` and :data:`STEP1_PARAMETERS`; default the contract's),
        ``bounds``, ``mach_bands``, ``still_air`` (wind held at zero), ``delay_method``,
        ``delay_margin_s``, ``pdyn_smoothing_s``, ``pst_nb_position_error``, ``colored``,
        ``max_iter``, ``min_duration_s`` as for :func:`flowangles.calibration.calibrator.calibrate`.
    filter_config : FlightPathFilterConfig, optional
        Noise model of the first step; without it the defaults, with the IMU noise of
        ``config.imu_noise`` where given (the largest of the three axes). With its
        ``noise_from_data`` (the default) these are only the levels the data's own estimates
        fall back on (:func:`~flowangles.calibration.two_step_filter.reconstruct_flight_path`).

    Returns
    -------
    TwoStepResult
    """
    items = list(maneuvers.items()) if isinstance(maneuvers, Mapping) else [
        (f"m{i}", m) for i, m in enumerate(maneuvers)]
    estimate, probe, imu, gps = _check(config, items)
    fcfg = filter_config or FlightPathFilterConfig()
    noise = getattr(config, "imu_noise", None)
    if filter_config is None and noise:
        acc = [float(noise[c]) for c in ("ax", "ay", "az") if c in noise]
        gyr = [float(noise[c]) for c in ("p", "q", "r") if c in noise]
        fcfg = replace(fcfg, sigma_accel=max(acc) if acc else fcfg.sigma_accel,
                       sigma_gyro=max(gyr) if gyr else fcfg.sigma_gyro)
    if config.still_air:
        fcfg = replace(fcfg, wind_std=(0.0, 0.0, 0.0))
    items = [(n, {k: np.asarray(v) for k, v in m.items()}) for n, m in items]
    items = [(n, corrected_channels(n, m, config)) for n, m in items]   # as calibrate's
    lengths = [np.size(ch["t"]) for _, ch in items]
    starts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(int)
    segments = tuple((int(a), int(a + n)) for a, n in zip(starts, lengths, strict=True))
    t = np.concatenate([np.asarray(ch["t"], float) for _, ch in items])
    mach = [mach_of(n, ch, required=config.mach_bands is not None) for n, ch in items]
    band = (np.concatenate([np.searchsorted(np.asarray(config.mach_bands, float), m,
                                            side="right") for m in mach])
            if config.mach_bands is not None else np.zeros(t.size, int))
    names, free = [], []
    for p in STEP2_PARAMETERS:
        est = p in estimate
        if p in ("K_alpha", "K_beta") and config.mach_bands is not None and est:
            for b in range(len(config.mach_bands) + 1):
                if not np.any(band == b):
                    raise ValueError(f"mach_bands: band {b + 1} holds no sample, too few for "
                                     f"{p}; choose band edges within the Mach range flown")
                names.append(band_name(p, b))
                free.append(True)
        elif est or not p.startswith("tau_") or p in config.start:
            names.append(p)
            free.append(est)
    start = {"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg,
             **dict(config.start)}
    theta0 = np.array([start.get(n, start.get(n.split("_mach")[0], 0.0)) for n in names],
                      dtype=float)
    lo, hi = np.full(len(names), -np.inf), np.full(len(names), np.inf)
    for i, n in enumerate(names):
        for prefix, (a, b) in _BOUNDS.items():
            if n.startswith(prefix):
                lo[i], hi[i] = a, b
        key = n if n in config.bounds else n.split("_mach")[0]
        if key in config.bounds:
            lo[i], hi[i] = (float(x) for x in config.bounds[key])
        if n.startswith("tau_") and max(abs(lo[i]), abs(hi[i])) > config.delay_margin_s:
            raise ValueError(f"bounds of {n!r} ({lo[i]:g}, {hi[i]:g}) s reach beyond "
                             f"delay_margin_s={config.delay_margin_s:g} s")
    fps = tuple(reconstruct_flight_path(ch, name=n, probe_position_m=probe, imu_position_m=imu,
                                        gps_antenna_m=gps, config=fcfg) for n, ch in items)
    z = np.stack([np.concatenate([np.asarray(ch[c], float) for _, ch in items])
                  for c in ("pda", "pdb")], axis=1)
    delayed = [any(n in names for n in (f"tau_{a}", "tau_q")) for a in ("alpha", "beta")]
    for j, d in enumerate(delayed):
        if d:
            for a, b in segments:
                edge = (t[a:b] < t[a] + config.delay_margin_s) | (
                    t[a:b] > t[b - 1] - config.delay_margin_s)
                z[a:b, j][edge] = np.nan
    pdyn = np.concatenate([_smooth(np.asarray(ch["pdyn"], float), fp.t, config.pdyn_smoothing_s)
                           for (_, ch), fp in zip(items, fps, strict=True)])
    alpha = np.concatenate([fp.alpha for fp in fps]) / DEG
    beta = np.concatenate([fp.beta for fp in fps]) / DEG
    model = Eq5Model(t, starts, alpha, beta, pdyn, names, band, config.delay_method)
    theta0 = np.clip(theta0, lo, hi)
    est = estimate_output_error(model, z, theta0, names=names, free=np.array(free),
                                bounds=(lo, hi), segments=segments, colored=config.colored,
                                max_iter=config.max_iter)
    rate_var = _pdyn_rate_var(items, est.params, names, config.delay_method,
                              config.pdyn_smoothing_s)
    cov, parts = fit_covariance(model, est, segments, fps, config.colored, rate_var)
    fac = np.array([STD_FACTORS.get(n, 1.0) for n in names])
    cov = cov * np.outer(fac, fac)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    full = {}
    for k, key in (("residuals", "residual_colour"), ("propagated", "input_noise")):
        full[key] = np.full(std.size, np.nan)
        full[key][est.free] = parts[k]
    est = replace(est, std=std, covariance=cov, correlation=corr, std_parts=full,
                  message=est.message + _bound_note(est))
    imu_names = tuple(p for p in STEP1_PARAMETERS if p in estimate)
    imu_b, cons = _combine(fps, imu_names) if imu_names else ({}, {})
    imu_b = {n: (v, s * STD_FACTORS.get(n, 1.0)) for n, (v, s) in imu_b.items()}
    rec = {k: np.concatenate([getattr(fp, k) for fp in fps]) for k in
           ("alpha", "beta", "alpha_std", "beta_std", "vtas")}
    eul = np.concatenate([fp.euler for fp in fps])
    rec.update(phi=eul[:, 0], theta=eul[:, 1], psi=eul[:, 2])
    return TwoStepResult(
        estimation=est, estimated=tuple(n for n, f in zip(names, free, strict=True) if f),
        flight_paths=fps, imu_biases=imu_b, imu_consistency=cons, std_parts=parts,
        imu_noise={c: float(np.sqrt(np.mean([fp.process_noise_std[c] ** 2 for fp in fps])))
                   for c in ("ax", "ay", "az", "p", "q", "r")},
        maneuver_names=tuple(n for n, _ in items), outputs=("pda", "pdb"), t=t,
        segments=segments, measured=z,
        manufacturer={"K_alpha": config.k_alpha_per_deg, "K_beta": config.k_beta_per_deg},
        mach=np.concatenate(mach), reconstructed=rec,
        mach_bands=None if config.mach_bands is None else tuple(config.mach_bands))

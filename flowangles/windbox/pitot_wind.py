"""Airspeed scale and offset and the wind from GPS and a pitot-static airspeed (no flow angles).

For an aircraft without a five-hole probe or vanes (a UAV's autopilot log): on circles,
loiters or a wind box, the air-relative velocity at the pitot is the GPS velocity less the
wind (the lever arms of the GPS antenna and of the pitot through the rates and attitude, when
they are recorded), and its magnitude is what the pitot-static system measures once
corrected:

* ``form="pdyn"`` (differential pressure ``pdyn``, static pressure ``pst`` and temperature
  ``oat`` recorded): the paper's Eq. 11, ``qc = C_p0 + (1 + C_p1) pdyn_m``, and the true
  airspeed ``a(oat) M(qc, pst)``;
* ``form="vtas"`` (an airspeed only): ``V = K_V vtas_m + V_0``.

The airspeed scale ``K_V`` (the corrected over the recorded true airspeed at the mean of the
data) is reported in both forms. The wind (north, east) is constant over a maneuver, or, with
``wind_drift``, a random walk (the long-correlation limit of a Gauss-Markov state) sampled at
knots ``wind_knot_s`` apart and linear between them; the vertical wind is taken as zero.

Sideslip (``sideslip``): ``"none"`` uses the airspeed magnitude alone, which does not depend
on the sideslip (no assumption); ``"zero"`` adds the pseudo-measurement ``beta = 0 +
sideslip_offset`` of a coordinated flight (PX4's wind estimator does the same), with
``"measured"`` the recorded ``beta`` channel takes the place of 0. The offset (an attitude
heading error looks the same) is determined only where the heading changes while the wind is
known: on a straight leg it trades off with the cross-track wind.

The fit is a Gauss-Newton weighted least squares over the GPS fixes (the other channels
interpolated onto the fix times) with the noise of each measurement estimated from its
residuals (relaxation, as in the output error method), weak priors that keep a degenerate
problem solvable (:data:`PRIORS`), and standard deviations that are the larger of the
Cramer-Rao bound with the airspeed's information scaled by the AR(1) long-run factor ``(1 +
phi) / (1 - phi)`` of its residuals (phi their correlation from fix to fix; at least the
white-noise bound) and a Bartlett-windowed sandwich over the
residual autocorrelation (Morelli & Klein): coloured residuals (turbulence, a drifting wind)
widen them. Observability: the heading coverage of the air-relative velocity (360 deg less the
largest gap between the directions flown), the heading change turned, the correlations of
the estimates and the condition of the scaled information matrix. The airspeed scale is
committed (``scale_committed``) only when the fit converged, the coverage reaches
``min_heading_coverage_deg`` and the std of ``K_V`` is below ``max_scale_std``; otherwise the
status is ``"not enough turning"``.

The options and the data at the fixes are in :mod:`flowangles.windbox.pitot_wind_data`, the
residuals and Jacobians in :mod:`flowangles.windbox.pitot_wind_model`; this module fits them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from flowangles.windbox.airdata_navigation import true_airspeed
from flowangles.windbox.pitot_wind_data import (
    FORMS,
    OFFSET_MODES,
    SIDESLIP_MODES,
    PitotWindConfig,
    PitotWindData,
    heading_coverage,
    pitot_wind_data,
)
from flowangles.windbox.pitot_wind_model import PRIORS, PitotWindProblem, stack_residuals
from flowangles.windbox.results import Estimate

__all__ = ["FORMS", "OFFSET_MODES", "PRIORS", "SIDESLIP_MODES", "PitotWindConfig",
           "PitotWindData", "PitotWindFit", "PitotWindResult", "calibrate_pitot_wind",
           "fit_pitot_wind", "heading_coverage", "pitot_wind_data"]

_UNITS = {"C_p0": "Pa", "C_p1": "-", "K_V": "-", "V_0": "m/s", "sideslip_offset_deg": "deg",
          "wind_n": "m/s", "wind_e": "m/s"}


@dataclass(frozen=True)
class PitotWindFit:
    """The fit of one or several maneuvers (shared scale, offset and sideslip offset; each
    maneuver its own wind).

    ``parameters``: the estimates (``C_p0``, ``C_p1`` in the pdyn form or ``V_0`` with
    ``K_V`` in the vtas form, ``K_V`` always, ``sideslip_offset_deg`` with a sideslip
    assumption, ``wind_n``, ``wind_e`` at the middle of the data); ``held`` the terms held and
    at what. ``names``/``covariance``/``correlation`` of the estimated vector (winds at their
    knots). ``wind`` (K, 2) at the fixes ``t``, ``residual_airspeed`` [m/s] and
    ``residual_sideslip`` [rad] at the fixes, ``airspeed`` the corrected pitot airspeed
    [m/s] and ``azimuth`` the direction of the air-relative velocity [rad] there.
    ``observability``: ``heading_coverage_deg``, ``heading_change_deg``, ``speed_spread``,
    ``condition``, ``max_corr_scale_wind`` and per
    term a ``terms`` entry (std and whether determined). ``status`` is ``"ok"``, ``"not
    enough turning"`` (also when the fit did not converge: that is then why, the message
    says both) or ``"not converged"``.
    """

    names: tuple[str, ...]
    form: str
    sideslip: str
    parameters: dict[str, Estimate]
    held: dict[str, float]
    covariance: np.ndarray
    correlation: np.ndarray
    noise: dict
    observability: dict
    t: np.ndarray
    wind: np.ndarray
    residual_airspeed: np.ndarray
    residual_sideslip: np.ndarray | None
    iterations: int
    success: bool
    scale_committed: bool
    status: str
    message: str
    maneuvers: tuple[str, ...] = field(default=())
    airspeed: np.ndarray | None = None
    azimuth: np.ndarray | None = None


@dataclass(frozen=True)
class PitotWindResult:
    """``combined``: all maneuvers fitted together; ``maneuvers``: each alone."""

    combined: PitotWindFit
    maneuvers: tuple[PitotWindFit, ...]

    @property
    def success(self) -> bool:
        return self.combined.success and self.combined.scale_committed


def _lag1(r: np.ndarray) -> float:
    """Autocorrelation of `r` at one sample (0 for fewer than 3)."""
    if r.size < 3:
        return 0.0
    x = r - r.mean()
    den = float(x @ x)
    return float(np.clip((x[1:] @ x[:-1]) / den, -0.99, 0.99)) if den > 0 else 0.0


def _first_zero(r: np.ndarray) -> int:
    """The first lag at which the autocorrelation of `r` is not positive."""
    n = r.size
    f = np.fft.rfft(r - r.mean(), 2 * n)
    ac = np.fft.irfft(f * np.conj(f))[:n]
    neg = np.flatnonzero(ac <= 0)
    return int(neg[0]) if neg.size else n


def _bartlett_middle(series: Sequence[tuple[np.ndarray, list[np.ndarray]]]) -> np.ndarray:
    """Sum over maneuvers of the Bartlett-windowed autocovariance of the scores ``g`` (K, p)
    (weighted residual times sensitivity, per fix), the window twice the latest lag at which
    one of the maneuver's residual series' autocorrelation first crosses zero."""
    mid = 0.0
    for g, resid in series:
        n = g.shape[0]
        first = max(_first_zero(r) for r in resid)
        span = int(np.clip(2 * first, 2, max(2, n // 2)))
        # sum_l w_l (C_l + C_l^T), C_l = sum_k g_{k+l} g_k^T, all lags at once by FFT
        f = np.fft.rfft(g, 2 * n, axis=0)
        lag = np.arange(1, span + 1)
        w = 1.0 - lag / (span + 1.0)
        # C_l[a, b] = (1/N) sum over the full spectrum of F_a conj(F_b) e^{2 pi i f l / N}
        # (N = 2n, zero-padded: no wrap), so sum_l w_l C_l is the spectrum against the
        # conjugate transform of the window; the half spectrum counts twice but at 0 and N/2
        kern = np.zeros(2 * n)
        kern[lag] = w
        ker = np.conj(np.fft.rfft(kern))
        ker[1:-1] *= 2.0
        c = np.einsum("fa,fb,f->ab", f, np.conj(f), ker).real / (2 * n)
        mid = mid + g.T @ g + c + c.T
    return mid


_RELAXATIONS = 8


def _gust_variance(residuals: Sequence[np.ndarray]) -> float:
    """Variance of the gusts across the airspeed [m^2/s^2]: twice that along it (isotropic
    turbulence), the airspeed residuals' variance less their white part (half the variance
    of their differences from fix to fix)."""
    total = np.mean(np.concatenate(residuals) ** 2)
    white = 0.5 * np.mean(np.concatenate([np.diff(r) for r in residuals]) ** 2)
    return float(2.0 * max(0.0, total - white))


def _cost(prob: PitotWindProblem, x: np.ndarray, sig_v: float, sig_b: float) -> float:
    try:
        r, _ = stack_residuals(prob.evaluate(x), sig_v, sig_b)
    except FloatingPointError:
        return np.inf
    return float(r @ r + np.sum(prob.prior(x)[0] ** 2))


def _gauss_newton(prob: PitotWindProblem, x: np.ndarray, sig_v: float, sig_b: float):
    """Gauss-Newton at fixed noise levels, the step halved while the cost rises:
    (x, iterations, converged, message)."""
    cfg = prob.cfg
    for it in range(1, cfg.max_iterations + 1):
        try:
            ev = prob.evaluate(x)
        except FloatingPointError as exc:
            return x, it, False, f"the iteration left the physical range ({exc})"
        r, j = stack_residuals(ev, sig_v, sig_b)
        pr, pj = prob.prior(x)
        a = j.T @ j + pj.T @ pj
        step = np.linalg.solve(a, -(j.T @ r + pj.T @ pr))
        cost = float(r @ r + pr @ pr)
        for _ in range(20):
            new = _cost(prob, x + step, sig_v, sig_b)
            if new <= cost * (1 + 1e-12):
                break
            step = 0.5 * step
        x = x + step
        z = np.abs(step) / np.sqrt(np.diag(np.linalg.inv(a)))
        # converged: the step below `tolerance` std, or, in the curved flat valley of a
        # degenerate problem (a straight leg), steps of a few hundredths of a std that
        # lower the cost by less than 0.01 (nothing, in chi-square units)
        if np.all(z <= cfg.tolerance) or (cost - new < 1e-2 and np.max(z) < 0.05):
            return x, it, True, ""
    return x, cfg.max_iterations, False, f"not converged in {cfg.max_iterations} iterations"


def fit_pitot_wind(data: Sequence[PitotWindData], cfg: PitotWindConfig | None = None
                   ) -> PitotWindFit:
    """Fit the airspeed correction and the wind to one or several maneuvers together.

    Raises
    ------
    ValueError
        Without data, with maneuvers of different airspeed forms, or a sideslip mode whose
        channels are missing (named).
    """
    data = list(data)
    cfg = cfg or PitotWindConfig()
    if not data:
        raise ValueError("fit_pitot_wind: no maneuver given")
    forms = {d.form for d in data}
    if len(forms) > 1:
        raise ValueError(f"maneuvers {[d.name for d in data]} record different airspeed forms "
                         f"{sorted(forms)}; fit them apart or map the same channels")
    rec = np.concatenate([d.recorded for d in data])
    spread = float(np.std(rec) / np.mean(rec))
    offset = cfg.offset == "estimate" or (cfg.offset == "auto"
                                          and spread >= cfg.offset_min_spread)
    fit = _fit(data, cfg, offset, spread, "")
    if cfg.offset == "auto" and offset:
        # gusts change the recorded airspeed and are left in |v_gps - wind|: an
        # errors-in-variables attenuation 1 - lambda of the slope against the speed, lambda
        # the gusts' share of the recorded airspeed's variance; above `max_attenuation` the
        # offset is held (the scale at the flown speeds stays right)
        v = np.concatenate([fit.residual_airspeed])
        gust = max(0.0, float(np.mean(v**2) - 0.5 * np.mean(np.diff(v) ** 2)))
        speeds = np.concatenate([_recorded_speed(d) for d in data])
        lam = gust / float(np.var(speeds))
        fit.observability["gust_share_of_speed_variance"] = lam
        if lam > cfg.max_attenuation:
            why = (f"gusts make {100 * lam:.0f} % of the recorded airspeed's variance "
                   f"(> {100 * cfg.max_attenuation:.0f} %): offset and scale apart would be "
                   "biased (errors in variables), the scale takes both")
            fit = _fit(data, cfg, False, spread, why)
            fit.observability["gust_share_of_speed_variance"] = lam
    return fit


def _recorded_speed(d: PitotWindData) -> np.ndarray:
    """The recorded true airspeed [m/s] (uncorrected)."""
    if d.form == "vtas":
        return d.vtas
    return true_airspeed(d.pdyn, d.pdyn, None, d.pst, d.oat)[0]


def _fit(data, cfg: PitotWindConfig, offset: bool, spread: float, held_why: str
         ) -> PitotWindFit:
    prob = PitotWindProblem(data, cfg, offset)
    x = prob.start()
    sig_v, sig_b = 1.0, np.radians(1.0)
    success, it, message, relaxed = False, 0, "", False
    for _ in range(_RELAXATIONS):      # noise levels from the residuals (relaxation) ...
        x, n_it, success, message = _gauss_newton(prob, x, sig_v, sig_b)
        it += n_it
        if not success:
            break
        ev = prob.evaluate(x)
        new_v = float(np.sqrt(np.mean(np.concatenate([e[0] for e in ev]) ** 2)))
        new_b = (float(np.sqrt(np.mean(np.concatenate([e[2] for e in ev]) ** 2)))
                 if prob.use_beta else sig_b)
        relaxed = abs(new_v / sig_v - 1) < 0.01 and abs(new_b / sig_b - 1) < 0.01
        sig_v, sig_b = max(new_v, 1e-6), max(new_b, 1e-9)
        if cfg.gust_correction:
            gust = _gust_variance([e[0] for e in ev])
            relaxed &= abs(gust - prob.gust_var) <= 0.01 * sig_v**2
            prob.gust_var = gust
        if relaxed:
            break
    if success:
        message = f"converged in {it} iterations" + (
            "" if relaxed else f"; the noise levels still changing after {_RELAXATIONS} "
            "relaxations (the residuals are being fitted: too few data for the terms)")
    ev = prob.evaluate(x)
    r, j = stack_residuals(ev, sig_v, sig_b)
    pr, pj = prob.prior(x)
    info = j.T @ j + pj.T @ pj
    cov_white = np.linalg.inv(info)
    series = []
    for e in ev:     # per maneuver, airspeed and sideslip residuals together at each fix
        g = (e[1] / sig_v) * (e[0] / sig_v)[:, None]
        if e[2] is not None:
            g = g + (e[3] / sig_b) * (e[2] / sig_b)[:, None]
        series.append((g, [e[0]] + ([e[2]] if e[2] is not None else [])))
    cov_hac = cov_white @ (_bartlett_middle(series) + pj.T @ pj) @ cov_white
    # the Bartlett taper and the residuals' zero sum against the regressors understate a
    # long correlation (gusts: RMS z 1.3): also the airspeed information times the AR(1)
    # long-run factor (1 + phi) / (1 - phi) of each maneuver's airspeed residuals (phi from
    # fix to fix; the sideslip pseudo-measurement's information left white)
    mid_ar = pj.T @ pj
    for e in ev:
        jv, jb = e[1] / sig_v, None if e[3] is None else e[3] / sig_b
        phi = _lag1(e[0])
        mid_ar = mid_ar + (1.0 + phi) / (1.0 - phi) * (jv.T @ jv) if phi > 0 else \
            mid_ar + jv.T @ jv
        if jb is not None:
            mid_ar = mid_ar + jb.T @ jb
    cov_ar = cov_white @ mid_ar @ cov_white
    var = np.maximum(np.diag(cov_ar), np.diag(cov_hac))
    d = np.sqrt(var)
    corr = cov_hac / np.sqrt(np.outer(np.diag(cov_hac), np.diag(cov_hac)))
    cov = corr * np.outer(d, d)
    return _summarise(prob, _Solution(x, cov, corr, info, ev, sig_v, sig_b, it, success, message),
                      spread, offset, held_why)


def _scale(prob: PitotWindProblem, x: np.ndarray, cov: np.ndarray) -> Estimate:
    """K_V: corrected over recorded true airspeed at the mean recorded condition."""
    if prob.form == "vtas":
        k = prob.names.index("K_V")
        return Estimate(float(x[k]), float(np.sqrt(cov[k, k])), "-")
    allr = {c: np.concatenate([getattr(d, c) for d in prob.data]) for c in ("pdyn", "pst",
                                                                            "oat")}
    m = {c: np.array([np.mean(v)]) for c, v in allr.items()}
    c0, c1 = prob.shared(x, "C_p0"), prob.shared(x, "C_p1")
    v_rec = true_airspeed(m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])[0][0]
    v, dq, *_ = true_airspeed(c0 + (1 + c1) * m["pdyn"], m["pdyn"], None, m["pst"], m["oat"])
    g = np.zeros(prob.p)
    g[prob.names.index("C_p1")] = dq[0] * m["pdyn"][0] / v_rec
    if "C_p0" in prob.names:
        g[prob.names.index("C_p0")] = dq[0] / v_rec
    return Estimate(float(v[0] / v_rec), float(np.sqrt(g @ cov @ g)), "-")


@dataclass(frozen=True)
class _Solution:
    """Where the Gauss-Newton iterations and the noise relaxation of :func:`_fit` ended.

    ``x`` the estimates, ``cov`` their covariance (corrected for correlated residuals),
    ``corr`` the correlation, ``info`` the white information matrix (prior included), ``ev``
    the problem's evaluation per maneuver at ``x``, ``sig_v`` [m/s] and ``sig_b`` [rad] the
    relaxed noise levels of airspeed and sideslip, ``iterations``, ``success``, ``message``.
    """

    x: np.ndarray
    cov: np.ndarray
    corr: np.ndarray
    info: np.ndarray
    ev: list
    sig_v: float
    sig_b: float
    iterations: int
    success: bool
    message: str


def _summarise(prob: PitotWindProblem, sol: _Solution, spread: float, offset: bool,
               held_why: str = "") -> PitotWindFit:
    """The fit's result object: estimates, held terms, observability, status, residuals."""
    cfg = prob.cfg
    x, cov, corr, ev, info = sol.x, sol.cov, sol.corr, sol.ev, sol.info
    sig_v, sig_b, it, success, message = (sol.sig_v, sol.sig_b, sol.iterations, sol.success,
                                          sol.message)
    std = np.sqrt(np.diag(cov))
    par: dict[str, Estimate] = {}
    for k, n in enumerate(prob.names[:prob.n_shared]):
        if n == "sideslip_offset":
            par["sideslip_offset_deg"] = Estimate(float(np.degrees(x[k])),
                                                  float(np.degrees(std[k])), "deg")
        else:
            par[n] = Estimate(float(x[k]), float(std[k]), _UNITS[n])
    par["K_V"] = _scale(prob, x, cov)
    held = {} if offset else {("C_p0" if prob.form == "pdyn" else "V_0"): 0.0}
    # the wind at the middle of all data: the combined maneuvers' mean, as the wind box does
    t_all = np.concatenate([d.t for d in prob.data])
    w_all = np.concatenate([e[4] for e in ev])
    col, g_n, g_e = prob.n_shared, np.zeros(prob.p), np.zeros(prob.p)
    for i, d in enumerate(prob.data):
        nk = prob.basis[i].shape[1]
        wts = [np.interp(0.5 * (d.t[0] + d.t[-1]), prob.knots[i], np.eye(nk)[j])
               for j in range(nk)]
        for j in range(nk):
            g_n[col + 2 * j] += wts[j] / len(prob.data)
            g_e[col + 2 * j + 1] += wts[j] / len(prob.data)
        col += 2 * nk
    for name, g in (("wind_n", g_n), ("wind_e", g_e)):
        par[name] = Estimate(float(g @ x), float(np.sqrt(g @ cov @ g)), "m/s")
    va = np.concatenate([v[:, :2] for v in prob.vg_pitot]) - w_all
    az = np.arctan2(va[:, 1], va[:, 0])
    parts = [np.arctan2(*(v[:, :2] - e[4]).T[::-1]) for v, e in zip(prob.vg_pitot, ev,
                                                                     strict=True)]
    cover = min(heading_coverage(a) for a in parts) if len(parts) == 1 else \
        heading_coverage(az)
    change = float(sum(np.degrees(np.abs(np.diff(np.unwrap(a)))).sum() for a in parts))
    dn = np.sqrt(np.diag(info))
    cond = float(np.linalg.cond(info / np.outer(dn, dn)))
    iscale = prob.names.index("C_p1" if prob.form == "pdyn" else "K_V")
    wind_cols = [k for k, n in enumerate(prob.names) if ":wind_" in n]
    max_corr = float(np.max(np.abs(corr[iscale, wind_cols])))
    scale_std = par["K_V"].std
    enough = cover >= cfg.min_heading_coverage_deg and scale_std <= cfg.max_scale_std
    committed = bool(success and enough)
    terms = {}
    for n, e in par.items():
        terms[n] = {"std": e.std, "determined": bool(
            n not in ("K_V", "C_p1") or committed)}
    for n, v in held.items():
        terms[n] = {"held": v, "why": held_why or (
            f"the recorded {'pdyn' if prob.form == 'pdyn' else 'vtas'} varies by "
            f"{100 * spread:.1f} % (std/mean) < {100 * cfg.offset_min_spread:.0f} %: at one "
            "speed offset and scale are one number, the scale takes both")}
    if "sideslip_offset_deg" in par:
        k = prob.names.index("sideslip_offset")
        c = float(np.max(np.abs(corr[k, wind_cols])))
        terms["sideslip_offset_deg"]["max_corr_wind"] = c
        terms["sideslip_offset_deg"]["determined"] = bool(cover >= cfg.min_heading_coverage_deg
                                                          and c < 0.95)
    obs = {"heading_coverage_deg": cover, "heading_change_deg": change,
           "speed_spread": spread, "condition": cond, "max_corr_scale_wind": max_corr,
           "min_heading_coverage_deg": cfg.min_heading_coverage_deg,
           "max_scale_std": cfg.max_scale_std, "terms": terms}
    if not enough:   # before "not converged": without turning the problem is degenerate
        status = "not enough turning"
        why = []
        if cover < cfg.min_heading_coverage_deg:
            why.append(f"heading coverage {cover:.0f} deg < {cfg.min_heading_coverage_deg:.0f}")
        if scale_std > cfg.max_scale_std:
            why.append(f"std of K_V {scale_std:.4f} > {cfg.max_scale_std:.4f}")
        message += ("; not enough turning to trust the airspeed scale (" + ", ".join(why)
                    + "): not committed; fly a full circle or a wind box")
    else:
        status = "ok" if success else "not converged"
    noise = {"sigma_airspeed_mps": sig_v,
             "gust_sigma_across_mps": float(np.sqrt(prob.gust_var))}
    if prob.use_beta:
        noise["sigma_sideslip_deg"] = float(np.degrees(sig_b))
    rb = [e[2] for e in ev]
    return PitotWindFit(
        tuple(prob.names), prob.form, cfg.sideslip, par, held, cov, corr, noise, obs, t_all,
        w_all, np.concatenate([e[0] for e in ev]),
        np.concatenate(rb) if prob.use_beta else None, it, success, committed, status,
        message, tuple(d.name for d in prob.data),
        np.concatenate([prob.airspeed(d, x)[0] for d in prob.data]), az)


def calibrate_pitot_wind(data: Sequence[PitotWindData],
                         cfg: PitotWindConfig | None = None) -> PitotWindResult:
    """Each maneuver alone (its own status: enough turning or not) and all of them together
    (the combined scale; committed when its own coverage and std pass)."""
    data = list(data)
    cfg = cfg or PitotWindConfig()
    alone = tuple(fit_pitot_wind([d], cfg) for d in data)
    combined = alone[0] if len(data) == 1 else fit_pitot_wind(data, cfg)
    return PitotWindResult(combined, alone)


"""Static pressure position error of both sources from the flyby passes (paper Fig. 5-6).

Fits ``dp = c0 + c1 V + c2 V^2`` (V calibrated airspeed [m/s]) for the noseboom (`pst_nb`)
and the basic system (`pst`), and ``dp / qc`` against Mach, by weighted least squares with
covariance and outliers flagged; per flap setting when the passes span several; and the
plain verdict per source.

The stated uncertainty of a pass (its photos' height std, propagated from the pixels, and the
transducers') leaves out what is common to its photos (the point picked on the fuselage, the
flight-path plane): passes that state a small std would weigh more than their errors allow,
and at the ends of the speed range, where two passes carry the fit, the std of dp(V) came out
1.5 times too small on the 6-DOF simulator's flybys (``benchmarks/static_position_error.py
--simulator``). So the pass-to-pass scatter beyond the stated std is estimated from the data
(:func:`extra_std`, the Paule-Mandel estimator: the extra variance that makes the weighted
residuals' chi-square equal to its degrees of freedom) and added to every pass of that
source's fits in quadrature. And a scatter smaller than the stated std does not shrink the
covariance (``scale_floor=1``): over 50 seeds two fits of 16 passes each had a residual
variance of unit weight near 0.3 (p ~ 0.01 each) and errors of 5 of their std.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy import stats

from flyby.findings import Finding
from flyby.static.flyby_passes import PassPoint
from flyby.static.position_error import (
    NO_OUTLIERS,
    OutlierRule,
    PolynomialFit,
    SourceVerdict,
    assess_source,
    fit_polynomial,
)

__all__ = ["StaticCalibration", "calibrate_static", "extra_std", "SOURCES"]

SOURCES = {"noseboom": "dp_noseboom", "basic": "dp_basic"}


@dataclass(frozen=True)
class StaticCalibration:
    """Fits and verdicts of both static sources; `points` are all passes, used or not."""

    points: list[PassPoint]
    fit_points: list[PassPoint]
    speed_fits: dict[str, PolynomialFit]
    mach_fits: dict[str, PolynomialFit]
    verdicts: dict[str, SourceVerdict]
    by_flaps: dict[float, dict[str, PolynomialFit]] = field(default_factory=dict)
    level: float = 0.95
    findings: tuple[Finding, ...] = ()
    extra_std_pa: dict[str, float] = field(default_factory=dict)

    @property
    def used_points(self) -> list[PassPoint]:
        return [p for p in self.points if p.status == "ok"]

    def to_json(self) -> dict:
        """The contract's ``position_error.json`` content, plus the Mach form and verdicts."""
        out: dict = {}
        for src, fit in self.speed_fits.items():
            out[src] = _fit_json(fit, "vcas", "m/s", "Pa", self.level)
            out[src]["verdict"] = self.verdicts[src].text
            out[src]["within_tolerance"] = self.verdicts[src].within_tolerance
            out[src]["needs_correction"] = self.verdicts[src].needs_correction
            if src in self.extra_std_pa:
                out[src]["extra_std_pa"] = self.extra_std_pa[src]
        for src, fit in self.mach_fits.items():
            out[f"{src}_mach"] = _fit_json(fit, "mach", "-", "dp/qc", self.level)
        out["findings"] = [f.to_dict() for f in self.findings]
        if self.by_flaps:
            out["by_flaps"] = {f"{flaps:g}": {src: _fit_json(f, "vcas", "m/s", "Pa", self.level)
                                              for src, f in fits.items()}
                               for flaps, fits in self.by_flaps.items()}
        flagged: dict[int, list[str]] = {}
        for src, fit in self.speed_fits.items():
            for i in np.where(~fit.used)[0]:
                flagged.setdefault(id(self.fit_points[i]), []).append(src)
        out["points"] = [replace(p, outlier_in=flagged.get(id(p), [])).to_dict()
                         for p in self.points]
        out["flagged"] = self.flagged()
        return out

    def flagged(self) -> list[dict]:
        """Every pass left out of a fit, and why: its status (no height, outside the log, a
        cross-check of the heights) or the fits that found it an outlier."""
        rows = [{"pass": p.name, "files": p.files, "time": p.time, "left_out_of": "all",
                 "reason": p.status} for p in self.points if p.status != "ok"]
        for src, fit in self.speed_fits.items():
            out_idx = np.where(~fit.used)[0]
            reasons = {int(r.split()[1]): r for r in fit.outlier_reasons}
            for i in out_idx:
                p = self.fit_points[i]
                rows.append({"pass": p.name, "files": p.files, "time": p.time,
                             "left_out_of": src,
                             "reason": f"outlier of the {src} fit: "
                                       + reasons.get(int(i), "").split(": ", 1)[-1]})
        return rows


def _fit_json(fit: PolynomialFit, x: str, xunit: str, unit: str, level: float) -> dict:
    return {"speed" if x == "vcas" else "x": x, "speed_unit" if x == "vcas" else "x_unit": xunit,
            "unit": unit, "model": " + ".join(f"c{k}*{x}^{k}" if k else "c0"
                                              for k in range(fit.degree + 1)),
            "coefficients": fit.coefficients.tolist(), "std": fit.std.tolist(),
            "covariance": fit.covariance.tolist(), "sigma": fit.sigma, "dof": fit.dof,
            "level": level, "outliers": list(fit.outlier_reasons),
            "significance_p": fit.significance()}


def calibrate_static(points: list[PassPoint], *, degree: int = 2, level: float = 0.95,
                     measurement_std_pa: float = 2.0,
                     outlier_threshold: float | None = 3.5) -> StaticCalibration:
    """Fit the position error of both sources from the usable passes.

    Each point's weight comes from its reference-pressure uncertainty (the height's) and
    `measurement_std_pa` of the transducers in quadrature, and the pass-to-pass scatter
    beyond these (:func:`extra_std`, per source: ``extra_std_pa``); the covariance is scaled
    by the scatter of the residuals. Points flagged as outliers keep their row in the output,
    with the sources whose fit left them out (``outlier_in``) and the fits' reasons.

    Examples
    --------
    The 16 passes of the paper's Table 1 from the synthetic generator, the noseboom's true
    error ``15 - 0.6 V + 0.011 V^2`` [Pa]:

    >>> import numpy as np
    >>> from flyby.simulation.synthetic_passes import synthetic_flyby_passes
    >>> from flyby.static.flyby_passes import RunwayAtmosphere, build_pass_points
    >>> photos, log = synthetic_flyby_passes(np.random.default_rng(3))
    >>> points = build_pass_points(photos, log, RunwayAtmosphere(83.0, 101_200.0, 291.15))
    >>> cal = calibrate_static(points)
    >>> fit, v = cal.speed_fits["noseboom"], np.array([180 * 1852 / 3600])   # 180 kt [m/s]
    >>> lo, hi = fit.confidence_band(v)
    >>> truth = 15.0 - 0.6 * v[0] + 0.011 * v[0] ** 2
    >>> f"{fit.predict(v)[0]:.1f} Pa", bool(lo[0] < truth < hi[0]), len(cal.findings)
    ('53.5 Pa', True, 0)
    """
    good = [p for p in points if p.status == "ok"]
    if len(good) < degree + 2:
        bad = [f"{p.name}: {p.status}" for p in points if p.status != "ok"]
        raise ValueError(f"only {len(good)} flyby passes have a height and flight-log values;"
                         f" a degree-{degree} fit needs {degree + 2}"
                         + (" (unusable: " + "; ".join(bad) + ")" if bad else ""))
    v = np.array([p.vcas for p in good])
    mach = np.array([p.mach for p in good])
    qc = np.array([p.qc for p in good])
    sig = np.sqrt(np.array([p.p_ref_std for p in good]) ** 2 + measurement_std_pa**2)
    speed_fits, mach_fits, verdicts, extra, sigs = {}, {}, {}, {}, {}
    rule = OutlierRule(outlier_threshold)
    pressure = float(np.mean([p.p_ref for p in good]))
    temperature = float(np.mean([p.oat for p in good]))
    for src, attr in SOURCES.items():
        dp = np.array([getattr(p, attr) for p in good])
        fit = fit_polynomial(v, dp, degree, sigma_y=sig, outliers=rule, scale_floor=1.0)
        extra[src] = extra_std(v[fit.used], dp[fit.used], sig[fit.used], degree)
        sigs[src] = np.sqrt(sig**2 + extra[src] ** 2)
        if extra[src] > 0:
            fit = fit_polynomial(v, dp, degree, sigma_y=sigs[src], outliers=rule,
                                 scale_floor=1.0)
        speed_fits[src] = fit
        mach_fits[src] = fit_polynomial(mach, dp / qc, degree, sigma_y=sigs[src] / qc,
                                        outliers=rule, scale_floor=1.0)
        verdicts[src] = assess_source(fit, src, v, pressure, temperature, level=level)
    by_flaps: dict[float, dict[str, PolynomialFit]] = {}
    flap_values = sorted({p.flaps for p in good if p.flaps is not None})
    if len(flap_values) > 1:
        for fl in flap_values:
            sel = [i for i, p in enumerate(good) if p.flaps == fl]
            if len(sel) < degree + 2:
                continue
            by_flaps[fl] = {src: fit_polynomial(v[sel], np.array([getattr(good[i], attr)
                                                                  for i in sel]), degree,
                                                sigma_y=sigs[src][sel],
                                                outliers=NO_OUTLIERS)
                            for src, attr in SOURCES.items()}
    # The flap test on the plain fit: a robust start would set a flap setting's passes
    # aside as outliers when they are a flap-dependent error, which the test is to find.
    plain = {src: fit_polynomial(v, np.array([getattr(p, attr) for p in good]), degree,
                                 sigma_y=sigs[src],
                                 outliers=OutlierRule(outlier_threshold, robust=False))
             for src, attr in SOURCES.items()}
    findings = tuple(f for src, fit in plain.items()
                     if (f := flap_dependence(fit, [p.flaps for p in good], src)) is not None)
    return StaticCalibration(points=points, fit_points=good, speed_fits=speed_fits,
                             mach_fits=mach_fits, verdicts=verdicts, by_flaps=by_flaps,
                             level=level, findings=findings, extra_std_pa=extra)


def extra_std(x, y, sigma, degree: int = 2) -> float:
    """Scatter [unit of y] of the points beyond their stated `sigma`, from the data.

    The Paule-Mandel estimator: the ``tau >= 0`` for which the weighted least-squares
    polynomial fit with weights ``1 / (sigma^2 + tau^2)`` has a chi-square equal to its
    degrees of freedom (bisection; the chi-square falls as tau grows); 0 when the stated
    `sigma` already account for the scatter, or with too few points to tell.
    """
    x, y, sigma = (np.asarray(a, dtype=float) for a in (x, y, sigma))
    dof = x.size - (degree + 1)
    if dof < 2:
        return 0.0
    a = np.vander(x, degree + 1, increasing=True)

    def chi2(tau2: float) -> float:
        w = 1.0 / (sigma**2 + tau2)
        sw = np.sqrt(w)
        coef = np.linalg.lstsq(a * sw[:, None], y * sw, rcond=None)[0]
        return float(np.sum(w * (y - a @ coef) ** 2))

    if chi2(0.0) <= dof:
        return 0.0
    lo, hi = 0.0, float(np.var(y)) + float(np.max(sigma)) ** 2
    while chi2(hi) > dof:
        hi *= 4.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if chi2(mid) > dof else (lo, mid)
    return float(np.sqrt(0.5 * (lo + hi)))


def flap_dependence(fit: PolynomialFit, flaps, source: str, alpha: float = 0.01
                    ) -> Finding | None:
    """A finding when the residuals of the pooled fit depend on the flap setting.

    F-test of an offset per flap setting on the weighted residuals of the used points against
    none (the pooled dp(V) alone): a flap-dependent position error left out of the model.
    Returns the finding (effect ``flap_dependence``, the largest offset with its std, the
    p-value) or None when the offsets are not significant at `alpha` or there is only one
    setting.
    """
    flaps = np.asarray([np.nan if f is None else f for f in flaps], dtype=float)[fit.used]
    if np.any(~np.isfinite(flaps)):
        return None
    groups = np.unique(flaps)
    k = groups.size
    w = 1.0 / fit.sigma_y[fit.used] ** 2
    r = fit.y[fit.used] - fit.predict(fit.x[fit.used])
    dof1 = fit.dof - (k - 1)
    if k < 2 or dof1 < 1:
        return None
    rss0 = float(np.sum(w * r**2))
    offsets, rss1 = [], 0.0
    for g in groups:
        sel = flaps == g
        m = float(np.sum(w[sel] * r[sel]) / np.sum(w[sel]))
        offsets.append(m)
        rss1 += float(np.sum(w[sel] * (r[sel] - m) ** 2))
    f_stat = ((rss0 - rss1) / (k - 1)) / (rss1 / dof1) if rss1 > 0 else np.inf
    p_value = float(stats.f.sf(f_stat, k - 1, dof1))
    if p_value >= alpha:
        return None
    j = int(np.argmax(np.abs(offsets)))
    s2 = rss1 / dof1
    sel = flaps == groups[j]
    std = float(np.sqrt(s2 / np.sum(w[sel])))
    channel = {"noseboom": "pst_nb", "basic": "pst"}.get(source, source)
    return Finding("flap_dependence", channel, float(offsets[j]), float(std), "Pa",
                   (f"the {source} residuals depend on the flap setting (F-test "
                    f"p = {p_value:.1g}): at flaps {groups[j]:g} deg they sit "
                    f"{offsets[j]:+.1f} Pa off the pooled dp(V); a flap-dependent "
                    f"position error is left out: see the per-flap fits (by_flaps)"),
                   details={"flaps_deg": float(groups[j]), "p_value": p_value,
                            "offsets_by_flaps": {f"{g:g}": o for g, o in
                                                 zip(groups, offsets, strict=True)}})

"""Position error of a static pressure source: fits of dp against speed, bands, verdicts.

The paper (Fig. 6) found the noseboom error "almost quadratic in the speed":
``dp = c0 + c1 V + c2 V^2`` with V the calibrated airspeed [m/s]. The regulators' form is
``dp / qc`` against Mach. Both are weighted least-squares polynomial fits with covariance,
confidence and prediction bands from Student's t, and outliers flagged by externally
studentized residuals, one at a time, with the reason kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

from flyby.physics.atmosphere import G0, R_AIR

__all__ = ["PolynomialFit", "OutlierRule", "NO_OUTLIERS", "fit_polynomial", "SourceVerdict",
           "assess_source", "altimetry_tolerance_pa"]

FT = 0.3048
KT = 1852.0 / 3600.0


@dataclass(frozen=True)
class PolynomialFit:
    """A weighted least-squares polynomial ``y = sum_k c_k x^k`` with its statistics.

    Attributes
    ----------
    coefficients : ndarray, shape (degree + 1,)
        ``c0, c1, ...`` in increasing powers.
    covariance : ndarray
        Covariance of the coefficients (scaled by the residual variance unless the fit was
        made with ``absolute_sigma=True``).
    sigma : float
        Standard deviation of unit weight (of one point when no weights were given).
    dof : int
        Degrees of freedom of the residuals (used points minus coefficients).
    x, y, sigma_y : ndarray
        All input points (``sigma_y`` ones when none were given).
    used : ndarray of bool
        False for points flagged as outliers.
    studentized : ndarray
        Externally studentized residual of each point (for an outlier: at its removal).
    outlier_reasons : tuple of str
        One reason per flagged point, in the order they were flagged.
    """

    coefficients: np.ndarray
    covariance: np.ndarray
    sigma: float
    dof: int
    x: np.ndarray
    y: np.ndarray
    sigma_y: np.ndarray
    used: np.ndarray
    studentized: np.ndarray
    outlier_reasons: tuple[str, ...]
    absolute_sigma: bool = False

    @property
    def degree(self) -> int:
        return len(self.coefficients) - 1

    @property
    def std(self) -> np.ndarray:
        """Standard deviations of the coefficients."""
        return np.sqrt(np.diag(self.covariance))

    def _design(self, x):
        return np.vander(np.atleast_1d(np.asarray(x, dtype=float)), self.degree + 1,
                         increasing=True)

    def predict(self, x):
        """Fitted value at `x`."""
        return self._design(x) @ self.coefficients

    def _quantile(self, level):
        if not 0 < level < 1:
            raise ValueError(f"level must be in (0, 1), got {level}")
        if self.absolute_sigma:
            return stats.norm.ppf(0.5 + level / 2)
        return stats.t.ppf(0.5 + level / 2, self.dof)

    def confidence_band(self, x, level: float = 0.95):
        """``(lower, upper)`` of the fitted curve's `level` confidence band at `x`."""
        a = self._design(x)
        half = self._quantile(level) * np.sqrt(np.einsum("ij,jk,ik->i", a, self.covariance, a))
        y = a @ self.coefficients
        return y - half, y + half

    def prediction_band(self, x, level: float = 0.95, sigma_new: float | None = None):
        """``(lower, upper)`` band that holds a new measurement at `x` with prob. `level`.

        `sigma_new` is the new point's standard deviation in the units of the input
        ``sigma_y`` (default: the RMS of the used points' ``sigma_y``).
        """
        a = self._design(x)
        if sigma_new is None:
            sigma_new = float(np.sqrt(np.mean(self.sigma_y[self.used] ** 2)))
        scale = 1.0 if self.absolute_sigma else self.sigma
        var = np.einsum("ij,jk,ik->i", a, self.covariance, a) + (scale * sigma_new) ** 2
        half = self._quantile(level) * np.sqrt(var)
        y = a @ self.coefficients
        return y - half, y + half

    def significance(self) -> float:
        """p-value of the F-test of the fit against ``y = 0`` (small: the error is real)."""
        c = self.coefficients
        k = len(c)
        chi2 = float(c @ np.linalg.solve(self.covariance, c))
        if self.absolute_sigma:
            return float(stats.chi2.sf(chi2, k))
        return float(stats.f.sf(chi2 / k, k, self.dof))


def _solve(a, y, w):
    sw = np.sqrt(w)
    q, r = np.linalg.qr(a * sw[:, None])
    coef = np.linalg.solve(r, q.T @ (y * sw))
    rinv = np.linalg.inv(r)
    return coef, rinv @ rinv.T, q


@dataclass(frozen=True)
class OutlierRule:
    """How :func:`fit_polynomial` flags outliers.

    Attributes
    ----------
    threshold : float or None
        Points whose externally studentized residual exceeds this are flagged, the worst
        first, one per refit. The threshold is raised to the Bonferroni-corrected 5 % point
        of Student's t with the leave-one-out degrees of freedom where that is higher, so
        that a clean point is flagged with at most 5 % probability per fit even with few
        points (with 6 points and a quadratic nothing short of a gross error is flagged).
        None: no flagging.
    max_fraction : float
        At most this fraction of the points is flagged.
    robust : bool
        Start the flagging from a robust fit, so that several gross errors cannot hide each
        other (masking) nor pull the least-squares fit towards them: the least median of
        squares over exact fits of ``degree + 1`` points (all subsets up to 3000, else a
        seeded sample) gives a robust scale; points beyond 2.5 of it are set aside, the
        others fitted, and each point set aside is taken back when its prediction residual
        against that fit (studentized with its leverage) is within the threshold. Then the
        one-at-a-time flagging goes on as without. On clean data the result is the plain
        fit's.
    """

    threshold: float | None = 3.5
    max_fraction: float = 0.25
    robust: bool = True


NO_OUTLIERS = OutlierRule(threshold=None)
"""Every point is used."""


def fit_polynomial(x, y, degree: int = 2, sigma_y=None, *,
                   outliers: OutlierRule = OutlierRule(), absolute_sigma: bool = False,
                   scale_floor: float = 0.0) -> PolynomialFit:
    """Weighted least-squares polynomial fit with outlier flagging.

    Parameters
    ----------
    x, y : array_like
        Abscissa (e.g. calibrated airspeed [m/s]) and ordinate (e.g. dp [Pa]).
    degree : int
        Polynomial degree (2: the paper's quadratic in speed).
    sigma_y : array_like, optional
        Standard deviation of each `y`; weights are ``1 / sigma_y**2``.
    outliers : OutlierRule
        The threshold of the flagging, the largest fraction flagged, the robust start
        (:data:`NO_OUTLIERS`: none flagged).
    absolute_sigma : bool
        If True, `sigma_y` are taken as true standard deviations (covariance not rescaled,
        normal quantiles); otherwise as relative ones (rescaled, Student's t).
    scale_floor : float
        Without `absolute_sigma`, the covariance is scaled by the residual variance of unit
        weight but by at least this (1: the stated `sigma_y` are a floor that a small
        scatter of few points does not lower; ``sigma`` is then the scale used).
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise ValueError(f"x and y must have the same length, got {x.size} and {y.size}")
    if not (isinstance(degree, (int, np.integer)) and degree >= 0):
        raise ValueError(f"degree must be a non-negative integer, got {degree!r}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError("x and y must be finite; drop the points without a value first")
    sy = np.ones_like(y) if sigma_y is None else np.asarray(sigma_y, dtype=float).ravel()
    if sy.shape != y.shape or np.any(~np.isfinite(sy)) or np.any(sy <= 0):
        raise ValueError("sigma_y must be positive and finite, one per point")
    ncoef = degree + 1
    if x.size < ncoef + 1:
        raise ValueError(f"a degree-{degree} fit needs at least {ncoef + 1} points, "
                         f"got {x.size}")
    w = 1.0 / sy**2
    used = np.ones(x.size, bool)
    studentized = np.zeros(x.size)
    reasons: list[str] = []
    a_all = np.vander(x, ncoef, increasing=True)
    outlier_threshold = outliers.threshold
    max_out = int(np.floor(outliers.max_fraction * x.size))
    if outliers.robust and outlier_threshold is not None and max_out > 0 and x.size >= ncoef + 4:
        used, studentized, reasons = _robust_start(a_all, y, w, ncoef, max_out,
                                                   outlier_threshold)
    while True:
        coef, cov_unit, q = _solve(a_all[used], y[used], w[used])
        dof = int(used.sum()) - ncoef
        resid = (y - a_all @ coef) * np.sqrt(w)
        rss = float(np.sum(resid[used] ** 2))
        s2 = rss / dof if dof > 0 else np.nan
        lev = np.zeros(x.size)
        lev[used] = np.sum(q**2, axis=1)
        # Externally studentized residuals (leave-one-out variance) for the used points.
        t = np.zeros(x.size)
        if dof > 1:
            one_minus = np.clip(1.0 - lev[used], 1e-12, None)
            s2_loo = (rss - resid[used] ** 2 / one_minus) / (dof - 1)
            t[used] = resid[used] / np.sqrt(np.clip(s2_loo, 1e-300, None) * one_minus)
        studentized[used] = t[used]
        if outlier_threshold is None or len(reasons) >= max_out or dof <= 2:
            break
        cand = np.where(used)[0]
        worst = cand[np.argmax(np.abs(t[cand]))]
        limit = max(outlier_threshold, float(stats.t.ppf(1 - 0.025 / cand.size, dof - 1)))
        if abs(t[worst]) <= limit:
            break
        used[worst] = False
        studentized[worst] = t[worst]
        reasons.append(f"point {worst} (x = {x[worst]:.4g}): studentized residual "
                       f"{t[worst]:+.1f} exceeds {limit:.2f}")
    s2 = max(s2, scale_floor) if np.isfinite(s2) else s2
    cov = cov_unit if absolute_sigma else cov_unit * s2
    return PolynomialFit(coefficients=coef, covariance=cov, sigma=float(np.sqrt(s2)), dof=dof,
                         x=x, y=y, sigma_y=sy, used=used, studentized=studentized,
                         outlier_reasons=tuple(reasons), absolute_sigma=absolute_sigma)


def _lmeds(a, y, w, ncoef):
    """Coefficients of the least median of squares over exact fits of `ncoef` points."""
    from itertools import combinations
    from math import comb

    n = len(y)
    if comb(n, ncoef) <= 3000:
        subsets = np.array(list(combinations(range(n), ncoef)))
    else:
        rng = np.random.default_rng(0)
        subsets = np.array([rng.choice(n, ncoef, replace=False) for _ in range(3000)])
    asub, ysub = a[subsets], y[subsets]
    det = np.linalg.det(asub / np.abs(asub).max(axis=(1, 2), keepdims=True))
    good = np.abs(det) > 1e-10
    coef = np.linalg.solve(asub[good], ysub[good][..., None])[..., 0]
    r2 = ((y[None, :] - coef @ a.T) ** 2) * w[None, :]
    med = np.median(r2, axis=1)
    k = int(np.argmin(med))
    return coef[k], float(med[k])


def _robust_start(a, y, w, ncoef, max_out, threshold):
    """(used, studentized, reasons) of the robust start of :func:`fit_polynomial`."""
    n = len(y)
    coef, med = _lmeds(a, y, w, ncoef)
    s0 = 1.4826 * (1.0 + 5.0 / (n - ncoef)) * np.sqrt(med)
    r = (y - a @ coef) * np.sqrt(w)
    used = np.ones(n, bool)
    studentized = np.zeros(n)
    if not s0 > 0:
        return used, studentized, []
    out = np.argsort(-np.abs(r))[:max_out]
    out = out[np.abs(r[out]) > 2.5 * s0]
    used[out] = False
    for _ in range(5):
        c, cov_unit, _ = _solve(a[used], y[used], w[used])
        dof = int(used.sum()) - ncoef
        res = (y - a @ c) * np.sqrt(w)
        s = np.sqrt(np.sum(res[used] ** 2) / dof)
        h = np.einsum("ij,jk,ik->i", a, cov_unit, a) * w
        t = res / (s * np.sqrt(1.0 + h))
        limit = max(threshold, float(stats.t.ppf(1 - 0.025 / n, dof)))
        back = ~used & (np.abs(t) <= limit)
        if not back.any():
            break
        used |= back
    reasons = []
    for i in np.where(~used)[0]:
        studentized[i] = t[i]
        reasons.append(f"point {i} (x = {a[i, 1] if ncoef > 1 else 0:.4g}): studentized "
                       f"residual {t[i]:+.1f} against the robust fit of the others exceeds "
                       f"{limit:.2f}")
    return used, studentized, reasons


def altimetry_tolerance_pa(vcas, pressure, temperature, ft_per_100kt: float = 30.0):
    """Static pressure tolerance [Pa] equivalent to ±`ft_per_100kt` of altimeter error.

    CS/FAR 25.1325(e): the altimeter error may not exceed ±30 ft per 100 kt of calibrated
    airspeed. Converted to pressure with the local gradient ``rho * g0``.
    """
    rho = np.asarray(pressure, dtype=float) / (R_AIR * np.asarray(temperature, dtype=float))
    return rho * G0 * ft_per_100kt * FT * np.asarray(vcas, dtype=float) / (100.0 * KT)


@dataclass(frozen=True)
class SourceVerdict:
    """Plain verdict on one static source over the tested speed range."""

    source: str
    within_tolerance: bool
    needs_correction: bool
    max_abs_dp_pa: float
    tolerance_pa: float
    p_value: float
    text: str


def assess_source(fit: PolynomialFit, source: str, vcas_range, pressure: float,
                  temperature: float, negligible_pa: float = 10.0,
                  level: float = 0.95) -> SourceVerdict:
    """Verdict on a source from its fit of dp [Pa] against calibrated airspeed [m/s].

    Within tolerance: the `level` confidence band stays inside the altimetry tolerance of
    :func:`altimetry_tolerance_pa` over `vcas_range`. Needs a correction: the fitted error
    is statistically significant (F-test, p < 1 - `level`) and exceeds `negligible_pa`
    somewhere in the range.
    """
    v = np.linspace(float(np.min(vcas_range)), float(np.max(vcas_range)), 50)
    lo, hi = fit.confidence_band(v, level)
    dp = fit.predict(v)
    tol = altimetry_tolerance_pa(v, pressure, temperature)
    within = bool(np.all(np.maximum(np.abs(lo), np.abs(hi)) <= tol))
    p_value = fit.significance()
    max_dp = float(np.max(np.abs(dp)))
    needs = bool(p_value < 1 - level and max_dp > negligible_pa)
    kt = f"{v[0] / KT:.0f} to {v[-1] / KT:.0f} kt"
    if needs:
        text = (f"{source}: needs its speed-dependent correction: the error reaches "
                f"{max_dp:.0f} Pa over {kt} (significant, p = {p_value:.1g}); ")
    else:
        text = (f"{source}: no correction needed: the error stays below {max(max_dp, 0):.0f}"
                f" Pa over {kt} (p = {p_value:.2g}); ")
    text += ("within" if within else "outside") + (
        f" the altimetry tolerance of ±30 ft per 100 kt ({tol[0]:.0f} to {tol[-1]:.0f} Pa)")
    return SourceVerdict(source, within, needs, max_dp, float(tol[-1]), p_value, text + ".")

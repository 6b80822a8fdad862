"""Discrete Kalman filter, Rauch-Tung-Striebel smoother and innovation statistics on arrays.

Generic building blocks of the wind-box estimator (paper Fig. 14, after Leach and Hui): a
prediction step, a measurement update in Joseph form (the covariance stays symmetric and
positive even with a sub-optimal gain), a time-varying linear filter that runs them over a
whole record, the fixed-interval RTS smoother, and the checks a filter owes its user: the
normalized innovation squared (NIS) against its chi-square bounds, and the whiteness of the
normalized innovations.

Conventions: ``x_pred[k]`` is the state at step ``k`` predicted from step ``k - 1`` through
``F[k - 1]`` and ``Q[k - 1]`` (``x_pred[0]`` is the prior), ``x_filt[k]`` that after the update
with ``z[k]``. Non-finite entries of ``z`` are missing measurements and are skipped. The model
is ``x[k+1] = F[k] x[k] + w``, ``w ~ N(0, Q[k])`` and ``z[k] = H[k] x[k] + v``, ``v ~ N(0, R[k])``;
an extended filter passes its own predicted measurement ``h`` and Jacobian ``H`` to
:func:`update`. No file IO, no printing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats
from scipy.linalg.lapack import dpotrf, dpotrs

from flowangles.estimation.residual_analysis import effective_sample_size

__all__ = [
    "FilterResult",
    "fixed_gain_filter",
    "kalman_filter",
    "nis_statistics",
    "predict",
    "rts_smooth",
    "update",
    "whiteness",
]

_LOG2PI = float(np.log(2.0 * np.pi))


def _square(name: str, a: np.ndarray, n: int) -> None:
    if a.shape[-2:] != (n, n):
        raise ValueError(f"{name} must be ({n}, {n}) per step, got shape {a.shape}")


def predict(x: np.ndarray, P: np.ndarray, F: np.ndarray, Q: np.ndarray,
            u: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Time update ``x <- F x + u``, ``P <- F P F' + Q``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        State estimate.
    P : ndarray, shape (n, n)
        Its covariance (symmetric; the update re-symmetrizes).
    F : ndarray, shape (n, n)
        State transition matrix (the Jacobian, for an extended filter).
    Q : ndarray, shape (n, n)
        Discrete process noise covariance.
    u : ndarray, shape (n,), optional
        Known increment (input), added to ``F x``.

    Returns
    -------
    x, P : ndarray
        Predicted state and covariance.
    """
    xp = F @ x if u is None else F @ x + u
    return xp, F @ P @ F.T + Q


def update(x: np.ndarray, P: np.ndarray, z: np.ndarray, H: np.ndarray, R: np.ndarray,
           h: np.ndarray | None = None):
    """Measurement update in Joseph form.

    Parameters
    ----------
    x, P : ndarray, shapes (n,), (n, n)
        Predicted state and covariance.
    z : ndarray, shape (m,)
        Measurement.
    H : ndarray, shape (m, n)
        Measurement matrix (Jacobian).
    R : ndarray, shape (m, m)
        Measurement noise covariance.
    h : ndarray, shape (m,), optional
        Predicted measurement; default ``H x``.

    Returns
    -------
    x, P : ndarray
        Updated state and covariance ``(I - K H) P (I - K H)' + K R K'``.
    nu : ndarray, shape (m,)
        Innovation ``z - h``.
    S : ndarray, shape (m, m)
        Its covariance ``H P H' + R``.
    nis : float
        Normalized innovation squared ``nu' S^-1 nu``.
    """
    xn, Pn, nu, S, nis, _ = _update(x, P, z, H, R, h)
    return xn, Pn, nu, S, nis


def _update(x, P, z, H, R, h=None):
    nu = z - (H @ x if h is None else h)
    HP = H @ P
    S = HP @ H.T + R
    c, info = dpotrf(S, lower=1)
    if info:
        raise ValueError(f"innovation covariance is not positive definite (LAPACK info {info})")
    K = dpotrs(c, HP, lower=1)[0].T
    # Joseph form (I - K H) P (I - K H)' + K R K', expanded into thin products
    AP = P - K @ HP
    Pn = AP - (AP @ H.T - K @ R) @ K.T
    w = dpotrs(c, nu, lower=1)[0]
    logdet = 2.0 * math.log(math.prod(c.diagonal().tolist()))
    return x + K @ nu, 0.5 * (Pn + Pn.T), nu, S, float(nu @ w), logdet


def _update_chol(x, P, z, H, R):
    """The update of :func:`kalman_filter`: with ``S = L L'`` and ``[G | w] = S^-1 [H P | nu]``
    (one Cholesky solve), ``P - (H P)' G`` and ``x + (H P)' w`` (the optimal gain's covariance,
    fewer products than the Joseph form; LAPACK's triangular solve alone is slow on a busy
    machine, its Cholesky solve is not)."""
    HP = H @ P
    S = HP @ H.T + R
    c, info = dpotrf(S, lower=1)
    if info:
        raise ValueError(f"innovation covariance is not positive definite (LAPACK info {info})")
    nu = z - H @ x
    rhs = np.empty((HP.shape[0], HP.shape[1] + 1))
    rhs[:, :-1] = HP
    rhs[:, -1] = nu
    W = dpotrs(c, rhs, lower=1)[0]
    logdet = 2.0 * math.log(math.prod(c.diagonal().tolist()))
    return x + HP.T @ W[:, -1], P - HP.T @ W[:, :-1], nu, S, float(nu @ W[:, -1]), logdet


@dataclass(frozen=True)
class FilterResult:
    """Forward pass of :func:`kalman_filter`.

    Attributes
    ----------
    x_filt, P_filt : ndarray, shapes (K, n), (K, n, n)
        Updated estimates and covariances.
    x_pred, P_pred : ndarray, shapes (K, n), (K, n, n)
        Predicted ones (``[0]`` is the prior).
    innovations : ndarray, shape (K, m)
        ``z - H x_pred``; NaN where the measurement was missing.
    innovation_cov : ndarray, shape (K, m, m)
        Innovation covariances (NaN rows/columns where missing).
    nis : ndarray, shape (K,)
        Normalized innovation squared (NaN at steps without measurements).
    dof : ndarray, shape (K,)
        Number of measurements used at each step.
    loglik : float
        Log-likelihood of the measurements, ``-0.5 sum(log det S + nis + m log 2 pi)``.
    """

    x_filt: np.ndarray
    P_filt: np.ndarray
    x_pred: np.ndarray
    P_pred: np.ndarray
    innovations: np.ndarray
    innovation_cov: np.ndarray
    nis: np.ndarray
    dof: np.ndarray
    loglik: float


def kalman_filter(x0: np.ndarray, P0: np.ndarray, F: np.ndarray, Q: np.ndarray, z: np.ndarray,
                  H: np.ndarray, R: np.ndarray) -> FilterResult:
    """Time-varying linear Kalman filter over a record.

    Parameters
    ----------
    x0, P0 : ndarray, shapes (n,), (n, n)
        Prior of the state at step 0.
    F, Q : ndarray, shape (K - 1, n, n)
        Transition and process noise from step ``k`` to ``k + 1``.
    z : ndarray, shape (K, m)
        Measurements; NaN entries are missing.
    H : ndarray, shape (K, m, n)
        Measurement matrices.
    R : ndarray, shape (K, m, m)
        Measurement noise covariances.

    Returns
    -------
    FilterResult
    """
    x0 = np.asarray(x0, dtype=float)
    n = x0.size
    P0 = np.asarray(P0, dtype=float)
    z = np.asarray(z, dtype=float)
    if z.ndim != 2:
        raise ValueError(f"z must have shape (K, m), got {z.shape}")
    K, m = z.shape
    _square("P0", P0, n)
    for name, a, shape in (("F", F, (K - 1, n, n)), ("Q", Q, (K - 1, n, n)),
                           ("H", H, (K, m, n)), ("R", R, (K, m, m))):
        if np.shape(a) != shape:
            raise ValueError(f"{name} must have shape {shape}, got {np.shape(a)}")
    finite = np.isfinite(z)
    xf = np.empty((K, n))
    Pf = np.empty((K, n, n))
    xp = np.empty((K, n))
    Pp = np.empty((K, n, n))
    nu = np.full((K, m), np.nan)
    S = np.full((K, m, m), np.nan)
    nis = np.full(K, np.nan)
    dof = finite.sum(axis=1)
    loglik = 0.0
    x, P = x0, P0
    for k in range(K):
        if k:
            Fk = F[k - 1]
            x = Fk @ x
            P = Fk @ P @ Fk.T + Q[k - 1]
            if not k % 16:          # rounding makes P drift from symmetry, slowly
                P = 0.5 * (P + P.T)
        xp[k], Pp[k] = x, P
        if dof[k] == m:
            x, P, nu[k], S[k], nis[k], logdet = _update_chol(x, P, z[k], H[k], R[k])
        elif dof[k]:
            sel = finite[k]
            x, P, nuk, sk, nis[k], logdet = _update_chol(x, P, z[k, sel], H[k][sel],
                                                         R[k][np.ix_(sel, sel)])
            nu[k, sel] = nuk
            S[k][np.ix_(sel, sel)] = sk
        if dof[k]:
            loglik -= 0.5 * (logdet + nis[k] + dof[k] * _LOG2PI)
        xf[k], Pf[k] = x, P
    return FilterResult(xf, Pf, xp, Pp, nu, S, nis, dof, float(loglik))


def rts_smooth(x_filt: np.ndarray, P_filt: np.ndarray, x_pred: np.ndarray, P_pred: np.ndarray,
               F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rauch-Tung-Striebel fixed-interval smoother.

    ``A = P_filt[k] F[k]' P_pred[k+1]^-1``, ``x_s[k] = x_filt[k] + A (x_s[k+1] - x_pred[k+1])``,
    ``P_s[k] = P_filt[k] + A (P_s[k+1] - P_pred[k+1]) A'``.

    Parameters
    ----------
    x_filt, P_filt, x_pred, P_pred : ndarray, shapes (K, n), (K, n, n)
        Output of the forward pass (conventions of the module docstring).
    F : ndarray, shape (K - 1, n, n)
        Transition matrices used by the forward pass.

    Returns
    -------
    x_smooth, P_smooth : ndarray, shapes (K, n), (K, n, n)
    """
    K, n = np.shape(x_filt)
    if np.shape(F) != (K - 1, n, n):
        raise ValueError(f"F must have shape {(K - 1, n, n)}, got {np.shape(F)}")
    xs = np.array(x_filt, dtype=float)
    Ps = np.array(P_filt, dtype=float)
    if K < 2:
        return xs, Ps
    # the gains of every step at once: A[k]' = P_pred[k+1]^-1 F[k] P_filt[k]
    try:
        np.linalg.cholesky(P_pred[1:])
    except np.linalg.LinAlgError:
        bad = next(k for k in range(1, K) if np.any(np.linalg.eigvalsh(P_pred[k]) <= 0))
        raise ValueError(f"predicted covariance at step {bad} is not positive definite") from None
    G = np.linalg.solve(P_pred[1:], F @ P_filt[:-1])
    A_all = np.ascontiguousarray(G.transpose(0, 2, 1))
    for k in range(K - 2, -1, -1):
        A = A_all[k]
        xs[k] = x_filt[k] + A @ (xs[k + 1] - x_pred[k + 1])
        Pk = P_filt[k] + A @ (Ps[k + 1] - P_pred[k + 1]) @ A.T
        Ps[k] = Pk if k % 16 else 0.5 * (Pk + Pk.T)
    return xs, Ps


def fixed_gain_filter(result: FilterResult, F: np.ndarray, H: np.ndarray, z: np.ndarray,
                      smooth_at: int | None = None) -> tuple[np.ndarray, np.ndarray | None]:
    """Log-likelihoods of other measurement records through the gains of a filter run.

    A linear filter's covariances and gains do not depend on the measurements, so records
    that differ from the one of `result` only in their values (a profile over a parameter
    that moves the measurements: a recording delay) pass through the same gains, all at
    once: ``x_pred[k+1] = F[k] (x_pred[k] + K[k] nu[k])``, ``nu[k] = z[k] - H[k] x_pred[k]``,
    ``K[k] = P_pred[k] H[k]' S[k]^-1``, the log-likelihood as in :func:`kalman_filter`. With
    `smooth_at` the fixed-interval smoothed states at that step follow through the RTS gains
    of the same run.

    Parameters
    ----------
    result : FilterResult
        The run whose gains are used (every measurement of every step present).
    F : ndarray, shape (K - 1, n, n)
        Its transition matrices.
    H : ndarray, shape (K, m, n)
        Its measurement matrices.
    z : ndarray, shape (G, K, m)
        The records.
    smooth_at : int, optional
        Step of the smoothed states to return.

    Returns
    -------
    loglik : ndarray, shape (G,)
    x_smooth : ndarray, shape (G, n), or None without `smooth_at`
    """
    z = np.asarray(z, dtype=float)
    S = result.innovation_cov
    K, n = result.x_filt.shape
    if z.ndim != 3 or z.shape[1:] != result.innovations.shape:
        raise ValueError(f"z must have shape (G, {K}, {result.innovations.shape[1]}), "
                         f"got {z.shape}")
    if not (np.all(np.isfinite(S)) and np.all(np.isfinite(z))):
        raise ValueError("fixed_gain_filter needs every measurement of every step")
    H = np.asarray(H, dtype=float)
    Sinv = np.linalg.inv(S)
    gain = result.P_pred @ H.transpose(0, 2, 1) @ Sinv                 # (K, n, m)
    zt = np.ascontiguousarray(z.transpose(1, 2, 0))                     # (K, m, G)
    nu = np.empty_like(zt)
    keep = smooth_at is not None
    xf = np.empty((K, n, z.shape[0])) if keep else None
    x = np.repeat(result.x_pred[0][:, None], z.shape[0], axis=1)
    for k in range(K):
        if k:
            x = F[k - 1] @ x
        nu[k] = zt[k] - H[k] @ x
        x = x + gain[k] @ nu[k]
        if keep:
            xf[k] = x
    quad = np.sum(nu * (Sinv @ nu), axis=(0, 1))
    logdet = float(np.sum(np.linalg.slogdet(S)[1]))
    m = S.shape[1]
    loglik = -0.5 * (logdet + quad + K * m * _LOG2PI)
    if not keep:
        return loglik, None
    if not 0 <= smooth_at < K:
        raise ValueError(f"smooth_at must be a step in [0, {K}), got {smooth_at!r}")
    # RTS: x_s[k] = x_f[k] + A[k] (x_s[k+1] - F[k] x_f[k]), A = P_f[k] F[k]' P_p[k+1]^-1
    j = slice(smooth_at, K - 1)
    A_all = np.linalg.solve(result.P_pred[smooth_at + 1:], F[j] @ result.P_filt[j])
    A_all = np.ascontiguousarray(A_all.transpose(0, 2, 1))
    xs = xf[K - 1]
    for k in range(K - 2, smooth_at - 1, -1):
        xs = xf[k] + A_all[k - smooth_at] @ (xs - F[k] @ xf[k])
    return loglik, xs.T


def nis_statistics(nis: np.ndarray, dof: np.ndarray, confidence: float = 0.95) -> dict:
    """Mean NIS against the chi-square bounds of a consistent filter.

    With ``N`` independent steps of ``m_k`` measurements, ``sum(nis)`` is chi-square with
    ``sum(m_k)`` degrees of freedom. The NIS of successive steps are not independent (slowly
    varying errors the model leaves, GPS fixes held or filtered by the receiver), so the
    bounds are those of ``N_eff = N / (1 + 2 sum rho_k)`` independent steps, ``rho_k`` the NIS
    autocorrelation up to its first zero crossing: a mean of ``N`` correlated steps is known
    no better than one of ``N_eff`` independent ones.

    Parameters
    ----------
    nis : ndarray, shape (K,)
        Normalized innovation squared (NaN where no measurement).
    dof : ndarray, shape (K,)
        Measurements per step.
    confidence : float
        Two-sided probability of the bounds, in (0, 1).

    Returns
    -------
    dict
        ``mean``, ``lower``, ``upper`` (bounds of the mean), ``expected`` (mean dof),
        ``n_steps``, ``n_effective``, ``fraction_outside`` (steps whose NIS lies outside its
        own chi-square interval) and ``consistent`` (mean within the bounds).
    """
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence!r}")
    nis = np.asarray(nis, dtype=float)
    dof = np.asarray(dof)
    use = np.isfinite(nis) & (dof > 0)
    if not np.any(use):
        raise ValueError("nis has no finite entries: no measurement was processed")
    n, total = int(use.sum()), int(dof[use].sum())
    a = 0.5 * (1.0 - confidence)
    n_eff = min(float(n), effective_sample_size(nis[use]))
    lo, hi = stats.chi2.ppf([a, 1.0 - a], total / n * n_eff) / n_eff
    lo_k, hi_k = stats.chi2.ppf(a, dof[use]), stats.chi2.ppf(1.0 - a, dof[use])
    mean = float(nis[use].mean())
    outside = float(np.mean((nis[use] < lo_k) | (nis[use] > hi_k)))
    return {"mean": mean, "lower": float(lo), "upper": float(hi), "expected": total / n,
            "n_steps": n, "n_effective": n_eff, "fraction_outside": outside,
            "consistent": bool(lo <= mean <= hi)}


MATERIAL_CORRELATION = 0.1
"""Autocorrelations of the normalized innovations below this are not counted as colour,
however significant: with 10^4 fixes a correlation of 0.02 is significant, but colour that
carries under 1 % of the innovation variance biases no estimate, and real data (and any
independent simulator) always hold some. A delay or turbulence left out gives 0.3 and more."""


def whiteness(innovations: np.ndarray, innovation_cov: np.ndarray, max_lag: int = 20,
              confidence: float = 0.95, material: float = MATERIAL_CORRELATION) -> dict:
    """Autocorrelation of the normalized innovations at lags 1..``max_lag``.

    Each component is divided by its predicted standard deviation ``sqrt(S_ii)``; for a white
    sequence of ``N`` samples the sample autocorrelations are about ``N(0, 1/N)``. A lag counts
    as coloured when its autocorrelation lies beyond that bound and beyond `material`
    (:data:`MATERIAL_CORRELATION`).

    Parameters
    ----------
    innovations : ndarray, shape (K, m)
        Innovations (NaN where missing).
    innovation_cov : ndarray, shape (K, m, m)
        Their covariances.
    max_lag : int
        Largest lag [steps].
    confidence : float
        Two-sided probability of the per-lag bound.

    Returns
    -------
    dict
        ``autocorrelation`` (max_lag, m), ``bound`` (the per-lag limit), ``fraction_outside``
        (of all lags and components), ``allowed_fraction`` (upper binomial limit of that fraction
        for white innovations) and ``white`` (fraction within it).
    """
    nu = np.asarray(innovations, dtype=float)
    S = np.asarray(innovation_cov, dtype=float)
    if nu.ndim != 2 or S.shape != nu.shape + (nu.shape[1],):
        raise ValueError(f"innovations (K, m) and innovation_cov (K, m, m) expected, got "
                         f"{nu.shape} and {S.shape}")
    if not isinstance(max_lag, int | np.integer) or max_lag < 1:
        raise ValueError(f"max_lag must be a positive integer, got {max_lag!r}")
    m = nu.shape[1]
    sd = np.sqrt(np.diagonal(S, axis1=1, axis2=2))
    e = nu / sd
    acf = np.full((max_lag, m), np.nan)
    counts = np.zeros(m)
    for j in range(m):
        ej = e[:, j][np.isfinite(e[:, j])]
        counts[j] = ej.size
        if ej.size <= max_lag + 1:
            raise ValueError(f"whiteness needs more than {max_lag + 1} innovations, "
                             f"got {ej.size} in component {j}")
        ej = ej - ej.mean()
        c0 = ej @ ej
        acf[:, j] = [ej[:-lag] @ ej[lag:] / c0 for lag in range(1, max_lag + 1)]
    z = stats.norm.ppf(0.5 + 0.5 * confidence)
    bound = max(z / np.sqrt(counts.min()), float(material))
    frac = float(np.mean(np.abs(acf) > bound))
    p_out = 1.0 - confidence
    n_tests = acf.size
    allowed = p_out + 3.0 * np.sqrt(p_out * (1.0 - p_out) / n_tests)
    return {"autocorrelation": acf, "bound": float(bound), "fraction_outside": frac,
            "allowed_fraction": float(allowed), "white": bool(frac <= allowed)}

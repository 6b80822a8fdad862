"""Maximum-likelihood output error method (paper Eq. 6-10), generic over the model.

The model is a callable ``model(theta) -> (y, jac)``: ``y`` the outputs at the samples,
shape (N, m), and ``jac`` their sensitivities ``dy/dtheta``, either dense (N, m, p), a
:class:`BlockJacobian` (shared parameters over all samples plus local parameters per segment,
as the initial conditions of each maneuver), or ``None`` (then central finite differences).

Algorithm (Jategaonkar's ESTIMA practice):

- Cost (Eq. 10) ``J = 1/2 sum_k r_k^T R^-1 r_k + 1/2 sum_j N_j ln R_jj`` over the valid samples
  (NaN in ``z`` = not recorded); diagonal ``R`` estimated by relaxation: ``R_jj`` = mean square
  residual of channel j, updated after every accepted step (or held fixed if given).
- Gauss-Newton steps with ``R`` held; bounded-variable Gauss-Newton (Jategaonkar 2000): a
  parameter on a bound whose gradient points outward is held there for the step, released as
  soon as its gradient points inward; a step that would cross a bound stops at it.
- Step halving: a step that raises the cost (or makes it non-finite) is halved, up to
  ``max_halvings`` times.
- Stopping rules: converged when the relative change of the cost is below ``ftol`` on
  ``n_consecutive`` successive iterations, or when every step is below ``xtol`` Cramer-Rao
  standard deviations; not converged (``success=False``) after ``max_iter`` iterations, when
  the cost cannot be reduced although the predicted decrease is not negligible, or when the
  information matrix is singular (an unidentifiable parameter, named in the message).
- Cramer-Rao bounds ``std_cr`` from the inverse information matrix ``M = sum S^T R^-1 S``,
  solved by the Schur complement over the local blocks; ``std`` corrected for coloured
  residuals by Morelli & Klein (1997): ``Cov = M^-1 [sum_i sum_j S_i^T R^-1 Rvv(i-j) R^-1 S_j]
  M^-1`` with the residual auto- and cross-correlations ``Rvv`` of each segment at all lags,
  evaluated by FFT; where the model says how noise on its inputs propagates (the integrated
  IMU noise of the flight-path reconstruction, :mod:`flowangles.estimation.input_noise`), ``std``
  is the larger of that and the model-based value (:mod:`flowangles.estimation.residual_colour`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.estimation.block_normal import BlockJacobian, BlockNormal
from flowangles.estimation.residual_colour import (
    combine_covariances,
    morelli_klein_middle,
    white_floor_middle,
)

__all__ = ["BlockJacobian", "OutputErrorResult", "estimate_output_error", "theil_u"]

_RHO_FLAG = 0.9


@dataclass(frozen=True)
class OutputErrorResult:
    """Result of :func:`estimate_output_error`.

    Attributes
    ----------
    params : ndarray (p,)
        Estimates (fixed parameters keep their start value).
    names : tuple of str
    std : ndarray (p,)
        Standard deviations corrected for coloured residuals (Morelli & Klein, and with an
        input-noise model the larger of that and the model-based value); NaN for fixed
        parameters; equal to ``std_cr`` when ``colored=False``.
    std_cr : ndarray (p,)
        Cramer-Rao bounds ``sqrt(diag(M^-1))``.
    covariance, correlation : ndarray (p, p)
        Corrected covariance and its correlation matrix (NaN rows for fixed parameters).
    covariance_cr : ndarray (p, p)
        The Cramer-Rao covariance ``M^-1``.
    high_correlations : tuple of (str, str, float)
        Pairs of free parameters with ``|rho| > 0.9``.
    free, at_bound : ndarray of bool (p,)
        Estimated parameters; those held on a bound at the end.
    outputs, residuals : ndarray (N, m)
        Model outputs and ``z - y`` (NaN where not recorded).
    R : ndarray (m,)
        Residual variances (diagonal of R).
    rms, theil : ndarray (m,)
        Residual RMS and Theil's inequality coefficient per channel.
    cost : float
        Final cost, Eq. 10.
    iterations : int
    success : bool
    message : str
    history : tuple of dict
        Per iteration: ``iteration``, ``cost``, ``halvings``, ``max_step_std`` (largest
        step in Cramer-Rao standard deviations).
    std_parts : dict of str to ndarray (p,)
        The standard deviations ``std`` was made from: ``residual_colour`` (Morelli-Klein)
        and, with an input-noise model, ``input_noise`` (model-based); empty when
        ``colored=False``.
    """

    params: np.ndarray
    names: tuple
    std: np.ndarray
    std_cr: np.ndarray
    covariance: np.ndarray
    covariance_cr: np.ndarray
    correlation: np.ndarray
    high_correlations: tuple
    free: np.ndarray
    at_bound: np.ndarray
    outputs: np.ndarray
    residuals: np.ndarray
    R: np.ndarray
    rms: np.ndarray
    theil: np.ndarray
    cost: float
    iterations: int
    success: bool
    message: str
    history: tuple
    std_parts: dict


def theil_u(z: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Theil's inequality coefficient per column, ignoring NaN in ``z``: 0 perfect, 1 no skill.

    ``U = rms(z - y) / (rms(z) + rms(y))``.
    """
    ok = np.isfinite(z)
    n = np.maximum(ok.sum(axis=0), 1)
    zz, yy = np.where(ok, z, 0.0), np.where(ok, y, 0.0)
    num = np.sqrt(((zz - yy) ** 2).sum(axis=0) / n)
    den = np.sqrt((zz**2).sum(axis=0) / n) + np.sqrt((yy**2).sum(axis=0) / n)
    return np.where(den > 0, num / np.where(den > 0, den, 1.0), 0.0)


# ----------------------------------------------------------------------------- validation
def _validate(z, theta0, names, free, bounds, R, max_iter):
    z = np.asarray(z, dtype=float)
    if z.ndim != 2 or z.shape[0] < 2:
        raise ValueError(f"z must be a 2-D array (samples, outputs), got shape {z.shape}")
    theta0 = np.asarray(theta0, dtype=float)
    if theta0.ndim != 1 or theta0.size == 0 or not np.all(np.isfinite(theta0)):
        raise ValueError(f"theta0 must be a non-empty 1-D finite array, got {theta0!r}")
    p = theta0.size
    names = tuple(f"theta[{i}]" for i in range(p)) if names is None else tuple(names)
    if len(names) != p:
        raise ValueError(f"names must have {p} entries (one per parameter), got {len(names)}")
    free = np.ones(p, bool) if free is None else np.asarray(free)
    if free.shape != (p,) or free.dtype != bool:
        raise ValueError(f"free must be a boolean array of shape ({p},), got {free!r}")
    if not free.any():
        raise ValueError("free must mark at least one parameter to estimate, got none")
    if bounds is None:
        lo, hi = np.full(p, -np.inf), np.full(p, np.inf)
    else:
        lo, hi = (np.asarray(b, dtype=float) for b in bounds)
        if lo.shape != (p,) or hi.shape != (p,) or np.any(lo > hi):
            raise ValueError(f"bounds must be (lower, upper) arrays of shape ({p},) with "
                             f"lower <= upper, got {bounds!r}")
        bad = (theta0 < lo) | (theta0 > hi)
        if bad.any():
            raise ValueError(f"theta0 outside bounds for {[names[i] for i in np.flatnonzero(bad)]}")
    if R is not None:
        R = np.asarray(R, dtype=float)
        if R.shape != (z.shape[1],) or np.any(~(R > 0)):
            raise ValueError(f"R must be positive variances of shape ({z.shape[1]},), got {R!r}")
    if int(max_iter) < 1:
        raise ValueError(f"max_iter must be >= 1, got {max_iter!r}")
    return z, theta0, names, free, lo, hi, R


def _fd_jacobian(model, theta, y0, free):
    jac = np.zeros(y0.shape + (theta.size,))
    for i in np.flatnonzero(free):
        h = 1e-6 * max(abs(theta[i]), 1.0)
        tp, tm = theta.copy(), theta.copy()
        tp[i] += h
        tm[i] -= h
        jac[:, :, i] = (model(tp)[0] - model(tm)[0]) / (2 * h)
    return jac


# ----------------------------------------------------------------------------- estimator
def estimate_output_error(
    model: Callable,
    z: np.ndarray,
    theta0: np.ndarray,
    *,
    names: Sequence[str] | None = None,
    free: np.ndarray | None = None,
    bounds: tuple | None = None,
    R: np.ndarray | None = None,
    segments: Sequence[tuple[int, int]] | None = None,
    colored: bool = True,
    max_iter: int = 50,
    ftol: float = 1e-6,
    xtol: float = 1e-3,
    n_consecutive: int = 2,
    max_halvings: int = 10,
    callback: Callable[[dict], None] | None = None,
    input_noise: Callable | None = None,
) -> OutputErrorResult:
    """Estimate parameters by the maximum-likelihood output error method.

    Parameters
    ----------
    model : callable
        ``model(theta) -> (y, jac)`` with ``y`` (N, m) and ``jac`` dense (N, m, p), a
        :class:`BlockJacobian`, or None (central finite differences, dense).
    z : ndarray, shape (N, m)
        Measured outputs; NaN where a channel is not recorded.
    theta0 : ndarray, shape (p,)
        Start values.
    names : sequence of str, optional
        Parameter names for messages and the result.
    free : ndarray of bool, shape (p,), optional
        Parameters to estimate (default all); the others stay at their start value.
    bounds : (lower, upper), optional
        Arrays of shape (p,), ``-inf``/``inf`` for none: bounded-variable Gauss-Newton.
    R : ndarray, shape (m,), optional
        Fixed residual variances; default: estimated by relaxation.
    segments : sequence of (start, stop), optional
        Independent time segments for the residual correlations (taken from a
        :class:`BlockJacobian` when given; default one segment).
    colored : bool
        Correct the standard deviations for coloured residuals (Morelli & Klein).
    max_iter, ftol, xtol, n_consecutive, max_halvings
        Stopping rules, see the module docstring.
    callback : callable, optional
        Called after every iteration with its history entry (``iteration``, ``cost``,
        ``halvings``, ``max_step_std``), e.g. to print progress.
    input_noise : callable, optional
        ``input_noise(theta, jac, w, free) -> (p, p)``: the middle matrix
        ``sum_s A(s) Sigma_n A(s)^T`` of noise on the model's inputs (see
        :mod:`flowangles.estimation.input_noise`). With it and ``colored``, ``std`` is the larger
        of the Morelli-Klein value and the model-based one (input noise plus the white floor of the
        residuals), see :func:`flowangles.estimation.residual_colour.combine_covariances`.

    Returns
    -------
    OutputErrorResult

    Notes
    -----
    BLAS runs single-threaded during the estimation (:mod:`flowangles.estimation.blas_threads`): the
    products are many and small.
    """
    z, theta, names, free, lo, hi, r_fixed = _validate(z, theta0, names, free, bounds, R, max_iter)
    valid = np.isfinite(z)
    n_ch = valid.sum(axis=0)
    if np.any(n_ch == 0):
        raise ValueError(f"z has no valid sample in output column(s) {np.flatnonzero(n_ch == 0)}")
    with limited_blas_threads(1):
        return _run(model, z, theta, names, free, lo, hi, r_fixed, segments,
                    (colored, input_noise), int(max_iter), ftol, xtol, n_consecutive,
                    max_halvings, callback)


def _run(model, z, theta, names, free, lo, hi, r_fixed, segments, colored, max_iter, ftol,
         xtol, n_consecutive, max_halvings, callback) -> OutputErrorResult:
    valid = np.isfinite(z)
    n_ch = valid.sum(axis=0)
    zf = np.where(valid, z, 0.0)
    r_floor = 1e-24 + (1e-9 * np.sqrt((zf**2).sum(axis=0) / n_ch)) ** 2

    def evaluate(th):
        out = model(th)
        y, jac = out
        y = np.asarray(y, dtype=float)
        if y.shape != z.shape:
            raise ValueError(f"model returned outputs of shape {y.shape}, expected {z.shape}")
        if jac is None:
            jac = _fd_jacobian(model, th, y, free)
        return y, jac, np.where(valid, z - y, 0.0)

    def relax(res):
        return np.maximum((res**2).sum(axis=0) / n_ch, r_floor) if r_fixed is None else r_fixed

    def cost(res, rr):
        return float(0.5 * np.sum((res**2).sum(axis=0) / rr) + 0.5 * np.sum(n_ch * np.log(rr)))

    history: list[dict] = []
    y, jac, res = evaluate(theta)
    if not np.all(np.isfinite(res)):
        return _finish(theta, names, free, lo, hi, y, jac, res, z, valid, relax(res), np.inf, 0,
                       False, "model outputs are not finite at the start values", history,
                       segments, colored)
    rr = relax(res)
    j_cur = cost(res, rr)
    small = 0
    success, message = False, f"maximum number of iterations ({max_iter}) reached"
    it = 0
    for it in range(1, int(max_iter) + 1):
        w = valid / rr
        ne = BlockNormal(jac, w, res)
        g = ne.gradient()
        at_lo, at_hi = theta <= lo, theta >= hi
        active = free & ~((at_lo & (g < 0)) | (at_hi & (g > 0)))
        problem = ne.identifiability(active, names) if it == 1 else ""
        if problem:
            success, message = False, problem
            break
        jac = None  # one Jacobian in memory at a time: the trial's replaces it
        step = ne.solve(active, g)
        std_cr = np.sqrt(np.clip(ne.inverse_diagonal(active), 0, None))
        predicted = 0.5 * float(g @ step)
        j_ref = cost(res, rr)  # cost at the current theta with R held
        accepted = False
        halvings = 0
        for k in range(int(max_halvings) + 1):
            halvings = k
            trial = np.clip(theta + step, lo, hi)
            y_t = jac_t = res_t = None
            y_t, jac_t, res_t = evaluate(trial)
            j_t = cost(res_t, rr) if np.all(np.isfinite(res_t)) else np.inf
            if j_t <= j_ref:
                accepted = True
                break
            step = 0.5 * step
        if not accepted:
            y_t = jac_t = res_t = None
            y, jac, res = evaluate(theta)  # the Jacobian at theta again, for the covariance
            tol = ftol * max(1.0, abs(j_cur))
            success = predicted <= tol
            message = ("converged: no further decrease of the cost" if success else
                       f"the cost could not be reduced after {max_halvings} step halvings")
            history.append({"iteration": it, "cost": j_cur, "halvings": int(max_halvings),
                            "max_step_std": 0.0})
            if callback is not None:
                callback(history[-1])
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            rel_step = np.where(active, np.abs(trial - theta) / std_cr, 0.0)
        max_step_std = float(np.nanmax(rel_step)) if rel_step.size else 0.0
        theta, y, jac, res = trial, y_t, jac_t, res_t
        y_t = jac_t = res_t = None
        rr = relax(res)
        j_new = cost(res, rr)
        history.append({"iteration": it, "cost": j_new, "halvings": halvings,
                        "max_step_std": max_step_std})
        if callback is not None:
            callback(history[-1])
        small = small + 1 if abs(j_cur - j_new) <= ftol * max(1.0, abs(j_new)) else 0
        j_cur = j_new
        if small >= n_consecutive:
            success, message = True, f"converged: relative cost change below {ftol:g}"
            break
        if max_step_std <= xtol:
            success, message = True, f"converged: all steps below {xtol:g} standard deviations"
            break
    return _finish(theta, names, free, lo, hi, y, jac, res, z, valid, rr, j_cur, it, success,
                   message, history, segments, colored)


def _finish(theta, names, free, lo, hi, y, jac, res, z, valid, rr, j, it, success, message,
            history, segments, colored) -> OutputErrorResult:
    p = theta.size
    nan = np.full(p, np.nan)
    colored, input_noise = colored
    cov_cr = np.full((p, p), np.nan)
    cov = np.full((p, p), np.nan)
    parts = {}
    at_bound = free & ((theta <= lo) | (theta >= hi))
    if np.all(np.isfinite(res)) and np.isfinite(j):
        w = valid / rr
        ne = BlockNormal(jac, w, res)
        if not ne.identifiability(free, names):
            inv = ne.inverse(free)
            both = np.outer(free, free)
            cov_cr = np.where(both, inv, np.nan)
            cov = cov_cr
            if colored:
                segs = jac.segments if isinstance(jac, BlockJacobian) else (
                    tuple(segments) if segments is not None else ((0, z.shape[0]),))
                cov_mk = inv @ morelli_klein_middle(jac, w, res, segs, p, free) @ inv
                parts["residual_colour"] = cov_mk
                cov = cov_mk
                if input_noise is not None:
                    mid = input_noise(theta, jac, w, free) + white_floor_middle(
                        jac, valid, rr, res, segs)
                    parts["input_noise"] = inv @ mid @ inv
                    cov = combine_covariances(cov_mk, parts["input_noise"], free)
                cov = np.where(both, cov, np.nan)
    std_cr = np.sqrt(np.clip(np.diag(cov_cr), 0, None)) if np.isfinite(cov_cr).any() else nan
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) if np.isfinite(cov).any() else nan
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    with np.errstate(invalid="ignore"):
        hi_i, hi_k = np.nonzero(np.triu(np.abs(np.nan_to_num(corr)) > _RHO_FLAG, k=1))
    flags = [(names[i], names[k], float(corr[i, k])) for i, k in zip(hi_i, hi_k, strict=True)]
    resid = np.where(valid, res, np.nan)
    n_ch = np.maximum(valid.sum(axis=0), 1)
    rms = np.sqrt(np.nansum(resid**2, axis=0) / n_ch)
    return OutputErrorResult(
        params=theta.copy(), names=tuple(names), std=std, std_cr=std_cr, covariance=cov,
        covariance_cr=cov_cr, correlation=corr, high_correlations=tuple(flags),
        free=free.copy(), at_bound=at_bound,
        std_parts={k: np.where(free, np.sqrt(np.clip(np.diag(v), 0, None)), np.nan)
                   for k, v in parts.items()},
        outputs=y, residuals=resid, R=np.asarray(rr, dtype=float), rms=rms,
        theil=theil_u(z, y), cost=float(j), iterations=int(it), success=bool(success),
        message=message, history=tuple(history),
    )

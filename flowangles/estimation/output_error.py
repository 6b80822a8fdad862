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
from flowangles.estimation.fit_options import (
    ParameterSpace,
    ResidualModel,
    StoppingRules,
    grouped_options,
)
from flowangles.estimation.residual_colour import (
    combine_covariances,
    morelli_klein_middle,
    white_floor_middle,
)

__all__ = ["BlockJacobian", "OutputErrorResult", "ParameterSpace", "ResidualModel", "StoppingRules",
           "estimate_output_error", "theil_u"]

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
def _validate(z, theta0, names, free, bounds, R):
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


# ----------------------------------------------------------------------------- the fit's state
@dataclass(frozen=True)
class _Problem:
    """One estimation's model, data and settings, validated: what every step of the fit reads.

    ``valid`` marks the recorded samples of ``z`` (N, m), ``n_ch`` counts them per channel,
    ``r_floor`` is the smallest residual variance of each channel (so that a perfect fit keeps a
    finite cost), ``r_fixed`` the given R or None (relaxation).
    """

    model: Callable
    z: np.ndarray
    valid: np.ndarray
    n_ch: np.ndarray
    r_floor: np.ndarray
    names: tuple
    free: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    r_fixed: np.ndarray | None
    segments: Sequence[tuple[int, int]] | None
    colored: bool
    input_noise: Callable | None

    def evaluate(self, theta: np.ndarray) -> tuple:
        """Outputs (N, m), Jacobian and residuals ``z - y`` (0 where not recorded) at `theta`."""
        y, jac = self.model(theta)
        y = np.asarray(y, dtype=float)
        if y.shape != self.z.shape:
            raise ValueError(f"model returned outputs of shape {y.shape}, expected {self.z.shape}")
        if jac is None:
            jac = _fd_jacobian(self.model, theta, y, self.free)
        return y, jac, np.where(self.valid, self.z - y, 0.0)

    def relax(self, res: np.ndarray) -> np.ndarray:
        """Diagonal R (m,): the mean square residual of each channel (the R minimising Eq. 10
        for these residuals), or the fixed R."""
        if self.r_fixed is not None:
            return self.r_fixed
        return np.maximum((res**2).sum(axis=0) / self.n_ch, self.r_floor)

    def cost(self, res: np.ndarray, rr: np.ndarray) -> float:
        """Eq. 10: ``1/2 sum_k r_k^T R^-1 r_k + 1/2 sum_j N_j ln R_jj``."""
        return float(0.5 * np.sum((res**2).sum(axis=0) / rr)
                     + 0.5 * np.sum(self.n_ch * np.log(rr)))


@dataclass(frozen=True)
class _Step:
    """A Gauss-Newton step from the current estimates, R held.

    ``active``: the free parameters not held on a bound; ``delta`` the step; ``std_cr`` the
    Cramer-Rao standard deviations of the active set; ``predicted`` the cost decrease the
    linearised model predicts; ``cost`` the cost at the current estimates; ``problem`` a
    message naming unidentifiable parameters (then no step), else empty.
    """

    active: np.ndarray
    delta: np.ndarray
    std_cr: np.ndarray
    predicted: float
    cost: float
    problem: str = ""


@dataclass(frozen=True)
class _Trial:
    """The accepted trial of a step: estimates, the model there, and the halvings it took."""

    theta: np.ndarray
    y: np.ndarray
    jac: object
    res: np.ndarray
    halvings: int


@dataclass(frozen=True)
class _EndState:
    """Where the iteration stopped: the estimates, the model's outputs, Jacobian and residuals
    there, R and the cost (Eq. 10), and why it stopped."""

    theta: np.ndarray
    y: np.ndarray
    jac: object
    res: np.ndarray
    rr: np.ndarray
    cost: float
    iterations: int
    success: bool
    message: str
    history: tuple


# ----------------------------------------------------------------------------- estimator
def estimate_output_error(
    model: Callable,
    z: np.ndarray,
    theta0: np.ndarray,
    *,
    parameters: ParameterSpace | None = None,
    residuals: ResidualModel | None = None,
    stopping: StoppingRules | None = None,
    callback: Callable[[dict], None] | None = None,
    **fields_by_name,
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
    parameters : ParameterSpace, optional
        ``names``, ``free``, ``bounds`` of the parameters (default: all free, unbounded).
    residuals : ResidualModel, optional
        ``R`` (default relaxed), ``segments``, ``colored`` (default True), ``input_noise``.
    stopping : StoppingRules, optional
        ``max_iter``, ``ftol``, ``xtol``, ``n_consecutive``, ``max_halvings``.
    callback : callable, optional
        Called after every iteration with its history entry (``iteration``, ``cost``,
        ``halvings``, ``max_step_std``), e.g. to print progress.
    **fields_by_name
        The fields of the three groups by name instead (``names=``, ``free=``,
        ``bounds=``, ``R=``, ``segments=``, ``colored=``, ``input_noise=``, ``max_iter=``,
        ``ftol=``, ``xtol=``, ``n_consecutive=``, ``max_halvings=``), as the keywords of
        :func:`scipy.optimize.least_squares`; any other name is a TypeError.

    Returns
    -------
    OutputErrorResult

    Notes
    -----
    Inside, the fit runs in three steps: :func:`_iterate` (the Gauss-Newton iterations, each a
    :func:`_gauss_newton_step` and :func:`_halve_until_lower`) from a :class:`_Problem` to an
    :class:`_EndState`, then :func:`_result` (covariances, Eq. 10's residual statistics).
    BLAS runs single-threaded during the estimation (:mod:`flowangles.estimation.blas_threads`):
    the products are many and small.
    """
    space, resid, rules = grouped_options({"parameters": parameters, "residuals": residuals,
                                           "stopping": stopping}, fields_by_name)
    z, theta, names, free, lo, hi, r_fixed = _validate(z, theta0, space.names, space.free,
                                                       space.bounds, resid.R)
    valid = np.isfinite(z)
    n_ch = valid.sum(axis=0)
    if np.any(n_ch == 0):
        raise ValueError(f"z has no valid sample in output column(s) {np.flatnonzero(n_ch == 0)}")
    zf = np.where(valid, z, 0.0)
    problem = _Problem(
        model=model, z=z, valid=valid, n_ch=n_ch,
        r_floor=1e-24 + (1e-9 * np.sqrt((zf**2).sum(axis=0) / n_ch)) ** 2,
        names=names, free=free, lo=lo, hi=hi, r_fixed=r_fixed, segments=resid.segments,
        colored=resid.colored, input_noise=resid.input_noise)
    with limited_blas_threads(1):
        return _result(problem, _iterate(problem, theta, rules, callback))


def _iterate(problem: _Problem, theta: np.ndarray, rules: StoppingRules,
             callback) -> _EndState:
    """Gauss-Newton steps with R held, R relaxed after each accepted one, until a rule stops."""
    history: list[dict] = []

    def record(entry: dict) -> None:
        history.append(entry)
        if callback is not None:
            callback(entry)

    y, jac, res = problem.evaluate(theta)
    if not np.all(np.isfinite(res)):
        return _EndState(theta, y, jac, res, problem.relax(res), np.inf, 0, False,
                         "model outputs are not finite at the start values", ())
    rr = problem.relax(res)
    j_cur = problem.cost(res, rr)
    small = 0
    success, message = False, f"maximum number of iterations ({rules.max_iter}) reached"
    it = 0
    for it in range(1, rules.max_iter + 1):
        step = _gauss_newton_step(problem, theta, jac, res, rr, check=it == 1)
        if step.problem:
            success, message = False, step.problem
            break
        jac = None  # one Jacobian in memory at a time: the trial's replaces it
        trial = _halve_until_lower(problem, theta, step, rr, rules.max_halvings)
        if trial is None:
            y, jac, res = problem.evaluate(theta)  # the Jacobian at theta again, for the covariance
            success = step.predicted <= rules.ftol * max(1.0, abs(j_cur))
            message = ("converged: no further decrease of the cost" if success else
                       f"the cost could not be reduced after {rules.max_halvings} step halvings")
            record({"iteration": it, "cost": j_cur, "halvings": int(rules.max_halvings),
                    "max_step_std": 0.0})
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            rel_step = np.where(step.active, np.abs(trial.theta - theta) / step.std_cr, 0.0)
        max_step_std = float(np.nanmax(rel_step)) if rel_step.size else 0.0
        theta, y, jac, res = trial.theta, trial.y, trial.jac, trial.res
        rr = problem.relax(res)
        j_new = problem.cost(res, rr)
        record({"iteration": it, "cost": j_new, "halvings": trial.halvings,
                "max_step_std": max_step_std})
        trial = None
        small = small + 1 if abs(j_cur - j_new) <= rules.ftol * max(1.0, abs(j_new)) else 0
        j_cur = j_new
        if small >= rules.n_consecutive:
            success, message = True, f"converged: relative cost change below {rules.ftol:g}"
            break
        if max_step_std <= rules.xtol:
            success, message = (True, f"converged: all steps below {rules.xtol:g} standard "
                                      "deviations")
            break
    return _EndState(theta, y, jac, res, rr, j_cur, it, success, message, tuple(history))


def _gauss_newton_step(problem: _Problem, theta: np.ndarray, jac, res: np.ndarray,
                       rr: np.ndarray, check: bool) -> _Step:
    """The bounded-variable Gauss-Newton step from `theta` (Jategaonkar 2000), R held: a
    parameter on a bound whose gradient points outward is held there for the step. With
    `check` (the first iteration), first the identifiability of the active parameters."""
    w = problem.valid / rr
    ne = BlockNormal(jac, w, res)
    g = ne.gradient()
    at_lo, at_hi = theta <= problem.lo, theta >= problem.hi
    active = problem.free & ~((at_lo & (g < 0)) | (at_hi & (g > 0)))
    none = np.zeros(0)
    problem_msg = ne.identifiability(active, problem.names) if check else ""
    if problem_msg:
        return _Step(active, none, none, 0.0, np.nan, problem_msg)
    delta = ne.solve(active, g)
    std_cr = np.sqrt(np.clip(ne.inverse_diagonal(active), 0, None))
    return _Step(active, delta, std_cr, 0.5 * float(g @ delta), problem.cost(res, rr))


def _halve_until_lower(problem: _Problem, theta: np.ndarray, step: _Step, rr: np.ndarray,
                       max_halvings: int) -> _Trial | None:
    """The step, clipped to the bounds and halved until the cost (R held) is not above the
    current one, up to `max_halvings` times; None when it never is."""
    delta = step.delta
    for k in range(int(max_halvings) + 1):
        trial = np.clip(theta + delta, problem.lo, problem.hi)
        y_t = jac_t = res_t = None  # the last trial's Jacobian freed before the next
        y_t, jac_t, res_t = problem.evaluate(trial)
        j_t = problem.cost(res_t, rr) if np.all(np.isfinite(res_t)) else np.inf
        if j_t <= step.cost:
            return _Trial(trial, y_t, jac_t, res_t, k)
        delta = 0.5 * delta
    return None


# ----------------------------------------------------------------------------- the result
def _covariances(problem: _Problem, end: _EndState) -> tuple:
    """Cramer-Rao covariance ``M^-1``, the corrected covariance (Morelli-Klein, and with an
    input-noise model the larger of that and the model-based one) and its parts, all (p, p)
    with NaN rows for fixed parameters; NaN throughout when the end state is not finite or
    the information matrix singular."""
    p, free = end.theta.size, problem.free
    cov_cr = np.full((p, p), np.nan)
    cov = np.full((p, p), np.nan)
    parts = {}
    if not (np.all(np.isfinite(end.res)) and np.isfinite(end.cost)):
        return cov_cr, cov, parts
    w = problem.valid / end.rr
    ne = BlockNormal(end.jac, w, end.res)
    if ne.identifiability(free, problem.names):
        return cov_cr, cov, parts
    inv = ne.inverse(free)
    both = np.outer(free, free)
    cov_cr = np.where(both, inv, np.nan)
    if not problem.colored:
        return cov_cr, cov_cr, parts
    jac = end.jac
    segs = jac.segments if isinstance(jac, BlockJacobian) else (
        tuple(problem.segments) if problem.segments is not None else ((0, problem.z.shape[0]),))
    cov_mk = inv @ morelli_klein_middle(jac, w, end.res, segs, p, free) @ inv
    parts["residual_colour"] = cov_mk
    cov = cov_mk
    if problem.input_noise is not None:
        mid = problem.input_noise(end.theta, jac, w, free) + white_floor_middle(
            jac, problem.valid, end.rr, end.res, segs)
        parts["input_noise"] = inv @ mid @ inv
        cov = combine_covariances(cov_mk, parts["input_noise"], free)
    return cov_cr, np.where(both, cov, np.nan), parts


def _result(problem: _Problem, end: _EndState) -> OutputErrorResult:
    """The result at the end state: standard deviations, correlations and their flags,
    residuals and their statistics per channel."""
    names, free, valid = problem.names, problem.free, problem.valid
    nan = np.full(end.theta.size, np.nan)
    cov_cr, cov, parts = _covariances(problem, end)
    std_cr = np.sqrt(np.clip(np.diag(cov_cr), 0, None)) if np.isfinite(cov_cr).any() else nan
    std = np.sqrt(np.clip(np.diag(cov), 0, None)) if np.isfinite(cov).any() else nan
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    with np.errstate(invalid="ignore"):
        hi_i, hi_k = np.nonzero(np.triu(np.abs(np.nan_to_num(corr)) > _RHO_FLAG, k=1))
    flags = [(names[i], names[k], float(corr[i, k])) for i, k in zip(hi_i, hi_k, strict=True)]
    resid = np.where(valid, end.res, np.nan)
    n_ch = np.maximum(valid.sum(axis=0), 1)
    rms = np.sqrt(np.nansum(resid**2, axis=0) / n_ch)
    return OutputErrorResult(
        params=end.theta.copy(), names=tuple(names), std=std, std_cr=std_cr, covariance=cov,
        covariance_cr=cov_cr, correlation=corr, high_correlations=tuple(flags),
        free=free.copy(), at_bound=free & ((end.theta <= problem.lo) | (end.theta >= problem.hi)),
        std_parts={k: np.where(free, np.sqrt(np.clip(np.diag(v), 0, None)), np.nan)
                   for k, v in parts.items()},
        outputs=end.y, residuals=resid, R=np.asarray(end.rr, dtype=float), rms=rms,
        theil=theil_u(problem.z, end.y), cost=float(end.cost), iterations=int(end.iterations),
        success=bool(end.success), message=end.message, history=end.history,
    )

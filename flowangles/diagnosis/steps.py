"""The building blocks of :func:`flowangles.diagnosis.diagnose`: a fit of a model spec, the
score tests of candidates at a fit, the standard deviations under the noise floor, and the
acceptance tests of a refit (likelihood ratio scaled for colour, BIC, Wald, relevance).

Score tests (:func:`score_tests`): for candidate columns ``S_c`` beside the current model's
``S_t`` (weights ``W = R^-1``), the efficient score ``g = S_c^T W r - M_ct M_tt^-1 S_t^T W r``
(the score projected off the column space of the current Jacobian), its model variance
``C = M_cc - M_ct M_tt^-1 M_tc`` and its variance under the coloured residuals
``V = A Mid A^T`` (``A = [-M_ct M_tt^-1, I]``, ``Mid`` the Morelli-Klein middle matrix of
:mod:`flowangles.estimation.residual_colour`, or the noise-floor one of
:mod:`flowangles.estimation.imu_noise`); the statistic ``g^T V^-1 g`` is chi-square with the
candidate's degrees of freedom under the null. Collinearity of two candidates on the data is the
canonical correlation of their orthogonalized signatures, from ``C``; a candidate whose information
beside the current model is below 1e-7 of its own is *absorbed* (not identifiable, e.g. upwash
beside K).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import chi2, norm

from flowangles.diagnosis.effect_models import EffectData, EffectModel, ModelSpec
from flowangles.diagnosis.effects import Candidate
from flowangles.estimation.block_normal import BlockJacobian, BlockNormal, jacobian_product
from flowangles.estimation.imu_noise import noise_middle, white_variance
from flowangles.estimation.output_error import OutputErrorResult, estimate_output_error
from flowangles.estimation.residual_colour import morelli_klein_middle

__all__ = ["Fit", "ScoreOptions", "ScoreStep", "ScoreTable", "acceptance", "fit_spec",
           "floor_std", "new_params", "score_step", "score_tests", "start_for"]

_ABSORBED = 1e-7


@dataclass(frozen=True)
class ScoreTable:
    """Score tests of candidate groups at the current fit.

    Attributes
    ----------
    statistic : ndarray (k,)
        Robust (coloured-residual) statistic ``g^T V^-1 g``.
    statistic_white : ndarray (k,)
        ``g^T C^-1 g`` (white residuals).
    dof : ndarray of int (k,)
    p_value : ndarray (k,)
        ``chi2.sf(statistic, dof)``.
    step : tuple of ndarray
        One-step estimate ``C^-1 g`` of each candidate's parameters.
    step_std : tuple of ndarray
        Its standard deviations ``sqrt(diag(C^-1 V C^-1))`` (the V the statistic used).
    inflation : ndarray (k,)
        Mean eigenvalue of ``C^-1 V``: the variance inflation by coloured residuals.
    residual_correlation : ndarray (k,)
        ``sqrt(g^T C^-1 g / r^T W r)``: correlation of the residual with the orthogonalized
        signature.
    correlation : ndarray (k, k)
        Canonical correlations between the orthogonalized signatures.
    absorbed : ndarray of bool (k,)
        Candidates whose signature lies in the current column space (relative information
        below 1e-7): not identifiable beside the current model.
    absorbed_by : tuple of int
        For each, the current parameter column most correlated with the signature.
    """

    statistic: np.ndarray
    statistic_white: np.ndarray
    dof: np.ndarray
    p_value: np.ndarray
    step: tuple
    step_std: tuple
    inflation: np.ndarray
    residual_correlation: np.ndarray
    correlation: np.ndarray
    absorbed: np.ndarray
    absorbed_by: tuple


def _inv_sqrt(a: np.ndarray) -> np.ndarray:
    w, v = np.linalg.eigh(0.5 * (a + a.T))
    w = np.where(w > w.max() * 1e-12, w, np.inf) if w.size else w
    return v @ np.diag(1.0 / np.sqrt(w)) @ v.T


_PER_PASS = 4
"""Candidates whose one-step residual and orthogonalized signature are formed in one pass
over the Jacobian (a product with 2-4 columns each)."""


def _conclude_test(stat_n: float, vk: np.ndarray, ck_inv: np.ndarray, dof: int) -> tuple:
    """A candidate's statistic, p-value, variance inflation and one-step std."""
    infl = float(np.mean(np.linalg.eigvals(ck_inv @ vk).real))
    return (stat_n, float(chi2.sf(stat_n, dof)), infl,
            np.sqrt(np.clip(np.diag(ck_inv @ vk @ ck_inv), 0.0, None)))


@dataclass(frozen=True)
class ScoreOptions:
    """How :func:`score_tests` forms the variance of the scores.

    Attributes
    ----------
    screen : float
        Candidates whose white-residual statistic exceeds `screen` get the variance ``V``
        from the colour of the residual *after* a one-step fit of the candidate beside the
        current parameters, ``r - S (M^-1 g)``: the residual of the null still holds the
        effect itself, whose colour would otherwise inflate its own variance (and take the
        test's power). Under the null the two residuals differ by one fitted direction.
    noise : ndarray (p, p), optional
        Covariance of ``S^T W r`` under a model of the noise floor
        (:func:`flowangles.estimation.imu_noise.noise_middle`); then the statistic is the
        smaller of ``g^T (A noise A^T)^-1 g`` and the residual-colour one (the latter
        computed only where the former exceeds `screen`: below it the candidate fails either
        way).
    alternative : bool
        False: the residual-colour variance from the residual of the null itself (the
        conservative choice when the residual holds strong random colour, turbulence).
    map_jobs : callable, optional
        ``map_jobs(fn, n) -> [fn(0), ..., fn(n - 1)]``, e.g. in forked processes
        (:meth:`flowangles.diagnosis.pool.RefitPool.map_forked`): the one-step residuals'
        colour of the candidates past the screen, :data:`_PER_PASS` candidates a job (the same
        jobs, the same results, wherever they run). Default: one after another, here.
    """

    screen: float = 0.0
    noise: np.ndarray | None = None
    alternative: bool = True
    map_jobs: Callable[[Callable[[int], object], int], list] | None = None


def _segment_width(jac) -> int:
    """Columns a segment of `jac` touches at most (its shared and its own local ones)."""
    if isinstance(jac, BlockJacobian):
        return jac.shared.shape[2] + max((blk.shape[2] for blk in jac.local), default=0)
    return jac.shape[2]


def _alternative_middles(jac, w: np.ndarray, r: np.ndarray, segments, cols: list) -> list:
    """For each candidate of a pass, ``(d, e)`` its one-step parameter change (p,) and the
    map to its orthogonalized signature (p, k): the Morelli-Klein middle matrix (k, k) of the
    signature ``S e`` with the residual after the one-step fit, ``r - S d``; one product with
    the Jacobian for the whole pass.

    A candidate of more columns than a segment touches (a zero shift of every maneuver) gets
    ``e^T Mid e``, ``Mid`` the middle matrix of the Jacobian's own columns, segment by
    segment (the same by linearity): its signature over all samples would be an array of
    (N, m, k), quadratic in the campaign's size (4 GB at 160 maneuvers)."""
    p = cols[0][1].shape[0] if cols else 0
    wide = [e.shape[1] > _segment_width(jac) for _, e in cols]
    prod = jacobian_product(jac, np.hstack([c for (d, e), wd in zip(cols, wide, strict=True)
                                            for c in ((d,) if wd else (d, e))]))
    out, o = [], 0
    for (_d, e), wd in zip(cols, wide, strict=True):
        ng = e.shape[1]
        r_alt = np.where(w > 0, r - prod[:, :, o], 0.0)
        if wd:
            o += 1
            sub = np.flatnonzero(np.any(e != 0.0, axis=1))
            mask = np.zeros(p, bool)
            mask[sub] = True
            mid = morelli_klein_middle(jac, w, r_alt, segments, p, mask)[np.ix_(sub, sub)]
            out.append(e[sub].T @ mid @ e[sub])
            continue
        proj = prod[:, :, o + 1:o + 1 + ng]
        o += 1 + ng
        out.append(morelli_klein_middle(proj, w, r_alt, segments, ng, np.ones(ng, bool)))
    return out


def score_tests(jac, w: np.ndarray, r: np.ndarray, current: np.ndarray,
                groups: Sequence[np.ndarray], segments,
                options: ScoreOptions = ScoreOptions()) -> ScoreTable:
    """Score tests of candidate parameter groups at a fit of the current parameters.

    Parameters
    ----------
    jac : BlockJacobian or ndarray (N, m, p)
        Sensitivities of the current and the candidate parameters, at the fit (candidates at
        their null values).
    w : ndarray (N, m)
        ``1/R_jj`` on compared samples, 0 elsewhere.
    r : ndarray (N, m)
        Residuals at the fit (0 where not compared).
    current : ndarray of bool (p,)
        The current model's free parameters.
    groups : sequence of int arrays
        Columns of each candidate (disjoint, outside `current`).
    segments : sequence of (int, int)
    options : ScoreOptions
        The screen, the noise-floor model, the variance of the null or of the one-step
        alternative, and where the jobs run (see :class:`ScoreOptions`).
    """
    screen, noise, alternative = options.screen, options.noise, options.alternative
    current = np.asarray(current, bool)
    p = current.size
    cand = np.concatenate([np.asarray(g, int) for g in groups]) if groups else np.zeros(0, int)
    if cand.size and (current[cand].any() or np.unique(cand).size != cand.size):
        raise ValueError("groups must be disjoint and outside the current parameters")
    ne = BlockNormal(jac, w, r)
    m_full, g_full = ne.dense(), ne.gradient()
    th = np.flatnonzero(current)
    m_tt = m_full[np.ix_(th, th)]
    x = np.linalg.solve(m_tt, m_full[np.ix_(th, cand)])
    c = m_full[np.ix_(cand, cand)] - m_full[np.ix_(cand, th)] @ x
    g = g_full[cand] - x.T @ g_full[th]
    free = current.copy()
    free[cand] = True
    if noise is None or not alternative:
        # A Mid A^T, Mid the middle matrix of the current and candidate columns, segment by
        # segment (the same as the middle matrix of the orthogonalized signatures S A^T by
        # linearity, without an array of those signatures as large as the data; the
        # cancellation costs a relative eps / 1e-7 at most, the absorbed limit)
        sub = np.concatenate([th, cand])
        mask = np.zeros(p, bool)
        mask[sub] = True
        mid = morelli_klein_middle(jac, w, r, segments, p, mask)[np.ix_(sub, sub)]
        a_all = np.hstack([-x.T, np.eye(cand.size)])
        v = a_all @ mid @ a_all.T
    else:
        v = c  # placeholder: replaced per candidate below
    rwr = float(np.sum(w * r * r))
    k = len(groups)
    stat, white, dof, pval, infl, rc = (np.zeros(k) for _ in range(6))
    steps, step_std, ranges, start = [], [], [], 0
    absorbed, by = np.zeros(k, bool), []
    diag = np.sqrt(np.clip(np.diag(m_full), 1e-300, None))
    pending = []    # (i, sl, ck_inv, gk, stat_n, vk): the residual-colour variance to come
    for i, grp in enumerate(groups):
        sl = slice(start, start + len(grp))
        start += len(grp)
        ranges.append(sl)
        ck, vk, gk = c[sl, sl], v[sl, sl], g[sl]
        v_null = vk
        rel = np.diag(ck) / np.clip(np.diag(m_full)[grp], 1e-300, None)
        corr_t = np.abs(m_full[np.ix_(grp, th)] / np.outer(diag[grp], diag[th]))
        by.append(int(th[np.argmax(corr_t.max(axis=0))]))
        dof[i] = len(grp)
        if np.min(rel) < _ABSORBED:
            absorbed[i] = True
            stat[i], white[i], pval[i], infl[i] = 0.0, 0.0, 1.0, 1.0
            steps.append(np.zeros(len(grp)))
            step_std.append(np.full(len(grp), np.inf))
            continue
        ck_inv = np.linalg.inv(ck)
        steps.append(ck_inv @ gk)
        step_std.append(None)
        white[i] = float(gk @ ck_inv @ gk)
        stat_n = np.inf
        if noise is not None:
            sub = np.concatenate([th, grp])
            a_k = np.hstack([-x[:, sl].T, np.eye(len(grp))])
            vn = a_k @ noise[np.ix_(sub, sub)] @ a_k.T
            stat_n = float(gk @ np.linalg.pinv(vn, rcond=1e-12, hermitian=True) @ gk)
            vk = vn
        if not alternative:
            stat_e = float(gk @ np.linalg.pinv(v_null, rcond=1e-12, hermitian=True) @ gk)
            if stat_e < stat_n:
                stat_n, vk = stat_e, v_null
        elif stat_n > screen and white[i] > screen:
            pending.append((i, sl, ck_inv, gk, stat_n, vk))
            continue
        elif noise is None:
            stat_n = float(gk @ np.linalg.pinv(vk, rcond=1e-12, hermitian=True) @ gk)
        stat[i], pval[i], infl[i], step_std[i] = _conclude_test(stat_n, vk, ck_inv,
                                                                len(grp))
    # the one-step fits' residuals and the orthogonalized signatures of the pending
    # candidates, a few candidates' columns per pass over the Jacobian (a job each)
    passes = []
    for part in range(0, len(pending), _PER_PASS):
        cols = []
        for i, sl, *_ in pending[part:part + _PER_PASS]:
            grp = groups[i]
            sub = np.concatenate([th, grp])
            d = np.zeros(p)
            d[sub] = np.linalg.solve(m_full[np.ix_(sub, sub)], g_full[sub])
            e = np.zeros((p, len(grp)))
            e[th] = -x[:, sl]
            e[grp, np.arange(len(grp))] = 1.0
            cols.append((d[:, None], e))
        passes.append(cols)

    def job(k: int) -> list:
        return _alternative_middles(jac, w, r, segments, passes[k])

    map_jobs = options.map_jobs or (lambda fn, n: [fn(k) for k in range(n)])
    middles = [ve for part in map_jobs(job, len(passes)) for ve in part]
    for (i, _sl, ck_inv, gk, stat_n, vk), ve in zip(pending, middles, strict=True):
        stat_e = float(gk @ np.linalg.pinv(ve, rcond=1e-12, hermitian=True) @ gk)
        if stat_e < stat_n:
            stat_n, vk = stat_e, ve
        stat[i], pval[i], infl[i], step_std[i] = _conclude_test(stat_n, vk, ck_inv,
                                                                len(groups[i]))
    rc = np.where(absorbed | (rwr <= 0), 0.0,
                  np.sqrt(np.clip(white, 0.0, None) / max(rwr, 1e-300)))
    corr = np.eye(k)
    isq = [None if absorbed[i] else _inv_sqrt(c[s, s]) for i, s in enumerate(ranges)]
    for i in range(k):
        for j in range(i + 1, k):
            if isq[i] is None or isq[j] is None:
                continue
            cc = isq[i] @ c[ranges[i], ranges[j]] @ isq[j]
            corr[i, j] = corr[j, i] = float(np.linalg.svd(cc, compute_uv=False).max())
    return ScoreTable(stat, white, dof.astype(int), pval, tuple(steps), tuple(step_std), infl,
                      rc, corr, absorbed, tuple(by))


@dataclass(frozen=True)
class Fit:
    """A model spec, its model and its output error estimate."""

    spec: ModelSpec
    model: EffectModel
    result: OutputErrorResult

    @property
    def values(self) -> dict:
        """Estimates by parameter name."""
        return dict(zip(self.result.names, self.result.params, strict=True))


def fit_spec(data: EffectData, spec: ModelSpec, start: Mapping | None = None,
             max_iter: int = 30, keep: bool = False) -> Fit:
    """Estimate the model of `spec` from `start` (values by name) by the output error method;
    the model's caches released afterwards (:meth:`EffectModel.release`) unless `keep`, which
    also keeps the last evaluation's Jacobian (the fit's, for :func:`floor_std`: one
    evaluation less per refit, one Jacobian more in memory while the fit runs)."""
    model = EffectModel(data, spec, start)
    model.keep_last = keep
    res = estimate_output_error(model, data.z, model.theta0, names=model.names, free=model.free,
                                bounds=(model.lower, model.upper), colored=True,
                                max_iter=max_iter)
    if not keep:
        model.release()
    return Fit(spec, model, res)


@dataclass(frozen=True)
class ScoreStep:
    """Score tests of candidates at a fit: the candidates, their table and the parameter names
    of the model with all of them (the table's column indices refer to it)."""

    candidates: tuple
    table: ScoreTable
    names: tuple


def score_step(data: EffectData, fit: Fit, cands: Sequence[Candidate],
               screen: float = 0.0, draws: np.ndarray | None = None,
               alternative: bool = True, forked=None) -> ScoreStep:
    """Score tests of `cands` at `fit` (all candidates added at their null values); `screen`
    and `alternative` as for :class:`ScoreOptions`, `draws` the input-noise output
    perturbations of :func:`~flowangles.estimation.imu_noise.input_noise_outputs` (None: no
    noise-floor model). `forked`, optional: ``forked(fn, n)`` starts the jobs ``fn(0..n-1)``
    elsewhere and returns the callable that waits for their results
    (:meth:`flowangles.diagnosis.pool.RefitPool.start_forked`): the outputs of the gyro
    terms' forward differences while this process forms the rest of the Jacobian, and the
    jobs of :class:`ScoreOptions`."""
    spec = fit.spec
    for c in cands:
        spec = spec.plus(c)
    start = fit.values
    sup = EffectModel(data, spec, start)
    perturbed = None
    names = sup.base.differenced
    if forked is not None and names:
        tb = sup.split(sup.theta0)[0]
        outs = forked(lambda k: sup.base.perturbed_outputs(tb, names[k]), len(names))

        def perturbed():
            return dict(zip(names, outs(), strict=True))
    y, jac = sup(sup.theta0, perturbed)
    ok = np.isfinite(data.z)
    res = np.where(ok, data.z - y, 0.0)
    w = ok / fit.result.R
    current = np.zeros(len(sup.names), bool)
    index = {n: i for i, n in enumerate(sup.names)}
    for n, f in zip(fit.result.names, fit.result.free, strict=True):
        current[index[n]] = f
    groups = []
    for c in cands:
        if c.parameters == ("wind",):
            groups.append(np.array([i for i, n in enumerate(sup.names)
                                    if n.startswith("wind_") and n not in fit.result.names]))
        else:
            groups.append(np.array([index[p] for p in c.parameters]))
    noise = None
    if draws is not None:
        white = white_variance(fit.result.residuals, data.segments)
        noise = noise_middle(jac, w, white, draws)
    table = score_tests(jac, w, res, current, groups, data.segments,
                        ScoreOptions(screen, noise, alternative, None if forked is None else (
                            lambda fn, n: forked(fn, n)())))
    return ScoreStep(tuple(cands), table, sup.names)


def new_params(fit: Fit, before: Fit) -> np.ndarray:
    return np.array([i for i, n in enumerate(fit.result.names)
                     if n not in before.result.names and fit.result.free[i]])


def floor_std(fit: Fit, data: EffectData, draws: np.ndarray | None) -> np.ndarray:
    """Standard deviations of `fit`'s estimates under the noise-floor model (NaN if fixed)."""
    r = fit.result
    free = r.free & np.isfinite(np.diag(r.covariance_cr))
    if draws is None or not free.any():
        return np.full(r.params.size, np.nan)
    jac = fit.model.jacobian_at(r.params)
    fit.model.release()
    ok = np.isfinite(data.z)
    mid = noise_middle(jac, ok / r.R, white_variance(r.residuals, data.segments), draws)
    inv = np.where(np.outer(free, free), np.nan_to_num(r.covariance_cr), 0.0)
    cov = inv @ mid @ inv
    out = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return np.where(free, out, np.nan)


def acceptance(fit: Fit, before: Fit, level: float, wald_threshold: float, n_samples: int,
               std_floor: np.ndarray, min_rms_drop: float = 0.0) -> dict:
    """Likelihood ratio (scaled for colour), BIC and Wald tests of `fit` against `before`.

    The standard deviation of a new parameter is the larger of `fit`'s (coloured residuals)
    and `std_floor`; ``kappa = (std / std_cr)^2`` (mean over the new parameters, >= 1)
    scales the likelihood ratio ``2 dJ``; accepted when ``chi2.sf(2 dJ / kappa, dof) <
    level``, ``2 dJ / kappa > dof ln N`` and ``|value| / std > wald_threshold`` (several
    parameters: the Wald statistic beyond the two-sided tail of that many sigma) and the
    residual RMS of some output channel falls by at least the fraction `min_rms_drop`.
    """
    idx = new_params(fit, before)
    r = fit.result
    d_j = before.result.cost - r.cost
    dof = idx.size
    std = np.fmax(r.std[idx], std_floor[idx])
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = float(np.nanmean((std / r.std_cr[idx]) ** 2))
    kappa = max(kappa, 1.0) if np.isfinite(kappa) else np.inf
    lr = 2.0 * d_j / kappa
    p_lr = float(chi2.sf(lr, dof)) if lr > 0 else 1.0
    v = r.params[idx]
    cov = r.covariance[np.ix_(idx, idx)]
    cov = cov * np.outer(std / r.std[idx], std / r.std[idx])
    if dof == 1:
        wald = float(abs(v[0]) / std[0]) if std[0] > 0 else 0.0
        wald_ok = wald > wald_threshold
    else:
        try:
            wald = float(v @ np.linalg.solve(cov, v))
        except np.linalg.LinAlgError:
            wald = 0.0
        wald_ok = wald > chi2.isf(2 * norm.sf(wald_threshold), dof)
    d_bic = lr - dof * np.log(n_samples)
    r0 = before.result.rms
    drop = float(np.max(np.where(r0 > 0, 1.0 - r.rms / np.where(r0 > 0, r0, 1.0), 0.0)))
    ok = bool(r.success and p_lr < level and d_bic > 0 and wald_ok and drop >= min_rms_drop
              and np.all(np.isfinite(std)))
    return {"accepted": ok, "cost_drop": d_j, "kappa": kappa, "lr": lr, "p_lr": p_lr,
            "delta_bic": float(d_bic), "wald": wald, "dof": dof, "rms_drop": drop,
            "std": std.tolist(),
            "std_floor": std_floor[idx].tolist()}


def start_for(c: Candidate, fit: Fit, step: np.ndarray, dt: float) -> dict:
    """Start values of a refit with `c`: `fit`'s estimates; a lag from the score's one-step
    estimate (the discrete lag is flat at T = 0), at least two samples `dt`."""
    start = fit.values
    if c.effect == "sensor_lag":  # the lag is flat at T = 0: start from the score's step
        start[c.parameters[0]] = float(np.clip(abs(step[0]) if step.size else 0.0,
                                               2 * dt, 0.5))
    return start

"""Model discrepancy diagnosis: locate the mismatch, name the missing physics, model it, refit.

:func:`diagnose` starts from the contract's starting model (Eq. 4: K and bias of ``pda``,
``pdb``, accelerometer biases and initial conditions, the probe at its declared position, no
delays, still air, constant K; vanes: scale factor and bias of the angles), fits it by the
output error method and then repeats:

1. **score test** of every candidate of the catalog (:mod:`flowangles.diagnosis.effects`) on the
   residual against its signature, projected off the column space of the current Jacobian,
   with the variance under the coloured residuals (:func:`~flowangles.estimation.residual_analysis.
   score_tests`); significant when ``p < alpha / n_candidates`` (Bonferroni, ``alpha = 0.01``
   per step);
2. the three most significant candidates and the collinear partners of the first
   (canonical correlation of the orthogonalized signatures above 0.95) are each added and
   the *whole* model re-estimated;
3. a refit is **accepted** when (a) the likelihood-ratio gain ``2 dJ / kappa`` is
   significant at ``alpha / n_candidates`` (chi-square, the candidate's dof; ``kappa`` the
   variance inflation by coloured residuals, ``(std / std_cr)^2`` of the new parameters),
   (b) BIC improves (``2 dJ / kappa > dof ln N``, N compared samples) and (c) the parameter
   is well determined: ``|value| / std > 4`` with the coloured-residual std (several
   parameters: the Wald statistic beyond the same two-sided 4-sigma level), and (d) it
   matters: the residual RMS of some channel falls by at least 3 %;
4. of the accepted refits (the three most significant candidates and the collinear partners
   of the first) the one of lowest BIC (cost plus ``dof ln N / 2``) wins; a collinear one
   whose BIC is not worse by a significant amount (twice the difference over the larger
   ``kappa``, against chi-square(1) at the step's level) makes the pair **ambiguous**
   (reported with the maneuver that would separate them; the best is kept as the working
   model, neither named a finding);
5. backward step: an earlier finding that the new one leaves poorly determined
   (``|value| / std`` below the threshold) is withdrawn when removing it passes the
   acceptance tests the other way round.

The loop ends when no candidate is significant or no refit is accepted. Then **turbulence**:
coloured residuals (excess over the noise floor above 3) in every air-data channel (flow
angles, vtas) in at least half the maneuvers with the attitudes at their floor, that no
deterministic term explained; and the **unexplained** rest: every channel and maneuver still
above the noise floor (RMS more than twice what white noise and the integrated IMU noise
predict), with its time window and frequency band. When the starting
residuals already show that pattern (rough air), the tests take the colour from the residual
of the null (which holds the gusts) instead of the one-step refit, and the refits' standard
deviations are at least the one-step estimate's, and a finding needs twice the Wald threshold
(:data:`ROUGH_AIR_WALD`): conservative, since the output error method cannot follow gusts.

Standard deviations are the larger of the coloured-residual one (Morelli & Klein) and the
one under the noise floor of :mod:`flowangles.estimation.imu_noise` (white output noise plus the
input noise integrated by the reconstruction); the score statistic likewise is the smaller.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.stats import chi2

from flowangles.diagnosis.effect_models import (
    EffectData,
    Installation,
    prepare_data,
    start_spec,
)
from flowangles.diagnosis.effects import CATALOG, PLAUSIBLE, candidates, separating_maneuver
from flowangles.diagnosis.physical_bounds import (
    ALONG_PATH_TOLERANCE,
    ONE_G_TOLERANCE,
    OneG,
    steady_one_g,
)
from flowangles.diagnosis.pool import RefitPool
from flowangles.diagnosis.result import (
    Ambiguity,
    DiagnosisResult,
    Unexplained,
    make_finding,
    turbulence_finding,
    turbulence_pattern,
)
from flowangles.diagnosis.steps import (
    Fit,
    acceptance,
    fit_spec,
    floor_std,
    new_params,
    score_step,
    start_for,
)
from flowangles.estimation.blas_threads import limited_blas_threads
from flowangles.estimation.imu_noise import predicted_rms, white_variance
from flowangles.estimation.observability import observability
from flowangles.estimation.residual_analysis import EXCESS_THRESHOLD, localise
from flowangles.model.kinematic_equations import Conventions
from flowangles.model.maneuver_channels import AirDataCorrections

__all__ = ["ROUGH_AIR_WALD", "DiagnosisConfig", "DiagnosisResult", "diagnose"]

ROUGH_AIR_WALD = 2.0
"""In rough air the Wald threshold is this many times the configured one: gusts also move
the aircraft, so they correlate with the signatures and bias the output error estimates
beyond what any residual-based standard deviation shows."""


@dataclass(frozen=True)
class DiagnosisConfig:
    """Options of :func:`diagnose`.

    Attributes
    ----------
    probe_position_m, imu_position_m, gps_antenna_m : tuple of 3 float
        Declared positions [m] (``gps_antenna_m`` None: no GPS outputs, wind unobservable).
    k_alpha_per_deg, k_beta_per_deg : float
        Manufacturer's K [1/deg] (start values).
    start_estimate : tuple of str, optional
        Parameters of the starting model (default the contract's).
    effects : tuple of str, optional
        Catalog effects to consider (default all).
    alpha : float
        False-alarm probability per step over all candidates (Bonferroni).
    wald_threshold : float
        ``|value| / std`` needed [-].
    min_rms_drop : float
        A finding must lower the residual RMS of some output channel by this fraction (it
        must matter: once a large effect is modelled, second-order leftovers of the model
        itself -- interpolation, a term that is only approximately right -- are significant
        on thousands of samples yet change the residual by a percent or less; on the
        benchmark the smallest true finding lowered it by 5.7 %, the leftovers by 0.3-1.7 %).
    collinear : float
        Canonical correlation above which two candidates are confusable on the data.
    max_findings, max_refits : int
        Findings at most; candidates refitted per step at most.
    turbulence_excess : float
        Excess over the noise floor that flags turbulence.
    margin_s : float
        Samples within this time [s] of each maneuver's ends are not compared.
    pst_nb_position_error : tuple of 3 float, optional
        Known noseboom position error (``position_error.json``), corrects pdyn.
    pst_position_error : tuple of 3 float, optional
        The basic static system's position error (``position_error.json``'s ``basic`` fit),
        corrects ``pst`` and hence ``h`` and ``vtas``.
    static_port_position_m : tuple of 3 float, optional
        The basic static ports from the c.g., body axes [m] (``[aircraft]
        static_port_position_m``): ``h`` and ``vtas`` are made the c.g.'s.
    geometric_height : bool
        The pressure altitude's increments made geometric through ``oat`` (needs ``oat``).
    max_iter : int
        Gauss-Newton iterations per fit.
    noise_draws : int
        Monte Carlo draws of the input noise for the noise-floor model
        (:mod:`flowangles.estimation.imu_noise`); 0: residual colour only.
    seed : int
        Seed of those draws.
    conventions : Conventions
        Gravity and the sideslip definition of the reconstruction.
    workers : int
        Processes that refit the candidates of a step side by side
        (:class:`~flowangles.diagnosis.pool.RefitPool`; 1: in this process). The result is
        the same: each refit is the same computation wherever it runs.
    vane_position_m : tuple of 3 float, optional
        The vanes recorded beside the probe, where they sit elsewhere [m].
    """

    probe_position_m: tuple
    imu_position_m: tuple = (0.0, 0.0, 0.0)
    gps_antenna_m: tuple | None = None
    k_alpha_per_deg: float = 0.079
    k_beta_per_deg: float = 0.079
    start_estimate: tuple | None = None
    effects: tuple | None = None
    alpha: float = 0.01
    wald_threshold: float = 4.0
    min_rms_drop: float = 0.03
    collinear: float = 0.95
    max_findings: int = 6
    max_refits: int = 3
    turbulence_excess: float = 3.0
    margin_s: float = 0.5
    pst_nb_position_error: tuple | None = None
    pst_position_error: tuple | None = None
    static_port_position_m: tuple | None = None
    geometric_height: bool = False
    max_iter: int = 30
    noise_draws: int = 48
    seed: int = 0
    conventions: Conventions = field(default_factory=Conventions)
    workers: int = 1
    vane_position_m: tuple | None = None

    def __post_init__(self) -> None:
        if not 0.0 < self.alpha < 0.5:
            raise ValueError(f"alpha must be within (0, 0.5), got {self.alpha!r}")
        if not self.wald_threshold > 0:
            raise ValueError(f"wald_threshold must be positive, got {self.wald_threshold!r}")
        if not 0.0 <= self.min_rms_drop < 1.0:
            raise ValueError(f"min_rms_drop must be within [0, 1), got {self.min_rms_drop!r}")
        if not 0.0 < self.collinear < 1.0:
            raise ValueError(f"collinear must be within (0, 1), got {self.collinear!r}")
        for name in ("max_findings", "max_refits", "max_iter", "workers"):
            if int(getattr(self, name)) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if self.effects is not None:
            bad = [e for e in self.effects if e not in CATALOG]
            if bad:
                raise ValueError(f"effects: unknown {bad}; known: {', '.join(CATALOG)}")


def diagnose(maneuvers: Mapping, config: DiagnosisConfig,
             progress: Callable[[dict], None] | None = None) -> DiagnosisResult:
    """Diagnose what the starting model leaves out of the data (see the module docstring).

    Parameters
    ----------
    maneuvers : mapping of str to mapping
        Per maneuver its channels (contract names, SI).
    config : DiagnosisConfig
    progress : callable, optional
        Called with ``{"event": "start" | "step" | "finding" | "ambiguous" | "rejected" |
        "end", ...}`` as the diagnosis goes (a finding as soon as it is accepted).

    Returns
    -------
    DiagnosisResult

    Examples
    --------
    Two synthetic maneuvers whose ``az`` reads 2 % too much (a scale factor the starting
    model does not have), then the same flight without it (clean data: no finding):

    >>> import numpy as np
    >>> from flowangles.simulation.synthetic_fpr import synthetic_campaign
    >>> config = DiagnosisConfig(probe_position_m=(8.6, 0.0, 0.5), noise_draws=0)
    >>> truth = {"scale_az": 0.02, "tau_alpha": 0.0, "tau_beta": 0.0}
    >>> maneuvers, _ = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2,
    ...                                   duration_s=20.0, truth=truth)
    >>> result = diagnose(maneuvers, config)
    >>> [(f.effect, f.channel, f"{f.value:.3f}") for f in result.findings]
    [('scale_factor', 'az', '0.020')]
    >>> f = result.findings[0]
    >>> bool(abs(f.value - 0.02) < 4 * f.std), result.final_cost < result.initial_cost
    (True, True)
    >>> clean, _ = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2, duration_s=20.0,
    ...                               truth={**truth, "scale_az": 0.0})
    >>> diagnose(clean, config).findings
    ()
    """
    if not isinstance(config, DiagnosisConfig):
        raise ValueError(f"config must be a DiagnosisConfig, got {type(config).__name__}")
    with limited_blas_threads(1):
        return _diagnose(maneuvers, config, progress or (lambda event: None))


def _diagnose(maneuvers, config: DiagnosisConfig, say) -> DiagnosisResult:
    with RefitPool(config.workers) as pool:
        return _search(maneuvers, config, say, pool)


def _search(maneuvers, config: DiagnosisConfig, say, pool: RefitPool) -> DiagnosisResult:
    data = prepare_data(maneuvers, Installation(config.probe_position_m, config.imu_position_m,
                                                config.gps_antenna_m, config.vane_position_m),
                        (config.k_alpha_per_deg, config.k_beta_per_deg), config.margin_s,
                        conventions=config.conventions,
                        corrections=AirDataCorrections(
                            config.pst_nb_position_error, config.pst_position_error,
                            config.static_port_position_m, config.geometric_height))
    n_samples = int(np.isfinite(data.z).sum())
    first = fit_spec(data, start_spec(data, config.start_estimate), None, config.max_iter)
    if not first.result.success:
        raise ValueError(f"the starting model did not converge: {first.result.message}")
    say({"event": "start", "cost": first.result.cost, "spec": first.spec})
    draws = None
    if config.noise_draws:
        tb = first.model.split(first.result.params)[0]
        fpr = first.model.fpr_spec
        draws = pool.noise_outputs(data, fpr, tb, {
            **data.k_start, **{k: v for k, v in first.values.items()
                               if k in fpr.shared}}, config.noise_draws, config.seed)
    pool.start(data, draws, config.max_iter)
    rough = turbulence_pattern(
        localise(data, data.z, first.result.outputs), data.outputs, len(data.names),
        config.turbulence_excess)
    if rough:
        say({"event": "turbulence", "cost": first.result.cost})
    fit, findings, ambiguous, steps, excluded = first, [], [], [], set()
    symptoms: list[dict] = []
    dt = float(np.median(np.diff(data.t[: data.segments[0][1]])))
    earlier: list = []          # ambiguities put to the data again once the rest is found
    one_g = steady_one_g(data.maneuvers, data.conventions.gravity_m_s2)

    def retry() -> bool:
        """Once, after the last finding: the ambiguous candidates tested again without their
        working member (a partner found later, such as a gyro bias, may tell them apart)."""
        nonlocal fit
        if earlier or not ambiguous or config.max_iter <= 0:
            return False
        earlier.extend(ambiguous)
        spec = fit.spec
        for amb in ambiguous:
            spec = spec.minus(amb.candidates[0])
            excluded.difference_update(c.key for c in amb.candidates)
        ambiguous.clear()
        fit = fit_spec(data, spec, fit.values, config.max_iter)
        return fit.result.success

    while len(findings) < config.max_findings:
        present = list(fit.spec.shared) + list(fit.spec.extra) + (["wind"] if fit.spec.wind
                                                                  else [])
        cands = [c for c in candidates(data.outputs, maneuvers=data.names, gps=data.gps,
                                       mach=bool(np.all(np.isfinite(data.mach))),
                                       present=present)
                 if c.key not in excluded and (config.effects is None
                                                or c.effect in config.effects)]
        if not cands:
            if retry():
                continue
            break
        level = config.alpha / len(cands)
        step = score_step(data, fit, cands, chi2.isf(level, 1), draws, alternative=not rough,
                          forked=pool.start_forked)
        tab = step.table
        # by p-value, ties (p underflows to 0 beyond chi-square ~1500) by the statistic
        zlike = (tab.statistic - tab.dof) / np.sqrt(2.0 * tab.dof)
        sig = [i for i in np.lexsort((-zlike, tab.p_value)) if tab.p_value[i] < level
               and not tab.absorbed[i]]
        record = {"cost": fit.result.cost, "level": level, "candidates": cands, "table": tab,
                  "names": step.names, "chosen": None, "refits": []}
        steps.append(record)
        say({"event": "step", "cost": fit.result.cost, "significant": [cands[i] for i in sig],
             "n": len(cands)})
        if not sig:
            if retry():
                continue
            break
        top = list(sig[: config.max_refits])
        top += [k for k in sig if k not in top
                and tab.correlation[sig[0], k] > config.collinear][:2]
        trials, batch, partnered = [], top, set()
        # the next significant candidates when none of a batch is accepted; the collinear
        # partners of the best one refit too, so that a tie is seen as one
        while batch:
            refits = pool.refits(fit, [(cands[k], start_for(cands[k], fit, tab.step[k], dt))
                                       for k in batch])
            for k, (f, std_f) in zip(batch, refits, strict=True):
                c = cands[k]
                if rough:  # in rough air also the colour of the null residual, turbulence
                    new = new_params(f, fit)
                    std_f[new] = np.fmax(std_f[new], tab.step_std[k][: new.size])
                acc = acceptance(f, fit, level, config.wald_threshold
                                 * (ROUGH_AIR_WALD if rough else 1.0), n_samples, std_f,
                                 config.min_rms_drop)
                record["refits"].append((c, acc))
                trials.append((c, f, acc, k))
                if not acc["accepted"]:
                    say({"event": "rejected", "candidate": c, **acc})
            # of the accepted refits the best explanation: lowest cost plus dof ln N / 2
            good = sorted([t for t in trials if t[2]["accepted"]],
                          key=lambda t: t[1].result.cost + 0.5 * t[2]["dof"]
                          * np.log(n_samples))
            tried = {t[3] for t in trials}
            if good:
                b = good[0][3]
                batch = [] if b in partnered else [
                    k for k in sig if k not in tried
                    and tab.correlation[b, k] > config.collinear][:2]
                partnered.add(b)
            else:
                batch = [] if len(tried) >= 3 * config.max_refits else [
                    k for k in sig if k not in tried][: config.max_refits]
        if not good:
            if retry():
                continue
            break
        best = good[0]
        symptom = _implausible(best[0], best[1], fit, one_g)
        if symptom is not None:    # beyond what the instrument can have: not physics
            symptoms.append(symptom)
            excluded.add(best[0].key)
            say({"event": "symptom", "symptom": symptom})
            continue

        def gap(t, best=best):  # BIC difference to the best, scaled for colour (larger kappa)
            d = (t[1].result.cost - best[1].result.cost
                 + 0.5 * (t[2]["dof"] - best[2]["dof"]) * np.log(n_samples))
            return 2.0 * d / max(t[2]["kappa"], best[2]["kappa"])

        # a collinear partner that explains the data as well is as supported, accepted or
        # not (in rough air a partner may miss the Wald threshold by its larger std alone)
        close = [t for t in trials if t is not best and t[1].result.success
                 and tab.correlation[best[3], t[3]] > config.collinear
                 and gap(t) < chi2.isf(level, 1)]
        if close:
            amb = _ambiguity(data, fit, best, close, tab)
            ambiguous.append(amb)
            excluded.update(t[0].key for t in [best] + close)
            say({"event": "ambiguous", "ambiguity": amb})
        else:
            fnd = make_finding(best[0], best[1], fit, best[2], tab, best[3], data,
                               [t[0] for t in trials if t is not best])
            findings.append((fnd, best[0]))
            say({"event": "finding", "finding": fnd})
        record["chosen"] = best[0]
        new_fit = best[1]
        fit = _withdraw(data, new_fit, findings, record, config, n_samples, draws, say)
    decided = {c.key for _, c in findings} | {c.key for a in ambiguous for c in a.candidates}
    for amb in earlier:   # not decided the second time either: the first verdict stands
        if not decided & {c.key for c in amb.candidates}:
            ambiguous.append(amb)
            fit = fit_spec(data, fit.spec.plus(amb.candidates[0]), fit.values, config.max_iter)
    return _conclude(data, (first, fit), _Verdicts([f for f, _ in findings], ambiguous, steps,
                                                   symptoms), config, say, draws,
                     pool.map_forked)


def _implausible(cand, refit: Fit, before: Fit, one_g: OneG | None = None) -> dict | None:
    """The symptom a refit's new parameter makes when its size is beyond what an instrument
    has (:data:`flowangles.diagnosis.effects.PLAUSIBLE`), or, for an accelerometer scale factor,
    beyond what the data show elsewhere (`one_g`: 1 g in the steady stretches, the take-off roll and
    acceleration runs for ``ax``), or None."""
    limit = PLAUSIBLE.get(cand.effect)
    idx = new_params(refit, before)
    if limit is None or not len(idx):
        return None
    value, std = float(refit.result.params[idx[0]]), float(refit.result.std[idx[0]])
    partners = ", ".join(CATALOG[cand.effect].confusable) or "another effect"
    if abs(value) <= limit[0]:
        if cand.effect != "scale_factor" or one_g is None or one_g.bounds(cand.channel, value):
            return None
        seen = one_g.observed(cand.channel)
        why = (f"{one_g.text}, a scale factor of {seen:+.4f} (+-{ONE_G_TOLERANCE:g} for the "
               "bias and local gravity)" if cand.channel in one_g.axes else
               f"{one_g.describe(cand.channel)} (+-{ALONG_PATH_TOLERANCE:g} for the airspeed's "
               "own error)")
        return {"effect": cand.effect, "channel": cand.channel, "value": value, "std": std,
                "unit": cand.unit, "plausible": limit[0], "observed": seen,
                "explanation": (
                    f"{cand.effect} on {cand.channel} would be {value:.4g} +- {std:.2g}, but "
                    f"{why}: a symptom, not physics; likely {partners} in the maneuvers, or a "
                    "channel in another unit or mapping")}
    return {"effect": cand.effect, "channel": cand.channel, "value": value, "std": std,
            "unit": cand.unit, "plausible": limit[0],
            "explanation": (f"{cand.effect} on {cand.channel or '-'} would be {value:.4g} "
                            f"+- {std:.2g} {cand.unit}, beyond what an instrument has "
                            f"(|value| <= {limit[0]:g}: {limit[1]}): a symptom, not physics; "
                            f"likely {partners}, or a channel in another unit or mapping")}


def _withdraw(data, fit: Fit, findings: list, record: dict, config, n_samples, draws, say):
    """Backward step: an earlier finding that the newest one makes poorly determined
    (``|value| / std`` below the threshold) is dropped if removing it is not significant."""
    if len(findings) < 2:
        return fit
    std = np.fmax(fit.result.std, floor_std(fit, data, draws))
    record["withdrawn"] = []
    for fnd, cand in list(findings[:-1]):
        idx = [fit.result.names.index(p) for p in fnd.parameters if p in fit.result.names]
        if not idx or np.max(np.abs(fit.result.params[idx]) / std[idx]) > config.wald_threshold:
            continue
        reduced = fit_spec(data, fit.spec.minus(cand), fit.values, config.max_iter)
        acc = acceptance(fit, reduced, config.alpha, config.wald_threshold, n_samples, std,
                         config.min_rms_drop)
        if not acc["accepted"]:
            findings.remove((fnd, cand))
            record["withdrawn"].append(cand)
            say({"event": "withdrawn", "candidate": cand, **acc})
            fit = reduced
            std = np.fmax(fit.result.std, floor_std(fit, data, draws))
    return fit


def _ambiguity(data: EffectData, before: Fit, best, close, tab) -> Ambiguity:
    members = [best] + close
    names = [t[0] for t in members]
    where = _separating_maneuver(data, before, [t[0] for t in members[:2]])
    text = separating_maneuver(names[0].effect, names[1].effect)
    ests = []
    for c, f, _, k in members:
        idx = new_params(f, before)
        ests.append({"effect": c.effect, "channel": c.channel,
                     "value": float(f.result.params[idx[0]]),
                     "std": float(f.result.std[idx[0]]), "unit": c.unit,
                     "cost_after": float(f.result.cost), "correlation": float(
                         tab.correlation[best[3], k])})
    return Ambiguity(tuple(names), tuple(ests), float(before.result.cost), where, text)


def _separating_maneuver(data, fit: Fit, pair) -> str | None:
    """The maneuver where the two candidates' signatures differ most (lowest correlation)."""
    best, name = 2.0, None
    for m in data.names:
        sub = {n: ch for n, ch in data.maneuvers if n == m}
        if len(data.names) < 2:
            return None
        try:
            d = prepare_data(sub, Installation(data.probe_position_m, data.imu_position_m,
                                               data.gps_antenna_m, data.vane_position_m),
                             (data.k_start["K_alpha"], data.k_start["K_beta"]))
            f = fit_spec(d, fit.spec, fit.values, 10)
            tab = score_step(d, f, pair).table
        except (ValueError, np.linalg.LinAlgError):
            continue
        if not tab.absorbed.any() and tab.correlation[0, 1] < best:
            best, name = float(tab.correlation[0, 1]), m
    return name


def _inputs(data: EffectData) -> dict:
    keys = [k for k in ("q", "p", "r", "de", "da", "dr")
            if all(k in ch for _, ch in data.maneuvers)]
    return {k: np.concatenate([ch[k] for _, ch in data.maneuvers]) for k in keys}


def _floor_model(data, fit: Fit, draws) -> np.ndarray | None:
    """Residual RMS per maneuver and channel that the noise floor predicts at `fit`."""
    if draws is None:
        return None
    r = fit.result
    _, jac = fit.model(r.params)
    fit.model.release()
    ok = np.isfinite(data.z)
    cov = np.where(np.outer(r.free, r.free), np.nan_to_num(r.covariance_cr), 0.0)
    return predicted_rms(jac, ok / r.R, cov, white_variance(r.residuals, data.segments),
                         draws, data.segments)


@dataclass(frozen=True)
class _Verdicts:
    """What the search concluded: findings, ambiguities, the steps' records, symptoms."""

    findings: list
    ambiguous: list
    steps: list
    symptoms: list


def _conclude(data, fits: tuple, verdicts: _Verdicts, config, say, draws,
              map_jobs=None) -> DiagnosisResult:
    """The result: the starting and final fits (`fits`) localised against the noise floor
    (the two as two jobs of `map_jobs`, see :class:`~flowangles.diagnosis.steps.ScoreOptions`),
    turbulence and the unexplained rest."""
    first, fit = fits
    findings, ambiguous, steps = verdicts.findings, verdicts.ambiguous, verdicts.steps
    symptoms = verdicts.symptoms
    inputs = _inputs(data)

    def where(k: int) -> list:
        f = fits[k]
        return localise(data, data.z, f.result.outputs, inputs,
                        floor_model=_floor_model(data, f, draws))

    before, after = (map_jobs or (lambda fn, n: [fn(k) for k in range(n)]))(where, 2)
    turb = turbulence_finding(after, fit, data, config.turbulence_excess)
    if turb is not None:
        findings = findings + [turb]
        say({"event": "finding", "finding": turb})
    flow = {"pda", "pdb", "alpha", "beta", "vtas"} if turb is not None else set()
    unexplained = [Unexplained.from_row(r) for r in after
                   if r.above_floor and r.channel not in flow]
    absorbed = []
    if steps:
        tab, cands, names = steps[0]["table"], steps[0]["candidates"], steps[0]["names"]
        for i, c in enumerate(cands):
            if tab.absorbed[i]:
                absorbed.append({"effect": c.effect, "channel": c.channel,
                                 "by": names[tab.absorbed_by[i]]})
    result = DiagnosisResult(
        initial_cost=float(first.result.cost), final_cost=float(fit.result.cost),
        findings=tuple(findings), ambiguous=tuple(ambiguous), unexplained=tuple(unexplained),
        absorbed=tuple(absorbed), localisation_before=before, localisation_after=after,
        steps=tuple(steps), initial=first.result, final=fit.result, symptoms=tuple(symptoms),
        observability=observability(data.outputs, fit.spec.shared, {
            n: float(fit.result.std[fit.result.names.index(n)]) for n in fit.spec.shared
            if n in fit.result.names}),
        starting_model=tuple(first.spec.shared + first.spec.extra), outputs=data.outputs,
        maneuvers=data.names, t=data.t, segments=data.segments, z=data.z,
        settings={"alpha": config.alpha, "wald_threshold": config.wald_threshold,
                  "min_rms_drop": config.min_rms_drop,
                  "collinear": config.collinear, "excess_threshold": EXCESS_THRESHOLD,
                  "turbulence_excess": config.turbulence_excess,
                  "margin_s": config.margin_s, "samples": int(np.isfinite(data.z).sum())})
    say({"event": "end", "result": result})
    return result


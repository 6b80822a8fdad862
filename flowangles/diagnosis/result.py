"""Results of :func:`flowangles.diagnosis.diagnose`: findings, ambiguities, the unexplained rest,
their plain-language explanations and the contract's ``diagnosis.json``.

Units: values in SI (the finding's ``unit``); explanations show angles in degrees. Residual
RMS per channel are in the channel's unit (``pda`` Pa, ``vtas`` m/s, angles rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flowangles.diagnosis.effects import CATALOG, CHANNEL_UNITS, Candidate
from flowangles.estimation.output_error import OutputErrorResult
from flowangles.estimation.residual_analysis import EXCESS_THRESHOLD, LocalRow
from flowangles.model.probe import DEG
from flyby.findings import Finding

__all__ = ["Ambiguity", "DiagnosisResult", "AcceptedEffect", "Unexplained", "make_finding",
           "turbulence_finding", "turbulence_pattern"]

_FLOW = ("pda", "pdb", "alpha", "beta")
SIZE_STD_FACTORS = {"mach_dependence": 1.41, "gyro_bias": 1.51, "accel_bias": 1.59,
                    "scale_factor": 1.38, "misalignment": 2.30, "position_error": 1.38,
                    "bias": 2.13, "wind": 1.73}
"""Measured factors on the std of a finding's size (and of its parameters), per effect: the
RMS of (size - truth) / std over the runs of ``benchmarks/diagnosis_concealed_effects.py 6 0
0`` and ``6 0 6`` (the 6-DOF simulator, 12 seeds per concealed effect, the first finding
naming it; 149 runs, pooled 1.43), where above 1.1 (``bias`` measured on theta). 1 for
time_delay (0.94-1.00), sensor_lag (0.69), lever_arm (0.84) and the effects not measured.
One factor of 1.29 set on the first 76 runs left 0.15-2.38 per effect on the next 73: the
effects differ. On the held-out ``6 0 12`` (73 runs): RMS z 0.75 pooled, 0.48-1.16 per effect,
max |z| 1.9. Stated in each finding (``tests.std_factor``)."""


@dataclass(frozen=True)
class AcceptedEffect:
    """An accepted effect: what was missing, its size, and what modelling it changed.

    ``value``/``std`` summarise several parameters (wind: the mean wind speed; zero shifts per
    maneuver: their RMS); ``parameters`` holds each. ``residuals_before``/``_after`` are the
    residuals (N, m) of the model without and with the effect; ``evidence`` the curve that
    shows it (for delays, lags and lever arms the cross-correlation of recording and model
    against lag, ``lags`` [s] and ``xcorr``).
    """

    effect: str
    channel: str | None
    value: float
    std: float
    unit: str
    cost_before: float
    cost_after: float
    explanation: str
    parameters: dict = field(default_factory=dict)
    tests: dict = field(default_factory=dict)
    rms_before: dict = field(default_factory=dict)
    rms_after: dict = field(default_factory=dict)
    preferred_over: tuple = ()
    residuals_before: np.ndarray | None = None
    residuals_after: np.ndarray | None = None
    evidence: dict = field(default_factory=dict)

    def finding(self) -> Finding:
        """The one finding type of the result files (:class:`flyby.findings.Finding`): the
        effect, its size and explanation, and as details the costs, ``parameters``,
        ``tests``, the RMS before and after, the candidates it was preferred over."""
        return Finding(self.effect, self.channel, self.value, self.std, self.unit,
                             self.explanation, details={
                                 "cost_before": self.cost_before,
                                 "cost_after": self.cost_after, "parameters": self.parameters,
                                 "tests": self.tests, "residual_rms_before": self.rms_before,
                                 "residual_rms_after": self.rms_after,
                                 "preferred_over": list(self.preferred_over),
                                 "acts_on": CATALOG[self.effect].acts_on})

    def to_json(self) -> dict:
        """The contract's finding entry plus ``parameters``, ``tests``, RMS before/after."""
        return self.finding().to_dict()


@dataclass(frozen=True)
class Ambiguity:
    """Candidates the data cannot tell apart (each accepted alone, costs not significantly
    different); the first is kept as the working model."""

    candidates: tuple[Candidate, ...]
    estimates: tuple[dict, ...]
    cost_before: float
    separating_maneuver: str | None
    advice: str

    def to_json(self) -> dict:
        names = " or ".join(f"{c.effect} on {c.channel or '-'}" for c in self.candidates)
        where = (f"; on this data {self.separating_maneuver} tells them apart best"
                 if self.separating_maneuver else "")
        return {"candidates": list(self.estimates), "cost_before": self.cost_before,
                "separating_maneuver": self.separating_maneuver, "advice": self.advice,
                "explanation": f"{names} explain the residual equally well: fly {self.advice}"
                               f"{where}."}


@dataclass(frozen=True)
class Unexplained:
    """A channel and maneuver still above the noise floor after the diagnosis."""

    channel: str
    maneuver: str
    excess: float
    window: tuple
    band: tuple
    p_white: float
    explanation: str

    @classmethod
    def from_row(cls, r: LocalRow) -> Unexplained:
        hi = "Nyquist" if np.isinf(r.band[1]) else f"{r.band[1]:g} Hz"
        model = np.isfinite(r.excess_model)
        ex, fl = (r.excess_model, r.floor_model) if model else (r.excess, r.floor)
        return cls(r.channel, r.maneuver, float(ex), tuple(r.window), tuple(r.band),
                   float(r.p_white),
                   f"{r.channel} in {r.maneuver} stays {ex:.1f} times above its noise "
                   f"floor ({r.rms:.3g} against {fl:.3g} {CHANNEL_UNITS.get(r.channel, '')}"
                   f"{' with the integrated IMU noise' if model else ''}), worst in t = "
                   f"{r.window[0]:.1f}-{r.window[1]:.1f} s and in the {r.band[0]:g} Hz-{hi} "
                   f"band; no effect of the catalog explains it")

    def to_json(self) -> dict:
        d = dict(self.__dict__)
        d["band"] = [self.band[0], None if np.isinf(self.band[1]) else self.band[1]]
        d["window"] = list(self.window)
        return d


def _fmt(v: float, unit: str) -> str:
    if unit == "rad":
        return f"{v / DEG:.3g} deg"
    if unit == "rad/s":
        return f"{v / DEG:.3g} deg/s"
    return f"{v:.3g} {unit}".strip()


def _summary_value(c: Candidate, names: list, v: np.ndarray, s: np.ndarray
                   ) -> tuple[float, float]:
    if c.effect == "wind":
        speeds, stds = [], []
        for m in sorted({n.split("[")[1] for n in names}):
            vn = [(v[i], s[i]) for i, n in enumerate(names) if n in
                  (f"wind_n[{m}", f"wind_e[{m}")]
            if len(vn) == 2:
                sp = float(np.hypot(vn[0][0], vn[1][0]))
                speeds.append(sp)
                stds.append(float(np.hypot(vn[0][0] * vn[0][1], vn[1][0] * vn[1][1])
                                  / max(sp, 1e-9)))
        if speeds:
            return float(np.mean(speeds)), float(np.sqrt(np.mean(np.square(stds))
                                                         / len(stds)))
    if v.size > 1:
        return float(np.sqrt(np.mean(v**2))), float(np.sqrt(np.mean(s**2)))
    return float(v[0]), float(s[0])


def _explain(c: Candidate, v: float, s: float, unit: str, rms: tuple, mach=None) -> str:
    ch, x = c.channel, f"{_fmt(v, unit)} (+/-{_fmt(s, unit)})"
    what, (rc, r0, r1) = "", rms
    e = c.effect
    if e == "time_delay":
        what = (f"{ch} {'lags' if v > 0 else 'leads'} the model by {abs(v):.3g} s "
                f"(+/-{s:.2g}): a recording delay was left out")
    elif e == "sensor_lag":
        what = f"{ch} is smoothed by a first-order lag of {x}: sensor dynamics were left out"
    elif e == "lever_arm":
        what = (f"the probe is {abs(v):.3g} m (+/-{s:.2g}) "
                f"{'behind' if v > 0 else 'ahead of'} its declared position along {ch}"
                if ch == "x" else f"the declared probe position is off by {x} along {ch}")
        what += ": the lever arm omega x r was wrong"
    elif e == "mach_dependence":
        span = "" if mach is None else (f"; over Mach {mach[0]:.2f}-{mach[1]:.2f} that is "
                                        f"{abs(v) * (mach[1] - mach[0]):.3g} {unit}")
        what = f"the sensitivity of {ch} changes by {x} per unit Mach{span}: K is not constant"
    elif e in ("gyro_bias", "accel_bias"):
        what = f"the {ch} sensor reads {x} too much: a {e.replace('_', ' ')} was left out"
    elif e == "scale_factor":
        what = f"{ch} reads {100 * v:.3g} % (+/-{100 * s:.2g} %) too much: a scale factor error"
    elif e == "wind":
        what = f"the air moved at {x}: the still-air model was wrong"
    elif e == "misalignment":
        what = (f"the probe head is rolled by {x} about its axis, mixing alpha and beta"
                if ch is None else f"the probe is misaligned by {x} in {ch}")
    elif e == "upwash":
        what = f"the local flow angle of {ch} is (1 {v:+.3g}) times the free stream's: upwash"
    elif e == "cross_coupling":
        other = "sideslip" if ch == "alpha" else "angle of attack"
        what = (f"the {ch} vane turns by {v:.3g} (+/-{s:.2g}) rad per rad of {other}: a vane "
                "on the side of the fuselage feels the cross flow (cross-coupling)")
    elif e == "position_error":
        what = f"the noseboom static pressure reads {x} too much, so pdyn is off by as much"
    elif e == "bias":
        what = (f"{ch} shifts its zero between maneuvers by {x} (RMS)"
                if len(c.parameters) > 1 else f"{ch} reads {x} too much: a bias was left out")
    u = CHANNEL_UNITS.get(rc, "")
    if u == "rad":
        r0, r1, u = r0 / DEG, r1 / DEG, "deg"
    return f"{what}; modelling it reduced the {rc} residual RMS from {r0:.3g} to {r1:.3g} {u}."


def _xcorr(z: np.ndarray, y: np.ndarray, segments, dt: float, max_lag_s: float = 0.4):
    """Mean normalized cross-correlation of the recording with the model (detrended, per
    maneuver) against the lag of the recording [s]."""
    n_lag = int(round(max_lag_s / dt))
    lags = np.arange(-n_lag, n_lag + 1)
    acc = np.zeros(lags.size)
    for a, b in segments:
        ok = np.isfinite(z[a:b])
        if ok.sum() < 4 * n_lag:
            continue
        zz = np.where(ok, z[a:b], np.nan)
        zz = zz - np.nanmean(zz)
        yy = y[a:b] - np.mean(y[a:b][ok])
        zz = np.nan_to_num(zz)
        for i, k in enumerate(lags):
            if k >= 0:
                p, q = zz[k:], yy[: yy.size - k]
            else:
                p, q = zz[: zz.size + k], yy[-k:]
            acc[i] += float(p @ q) / (np.linalg.norm(p) * np.linalg.norm(q) + 1e-300)
    return {"lags": (lags * dt).tolist(), "xcorr": (acc / max(1, len(segments))).tolist()}


def _plain(v):
    """JSON-ready scalar: bool and int kept, numpy numbers as float."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    return float(v) if isinstance(v, (float, np.floating)) else v


def make_finding(c: Candidate, fit, before, acc: dict, tab, k: int, data,
                 partners) -> AcceptedEffect:
    """The :class:`AcceptedEffect` of candidate `c` accepted with `fit` over `before`."""
    r, r0 = fit.result, before.result
    idx = np.array([i for i, n in enumerate(r.names) if n not in r0.names and r.free[i]])
    std = np.asarray(acc["std"], dtype=float)
    names = [r.names[i] for i in idx]
    factor = SIZE_STD_FACTORS.get(c.effect, 1.0)
    std = std * factor
    value, vstd = _summary_value(c, names, r.params[idx], std)
    params = {r.names[i]: {"value": float(r.params[i]), "std": float(std[k]),
                           "std_colour": float(r.std[i]), "std_floor": float(
                               acc["std_floor"][k]), "std_cr": float(r.std_cr[i]),
                           "unit": c.unit} for k, i in enumerate(idx)}
    outs = data.outputs
    rms0 = {ch: float(x) for ch, x in zip(outs, r0.rms, strict=True)}
    rms1 = {ch: float(x) for ch, x in zip(outs, r.rms, strict=True)}
    drop = {ch: 1 - rms1[ch] / rms0[ch] for ch in outs if rms0[ch] > 0}
    rc = max(drop, key=drop.get)
    mach = None
    if c.effect == "mach_dependence":
        mach = (float(np.nanmin(data.mach)), float(np.nanmax(data.mach)))
    text = _explain(c, value, vstd, c.unit, (rc, rms0[rc], rms1[rc]), mach)
    tests = {"score": float(tab.statistic[k]), "score_p": float(tab.p_value[k]),
             "residual_correlation": float(tab.residual_correlation[k]),
             **{key: _plain(v) for key, v in acc.items() if key not in ("std", "std_floor")},
             "std_factor": factor}
    evidence = {}
    if c.effect in ("time_delay", "sensor_lag", "lever_arm") and c.channel in outs + ("pdyn",):
        ch = "pda" if c.channel == "pdyn" else c.channel
        j = outs.index(ch) if ch in outs else None
        if j is not None:
            dt = float(np.median(np.diff(data.t[: data.segments[0][1]])))
            evidence = {"channel": ch, **_xcorr(data.z[:, j], r0.outputs[:, j],
                                                data.segments, dt)}
    return AcceptedEffect(c.effect, c.channel, value, vstd, c.unit, float(r0.cost),
                          float(r.cost), text, params, tests, rms0, rms1,
                          tuple(p.key for p in partners), r0.residuals, r.residuals, evidence)


def turbulence_pattern(rows, outputs, n_maneuvers: int, threshold: float) -> bool:
    """The residual pattern of turbulence: every air-data channel (the flow angles and
    ``vtas``) coloured more than `threshold` times above its floor in at least half the
    maneuvers, while the attitude channels stay near theirs (median excess below 2): the air
    moved, not the aircraft."""
    air = [c for c in _FLOW + ("vtas",) if c in outputs]
    if not air:
        return False
    need = max(1, int(np.ceil(n_maneuvers / 2)))
    for c in air:
        if sum(1 for r in rows if r.channel == c and r.excess > threshold) < need:
            return False
    att = [r.excess for r in rows if r.channel in ("phi", "theta", "psi")]
    return not att or float(np.median(att)) < EXCESS_THRESHOLD


def turbulence_finding(rows, fit, data, threshold: float) -> AcceptedEffect | None:
    """Turbulence (:func:`turbulence_pattern`) left after the deterministic terms. Its value
    is the equivalent gust ``sigma_c / G * V`` [m/s] of the most coloured flow-angle channel
    (``G`` the gain of Eq. 4 [Pa/rad], V the airspeed), std the spread over maneuvers."""
    flow = [c for c in _FLOW if c in data.outputs]
    n_man = len(data.names)
    if not flow or not turbulence_pattern(rows, data.outputs, n_man, threshold):
        return None
    hot = {c: [r for r in rows if r.channel == c and r.excess > threshold] for c in flow}
    ch = max(flow, key=lambda c: np.mean([r.excess for r in hot[c]]))
    vals = fit.values
    gust = []
    for r in hot[ch]:
        a, b = data.segments[data.names.index(r.maneuver)]
        m = dict(data.maneuvers[data.names.index(r.maneuver)][1])
        if ch in ("pda", "pdb"):
            gain = vals["K_alpha" if ch == "pda" else "K_beta"] * np.mean(m["pdyn"]) / DEG
        else:
            gain = vals["f_alpha" if ch == "alpha" else "f_beta"]
        speed = float(np.mean(m["vtas"])) if "vtas" in m else 100.0
        gust.append(r.coloured / gain * speed)
    g = float(np.mean(gust))
    gs = float(np.std(gust) / np.sqrt(len(gust))) if len(gust) > 1 else float("nan")
    ex = float(np.mean([r.excess for r in hot[ch]]))
    text = (f"{', '.join(flow)} (and vtas) residuals stay coloured {ex:.1f} times above their "
            f"noise floor in {len(hot[ch])} of {n_man} maneuvers and no deterministic term "
            f"explains them: "
            f"turbulence of about {g:.2g} m/s equivalent gust; estimate through it with the "
            f"filter error method or the Kalman filter (flowangles windbox) instead of the "
            f"output error method.")
    cost = float(fit.result.cost)
    return AcceptedEffect("turbulence", ch, g, gs, "m/s", cost, cost, text,
                          tests={"excess": ex, "threshold": threshold,
                                 "maneuvers": [r.maneuver for r in hot[ch]]},
                          rms_before={r.maneuver: r.rms for r in hot[ch]},
                          rms_after={r.maneuver: r.rms for r in hot[ch]})


@dataclass(frozen=True)
class DiagnosisResult:
    """Everything :func:`~flowangles.diagnosis.diagnose` found.

    Attributes
    ----------
    initial_cost, final_cost : float
        Output error cost (Eq. 10) of the starting and of the final model.
    findings : tuple of AcceptedEffect
        In the order accepted (turbulence last).
    ambiguous, unexplained : tuple
    observability : tuple of ObservabilityNote
        What the channels leave undetermined in the final model (no heading: ``psi0``, the
        yaw-gyro bias; no sideslip: the initial sideslip),
        :mod:`flowangles.estimation.observability`.
    symptoms : tuple of dict
        Refits the data supported whose size no instrument has (an accelerometer scale
        factor of 19 %): reported with their likely cause, not accepted as findings.
    absorbed : tuple of dict
        Candidates whose signature the starting model already spans (``by`` the parameter).
    localisation_before, localisation_after : tuple of LocalRow
    steps : tuple of dict
        Per step: cost, significance level, candidates with their score-test table, the
        refits and the chosen candidate.
    initial, final : OutputErrorResult
    starting_model, outputs, maneuvers : tuple of str
    t, z : ndarray
    segments : tuple
    settings : dict
    """

    initial_cost: float
    final_cost: float
    findings: tuple
    ambiguous: tuple
    unexplained: tuple
    absorbed: tuple
    localisation_before: tuple
    localisation_after: tuple
    steps: tuple
    initial: OutputErrorResult
    final: OutputErrorResult
    starting_model: tuple
    outputs: tuple
    maneuvers: tuple
    t: np.ndarray
    segments: tuple
    z: np.ndarray
    settings: dict
    symptoms: tuple = ()
    observability: tuple = ()

    def summary(self) -> list[str]:
        """Plain-language lines: each finding, ambiguity and unexplained residual (and what
        the channels leave undetermined: no heading, no sideslip)."""
        lines = [f"{f.effect} on {f.channel or '-'}: {f.explanation}" for f in self.findings]
        lines += [a.to_json()["explanation"] for a in self.ambiguous]
        lines += [u.explanation for u in self.unexplained]
        lines += [sym["explanation"] for sym in self.symptoms]
        lines = lines or ["the starting model explains the data: no finding"]
        return lines + [f"observability: {n.message}" for n in self.observability]

    def to_diagnosis_json(self) -> dict:
        """The contract's ``diagnosis.json`` (plus ambiguous, unexplained, localisation)."""
        steps = []
        for s in self.steps:
            tab = s["table"]
            steps.append({
                "cost": s["cost"], "significance_level": s["level"],
                "chosen": None if s["chosen"] is None else s["chosen"].key,
                "candidates": [{"effect": c.effect, "channel": c.channel,
                                "statistic": float(tab.statistic[i]), "dof": int(tab.dof[i]),
                                "p_value": float(tab.p_value[i]),
                                "inflation": float(tab.inflation[i]),
                                "residual_correlation": float(tab.residual_correlation[i]),
                                "absorbed": bool(tab.absorbed[i])}
                               for i, c in enumerate(s["candidates"])],
                "refits": [{"effect": c.effect, "channel": c.channel,
                            **{k: _plain(v) for k, v in acc.items()}}
                           for c, acc in s["refits"]]})
        return {"initial_cost": self.initial_cost, "final_cost": self.final_cost,
                "findings": [f.to_json() for f in self.findings],
                "ambiguous": [a.to_json() for a in self.ambiguous],
                "unexplained": [u.to_json() for u in self.unexplained],
                "symptoms": [dict(sym) for sym in self.symptoms],
                "observability": [n.to_dict() for n in self.observability],
                "absorbed": list(self.absorbed),
                "starting_model": list(self.starting_model),
                "localisation": {"before": [r.as_dict() for r in self.localisation_before],
                                 "after": [r.as_dict() for r in self.localisation_after]},
                "steps": steps, "settings": self.settings, "summary": self.summary()}

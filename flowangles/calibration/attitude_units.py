"""Unit check of the body rates and the Euler angles against the Euler rates (Eq. A).

Part of :mod:`flowangles.calibration.data_compatibility`: every hypothesis of p, q, r and
phi, theta, psi in degrees or radians is tried; the one whose Euler rates explain the
changes of the angles, with plausible magnitudes (and the vertical speed of Eq. B where the
kinematics cannot tell the hypotheses apart), is named.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from itertools import product

import numpy as np
from numpy.typing import NDArray

from flowangles.calibration.air_data_units import (
    RAD_DEG,
    UNIT_FACTORS,
    channel_list,
    unit_finding,
    vertical_fit,
)
from flowangles.calibration.compatibility_result import CompatibilityFinding
from flowangles.calibration.increment_fits import (
    ANGLES,
    ATTITUDE,
    DECISIVE,
    EXPLAINED,
    RATES,
    Fit,
    Record,
    euler_rates,
    factor_fit,
)

AMBIGUOUS = 3.0
"""Attitude hypotheses whose Euler-rate residual is within 3 times the best one cannot be told
apart by the kinematics (all angles small: rates in deg/s read as rad/s look like angles in
radians declared as degrees); the vertical-speed check and plausibility decide."""
VERTICAL_DECISIVE = 6.0
"""The vertical-speed check overrules the data as read when a hypothesis the kinematics
cannot tell from them leaves 6 times less of the h increments unexplained (ATTAS qst01 with
rates and angles in radians declared as degrees: 230 times; Elv1, Ail1, Rud1 so: 12-20
times; Elv2 3.5 times, not refused by this check) and at most :data:`VERTICAL_GOOD`."""
VERTICAL_GOOD = 0.3
RATE_MAX = 3.0
"""Body rates beyond 3 rad/s (170 deg/s) are not those of a calibration flight (ATTAS and the
simulated campaigns stay below 0.6 rad/s): deg/s read as rad/s."""
THETA_MAX = math.pi / 2


_RATE_FACTORS = (1.0, *RAD_DEG)


def _angle_hypotheses(psi: bool = True) -> list[tuple[float, float, float]]:
    """Factors of phi, theta, psi of every angle hypothesis: as read first (`psi` False:
    the heading is not recorded, its factor stays 1)."""
    n = 3 if psi else 2
    out = [(1.0, 1.0, 1.0)]
    for f in RAD_DEG:
        out.append((f, f, f if psi else 1.0))
        out += [tuple(f if j == i else 1.0 for j in range(3)) for i in range(n)]
    return out


def _attitude_hypotheses(psi: bool = True) -> list[tuple[float, tuple[float, float, float]]]:
    """(rate factor, angle factors) of every hypothesis: as read first."""
    return [(fr, fa) for fr, fa in product(_RATE_FACTORS, _angle_hypotheses(psi))]


def _corrected(ch: Mapping, hyp) -> dict:
    fr, fa = hyp
    out = {c: ch[c] / fr for c in RATES}
    out.update({c: ch[c] / f for c, f in zip(ANGLES, fa, strict=True) if c in ch})
    return out


def _plausible(c: Mapping) -> bool:
    return (max(np.max(np.abs(c[r])) for r in RATES) <= RATE_MAX
            and np.max(np.abs(c["phi"])) <= math.pi and np.max(np.abs(c["theta"])) <= THETA_MAX
            and ("psi" not in c or np.max(np.abs(c["psi"])) <= 2 * math.pi))


def _euler_residuals(rec: Record, ch: Mapping) -> NDArray:
    """Per hypothesis of :func:`_attitude_hypotheses`: the mean over phi, theta, psi of the
    share of their increments the Euler rates (Eq. A, gain 1, free bias rate) leave
    unexplained. The rates' factor scales the Euler rates: one fit per angle hypothesis."""
    w = rec.nuisance()
    out = {}
    psi = "psi" in ch
    for fa in _angle_hypotheses(psi):
        c = _corrected(ch, (1.0, fa))
        rates = euler_rates(c["p"], c["q"], c["r"], c["phi"], c["theta"])
        shares = []
        for name, rate in zip(ANGLES[:3 if psi else 2], rates, strict=False):
            fit = factor_fit(rec.inc(c[name], wrap=name == "psi"), rec.inc_rate(rate), w,
                              tuple(1.0 / fr for fr in _RATE_FACTORS))
            shares.append(None if fit is None else
                          [fit.rss[1.0 / fr] / max(fit.total, 1e-30) for fr in _RATE_FACTORS])
        for k, fr in enumerate(_RATE_FACTORS):
            out[(fr, fa)] = (math.nan if None in shares else
                             float(np.mean([s[k] for s in shares])))
    return np.array([out[h] for h in _attitude_hypotheses(psi)])


def _vertical_share(rec: Record, ch: Mapping, att: Mapping) -> float:
    """Share of the h increments that the vertical speed (Eq. B, free gain) leaves
    unexplained with attitude `att`; NaN where h or vtas is missing."""
    if "h" not in ch or "vtas" not in ch:
        return math.nan
    fit = vertical_fit(rec, ch, att, (1.0,), gps=False)
    return math.nan if fit is None else max(0.0, 1.0 - free_explained(fit))


def free_explained(fit: Fit) -> float:
    """Share of the variance the free gain explains (from the RSS at gain 1 and the fit)."""
    return 1.0 - fit.rss.get("free", fit.rss[1.0]) / max(fit.total, 1e-30)


def attitude_check(rec: Record, rec_v: Record, ch: dict, source: str, notes: dict
                    ) -> list[CompatibilityFinding]:
    """Eq. A for every unit hypothesis of rates and angles; the consistent plausible one."""
    if not all(c in ch for c in RATES + ATTITUDE):
        notes["Euler rates"] = "skipped: needs p, q, r, phi, theta (psi optional)"
        return []
    hyps = _attitude_hypotheses("psi" in ch)
    corr = [_corrected(ch, h) for h in hyps]
    e = _euler_residuals(rec, ch)
    if not np.isfinite(e[0]):
        notes["Euler rates"] = "skipped: record too short"
        return []
    e = np.where(np.isfinite(e), e, np.inf)
    notes["Euler rates"] = f"ran: unexplained share as read {e[0]:.3g}"
    close = [i for i in range(len(hyps)) if e[i] <= AMBIGUOUS * np.min(e)]
    v = {i: _vertical_share(rec_v, ch, corr[i]) for i in close} if len(close) > 1 else {}
    if 0 in close:
        choice, alt = _vertical_overrules(v), None
    else:
        choice, alt = _best_plausible(corr, e, v, close)
    if choice is None or 1.0 - e[choice] < EXPLAINED:
        return []
    for c in corr[choice]:
        ch[c] = corr[choice][c]
    angles = channel_list([c for c in ANGLES if c in ch])
    ev = (f"the Euler rates of p, q, r explain {_pct(e[choice])} of the changes of {angles} "
          f"in that unit against {_pct(e[0])} as read")
    if v.get(choice) is not None and np.isfinite(v.get(0, np.nan)):
        ev += (f", and the vertical speed {_pct(v[choice])} of those of h against "
               f"{_pct(v[0])}")
    return _attitude_findings(source, hyps[choice], ev,
                              None if alt is None else hyps[alt])


def _pct(unexplained: float) -> str:
    return f"{100 * max(0.0, 1.0 - unexplained):.0f} %"


def _vertical_overrules(v: Mapping[int, float]) -> int | None:
    """The hypothesis whose vertical speed explains h far better than the data as read."""
    good = {i: x for i, x in v.items() if np.isfinite(x)}
    if 0 not in good or len(good) < 2:
        return None
    i = min(good, key=good.get)
    if i != 0 and good[i] <= VERTICAL_GOOD and good[0] >= VERTICAL_DECISIVE * max(good[i], 1e-6):
        return i
    return None


def _best_plausible(corr: list, e: NDArray, v: Mapping[int, float], close: list[int]
                    ) -> tuple[int | None, int | None]:
    """(choice, the alternative it could not be told from) among the hypotheses the
    kinematics cannot tell apart, the data as read being decisively worse: plausible
    magnitudes, then the vertical speed, then the Euler residual."""
    if e[0] < DECISIVE * np.min(e):
        return None, None
    cand = [i for i in close if _plausible(corr[i])]
    if len(cand) <= 1:
        return (cand[0] if cand else None), None
    for score in (lambda i: v.get(i, np.nan), lambda i: e[i]):
        ranked = sorted((x, i) for i in cand if np.isfinite(x := score(i)))
        if len(ranked) >= 2 and ranked[1][0] >= 2.0 * max(ranked[0][0], 1e-12):
            return ranked[0][1], None
    ranked = sorted(cand, key=lambda i: e[i])
    return ranked[0], ranked[1]


def _attitude_findings(source: str, hyp, evidence: str, alt=None) -> list[CompatibilityFinding]:
    fr, fa = hyp
    out = []
    if alt is not None:
        evidence += "; or else " + _describe(alt)
    if fr != 1.0:
        out.append(unit_finding(source, "rates", RATES, fr, evidence))
    for f in sorted(set(fa) - {1.0}):
        chs = [c for c, x in zip(ANGLES, fa, strict=True) if x == f]
        out.append(unit_finding(source, "angles", chs, f, evidence))
    return out


def _describe(hyp) -> str:
    """"p, q, r are deg/s read as rad/s and ..." for a hypothesis."""
    fr, fa = hyp
    parts = [f"p, q, r are {factor_description('rates', fr)}"] if fr != 1.0 else []
    for f in sorted(set(fa) - {1.0}):
        chs = [c for c, x in zip(ANGLES, fa, strict=True) if x == f]
        are = "are" if len(chs) > 1 else "is"
        parts.append(f"{channel_list(chs)} {are} {factor_description('angles', f)}")
    return " and ".join(parts) or "the data are right as read"


def factor_description(group: str, factor: float) -> str:
    return next(d for f, d, _ in UNIT_FACTORS[group] if f == factor)

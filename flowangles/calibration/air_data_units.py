"""Unit checks of the specific force, the airspeed and the altitude (Eq. B-D).

Part of :mod:`flowangles.calibration.data_compatibility`: the mean specific force against
1 g (Eq. D), vtas against the true airspeed of the pressures and against the acceleration
along it (Eq. C), h against the pressure altitude and the vertical speed (Eq. B); each
names the channel and the unit that explains the difference (the table
:data:`UNIT_FACTORS`, also of the attitude's check) and corrects the channel for the checks
that follow.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from flowangles.calibration.compatibility_result import CompatibilityFinding
from flowangles.calibration.increment_fits import (
    ACCEL,
    ATTITUDE,
    DECISIVE,
    DEG,
    RATES,
    Fit,
    Record,
    airspeed_rate,
    factor_fit,
    factor_verdict,
    flow_angles,
    vertical_speed,
)
from flyby.physics.airdata import mach_from_impact_pressure, tas_from_mach
from flyby.physics.atmosphere import G0, P_MAX, P_MIN, pressure_altitude
from flyby.physics.unit_factors import FT, KT, PSI

EXCITATION = {"vtas": 0.2, "h": 1.0}
"""A fit decides only where the other channels predict increments of at least this RMS
[m/s over 1 s, m over 2 s]: a steady sideslip of the noise-free simulation (vtas within
0.27 m/s, 0.015 m/s RMS) otherwise looks like m/s declared as kt."""
G_LOW, G_HIGH = 0.5, 2.0
"""The median specific force of a record lies within 0.5 to 2 g (ATTAS: 0.95-1.02 g;
simulated campaigns 0.93-1.04 g); outside, the unit that brings it within 15 % of 1 g is
named."""
RATIO_TOL = 1.15
"""A ratio of two speeds (vtas and the TAS of the pressures) matches a unit factor within
15 % (position errors and an air data computer of its own: ATTAS vtas is 0.99 times the
TAS of Mach and SAT, simulated 1.009 times that of pdyn and pst_nb)."""
RATIO_OK = 1.3
"""... and is consistent (no finding) within 30 %."""
LEVEL_MIN_M = 1000.0
"""h and the pressure altitude of pst are told apart by their level when they differ by more
than 1000 m (QNH against standard pressure: a few hundred metres)..."""
LEVEL_OFFSET_M = 500.0
"""... and when the corrected h lies within 500 m of the pressure altitude."""

RAD_DEG = (1.0 / DEG, DEG)
UNIT_FACTORS = {   # group: (factor as read / true, what it is, the unit to map)
    "rates": ((1.0 / DEG, "deg/s read as rad/s", 'unit = "deg/s"'),
              (DEG, "rad/s declared as deg/s", 'unit = "rad/s"')),
    "angles": ((1.0 / DEG, "degrees read as radians", 'unit = "deg"'),
               (DEG, "radians declared as degrees", 'unit = "rad"')),
    "accel": ((1.0 / G0, "g read as m/s^2", 'unit = "g"'),
              (1.0 / FT, "ft/s^2 read as m/s^2", 'unit = "ft/s^2"'),
              (G0, "m/s^2 declared as g", 'unit = "m/s^2"'),
              (FT, "m/s^2 declared as ft/s^2", 'unit = "m/s^2"')),
    "vtas": ((1.0 / KT, "kt read as m/s", 'unit = "kt"'),
             (3.6, "km/h read as m/s", 'unit = "km/h"'),
             (1.0 / FT, "ft/s read as m/s", 'unit = "ft/s"'),
             (KT, "m/s declared as kt", 'unit = "m/s"'),
             (1.0 / 3.6, "m/s declared as km/h", 'unit = "m/s"')),
    "h": ((1.0 / FT, "ft read as m", 'unit = "ft"'),
          (FT, "m declared as ft", 'unit = "m"')),
    "pdyn": ((0.01, "hPa read as Pa", 'unit = "hPa"'),
             (0.001, "kPa read as Pa", 'unit = "kPa"'),
             (1.0 / PSI, "psi read as Pa", 'unit = "psi"'),
             (100.0, "Pa declared as hPa", 'unit = "Pa"'),
             (1000.0, "Pa declared as kPa", 'unit = "Pa"')),
}


# ---------------------------------------------------------------------------- messages

def channel_list(chs: Sequence[str]) -> str:
    return ", ".join(chs)


def _they(chs: Sequence[str]) -> tuple[str, str]:
    return ("look", "them") if len(chs) > 1 else ("looks", "it")


def unit_finding(source: str, group: str, chs: Sequence[str], factor: float,
                  evidence: str) -> CompatibilityFinding:
    desc, unit = next((d, u) for f, d, u in UNIT_FACTORS[group] if f == factor)
    look, them = _they(chs)
    size = f"{factor:.3g} times too large" if factor > 1 else f"{1 / factor:.3g} times too small"
    return CompatibilityFinding(
        "unit", tuple(chs), f"{source}: {channel_list(chs)} {look} like {desc} ({size}: "
        f"{evidence}); map {them} with {unit} in [channels] of campaign.toml", factor)


# ---------------------------------------------------------------------------- checks

def accel_check(rec: Record, ch: dict, source: str, g: float, r_imu: NDArray, notes: dict
                 ) -> list[CompatibilityFinding]:
    """Eq. D: the mean magnitude of the specific force over g; a unit factor if far from 1.

    The magnitude is az's (ax, ay are small in flight); ax is named with it when the airspeed
    changes (Eq. C) decide, ay is said to be probably alike."""
    if not all(c in ch for c in ACCEL):
        notes["specific force"] = "skipped: needs ax, ay, az"
        return []
    f = np.column_stack([ch[c] for c in ACCEL])
    ratio = float(np.median(np.linalg.norm(f, axis=1))) / g
    notes["specific force"] = f"ran: median |f| = {ratio:.3f} g"
    if G_LOW <= ratio <= G_HIGH:
        return []
    for factor, *_ in UNIT_FACTORS["accel"]:
        f[:, 2] = ch["az"] / factor
        if abs(math.log(np.median(np.linalg.norm(f, axis=1)) / g)) < math.log(RATIO_TOL):
            ch["az"] = ch["az"] / factor
            ax = _ax_like_az(rec, ch, factor, g, r_imu)
            if ax:
                ch["ax"] = ch["ax"] / factor
            chs = ("az", "ax") if ax else ("az",)
            rest = "ay is" if ax else "ax, ay are"
            return [unit_finding(source, "accel", chs, factor,
                                  f"the specific force averages {ratio:.3g} g instead of "
                                  f"about 1 g in flight; {rest} probably recorded alike")]
    return [CompatibilityFinding(
        "inconsistent", ACCEL, f"{source}: the specific force ax, ay, az averages {ratio:.3g} "
        f"g, not about 1 g as in flight, and no unit explains it; check the accelerometer "
        f"channels and their units", ratio)]


def _ax_like_az(rec: Record, ch: Mapping, factor: float, g: float, r_imu) -> bool:
    """Whether the airspeed changes (Eq. C) decide for ax in the unit found for az."""
    if not all(c in ch for c in RATES + ATTITUDE + ("vtas",)):
        return False
    fits = {}
    for fx in (1.0, factor):
        c = {**ch, "ax": ch["ax"] / fx}
        fit = speed_fit(rec, c, g, r_imu, (1.0,))
        if fit is None:
            return False
        fits[fx] = fit.rss[1.0]
    return fits[factor] * DECISIVE <= fits[1.0]


# ----------------------------------------------------------------------- vertical, speed

def vertical_fit(rec: Record, ch: Mapping, att: Mapping, factors, gps: bool = True
                  ) -> Fit | None:
    """h increments against the integrated vertical speed: -gps_vd (if `gps`), else Eq. B
    with the attitude `att` and alpha, beta; None without them (with alpha taken constant
    the rate of climb is biased by the short-period motion: simulated gains 0.75-0.88, and
    0.07-0.75 on the kinematic fixtures whose alpha wanders apart from theta)."""
    w = rec.nuisance()
    if gps and "gps_vd" in ch:
        dx = rec.inc_rate(-ch["gps_vd"])
    else:
        flow = flow_angles(ch)
        if flow is None or "vtas" not in ch:
            return None
        dx = rec.inc_rate(vertical_speed(ch["vtas"], att["phi"], att["theta"], *flow))
    dy = rec.inc(ch["h"])
    return _with_free(factor_fit(dy, dx, w, factors), dy, dx, w)


def _with_free(fit: Fit | None, dy, dx, nuis) -> Fit | None:
    """`fit` with the RSS at its free gain added under the key ``"free"``."""
    if fit is None:
        return None
    rss = dict(fit.rss)
    rss["free"] = factor_fit(dy, dx, nuis, (fit.gain,)).rss[fit.gain]
    return Fit(fit.gain, rss, fit.total, fit.n, fit.signal)


def speed_fit(rec: Record, ch: Mapping, g: float, r_imu: NDArray, factors) -> Fit | None:
    """vtas increments against the integrated airspeed rate (Eq. C)."""
    f = np.column_stack([ch[c] for c in ACCEL])
    om = np.column_stack([ch[c] for c in RATES])
    om_dot = np.column_stack([rec.gradient(om[:, i]) for i in range(3)])
    f = f - np.cross(om_dot, r_imu) - np.cross(om, np.cross(om, r_imu))
    w = rec.nuisance()
    flow = flow_angles(ch)
    if flow is not None:
        dx = rec.inc_rate(airspeed_rate(f, ch["phi"], ch["theta"], *flow, g=g))
        nuis = w
    else:   # alpha, beta unknown and small: their terms as free regressors
        gb = g * np.column_stack([-np.sin(ch["theta"]), np.sin(ch["phi"]) * np.cos(ch["theta"]),
                                  np.cos(ch["phi"]) * np.cos(ch["theta"])])
        a = f + gb
        dx = rec.inc_rate(a[:, 0])
        nuis = rec.nuisance(rec.inc_rate(a[:, 1]), rec.inc_rate(a[:, 2]))
    return factor_fit(rec.inc(ch["vtas"]), dx, nuis, factors)


def _pressure_speeds(ch: Mapping) -> dict[str, NDArray]:
    """True airspeeds [m/s] of the pressures and of Mach, with the static temperature."""
    if "oat" not in ch:
        return {}
    out = {}
    p = ch.get("pst_nb", ch.get("pst"))
    pname = "pst_nb" if "pst_nb" in ch else "pst"
    sources = []
    if "pdyn" in ch and p is not None:
        sources.append((f"pdyn, {pname}, oat", ch["pdyn"]))
    if "ptot" in ch and p is not None:
        sources.append((f"ptot - {pname}, oat", ch["ptot"] - p))
    with np.errstate(all="ignore"):
        for name, qc in sources:
            if np.median(qc) > 0:
                out[name] = _tas(qc, p, ch["oat"])
        if "mach" in ch and np.all(ch["mach"] >= 0):
            out["mach, oat"] = tas_from_mach(ch["mach"], ch["oat"])
    return out


def _tas(qc, p, oat) -> NDArray:
    qc = np.maximum(qc, 1e-3)
    return tas_from_mach(mach_from_impact_pressure(qc, p), oat)


def speed_check(rec: Record, ch: dict, source: str, g: float, r_imu, notes: dict
                 ) -> list[CompatibilityFinding]:
    """vtas against the TAS of the pressures and against the acceleration along it."""
    if "vtas" not in ch:
        notes["airspeed"] = "skipped: needs vtas"
        return []
    vf = (1.0, *(f for f, *_ in UNIT_FACTORS["vtas"]))
    found = _pdyn_finding(ch, source, notes)
    if found:
        return [found]
    ratios = {k: float(np.median(ch["vtas"] / v)) for k, v in _pressure_speeds(ch).items()}
    level = _ratio_verdict(list(ratios.values()), vf)
    fit = None
    if all(c in ch for c in ACCEL + RATES + ATTITUDE):
        fit = speed_fit(rec, ch, g, r_imu, vf)
    dyn = factor_verdict(fit, vf, EXCITATION["vtas"])
    level_text = ("vtas / TAS of " + ", ".join(f"{k} {r:.3f}" for k, r in ratios.items())
                  if ratios else "no pressures with a temperature")
    notes["airspeed"] = (f"ran: {level_text}"
                         + ("" if fit is None else f"; gain on the acceleration {fit.gain:.3g}"))
    verdicts = {v for v in (level, dyn) if v is not None}
    if len(verdicts) != 1 or 1.0 in verdicts:
        return []
    factor = verdicts.pop()
    ev = (f"vtas is {factor:.3g} times the true airspeed of {' and of '.join(ratios)}" if level
          else f"its increments are {fit.gain:.3g} times those of the acceleration along it")
    ch["vtas"] = ch["vtas"] / factor
    return [unit_finding(source, "vtas", ("vtas",), factor, ev)]


def _ratio_verdict(ratios: Sequence[float], factors) -> float | None:
    """The factor all `ratios` agree on, or None."""
    if not ratios:
        return None
    verdict = set()
    for r in ratios:
        best = min(factors, key=lambda f: abs(math.log(r / f)))
        tol = RATIO_OK if best == 1.0 else RATIO_TOL
        if abs(math.log(r / best)) > math.log(tol):
            return None
        verdict.add(best)
    return verdict.pop() if len(verdict) == 1 else None


def _pdyn_finding(ch: dict, source: str, notes: dict) -> CompatibilityFinding | None:
    """pdyn in another unit: its TAS off by a pressure factor while the others agree."""
    speeds = _pressure_speeds(ch)
    key = next((k for k in speeds if k.startswith("pdyn")), None)
    others = [k for k in speeds if k != key]
    if key is None or not others:
        return None
    if any(abs(math.log(np.median(ch["vtas"] / speeds[k]))) > math.log(RATIO_OK)
           for k in others):
        return None
    if abs(math.log(np.median(ch["vtas"] / speeds[key]))) <= math.log(RATIO_OK):
        return None
    p = ch.get("pst_nb", ch.get("pst"))
    for factor, *_ in UNIT_FACTORS["pdyn"]:
        r = float(np.median(ch["vtas"] / _tas(ch["pdyn"] / factor, p, ch["oat"])))
        if abs(math.log(r)) < math.log(RATIO_TOL):
            ch["pdyn"] = ch["pdyn"] / factor
            notes["airspeed"] = "ran: pdyn off"
            return unit_finding(source, "pdyn", ("pdyn",), factor,
                                 f"its airspeed disagrees with vtas and with that of "
                                 f"{' and of '.join(others)}")
    return None


def altitude_check(rec: Record, ch: dict, source: str, notes: dict
                    ) -> list[CompatibilityFinding]:
    """h against the pressure altitude of pst (level, increments) and the vertical speed."""
    if "h" not in ch:
        notes["altitude"] = "skipped: needs h"
        return []
    hf = (1.0, *(f for f, *_ in UNIT_FACTORS["h"]))
    verdicts, ev = {}, {}
    hp = _pressure_altitude(ch)
    if hp is not None:
        verdicts["level"] = _level_verdict(ch["h"], hp, hf)
        fit = factor_fit(rec.inc(ch["h"]), rec.inc(hp), rec.nuisance(), hf)
        verdicts["pst"] = factor_verdict(fit, hf, EXCITATION["h"])
        ev["level"] = (f"h is {np.median(ch['h']):.0f} m where the static pressure says "
                       f"{np.median(hp):.0f} m")
        ev["pst"] = (None if fit is None else
                     f"its increments are {fit.gain:.3g} times those of the pressure altitude")
    fit = vertical_fit(rec, ch, ch, hf) if all(c in ch for c in ("phi", "theta")) else None
    if fit is not None:
        verdicts["vertical"] = factor_verdict(fit, hf, EXCITATION["h"])
        ev["vertical"] = f"its rate is {fit.gain:.3g} times the vertical speed"
    notes["altitude"] = "ran: " + ", ".join(f"{k} {v}" for k, v in verdicts.items())
    decided = {v for v in verdicts.values() if v is not None}
    if len(decided) != 1 or 1.0 in decided:
        return []
    factor = decided.pop()
    why = "; ".join(ev[k] for k, v in verdicts.items() if v == factor)
    ch["h"] = ch["h"] / factor
    return [unit_finding(source, "h", ("h",), factor, why)]


def _pressure_altitude(ch: Mapping) -> NDArray | None:
    p = ch.get("pst", ch.get("pst_nb"))
    if p is None or np.any(p <= P_MIN) or np.any(p >= P_MAX):
        return None
    return np.asarray(pressure_altitude(p), dtype=float)


def _level_verdict(h: NDArray, hp: NDArray, factors) -> float | None:
    d = {f: float(np.median(np.abs(h / f - hp))) for f in factors}
    best = min(d, key=d.get)
    if best == 1.0:
        return 1.0 if all(d[f] >= LEVEL_MIN_M for f in factors if f != 1.0) else None
    if d[1.0] >= LEVEL_MIN_M and d[best] <= LEVEL_OFFSET_M:
        return best
    return None

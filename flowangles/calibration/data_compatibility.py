"""Data-compatibility checks: are the channels of a flight-data file what their names say?

The checks a flight-test engineer runs before flight-path reconstruction (the "data
compatibility check" of Jategaonkar, Flight Vehicle System Identification), made robust and
automatic. Each compares a channel with what the other channels say it must be, on increments over
windows of :data:`WINDOW_S` (a least-squares fit with a free bias rate, windows with outliers
left out), and names the channel, the likely unit and the fix when the two differ by a unit
factor (57.3, 3.28, 9.81, 1.94, ...), never for a few percent:

* attitude: increments of phi, theta, psi against the integrated kinematic Euler rates of
  p, q, r (Eq. A below); every hypothesis of rates and angles in degrees or radians is tried,
  the consistent and plausible one wins;
* specific force: the mean magnitude of (ax, ay, az) is 1 g in flight (Eq. D);
* airspeed: vtas against the true airspeed of the pressures (impact pressure -> Mach -> TAS)
  or of Mach and temperature, and its increments against the acceleration along the
  airspeed (Eq. C);
* altitude: h against the pressure altitude of the static pressure, and its increments
  against the vertical speed of the attitude and airspeed or of GPS (Eq. B);
* jumps: a sample where an angle, vtas or h steps by far more than its neighbours and than
  the other channels allow (two records glued with re-stamped time); heading wrapping
  through +-180 deg is no jump;
* stuck channels: a measured channel held at one value over most of the record while the
  channels it depends on move (a radio altimeter out of range) -- to be left out, not an
  error.

Equations (body axes x forward, y right, z down; SI units and radians)::

    (A) phi'   = p + (q sin phi + r cos phi) tan theta
        theta' = q cos phi - r sin phi
        psi'   = (q sin phi + r cos phi) / cos theta
    (B) h'     = u sin theta - v sin phi cos theta - w cos phi cos theta,
        u = V cos alpha cos beta, v = V sin beta, w = V sin alpha cos beta   (or -gps_vd)
    (C) V'     = (f + g_b) . e_V,  e_V = (cos alpha cos beta, sin beta, sin alpha cos beta),
        g_b = g (-sin theta, sin phi cos theta, cos phi cos theta), f the specific force at
        the c.g. (f_imu - omega' x r_imu - omega x (omega x r_imu))
    (D) |f| ~ g on average over a record of flight

Layer: estimator (arrays in, a frozen result out; no files, no printing). The io layer
(:func:`flowangles.calibration.io.load_maneuvers`) refuses data with errors and leaves stuck
channels out. Thresholds are module constants; they were set on the small simulated campaigns of
``flowangles simulate`` (seeds 1, 3, 5-10 and 2003: noise or none, light to severe
turbulence, vanes, wind, GPS; 50 Hz and decimated to 25 and 10 Hz) and on the ATTAS
recordings of FVSysID (25 Hz); ``tests/test_data_compatibility.py`` proves them on seeds
11 and up.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from itertools import product

import numpy as np
from numpy.typing import NDArray

from flyby.physics.airdata import mach_from_impact_pressure, tas_from_mach
from flyby.physics.atmosphere import G0, P_MAX, P_MIN, pressure_altitude
from flyby.physics.unit_factors import FT, KT, PSI

__all__ = ["KINDS", "CompatibilityFinding", "CompatibilityResult", "check_compatibility",
           "euler_rates", "vertical_speed", "airspeed_rate"]

KINDS = ("unit", "jump", "stuck", "inconsistent")
"""Kinds of finding: ``unit`` and ``jump`` refuse the data, ``stuck`` leaves a channel out,
``inconsistent`` (a check fails by no unit factor) is for the engineer to look at."""

DEG = math.pi / 180.0

# ---------------------------------------------------------------------------- thresholds
WINDOW_S = 1.0
"""Increments are taken over windows of 1 s (half overlapping): long enough to average
sensor noise and quantization (ATTAS pst in steps of 25 Pa), short enough for the gyro and
accelerometer biases to stay small. Set on ATTAS Elv1/Ail1/Rud1 and simulated seed 2003."""
MIN_WINDOWS = 4
"""A fit needs at least 4 windows (a 5 s record at half overlap gives 9)."""
ROBUST_K = 5.0
"""Windows whose residual exceeds 5 robust standard deviations (1.4826 MAD) are left out of a
fit (a jump, a spike); at most :data:`ROBUST_MAX_OUT` of them."""
ROBUST_MAX_OUT = 0.2
DECISIVE = 4.0
"""A unit hypothesis wins when its residual sum of squares is 4 times smaller than that of
the data as read (ATTAS with p, q, r in deg/s read as rad/s: 75 to 290 times; the correct
ATTAS and simulated data: at most 1.1 times, for any unit hypothesis of any check)."""
EXPLAINED = 0.5
"""... and when it explains at least half of the variance of the increments."""
UNIT_TOL = 1.5
"""... and when the free least-squares gain lies within a factor 1.5 of the unit factor
(free gains on the correct data: ATTAS 0.9-1.02 on the attitude, 1.0 on the pressure
altitude; simulated airspeed 0.75-1.2 without turbulence, 0.3-6 with it, where the other
conditions refuse)."""
EXCITATION = {"vtas": 0.2, "h": 1.0}
"""A fit decides only where the other channels predict increments of at least this RMS
[m/s over 1 s, m over 2 s]: a steady sideslip of the noise-free simulation (vtas within
0.27 m/s, 0.015 m/s RMS) otherwise looks like m/s declared as kt."""
AMBIGUOUS = 3.0
"""Attitude hypotheses whose Euler-rate residual is within 3 times the best one cannot be told
apart by the kinematics (all angles small: rates in deg/s read as rad/s look like angles in
radians declared as degrees); the vertical-speed check and plausibility decide."""
VERTICAL_WINDOW_S = 2.0
"""The vertical-speed and altitude checks take increments over 2 s: the pressure altitude of
ATTAS carries static-pressure errors of the maneuver that 1 s windows do not average (share
of the h increments unexplained on Elv1/Ail1/Rud1: 0.30/0.16/0.18 at 1 s, 0.05/0.06/0.05
at 2 s)."""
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
ALPHA_MAX = 0.6
"""Flow angles beyond 0.6 rad (34 deg) are not used in the kinematic checks."""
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
JUMP_K = 12.0
"""A one-sample residual (step minus the step the other channels allow) beyond 12 robust
standard deviations (1.4826 MAD, at least the quantization step) ... (largest on clean
data: 7 simulated, with noise and severe turbulence at 10-50 Hz; 35 on ATTAS Ail1, phi in
the rolls, where the attitude lags the gyros, and JUMP_MIN holds; the ATTAS splice:
65-420)"""
JUMP_MIN = {"phi": 0.5 * DEG, "theta": 0.5 * DEG, "psi": 0.5 * DEG, "vtas": 1.0, "h": 5.0}
"""... and beyond these sizes [rad, m/s, m] is a step (largest on clean data: ATTAS phi 0.33
deg, h 2.6 m, vtas 0.7 m/s; simulated vtas in severe turbulence 11 m/s at 10 Hz, where
JUMP_K holds; the ATTAS splice Ail1|Rud1: theta 2.4 deg, psi 1 deg, vtas 4.5 m/s, h 10 m)."""
JUMP_GROUP = 3
"""Steps within 3 samples of each other are one event."""
JUMP_PERSIST_S = 0.2
"""A jump shifts the channel against its prediction for good: the medians over 0.2 s (at
least 3 samples) before and after it differ by more than the threshold; a spike that
returns (ATTAS qst02 vtas near the stall, 3 m/s for one sample) is no jump."""
MAX_JUMPS = 3
"""At most 3 jump findings per record (then a count)."""
STUCK_FRACTION = 0.8
"""A channel held at one value over 80 % of a record ..."""
STUCK_MIN_S = 2.0
"""... of at least 2 s ..."""
STUCK_MOVES = {"altitude": 15.0, "speed": 3.0, "angle": 2.0 * DEG}
"""... is stuck when a quantity it depends on moves meanwhile by more than this [m, m/s, rad]
(ATTAS h_rad at 2517.2 m while h moves by 40-110 m) ..."""
STUCK_MOVES_OAT = 300.0
"""... and the static temperature when the altitude moves by 300 m (2 K of the standard lapse
rate; a probe recorded in steps of 0.5 K stays put over 15 m)."""

_RAD_DEG = (1.0 / DEG, DEG)
_FACTORS = {   # group: (factor as read / true, what it is, the unit to map)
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
_RATES, _ANGLES, _ACCEL = ("p", "q", "r"), ("phi", "theta", "psi"), ("ax", "ay", "az")
_JUMPERS = ("phi", "theta", "psi", "vtas", "h")   # the channels with a predictor
_ATTITUDE = ("phi", "theta")                        # needed by Eq. A-C (psi only by A)


# ---------------------------------------------------------------------------- results

@dataclass(frozen=True)
class CompatibilityFinding:
    """One finding of :func:`check_compatibility`.

    Attributes
    ----------
    kind : str
        ``unit``, ``jump``, ``stuck`` or ``inconsistent`` (:data:`KINDS`).
    channels : tuple of str
        The channels concerned.
    message : str
        One sentence naming the source, the channels, what is wrong, the likely unit or the
        sample and time, and the fix.
    factor : float or None
        For ``unit``: the channel as read over what it should be (57.3 for deg/s read as
        rad/s); for ``inconsistent``: the gain found.
    sample : int or None
        For ``jump``: the index (from 0) of the first sample after the step.
    time : float or None
        For ``jump``: the time of that sample [s].
    """

    kind: str
    channels: tuple[str, ...]
    message: str
    factor: float | None = None
    sample: int | None = None
    time: float | None = None

    def to_dict(self) -> dict:
        """The finding as a JSON-ready dict."""
        return {"kind": self.kind, "channels": list(self.channels), "message": self.message,
                "factor": self.factor, "sample": self.sample, "time": self.time}


@dataclass(frozen=True)
class CompatibilityResult:
    """The findings of :func:`check_compatibility` on one record.

    Attributes
    ----------
    source : str
        What was checked (a file name), the head of every message.
    findings : tuple of CompatibilityFinding
    checks : dict of str to str
        Each check and what it did (``"ran: ..."`` or ``"skipped: ..."``), with its numbers
        (gains, ratios) for the record.
    """

    source: str
    findings: tuple[CompatibilityFinding, ...] = ()
    checks: dict = field(default_factory=dict)

    @property
    def errors(self) -> tuple[CompatibilityFinding, ...]:
        """Findings that must refuse the data (``unit``, ``jump``)."""
        return tuple(f for f in self.findings if f.kind in ("unit", "jump"))

    @property
    def stuck(self) -> tuple[str, ...]:
        """Channels found stuck, to be left out."""
        return tuple(c for f in self.findings if f.kind == "stuck" for c in f.channels)

    @property
    def ok(self) -> bool:
        """No finding at all."""
        return not self.findings

    @property
    def message(self) -> str:
        """The messages of the errors, one per line ("" when there is none)."""
        return "\n".join(f.message for f in self.errors)


# ---------------------------------------------------------------------------- kinematics

def euler_rates(p, q, r, phi, theta):
    """Kinematic Euler-angle rates (Eq. A) [rad/s] of body rates [rad/s] and attitude [rad].

    Returns
    -------
    phi_dot, theta_dot, psi_dot : ndarray
    """
    s, c = np.sin(phi), np.cos(phi)
    qr = q * s + r * c
    cos_t = np.maximum(np.cos(theta), 0.05)   # away from the gimbal lock at theta = 90 deg
    return p + qr * np.sin(theta) / cos_t, q * c - r * s, qr / cos_t


def _flow(ch: Mapping[str, NDArray]) -> tuple[NDArray, NDArray] | None:
    """alpha, beta [rad] if both are present and plausible, else None."""
    if "alpha" not in ch or "beta" not in ch:
        return None
    a, b = ch["alpha"], ch["beta"]
    if np.max(np.abs(a)) > ALPHA_MAX or np.max(np.abs(b)) > ALPHA_MAX:
        return None
    return a, b


def vertical_speed(vtas, phi, theta, alpha=0.0, beta=0.0):
    """Rate of climb [m/s] of the airspeed vector (Eq. B): ``u sin theta - v sin phi cos theta
    - w cos phi cos theta`` with (u, v, w) from `vtas` [m/s], `alpha`, `beta` [rad]."""
    u = vtas * np.cos(alpha) * np.cos(beta)
    v = vtas * np.sin(beta)
    w = vtas * np.sin(alpha) * np.cos(beta)
    return u * np.sin(theta) - (v * np.sin(phi) + w * np.cos(phi)) * np.cos(theta)


def airspeed_rate(f, phi, theta, alpha=0.0, beta=0.0, g=G0):
    """Rate of change of airspeed [m/s^2] (Eq. C) of the specific force `f` (n, 3) at the c.g.
    [m/s^2], attitude and flow angles [rad] (a steady wind)."""
    gb = g * np.column_stack([-np.sin(theta), np.sin(phi) * np.cos(theta),
                              np.cos(phi) * np.cos(theta)])
    ev = np.column_stack(np.broadcast_arrays(np.cos(alpha) * np.cos(beta), np.sin(beta),
                                             np.sin(alpha) * np.cos(beta)))
    return np.sum((f + gb) * ev, axis=1)


# ---------------------------------------------------------------------------- record

@dataclass(frozen=True, eq=False)
class _Record:
    """Time base of a record: segments without gaps and the windows of the increments."""

    t: NDArray
    segments: tuple[slice, ...]
    i0: NDArray        # window starts
    i1: NDArray        # window ends

    @classmethod
    def of(cls, t: NDArray, window: float) -> _Record:
        dt = np.diff(t)
        step = float(np.median(dt))
        cuts = np.flatnonzero(dt > 5.0 * step) + 1
        bounds = [0, *cuts.tolist(), t.size]
        segs = tuple(slice(a, b) for a, b in zip(bounds[:-1], bounds[1:], strict=True)
                     if b - a >= 3)
        k = max(2, int(round(window / step)))
        i0, i1 = [], []
        for s in segs:
            kk = min(k, s.stop - s.start - 1)
            starts = np.arange(s.start, s.stop - kk, max(1, kk // 2))
            i0.append(starts)
            i1.append(starts + kk)
        return cls(t, segs, np.concatenate(i0 or [np.zeros(0, int)]).astype(int),
                   np.concatenate(i1 or [np.zeros(0, int)]).astype(int))

    @property
    def step(self) -> float:
        return float(np.median(np.diff(self.t)))

    def integral(self, rate: NDArray) -> NDArray:
        """Running trapezoidal integral of `rate`, restarted in each segment."""
        out = np.zeros_like(self.t)
        for s in self.segments:
            t, y = self.t[s], rate[s]
            out[s] = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t))])
        return out

    def inc(self, y: NDArray, wrap: bool = False) -> NDArray:
        """Increments of `y` over the windows (wrapped to +-pi for a heading)."""
        d = y[self.i1] - y[self.i0]
        return _wrap(d) if wrap else d

    def inc_rate(self, rate: NDArray) -> NDArray:
        """Increments of the integral of `rate` over the windows."""
        return self.inc(self.integral(rate))

    @property
    def widths(self) -> NDArray:
        return self.t[self.i1] - self.t[self.i0]

    def nuisance(self, *cols: NDArray) -> NDArray:
        """Nuisance regressors of the fits: the window widths (a bias rate) and `cols`, each
        per segment (the passes of a flyby log fly at their own trim)."""
        base = np.column_stack([self.widths, *cols])
        seg = np.searchsorted([s.start for s in self.segments], self.i0, side="right") - 1
        out = np.zeros((base.shape[0], base.shape[1] * len(self.segments)))
        for k in range(len(self.segments)):
            rows = seg == k
            out[rows, k * base.shape[1]:(k + 1) * base.shape[1]] = base[rows]
        return out

    def gradient(self, y: NDArray) -> NDArray:
        out = np.zeros_like(y)
        for s in self.segments:
            out[s] = np.gradient(y[s], self.t[s])
        return out


def _wrap(a: NDArray) -> NDArray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------- fits

@dataclass(frozen=True)
class _Fit:
    """Increments dy against predicted dx with nuisance regressors: the free gain, the
    residual sum of squares at each candidate factor, and the variance to explain."""

    gain: float
    rss: dict
    total: float
    n: int
    signal: float = math.inf     # RMS of the predicted increments (nuisance removed)

    def explained(self, f: float) -> float:
        return 1.0 - self.rss[f] / self.total if self.total > 0 else 0.0


def _lstsq_rss(a: NDArray, y: NDArray) -> tuple[NDArray, float]:
    if a.shape[1] == 0:
        return np.zeros(0), float(y @ y)
    sol, *_ = np.linalg.lstsq(a, y, rcond=None)
    res = y - a @ sol
    return sol, float(res @ res)


def _keep_robust(res: NDArray) -> NDArray:
    """Windows to keep: residual within ROBUST_K robust std, at most ROBUST_MAX_OUT out."""
    dev = np.abs(res - np.median(res))
    s = 1.4826 * np.median(dev)
    keep = dev <= ROBUST_K * s if s > 0 else np.ones(res.size, bool)
    if keep.sum() < (1.0 - ROBUST_MAX_OUT) * res.size:
        keep = dev <= np.quantile(dev, 1.0 - ROBUST_MAX_OUT)
    return keep


def _factor_fit(dy: NDArray, dx: NDArray, nuisance: NDArray, factors: Sequence[float]
                ) -> _Fit | None:
    """Fit ``dy = gain dx + nuisance b`` robustly; RSS of ``dy - f dx`` for each factor."""
    ok = np.isfinite(dy) & np.isfinite(dx) & np.all(np.isfinite(nuisance), axis=1)
    dy, dx, nuisance = dy[ok], dx[ok], nuisance[ok]
    if dy.size < MIN_WINDOWS:
        return None
    a = np.column_stack([dx, nuisance])
    keep = np.ones(dy.size, bool)
    for _ in range(2):
        sol, _ = _lstsq_rss(a[keep], dy[keep])
        keep = _keep_robust(dy - a @ sol)
    sol, _ = _lstsq_rss(a[keep], dy[keep])
    nz = nuisance[keep]
    rss = {f: _lstsq_rss(nz, dy[keep] - f * dx[keep])[1] for f in factors}
    total = _lstsq_rss(nz, dy[keep])[1]
    signal = math.sqrt(_lstsq_rss(nz, dx[keep])[1] / keep.sum())
    return _Fit(float(sol[0]), rss, total, int(keep.sum()), signal)


def _verdict(fit: _Fit | None, factors: Sequence[float], floor: float) -> float | None:
    """The factor the fit decides for (1.0 included), or None if undecided (among them:
    predicted increments of RMS below `floor`, too little excitation)."""
    if fit is None or fit.signal < floor:
        return None
    best = min(factors, key=lambda f: fit.rss[f])
    others = [fit.rss[f] for f in factors if f != best]
    if not others or fit.explained(best) < EXPLAINED:
        return None
    if min(others) < DECISIVE * max(fit.rss[best], 1e-300):
        return None
    if not 1.0 / UNIT_TOL < fit.gain / best < UNIT_TOL:
        return None
    return best


# ---------------------------------------------------------------------------- messages

def _names(chs: Sequence[str]) -> str:
    return ", ".join(chs)


def _they(chs: Sequence[str]) -> tuple[str, str]:
    return ("look", "them") if len(chs) > 1 else ("looks", "it")


def _unit_finding(source: str, group: str, chs: Sequence[str], factor: float,
                  evidence: str) -> CompatibilityFinding:
    desc, unit = next((d, u) for f, d, u in _FACTORS[group] if f == factor)
    look, them = _they(chs)
    size = f"{factor:.3g} times too large" if factor > 1 else f"{1 / factor:.3g} times too small"
    return CompatibilityFinding(
        "unit", tuple(chs), f"{source}: {_names(chs)} {look} like {desc} ({size}: {evidence}); "
        f"map {them} with {unit} in [channels] of campaign.toml", factor)


# ---------------------------------------------------------------------------- checks

def _accel_check(rec: _Record, ch: dict, source: str, g: float, r_imu: NDArray, notes: dict
                 ) -> list[CompatibilityFinding]:
    """Eq. D: the mean magnitude of the specific force over g; a unit factor if far from 1.

    The magnitude is az's (ax, ay are small in flight); ax is named with it when the airspeed
    changes (Eq. C) decide, ay is said to be probably alike."""
    if not all(c in ch for c in _ACCEL):
        notes["specific force"] = "skipped: needs ax, ay, az"
        return []
    f = np.column_stack([ch[c] for c in _ACCEL])
    ratio = float(np.median(np.linalg.norm(f, axis=1))) / g
    notes["specific force"] = f"ran: median |f| = {ratio:.3f} g"
    if G_LOW <= ratio <= G_HIGH:
        return []
    for factor, *_ in _FACTORS["accel"]:
        f[:, 2] = ch["az"] / factor
        if abs(math.log(np.median(np.linalg.norm(f, axis=1)) / g)) < math.log(RATIO_TOL):
            ch["az"] = ch["az"] / factor
            ax = _ax_like_az(rec, ch, factor, g, r_imu)
            if ax:
                ch["ax"] = ch["ax"] / factor
            chs = ("az", "ax") if ax else ("az",)
            rest = "ay is" if ax else "ax, ay are"
            return [_unit_finding(source, "accel", chs, factor,
                                  f"the specific force averages {ratio:.3g} g instead of "
                                  f"about 1 g in flight; {rest} probably recorded alike")]
    return [CompatibilityFinding(
        "inconsistent", _ACCEL, f"{source}: the specific force ax, ay, az averages {ratio:.3g} "
        f"g, not about 1 g as in flight, and no unit explains it; check the accelerometer "
        f"channels and their units", ratio)]


def _ax_like_az(rec: _Record, ch: Mapping, factor: float, g: float, r_imu) -> bool:
    """Whether the airspeed changes (Eq. C) decide for ax in the unit found for az."""
    if not all(c in ch for c in _RATES + _ATTITUDE + ("vtas",)):
        return False
    fits = {}
    for fx in (1.0, factor):
        c = {**ch, "ax": ch["ax"] / fx}
        fit = _speed_fit(rec, c, g, r_imu, (1.0,))
        if fit is None:
            return False
        fits[fx] = fit.rss[1.0]
    return fits[factor] * DECISIVE <= fits[1.0]


_RATE_FACTORS = (1.0, *_RAD_DEG)


def _angle_hypotheses(psi: bool = True) -> list[tuple[float, float, float]]:
    """Factors of phi, theta, psi of every angle hypothesis: as read first (`psi` False:
    the heading is not recorded, its factor stays 1)."""
    n = 3 if psi else 2
    out = [(1.0, 1.0, 1.0)]
    for f in _RAD_DEG:
        out.append((f, f, f if psi else 1.0))
        out += [tuple(f if j == i else 1.0 for j in range(3)) for i in range(n)]
    return out


def _attitude_hypotheses(psi: bool = True) -> list[tuple[float, tuple[float, float, float]]]:
    """(rate factor, angle factors) of every hypothesis: as read first."""
    return [(fr, fa) for fr, fa in product(_RATE_FACTORS, _angle_hypotheses(psi))]


def _corrected(ch: Mapping, hyp) -> dict:
    fr, fa = hyp
    out = {c: ch[c] / fr for c in _RATES}
    out.update({c: ch[c] / f for c, f in zip(_ANGLES, fa, strict=True) if c in ch})
    return out


def _plausible(c: Mapping) -> bool:
    return (max(np.max(np.abs(c[r])) for r in _RATES) <= RATE_MAX
            and np.max(np.abs(c["phi"])) <= math.pi and np.max(np.abs(c["theta"])) <= THETA_MAX
            and ("psi" not in c or np.max(np.abs(c["psi"])) <= 2 * math.pi))


def _euler_residuals(rec: _Record, ch: Mapping) -> NDArray:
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
        for name, rate in zip(_ANGLES[:3 if psi else 2], rates, strict=False):
            fit = _factor_fit(rec.inc(c[name], wrap=name == "psi"), rec.inc_rate(rate), w,
                              tuple(1.0 / fr for fr in _RATE_FACTORS))
            shares.append(None if fit is None else
                          [fit.rss[1.0 / fr] / max(fit.total, 1e-30) for fr in _RATE_FACTORS])
        for k, fr in enumerate(_RATE_FACTORS):
            out[(fr, fa)] = (math.nan if None in shares else
                             float(np.mean([s[k] for s in shares])))
    return np.array([out[h] for h in _attitude_hypotheses(psi)])


def _vertical_share(rec: _Record, ch: Mapping, att: Mapping) -> float:
    """Share of the h increments that the vertical speed (Eq. B, free gain) leaves
    unexplained with attitude `att`; NaN where h or vtas is missing."""
    if "h" not in ch or "vtas" not in ch:
        return math.nan
    fit = _vertical_fit(rec, ch, att, (1.0,), gps=False)
    return math.nan if fit is None else max(0.0, 1.0 - _free_explained(fit))


def _free_explained(fit: _Fit) -> float:
    """Share of the variance the free gain explains (from the RSS at gain 1 and the fit)."""
    return 1.0 - fit.rss.get("free", fit.rss[1.0]) / max(fit.total, 1e-30)


def _attitude_check(rec: _Record, rec_v: _Record, ch: dict, source: str, notes: dict
                    ) -> list[CompatibilityFinding]:
    """Eq. A for every unit hypothesis of rates and angles; the consistent plausible one."""
    if not all(c in ch for c in _RATES + _ATTITUDE):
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
    angles = _names([c for c in _ANGLES if c in ch])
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
        out.append(_unit_finding(source, "rates", _RATES, fr, evidence))
    for f in sorted(set(fa) - {1.0}):
        chs = [c for c, x in zip(_ANGLES, fa, strict=True) if x == f]
        out.append(_unit_finding(source, "angles", chs, f, evidence))
    return out


def _describe(hyp) -> str:
    """"p, q, r are deg/s read as rad/s and ..." for a hypothesis."""
    fr, fa = hyp
    parts = [f"p, q, r are {_desc('rates', fr)}"] if fr != 1.0 else []
    for f in sorted(set(fa) - {1.0}):
        chs = [c for c, x in zip(_ANGLES, fa, strict=True) if x == f]
        parts.append(f"{_names(chs)} {'are' if len(chs) > 1 else 'is'} {_desc('angles', f)}")
    return " and ".join(parts) or "the data are right as read"


def _desc(group: str, factor: float) -> str:
    return next(d for f, d, _ in _FACTORS[group] if f == factor)


# ----------------------------------------------------------------------- vertical, speed

def _vertical_fit(rec: _Record, ch: Mapping, att: Mapping, factors, gps: bool = True
                  ) -> _Fit | None:
    """h increments against the integrated vertical speed: -gps_vd (if `gps`), else Eq. B
    with the attitude `att` and alpha, beta; None without them (with alpha taken constant
    the rate of climb is biased by the short-period motion: simulated gains 0.75-0.88, and
    0.07-0.75 on the kinematic fixtures whose alpha wanders apart from theta)."""
    w = rec.nuisance()
    if gps and "gps_vd" in ch:
        dx = rec.inc_rate(-ch["gps_vd"])
    else:
        flow = _flow(ch)
        if flow is None or "vtas" not in ch:
            return None
        dx = rec.inc_rate(vertical_speed(ch["vtas"], att["phi"], att["theta"], *flow))
    dy = rec.inc(ch["h"])
    return _with_free(_factor_fit(dy, dx, w, factors), dy, dx, w)


def _with_free(fit: _Fit | None, dy, dx, nuis) -> _Fit | None:
    """`fit` with the RSS at its free gain added under the key ``"free"``."""
    if fit is None:
        return None
    rss = dict(fit.rss)
    rss["free"] = _factor_fit(dy, dx, nuis, (fit.gain,)).rss[fit.gain]
    return _Fit(fit.gain, rss, fit.total, fit.n, fit.signal)


def _speed_fit(rec: _Record, ch: Mapping, g: float, r_imu: NDArray, factors) -> _Fit | None:
    """vtas increments against the integrated airspeed rate (Eq. C)."""
    f = np.column_stack([ch[c] for c in _ACCEL])
    om = np.column_stack([ch[c] for c in _RATES])
    om_dot = np.column_stack([rec.gradient(om[:, i]) for i in range(3)])
    f = f - np.cross(om_dot, r_imu) - np.cross(om, np.cross(om, r_imu))
    w = rec.nuisance()
    flow = _flow(ch)
    if flow is not None:
        dx = rec.inc_rate(airspeed_rate(f, ch["phi"], ch["theta"], *flow, g=g))
        nuis = w
    else:   # alpha, beta unknown and small: their terms as free regressors
        gb = g * np.column_stack([-np.sin(ch["theta"]), np.sin(ch["phi"]) * np.cos(ch["theta"]),
                                  np.cos(ch["phi"]) * np.cos(ch["theta"])])
        a = f + gb
        dx = rec.inc_rate(a[:, 0])
        nuis = rec.nuisance(rec.inc_rate(a[:, 1]), rec.inc_rate(a[:, 2]))
    return _factor_fit(rec.inc(ch["vtas"]), dx, nuis, factors)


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


def _speed_check(rec: _Record, ch: dict, source: str, g: float, r_imu, notes: dict
                 ) -> list[CompatibilityFinding]:
    """vtas against the TAS of the pressures and against the acceleration along it."""
    if "vtas" not in ch:
        notes["airspeed"] = "skipped: needs vtas"
        return []
    vf = (1.0, *(f for f, *_ in _FACTORS["vtas"]))
    found = _pdyn_finding(ch, source, notes)
    if found:
        return [found]
    ratios = {k: float(np.median(ch["vtas"] / v)) for k, v in _pressure_speeds(ch).items()}
    level = _ratio_verdict(list(ratios.values()), vf)
    fit = None
    if all(c in ch for c in _ACCEL + _RATES + _ATTITUDE):
        fit = _speed_fit(rec, ch, g, r_imu, vf)
    dyn = _verdict(fit, vf, EXCITATION["vtas"])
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
    return [_unit_finding(source, "vtas", ("vtas",), factor, ev)]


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
    for factor, *_ in _FACTORS["pdyn"]:
        r = float(np.median(ch["vtas"] / _tas(ch["pdyn"] / factor, p, ch["oat"])))
        if abs(math.log(r)) < math.log(RATIO_TOL):
            ch["pdyn"] = ch["pdyn"] / factor
            notes["airspeed"] = "ran: pdyn off"
            return _unit_finding(source, "pdyn", ("pdyn",), factor,
                                 f"its airspeed disagrees with vtas and with that of "
                                 f"{' and of '.join(others)}")
    return None


def _altitude_check(rec: _Record, ch: dict, source: str, notes: dict
                    ) -> list[CompatibilityFinding]:
    """h against the pressure altitude of pst (level, increments) and the vertical speed."""
    if "h" not in ch:
        notes["altitude"] = "skipped: needs h"
        return []
    hf = (1.0, *(f for f, *_ in _FACTORS["h"]))
    verdicts, ev = {}, {}
    hp = _pressure_altitude(ch)
    if hp is not None:
        verdicts["level"] = _level_verdict(ch["h"], hp, hf)
        fit = _factor_fit(rec.inc(ch["h"]), rec.inc(hp), rec.nuisance(), hf)
        verdicts["pst"] = _verdict(fit, hf, EXCITATION["h"])
        ev["level"] = (f"h is {np.median(ch['h']):.0f} m where the static pressure says "
                       f"{np.median(hp):.0f} m")
        ev["pst"] = (None if fit is None else
                     f"its increments are {fit.gain:.3g} times those of the pressure altitude")
    fit = _vertical_fit(rec, ch, ch, hf) if all(c in ch for c in ("phi", "theta")) else None
    if fit is not None:
        verdicts["vertical"] = _verdict(fit, hf, EXCITATION["h"])
        ev["vertical"] = f"its rate is {fit.gain:.3g} times the vertical speed"
    notes["altitude"] = "ran: " + ", ".join(f"{k} {v}" for k, v in verdicts.items())
    decided = {v for v in verdicts.values() if v is not None}
    if len(decided) != 1 or 1.0 in decided:
        return []
    factor = decided.pop()
    why = "; ".join(ev[k] for k, v in verdicts.items() if v == factor)
    ch["h"] = ch["h"] / factor
    return [_unit_finding(source, "h", ("h",), factor, why)]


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


# ---------------------------------------------------------------------------- jumps

def _predicted_rates(rec: _Record, ch: Mapping, g: float, r_imu) -> dict[str, NDArray]:
    """The rate of each channel with a predictor, from the other channels."""
    out = {}
    if all(c in ch for c in _RATES + _ATTITUDE):
        rates = euler_rates(ch["p"], ch["q"], ch["r"], ch["phi"], ch["theta"])
        out.update((c, x) for c, x in zip(_ANGLES, rates, strict=True) if c in ch)
    flow = _flow(ch)
    if "vtas" in ch and all(c in ch for c in _ACCEL + _RATES + _ATTITUDE):
        f = np.column_stack([ch[c] for c in _ACCEL])
        out["vtas"] = airspeed_rate(f, ch["phi"], ch["theta"], *(flow or (0.0, 0.0)), g=g)
    if "h" in ch and "gps_vd" in ch:
        out["h"] = -ch["gps_vd"]
    elif "h" in ch and all(c in ch for c in ("vtas", "phi", "theta")):
        out["h"] = vertical_speed(ch["vtas"], ch["phi"], ch["theta"], *(flow or (0.0, 0.0)))
    return out


def _step_residuals(rec: _Record, y: NDArray, rate: NDArray, wrap: bool) -> NDArray:
    """One-sample steps of `y` minus those of the integral of `rate` (NaN across gaps)."""
    e = np.diff(y) - np.diff(rec.integral(rate))
    e = _wrap(e) if wrap else e
    gap = np.ones(e.size, bool)
    for s in rec.segments:
        gap[s.start:s.stop - 1] = False
    e[gap] = np.nan
    return e


def _jump_steps(rec: _Record, ch: Mapping, name: str, rate: NDArray) -> dict[int, float]:
    """Steps (index of the sample before) of channel `name` beyond the jump thresholds that
    persist (a spike that returns is no jump), with their size over the threshold."""
    e = _step_residuals(rec, ch[name], rate, wrap=name in ("psi", "phi"))
    fin = np.isfinite(e)
    if fin.sum() < 10:
        return {}
    dev = np.abs(e - np.nanmedian(e))
    s = 1.4826 * np.nanmedian(dev)
    d = np.abs(np.diff(ch[name]))
    lsb = float(np.min(d[d > 0])) if np.any(d > 0) else 0.0
    limit = max(JUMP_K * max(s, lsb), JUMP_MIN[name])
    idx = np.flatnonzero(fin & (dev > limit))
    level = np.concatenate([[0.0], np.cumsum(np.where(fin, e, 0.0))])   # y - its prediction
    m = max(3, int(round(JUMP_PERSIST_S / rec.step)))
    out: dict[int, float] = {}
    for group in np.split(idx, np.flatnonzero(np.diff(idx) > JUMP_GROUP) + 1):
        if group.size == 0:
            continue
        a, b = int(group[0]), int(group[-1]) + 1
        shift = np.median(level[b:b + m]) - np.median(level[max(0, a - m + 1):a + 1])
        if abs(shift) > limit:
            out.update({int(i): float(dev[i] / limit) for i in group})
    return out


def _jump_check(rec: _Record, ch: Mapping, source: str, g: float, r_imu, rows, skip: set,
                notes: dict) -> list[CompatibilityFinding]:
    rates = {k: v for k, v in _predicted_rates(rec, ch, g, r_imu).items() if k not in skip}
    if not rates:
        notes["jumps"] = "skipped: no channel with a predictor"
        return []
    steps = {name: _jump_steps(rec, ch, name, rate) for name, rate in rates.items()}
    events = _group_events(steps)
    notes["jumps"] = f"ran on {', '.join(rates)}: {len(events)} event(s)"
    out = [_jump_finding(rec, ch, source, ev, rows) for ev in events[:MAX_JUMPS]]
    if len(events) > MAX_JUMPS:
        rest = events[MAX_JUMPS:]
        first = min(rest[0][c][0] for c in rest[0])
        chs = tuple(c for c in _JUMPERS if any(c in ev for ev in rest))
        out.append(CompatibilityFinding(
            "jump", chs, f"{source}: {len(rest)} more jumps of {_names(chs)}, the first "
            f"between {_at(rows, first)} and {_at(rows, first + 1)} (t = "
            f"{rec.t[first + 1]:.9g} s); cut the file into records without jumps", None,
            first + 1, float(rec.t[first + 1])))
    return out


def _group_events(steps: Mapping[str, dict[int, float]]) -> list[dict[str, list[int]]]:
    """Steps of all channels grouped into events (within JUMP_GROUP samples)."""
    allsteps = sorted((i, c) for c, d in steps.items() for i in d)
    events: list[dict[str, list[int]]] = []
    last = None
    for i, c in allsteps:
        if last is None or i - last > JUMP_GROUP:
            events.append({})
        events[-1].setdefault(c, []).append(i)
        last = i
    return events


def _at(rows, i: int) -> str:
    return f"row {int(rows[i])}" if rows is not None else f"sample {i + 1}"


def _jump_finding(rec: _Record, ch: Mapping, source: str, ev: Mapping[str, list[int]],
                  rows) -> CompatibilityFinding:
    first = min(min(v) for v in ev.values())
    last = max(max(v) for v in ev.values())
    chs = [c for c in _JUMPERS if c in ev]
    sizes = []
    for c in chs:
        d = ch[c][last + 1] - ch[c][first]
        d = float(_wrap(d)) if c in ("phi", "psi") else float(d)
        sizes.append(f"{c} by {d / DEG:.3g} deg" if c in _ANGLES else
                     f"{c} by {d:.3g} {'m/s' if c == 'vtas' else 'm'}")
    n = last + 1 - first
    where = (f"between {_at(rows, first)} and {_at(rows, last + 1)} (t = "
             f"{rec.t[first]:.9g} to {rec.t[last + 1]:.9g} s"
             + (f", {n} samples" if n > 1 else "") + ")")
    look = "jump" if len(chs) > 1 else "jumps"
    return CompatibilityFinding(
        "jump", tuple(chs), f"{source}: {_names(chs)} {look} {where}, {', '.join(sizes)}, "
        f"far beyond what the other channels allow: two records glued together, or a "
        f"recorder fault; cut the file there (t_start/t_end) or fix it", None, first + 1,
        float(rec.t[first + 1]))


# ---------------------------------------------------------------------------- stuck

_MOVERS = {   # channel: (kind of movement, channels that move it)
    "h": ("altitude", ("pst", "pst_nb", "h_rad", "gps_d")),
    "pst": ("altitude", ("h", "pst_nb", "h_rad", "gps_d")),
    "pst_nb": ("altitude", ("h", "pst", "h_rad", "gps_d")),
    "h_rad": ("altitude", ("h", "pst", "pst_nb", "gps_d")),
    "oat": ("altitude", ("h", "pst", "pst_nb", "gps_d")),
    "ptot": ("speed", ("vtas", "mach", "pdyn")),
    "pdyn": ("speed", ("vtas", "mach", "ptot")),
    "vtas": ("speed", ("mach", "pdyn", "ptot")),
    "mach": ("speed", ("vtas", "pdyn", "ptot")),
    "phi": ("angle", ("int_p",)), "theta": ("angle", ("int_q",)), "psi": ("angle", ("int_r",)),
    "p": ("angle", ("phi",)), "q": ("angle", ("theta",)), "r": ("angle", ("psi",)),
    "ax": ("angle", ("theta",)), "az": ("angle", ("theta", "phi")),
    "ay": ("angle", ("phi", "psi")),
    "alpha": ("angle", ("theta",)), "pda": ("angle", ("theta",)),
    "beta": ("angle", ("psi", "phi")), "pdb": ("angle", ("psi", "phi")),
}
"""Which channels say that a channel must move: a stuck ``h_rad`` while ``h`` climbs."""


def _as_mover(rec: _Record, ch: Mapping, name: str, kind: str) -> NDArray | None:
    """Channel `name` in the unit of `kind` (altitude [m], speed [m/s], angle [rad])."""
    if name.startswith("int_"):
        return rec.integral(ch[name[4:]]) if name[4:] in ch else None
    if name not in ch:
        return None
    x = ch[name]
    if name in ("pst", "pst_nb"):
        return None if np.any(x <= P_MIN) or np.any(x >= P_MAX) else pressure_altitude(x)
    if name == "gps_d":
        return -x
    if name == "mach":
        return 340.0 * x
    if name in ("pdyn",):
        return np.sqrt(np.maximum(2.0 * x / 1.225, 0.0))
    if name == "ptot":
        return None
    return np.unwrap(x) if name == "psi" else x


def _flat_run(x: NDArray) -> tuple[int, int, str]:
    """(start, length, value) of the longest run of equal consecutive values, or the whole of
    `x` if it only toggles between two values (stuck within its quantization)."""
    change = np.flatnonzero(np.diff(x) != 0) + 1
    starts = np.concatenate([[0], change])
    lengths = np.diff(np.concatenate([starts, [x.size]]))
    k = int(np.argmax(lengths))
    if lengths[k] < STUCK_FRACTION * x.size:
        values = np.unique(x)
        if values.size == 2:
            return 0, x.size, f"{values[0]:.6g} or {values[1]:.6g}"
    return int(starts[k]), int(lengths[k]), f"{x[starts[k]]:.6g}"


def _stuck_check(rec: _Record, ch: dict, source: str, notes: dict
                 ) -> list[CompatibilityFinding]:
    out = []
    for name, (kind, movers) in _MOVERS.items():
        if name not in ch:
            continue
        found = _stuck_in(rec, ch, name, kind, movers)
        if found is not None:
            out.append(CompatibilityFinding("stuck", (name,), f"{source}: {name} {found}; it "
                                            f"is left out of the analysis"))
    for f in out:
        ch.pop(f.channels[0])
    notes["stuck"] = "ran: " + (", ".join(f.channels[0] for f in out) or "none")
    return out


def _stuck_in(rec: _Record, ch: Mapping, name: str, kind: str, movers) -> str | None:
    """Why channel `name` is stuck (the run and what moved meanwhile), or None."""
    for s in rec.segments:
        x = ch[name][s]
        start, length, value = _flat_run(x)
        t = rec.t[s]
        span = t[min(start + length, x.size) - 1] - t[start]
        if length < STUCK_FRACTION * x.size or span < STUCK_MIN_S:
            continue
        run = slice(s.start + start, s.start + start + length)
        for m in movers:
            y = _as_mover(rec, ch, m, kind)
            if y is None or m in (name, f"int_{name}"):
                continue
            moved = float(np.ptp(y[run]))
            if moved > (STUCK_MOVES_OAT if name == "oat" else STUCK_MOVES[kind]):
                unit = {"altitude": "m", "speed": "m/s", "angle": "deg"}[kind]
                size = moved / DEG if kind == "angle" else moved
                what = f"the integral of {m[4:]}" if m.startswith("int_") else m
                return (f"holds {value} over {100 * length / x.size:.0f} % of the "
                        f"record (t = {t[start]:.9g} to {t[start] + span:.9g} s) while "
                        f"{what} moves by {size:.3g} {unit}: stuck, or out of its range")
    return None


# ---------------------------------------------------------------------------- entry point

def _validated(channels: Mapping, rows) -> tuple[dict, NDArray | None]:
    if "t" not in channels:
        raise ValueError(f"channels must hold the time 't', got {', '.join(channels) or 'none'}")
    t = np.asarray(channels["t"], dtype=float)
    if t.ndim != 1 or t.size < 3 or not np.all(np.isfinite(t)):
        raise ValueError(f"channels['t'] must be 1-D and finite with at least 3 samples, got "
                         f"shape {t.shape}")
    if np.any(np.diff(t) <= 0):
        i = int(np.flatnonzero(np.diff(t) <= 0)[0]) + 1
        raise ValueError(f"channels['t'] must increase strictly; t[{i}] = {t[i]:.9g} s follows "
                         f"t[{i - 1}] = {t[i - 1]:.9g} s")
    ch = {}
    for k, v in channels.items():
        a = np.asarray(v)
        if a.dtype.kind not in "fiu":
            continue
        a = a.astype(float)
        if a.shape != t.shape:
            raise ValueError(f"channels[{k!r}] has shape {a.shape}, t has {t.shape}")
        if np.all(np.isfinite(a)):
            ch[k] = a
    if rows is not None:
        rows = np.asarray(rows)
        if rows.shape != t.shape:
            raise ValueError(f"rows must give one row number per sample ({t.size}), got "
                             f"shape {rows.shape}")
    return ch, rows


def check_compatibility(channels: Mapping[str, NDArray], *, source: str,
                        imu_position_m: Sequence[float] = (0.0, 0.0, 0.0), g: float = G0,
                        rows: Sequence[int] | None = None) -> CompatibilityResult:
    """Check that the channels of one record agree with each other (see the module).

    Parameters
    ----------
    channels : mapping of str to ndarray
        Contract names in SI units and radians: ``t`` [s] (required, strictly increasing;
        gaps split the record), ``ax, ay, az`` [m/s^2], ``p, q, r`` [rad/s], ``phi, theta,
        psi`` [rad], ``vtas`` [m/s], ``h`` [m], and optionally ``alpha, beta`` [rad],
        ``pdyn, ptot, pst, pst_nb`` [Pa], ``oat`` [K], ``mach`` [-], ``h_rad`` [m],
        ``gps_vd`` [m/s], ``pda, pdb`` [Pa]. Any may be absent: each check runs where its
        channels are present. Channels with non-finite values are not used.
    source : str
        What the channels are (a file name): the head of every message.
    imu_position_m : 3 floats
        Accelerometer position from the c.g., body axes [m].
    g : float
        Gravity [m/s^2].
    rows : sequence of int, optional
        The row (line) of the file of each sample, for the messages of jumps; without it they
        name samples counted from 1.

    Returns
    -------
    CompatibilityResult
        The findings; ``errors`` must refuse the data, ``stuck`` channels be left out.

    Raises
    ------
    ValueError
        If ``t`` is missing or not strictly increasing, or a channel's length differs.
    """
    ch, rows = _validated(channels, rows)
    r_imu = np.asarray(imu_position_m, dtype=float)
    if r_imu.shape != (3,) or not np.all(np.isfinite(r_imu)):
        raise ValueError(f"imu_position_m must be 3 finite numbers [m], got {imu_position_m!r}")
    if not (isinstance(g, (int, float)) and 9.0 < g < 10.5):
        raise ValueError(f"g must be the gravity in m/s^2 (about 9.81), got {g!r}")
    rec, rec_v = _Record.of(ch["t"], WINDOW_S), _Record.of(ch["t"], VERTICAL_WINDOW_S)
    notes: dict[str, str] = {}
    findings = _stuck_check(rec, ch, source, notes)
    units = _accel_check(rec, ch, source, g, r_imu, notes)
    units += _attitude_check(rec, rec_v, ch, source, notes)
    units += _speed_check(rec, ch, source, g, r_imu, notes)
    units += _altitude_check(rec_v, ch, source, notes)
    skip = {c for f in units for c in f.channels}
    findings += units
    findings += _jump_check(rec, ch, source, g, r_imu, rows, skip, notes)
    return CompatibilityResult(source, tuple(findings), notes)

"""Increments of a channel against those the other channels predict, fitted robustly.

The kinematic relations of the data-compatibility checks (Eq. A-C of
:mod:`flowangles.calibration.data_compatibility`), the time base of a record (segments
without gaps, the windows of the increments, running integrals), and the fit of a channel's
increments against the predicted ones with a free bias rate and the windows with outliers
left out: the residual at each candidate unit factor, and the factor it decides for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from flyby.physics.atmosphere import G0

__all__ = ["euler_rates", "vertical_speed", "airspeed_rate"]

DEG = math.pi / 180.0
RATES, ANGLES, ACCEL = ("p", "q", "r"), ("phi", "theta", "psi"), ("ax", "ay", "az")
ATTITUDE = ("phi", "theta")                        # needed by Eq. A-C (psi only by A)

WINDOW_S = 1.0
"""Increments are taken over windows of 1 s (half overlapping): long enough to average
sensor noise and quantization (ATTAS pst in steps of 25 Pa), short enough for the gyro and
accelerometer biases to stay small. Set on ATTAS Elv1/Ail1/Rud1 and simulated seed 2003."""
VERTICAL_WINDOW_S = 2.0
"""The vertical-speed and altitude checks take increments over 2 s: the pressure altitude of
ATTAS carries static-pressure errors of the maneuver that 1 s windows do not average (share
of the h increments unexplained on Elv1/Ail1/Rud1: 0.30/0.16/0.18 at 1 s, 0.05/0.06/0.05
at 2 s)."""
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
ALPHA_MAX = 0.6
"""Flow angles beyond 0.6 rad (34 deg) are not used in the kinematic checks."""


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


def flow_angles(ch: Mapping[str, NDArray]) -> tuple[NDArray, NDArray] | None:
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
class Record:
    """Time base of a record: segments without gaps and the windows of the increments."""

    t: NDArray
    segments: tuple[slice, ...]
    i0: NDArray        # window starts
    i1: NDArray        # window ends

    @classmethod
    def of(cls, t: NDArray, window: float) -> Record:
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
        return wrap_angle(d) if wrap else d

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


def wrap_angle(a: NDArray) -> NDArray:
    return (a + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------- fits

@dataclass(frozen=True)
class Fit:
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


def factor_fit(dy: NDArray, dx: NDArray, nuisance: NDArray, factors: Sequence[float]
                ) -> Fit | None:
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
    return Fit(float(sol[0]), rss, total, int(keep.sum()), signal)


def factor_verdict(fit: Fit | None, factors: Sequence[float], floor: float) -> float | None:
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

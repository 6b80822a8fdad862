"""What the data show elsewhere about an instrument: the accelerometers at 1 g, and along
the path in an acceleration run or a take-off roll.

In unaccelerated flight (straight and steady: level, climbing, or in a steady sideslip) and on
the ground at rest the accelerometers read the specific force of gravity alone, ``|a| = g``;
along a take-off roll or an acceleration run ``|a|^2 = g^2 + (dV/dt)^2``. Averaged over the
steady stretches of the recording, ``|a| / g - 1`` is the scale factor of the axis that
carries gravity (``az`` in level flight) to within its bias over g (0.3 % for 0.03 m/s^2) and
local gravity (0.3 %): a scale factor the diagnosis refits beyond about 2 % of it is not what
the data show, whatever the maneuvers' residuals prefer (issue 19: +19 % was offered as
physics on a load-factor channel mapped with the wrong convention).

The longitudinal axis carries little gravity in level flight; it is bounded by the windows of
steady attitude in which the airspeed changes: the take-off roll, acceleration and
deceleration runs. With the rates near zero, the attitude steady, no sideslip and the wind
constant, the specific force along the body x axis is

    f_x = dV/dt cos(alpha) + g sin(theta),   alpha = theta - asin(dh/dt / V)

(on the runway dh/dt = 0, alpha = theta), so ``ax_measured = (1 + s_x) f_x + b_x`` over
those windows and the 1 g ones (:func:`along_path_scale`) gives the scale factor ``s_x`` and
its std, to within the airspeed's own error (a 1 % scale error of ``vtas`` is 1 % of
``dV/dt``: on the 6-DOF simulator's campaign the windows read s_x 0.011 low).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ALONG_PATH_TOLERANCE", "ONE_G_TOLERANCE", "AlongPath", "AlongPathLimits", "OneG",
           "along_path_scale", "steady_one_g"]

ONE_G_TOLERANCE = 0.02
"""Largest difference [-] of an accelerometer scale factor from the one the steady stretches
show (their |a| / g - 1): the bias over g, local gravity and the along-path acceleration left
in the windows are a few 0.1 % each."""

ALONG_PATH_TOLERANCE = 0.03
"""Largest difference [-] of the longitudinal accelerometer's scale factor from the one the
acceleration windows show: the airspeed's scale error (1-2 %) and the unmodelled change of
the angle of attack with speed."""


@dataclass(frozen=True)
class AlongPath:
    """The longitudinal accelerometer against the change of airspeed (:func:`along_path_scale`).

    ``scale`` [-] and its ``std`` from the regression of the measured ``ax`` on the specific
    force the windows predict, ``bias`` [m/s^2] its intercept, ``span`` [m/s^2] the range of
    the predicted specific force, ``seconds`` and ``maneuvers`` the windows used."""

    scale: float
    std: float
    bias: float
    span: float
    seconds: float
    maneuvers: tuple[str, ...]

    @property
    def text(self) -> str:
        where = ", ".join(self.maneuvers[:3]) + (" ..." if len(self.maneuvers) > 3 else "")
        return (f"the windows of steady attitude with a changing airspeed ({self.seconds:.0f} s "
                f"in {where}, specific force {self.span:.2g} m/s^2 apart) read ax with a scale "
                f"factor of {self.scale:+.4f} +- {self.std:.2g}")


@dataclass(frozen=True)
class OneG:
    """The accelerometers' reading in the steady stretches of a recording.

    Attributes
    ----------
    scale : float
        ``mean(|a| / g) - 1`` over the steady windows [-].
    std : float
        Its standard deviation from the spread of the windows [-].
    seconds : float
        Steady time found [s].
    maneuvers : tuple of str
        The maneuvers that hold it.
    axes : tuple of str
        The accelerometer axes that carry gravity there (mean share above 0.9): those whose
        scale factor the reading bounds.
    along : AlongPath or None
        The longitudinal axis against the change of airspeed, where the recording holds
        acceleration windows (a take-off roll, acceleration runs).
    """

    scale: float
    std: float
    seconds: float
    maneuvers: tuple[str, ...]
    axes: tuple[str, ...]
    along: AlongPath | None = None

    def bounds(self, channel: str, value: float) -> bool:
        """Whether a scale factor `value` [-] of `channel` agrees with what the data show: the
        1 g reading for the axes that carry gravity, the acceleration windows for ``ax``."""
        if channel in self.axes:
            return abs(value - self.scale) <= ONE_G_TOLERANCE + 3.0 * self.std
        if channel == "ax" and self.along is not None:
            return abs(value - self.along.scale) <= ALONG_PATH_TOLERANCE + 3.0 * self.along.std
        return True

    def observed(self, channel: str) -> float | None:
        """The scale factor [-] the data show for `channel`, or None where they show none."""
        if channel in self.axes:
            return self.scale
        return self.along.scale if channel == "ax" and self.along is not None else None

    def describe(self, channel: str) -> str:
        """What the data show for `channel`, in words (the 1 g reading where none)."""
        if channel not in self.axes and channel == "ax" and self.along is not None:
            return self.along.text
        return self.text

    @property
    def text(self) -> str:
        where = ", ".join(self.maneuvers[:3]) + (" ..." if len(self.maneuvers) > 3 else "")
        return (f"the steady stretches ({self.seconds:.0f} s in {where}) read |a| = "
                f"{1.0 + self.scale:.4f} g")


def steady_one_g(maneuvers: Sequence, g: float = 9.80665, window_s: float = 2.0,
                 max_rate: float = 0.02, max_spread: float = 0.15,
                 max_accel: float = 0.3) -> OneG | None:
    """The accelerometers' |a| / g in the steady windows of `maneuvers`, or None if none.

    Parameters
    ----------
    maneuvers : sequence of (name, channels)
        Channels [SI] with ``t``, ``ax``, ``ay``, ``az``, ``p``, ``q``, ``r`` (and ``vtas``,
        whose change is removed from |a|).
    g : float
        Gravity [m/s^2].
    window_s : float
        Length of the windows [s].
    max_rate : float
        Largest |p|, |q|, |r| in a steady window [rad/s] (1.1 deg/s).
    max_spread : float
        Largest standard deviation of each accelerometer axis in a window [m/s^2].
    max_accel : float
        Largest |dV/dt| in a window [m/s^2] (from vtas; windows without vtas pass).
    """
    ratios, names, axes_share, secs = [], [], [], 0.0
    for name, ch in maneuvers:
        t = np.asarray(ch["t"], dtype=float)
        if t.size < 3:
            continue
        dt = float(np.median(np.diff(t)))
        n = max(int(round(window_s / dt)), 3)
        a = np.stack([np.asarray(ch[c], float) for c in ("ax", "ay", "az")], axis=1)
        w = np.stack([np.asarray(ch[c], float) for c in ("p", "q", "r")], axis=1)
        v = np.asarray(ch["vtas"], float) if "vtas" in ch else None
        found = False
        for k in range(0, t.size - n + 1, n):
            sl = slice(k, k + n)
            if np.max(np.abs(w[sl])) > max_rate or np.max(np.std(a[sl], axis=0)) > max_spread:
                continue
            acc = 0.0
            if v is not None:
                acc = float(np.polyfit(t[sl] - t[k], v[sl], 1)[0])
                if abs(acc) > max_accel:
                    continue
            mean = np.mean(a[sl], axis=0)
            norm = float(np.linalg.norm(mean))
            ratios.append(np.sqrt(max(norm**2 - acc**2, 0.0)) / g)
            axes_share.append(np.abs(mean) / norm)
            secs += n * dt
            found = True
        if found:
            names.append(name)
    if not ratios:
        return None
    r = np.asarray(ratios)
    share = np.mean(axes_share, axis=0)
    return OneG(float(np.mean(r) - 1.0), float(np.std(r) / np.sqrt(r.size)), secs,
                tuple(names), tuple(c for c, s in zip(("ax", "ay", "az"), share, strict=True)
                                    if s > 0.9), along_path_scale(maneuvers, g))


@dataclass(frozen=True)
class AlongPathLimits:
    """The windows of :func:`along_path_scale` and what its regression needs.

    Attributes
    ----------
    window_s : float
        Length of the windows [s].
    max_rate : float
        Largest |p|, |q|, |r| in a window [rad/s].
    max_theta_std : float
        Largest standard deviation of the pitch attitude in a window [rad].
    max_ay : float
        Largest |mean ay| in a window [m/s^2] (no sideslip).
    min_span : float
        Smallest span of the predicted force over the windows [m/s^2].
    min_windows : int
        Fewest windows.
    max_std : float
        Largest standard deviation of the scale factor [-].
    """

    window_s: float = 4.0
    max_rate: float = 0.02
    max_theta_std: float = 0.005
    max_ay: float = 0.3
    min_span: float = 1.0
    min_windows: int = 10
    max_std: float = 0.01


def along_path_scale(maneuvers: Sequence, g: float = 9.80665,
                     limits: AlongPathLimits = AlongPathLimits()) -> AlongPath | None:
    """The longitudinal accelerometer's scale factor from the windows of steady attitude.

    In each window (`limits`: rates below `max_rate` [rad/s], pitch attitude steady within
    `max_theta_std` [rad], no sideslip: |mean ay| below `max_ay` [m/s^2]) the specific force
    along the body x axis is ``dV/dt cos(alpha) + g sin(theta)`` with ``alpha = theta -
    asin(dh/dt / V)`` (``dV/dt`` and ``dh/dt`` the slopes of ``vtas`` and ``h`` over the
    window); the measured mean ``ax`` regressed on it over all windows gives ``1 + s_x`` and
    the bias. None without ``vtas`` and ``h``, with fewer than `min_windows` windows, a span of
    the predicted force below `min_span` [m/s^2] (no acceleration run, no take-off roll: the
    scale cannot be told from the bias) or a scale std above `max_std`.

    Parameters
    ----------
    maneuvers : sequence of (name, channels)
        Channels [SI] with ``t``, ``ax``, ``ay``, ``p``, ``q``, ``r``, ``theta``, ``vtas``,
        ``h``.
    g : float
        Gravity [m/s^2].
    limits : AlongPathLimits
    """
    lim = limits
    window_s, max_rate, max_theta_std, max_ay = (lim.window_s, lim.max_rate, lim.max_theta_std,
                                                 lim.max_ay)
    min_span, min_windows, max_std = lim.min_span, lim.min_windows, lim.max_std
    x, y, names, secs = [], [], [], 0.0
    for name, ch in maneuvers:
        if not all(c in ch for c in ("vtas", "h", "theta")):
            continue
        t = np.asarray(ch["t"], dtype=float)
        if t.size < 3:
            continue
        dt = float(np.median(np.diff(t)))
        n = max(int(round(window_s / dt)), 3)
        w = np.stack([np.asarray(ch[c], float) for c in ("p", "q", "r")], axis=1)
        th, v, h = (np.asarray(ch[c], float) for c in ("theta", "vtas", "h"))
        ax, ay = np.asarray(ch["ax"], float), np.asarray(ch["ay"], float)
        used = False
        for k in range(0, t.size - n + 1, n):
            sl = slice(k, k + n)
            if not (np.all(np.isfinite(v[sl])) and np.all(np.isfinite(h[sl]))) or \
                    np.max(np.abs(w[sl])) > max_rate or np.std(th[sl]) > max_theta_std or \
                    abs(np.mean(ay[sl])) > max_ay:
                continue
            tt = t[sl] - t[k]
            dv, dh = np.polyfit(tt, v[sl], 1)[0], np.polyfit(tt, h[sl], 1)[0]
            vm, thm = float(np.mean(v[sl])), float(np.mean(th[sl]))
            # at rest (or nearly) the path angle is the runway's: alpha = theta
            gamma = np.arcsin(np.clip(dh / vm, -1.0, 1.0)) if vm > 10.0 else 0.0
            alpha = thm - gamma
            x.append(dv * np.cos(alpha) + g * np.sin(thm))
            y.append(float(np.mean(ax[sl])))
            secs += n * dt
            used = True
        if used:
            names.append(name)
    if len(x) < min_windows:
        return None
    xa, ya = np.asarray(x), np.asarray(y)
    span = float(np.ptp(xa))
    if span < min_span:
        return None
    a = np.column_stack([xa, np.ones_like(xa)])
    coef, *_ = np.linalg.lstsq(a, ya, rcond=None)
    r = ya - a @ coef
    cov = float(r @ r) / (xa.size - 2) * np.linalg.inv(a.T @ a)
    std = float(np.sqrt(cov[0, 0]))
    if std > max_std:
        return None
    return AlongPath(float(coef[0] - 1.0), std, float(coef[1]), span, secs, tuple(names))

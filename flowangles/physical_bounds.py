"""What the data show elsewhere about an instrument: the accelerometers at 1 g.

In unaccelerated flight (straight and steady: level, climbing, or in a steady sideslip) and on
the ground at rest the accelerometers read the specific force of gravity alone, ``|a| = g``;
along a take-off roll or an acceleration run ``|a|^2 = g^2 + (dV/dt)^2``. Averaged over the
steady stretches of the recording, ``|a| / g - 1`` is the scale factor of the axis that
carries gravity (``az`` in level flight) to within its bias over g (0.3 % for 0.03 m/s^2) and
local gravity (0.3 %): a scale factor the diagnosis refits beyond about 2 % of it is not what
the data show, whatever the maneuvers' residuals prefer (issue 19: +19 % was offered as
physics on a load-factor channel mapped with the wrong convention).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["ONE_G_TOLERANCE", "OneG", "steady_one_g"]

ONE_G_TOLERANCE = 0.02
"""Largest difference [-] of an accelerometer scale factor from the one the steady stretches
show (their |a| / g - 1): the bias over g, local gravity and the along-path acceleration left
in the windows are a few 0.1 % each."""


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
    """

    scale: float
    std: float
    seconds: float
    maneuvers: tuple[str, ...]
    axes: tuple[str, ...]

    def bounds(self, channel: str, value: float) -> bool:
        """Whether a scale factor `value` [-] of `channel` agrees with the 1 g reading."""
        if channel not in self.axes:
            return True
        return abs(value - self.scale) <= ONE_G_TOLERANCE + 3.0 * self.std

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
                                    if s > 0.9))

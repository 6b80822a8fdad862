"""Five-hole probe and vane models (paper Eq. 3-5 and 11-12).

The sensitivity ``K`` is per degree (contract): ``p_da = K * p_dyn * alpha_deg + bias`` [Pa].
All angles in and out of these functions are in radians; the degree enters only through ``K``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "DEG",
    "angles_from_pressures",
    "difference_pressure",
    "dynamic_pressure_corrected",
    "flow_angle_from_coefficients",
    "vane_angle",
    "vane_lag",
]

DEG = np.pi / 180.0  # [rad/deg]


def _check_positive(name: str, value) -> None:
    if not np.all(np.isfinite(value)) or np.any(np.asarray(value) <= 0):
        raise ValueError(f"{name} must be positive and finite, got {value!r}")


def angles_from_pressures(pda, pdb, pdyn, k_alpha: float, k_beta: float):
    """Flow angles from the difference pressures (Eq. 3), biases already removed.

    Parameters
    ----------
    pda, pdb : array_like
        Difference pressures for angle of attack and sideslip [Pa].
    pdyn : array_like
        Dynamic pressure of the probe, ``ptot - pst`` [Pa]; positive.
    k_alpha, k_beta : float
        Sensitivities [1/deg].

    Returns
    -------
    alpha, beta : ndarray
        [rad]
    """
    _check_positive("k_alpha", k_alpha)
    _check_positive("k_beta", k_beta)
    pdyn = np.asarray(pdyn, dtype=float)
    _check_positive("pdyn", pdyn)
    return (np.asarray(pda) / (k_alpha * pdyn) * DEG, np.asarray(pdb) / (k_beta * pdyn) * DEG)


def difference_pressure(angle, pdyn, k: float, bias: float = 0.0):
    """Difference pressure of the probe for a flow angle (Eq. 4; Eq. 5 with delayed inputs).

    Parameters
    ----------
    angle : array_like
        Local flow angle at the probe (``alpha_nb`` or ``beta_nb``) [rad].
    pdyn : array_like
        Dynamic pressure [Pa].
    k : float
        Sensitivity [1/deg].
    bias : float
        Zero shift of the recorded difference pressure [Pa].

    Returns
    -------
    ndarray
        ``k * pdyn * angle_deg + bias`` [Pa].
    """
    return k * np.asarray(pdyn) * (np.asarray(angle) / DEG) + bias


def vane_angle(angle, f: float, bias: float = 0.0, cross=None, c: float = 0.0):
    """Flow angle read by a vane: ``f * angle + c * cross + bias`` [rad].

    `cross` is the other flow angle [rad] (sideslip for an angle-of-attack vane): a vane on
    the side of the fuselage turns with the cross flow, ``alpha_m = f_alpha alpha +
    c_alpha_beta beta + bias_alpha`` (cross-coupling; None or ``c = 0``: none).
    """
    out = f * np.asarray(angle, dtype=float) + bias
    return out if cross is None or c == 0.0 else out + c * np.asarray(cross, dtype=float)


LAG_MIN = 1e-4
"""Time constants [s] below which :func:`vane_lag` is the identity (with the limit's slope)."""


def vane_lag(u, tc: float, dt: float):
    """First-order lag ``T dy/dt = u - y`` of a sampled signal and its derivative by ``T``.

    The exact solution for an input linear between samples (first-order hold), started in
    steady state (``y = u`` before the first sample)::

        a = exp(-dt/T),  c = (T/dt) (1 - a)
        y_k = a y_(k-1) + (c - a) u_(k-1) + (1 - c) u_k

    Unlike the zero-order-hold recursion ``y_k = a y_(k-1) + (1 - a) u_k`` it has no lead of
    half a sample (0.05 s at 10 Hz), so a lag and a recording delay stay apart.

    Parameters
    ----------
    u : array_like (n, ...)
        Samples along the first axis.
    tc : float
        Time constant T [s] (>= 0); below :data:`LAG_MIN` the lag is the identity and the
        derivative its limit ``-(u_k - u_(k-1)) / dt``.
    dt : float
        Sample interval [s] (> 0).

    Returns
    -------
    y, dy_dT : ndarray like `u`
        [unit of u], [unit of u / s]
    """
    u = np.asarray(u, dtype=float)
    if not (np.isfinite(tc) and tc >= 0):
        raise ValueError(f"tc must be a time constant >= 0 [s], got {tc!r}")
    _check_positive("dt", dt)
    prev = np.concatenate([u[:1], u[:-1]], axis=0)
    if tc < LAG_MIN:
        return u.copy(), -(u - prev) / dt
    from scipy.signal import lfilter  # loaded only when a lag is modelled

    a = np.exp(-dt / tc)
    c = tc / dt * (1.0 - a)
    zi = np.expand_dims(a * u[0], 0)
    y, _ = lfilter([1.0], [1.0, -a], (c - a) * prev + (1.0 - c) * u, axis=0, zi=zi)
    y_prev = np.concatenate([u[:1], y[:-1]], axis=0)
    da = a * dt / tc**2
    dc = (1.0 - a) / dt - a / tc
    g, _ = lfilter([1.0], [1.0, -a], da * (y_prev - prev) + dc * (prev - u), axis=0,
                   zi=np.zeros_like(zi))
    return y, g


def dynamic_pressure_corrected(pdyn_measured, c_p0: float, c_p1: float):
    """Corrected dynamic pressure ``C_p0 + (1 + C_p1) * pdyn_m`` [Pa] (Eq. 11)."""
    return c_p0 + (1.0 + c_p1) * np.asarray(pdyn_measured)


def flow_angle_from_coefficients(pd, pdyn, c0_deg: float, c1_deg: float):
    """Flow angle ``C_0 + C_1 * pd / pdyn`` of Eq. 12, returned in [rad].

    ``c0_deg`` and ``c1_deg`` are in degrees as in ``windbox.json`` (``C_1 = 1/K``); ``pd``
    and ``pdyn`` [Pa].
    """
    pdyn = np.asarray(pdyn, dtype=float)
    _check_positive("pdyn", pdyn)
    return (c0_deg + c1_deg * np.asarray(pd) / pdyn) * DEG

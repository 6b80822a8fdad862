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


def vane_angle(angle, f: float, bias: float = 0.0):
    """Flow angle read by a vane: ``f * angle + bias`` [rad] (data compatibility check)."""
    return f * np.asarray(angle) + bias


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

"""The kinematic equations of the flight-path reconstruction, and what surrounds them.

States ``[u, v, w, phi, theta, psi, h]`` (body velocity relative to the air [m/s], Euler
angles [rad], height [m]), inputs the specific force at the c.g. and the body rates (flat,
non-rotating earth, NED, gravity ``G0`` down)::

    u' = r v - q w + ax - g sin(theta)            phi'   = p + (q sin(phi) + r cos(phi)) tan(theta)
    v' = p w - r u + ay + g cos(theta) sin(phi)   theta' = q cos(phi) - r sin(phi)
    w' = q u - p v + az + g cos(theta) cos(phi)   psi'   = (q sin(phi) + r cos(phi)) / cos(theta)
    h' = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta)

:func:`kinematic_rhs` is this right-hand side and :func:`integrate_rk4` its textbook
fixed-step RK4 (a per-sample loop: the reference the fast exact discrete form of
:mod:`flowangles.model.kinematics` is tested against). Beside them: the accelerometer correction
to the c.g., the flow angles of a body velocity with their Jacobian, and smoothed time
derivatives of sampled signals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.model.rotations import cross
from flowangles.model.savitzky_golay import savgol_filter
from flyby.physics.atmosphere import G0

__all__ = ["DEFAULT_CONVENTIONS", "SIDESLIP_DEFINITIONS", "Conventions", "cg_specific_force",
           "flow_angles", "input_midpoints", "integrate_rk4", "kinematic_rhs",
           "smoothed_derivative"]

SIDESLIP_DEFINITIONS = ("asin", "atan2")
"""``asin``: ``beta = asin(v / V)`` (the aerodynamic sideslip, our default); ``atan2``:
``beta = atan2(v, u)`` (the flank angle a sideslip vane in the x-y plane reads, FVSysID's
definition)."""


@dataclass(frozen=True)
class Conventions:
    """Constants and definitions of the flight-path reconstruction that software differs in.

    Attributes
    ----------
    gravity_m_s2 : float
        Gravity of the kinematic equations [m/s^2] (default the standard 9.80665; FVSysID's
        ATTAS test cases take 9.80, which moves bias_az by 0.0067 m/s^2).
    sideslip : {"asin", "atan2"}
        Definition of the sideslip angle of a body velocity (see :data:`SIDESLIP_DEFINITIONS`).
    """

    gravity_m_s2: float = G0
    sideslip: str = "asin"

    def __post_init__(self) -> None:
        g = self.gravity_m_s2
        if not isinstance(g, (int, float)) or not 9.7 <= g <= 9.9:
            raise ValueError(f"gravity_m_s2 must be a gravity on earth in [9.7, 9.9] m/s^2, "
                             f"got {g!r}")
        if self.sideslip not in SIDESLIP_DEFINITIONS:
            raise ValueError(f"sideslip must be one of {SIDESLIP_DEFINITIONS}, got "
                             f"{self.sideslip!r}")


DEFAULT_CONVENTIONS = Conventions()
"""Standard gravity and ``beta = asin(v / V)``."""


def input_midpoints(x: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Input at the middle of the step from sample k-1 to k (row k), along axis -2.

    Cubic through samples k-2 .. k+1 where they lie in the segment, else linear: sampled
    inputs are taken as a smooth signal (a linear midpoint costs O(dt^2) in the integrals).
    """
    xm2, xm1, xp1 = (np.roll(x, s, axis=-2) for s in (2, 1, -1))
    cubic = (9.0 * (xm1 + x) - xm2 - xp1) / 16.0
    linear = 0.5 * (xm1 + x)
    # k is a segment's first sample (no step), k-2 lies before it (k-1 is first), or k+1
    # lies after it (k is last); at a segment's second sample, k-2 would be another segment's
    edge = first | np.roll(first, 1) | last
    return np.where(edge[:, None], linear, cubic)


# ----------------------------------------------------------------------------- helpers
def smoothed_derivative(x: np.ndarray, t: np.ndarray, window_s: float = 0.2) -> np.ndarray:
    """Time derivative of sampled signals by a Savitzky-Golay filter (quadratic, ``window_s`` long).

    Parameters
    ----------
    x : ndarray, shape (N, ...)
        Samples on the first axis.
    t : ndarray, shape (N,)
        Sample times [s], uniformly spaced to within 1 %.
    window_s : float
        Filter length [s] (at least 5 samples are used).
    """
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t)))
    n = len(t)
    win = max(5, int(round(window_s / dt)) | 1)
    win = min(win, n if n % 2 else n - 1)
    if win < 3:
        return np.gradient(x, t, axis=0)
    return savgol_filter(x, win, min(2, win - 1), deriv=1, delta=dt, axis=0)


def cg_specific_force(
    a_imu: np.ndarray, omega: np.ndarray, omega_dot: np.ndarray, r_imu: np.ndarray
) -> np.ndarray:
    """Specific force at the c.g. from accelerometers at ``r_imu`` [m] (body axes).

    ``a_cg = a_imu - omega_dot x r - omega x (omega x r)`` [m/s^2]; ``omega`` [rad/s],
    ``omega_dot`` [rad/s^2], all with the last axis 3.
    """
    r = np.asarray(r_imu, dtype=float)
    return a_imu - cross(omega_dot, r) - cross(omega, cross(omega, r))


def flow_angles(v: np.ndarray, sideslip: str = "asin"
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Angle of attack, sideslip and airspeed of body velocities, with their Jacobian.

    Parameters
    ----------
    v : ndarray, shape (..., 3)
        Velocity relative to the air, body axes [m/s].
    sideslip : {"asin", "atan2"}
        ``beta = asin(v / V)`` or ``atan2(v, u)`` (:data:`SIDESLIP_DEFINITIONS`).

    Returns
    -------
    alpha, beta, speed : ndarray, shape (...)
        ``atan2(w, u)`` [rad], ``asin(v / V)`` or ``atan2(v, u)`` [rad], ``V`` [m/s].
    jac : ndarray, shape (..., 3, 3)
        Rows d(alpha, beta, V) / d(u, v, w).
    """
    u, vv, w = np.moveaxis(v, -1, 0)
    uw2 = u * u + w * w
    speed2 = uw2 + vv * vv
    speed = np.sqrt(speed2)
    uw = np.sqrt(uw2)
    alpha = np.arctan2(w, u)
    z = np.zeros_like(u)
    if sideslip == "atan2":
        uv2 = u * u + vv * vv
        beta = np.arctan2(vv, u)
        d_beta = np.stack([-vv / uv2, u / uv2, z], -1)
    elif sideslip == "asin":
        beta = np.arcsin(np.clip(vv / speed, -1.0, 1.0))
        d_beta = np.stack([-u * vv / (speed2 * uw), uw / speed2, -w * vv / (speed2 * uw)], -1)
    else:
        raise ValueError(f"sideslip must be one of {SIDESLIP_DEFINITIONS}, got {sideslip!r}")
    jac = np.stack(
        [
            np.stack([-w / uw2, z, u / uw2], -1),
            d_beta,
            np.stack([u / speed, vv / speed, w / speed], -1),
        ],
        axis=-2,
    )
    return alpha, beta, speed, jac


# ----------------------------------------------------------------------------- reference RK4
def kinematic_rhs(x: np.ndarray, a: np.ndarray, omega: np.ndarray, g: float = G0) -> np.ndarray:
    """Time derivative of the states ``[u, v, w, phi, theta, psi, h]`` (last axis 7).

    ``a`` is the specific force at the c.g. [m/s^2], ``omega`` the body rates [rad/s].
    """
    u, v, w, phi, theta, _psi, _h = np.moveaxis(x, -1, 0)
    ax, ay, az = np.moveaxis(a, -1, 0)
    p, q, r = np.moveaxis(omega, -1, 0)
    sf, cf, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    return np.stack(
        [
            r * v - q * w + ax - g * st,
            p * w - r * u + ay + g * ct * sf,
            q * u - p * v + az + g * ct * cf,
            p + (q * sf + r * cf) * st / ct,
            q * cf - r * sf,
            (q * sf + r * cf) / ct,
            u * st - v * sf * ct - w * cf * ct,
        ],
        axis=-1,
    )


def integrate_rk4(
    t: np.ndarray, x0: np.ndarray, a: np.ndarray, omega: np.ndarray, g: float = G0
) -> np.ndarray:
    """Fixed-step RK4 of :func:`kinematic_rhs`, inputs at half steps as in :func:`reconstruct`.

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s].
    x0 : ndarray, shape (..., 7)
        Initial states ``[u, v, w, phi, theta, psi, h]`` [m/s, rad, m].
    a, omega : ndarray, shape (..., N, 3)
        Specific force at the c.g. [m/s^2] and body rates [rad/s] at the samples.

    Returns
    -------
    ndarray, shape (..., N, 7)
        States at the samples (a Python loop over the samples: a reference, not the fast path).
    """
    x = np.empty(np.broadcast_shapes(np.shape(x0)[:-1], a.shape[:-2]) + (len(t), 7))
    x[..., 0, :] = x0
    first = np.zeros(len(t), dtype=bool)
    first[0] = True
    last = np.roll(first, -1)
    a_mid, w_mid = input_midpoints(a, first, last), input_midpoints(omega, first, last)
    for k in range(len(t) - 1):
        dt = t[k + 1] - t[k]
        am, wm = a_mid[..., k + 1, :], w_mid[..., k + 1, :]
        xk = x[..., k, :]
        k1 = kinematic_rhs(xk, a[..., k, :], omega[..., k, :], g)
        k2 = kinematic_rhs(xk + 0.5 * dt * k1, am, wm, g)
        k3 = kinematic_rhs(xk + 0.5 * dt * k2, am, wm, g)
        k4 = kinematic_rhs(xk + dt * k3, a[..., k + 1, :], omega[..., k + 1, :], g)
        x[..., k + 1, :] = xk + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x

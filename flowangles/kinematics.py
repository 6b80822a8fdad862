"""Flight-path reconstruction model: rigid-body kinematics driven by measured accelerations, rates.

States are the body-axis velocity relative to the air ``u, v, w`` [m/s] (constant wind), the
Euler angles ``phi, theta, psi`` [rad] and the height ``h`` [m]; inputs are the specific force
at the c.g. ``ax, ay, az`` [m/s^2] and the body rates ``p, q, r`` [rad/s] (flat, non-rotating
earth, NED earth axes, gravity ``G0`` down)::

    u' = r v - q w + ax - g sin(theta)            phi'   = p + (q sin(phi) + r cos(phi)) tan(theta)
    v' = p w - r u + ay + g cos(theta) sin(phi)   theta' = q cos(phi) - r sin(phi)
    w' = q u - p v + az + g cos(theta) cos(phi)   psi'   = (q sin(phi) + r cos(phi)) / cos(theta)
    h' = u sin(theta) - v sin(phi) cos(theta) - w cos(phi) cos(theta)

:func:`reconstruct` integrates them in the exact discrete form, without a per-sample Python
loop: the inputs are sampled, and their value in the middle of a step comes from the cubic
through the four nearest samples (linear at segment ends); the attitude relative to the first
sample, ``Q(t)``, is the ordered product of the per-step rotations (rotation vector of the rate
through the step's ends and midpoint, with the coning term), formed by a parallel prefix
product; then
``V_b(t) = Q(t)^T [V_b0 + int_0^t Q a ds + R0^T g t]`` (Simpson's rule per step, the same
quadrature RK4 applies to a pure integral) and ``h(t) = h0 - int V_down ds``. The states are
linear in ``V_b0`` and in accelerometer biases, which gives the analytic sensitivities of
:func:`reconstruction_sensitivities`. :func:`integrate_rk4` is the textbook fixed-step RK4 of
the equations above, the reference the fast form is tested against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from flyby.atmosphere import G0

__all__ = [
    "FlightPath",
    "cg_specific_force",
    "euler_to_quat",
    "flow_angles",
    "KinematicIntegrals",
    "flight_path",
    "integrate_rk4",
    "kinematic_integrals",
    "kinematic_rhs",
    "quat_multiply",
    "quat_rotate",
    "quat_to_euler",
    "quat_to_matrix",
    "reconstruct",
    "reconstruction_sensitivities",
    "smoothed_derivative",
]


# ----------------------------------------------------------------------------- quaternions
def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of quaternions ``[w, x, y, z]`` (last axis, broadcasting)."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def _conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def _quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    # sin(x/2)/x by its series below 1e-4 rad (error < 1e-17)
    k = np.where(angle > 1e-4, np.sin(half) / np.where(angle > 1e-4, angle, 1.0),
                 0.5 - angle**2 / 48.0)
    return np.concatenate([np.cos(half), k * v], axis=-1)


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (last axis 3) by unit quaternions ``q``: ``q v q*``."""
    qv = q[..., 1:]
    t = 2.0 * np.cross(qv, v)
    return v + q[..., :1] * t + np.cross(qv, t)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (last two axes 3 x 3) of unit quaternions ``[w, x, y, z]``."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
            np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
            np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def euler_to_quat(phi, theta, psi) -> np.ndarray:
    """Quaternion body -> NED of Euler angles (yaw ``psi``, pitch ``theta``, roll ``phi``) [rad]."""
    cf, sf = np.cos(0.5 * np.asarray(phi)), np.sin(0.5 * np.asarray(phi))
    ct, st = np.cos(0.5 * np.asarray(theta)), np.sin(0.5 * np.asarray(theta))
    cp, sp = np.cos(0.5 * np.asarray(psi)), np.sin(0.5 * np.asarray(psi))
    return np.stack(
        [
            cf * ct * cp + sf * st * sp,
            sf * ct * cp - cf * st * sp,
            cf * st * cp + sf * ct * sp,
            cf * ct * sp - sf * st * cp,
        ],
        axis=-1,
    )


def quat_to_euler(q: np.ndarray) -> np.ndarray:
    """Euler angles ``[phi, theta, psi]`` [rad] (last axis) of quaternions body -> NED."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    phi = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    theta = np.arcsin(np.clip(2 * (w * y - x * z), -1.0, 1.0))
    psi = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([phi, theta, psi], axis=-1)


def _prefix_product(d: np.ndarray) -> np.ndarray:
    """Inclusive ordered product ``d[0] * d[1] * ... * d[k]`` along axis -2 (log2(N) passes)."""
    p = d.copy()
    shift = 1
    n = d.shape[-2]
    while shift < n:
        p[..., shift:, :] = quat_multiply(p[..., :-shift, :], p[..., shift:, :])
        shift *= 2
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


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
    return a_imu - np.cross(omega_dot, r) - np.cross(omega, np.cross(omega, r))


def flow_angles(v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Angle of attack, sideslip and airspeed of body velocities, with their Jacobian.

    Parameters
    ----------
    v : ndarray, shape (..., 3)
        Velocity relative to the air, body axes [m/s].

    Returns
    -------
    alpha, beta, speed : ndarray, shape (...)
        ``atan2(w, u)`` [rad], ``asin(v / V)`` [rad], ``V`` [m/s].
    jac : ndarray, shape (..., 3, 3)
        Rows d(alpha, beta, V) / d(u, v, w).
    """
    u, vv, w = np.moveaxis(v, -1, 0)
    uw2 = u * u + w * w
    speed2 = uw2 + vv * vv
    speed = np.sqrt(speed2)
    uw = np.sqrt(uw2)
    alpha = np.arctan2(w, u)
    beta = np.arcsin(np.clip(vv / speed, -1.0, 1.0))
    z = np.zeros_like(u)
    jac = np.stack(
        [
            np.stack([-w / uw2, z, u / uw2], -1),
            np.stack([-u * vv / (speed2 * uw), uw / speed2, -w * vv / (speed2 * uw)], -1),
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
    a_mid, w_mid = _midpoints(a, first, last), _midpoints(omega, first, last)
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


# ----------------------------------------------------------------------------- fast form
@dataclass(frozen=True)
class KinematicIntegrals:
    """Integrals of the measured inputs that do not depend on initial conditions or accel biases.

    Attributes
    ----------
    t_rel : ndarray, shape (N,)
        Time since the start of each sample's segment [s].
    segment : ndarray of int, shape (N,)
        Segment index of each sample.
    q_rel : ndarray, shape (..., N, 4)
        ``Q``: attitude of the body at t relative to the body at the segment start.
    int_q, int2_q : ndarray, shape (..., N, 3, 3)
        ``int_0^t Q ds`` [s] and its time integral [s^2].
    int_a, int2_a : ndarray, shape (..., N, 3)
        ``int_0^t Q a ds`` [m/s] and its time integral [m].
    """

    t_rel: np.ndarray
    segment: np.ndarray
    q_rel: np.ndarray
    int_q: np.ndarray
    int2_q: np.ndarray
    int_a: np.ndarray
    int2_a: np.ndarray


@dataclass(frozen=True)
class FlightPath:
    """Reconstructed flight path on a (possibly concatenated, segmented) sample grid.

    Attributes
    ----------
    velocity : ndarray, shape (..., N, 3)
        Body-axis velocity relative to the air [m/s].
    quaternion : ndarray, shape (..., N, 4)
        Attitude body -> NED.
    euler : ndarray, shape (..., N, 3)
        ``phi, theta, psi`` [rad].
    height : ndarray, shape (..., N)
        Height [m].
    integrals : KinematicIntegrals
        The input integrals the states were formed from.
    v0, q0, g_body0 : ndarray, shape (..., L, 3 or 4)
        Initial velocity [m/s] and attitude of each segment, gravity in its body axes [m/s^2].
    displacement0 : ndarray, shape (..., N, 3)
        ``V_b0 t + int int Q a``: displacement relative to the air without gravity, in the
        body axes of the segment start [m].
    """

    velocity: np.ndarray
    quaternion: np.ndarray
    euler: np.ndarray
    height: np.ndarray
    integrals: KinematicIntegrals
    v0: np.ndarray
    q0: np.ndarray
    g_body0: np.ndarray
    displacement0: np.ndarray


def _segment_cumsum(incr: np.ndarray, first: np.ndarray, axis: int) -> np.ndarray:
    """Cumulative sum along ``axis`` of step increments, restarted at each segment start.

    ``incr[k]`` is the increment from sample k-1 to k; values at segment starts are ignored.
    """
    incr = np.moveaxis(incr, axis, 0).copy()
    incr[first] = 0.0
    c = np.cumsum(incr, axis=0)
    seg_start = np.maximum.accumulate(np.where(first, np.arange(len(first)), 0))
    return np.moveaxis(c - c[seg_start], 0, axis)


def _midpoints(x: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """Input at the middle of the step from sample k-1 to k (row k), along axis -2.

    Cubic through samples k-2 .. k+1 where they lie in the segment, else linear: sampled
    inputs are taken as a smooth signal (a linear midpoint costs O(dt^2) in the integrals).
    """
    xm2, xm1, xp1 = (np.roll(x, s, axis=-2) for s in (2, 1, -1))
    cubic = (9.0 * (xm1 + x) - xm2 - xp1) / 16.0
    linear = 0.5 * (xm1 + x)
    edge = first | np.roll(first, -1) | last  # k-1 or k-2 outside, or k+1 outside
    return np.where(edge[:, None], linear, cubic)


def _segments(t: np.ndarray, starts) -> tuple[np.ndarray, np.ndarray]:
    n = t.size
    starts = np.array([0] if starts is None else list(starts), dtype=int)
    if starts.size == 0 or starts[0] != 0 or np.any(np.diff(np.append(starts, n)) < 2):
        raise ValueError(f"starts must begin at 0 and leave >= 2 samples per segment, got {starts}")
    first = np.zeros(n, dtype=bool)
    first[starts] = True
    return starts, first


def kinematic_integrals(
    t: np.ndarray, a: np.ndarray, omega: np.ndarray, starts=None
) -> KinematicIntegrals:
    """Attitude increments and input integrals of the exact discrete form (the costly part).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s]; with ``starts``, several segments concatenated.
    a : ndarray, shape (..., N, 3)
        Specific force at the c.g., body axes [m/s^2].
    omega : ndarray, shape (..., N, 3)
        Body rates [rad/s] (biases removed).
    starts : sequence of int, optional
        First sample index of each segment (default: one segment starting at 0).
    """
    t = np.asarray(t, dtype=float)
    starts, first = _segments(t, starts)
    segment = np.cumsum(first) - 1
    t_rel = t - t[starts][segment]
    dt = np.diff(t, prepend=t[0])  # dt[k]: step from k-1 to k
    dt[first] = 0.0
    dtc, dtm = dt[:, None], dt[:, None, None]
    last = np.roll(first, -1)  # last sample of each segment
    w_prev = np.roll(omega, 1, axis=-2)
    w_mid = _midpoints(omega, first, last)
    # rotation vectors over the full step and its first half (quadratic rate through the
    # step's ends and midpoint), with the coning term of the linear part
    rv_full = dtc / 6.0 * (w_prev + 4.0 * w_mid + omega) + dtc**2 / 12.0 * np.cross(w_prev, omega)
    rv_half = dtc / 24.0 * (5.0 * w_prev + 8.0 * w_mid - omega) + dtc**2 / 48.0 * np.cross(
        w_prev, w_mid)
    p = _prefix_product(_quat_from_rotvec(rv_full))
    q_rel = quat_multiply(_conj(p[..., starts, :][..., segment, :]), p)
    q_mid = quat_multiply(np.roll(q_rel, 1, axis=-2), _quat_from_rotvec(rv_half))
    # Simpson's rule per step (RK4 of a pure quadrature) for int Q a ds and int Q ds
    fa = quat_rotate(q_rel, a)
    fa_mid = quat_rotate(q_mid, _midpoints(a, first, last))
    int_a = _segment_cumsum(dtc / 6.0 * (np.roll(fa, 1, axis=-2) + 4.0 * fa_mid + fa), first, -2)
    mq = quat_to_matrix(q_rel)
    mq_mid = quat_to_matrix(q_mid)
    int_q = _segment_cumsum(dtm / 6.0 * (np.roll(mq, 1, axis=-3) + 4.0 * mq_mid + mq), first, -3)
    # second integrals by the trapezoid (they feed the height only)
    int2_a = _segment_cumsum(0.5 * dtc * (np.roll(int_a, 1, axis=-2) + int_a), first, -2)
    int2_q = _segment_cumsum(0.5 * dtm * (np.roll(int_q, 1, axis=-3) + int_q), first, -3)
    return KinematicIntegrals(t_rel, segment, q_rel, int_q, int2_q, int_a, int2_a)


def flight_path(
    integrals: KinematicIntegrals,
    v0: np.ndarray,
    euler0: np.ndarray,
    h0: np.ndarray,
    bias_a: np.ndarray | None = None,
    g: float = G0,
) -> FlightPath:
    """States from the input integrals, initial conditions and accelerometer biases (cheap).

    Parameters
    ----------
    integrals : KinematicIntegrals
        From :func:`kinematic_integrals` with the measured specific force.
    v0 : ndarray, shape (..., L, 3)
        Body velocity at the first sample of each of the L segments [m/s].
    euler0 : ndarray, shape (..., L, 3)
        ``phi, theta, psi`` at the first sample of each segment [rad].
    h0 : ndarray, shape (..., L)
        Height at the first sample of each segment [m].
    bias_a : ndarray, shape (..., 3), optional
        Accelerometer bias [m/s^2], subtracted from the specific force the integrals were
        formed from (``a = a_measured - bias``).
    g : float
        Gravity [m/s^2].
    """
    seg, t_rel = integrals.segment, integrals.t_rel[:, None]
    int_a, int2_a = integrals.int_a, integrals.int2_a
    if bias_a is not None:
        b = np.asarray(bias_a, dtype=float)[..., None, :, None]
        int_a = int_a - (integrals.int_q @ b)[..., 0]
        int2_a = int2_a - (integrals.int2_q @ b)[..., 0]
    v0 = np.asarray(v0, dtype=float)
    q0 = euler_to_quat(*np.moveaxis(np.asarray(euler0, dtype=float), -1, 0))
    g_body0 = quat_rotate(_conj(q0), np.array([0.0, 0.0, g]))
    v_b0 = v0[..., seg, :] + int_a + g_body0[..., seg, :] * t_rel
    velocity = quat_rotate(_conj(integrals.q_rel), v_b0)
    quat = quat_multiply(q0[..., seg, :], integrals.q_rel)
    # V_ned = R0 (V_b0 + int Q a) + g t e_d, integrated for the height
    disp0 = v0[..., seg, :] * t_rel + int2_a
    disp = quat_rotate(q0[..., seg, :], disp0)
    height = np.asarray(h0, dtype=float)[..., seg] - disp[..., 2] - 0.5 * g * t_rel[:, 0] ** 2
    return FlightPath(
        velocity, quat, quat_to_euler(quat), height, integrals, v0, q0, g_body0, disp0
    )


def reconstruct(
    t: np.ndarray,
    a: np.ndarray,
    omega: np.ndarray,
    v0: np.ndarray,
    euler0: np.ndarray,
    h0: np.ndarray,
    starts=None,
    g: float = G0,
) -> FlightPath:
    """Integrate the kinematic equations in the exact discrete form (no per-sample loop).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Sample times [s]; with ``starts``, several segments concatenated.
    a : ndarray, shape (..., N, 3)
        Specific force at the c.g., body axes [m/s^2] (biases removed).
    omega : ndarray, shape (..., N, 3)
        Body rates [rad/s] (biases removed).
    v0 : ndarray, shape (..., L, 3)
        Body velocity at the first sample of each of the L segments [m/s].
    euler0 : ndarray, shape (..., L, 3)
        ``phi, theta, psi`` at the first sample of each segment [rad].
    h0 : ndarray, shape (..., L)
        Height at the first sample of each segment [m].
    starts : sequence of int, optional
        First sample index of each segment (default: one segment starting at 0).
    g : float
        Gravity [m/s^2].
    """
    return flight_path(kinematic_integrals(t, a, omega, starts), v0, euler0, h0, g=g)


def _skew(v: np.ndarray) -> np.ndarray:
    x, y, z = np.moveaxis(v, -1, 0)
    o = np.zeros_like(x)
    return np.stack(
        [np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], axis=-2
    )


def _euler_rate_matrix(phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``L`` with ``d(phi, theta, psi) = L eps`` for a small body-axis rotation ``eps``."""
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    o, one = np.zeros_like(phi), np.ones_like(phi)
    return np.stack(
        [np.stack([one, sf * tt, cf * tt], -1), np.stack([o, cf, -sf], -1),
         np.stack([o, sf / ct, cf / ct], -1)],
        axis=-2,
    )


def reconstruction_sensitivities(path: FlightPath) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic derivatives of the states with respect to initial conditions and accel biases.

    The parameters, in this order, are ``u0, v0, w0`` [m/s], ``phi0, theta0, psi0`` [rad],
    ``h0`` [m] of each sample's own segment and ``bias_ax, bias_ay, bias_az`` [m/s^2]
    (``a = a_measured - bias``). Only an unbatched path is accepted.

    Returns
    -------
    d_velocity : ndarray, shape (N, 3, 10)
        d(u, v, w) / d(parameters).
    d_attitude : ndarray, shape (N, 3, 10)
        Small body-axis rotation ``eps`` of the attitude at t per parameter
        (``R' = R (I + [eps x])``); ``d(phi, theta, psi) = L(phi, theta) eps``.
    d_height : ndarray, shape (N, 10)
        dh / d(parameters).
    """
    if path.velocity.ndim != 2:
        raise ValueError(
            f"path must be unbatched (velocity shape (N, 3)), got {path.velocity.shape}")
    ints = path.integrals
    seg = ints.segment
    n = len(seg)
    qt = quat_to_matrix(ints.q_rel).transpose(0, 2, 1)  # body(t0) -> body(t)
    r0 = quat_to_matrix(path.q0)[seg]
    e0 = quat_to_euler(path.q0)
    l0_inv = np.linalg.inv(_euler_rate_matrix(e0[:, 0], e0[:, 1]))[seg]
    t = ints.t_rel[:, None, None]
    dv = np.zeros((n, 3, 10))
    de = np.zeros((n, 3, 10))
    dh = np.zeros((n, 10))
    dv[:, :, 0:3] = qt
    dv[:, :, 3:6] = qt @ _skew(path.g_body0[seg]) @ l0_inv * t
    dv[:, :, 7:10] = -qt @ ints.int_q
    de[:, :, 3:6] = qt @ l0_inv
    r0_down = r0[:, 2, :]  # e_d^T R0
    dh[:, 0:3] = -r0_down * ints.t_rel[:, None]
    dh[:, 3:6] = np.einsum("ni,nij,njk->nk", r0_down, _skew(path.displacement0), l0_inv)
    dh[:, 6] = 1.0
    dh[:, 7:10] = np.einsum("ni,nij->nj", r0_down, ints.int2_q)
    return dv, de, dh

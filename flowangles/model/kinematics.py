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
:func:`reconstruction_sensitivities` (and, for any added specific-force signal such as a
scale-factor error, of :func:`specific_force_sensitivities`).
:func:`~flowangles.model.kinematic_equations.integrate_rk4` is the textbook fixed-step RK4 of the
equations above, the reference the fast form is tested against; it and the helpers of
:mod:`flowangles.model.kinematic_equations` and the rotations of :mod:`flowangles.model.rotations`
are importable from here too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.model.kinematic_equations import (
    cg_specific_force,
    flow_angles,
    input_midpoints,
    integrate_rk4,
    kinematic_rhs,
    smoothed_derivative,
)
from flowangles.model.rotations import (
    cross,
    euler_rate_matrix,
    euler_to_quat,
    prefix_product,
    quat_conjugate,
    quat_from_rotvec,
    quat_multiply,
    quat_rotate,
    quat_to_euler,
    quat_to_matrix,
    skew,
)
from flyby.physics.atmosphere import G0

__all__ = [
    "FlightPath",
    "KinematicIntegrals",
    "cg_specific_force",
    "euler_rate_matrix",
    "euler_to_quat",
    "flight_path",
    "flow_angles",
    "integrate_rk4",
    "kinematic_integrals",
    "kinematic_rhs",
    "quat_multiply",
    "quat_rotate",
    "quat_to_euler",
    "quat_to_matrix",
    "reconstruct",
    "reconstruction_sensitivities",
    "rotated_rate_integrals",
    "skew",
    "smoothed_derivative",
    "specific_force_sensitivities",
]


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
    rot_rel : ndarray, shape (..., N, 3, 3)
        ``Q`` as a rotation matrix (body at t to body at the segment start).
    """

    t_rel: np.ndarray
    segment: np.ndarray
    q_rel: np.ndarray
    int_q: np.ndarray
    int2_q: np.ndarray
    int_a: np.ndarray
    int2_a: np.ndarray
    rot_rel: np.ndarray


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
    w_mid = input_midpoints(omega, first, last)
    # rotation vectors over the full step and its first half (quadratic rate through the
    # step's ends and midpoint), with the coning term of the linear part
    rv_full = dtc / 6.0 * (w_prev + 4.0 * w_mid + omega) + dtc**2 / 12.0 * cross(w_prev, omega)
    rv_half = dtc / 24.0 * (5.0 * w_prev + 8.0 * w_mid - omega) + dtc**2 / 48.0 * cross(
        w_prev, w_mid)
    p = prefix_product(quat_from_rotvec(rv_full))
    q_rel = quat_multiply(quat_conjugate(p[..., starts, :][..., segment, :]), p)
    q_mid = quat_multiply(np.roll(q_rel, 1, axis=-2), quat_from_rotvec(rv_half))
    # Simpson's rule per step (RK4 of a pure quadrature) for int Q a ds and int Q ds
    fa = quat_rotate(q_rel, a)
    fa_mid = quat_rotate(q_mid, input_midpoints(a, first, last))
    int_a = _segment_cumsum(dtc / 6.0 * (np.roll(fa, 1, axis=-2) + 4.0 * fa_mid + fa), first, -2)
    mq = quat_to_matrix(q_rel)
    mq_mid = quat_to_matrix(q_mid)
    int_q = _segment_cumsum(dtm / 6.0 * (np.roll(mq, 1, axis=-3) + 4.0 * mq_mid + mq), first, -3)
    # second integrals by the trapezoid (they feed the height only)
    int2_a = _segment_cumsum(0.5 * dtc * (np.roll(int_a, 1, axis=-2) + int_a), first, -2)
    int2_q = _segment_cumsum(0.5 * dtm * (np.roll(int_q, 1, axis=-3) + int_q), first, -3)
    return KinematicIntegrals(t_rel, segment, q_rel, int_q, int2_q, int_a, int2_a, mq)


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
    if bias_a is not None and np.ndim(bias_a) == 1 and integrals.int_q.ndim == 3:
        # one bias, unbatched integrals: a matrix-vector product of all samples at once
        b = np.asarray(bias_a, dtype=float)
        n = seg.size
        int_a = int_a - (integrals.int_q.reshape(3 * n, 3) @ b).reshape(n, 3)
        int2_a = int2_a - (integrals.int2_q.reshape(3 * n, 3) @ b).reshape(n, 3)
    elif bias_a is not None:
        b = np.asarray(bias_a, dtype=float)[..., None, :, None]
        int_a = int_a - (integrals.int_q @ b)[..., 0]
        int2_a = int2_a - (integrals.int2_q @ b)[..., 0]
    v0 = np.asarray(v0, dtype=float)
    q0 = euler_to_quat(*np.moveaxis(np.asarray(euler0, dtype=float), -1, 0))
    g_body0 = quat_rotate(quat_conjugate(q0), np.array([0.0, 0.0, g]))
    v_b0 = v0[..., seg, :] + int_a + g_body0[..., seg, :] * t_rel
    velocity = quat_rotate(quat_conjugate(integrals.q_rel), v_b0)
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


def rotated_rate_integrals(integrals: KinematicIntegrals) -> np.ndarray:
    """``Q(t)^T int_0^t Q ds`` (N, 3, 3) [s]: minus the velocity's sensitivity to the
    accelerometer biases, a function of the input integrals alone (a caller that keeps the
    integrals may keep it too and hand it to :func:`reconstruction_sensitivities`)."""
    return np.matmul(integrals.rot_rel.transpose(0, 2, 1), integrals.int_q)


def reconstruction_sensitivities(path: FlightPath, rotated_int_q: np.ndarray | None = None
                                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Analytic derivatives of the states with respect to initial conditions and accel biases.

    The parameters, in this order, are ``u0, v0, w0`` [m/s], ``phi0, theta0, psi0`` [rad],
    ``h0`` [m] of each sample's own segment and ``bias_ax, bias_ay, bias_az`` [m/s^2]
    (``a = a_measured - bias``). Only an unbatched path is accepted. `rotated_int_q` is
    :func:`rotated_rate_integrals` of the path's integrals when the caller has it.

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
    qt = ints.rot_rel.transpose(0, 2, 1)  # body(t0) -> body(t)
    e0 = quat_to_euler(path.q0)
    l0_inv = np.linalg.inv(euler_rate_matrix(e0[:, 0], e0[:, 1]))  # per segment
    g_l = skew(path.g_body0) @ l0_inv
    t = ints.t_rel[:, None, None]
    dv = np.empty((n, 3, 10))
    de = np.zeros((n, 3, 10))
    dh = np.empty((n, 10))
    r0 = quat_to_matrix(path.q0)[:, 2, :]  # e_d^T R0 of each segment
    r0_down = r0[seg]
    dv[:, :, 0:3] = qt
    dv[:, :, 6] = 0.0
    dv[:, :, 7:10] = -(rotated_rate_integrals(ints) if rotated_int_q is None else rotated_int_q)
    dh[:, 0:3] = -r0_down * ints.t_rel[:, None]
    # e_d^T R0 [d x] = -(d x R0^T e_d)^T
    d_cross = cross(path.displacement0, r0_down)
    dh[:, 6] = 1.0
    # the products with a segment's constant matrices, one BLAS product per segment
    edges = np.flatnonzero(np.diff(seg)) + 1
    for a, b in zip(np.r_[0, edges], np.r_[edges, n], strict=True):
        s = seg[a]
        rot = ints.rot_rel[a:b]  # qt[i] @ c = sum_j rot[i, j, :, None] c[j, :]
        both = np.tensordot(rot, np.concatenate([g_l[s], l0_inv[s]], axis=1), axes=([1], [0]))
        dv[a:b, :, 3:6] = both[:, :, :3] * t[a:b]
        de[a:b, :, 3:6] = both[:, :, 3:]
        dh[a:b, 3:6] = -(d_cross[a:b] @ l0_inv[s])
        dh[a:b, 7:10] = np.tensordot(ints.int2_q[a:b], r0[s], axes=([1], [0]))
    return dv, de, dh


def specific_force_sensitivities(
    path: FlightPath, int_a: np.ndarray, int2_a: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Derivatives of velocity and height with respect to added specific-force signals.

    The states are linear in the specific force: adding ``c_k da_k(t)`` to it adds
    ``c_k Q^T int_0^t Q da_k`` to the velocity and ``-c_k e_d^T R0 int int Q da_k`` to the
    height; the attitude does not change. Only an unbatched path is accepted.

    Parameters
    ----------
    path : FlightPath
    int_a, int2_a : ndarray, shape (k, N, 3)
        ``int_0^t Q da_k ds`` [m/s per unit c_k] and its time integral [m] of the k signals
        ``da_k`` [m/s^2] (:func:`kinematic_integrals` of them, batched on the first axis).

    Returns
    -------
    d_velocity : ndarray, shape (N, 3, k)
        d(u, v, w) / d(c_k).
    d_height : ndarray, shape (N, k)
        dh / d(c_k).
    """
    if path.velocity.ndim != 2:
        raise ValueError(
            f"path must be unbatched (velocity shape (N, 3)), got {path.velocity.shape}")
    qt = path.integrals.rot_rel.transpose(0, 2, 1)
    r0_down = quat_to_matrix(path.q0)[:, 2, :][path.integrals.segment]
    return (np.einsum("nij,knj->nik", qt, int_a),
            -np.einsum("ni,kni->nk", r0_down, int2_a))

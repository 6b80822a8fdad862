"""Quaternions, rotation matrices and Euler angles (body -> NED), vectorized over leading axes.

Quaternions are ``[w, x, y, z]`` on the last axis, Hamilton convention; ``q`` rotates body
vectors into NED (``v_ned = q v_body q*``). Euler angles are yaw ``psi``, pitch ``theta``,
roll ``phi`` applied in that order [rad].
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "cross",
    "euler_rate_matrix",
    "euler_to_quat",
    "prefix_product",
    "quat_conjugate",
    "quat_from_rotvec",
    "quat_multiply",
    "quat_rotate",
    "quat_to_euler",
    "quat_to_matrix",
    "skew",
]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a x b`` of 3-vectors on the last axis (broadcasting): :func:`numpy.cross` without
    its axis handling, which costs more than the product on the reconstruction's hot path."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of quaternions ``[w, x, y, z]`` (last axis, broadcasting)."""
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ],
        axis=-1,
    )


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    """Conjugate (the inverse rotation, for unit quaternions)."""
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_from_rotvec(v: np.ndarray) -> np.ndarray:
    """Unit quaternion of rotation vectors ``v`` [rad] (last axis 3).

    Ours, not :meth:`scipy.spatial.transform.Rotation.from_rotvec`: within 10 % of its speed,
    and no import of ``scipy.spatial`` (0.31 s of CPU in a fresh process; ``flowangles
    calibrate`` imports no scipy otherwise, and a 32-maneuver calibration calls this 4 times,
    the integrals being cached). ``benchmarks/rotations_vs_scipy.py``, CPU ms per call, ours /
    scipy: 1.26 / 1.17 on 32 768 samples, 2.64 / 2.35 on 64 000; equal to 1e-19.
    """
    v = np.asarray(v, dtype=float)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    angle = np.sqrt(x * x + y * y + z * z)
    half = 0.5 * angle
    # sin(x/2)/x by its series below 1e-4 rad (error < 1e-17)
    big = angle > 1e-4
    k = np.where(big, np.sin(half) / np.where(big, angle, 1.0), 0.5 - angle**2 / 48.0)
    out = np.empty(v.shape[:-1] + (4,))
    out[..., 0] = np.cos(half)
    np.multiply(k[..., None], v, out=out[..., 1:])
    return out


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (last axis 3) by unit quaternions ``q``: ``q v q*``."""
    qv = q[..., 1:]
    t = 2.0 * cross(qv, v)
    return v + q[..., :1] * t + cross(qv, t)


_MATRIX_ROWS = 16384
"""Quaternions converted to matrices at a time: the nine products and the (n, 3, 3) result
stay in the cache (64 000 at once take 4x as long as twice 32 000)."""


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (last two axes 3 x 3) of unit quaternions ``[w, x, y, z]``.

    Ours, not :meth:`scipy.spatial.transform.Rotation.as_matrix`: 10-25 % slower per call,
    but no import of ``scipy.spatial`` (0.31 s of CPU in a fresh process; a 32-maneuver
    calibration calls this 4 times on its runs of 32 016 samples, so scipy would save under
    1 ms), and non-finite quaternions (a diverging trial step) give NaN where scipy raises.
    ``benchmarks/rotations_vs_scipy.py``, CPU ms per call, ours / scipy: 0.95 / 0.78 on
    32 768 samples, 2.02 / 1.54 on 64 000 (9.6 / 1.5 with the nested stacks before); equal to
    1e-15.
    """
    q = np.asarray(q, dtype=float)
    out = np.empty(q.shape[:-1] + (3, 3))
    flat_q, flat_out = q.reshape(-1, 4), out.reshape(-1, 3, 3)
    for i in range(0, flat_q.shape[0], _MATRIX_ROWS):
        _fill_matrices(flat_q[i : i + _MATRIX_ROWS], flat_out[i : i + _MATRIX_ROWS])
    return out


def _fill_matrices(q: np.ndarray, out: np.ndarray) -> None:
    """`out` (n, 3, 3) the rotation matrices of the quaternions `q` (n, 4)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    out[:, 0, 0], out[:, 0, 1], out[:, 0, 2] = 1 - 2 * (yy + zz), 2 * (xy - wz), 2 * (xz + wy)
    out[:, 1, 0], out[:, 1, 1], out[:, 1, 2] = 2 * (xy + wz), 1 - 2 * (xx + zz), 2 * (yz - wx)
    out[:, 2, 0], out[:, 2, 1], out[:, 2, 2] = 2 * (xz - wy), 2 * (yz + wx), 1 - 2 * (xx + yy)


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


def prefix_product(d: np.ndarray) -> np.ndarray:
    """Inclusive ordered product ``d[0] * d[1] * ... * d[k]`` along axis -2 (log2(N) passes).

    The passes run on the four components as contiguous arrays (the Hamilton product of
    :func:`quat_multiply`, term by term in the same order: the same result, without the
    strided quaternion axis).
    """
    p = np.moveaxis(d, -1, 0).copy()  # (4, ..., N)
    shift = 1
    n = d.shape[-2]
    while shift < n:
        aw, ax, ay, az = p[..., :-shift]
        bw, bx, by, bz = p[..., shift:]
        prod = (aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw)
        for k in range(4):
            p[k, ..., shift:] = prod[k]
        shift *= 2
    p = np.moveaxis(p, 0, -1)
    return p / np.linalg.norm(p, axis=-1, keepdims=True)


def skew(v: np.ndarray) -> np.ndarray:
    """Cross-product matrices ``[v x]`` (last two axes 3 x 3) of vectors ``v`` (last axis 3)."""
    x, y, z = np.moveaxis(v, -1, 0)
    o = np.zeros_like(x)
    return np.stack(
        [np.stack([o, -z, y], -1), np.stack([z, o, -x], -1), np.stack([-y, x, o], -1)], axis=-2
    )


def euler_rate_matrix(phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """``L`` with ``d(phi, theta, psi) = L eps`` for a small body-axis rotation ``eps`` [rad]."""
    sf, cf, tt, ct = np.sin(phi), np.cos(phi), np.tan(theta), np.cos(theta)
    out = np.zeros(np.broadcast_shapes(np.shape(sf), np.shape(tt)) + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 0, 1], out[..., 0, 2] = sf * tt, cf * tt
    out[..., 1, 1], out[..., 1, 2] = cf, -sf
    out[..., 2, 1], out[..., 2, 2] = sf / ct, cf / ct
    return out

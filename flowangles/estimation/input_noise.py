"""Covariance of the estimates due to white noise on the measured inputs (accelerometers, gyros).

The flight-path reconstruction integrates the measured specific force and rates: their noise
becomes random-walk errors of velocity and attitude, whose slow part the fitted initial
conditions and biases cannot tell from a ramp. Residual-based corrections (Morelli & Klein)
see only what is left after the fit, so for parameters with ramp-like sensitivities (the
accelerometer biases, the sideslip bias) they understate the error severalfold. Here the
input noise is propagated through the linearised model instead:

    ``dtheta = M^-1 S^T W G n``,  ``Cov_u = M^-1 [sum_s A(s) Sigma_n A(s)^T] M^-1``,
    ``A(s) = sum_{t >= s} S(t)^T W(t) G(t, s)``

with ``n`` the noise of sample s (3 accelerometer, 3 gyro components, variances
``Sigma_n``). The pulse response ``G(t, s)`` needs no new integration: a noise pulse at s acts
on every later output as a perturbation of the maneuver's initial conditions would --

* accelerometer ``n_a``: ``dv0 = Q(s) n_a dt``;
* gyro ``n_g``: ``deps0 = Q(s) n_g dt`` (a body rotation at the start) and
  ``dv0 = [u_s x] Q(s) n_g dt`` with ``u_s = Q(s) V_b(s) - s g_b0`` (NED velocity is continuous
  through the pulse);

(``Q(s)`` the attitude at s relative to the segment start, ``g_b0`` gravity in the start's
body axes), except for the height, which the equivalent initial condition would have moved
before s as well: a constant offset corrects it. So ``A(s)`` is a reverse cumulative sum of
``S^T W [dy/dv0, dy/deps0]`` times a 6 x 6 map per sample -- linear in the samples.

The noise levels come from the inputs themselves (:func:`input_noise_levels`): the mean
periodogram of each input between 60 % and 100 % of the Nyquist frequency, where the rigid-body
motion has no power. Structural vibration there raises the estimate: the correction errs on
the safe side.
"""

from __future__ import annotations

import numpy as np

from flowangles.estimation.block_normal import BlockJacobian, segment_jacobian
from flowangles.estimation.residual_colour import white_noise_levels
from flowangles.model.rotations import euler_rate_matrix

__all__ = ["input_noise_levels", "input_noise_middle", "noise_to_initial_conditions"]


def input_noise_levels(model) -> dict[str, float]:
    """Noise standard deviations of the inputs ``ax, ay, az`` [m/s^2], ``p, q, r`` [rad/s]
    of a model, from their power between 60 % and 100 % of the Nyquist frequency."""
    x = np.concatenate([model.a_imu, model.omega_m], axis=1)
    sig = white_noise_levels(x, model.segments)
    return dict(zip(("ax", "ay", "az", "p", "q", "r"), map(float, sig), strict=True))


def _revcumsum(x: np.ndarray) -> np.ndarray:
    return np.cumsum(x[::-1], axis=0)[::-1]


def noise_to_initial_conditions(path, seg: int, a: int, b: int
                                ) -> tuple[np.ndarray, np.ndarray]:
    """The initial-condition perturbation equivalent to input noise at each sample.

    Parameters
    ----------
    path : flowangles.model.kinematics.FlightPath
        The reconstructed flight (unbatched).
    seg : int
        Segment index; rows ``a:b`` are its samples.

    Returns
    -------
    tmap : ndarray (n, 6, 6)
        Per sample s, ``[dv0, deps0] = tmap[s] @ [n_a, n_g] dt``: a pulse of accelerometer
        noise ``n_a`` [m/s^2] and gyro noise ``n_g`` [rad/s] (body axes) at s changes every
        output at t > s as this change of the segment's initial body velocity ``dv0`` [m/s]
        and initial attitude (body rotation ``deps0`` [rad]) would.
    h_row : ndarray (n, 6)
        The height differs by a constant: ``dh(t) = dh_ic(t) + h_row[s] @ [n_a, n_g] dt``
        [m] for t > s.
    """
    ints = path.integrals
    t = ints.t_rel[a:b]
    qs = ints.rot_rel[a:b]  # Q(s): body(s) -> body(t0)
    g0 = path.g_body0[seg]
    qv = np.einsum("nij,nj->ni", qs, path.velocity[a:b])  # NED velocity in body(t0) axes
    u = qv - t[:, None] * g0
    tmap = np.zeros((b - a, 6, 6))
    tmap[:, 0:3, 0:3] = qs
    tmap[:, 0:3, 3:6] = np.cross(u[:, :, None], qs, axis=1)  # [u x] Q, column by column
    tmap[:, 3:6, 3:6] = qs
    d0 = g0 / np.linalg.norm(g0)  # down in body(t0) axes
    y0 = path.displacement0[a:b] - t[:, None] * qv + (t**2)[:, None] * g0
    h_row = np.concatenate([t[:, None] * (d0 @ qs),
                            np.einsum("nji,nj->ni", qs, np.cross(y0, d0))], axis=1)
    return tmap, h_row


def input_noise_middle(model, theta: np.ndarray, jac: BlockJacobian, w: np.ndarray,
                       free: np.ndarray, sigma: np.ndarray) -> np.ndarray:
    """``sum_s A(s) Sigma_n A(s)^T`` over all segments, (p, p) (see the module docstring).

    Parameters
    ----------
    model : flowangles.model.fpr_model.FprModel
        The model (its flight path at `theta` formed run by run, :meth:`FprModel.run_paths`).
    theta : ndarray (p,)
    jac : BlockJacobian
        Sensitivities at `theta`; the first 7 local columns of each segment are its initial
        conditions ``u0, v0, w0, phi0, theta0, psi0, h0``.
    w : ndarray (N, m)
        Weights ``1/R_jj`` on valid samples, 0 elsewhere.
    free : ndarray of bool (p,)
    sigma : ndarray (6,)
        Noise standard deviations of ``ax, ay, az`` [m/s^2] and ``p, q, r`` [rad/s].
    """
    p = theta.size
    ns = jac.shared.shape[2]
    mid = np.zeros((p, p))
    var = np.asarray(sigma, dtype=float) ** 2
    j_h = model.outputs.index("h") if "h" in model.outputs else None
    offsets = np.cumsum([ns] + [blk.shape[2] for blk in jac.local])
    # run by run of the model's maneuvers: each run's flight path from its cached integrals
    for s0, row0, path, _, loc in model.run_paths(theta):
        for k in range(len(loc)):
            seg = s0 + k
            a, b = jac.segments[seg]
            cols = np.concatenate([np.arange(ns),
                                   offsets[seg] + np.arange(jac.local[seg].shape[2])])
            sel = free[cols]
            if not sel.any():
                continue
            s_full = segment_jacobian(jac, seg)
            sw = (s_full if sel.all() else s_full[:, :, sel]) * w[a:b][:, :, None]  # (n, m, q)
            j_ic = _initial_condition_jacobian(jac.local[seg], loc[k][3:6])
            tmap, h_row = noise_to_initial_conditions(path, k, a - row0, b - row0)
            g = float(np.median(np.diff(model.t[a:b]))) * np.sqrt(var)  # dt and noise std
            idx = cols[sel]
            mid[np.ix_(idx, idx)] += _segment_middle(sw, j_ic, tmap * g,
                                                     None if j_h is None else h_row * g, j_h)
    return mid


def _initial_condition_jacobian(loc_j: np.ndarray, euler0: np.ndarray) -> np.ndarray:
    """Sensitivities (n, m, 6) to the segment's initial body velocity ``dv0`` and initial
    body rotation ``deps0``, from its local columns (`loc_j`: ``u0, v0, w0, phi0, theta0,
    psi0, ...``) and the Euler rates of a body rotation at the initial attitude `euler0`."""
    l0 = euler_rate_matrix(np.array(euler0[0]), np.array(euler0[1]))
    return np.concatenate([loc_j[:, :, 0:3], loc_j[:, :, 3:6] @ l0], axis=2)


def _segment_middle(sw: np.ndarray, j_ic: np.ndarray, tmap: np.ndarray, h_row, j_h) -> np.ndarray:
    """One segment's ``sum_s A(s) Sigma_n A(s)^T`` (q, q).

    `sw` are the weighted sensitivities ``W S`` of the free columns (n, m, q), `j_ic` those to
    the initial conditions (n, m, 6); `tmap` (n, 6, 6) and `h_row` (n, 6) (None without a
    height output `j_h`) the pulse responses of :func:`noise_to_initial_conditions` times dt
    and the noise std.
    """
    # A(s)^T, (n, 6, q): its rows per sample contiguous, so that sum_s A Sigma A^T is one
    # product of the (n * 6, q) matrix with itself
    rb = _revcumsum(np.matmul(j_ic.transpose(0, 2, 1), sw))  # (n, 6, q)
    amat = np.matmul(tmap.transpose(0, 2, 1), rb)  # (n, 6, q)
    if h_row is not None:
        amat += h_row[:, :, None] * _revcumsum(sw[:, j_h, :])[:, None, :]
    flat = amat.reshape(-1, amat.shape[2])
    return flat.T @ flat

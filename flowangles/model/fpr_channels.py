"""The channels of the flight-path reconstruction model before delays and sensor errors: the
flow angles at the probe (Eq. 3: from the velocity ``V + omega x r``) and at the vanes, the
airspeed at the c.g., the Euler angles, the height and the GPS antenna's velocity
(``R (V + omega x r_gps)``), with their sensitivities to the initial conditions and the
accelerometer biases (and scale factors) of
:func:`~flowangles.model.kinematics.reconstruction_sensitivities`.
"""

from __future__ import annotations

import numpy as np

from flowangles.model.kinematics import (
    euler_rate_matrix,
    flow_angles,
    quat_to_matrix,
    reconstruction_sensitivities,
    rotated_rate_integrals,
    skew,
    specific_force_sensitivities,
)
from flowangles.model.rotations import cross

__all__ = ["model_channels"]


def model_channels(model, path, omega, need, jacobian: bool, scaled_theta=None):
    """Undelayed model channels of `need` and their state sensitivities (N, 10) each; (N, 13)
    with the accelerometer scale factors at `scaled_theta` (after a per-axis ``_states`` of
    the model); the Euler angles' (N, 3), on the initial attitude alone (the others
    are zero).

    Parameters
    ----------
    model : FprModel
        The model (its installation, conventions, segments and cached input integrals).
    path : FlightPath
        The reconstructed flight (:func:`~flowangles.model.kinematics.flight_path`).
    omega : ndarray (N, 3)
        Body rates [rad/s].
    need : set of str
        Channels: ``alpha``, ``beta`` (at the probe), ``vane_alpha``, ``vane_beta``, ``vtas``,
        ``phi``, ``theta``, ``psi``, ``h``, ``gps_vn``, ``gps_ve``, ``gps_vd``.
    jacobian : bool
        Also the sensitivities.
    scaled_theta : ndarray, optional
        The parameters, when the accelerometer scale factors are shared parameters.

    Returns
    -------
    base, dbase : dict of str to ndarray
        The channels [rad, m/s, m] (N,) and their sensitivities.
    """
    base, dbase = {}, {}
    if jacobian:
        kept = model._cache[3]  # with the cached integrals (the path's)
        if kept[0] is None:
            kept[0] = rotated_rate_integrals(path.integrals)
        dv, de, dh = reconstruction_sensitivities(path, kept[0])  # to bias / (1 + scale)
        if scaled_theta is not None:
            b_a, _, s_a, _ = model._input_errors(scaled_theta)
            rv, rh = specific_force_sensitivities(path, *model._cache[2])  # e_i a_measured_i
            k = 1.0 / (1.0 + s_a)
            # d/ds_i: the response to -e_i (a_measured_i - bias_i) / (1 + s_i)^2
            dv = np.concatenate([dv[:, :, :7], dv[:, :, 7:] * k,
                                 -(rv + b_a * dv[:, :, 7:]) * k**2], axis=2)
            de = np.concatenate([de, np.zeros(de.shape[:2] + (3,))], axis=2)
            dh = np.concatenate([dh[:, :7], dh[:, 7:] * k, -(rh + b_a * dh[:, 7:]) * k**2],
                                axis=1)
    for pre, r in (("", model.r_nb), ("vane_", model.r_vane)):
        if not need & {f"{pre}alpha", f"{pre}beta"}:
            continue
        alpha, beta, _, jf = flow_angles(path.velocity + cross(omega, r),
                                         model.conventions.sideslip)
        base[f"{pre}alpha"], base[f"{pre}beta"] = alpha, beta
        if jacobian:
            dflow = np.matmul(jf[:, :2], dv)
            dbase[f"{pre}alpha"], dbase[f"{pre}beta"] = dflow[:, 0], dflow[:, 1]
    if "vtas" in need:
        speed = np.linalg.norm(path.velocity, axis=1)
        base["vtas"] = speed
        if jacobian:
            dbase["vtas"] = np.einsum("ni,nij->nj", path.velocity / speed[:, None], dv)
    if need & {"phi", "theta", "psi"}:
        psi = np.concatenate([np.unwrap(path.euler[a:b, 2]) for a, b in model.segments])
        base.update(phi=path.euler[:, 0], theta=path.euler[:, 1], psi=psi)
        if jacobian:  # de is zero but for the initial attitude (columns 3-5): those alone
            deul = np.matmul(euler_rate_matrix(path.euler[:, 0], path.euler[:, 1]),
                             de[:, :, 3:6])
            dbase.update(phi=deul[:, 0], theta=deul[:, 1], psi=deul[:, 2])
    if "h" in need:
        base["h"] = path.height
        if jacobian:
            dbase["h"] = dh
    if need & {"gps_vn", "gps_ve", "gps_vd"}:
        rmat = quat_to_matrix(path.quaternion)
        vg_body = path.velocity + cross(omega, model.r_gps)
        v_gps = np.einsum("nij,nj->ni", rmat, vg_body)
        if jacobian:
            dgps = rmat @ dv - rmat @ skew(vg_body) @ de
        for i, x in enumerate("ned"):
            base[f"gps_v{x}"] = v_gps[:, i]
            if jacobian:
                dbase[f"gps_v{x}"] = dgps[:, i]
    return base, dbase

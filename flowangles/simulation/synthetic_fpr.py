"""Synthetic maneuvers with known truth from the kinematic equations alone (a test fixture).

Unlike :mod:`flowangles.simulation.simulator` (a flight simulator with aerodynamics, autopilot
and the
full sensor suite), :func:`synthetic_campaign` draws smooth random flow angles, bank, climb and
heading and derives the body rates and specific forces from them exactly (complex-step
derivatives), so the flight-path reconstruction of :mod:`flowangles.model.kinematics` must recover
them to its integration accuracy. It is quick (a 30 s maneuver in milliseconds) and every
sensor error is a named parameter of the calibration.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from flowangles.model.kinematic_equations import cg_specific_force, flow_angles, kinematic_rhs
from flowangles.model.probe import DEG
from flowangles.model.rotations import euler_to_quat, quat_conjugate, quat_rotate

__all__ = ["DEFAULT_TRUTH", "FlightConditions", "ProbeInstallation", "synthetic_campaign"]

DEFAULT_TRUTH = {"K_alpha": 0.0819, "K_beta": 0.0819, "bias_pda": 131.0, "bias_pdb": 200.0,
                 "tau_alpha": 0.13, "tau_beta": 0.13, "tau_q": 0.05, "bias_ax": 0.05,
                 "bias_ay": -0.03, "bias_az": 0.08, "bias_p": 0.0, "bias_q": 0.0,
                 "bias_r": 0.0, "f_alpha": 1.0, "f_beta": 1.0, "bias_alpha": 0.0,
                 "bias_beta": 0.0}
"""The paper's findings as the default truth (K [1/deg], biases [Pa], delays [s], IMU biases)."""

_NOISE = {"pda": 5.0, "pdb": 5.0, "pdyn": 5.0, "vtas": 0.2, "phi": 1e-3, "theta": 1e-3,
          "psi": 1e-3, "h": 0.5, "ax": 0.0, "ay": 0.0, "az": 0.0, "p": 0.0, "q": 0.0,
          "r": 0.0, "gps_vn": 0.05, "gps_ve": 0.05, "gps_vd": 0.05, "alpha": 5e-4,
          "beta": 5e-4, "mach": 0.0}


class _SinSum:
    """Smooth random signal ``c + sum a_k sin(w_k t + p_k)`` with analytic derivatives."""

    def __init__(self, rng, c, amp, f_lo, f_hi, n=4):
        self.c = c
        self.a = amp * rng.uniform(0.3, 1.0, n) / np.sqrt(n)
        self.w = 2 * np.pi * rng.uniform(f_lo, f_hi, n)
        self.p = rng.uniform(0, 2 * np.pi, n)

    def __call__(self, t, d=0):
        arg = np.multiply.outer(t, self.w) + self.p
        trig = (np.sin, np.cos, lambda x: -np.sin(x))[d](arg)
        return (self.c if d == 0 else 0.0) + trig @ (self.a * self.w**d)


@dataclass(frozen=True)
class ProbeInstallation:
    """Where the sensors of the synthetic maneuvers sit, and which flow sensor is recorded.

    Attributes
    ----------
    probe_position_m : array_like (3,)
        Probe (or vanes) relative to the c.g. [m]; the IMU sits at the c.g.
    gps_antenna_m : array_like (3,), optional
        With it, GPS velocities ``gps_vn, gps_ve, gps_vd`` are recorded.
    vanes : bool
        Record vane angles ``alpha = f_alpha * alpha_nb(t - tau_alpha) + bias_alpha`` (and
        beta alike) instead of ``pda``, ``pdb``.
    """

    probe_position_m: tuple = (8.6, 0.0, 0.5)
    gps_antenna_m: tuple | None = None
    vanes: bool = False


@dataclass(frozen=True)
class FlightConditions:
    """The air the synthetic maneuvers are flown in, and their speeds.

    Attributes
    ----------
    speed_range : (float, float)
        Range of the mean true airspeed of a maneuver [m/s].
    wind_ned : array_like (3,)
        Constant wind [m/s] (enters the GPS velocities only).
    rho : float
        Air density [kg/m^3].
    speed_of_sound : float
        [m/s], for the recorded ``mach`` channel.
    """

    speed_range: tuple = (110.0, 150.0)
    wind_ned: tuple = (0.0, 0.0, 0.0)
    rho: float = 0.9
    speed_of_sound: float = 320.0


def _cstep(f, s, h=1e-20):
    """Derivative of an analytic function by the complex step."""
    return np.imag(f(s + 1j * h)) / h


def synthetic_campaign(rng: np.random.Generator, n_maneuvers: int = 2, duration_s: float = 30.0,
                       dt: float = 0.02, truth: Mapping | None = None,
                       noise: Mapping | None = None, *,
                       installation: ProbeInstallation = ProbeInstallation(),
                       conditions: FlightConditions = FlightConditions()):
    """Maneuvers with known truth from the kinematic equations (a test fixture, no aerodynamics).

    Smooth random flow angles (about 3 deg), bank and heading are drawn; rates and specific
    forces follow from them exactly; then the recorded channels get the truth's sensor errors
    (``truth``: any of the contract parameters, and the input scale factors ``scale_ax`` ...
    ``scale_r`` [-], ``ax = (1 + scale_ax) ax_true + bias_ax``) and white noise (``noise``: standard
    deviations per channel, inputs included, in SI units).

    Parameters
    ----------
    rng : numpy.random.Generator
    n_maneuvers : int
    duration_s, dt : float
        Length and sample interval of each maneuver [s].
    truth : mapping, optional
        Overrides of :data:`DEFAULT_TRUTH`. ``K_alpha`` may be a callable of the Mach number
        (a K law [1/deg]).
    noise : mapping, optional
        Standard deviations per channel [SI].
    installation : ProbeInstallation
        The probe (or vanes) and GPS antenna positions.
    conditions : FlightConditions
        Speeds, wind, density and speed of sound.

    Returns
    -------
    maneuvers : dict of str to dict of ndarray
        Channels ``t, ax..az, p..r, pda, pdb (or alpha, beta), pdyn, vtas, mach, phi, theta,
        psi, h`` (and ``gps_v*`` when the installation has a GPS antenna).
    truth : dict
        The parameters used.
    """
    tr = {**DEFAULT_TRUTH, **dict(truth or {})}
    sd = {**_NOISE, **dict(noise or {})}
    r_nb = np.asarray(installation.probe_position_m, float)
    gps_antenna_m, vanes = installation.gps_antenna_m, installation.vanes
    speed_range, wind_ned = conditions.speed_range, conditions.wind_ned
    rho, speed_of_sound = conditions.rho, conditions.speed_of_sound
    out = {}
    for k in range(n_maneuvers):
        t = np.arange(0.0, duration_s + dt / 2, dt)
        sig = {"V": _SinSum(rng, rng.uniform(*speed_range), 3.0, 0.02, 0.1),
               "alpha": _SinSum(rng, rng.uniform(0.02, 0.08), 3 * DEG, 0.1, 0.5),
               "beta": _SinSum(rng, 0.0, 3 * DEG, 0.1, 0.5),
               "phi": _SinSum(rng, 0.0, 10 * DEG, 0.03, 0.2),
               "gamma": _SinSum(rng, 0.0, 2 * DEG, 0.02, 0.1),
               "psi": _SinSum(rng, rng.uniform(-np.pi, np.pi), 10 * DEG, 0.01, 0.05)}

        def state(s, d=0, sig=sig):
            v, al, be = sig["V"](s), sig["alpha"](s), sig["beta"](s)
            uvw = np.stack([v * np.cos(al) * np.cos(be), v * np.sin(be),
                            v * np.sin(al) * np.cos(be)], -1)
            eul = [sig["phi"](s, d), sig["alpha"](s, d) + sig["gamma"](s, d), sig["psi"](s, d)]
            return uvw, np.stack(eul, -1)

        def omega(s, state=state):
            (_, e), (_, ed) = state(s), state(s, 1)
            sf, cf, st, ct = np.sin(e[..., 0]), np.cos(e[..., 0]), np.sin(e[..., 1]), \
                np.cos(e[..., 1])
            return np.stack([ed[..., 0] - ed[..., 2] * st,
                             ed[..., 1] * cf + ed[..., 2] * sf * ct,
                             -ed[..., 1] * sf + ed[..., 2] * cf * ct], -1)

        def airflow(s, state=state, omega=omega):
            vb = state(s)[0] + np.cross(omega(s), r_nb)
            al, be, spd, _ = flow_angles(vb)
            return al, be, 0.5 * rho * spd**2, spd

        uvw, eul = state(t)
        om = omega(t)
        uvw_dot = _cstep(lambda s: state(s)[0], t)
        g_body = quat_rotate(quat_conjugate(euler_to_quat(*eul.T)), np.array([0.0, 0.0, 9.80665]))
        a_cg = uvw_dot + np.cross(om, uvw) - g_body
        a_imu = cg_specific_force(a_cg, om, -_cstep(omega, t), np.zeros(3))  # IMU at the c.g.
        # height: fine-grid Simpson of h'
        tf = np.linspace(t[0], t[-1], 4 * (t.size - 1) + 1)
        uf, ef = state(tf)
        hd = kinematic_rhs(np.concatenate([uf, ef, np.zeros((tf.size, 1))], 1),
                           np.zeros((tf.size, 3)), np.zeros((tf.size, 3)))[:, 6]
        hf = np.concatenate([[0.0], np.cumsum((hd[:-2:2] + 4 * hd[1:-1:2] + hd[2::2]) / 6
                                              * (tf[2] - tf[0]))])
        h = rng.uniform(2000, 5000) + hf[::2]
        ch = {"t": t + 100.0 * k}
        n = t.size
        for i, c in enumerate(("ax", "ay", "az")):
            ch[c] = ((1 + tr.get(f"scale_{c}", 0.0)) * a_imu[:, i] + tr[f"bias_{c}"]
                     + sd[c] * rng.standard_normal(n))
        for i, c in enumerate(("p", "q", "r")):
            ch[c] = ((1 + tr.get(f"scale_{c}", 0.0)) * om[:, i] + tr[f"bias_{c}"]
                     + sd[c] * rng.standard_normal(n))
        al, be, qd, spd = airflow(t)
        ch["mach"] = spd / speed_of_sound
        if vanes:
            ch["alpha"] = tr["f_alpha"] * airflow(t - tr["tau_alpha"])[0] + tr["bias_alpha"]
            ch["beta"] = tr["f_beta"] * airflow(t - tr["tau_beta"])[1] + tr["bias_beta"]
        else:
            q_q, spd_q = airflow(t - tr["tau_q"])[2:]
            ka, kb = (tr[n](spd_q / speed_of_sound) if callable(tr[n]) else tr[n]
                      for n in ("K_alpha", "K_beta"))
            ch["pda"] = ka * q_q * airflow(t - tr["tau_alpha"])[0] / DEG + tr["bias_pda"]
            ch["pdb"] = kb * q_q * airflow(t - tr["tau_beta"])[1] / DEG + tr["bias_pdb"]
        ch["pdyn"], ch["vtas"] = qd, np.sqrt(2 * qd / rho)
        ch["phi"], ch["theta"] = eul[:, 0], eul[:, 1]
        ch["psi"] = np.angle(np.exp(1j * eul[:, 2]))
        ch["h"] = h
        if gps_antenna_m is not None:
            vg = quat_rotate(euler_to_quat(*eul.T), uvw + np.cross(om, gps_antenna_m))
            for i, x in enumerate("ned"):
                ch[f"gps_v{x}"] = vg[:, i] + wind_ned[i]
        for c in ("pda", "pdb", "alpha", "beta", "pdyn", "vtas", "mach", "phi", "theta", "psi",
                  "h", "gps_vn", "gps_ve", "gps_vd"):
            if c in ch and sd[c]:
                ch[c] = ch[c] + sd[c] * rng.standard_normal(n)
        out[f"m{k}"] = ch
    return out, tr

"""Synthetic wind box with known truth, for the tests and the benchmark of the wind-box filter.

A kinematically consistent trajectory (not 6-DOF dynamics): a box of 90-deg right turns at
about 3 deg/s in coordinated bank, legs that alternate an acceleration, a steady sideslip to the
right, a deceleration and a steady sideslip to the left. The air-relative velocity follows from
the programmed airspeed, flow angles and attitude (level flight), the ground velocity adds the
wind (plus optional Gauss-Markov gusts, which then show in the flow angles), and the position
is its integral on a grid four times finer than the data. The probe and the air data computer
see the flow at the probe tip (rotation through the lever arm); the recordings follow Eq. 11-12
inverted with the true coefficients, ``vtas`` comes from the uncorrected ``pdyn`` like an air
data computer's, ``pda``/``pdb`` may lag, GPS (antenna, lever arm) is white-noise corrupted.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from flowangles.windbox.airdata_navigation import dcm_body_to_ned
from flyby.physics.airdata import impact_pressure_from_mach, mach_from_impact_pressure
from flyby.physics.atmosphere import G0, isa_pressure, isa_temperature, speed_of_sound

__all__ = ["GEOMETRY", "TRUTH", "NOISE", "synthetic_windbox"]

DEG = np.pi / 180.0
GEOMETRY = {"gps_antenna_m": (1.5, 0.0, -2.0), "probe_position_m": (8.6, 0.0, 0.5)}
TRUTH = {"C_A0": 0.4, "C_A1": 1.0 / 0.0819, "C_B0": -0.3, "C_B1": 12.5, "C_p0": 40.0,
         "C_p1": 0.015, "bias_pda": 0.0, "bias_pdb": 0.0,
         "wind_n": -6.0, "wind_e": 8.0, "wind_d": 0.0,
         "bias_phi": 0.02 * DEG, "bias_theta": -0.02 * DEG, "bias_psi": 0.05 * DEG,
         "antenna_x": 0.05, "antenna_y": -0.03, "antenna_z": 0.02}
NOISE = {"pda": 3.0, "pdb": 3.0, "pdyn": 2.0, "vtas": 0.1, "attitude": 5e-4, "rates": 1e-4,
         "pst": 2.0, "gps": 0.5, "gps_vel": 0.05}


def _ramp(t, t0, t1, r):
    """Smooth window: 0 before t0, raised-cosine rise over r, 1, fall over r ending at t1."""
    up = np.clip((t - t0) / r, 0.0, 1.0)
    down = np.clip((t1 - t) / r, 0.0, 1.0)
    return (0.5 - 0.5 * np.cos(np.pi * up)) * (0.5 - 0.5 * np.cos(np.pi * down))


def _step(t, t0, t1):
    u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(np.pi * u)


def _gauss_markov(rng, n, dt, tau, std, start=None):
    """(n, 3) first-order Gauss-Markov samples; ``start=0.0`` begins at zero, else stationary."""
    std = np.asarray(std, dtype=float)
    out = np.zeros((n, 3))
    if not np.any(std > 0):
        return out
    a = np.exp(-dt / tau)
    e = rng.standard_normal((n, 3)) * std * np.sqrt(1.0 - a * a)
    e[0] = 0.0 if start is not None else rng.standard_normal(3) * std
    return lfilter([1.0], [1.0, -a], e, axis=0)  # x[k] = a x[k-1] + e[k]


def synthetic_windbox(duration: float = 240.0, rate_hz: float = 10.0, gps_rate_hz: float = 5.0,
                      altitude_m: float = 2438.4, seed: int = 0, *, truth: dict | None = None,
                      noise: dict | None = None, vtas_range=(95.0, 145.0), beta_deg: float = 5.0,
                      tau_alpha: float = 0.0, tau_beta: float = 0.0, gust_std: float = 0.0,
                      gps_velocity: bool = False, psi0: float = 0.3, n_legs: int | None = None,
                      turn_deg: float = 90.0, wind_drift_std=(0.0, 0.0, 0.0),
                      bias_drift_std=(0.0, 0.0, 0.0), drift_tau: float = 3600.0):
    """Channels of one wind box (contract names, SI units), its truth and its geometry.

    ``wind_drift_std`` [m/s] and ``bias_drift_std`` [rad] (per axis) make the wind and the
    attitude biases Gauss-Markov processes of correlation time ``drift_tau`` [s] that start at
    their ``truth`` values; ``gust_std`` [m/s] adds 2-s Gauss-Markov gusts.

    Returns
    -------
    channels : dict of ndarray
    truth : dict
        The true coefficients, wind, attitude biases and antenna offset errors (names of
        ``STATE_NAMES``, the initial values where they drift), plus on the data grid
        ``alpha``/``beta`` at the probe [rad], ``wind_t`` (m, 3) and ``bias_t`` (m, 3).
    geometry : dict
        ``gps_antenna_m`` and ``probe_position_m`` as declared (without the offset errors).
    """
    tr = dict(TRUTH, **(truth or {}))
    nz = dict(NOISE, **(noise or {}))
    rng = np.random.default_rng(seed)
    sub = 4
    n = int(round(duration * rate_hz)) * sub + 1
    tf = np.arange(n) / (rate_hz * sub)
    n_legs = (4 if duration < 400 else 8) if n_legs is None else n_legs
    t_turn = 34.0 * turn_deg / 90.0
    r_turn = min(4.0, t_turn / 3.0)
    leg = (duration - n_legs * t_turn) / n_legs
    if leg < 12.0:
        raise ValueError(f"duration {duration} too short for {n_legs} legs")
    v_lo, v_hi = vtas_range
    psi_dot = np.zeros(n)
    vel = np.full(n, v_lo)
    beta = np.zeros(n)
    omega_turn = turn_deg * DEG / (t_turn - r_turn)
    for k in range(n_legs):
        t0 = k * (leg + t_turn)
        t1 = t0 + leg
        kind = k % 4
        if kind in (0, 2):  # acceleration / deceleration over the leg
            sign = 1.0 if kind == 0 else -1.0
            vel += sign * (v_hi - v_lo) * _step(tf, t0 + 2.0, t1 - 2.0)
        else:  # steady sideslip, right then left
            sign = 1.0 if kind == 1 else -1.0
            beta += sign * beta_deg * DEG * _ramp(tf, t0 + 2.0, t1 - 2.0, 6.0)
        psi_dot += omega_turn * _ramp(tf, t1, t1 + t_turn, r_turn)
    dtf = np.diff(tf)
    psi = psi0 + np.concatenate([[0.0], np.cumsum(0.5 * dtf * (psi_dot[1:] + psi_dot[:-1]))])
    phi = np.arctan(vel * psi_dot / G0)
    alpha = DEG * (-1.0 + 5.0 * (120.0 / vel) ** 2 / np.cos(phi))
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    theta = np.arctan2(np.cos(phi) * sa * cb + np.sin(phi) * sb, ca * cb)   # level flight
    C = dcm_body_to_ned(phi, theta, psi)
    vb_design = vel[:, None] * np.stack([ca * cb, sb, sa * cb], axis=1)
    wind = np.array([tr["wind_n"], tr["wind_e"], tr["wind_d"]])
    v_ground = np.einsum("nij,nj->ni", C, vb_design) + wind
    wind_t = wind + _gauss_markov(rng, n, dtf[0], drift_tau, wind_drift_std, start=0.0)
    if gust_std > 0:
        wind_t += _gauss_markov(rng, n, dtf[0], 2.0, np.full(3, gust_std), start=None)
    vb_air = np.einsum("nji,nj->ni", C, v_ground - wind_t)
    pos = np.concatenate([np.zeros((1, 3)),
                          np.cumsum(0.5 * dtf[:, None] * (v_ground[1:] + v_ground[:-1]), axis=0)])
    pos[:, 2] -= altitude_m
    deul = np.gradient(np.stack([phi, theta, psi], axis=1), tf, axis=0)
    st, ct, sf, cf = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    omega = np.stack([deul[:, 0] - deul[:, 2] * st,
                      deul[:, 1] * cf + deul[:, 2] * ct * sf,
                      -deul[:, 1] * sf + deul[:, 2] * ct * cf], axis=1)
    rp = np.asarray(GEOMETRY["probe_position_m"])
    vp = vb_air + np.cross(omega, rp)
    vmag = np.linalg.norm(vp, axis=1)
    a_p, b_p = np.arctan2(vp[:, 2], vp[:, 0]), np.arcsin(vp[:, 1] / vmag)
    h = -pos[:, 2]
    pst, temp = isa_pressure(h), isa_temperature(h)
    qc = impact_pressure_from_mach(vmag / speed_of_sound(temp), pst)
    pdyn_m = (qc - tr["C_p0"]) / (1.0 + tr["C_p1"])                       # Eq. 11 inverted
    vtas_m = speed_of_sound(temp) * mach_from_impact_pressure(pdyn_m, pst)
    pda = (a_p / DEG - tr["C_A0"]) / tr["C_A1"] * qc + tr["bias_pda"]      # Eq. 12 inverted
    pdb = (b_p / DEG - tr["C_B0"]) / tr["C_B1"] * qc + tr["bias_pdb"]
    if tau_alpha:
        pda = np.interp(tf - tau_alpha, tf, pda)
    if tau_beta:
        pdb = np.interp(tf - tau_beta, tf, pdb)
    lever = np.asarray(GEOMETRY["gps_antenna_m"]) + np.array(
        [tr["antenna_x"], tr["antenna_y"], tr["antenna_z"]])
    ant = pos + np.einsum("nij,j->ni", C, lever)
    ant_v = v_ground + np.einsum("nij,nj->ni", C, np.cross(omega, lever))
    i = np.arange(0, n, sub)
    m = i.size
    bias = np.array([tr["bias_phi"], tr["bias_theta"], tr["bias_psi"]]) + _gauss_markov(
        rng, n, dtf[0], drift_tau, bias_drift_std, start=0.0)[i]
    eul = np.stack([phi, theta, psi], axis=1)[i] + bias + nz["attitude"] * rng.standard_normal(
        (m, 3))
    eul[:, 2] = np.angle(np.exp(1j * eul[:, 2]))
    ch = {"t": tf[i] + 1000.0, "phi": eul[:, 0], "theta": eul[:, 1], "psi": eul[:, 2],
          "vtas": vtas_m[i] + nz["vtas"] * rng.standard_normal(m),
          "pda": pda[i] + nz["pda"] * rng.standard_normal(m),
          "pdb": pdb[i] + nz["pdb"] * rng.standard_normal(m),
          "pdyn": pdyn_m[i] + nz["pdyn"] * rng.standard_normal(m),
          "pst": pst[i] + nz["pst"] * rng.standard_normal(m), "oat": temp[i]}
    for j, c in enumerate("pqr"):
        ch[c] = omega[i, j] + nz["rates"] * rng.standard_normal(m)
    every = int(round(rate_hz / gps_rate_hz))
    fix = np.zeros(m, bool)
    fix[::every] = True
    gps = ant[i] + nz["gps"] * rng.standard_normal((m, 3))
    gps[~fix] = np.nan
    for j, c in enumerate(("gps_n", "gps_e", "gps_d")):
        ch[c] = gps[:, j]
    if gps_velocity:
        gv = ant_v[i] + nz["gps_vel"] * rng.standard_normal((m, 3))
        gv[~fix] = np.nan
        for j, c in enumerate(("gps_vn", "gps_ve", "gps_vd")):
            ch[c] = gv[:, j]
    out_truth = dict(tr, alpha=a_p[i], beta=b_p[i], tau_alpha=tau_alpha, tau_beta=tau_beta,
                     position=pos[i], wind_t=wind_t[i], bias_t=bias)
    return ch, out_truth, dict(GEOMETRY)

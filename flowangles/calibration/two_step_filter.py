"""First step of the two-step method: flight-path reconstruction by Kalman filter and smoother.

The measured specific force and body rates drive the kinematic equations (the same exact
discrete integration as :func:`flowangles.model.kinematics.reconstruct`, here for the velocity over
ground in a constant wind); their white noise is the process noise. An error-state filter with
15 states::

    dv   (3)  error of the c.g. velocity over ground, NED [m/s]
    psi  (3)  attitude error, a small rotation in NED (C_true = (I + [psi x]) C) [rad]
    b_a  (3)  accelerometer biases [m/s^2]     (a_measured = a + b_a)
    b_g  (3)  gyro biases [rad/s]              (omega_measured = omega + b_g)
    w    (3)  wind, NED [m/s] (components with a zero prior std are held at zero)

    dv' = -[f_n x] psi - C b_a - C n_a,     psi' = -C b_g - C n_g,     b', w' = 0

is updated with the recorded Euler angles (``d(phi, theta, psi) = L(phi, theta) C' psi``),
the true airspeed of the air data computer (``|C'(v - w)|``, which makes the wind along the
track observable) and the GPS velocities at the antenna (``v + C (omega x r_gps)``, only at the
fixes); a Rauch-Tung-Striebel smoother gives the states over the whole maneuver. The estimated
errors are fed back into the reference trajectory (initial conditions, biases, wind) and the
pass repeated; between passes the measurement noise variances may be re-estimated from the
smoothed residuals (the EM update ``R = mean(e^2 + H P_s H')``, Shumway & Stoffer). With
``noise_from_data`` (the default) the noise comes from the maneuver itself, the configured
values standing only where the data cannot tell (below 5 % of them): the process noise, per
body axis, from the mean periodogram of each accelerometer and gyro between 60 % and 100 % of
the Nyquist frequency (:func:`flowangles.estimation.residual_colour.white_noise_levels`; the
rigid-body motion has no power there, and the integrated IMU noise is too slow for the filter's own
likelihood to pin it); the measurement noise started from the second differences of each
measurement against the dead-reckoned reference (smooth there), then EM. The flow angles at
the probe follow from ``V_probe = C'(v - w) + (omega_m - b_g) x r_probe`` with their
standard deviations from the smoothed covariance. Arrays in, arrays out.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from flowangles.estimation.residual_analysis import noise_floor
from flowangles.estimation.residual_colour import white_noise_levels
from flowangles.model.kinematics import (
    cg_specific_force,
    euler_rate_matrix,
    euler_to_quat,
    flow_angles,
    quat_to_matrix,
    reconstruct,
    skew,
    smoothed_derivative,
)
from flowangles.windbox.airdata_navigation import gps_fixes
from flowangles.windbox.kalman import kalman_filter, nis_statistics, rts_smooth

__all__ = ["FILTER_STATES", "FlightPathEstimate", "FlightPathFilterConfig",
           "reconstruct_flight_path"]

FILTER_STATES = ("dv_n", "dv_e", "dv_d", "psi_n", "psi_e", "psi_d", "bias_ax", "bias_ay",
                 "bias_az", "bias_p", "bias_q", "bias_r", "wind_n", "wind_e", "wind_d")
"""The error states of the flight-path filter (before held wind components are dropped)."""
MEASUREMENTS = ("phi", "theta", "psi", "vtas", "gps_vn", "gps_ve", "gps_vd")
_IN = ("t", "ax", "ay", "az", "p", "q", "r", "phi", "theta", "psi", "gps_vn", "gps_ve",
       "gps_vd")


@dataclass(frozen=True)
class FlightPathFilterConfig:
    """Noise model of the flight-path filter (white noise per sample, SI units).

    ``sigma_accel`` [m/s^2] and ``sigma_gyro`` [rad/s] are the IMU noise (process noise);
    ``sigma_attitude`` [rad], ``sigma_vtas`` [m/s], ``sigma_gps_velocity`` [m/s] the
    measurement noise (start values when ``estimate_noise``); with ``noise_from_data`` all
    five are estimated from the maneuver and these values stand only where the data cannot
    tell (a level below 5 % of them is taken as 5 %); ``accel_bias_std``,
    ``gyro_bias_std``, ``wind_std`` (north, east, down; 0 holds that component at zero) the
    prior standard deviations of the random constants; ``velocity_std0`` [m/s],
    ``attitude_std0`` [rad] those of the initial state. ``passes`` feedback passes.
    ``filter_rate_hz``: the filter steps at about this rate, each step's measurements the
    average of the residuals of its samples (their noise variance divided by their number);
    the smoothed errors are interpolated to the data rate (None: every sample).
    """

    sigma_accel: float = 0.015
    sigma_gyro: float = 5e-4
    sigma_attitude: float = 5e-4
    sigma_vtas: float = 0.1
    sigma_gps_velocity: float = 0.05
    accel_bias_std: float = 0.2
    gyro_bias_std: float = 0.005
    wind_std: tuple[float, float, float] = (20.0, 20.0, 0.0)
    velocity_std0: float = 2.0
    attitude_std0: float = 0.01
    use_vtas: bool = True
    estimate_noise: bool = True
    noise_from_data: bool = True
    passes: int = 3
    filter_rate_hz: float | None = 10.0

    def check(self) -> None:
        """Raise ValueError naming the first bad field."""
        for nm in ("sigma_accel", "sigma_gyro", "sigma_attitude", "sigma_vtas",
                   "sigma_gps_velocity", "accel_bias_std", "gyro_bias_std", "velocity_std0",
                   "attitude_std0"):
            v = getattr(self, nm)
            if not (isinstance(v, int | float) and np.isfinite(v) and v > 0):
                raise ValueError(f"filter config {nm} must be positive, got {v!r}")
        w = np.asarray(self.wind_std, dtype=float)
        if w.shape != (3,) or not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError(f"filter config wind_std must be 3 numbers >= 0 [m/s], got "
                             f"{self.wind_std!r}")
        if not (isinstance(self.passes, int) and not isinstance(self.passes, bool)
                and 1 <= self.passes <= 10):
            raise ValueError(f"filter config passes must be an integer 1-10, got "
                             f"{self.passes!r}")
        r = self.filter_rate_hz
        if r is not None and not (isinstance(r, int | float) and np.isfinite(r) and r > 0):
            raise ValueError(f"filter config filter_rate_hz must be positive or None, got {r!r}")
        for nm in ("use_vtas", "estimate_noise", "noise_from_data"):
            if not isinstance(getattr(self, nm), bool):
                raise ValueError(f"filter config {nm} must be True or False, got "
                                 f"{getattr(self, nm)!r}")


@dataclass(frozen=True)
class FlightPathEstimate:
    """Smoothed flight path of one maneuver (first step of the two-step method).

    ``velocity`` (N, 3) over ground, NED [m/s]; ``euler`` (N, 3) [rad]; ``alpha``, ``beta``
    (N,) at the probe [rad] with ``alpha_std``, ``beta_std``; ``vtas`` (N,) [m/s] at the c.g.;
    ``parameters`` the random constants (``bias_ax`` ... ``bias_r``, ``wind_n`` ...; held wind
    components absent) with ``covariance`` in that order; ``flow_jacobian`` (N, 2, n) of
    alpha, beta with respect to the error states [rad per unit]; at the filter's steps
    ``t_filter`` (K,) the smoothed covariance ``smoothed_cov`` (K, n, n) and the smoother gains
    ``smoother_gain`` (K-1, n, n) (``cov(e_i, e_j) = A_i ... A_j-1 P_j``, i < j, the error of
    the smoothed trajectory being Markov); ``smoothed_std``/``filtered_std`` (K, n) of the
    error states (:attr:`states`) at the filter's steps; ``innovations``/``innovation_std``
    (K, 7) there, in the order of :data:`MEASUREMENTS` (NaN where not measured; block
    averages, see ``filter_rate_hz``); ``noise_std`` the
    measurement noise per sample used in the last pass; ``process_noise_std`` the IMU noise
    per sample taken as process noise (``ax`` ... ``r``); ``noise_source`` ``"data"`` or
    ``"configured"``; ``nis_statistics`` of the last pass.
    """

    name: str
    t: np.ndarray
    velocity: np.ndarray
    euler: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    alpha_std: np.ndarray
    beta_std: np.ndarray
    vtas: np.ndarray
    states: tuple[str, ...]
    parameters: dict[str, float]
    covariance: np.ndarray
    flow_jacobian: np.ndarray
    smoothed_cov: np.ndarray
    smoother_gain: np.ndarray
    t_filter: np.ndarray
    smoothed_std: np.ndarray
    filtered_std: np.ndarray
    innovations: np.ndarray
    innovation_std: np.ndarray
    noise_std: dict[str, float]
    nis_statistics: dict
    loglik: float
    passes: int
    process_noise_std: dict = None
    noise_source: str = "configured"


def _vee(m: np.ndarray) -> np.ndarray:
    """Rotation vector of a (near-identity) rotation matrix, small-angle form."""
    a = 0.5 * (m - np.swapaxes(m, -1, -2))
    return np.stack([a[..., 2, 1], a[..., 0, 2], a[..., 1, 0]], axis=-1)


def _euler(c: np.ndarray) -> np.ndarray:
    """Euler angles phi, theta, psi [rad] (last axis) of DCMs body -> NED (..., 3, 3)."""
    return np.stack([np.arctan2(c[..., 2, 1], c[..., 2, 2]),
                     -np.arcsin(np.clip(c[..., 2, 0], -1.0, 1.0)),
                     np.arctan2(c[..., 1, 0], c[..., 0, 0])], axis=-1)


def _rodrigues(v: np.ndarray) -> np.ndarray:
    th = np.linalg.norm(v, axis=-1)[..., None, None]
    k = skew(v)
    s = np.where(th > 1e-12, np.sin(th) / np.where(th > 0, th, 1.0), 1.0)
    c = np.where(th > 1e-12, (1 - np.cos(th)) / np.where(th > 0, th * th, 1.0), 0.5)
    return np.eye(3) + s * k + c * (k @ k)


@dataclass
class _Reference:
    """Reference trajectory: initial conditions, biases and wind the errors are about."""

    v0: np.ndarray      # c.g. velocity over ground at sample 0, NED
    c0: np.ndarray      # attitude at sample 0 (body -> NED)
    b_a: np.ndarray
    b_g: np.ndarray
    wind: np.ndarray


def _integrate(d: dict, ref: _Reference):
    """Dead-reckoned reference: DCM (N, 3, 3), velocity NED (N, 3), f_n, omega, euler."""
    omega = d["omega_m"] - ref.b_g
    a_cg = cg_specific_force(d["a_imu"], omega, d["omega_dot"], d["r_imu"]) - ref.b_a
    e0 = _euler(ref.c0)
    path = reconstruct(d["t"], a_cg, omega, (ref.c0.T @ ref.v0)[None], e0[None], np.zeros(1))
    C = quat_to_matrix(path.quaternion)
    v = np.einsum("nij,nj->ni", C, path.velocity)
    return C, v, np.einsum("nij,nj->ni", C, a_cg), omega, path.euler


def _system(d: dict, ref: _Reference, C, v, f_n, omega, euler, wcols):
    """F, Q (N-1, n, n), z (N, 7), H (N, 7, n) of the error states about the reference."""
    n_s = 12 + len(wcols)
    N = d["t"].size
    dt = np.diff(d["t"])
    Cm = 0.5 * (C[:-1] + C[1:])
    fm = 0.5 * (f_n[:-1] + f_n[1:])
    A = np.zeros((N - 1, n_s, n_s))
    A[:, 0:3, 3:6] = -skew(fm)
    A[:, 0:3, 6:9] = -Cm
    A[:, 3:6, 9:12] = -Cm
    Adt = A * dt[:, None, None]
    F = np.eye(n_s) + Adt + 0.5 * Adt @ Adt            # exact: A^3 = 0
    # body-axis IMU noise variances (3,) each, turned into NED: Sigma = C diag(s^2) C'
    cmt = np.swapaxes(Cm, 1, 2)
    sa = (Cm * np.asarray(d["sigma_accel"], float) ** 2) @ cmt
    sg = (Cm * np.asarray(d["sigma_gyro"], float) ** 2) @ cmt
    Q = np.zeros((N - 1, n_s, n_s))
    fx = skew(fm)
    h2 = (dt**2)[:, None, None]
    Q[:, 0:3, 0:3] = h2 * sa + (dt**4 / 4.0)[:, None, None] * fx @ sg @ np.swapaxes(fx, 1, 2)
    Q[:, 0:3, 3:6] = -(dt**3 / 2.0)[:, None, None] * fx @ sg
    Q[:, 3:6, 0:3] = np.swapaxes(Q[:, 0:3, 3:6], 1, 2)
    Q[:, 3:6, 3:6] = h2 * sg
    z = np.full((N, 7), np.nan)
    H = np.zeros((N, 7, n_s))
    e = d["euler_m"] - euler
    e[:, 2] = np.angle(np.exp(1j * e[:, 2]))
    z[:, :3] = e
    H[:, :3, 3:6] = euler_rate_matrix(euler[:, 0], euler[:, 1]) @ np.swapaxes(C, 1, 2)
    v_air = v - ref.wind
    if d["vtas"] is not None:
        spd = np.linalg.norm(v_air, axis=1)
        u_n = v_air / spd[:, None]
        z[:, 3] = d["vtas"] - spd
        H[:, 3, 0:3] = u_n
        for j, c in enumerate(wcols):
            H[:, 3, 12 + j] = -u_n[:, c]
    lever = np.einsum("nij,nj->ni", C, np.cross(omega, d["r_gps"]))
    z[:, 4:7] = d["gps_v"] - (v + lever)
    H[:, 4:7, 0:3] = np.eye(3)
    H[:, 4:7, 3:6] = -skew(lever)
    H[:, 4:7, 9:12] = C @ skew(np.broadcast_to(d["r_gps"], (N, 3)))
    return F, Q, z, H


def _compress(F, Q, z, H, r_diag, k: int):
    """The system on every k-th sample: transitions multiplied over the k steps between,
    each sample's measurements averaged into its nearest step (variance / count)."""
    n = z.shape[0]
    g = np.arange(0, n, k)
    if k == 1:
        cnt = np.isfinite(z).astype(float)
        return g, F, Q, z, H, np.ascontiguousarray(np.broadcast_to(
            np.diag(r_diag), (n, 7, 7))), cnt
    J = g.size
    Fg = np.broadcast_to(np.eye(F.shape[1]), (J - 1,) + F.shape[1:]).copy()
    Qg = np.zeros_like(Fg)
    for i in range(k):
        Fi, Qi = F[g[:-1] + i], Q[g[:-1] + i]
        Fg = Fi @ Fg
        Qg = Fi @ Qg @ np.swapaxes(Fi, 1, 2) + Qi
    block = np.minimum(np.rint(np.arange(n) / k).astype(int), J - 1)
    first = np.searchsorted(block, np.arange(J))
    ok = np.isfinite(z)
    cnt = np.add.reduceat(ok.astype(float), first, axis=0)
    zs = np.add.reduceat(np.where(ok, z, 0.0), first, axis=0)
    hs = np.add.reduceat(np.where(ok[:, :, None], H, 0.0), first, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        zg = np.where(cnt > 0, zs / cnt, np.nan)
        hg = hs / np.maximum(cnt, 1.0)[:, :, None]
        rg = r_diag / np.maximum(cnt, 1.0)
    Rg = np.zeros((J, 7, 7))
    Rg[:, np.arange(7), np.arange(7)] = rg
    return g, Fg, Qg, zg, hg, Rg, cnt


def _to_samples(tg: np.ndarray, t: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Linear interpolation of per-step arrays (K, ...) to the samples ``t``."""
    if tg.size == t.size:
        return x
    flat = x.reshape(x.shape[0], -1)
    out = np.stack([np.interp(t, tg, flat[:, j]) for j in range(flat.shape[1])], axis=1)
    return out.reshape((t.size,) + x.shape[1:])


def _prepare(ch: Mapping[str, np.ndarray], name: str, imu, gps, use_vtas: bool) -> dict:
    missing = [c for c in _IN if c not in ch]
    if missing:
        raise ValueError(f"maneuver {name!r}: channel(s) {', '.join(missing)} missing; the "
                         "two-step flight-path reconstruction needs the IMU (ax..az, p..r), "
                         "the Euler angles and the GPS velocities gps_vn, gps_ve, gps_vd")
    ch = gps_fixes(ch, ch.get("gps_time"), name)
    t = np.asarray(ch["t"], dtype=float)
    if t.ndim != 1 or t.size < 20 or np.any(np.diff(t) <= 0):
        raise ValueError(f"maneuver {name!r}: 't' must be strictly increasing with >= 20 "
                         f"samples, got {t.size}")

    def stack(names, finite=True):
        a = np.stack([np.asarray(ch[c], dtype=float) for c in names], axis=1)
        if a.shape[0] != t.size:
            raise ValueError(f"maneuver {name!r}: channels {names} do not have {t.size} "
                             "samples like 't'")
        if finite and not np.all(np.isfinite(a)):
            raise ValueError(f"maneuver {name!r}: channels {names} have non-finite samples")
        return a

    gps_v = stack(("gps_vn", "gps_ve", "gps_vd"), finite=False)
    fix = np.all(np.isfinite(gps_v), axis=1)
    held = np.zeros_like(fix)
    held[1:] = np.all(gps_v[1:] == gps_v[:-1], axis=1)
    gps_v[~fix | held] = np.nan
    if np.sum(fix & ~held) < 5:
        raise ValueError(f"maneuver {name!r}: the two-step method needs GPS velocities; "
                         f"found {int(np.sum(fix & ~held))} fixes, need >= 5")
    vtas = None
    if use_vtas and "vtas" in ch:
        vtas = stack(("vtas",))[:, 0]
    omega_m = stack(("p", "q", "r"))
    euler_m = stack(("phi", "theta", "psi"))
    euler_m[:, 2] = np.unwrap(euler_m[:, 2])
    return {"t": t, "a_imu": stack(("ax", "ay", "az")), "omega_m": omega_m,
            "omega_dot": smoothed_derivative(omega_m, t), "euler_m": euler_m, "vtas": vtas,
            "gps_v": gps_v, "r_imu": np.asarray(imu, float), "r_gps": np.asarray(gps, float)}


def _imu_noise(x: np.ndarray, configured: float) -> np.ndarray:
    """White-noise level (3,) of each column of an IMU signal from its power between 60 % and
    100 % of the Nyquist frequency, at least 5 % of the configured level."""
    s = white_noise_levels(x, [(0, x.shape[0])])
    return np.where(np.isfinite(s), np.maximum(s, 0.05 * configured), configured)


def _measurement_noise_start(z: np.ndarray, r_diag: np.ndarray) -> np.ndarray:
    """Start variances (7,) of the measurements from the second differences of each one
    against the dead-reckoned reference (at its own samples), at least 5 % of the configured
    standard deviation."""
    s = np.array([noise_floor(z[:, j]) for j in range(z.shape[1])])
    s0 = np.sqrt(r_diag)
    return np.where(np.isfinite(s), np.maximum(s, 0.05 * s0), s0) ** 2


def _start(d: dict) -> _Reference:
    e = d["euler_m"][:3].mean(axis=0)
    c0 = quat_to_matrix(euler_to_quat(*e))
    k = int(np.flatnonzero(np.all(np.isfinite(d["gps_v"]), axis=1))[0])
    v0 = d["gps_v"][k] - c0 @ np.cross(d["omega_m"][k], d["r_gps"])
    return _Reference(v0, c0, np.zeros(3), np.zeros(3), np.zeros(3))


def reconstruct_flight_path(channels: Mapping[str, np.ndarray], *, name: str = "maneuver",
                            probe_position_m=(0.0, 0.0, 0.0), imu_position_m=(0.0, 0.0, 0.0),
                            gps_antenna_m=(0.0, 0.0, 0.0),
                            config: FlightPathFilterConfig | None = None) -> FlightPathEstimate:
    """Smoothed flight path and flow angles of one maneuver (first step of the two-step method).

    Parameters
    ----------
    channels : mapping of str to ndarray
        Contract names, SI units: ``t, ax, ay, az, p, q, r, phi, theta, psi, gps_vn, gps_ve,
        gps_vd`` (GPS NaN between fixes, or held with ``gps_time``), ``vtas`` optional.
    name : str
        For messages.
    probe_position_m, imu_position_m, gps_antenna_m : sequence of 3 float
        Positions relative to the c.g., body axes [m].
    config : FlightPathFilterConfig, optional

    Returns
    -------
    FlightPathEstimate
    """
    cfg = config or FlightPathFilterConfig()
    cfg.check()
    d = _prepare(channels, name, imu_position_m, gps_antenna_m, cfg.use_vtas)
    d.update(sigma_accel=np.full(3, cfg.sigma_accel), sigma_gyro=np.full(3, cfg.sigma_gyro))
    if cfg.noise_from_data:
        d.update(sigma_accel=_imu_noise(d["a_imu"], cfg.sigma_accel),
                 sigma_gyro=_imu_noise(d["omega_m"], cfg.sigma_gyro))
    r_probe = np.asarray(probe_position_m, dtype=float)
    wstd = np.asarray(cfg.wind_std, dtype=float)
    wcols = [int(i) for i in np.flatnonzero(wstd > 0)]
    n_s = 12 + len(wcols)
    prior = np.concatenate([np.full(3, cfg.velocity_std0), np.full(3, cfg.attitude_std0),
                            np.full(3, cfg.accel_bias_std), np.full(3, cfg.gyro_bias_std),
                            wstd[wcols]])
    r_diag = np.array([cfg.sigma_attitude] * 3 + [cfg.sigma_vtas]
                      + [cfg.sigma_gps_velocity] * 3) ** 2
    guess = _start(d)
    ref = _Reference(guess.v0.copy(), guess.c0.copy(), np.zeros(3), np.zeros(3), np.zeros(3))
    dt = float(np.median(np.diff(d["t"])))
    k = 1 if cfg.filter_rate_hz is None else max(1, int(round(1.0 / (dt * cfg.filter_rate_hz))))
    for p in range(1, cfg.passes + 1):
        C, v, f_n, omega, euler = _integrate(d, ref)
        F, Q, z, H = _system(d, ref, C, v, f_n, omega, euler, wcols)
        if p == 1 and cfg.noise_from_data:
            r_diag = _measurement_noise_start(z, r_diag)
        g, Fg, Qg, zg, Hg, Rg, cnt = _compress(F, Q, z, H, r_diag, k)
        x0 = np.concatenate([guess.v0 - v[0], _vee(guess.c0 @ C[0].T), -ref.b_a, -ref.b_g,
                             -ref.wind[wcols]])
        fr = kalman_filter(x0, np.diag(prior**2), Fg, Qg, zg, Hg, Rg)
        xg, Pg = rts_smooth(fr.x_filt, fr.P_filt, fr.x_pred, fr.P_pred, Fg)
        if cfg.estimate_noise and p < cfg.passes:       # EM update of the noise variances
            e = zg - np.einsum("nij,nj->ni", Hg, xg)
            ok = np.isfinite(e)
            hph = np.einsum("nij,njk,nik->ni", Hg, Pg, Hg)
            m = ok.sum(axis=0)
            r_diag = np.where(m > 0, np.where(ok, cnt * (e**2 + hph), 0.0).sum(axis=0)
                              / np.maximum(m, 1), r_diag)
        if p == cfg.passes:
            break
        mid = xg.shape[0] // 2
        ref.v0 = v[0] + xg[0, 0:3]
        ref.c0 = _rodrigues(xg[0, 3:6]) @ C[0]
        ref.b_a = ref.b_a + xg[mid, 6:9]
        ref.b_g = ref.b_g + xg[mid, 9:12]
        ref.wind = ref.wind.copy()
        ref.wind[wcols] += xg[mid, 12:]
    tg = d["t"][g]
    xs, Ps = _to_samples(tg, d["t"], xg), _to_samples(tg, d["t"], Pg)
    mid = xg.shape[0] // 2
    Ct = _rodrigues(xs[:, 3:6]) @ C
    vel = v + xs[:, 0:3]
    wind = ref.wind.copy()
    wind[wcols] += xg[mid, 12:]
    b_a, b_g = ref.b_a + xg[mid, 6:9], ref.b_g + xg[mid, 9:12]
    v_air = vel - wind
    vb = np.einsum("nji,nj->ni", Ct, v_air)
    vp = vb + np.cross(d["omega_m"] - b_g, r_probe)
    alpha, beta, _, jf = flow_angles(vp)
    J = np.zeros((vel.shape[0], 3, n_s))            # d V_probe / d x
    Ctt = np.swapaxes(Ct, 1, 2)
    J[:, :, 0:3] = Ctt
    J[:, :, 3:6] = Ctt @ skew(v_air)
    J[:, :, 9:12] = skew(np.broadcast_to(r_probe, (vel.shape[0], 3)))
    for j, c in enumerate(wcols):
        J[:, :, 12 + j] = -Ctt[:, :, c]
    jab = jf[:, :2] @ J
    var = np.einsum("nij,njk,nik->ni", jab, Ps, jab)
    # smoother gains A_k = P_k|k F_k' P_k+1|k^-1: the smoothed errors are Markov with
    # cov(e_i, e_j) = A_i ... A_j-1 P_j|N (i < j), which the second step propagates
    gain = np.swapaxes(np.linalg.solve(fr.P_pred[1:], Fg @ fr.P_filt[:-1]), 1, 2)
    names = ("bias_ax", "bias_ay", "bias_az", "bias_p", "bias_q", "bias_r") + tuple(
        ("wind_n", "wind_e", "wind_d")[c] for c in wcols)
    values = np.concatenate([b_a, b_g, wind[wcols]])
    st = tuple(FILTER_STATES[i] for i in range(12)) + tuple(FILTER_STATES[12 + c] for c in wcols)
    nis = nis_statistics(fr.nis, fr.dof)
    return FlightPathEstimate(
        name=name, t=d["t"], velocity=vel, euler=_euler(Ct), alpha=alpha, beta=beta,
        alpha_std=np.sqrt(var[:, 0]), beta_std=np.sqrt(var[:, 1]),
        vtas=np.linalg.norm(v_air, axis=1), states=st,
        parameters=dict(zip(names, values.tolist(), strict=True)),
        covariance=Pg[mid, 6:, 6:].copy(), flow_jacobian=jab, smoothed_cov=Pg,
        smoother_gain=gain, t_filter=tg,
        smoothed_std=np.sqrt(np.diagonal(Pg, axis1=1, axis2=2)),
        filtered_std=np.sqrt(np.diagonal(fr.P_filt, axis1=1, axis2=2)),
        innovations=fr.innovations,
        innovation_std=np.sqrt(np.diagonal(fr.innovation_cov, axis1=1, axis2=2)),
        noise_std=dict(zip(MEASUREMENTS, np.sqrt(r_diag).tolist(), strict=True)),
        nis_statistics=nis, loglik=fr.loglik, passes=cfg.passes,
        process_noise_std=dict(zip(("ax", "ay", "az", "p", "q", "r"), np.concatenate(
            [d["sigma_accel"], d["sigma_gyro"]]).tolist(), strict=True)),
        noise_source="data" if cfg.noise_from_data else "configured")

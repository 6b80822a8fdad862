"""Discrete error-state system of the wind-box air-data navigation (paper Eq. 11-12, Fig. 14).

Between two GPS fixes the position error of the air-data navigation grows by the trapezoidal
integral of the velocity Jacobians of :func:`flowangles.windbox.airdata_navigation.airdata_solution`
times the errors of the 17 non-position states (wind, C_A0 ... C_p1, the difference-pressure
biases, the Euler angle biases, the antenna offset errors), which are first-order Gauss-Markov
processes; the GPS antenna position (and velocity) measures it through the lever arm. The
system is linearized about a reference ``theta_ref``; the estimator feeds the estimated errors
back into the reference and repeats. With GPS at (nearly) every sample the system may step
at every ``block``-th fix instead (:func:`average_blocks`): transitions multiplied over the
fixes between, each fix's measurement averaged into its nearest step with the noise variance
divided by the count -- five times fewer filter steps at 25 Hz. Arrays in, arrays out.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flowangles.windbox.airdata_navigation import (
    INPUT_NAMES,
    NP,
    STATE_NAMES,
    AirData,
    NavInputs,
    airdata_solution,
    antenna_offset,
)

__all__ = ["ErrorStateSystem", "GpsNoise", "ProcessNoise", "average_blocks", "error_state_system",
           "gps_residuals"]

_THETA = STATE_NAMES[3:]
_EUL = slice(_THETA.index("bias_phi"), _THETA.index("bias_psi") + 1)      # within theta
_ANT = slice(_THETA.index("antenna_x"), _THETA.index("antenna_z") + 1)


@dataclass(frozen=True)
class ProcessNoise:
    """The process noise of the error-state system (Eq. 11-12's Gauss-Markov states).

    Attributes
    ----------
    tau : ndarray, shape (17,)
        Correlation times [s] of the states; ``inf`` for a random constant.
    sigma_gm : ndarray, shape (17,)
        Steady-state standard deviations of the Gauss-Markov processes.
    sigma_inputs : ndarray, shape (8,)
        White noise of :data:`INPUT_NAMES` [Pa, Pa, Pa, m/s, K, rad, rad, rad].
    velocity_psd : float
        Unmodelled velocity noise of the navigation (turbulence, model error) [m^2/s].
    """

    tau: np.ndarray
    sigma_gm: np.ndarray
    sigma_inputs: np.ndarray
    velocity_psd: float

    def __post_init__(self):
        for nm, k in (("tau", NP), ("sigma_gm", NP), ("sigma_inputs", len(INPUT_NAMES))):
            arr = np.asarray(getattr(self, nm), dtype=float)
            if arr.shape != (k,) or np.any(~(arr >= 0)):
                raise ValueError(f"{nm} must be {k} non-negative numbers, got {arr!r}")
            object.__setattr__(self, nm, arr)
        if np.any(self.tau <= 0):
            raise ValueError(f"tau must be positive [s], got {self.tau!r}")


@dataclass(frozen=True)
class GpsNoise:
    """The noise of the GPS measurements, per axis: ``position_m`` [m] and ``velocity_mps``
    [m/s] (None: the GPS velocity is not used)."""

    position_m: float
    velocity_mps: float | None = None


@dataclass(frozen=True)
class ErrorStateSystem:
    """Discrete error-state system between the ``K`` GPS fixes of a wind box.

    The state is ``[position error (3), theta - theta_ref (17)]`` in the units of
    :data:`~flowangles.windbox.airdata_navigation.STATE_UNITS`; ``F``, ``Q`` (K-1, 20, 20) propagate
    it from fix to fix, ``z`` (K, m) are the GPS measurements minus their prediction by the
    air-data navigation (``m = 3``, or 6 with GPS velocity), ``H`` (K, m, 20), ``R`` (K, m, m).
    ``position`` (N, 3) is the air-data navigation of the c.g. at all samples [m]. With a
    ``block`` > 1 the ``K`` steps are every block-th fix, ``z``, ``H`` the averages over the
    fixes nearest each step, ``count`` (K,) their number (``R`` the per-fix noise / count).
    """

    t: np.ndarray
    index: np.ndarray
    F: np.ndarray
    Q: np.ndarray
    z: np.ndarray
    H: np.ndarray
    R: np.ndarray
    position: np.ndarray
    antenna: np.ndarray
    airdata: AirData
    theta_ref: np.ndarray
    count: np.ndarray | None = None


def _segment_sums(incr: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Sums of per-step increments ``incr`` (N-1, ...) between consecutive indices ``idx``."""
    c = np.concatenate([np.zeros((1,) + incr.shape[1:]), np.cumsum(incr, axis=0)])
    return c[idx[1:]] - c[idx[:-1]]


def _navigate(nav: NavInputs, pos_rel: np.ndarray, idx: np.ndarray, r: np.ndarray):
    """Air-data position of the c.g. at every sample, started at the first fix, and the
    antenna's at the fixes."""
    position = nav.gps[idx[0]] - r[0] + pos_rel - pos_rel[idx[0]]
    return position, position[idx] + r


def _fixes(nav: NavInputs) -> np.ndarray:
    return np.flatnonzero(np.all(np.isfinite(nav.gps), axis=1))


def _relative_position(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    step_v = 0.5 * np.diff(t)[:, None] * (v[:-1] + v[1:])
    return np.concatenate([np.zeros((1, 3)), np.cumsum(step_v, axis=0)])


def _blocks(k_fix: int, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Steps (every `block`-th of `k_fix` fixes) and the first fix averaged into each."""
    g = np.arange(0, k_fix, block)
    nearest = np.minimum(np.rint(np.arange(k_fix) / block).astype(int), g.size - 1)
    return g, np.searchsorted(nearest, np.arange(g.size))


def average_blocks(z: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Each fix's rows of `z` (K, ...) averaged into its nearest step of every `block`-th
    fix (NaN ignored); returns the averages and the counts (per step and component)."""
    if block == 1:
        return z, np.isfinite(z).astype(float)
    _, first = _blocks(z.shape[0], block)
    ok = np.isfinite(z)
    cnt = np.add.reduceat(ok.astype(float), first, axis=0)
    tot = np.add.reduceat(np.where(ok, z, 0.0), first, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(cnt > 0, tot / cnt, np.nan), cnt


def _thin(F, Q, z, H, R, block: int):
    """The system on every `block`-th fix (see :func:`average_blocks`)."""
    g, first = _blocks(z.shape[0], block)
    J = g.size
    Fg = np.broadcast_to(np.eye(F.shape[1]), (J - 1,) + F.shape[1:]).copy()
    Qg = np.zeros_like(Fg)
    for i in range(block):
        rows = np.minimum(g[:-1] + i, F.shape[0] - 1)
        live = (g[:-1] + i < g[1:])[:, None, None]      # the last block may be shorter
        Fi = np.where(live, F[rows], np.eye(F.shape[1]))
        Fg = Fi @ Fg
        Qg = Fi @ Qg @ np.swapaxes(Fi, 1, 2) + np.where(live, Q[rows], 0.0)
    zg, cnt = average_blocks(z, block)
    n = cnt[:, 0]
    Hg = np.add.reduceat(H, first, axis=0) / n[:, None, None]
    Rg = np.add.reduceat(R, first, axis=0) / (n * n)[:, None, None]
    return g, Fg, Qg, zg, Hg, Rg, n


def gps_residuals(nav: NavInputs, theta_ref: np.ndarray,
                  with_velocity: bool = False, block: int = 1) -> np.ndarray:
    """The measurements ``z`` (K, 3 or 6) of :func:`error_state_system` about `theta_ref`
    alone, without the Jacobians: GPS minus the air-data navigation at the fixes (and the
    velocities with `with_velocity`, when ``nav.gps_vel`` exists), averaged over blocks of
    fixes as the system's with the same `block`."""
    theta_ref = np.asarray(theta_ref, dtype=float)
    v = airdata_solution(nav, theta_ref, jacobians=False).velocity
    idx = _fixes(nav)
    lever = nav.gps_antenna + theta_ref[_ANT]
    vel = with_velocity and nav.gps_vel is not None
    omega = nav.omega[idx] if vel and nav.omega is not None else None
    r, _, _, w, _, _ = antenna_offset(nav.euler[idx], theta_ref[_EUL], lever, omega)
    z = nav.gps[idx] - _navigate(nav, _relative_position(nav.t, v), idx, r)[1]
    if vel:
        z = np.concatenate([z, nav.gps_vel[idx] - (v[idx] if w is None else v[idx] + w)],
                           axis=1)
    return average_blocks(z, block)[0]


def error_state_system(nav: NavInputs, theta_ref: np.ndarray, noise: ProcessNoise,
                       gps: GpsNoise, *, block: int = 1) -> ErrorStateSystem:
    """Discrete error-state system of the air-data navigation about ``theta_ref``.

    Between fixes ``i`` and ``i + 1`` (interval ``T``): ``dp <- dp + B dtheta``, with ``B`` the
    trapezoidal sum of the velocity Jacobians over the samples (decayed to mid-interval), and
    ``dtheta <- exp(-T / tau) dtheta`` (Gauss-Markov). Process noise: the recorded inputs'
    white noise through their Jacobians (``sum (dt/2)^2 J_u S_u J_u'``), an unmodelled velocity
    noise of spectral density ``velocity_psd`` [m^2/s] (turbulence, model error), and the
    Gauss-Markov drive ``sigma_gm^2 (1 - exp(-2 T / tau))`` with its integral into position.

    Parameters
    ----------
    nav : NavInputs
    theta_ref : ndarray, shape (17,)
        Linearization point (units of
        :data:`~flowangles.windbox.airdata_navigation.STATE_UNITS` [3:]).
    noise : ProcessNoise
        The states' Gauss-Markov processes, the inputs' white noise, the velocity noise.
    gps : GpsNoise
        GPS position noise per axis [m], and velocity noise [m/s] (used when given and
        ``nav.gps_vel`` exists).
    block : int
        Step at every block-th fix, the measurements averaged (:func:`average_blocks`).

    Returns
    -------
    ErrorStateSystem
    """
    theta_ref = np.asarray(theta_ref, dtype=float)
    if np.shape(theta_ref) != (NP,):
        raise ValueError(f"theta_ref must have {NP} entries, got shape {np.shape(theta_ref)}")
    tau, sigma_gm, sigma_inputs = noise.tau, noise.sigma_gm, noise.sigma_inputs
    velocity_psd = noise.velocity_psd
    sigma_gps, sigma_gps_velocity = gps.position_m, gps.velocity_mps
    ad = airdata_solution(nav, theta_ref)
    t, v, J = nav.t, ad.velocity, ad.d_theta
    qu = (ad.d_inputs * sigma_inputs**2) @ ad.d_inputs.transpose(0, 2, 1)
    dt = np.diff(t)
    h = 0.5 * dt
    idx = _fixes(nav)
    K = idx.size
    pos_rel = _relative_position(t, v)
    B = _segment_sums(h[:, None, None] * (J[:-1] + J[1:]), idx)            # (K-1, 3, 17)
    q_in = _segment_sums(h[:, None, None] ** 2 * (qu[:-1] + qu[1:]), idx)  # (K-1, 3, 3)
    T = np.diff(t[idx])
    decay = np.exp(-T[:, None] / tau)
    q_gm = sigma_gm**2 * (-np.expm1(-2.0 * T[:, None] / tau))             # (K-1, 17)
    Bt = B * np.exp(-0.5 * T[:, None] / tau)[:, None, :]
    ns = NP + 3
    F = np.zeros((K - 1, ns, ns))
    F[:, :3, :3] = np.eye(3)
    F[:, :3, 3:] = Bt
    F[:, 3:, 3:] = decay[:, :, None] * np.eye(NP)
    Q = np.zeros((K - 1, ns, ns))
    bq = B * q_gm[:, None, :]
    Q[:, :3, :3] = q_in + velocity_psd * T[:, None, None] * np.eye(3) + bq @ B.transpose(
        0, 2, 1) / 3.0
    Q[:, :3, 3:] = 0.5 * bq
    Q[:, 3:, :3] = 0.5 * bq.transpose(0, 2, 1)
    Q[:, 3:, 3:] = q_gm[:, :, None] * np.eye(NP)
    lever = nav.gps_antenna + theta_ref[_ANT]
    omega = nav.omega[idx] if nav.omega is not None else None
    r, dr_db, dr_dd, w, dw_db, dw_dd = antenna_offset(nav.euler[idx], theta_ref[_EUL], lever,
                                                      omega)
    position, antenna = _navigate(nav, pos_rel, idx, r)
    eul, ant = slice(_EUL.start + 3, _EUL.stop + 3), slice(_ANT.start + 3, _ANT.stop + 3)
    Hp = np.zeros((K, 3, ns))
    Hp[:, :, :3] = np.eye(3)
    Hp[:, :, eul] = dr_db
    Hp[:, :, ant] = dr_dd
    z, H = nav.gps[idx] - antenna, Hp
    R = np.broadcast_to(sigma_gps**2 * np.eye(3), (K, 3, 3))
    if sigma_gps_velocity is not None and nav.gps_vel is not None:
        Hv = np.zeros((K, 3, ns))
        Hv[:, :, 3:] = J[idx]
        vel = v[idx]
        if w is not None:
            Hv[:, :, eul] += dw_db
            Hv[:, :, ant] += dw_dd
            vel = vel + w
        z = np.concatenate([z, nav.gps_vel[idx] - vel], axis=1)
        H = np.concatenate([Hp, Hv], axis=1)
        Rv = sigma_gps_velocity**2 * np.eye(3) + qu[idx]
        R = np.zeros((K, 6, 6))
        R[:, :3, :3] = sigma_gps**2 * np.eye(3)
        R[:, 3:, 3:] = Rv
    if block == 1:
        return ErrorStateSystem(t[idx], idx, F, Q, z, H, np.ascontiguousarray(R), position,
                                antenna, ad, theta_ref)
    g, F, Q, z, H, R, cnt = _thin(F, Q, z, H, np.asarray(R), block)
    return ErrorStateSystem(t[idx[g]], idx[g], F, Q, z, H, np.ascontiguousarray(R), position,
                            antenna[g], ad, theta_ref, cnt)

"""Air-data navigation model of the wind-box Kalman filter (paper Eq. 11-12, after Leach and Hui).

The aircraft position is integrated from the air data, as a navigator without an inertial
platform would do it::

    pdyn    = C_p0 + (1 + C_p1) * pdyn_m                                        # Eq. 11
    alpha   = C_A0 + C_A1 (pda - b_pda) / pdyn,  beta = C_B0 + C_B1 (pdb - b_pdb) / pdyn
                                                                         # Eq. 12 [deg]
    V       = a(oat) * M(pdyn, pst)                  (true airspeed, compressible)
    V_b     = V [cos a cos b, sin b, sin a cos b] - omega x r_probe               # c.g., body
    dpos/dt = C_bn(phi - b_phi, theta - b_theta, psi - b_psi) V_b + wind         # NED
    gps     = pos + C_bn (r_antenna + d_antenna)                                 # antenna

True airspeed: with ``pst`` (basic static system, else ``pst_nb``) and ``oat`` recorded, the
corrected dynamic (impact) pressure gives the Mach number through the isentropic subsonic
relation and the speed of sound the true airspeed; the recorded ``vtas`` is then not used.
Without ``oat`` the recorded ``vtas`` is taken as computed from the uncorrected ``pdyn_m`` and
scaled by ``M(pdyn) / M(pdyn_m)`` (with a static pressure) or ``sqrt(pdyn / pdyn_m)`` (the
first-order form, without one).

The 18 error states of the paper (:data:`STATE_NAMES` without ``bias_pda``/``bias_pdb``): the
position errors of the air-data navigation, the wind, C_A0, C_A1, C_B0, C_B1, C_p0, C_p1, the
Euler angle errors (biases: ``phi_measured = phi + b_phi``) and the GPS antenna offset errors
(body axes). Beyond the paper, the zero shifts ``b_pda``, ``b_pdb`` [Pa] of the difference
pressures (Eq. 4's biases; zero in the paper's Eq. 12) are two more states that an estimator
may hold fixed or estimate. All but the position errors are first-order Gauss-Markov
processes; the position errors are driven by the others and by the noise of the recorded
inputs. :func:`flowangles.windbox.error_state.error_state_system` forms the discrete system
between GPS fixes from the velocity and its Jacobians of :func:`airdata_solution` here.
Arrays in, arrays out.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from flowangles.model.delays import delay_signal
from flyby.physics.airdata import mach_from_impact_pressure
from flyby.physics.atmosphere import GAMMA, R_AIR

__all__ = [
    "AirData",
    "INPUT_NAMES",
    "NavInputs",
    "PAPER_STATES",
    "STATE_NAMES",
    "STATE_UNITS",
    "airdata_solution",
    "airspeed_ratio",
    "true_airspeed",
    "antenna_offset",
    "dcm_body_to_ned",
    "gps_fixes",
    "navigation_inputs",
]

DEG = np.pi / 180.0
STATE_NAMES = ("pos_n", "pos_e", "pos_d", "wind_n", "wind_e", "wind_d", "C_A0", "C_A1", "C_B0",
               "C_B1", "C_p0", "C_p1", "bias_pda", "bias_pdb", "bias_phi", "bias_theta",
               "bias_psi", "antenna_x", "antenna_y", "antenna_z")
STATE_UNITS = ("m", "m", "m", "m/s", "m/s", "m/s", "deg", "deg", "deg", "deg", "Pa", "-",
               "Pa", "Pa", "rad", "rad", "rad", "m", "m", "m")
#: The paper's 18 error states (indices into STATE_NAMES).
PAPER_STATES = tuple(i for i, n in enumerate(STATE_NAMES) if n not in ("bias_pda", "bias_pdb"))
INPUT_NAMES = ("pda", "pdb", "pdyn", "vtas", "oat", "phi", "theta", "psi")
NP = len(STATE_NAMES) - 3        # 17 non-position states
_EUL = slice(11, 14)   # Euler angle biases within theta
_REQUIRED = ("t", "phi", "theta", "psi", "vtas", "pda", "pdb", "pdyn")
_GPS = ("gps_n", "gps_e", "gps_d")
_GPSV = ("gps_vn", "gps_ve", "gps_vd")


@dataclass(frozen=True)
class NavInputs:
    """Recorded channels of one wind box, validated, on the data grid of ``N`` samples.

    ``pda``, ``pdb`` and ``pdyn`` are already advanced by their time delays; ``gps`` and
    ``gps_vel`` are NaN where there is no new fix. ``pst``, ``oat``, ``omega`` may be None.
    """

    t: np.ndarray            # (N,) [s]
    euler: np.ndarray        # (N, 3) phi, theta, psi [rad]
    vtas: np.ndarray         # (N,) [m/s]
    pda: np.ndarray          # (N,) [Pa]
    pdb: np.ndarray          # (N,) [Pa]
    pdyn: np.ndarray         # (N,) [Pa]
    pst: np.ndarray | None   # (N,) [Pa]
    oat: np.ndarray | None   # (N,) [K]
    omega: np.ndarray | None  # (N, 3) p, q, r [rad/s]
    gps: np.ndarray          # (N, 3) antenna position, NED [m]
    gps_vel: np.ndarray | None  # (N, 3) [m/s]
    probe_position: np.ndarray  # (3,) body axes [m]
    gps_antenna: np.ndarray     # (3,) body axes [m]


def _vec3(name: str, v) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be 3 finite numbers [m], got {v!r}")
    return a


def navigation_inputs(channels: Mapping[str, np.ndarray], *, gps_antenna_m=(0.0, 0.0, 0.0),
                      probe_position_m=(0.0, 0.0, 0.0), tau_alpha: float = 0.0,
                      tau_beta: float = 0.0, tau_q: float = 0.0,
                      name: str = "maneuver") -> NavInputs:
    """Validate the channels of a wind box and undo the recording delays.

    Parameters
    ----------
    channels : mapping of str to array_like
        Contract names and SI units: ``t, phi, theta, psi, vtas, pda, pdb, pdyn, gps_n, gps_e,
        gps_d`` required; ``pst`` (else ``pst_nb``), ``oat``, ``p, q, r``, ``gps_vn, gps_ve,
        gps_vd`` optional. GPS samples that are NaN, or exactly repeat the previous fix (sample and
        hold), are not new fixes.
    gps_antenna_m, probe_position_m : sequence of 3 float
        GPS antenna and probe tip relative to the c.g., body axes [m].
    tau_alpha, tau_beta, tau_q : float
        Recording delays of ``pda``, ``pdb`` and ``pdyn`` [s] (``y_rec(t) = y(t - tau)``).
    name : str
        Maneuver name for the messages.

    Returns
    -------
    NavInputs
    """
    if not isinstance(channels, Mapping):
        raise ValueError(f"maneuver {name!r}: channels must be a mapping, got {type(channels)}")
    for c in _REQUIRED + _GPS:
        if c not in channels:
            raise ValueError(f"maneuver {name!r}: channel {c!r} is missing; the wind-box "
                             f"analysis needs {', '.join(_REQUIRED + _GPS)}")
    t = np.asarray(channels["t"], dtype=float)
    if t.ndim != 1 or t.size < 10:
        raise ValueError(f"maneuver {name!r}: channel 't' must be 1-D with >= 10 samples, "
                         f"got shape {t.shape}")
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise ValueError(f"maneuver {name!r}: channel 't' must be finite and strictly increasing")

    def get(c, *, finite=True, positive=False):
        a = np.asarray(channels[c], dtype=float)
        if a.shape != t.shape:
            raise ValueError(f"maneuver {name!r}: channel {c!r} has shape {a.shape}, "
                             f"expected {t.shape} like 't'")
        if finite and not np.all(np.isfinite(a)):
            raise ValueError(f"maneuver {name!r}: channel {c!r} has non-finite samples")
        if positive and np.any(a <= 0):
            raise ValueError(f"maneuver {name!r}: channel {c!r} must be positive, got "
                             f"{a[a <= 0][0]:g}")
        return a

    for n_, tau in (("tau_alpha", tau_alpha), ("tau_beta", tau_beta), ("tau_q", tau_q)):
        if not np.isfinite(tau) or abs(tau) > 5.0:
            raise ValueError(f"{n_} must be a finite delay within +-5 s, got {tau!r}")

    def advance(y, tau):
        return y if tau == 0.0 else delay_signal(t, y, -float(tau), method="linear")[0]

    euler = np.stack([get(c) for c in ("phi", "theta", "psi")], axis=1)
    pdyn = advance(get("pdyn", positive=True), tau_q)
    pst = None
    for c in ("pst", "pst_nb"):
        if c in channels:
            pst = get(c, positive=True)
            break
    oat = get("oat", positive=True) if "oat" in channels else None
    omega = None
    if all(c in channels for c in ("p", "q", "r")):
        omega = np.stack([get(c) for c in ("p", "q", "r")], axis=1)
    gps = np.stack([get(c, finite=False) for c in _GPS], axis=1)
    gps_vel = None
    if all(c in channels for c in _GPSV):
        gps_vel = np.stack([get(c, finite=False) for c in _GPSV], axis=1)
    fix = np.all(np.isfinite(gps), axis=1)
    held = np.zeros_like(fix)
    held[1:] = np.all(gps[1:] == gps[:-1], axis=1)
    fix &= ~held
    gps = np.where(fix[:, None], gps, np.nan)
    if gps_vel is not None:
        gps_vel = np.where(fix[:, None], gps_vel, np.nan)
    if fix.sum() < 10:
        raise ValueError(f"maneuver {name!r}: the wind-box analysis needs GPS positions "
                         f"(gps_n, gps_e, gps_d); found {int(fix.sum())} fixes, need >= 10")
    return NavInputs(t=t, euler=euler, vtas=get("vtas", positive=True),
                     pda=advance(get("pda"), tau_alpha), pdb=advance(get("pdb"), tau_beta),
                     pdyn=pdyn, pst=pst, oat=oat, omega=omega, gps=gps, gps_vel=gps_vel,
                     probe_position=_vec3("probe_position_m", probe_position_m),
                     gps_antenna=_vec3("gps_antenna_m", gps_antenna_m))


def dcm_body_to_ned(phi, theta, psi, derivatives: bool = False):
    """Direction cosine matrix from body to NED axes (yaw-pitch-roll sequence).

    Parameters
    ----------
    phi, theta, psi : array_like
        Euler angles [rad], broadcast together.
    derivatives : bool
        Also return the derivatives with respect to the three angles.

    Returns
    -------
    C : ndarray, shape (..., 3, 3)
        ``v_ned = C @ v_body``.
    dC : ndarray, shape (..., 3, 3, 3), only with ``derivatives``
        ``dC[..., i, :, :]`` is the derivative with respect to angle ``i`` (phi, theta, psi).
    """
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    z = np.zeros(np.broadcast(sf, st, sp).shape)

    def mat(rows):
        return np.stack([np.stack(np.broadcast_arrays(*r), axis=-1) for r in rows], axis=-2)

    C = mat([[ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
              [ct * sp, sf * st * sp + cf * cp, cf * st * sp - sf * cp],
              [-st, sf * ct, cf * ct]])
    if not derivatives:
        return C
    d_phi = mat([[z, cf * st * cp + sf * sp, -sf * st * cp + cf * sp],
                 [z, cf * st * sp - sf * cp, -sf * st * sp - cf * cp],
                 [z, cf * ct, -sf * ct]])
    d_theta = mat([[-st * cp, sf * ct * cp, cf * ct * cp],
                   [-st * sp, sf * ct * sp, cf * ct * sp],
                   [-ct, -sf * st, -cf * st]])
    d_psi = mat([[-ct * sp, -sf * st * sp - cf * cp, -cf * st * sp + sf * cp],
                 [ct * cp, sf * st * cp - cf * sp, cf * st * cp + sf * sp],
                 [z, z, z]])
    return C, np.stack([d_phi, d_theta, d_psi], axis=-3)


def airspeed_ratio(pdyn, pdyn_m, pst=None):
    """Factor from the recorded to the corrected true airspeed, with its derivatives.

    Parameters
    ----------
    pdyn : array_like
        Corrected dynamic (impact) pressure, Eq. 11 [Pa].
    pdyn_m : array_like
        Recorded dynamic pressure [Pa].
    pst : array_like, optional
        Static pressure [Pa]: compressible ratio of Mach numbers (subsonic); without it the
        incompressible ``sqrt(pdyn / pdyn_m)``.

    Returns
    -------
    ratio, d_pdyn, d_pdyn_m : ndarray
        ``V / vtas`` [-] and its derivatives with respect to ``pdyn`` and ``pdyn_m`` [1/Pa].
    """
    pdyn = np.asarray(pdyn, dtype=float)
    pdyn_m = np.asarray(pdyn_m, dtype=float)
    if np.any(pdyn <= 0):
        raise ValueError(f"corrected dynamic pressure must be positive, got {pdyn.min():g} Pa "
                         "(C_p0, C_p1 out of range)")
    if pst is None:
        r = np.sqrt(pdyn / pdyn_m)
        return r, 0.5 * r / pdyn, -0.5 * r / pdyn_m
    pst = np.asarray(pst, dtype=float)
    mc = mach_from_impact_pressure(pdyn, pst)
    mm = mach_from_impact_pressure(pdyn_m, pst)
    if np.any(np.maximum(mc, mm) >= 1.0):
        raise ValueError("the wind-box air-data navigation is subsonic; got Mach "
                         f"{float(np.max(np.maximum(mc, mm))):.3f}")

    def dmach(qc, m):  # M^2 = 2/(g-1) ((1 + qc/p)^((g-1)/g) - 1)
        return (1.0 + qc / pst) ** (-1.0 / GAMMA) / (GAMMA * m * pst)

    r = mc / mm
    return r, dmach(pdyn, mc) / mm, -r * dmach(pdyn_m, mm) / mm


def true_airspeed(pdyn, pdyn_m, vtas, pst=None, oat=None):
    """True airspeed for the air-data navigation, with its derivatives.

    Parameters
    ----------
    pdyn : ndarray
        Corrected dynamic (impact) pressure, Eq. 11 [Pa].
    pdyn_m, vtas : ndarray
        Recorded dynamic pressure [Pa] and true airspeed of the air data computer [m/s].
    pst, oat : ndarray, optional
        Static pressure [Pa] and static temperature [K]. With both: ``a(oat) M(pdyn, pst)``
        (``vtas`` unused); otherwise ``vtas`` times :func:`airspeed_ratio`.

    Returns
    -------
    V, d_pdyn, d_pdyn_m, d_vtas, d_oat : ndarray
        [m/s] and its derivatives [m/s/Pa, m/s/Pa, -, m/s/K].
    """
    if pst is not None and oat is not None:
        if np.any(pdyn <= 0):
            raise ValueError(f"corrected dynamic pressure must be positive, got "
                             f"{np.min(pdyn):g} Pa (C_p0, C_p1 out of range)")
        m = mach_from_impact_pressure(pdyn, pst)
        if np.any(m >= 1.0):
            raise ValueError("the wind-box air-data navigation is subsonic; got Mach "
                             f"{float(np.max(m)):.3f}")
        a = np.sqrt(GAMMA * R_AIR * oat)
        dm = (1.0 + pdyn / pst) ** (-1.0 / GAMMA) / (GAMMA * m * pst)
        z = np.zeros_like(m)
        return a * m, a * dm, z, z, 0.5 * a * m / oat
    r, d_pc, d_pm = airspeed_ratio(pdyn, pdyn_m, pst)
    return vtas * r, vtas * d_pc, vtas * d_pm, r, np.zeros_like(r)


@dataclass(frozen=True)
class AirData:
    """Air-data solution at every sample for one value of the 17 parameters.

    ``velocity`` is the c.g. velocity over ground, NED [m/s]; ``d_theta`` (N, 3, 17) its
    Jacobian with respect to ``theta`` (:data:`STATE_NAMES` [3:]); ``d_inputs`` (N, 3, 8) that
    with respect to the recorded :data:`INPUT_NAMES`. ``alpha``, ``beta`` at the probe [rad].
    """

    pdyn: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    vtas: np.ndarray
    velocity: np.ndarray
    d_theta: np.ndarray | None
    d_inputs: np.ndarray | None


def airdata_solution(nav: NavInputs, theta: np.ndarray, jacobians: bool = True) -> AirData:
    """Velocity over ground from the air data (Eq. 11-12), attitude and wind.

    Parameters
    ----------
    nav : NavInputs
    theta : ndarray, shape (17,)
        wind_n, wind_e, wind_d [m/s], C_A0, C_A1, C_B0, C_B1 [deg], C_p0 [Pa], C_p1 [-],
        bias_pda, bias_pdb [Pa], bias_phi, bias_theta, bias_psi [rad], antenna offset
        errors [m] (the order of ``STATE_NAMES[3:]``).
    jacobians : bool
        Also form the analytic Jacobians.

    Returns
    -------
    AirData
    """
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (NP,):
        raise ValueError(f"theta must have {NP} entries, got shape {theta.shape}")
    wind, (ca0, ca1, cb0, cb1, cp0, cp1), (bpa, bpb) = theta[:3], theta[3:9], theta[9:11]
    bias = theta[_EUL]
    pm = nav.pdyn
    pc = cp0 + (1.0 + cp1) * pm                                   # Eq. 11
    ra, rb = (nav.pda - bpa) / pc, (nav.pdb - bpb) / pc
    a, b = DEG * (ca0 + ca1 * ra), DEG * (cb0 + cb1 * rb)          # Eq. 12
    V, dv_pc, dv_pm, dv_vtas, dv_oat = true_airspeed(pc, pm, nav.vtas, nav.pst, nav.oat)
    sa, ca, sb, cb = np.sin(a), np.cos(a), np.sin(b), np.cos(b)
    unit = np.stack([ca * cb, sb, sa * cb], axis=1)
    vb = V[:, None] * unit
    if nav.omega is not None:
        vb = vb - np.cross(nav.omega, nav.probe_position)
    e = nav.euler - bias
    if not jacobians:
        C = dcm_body_to_ned(e[:, 0], e[:, 1], e[:, 2])
        v = np.einsum("nij,nj->ni", C, vb) + wind
        return AirData(pc, a, b, V, v, None, None)
    C, dC = dcm_body_to_ned(e[:, 0], e[:, 1], e[:, 2], derivatives=True)
    v = np.einsum("nij,nj->ni", C, vb) + wind
    va = V[:, None] * np.stack([-sa * cb, 0.0 * sa, ca * cb], axis=1)      # d V_b / d alpha
    vbt = V[:, None] * np.stack([-ca * sb, cb, -sa * sb], axis=1)          # d V_b / d beta
    d_pc = (va * (-DEG * ca1 * ra / pc)[:, None] + vbt * (-DEG * cb1 * rb / pc)[:, None]
            + unit * dv_pc[:, None])
    da_pd, db_pd = va * (DEG * ca1 / pc)[:, None], vbt * (DEG * cb1 / pc)[:, None]
    jb = np.stack([va * DEG, va * (DEG * ra)[:, None], vbt * DEG, vbt * (DEG * rb)[:, None],
                   d_pc, d_pc * pm[:, None], -da_pd, -db_pd], axis=2)      # (N, 3, 8) body
    de = np.einsum("nkij,nj->nik", dC, vb)                                  # d v / d euler
    n = nav.t.size
    J = np.zeros((n, 3, NP))
    J[:, :, :3] = np.eye(3)
    J[:, :, 3:11] = np.einsum("nij,njk->nik", C, jb)
    J[:, :, _EUL] = -de
    ju = np.stack([da_pd, db_pd, d_pc * (1.0 + cp1) + unit * dv_pm[:, None],
                   unit * dv_vtas[:, None], unit * dv_oat[:, None]], axis=2)
    Ju = np.concatenate([np.einsum("nij,njk->nik", C, ju), de], axis=2)
    return AirData(pc, a, b, V, v, J, Ju)


def antenna_offset(euler: np.ndarray, bias: np.ndarray, lever: np.ndarray,
                   omega: np.ndarray | None = None):
    """GPS antenna position (and velocity) relative to the c.g., NED, with Jacobians.

    Parameters
    ----------
    euler : ndarray, shape (K, 3)
        Recorded Euler angles [rad].
    bias : ndarray, shape (3,)
        Euler angle biases [rad].
    lever : ndarray, shape (3,)
        Antenna position relative to the c.g., body axes, offset errors included [m].
    omega : ndarray, shape (K, 3), optional
        Body rates [rad/s] for the velocity terms.

    Returns
    -------
    r, dr_dbias, dr_dlever : ndarray, shapes (K, 3), (K, 3, 3), (K, 3, 3)
    v, dv_dbias, dv_dlever : ndarray or None
        ``C_bn (omega x lever)`` and its Jacobians (None without ``omega``).
    """
    e = euler - bias
    C, dC = dcm_body_to_ned(e[:, 0], e[:, 1], e[:, 2], derivatives=True)
    r = C @ lever
    dr_db = -np.einsum("nkij,j->nik", dC, lever)
    if omega is None:
        return r, dr_db, C, None, None, None
    w = np.cross(omega, lever)
    v = np.einsum("nij,nj->ni", C, w)
    dv_db = -np.einsum("nkij,nj->nik", dC, w)
    skew = np.zeros((omega.shape[0], 3, 3))
    skew[:, 0, 1], skew[:, 0, 2], skew[:, 1, 2] = -omega[:, 2], omega[:, 1], -omega[:, 0]
    skew[:, 1, 0], skew[:, 2, 0], skew[:, 2, 1] = omega[:, 2], -omega[:, 1], omega[:, 0]
    return r, dr_db, C, v, dv_db, C @ skew


def gps_fixes(channels: Mapping[str, np.ndarray], gps_time: np.ndarray | None = None,
              name: str = "maneuver") -> dict[str, np.ndarray]:
    """The channels with GPS only at its fixes (NaN between them).

    Parameters
    ----------
    channels : mapping of str to ndarray
        Flight data (contract names, SI) with ``t`` and the GPS channels.
    gps_time : ndarray, optional
        Time of the fix each sample holds [s] (a recorder that holds GPS between fixes writes
        it). Each new fix is put on the sample nearest its time; without it, a sample that
        repeats the previous one exactly is taken as held.
    name : str
        Maneuver name for messages.

    Returns
    -------
    dict
        A copy of `channels` with ``gps_*`` NaN except at the fixes.
    """
    out = {k: np.array(v, dtype=float) for k, v in channels.items()}
    if gps_time is None:
        return out
    t = out["t"]
    gt = np.asarray(gps_time, dtype=float)
    if gt.shape != t.shape:
        raise ValueError(f"maneuver {name!r}: column 'gps_time' has shape {gt.shape}, "
                         f"expected {t.shape} like 't'")
    ok = np.isfinite(gt)
    new = ok.copy()
    new[1:] &= gt[1:] != gt[:-1]
    src = np.flatnonzero(new)
    dst = np.clip(np.searchsorted(t, gt[src]), 1, t.size - 1)
    dst = np.where(np.abs(t[dst - 1] - gt[src]) <= np.abs(t[dst] - gt[src]), dst - 1, dst)
    for c in _GPS + _GPSV:
        if c in out:
            held = np.full(t.size, np.nan)
            held[dst] = out[c][src]
            out[c] = held
    return out

"""Rigid-body flight mechanics of an ATTAS-like twin jet: 6-DOF equations, aerodynamics, trim.

The aircraft is of the VFW 614 class (about 18 t, wing area 64 m^2, span 21.5 m) with a linear
aerodynamic model in the usual non-dimensional derivatives, a Prandtl-Glauert factor on the
lift and pitching-moment slopes, flap-dependent CL0, CD0 and Cm0 (flaps 14, 5, 1 and clean
= -6 deg), and a thrust force along the body x axis. Flat, non-rotating Earth; constant wind
and body-axis gusts enter through the air-relative velocity.

State vector (12), per row of an ``(n, 12)`` array::

    u, v, w    velocity over ground in body axes [m/s]
    p, q, r    body angular rates [rad/s]
    phi, theta, psi   Euler angles [rad]
    x_n, y_e   position north and east of an arbitrary origin [m]
    h          altitude above mean sea level [m], the altitude of the paper's Eq. 1

Controls (4): elevator, aileron, rudder [rad] and total thrust [N]. Sign conventions: a
positive elevator pitches nose down, a positive aileron rolls right wing down, a positive
rudder yaws nose left (increasing sideslip).

The equations are written once, in :func:`rigid_body`, on columns: numpy arrays for a batch
of maneuvers (:func:`evaluate`), or Python floats for one maneuver (much faster than numpy on
tiny arrays). :func:`trim` and :func:`linearize` (with :func:`modes`: short period, phugoid,
Dutch roll, roll and spiral) are built on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

import flyby.physics.atmosphere as isa
from flowangles.simulation.aircraft_data import AircraftParams, AirMass, Atmosphere

__all__ = [
    "STATES", "CONTROLS", "ALPHA_MAX", "SCALAR_MATH", "AircraftParams", "AirMass", "Atmosphere",
    "Aux", "SteadyFlight", "TrimResult", "Mode", "rigid_body", "evaluate", "derivatives", "trim",
    "linearize", "modes", "dcm_body_from_ned",
]

STATES = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "x_n", "y_e", "h")
CONTROLS = ("de", "da", "dr", "thrust")
_IX = {name: i for i, name in enumerate(STATES)}
ALPHA_MAX = 0.25   # end of the linear lift range (about 14 deg) a trim may use [rad]


@dataclass(frozen=True)
class Aux:
    """By-products of :func:`evaluate` (each ``(n,)`` unless noted)."""

    v_air: NDArray            # (n, 3) air-relative velocity, body axes [m/s]
    vtas: NDArray             # true airspeed [m/s]
    alpha: NDArray            # angle of attack at the c.g. [rad]
    beta: NDArray             # sideslip [rad]
    specific_force: NDArray   # (n, 3) at the c.g., body axes [m/s^2]
    omega_dot: NDArray        # (n, 3) angular accelerations [rad/s^2]
    pressure: NDArray         # static pressure [Pa]
    temperature: NDArray      # [K]
    density: NDArray          # [kg/m^3]
    mach: NDArray             # [-]
    qbar: NDArray             # 0.5 rho V^2 [Pa]
    controls: NDArray         # (n, 4)


class _ScalarMath:
    """The few functions :func:`rigid_body` needs, on Python floats (for tiny batches)."""

    sin, cos, sqrt, arctan2, arcsin = math.sin, math.cos, math.sqrt, math.atan2, math.asin
    minimum, maximum = staticmethod(min), staticmethod(max)


SCALAR_MATH = _ScalarMath()
_EXPONENT = -isa.G0 / (isa.R_AIR * isa.LAPSE)   # 5.25588 of Eq. 1


def dcm_body_from_ned(phi: ArrayLike, theta: ArrayLike, psi: ArrayLike) -> NDArray:
    """Direction cosine matrix (..., 3, 3) from NED to body axes (yaw-pitch-roll sequence)."""
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(psi), np.cos(psi)
    return np.stack([
        np.stack([ct * cp, ct * sp, -st], axis=-1),
        np.stack([sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct], axis=-1),
        np.stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct], axis=-1),
    ], axis=-2)


def rigid_body(m, x, controller, flaps, air: AirMass, P: AircraftParams,
               with_aux: bool = False):
    """The equations of motion on columns: the one implementation of the model.

    Parameters
    ----------
    m : module-like
        ``numpy`` (columns are arrays, vectorized over a batch) or :data:`SCALAR_MATH`
        (columns are Python floats: faster for one or two maneuvers).
    x : sequence of 12 columns
        The states (module docstring).
    controller : callable ``(m, x, vtas, beta, hdot) -> (de, da, dr, thrust)``
        Controls [rad, N] from the states and air data (a pilot model or constants).
    flaps : column
        Flap setting [deg].
    air : AirMass
        The atmosphere, the wind and the gust (columns like `x`).
    P : AircraftParams
    with_aux : bool
        Also return the by-products as a dict.

    Returns
    -------
    xd : tuple of 12 columns
        State derivatives.
    aux : dict or None
    """
    u, v, w, p, q, r, phi, theta, psi, _, _, h = x
    atm, wind, gust = air.atm, air.wind, air.gust
    sf, cf, st, ct = m.sin(phi), m.cos(phi), m.sin(theta), m.cos(theta)
    sp, cp = m.sin(psi), m.cos(psi)
    sfst, cfst = sf * st, cf * st
    l11, l12, l13 = ct * cp, ct * sp, -st
    l21, l22, l23 = sfst * cp - cf * sp, sfst * sp + cf * cp, sf * ct
    l31, l32, l33 = cfst * cp + sf * sp, cfst * sp - sf * cp, cf * ct
    ua, va, wa = u, v, w
    if wind is not None:
        wn, we, wd = wind
        ua = u - (l11 * wn + l12 * we + l13 * wd)
        va = v - (l21 * wn + l22 * we + l23 * wd)
        wa = w - (l31 * wn + l32 * we + l33 * wd)
    if gust is not None:
        ua, va, wa = ua - gust[0], va - gust[1], wa - gust[2]
    vt = m.sqrt(ua * ua + va * va + wa * wa)
    alpha = m.arctan2(wa, ua)
    beta = m.arcsin(va / vt)
    hdot = -(l13 * u + l23 * v + l33 * w)
    de, da, dr, thrust = controller(m, x, vt, beta, hdot)

    temp = atm.t0 + isa.LAPSE * h
    pst = atm.qnh * (temp * (1.0 / atm.t0)) ** _EXPONENT  # Eq. 1
    rho = pst / (isa.R_AIR * temp)
    mach = vt / m.sqrt((isa.GAMMA * isa.R_AIR) * temp)
    qs = (0.5 * P.wing_area) * rho * vt * vt
    a_eff = alpha / m.sqrt(1.0 - mach * mach) if P.mach_correction else alpha
    half_v = 0.5 / vt
    ph, qh, rh = p * (P.span * half_v), q * (P.chord * half_v), r * (P.span * half_v)
    dflap = flaps - P.flap_clean_deg
    cl = (P.lift_0 + P.lift_flap * dflap + P.lift_alpha * a_eff + P.lift_q * qh
          + P.lift_de * de)
    cd = P.drag_0 + P.drag_flap * dflap + P.drag_k * cl * cl + P.drag_beta2 * beta * beta
    cm = (P.pitch_0 + P.pitch_flap * dflap + P.pitch_alpha * a_eff + P.pitch_q * qh
          + P.pitch_de * de)
    cy = P.side_beta * beta + P.side_p * ph + P.side_r * rh + P.side_dr * dr
    croll = (P.roll_beta * beta + P.roll_p * ph + P.roll_r * rh + P.roll_da * da
             + P.roll_dr * dr)
    cyaw = P.yaw_beta * beta + P.yaw_p * ph + P.yaw_r * rh + P.yaw_da * da + P.yaw_dr * dr

    sa, ca = m.sin(alpha), m.cos(alpha)
    qsm = qs * (1.0 / P.mass)
    fx = qsm * (cl * sa - cd * ca) + thrust * (1.0 / P.mass)
    fy = qsm * cy
    fz = -qsm * (cl * ca + cd * sa)
    qsb = qs * P.span
    roll_m, yaw_m = qsb * croll, qsb * cyaw
    pitch_m = qs * P.chord * cm + P.thrust_z * thrust

    g = isa.G0
    ixx, iyy, izz, ixz = P.ixx, P.iyy, P.izz, P.ixz
    gam = ixx * izz - ixz * ixz
    c1 = ((iyy - izz) * izz - ixz * ixz) / gam
    c2 = (ixx - iyy + izz) * ixz / gam
    c8 = (ixx * (ixx - iyy) + ixz * ixz) / gam
    qsr = q * sf + r * cf
    xd = (r * v - q * w - g * st + fx,
          p * w - r * u + g * ct * sf + fy,
          q * u - p * v + g * ct * cf + fz,
          (c1 * r + c2 * p) * q + (izz / gam) * roll_m + (ixz / gam) * yaw_m,
          ((izz - ixx) / iyy) * p * r - (ixz / iyy) * (p * p - r * r) + pitch_m * (1.0 / iyy),
          (c8 * p - c2 * r) * q + (ixz / gam) * roll_m + (ixx / gam) * yaw_m,
          p + qsr * (st / ct),
          q * cf - r * sf,
          qsr / ct,
          l11 * u + l21 * v + l31 * w,
          l12 * u + l22 * v + l32 * w,
          hdot)
    if not with_aux:
        return xd, None
    aux = {"v_air": (ua, va, wa), "vtas": vt, "alpha": alpha, "beta": beta,
           "specific_force": (fx, fy, fz), "omega_dot": xd[3:6], "pressure": pst,
           "temperature": temp, "density": rho, "mach": mach, "qbar": qs / P.wing_area,
           "controls": (de, da, dr, thrust)}
    return xd, aux


def _cols(a: NDArray | None):
    return None if a is None else tuple(a[:, i] for i in range(a.shape[1]))


def evaluate(x: NDArray, controls, flaps_deg: NDArray, wind_ned: NDArray | None,
             gust_body: NDArray | None, atm: Atmosphere, params: AircraftParams,
             with_aux: bool = True) -> tuple[NDArray, Aux | None]:
    """Vectorized :func:`rigid_body` on arrays: derivatives (n, 12) and by-products.

    `controls` is an (n, 4) array or a controller callable (see :func:`rigid_body`);
    `wind_ned`, `gust_body` are (n, 3) or None; `flaps_deg` is (n,).
    """
    if callable(controls):
        controller = controls
    else:
        cc = _cols(np.asarray(controls, dtype=float))

        def controller(m, xx, vt, beta, hdot):
            return cc

    xd_cols, aux = rigid_body(np, _cols(x), controller, flaps_deg,
                              AirMass(atm, _cols(wind_ned), _cols(gust_body)), params, with_aux)
    xd = np.empty_like(x)
    for i, col in enumerate(xd_cols):
        xd[:, i] = col
    if not with_aux:
        return xd, None
    n = x.shape[0]

    def stack(cols):
        return np.column_stack([np.broadcast_to(c, (n,)) for c in cols])

    return xd, Aux(stack(aux["v_air"]), aux["vtas"], aux["alpha"], aux["beta"],
                   stack(aux["specific_force"]), stack(aux["omega_dot"]), aux["pressure"],
                   aux["temperature"], aux["density"], aux["mach"], aux["qbar"],
                   stack(aux["controls"]))


def derivatives(x: ArrayLike, controls: ArrayLike, flaps_deg: ArrayLike = -6.0,
                wind_ned: ArrayLike | None = None, atm: Atmosphere | None = None,
                params: AircraftParams | None = None) -> NDArray:
    """Open-loop state derivative for states `x` (n, 12) or (12,) and `controls` (n, 4) or (4,)."""
    x = np.asarray(x, dtype=float)
    scalar = x.ndim == 1
    x2 = np.atleast_2d(x)
    if x2.shape[1] != 12:
        raise ValueError(f"x must have 12 states per row, got shape {x.shape}")
    n = x2.shape[0]
    c = np.broadcast_to(np.asarray(controls, dtype=float), (n, 4))
    f = np.broadcast_to(np.asarray(flaps_deg, dtype=float), (n,))
    wind = None if wind_ned is None else np.broadcast_to(np.asarray(wind_ned, dtype=float),
                                                         (n, 3))
    xd, _ = evaluate(x2, c, f, wind, None, atm or Atmosphere(), params or AircraftParams(),
                     with_aux=False)
    return xd[0] if scalar else xd


@dataclass(frozen=True)
class TrimResult:
    """Trimmed states and controls, and the largest residual acceleration."""

    state: NDArray        # (n, 12) or (12,)
    controls: NDArray     # (n, 4) or (4,)
    alpha: NDArray        # [rad]
    beta: NDArray         # [rad]
    residual: NDArray     # max |d(u,v,w,p,q,r)/dt| of the trimmed state [m/s^2, rad/s^2]
    success: bool
    message: str = field(default="")
    ok: NDArray | None = None   # per-condition success (bool array, or bool for one)


@dataclass(frozen=True)
class SteadyFlight:
    """A steady straight flight to trim for; every field broadcasts (a batch of conditions).

    Attributes
    ----------
    vtas : array_like
        True airspeed [m/s].
    h : array_like
        Altitude [m].
    flaps_deg : array_like
        Flap setting [deg].
    gamma, beta, psi : array_like
        Flight-path angle, sideslip and heading [rad].
    """

    vtas: ArrayLike
    h: ArrayLike
    flaps_deg: ArrayLike = -6.0
    gamma: ArrayLike = 0.0
    beta: ArrayLike = 0.0
    psi: ArrayLike = 0.0


def _state_from_trim(z, vtas, beta, h, psi, wind):
    alpha, theta, phi = z[:, 0], z[:, 1], z[:, 2]
    n = z.shape[0]
    x = np.zeros((n, 12))
    v_air = np.stack([vtas * np.cos(alpha) * np.cos(beta), vtas * np.sin(beta),
                      vtas * np.sin(alpha) * np.cos(beta)], axis=1)
    x[:, 6], x[:, 7], x[:, 8], x[:, 11] = phi, theta, psi, h
    dcm = dcm_body_from_ned(phi, theta, psi)
    x[:, 0:3] = v_air + np.einsum("nij,nj->ni", dcm, wind)
    return x


def trim(flight: SteadyFlight, *, wind_ned: ArrayLike | None = None,
         atm: Atmosphere | None = None, params: AircraftParams | None = None,
         tol: float = 1e-10, max_iter: int = 40) -> TrimResult:
    """The trim of `flight`: its true airspeed [m/s], altitude [m], flaps, flight-path angle
    and sideslip [rad], vectorized over its broadcast fields, in the wind `wind_ned` [m/s].

    Newton iteration on (alpha, theta, phi, de, da, dr, thrust) for zero body accelerations
    and the climb rate ``vtas * sin(gamma)``; the Jacobian by finite differences.

    Examples
    --------
    >>> tr = trim(SteadyFlight(120.0, 3000.0))
    >>> tr.success, round(float(np.degrees(tr.alpha)), 2)
    (True, 1.92)
    """
    atm = atm or Atmosphere()
    params = params or AircraftParams()
    f = flight
    arrays = np.broadcast_arrays(*(np.asarray(a, dtype=float) for a in
                                   (f.vtas, f.h, f.flaps_deg, f.gamma, f.beta, f.psi)))
    scalar = arrays[0].ndim == 0
    vt, hh, fl, gm, bt, ps = (np.atleast_1d(a).ravel() for a in arrays)
    for name, arr, lo, hi in (("vtas", vt, 30.0, 300.0), ("h", hh, -500.0, 12000.0),
                              ("flaps_deg", fl, -10.0, 40.0), ("gamma", gm, -0.3, 0.3),
                              ("beta", bt, -0.35, 0.35)):
        if not np.all(np.isfinite(arr)) or np.any(arr < lo) or np.any(arr > hi):
            raise ValueError(f"trim: {name} must be within [{lo}, {hi}], got {arr}")
    n = vt.size
    wind = np.zeros((n, 3)) if wind_ned is None else np.broadcast_to(
        np.asarray(wind_ned, dtype=float), (n, 3)).copy()
    rho = atm.pressure(hh) / (isa.R_AIR * atm.temperature(hh))
    cl = params.mass * isa.G0 / (0.5 * rho * vt ** 2 * params.wing_area)
    a0 = (cl - params.lift_0 - params.lift_flap * (fl - params.flap_clean_deg)) / params.lift_alpha
    drag = 0.5 * rho * vt ** 2 * params.wing_area * (params.drag_0 + params.drag_k * cl ** 2)
    z = np.stack([a0, a0 + gm, np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                  drag + params.mass * isa.G0 * np.sin(gm)], axis=1)
    scale = np.array([1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-6, 1e-2])

    def residual(zz):
        x = _state_from_trim(zz, vt, bt, hh, ps, wind)
        c = zz[:, 3:7]
        xd = derivatives(x, c, fl, wind, atm, params)
        return np.concatenate([xd[:, 0:6], (xd[:, 11] - vt * np.sin(gm))[:, None]], axis=1)

    res = residual(z)
    for _ in range(max_iter):
        jac = np.empty((n, 7, 7))
        for j in range(7):
            dz = np.zeros(7)
            dz[j] = scale[j]
            jac[:, :, j] = (residual(z + dz) - residual(z - dz)) / (2 * scale[j])
        z = z - np.linalg.solve(jac, res[:, :, None])[:, :, 0]
        res = residual(z)
        if np.max(np.abs(res)) < tol:
            break
    x = _state_from_trim(z, vt, bt, hh, ps, wind)
    worst = np.max(np.abs(res[:, :6]), axis=1)
    rows = ((worst < 1e-6) & np.all(np.abs(z[:, 3:6]) < 0.45, axis=1)
            & (z[:, 6] >= 0) & (z[:, 6] <= params.thrust_max) & (np.abs(z[:, 0]) < ALPHA_MAX))
    ok = bool(np.all(rows))
    msg = ("trimmed" if ok else "trim failed: residual, angle of attack (linear range), "
           "surface or thrust limit exceeded")
    if scalar:
        return TrimResult(x[0], z[0, 3:7], z[0, 0], bt[0], worst[0], ok, msg, bool(rows[0]))
    return TrimResult(x, z[:, 3:7], z[:, 0], bt, worst, ok, msg, rows)


def linearize(x0: ArrayLike, controls0: ArrayLike, flaps_deg: float = -6.0,
              wind_ned: ArrayLike | None = None, atm: Atmosphere | None = None,
              params: AircraftParams | None = None) -> tuple[NDArray, NDArray]:
    """Jacobians ``A = df/dx`` (12, 12) and ``B = df/dc`` (12, 4) by central differences."""
    x0 = np.asarray(x0, dtype=float)
    c0 = np.asarray(controls0, dtype=float)
    if x0.shape != (12,) or c0.shape != (4,):
        raise ValueError(f"linearize: x0 must be (12,) and controls0 (4,), got {x0.shape}, "
                         f"{c0.shape}")
    hx = np.array([1e-4] * 3 + [1e-5] * 3 + [1e-6] * 3 + [1e-2] * 3)
    hc = np.array([1e-6, 1e-6, 1e-6, 1e-1])
    xs = np.concatenate([x0 + np.diag(hx), x0 - np.diag(hx), np.tile(x0, (8, 1))])
    cs = np.concatenate([np.tile(c0, (24, 1)), c0 + np.diag(hc), c0 - np.diag(hc)])
    f = derivatives(xs, cs, flaps_deg, wind_ned, atm, params)
    a = ((f[0:12] - f[12:24]) / (2 * hx[:, None])).T
    b = ((f[24:28] - f[28:32]) / (2 * hc[:, None])).T
    return a, b


@dataclass(frozen=True)
class Mode:
    """An eigenmode: `name`, eigenvalue [1/s], natural frequency [Hz], damping ratio [-],
    time constant [s] (real modes; ``inf`` for oscillatory ones)."""

    name: str
    eigenvalue: complex
    frequency_hz: float
    damping: float
    time_constant: float


_LONG = [_IX[s] for s in ("u", "w", "q", "theta")]
_LAT = [_IX[s] for s in ("v", "p", "r", "phi")]


def modes(a: NDArray) -> dict[str, Mode]:
    """Classify the eigenmodes of a 12-state `a` from :func:`linearize`.

    Longitudinal (u, w, q, theta) and lateral (v, p, r, phi) subsystems are treated apart
    (their coupling is zero in symmetric flight): the faster longitudinal pair is the short
    period, the slower the phugoid; the lateral pair is the Dutch roll, the fastest real root
    the roll mode and the slowest the spiral.
    """
    a = np.asarray(a, dtype=float)
    if a.shape != (12, 12):
        raise ValueError(f"modes: a must be (12, 12), got {a.shape}")
    out: dict[str, Mode] = {}

    def mk(name, lam):
        wn = abs(lam)
        zeta = -lam.real / wn if wn > 0 else 1.0
        tc = -1.0 / lam.real if abs(lam.imag) < 1e-9 and lam.real != 0 else np.inf
        return Mode(name, complex(lam), wn / (2 * np.pi), float(zeta), float(tc))

    lon = np.linalg.eigvals(a[np.ix_(_LONG, _LONG)])
    pairs = sorted([lam for lam in lon if lam.imag > 1e-9], key=abs)
    if len(pairs) == 2:
        out["phugoid"], out["short_period"] = mk("phugoid", pairs[0]), mk("short_period", pairs[1])
    lat = np.linalg.eigvals(a[np.ix_(_LAT, _LAT)])
    osc = [lam for lam in lat if lam.imag > 1e-9]
    real = sorted([lam for lam in lat if abs(lam.imag) <= 1e-9], key=abs)
    if osc:
        out["dutch_roll"] = mk("dutch_roll", osc[0])
    if len(real) == 2:
        out["spiral"], out["roll"] = mk("spiral", real[0]), mk("roll", real[1])
    return out

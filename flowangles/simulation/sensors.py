"""Sensor models of the flight-test instrumentation: what the recorder writes, given the truth.

* IMU at an offset from the c.g.: specific force ``f + omega_dot x r + omega x (omega x r)``
  and rates, with scale factor, bias and noise; attitude angles with bias and noise.
* Five-hole probe on the noseboom at ``r_probe``: local velocity ``V + omega x r_probe``,
  local flow angles with upwash/sidewash factors and misalignment, impact pressure at the
  probe, and the difference pressures of the paper's Eq. 5::

      pda(t) = K_alpha(M) * pdyn(t - tau_q) * alpha_deg(t - tau_alpha) + bias_pda + noise

  with an optional first-order lag and quantization; ``pdb`` likewise with beta.
* Vanes (instead of or beside the probe, at its position): ``f * angle + c * other angle +
  bias`` of the local angles (a vane on the side of the fuselage turns with the cross flow),
  delayed, and through their own first-order lag (integrated on the true flight between the
  samples, not the calibration model's recursion).
* Static sources: noseboom ``pst_nb = p + c0 + c1 V + c2 V^2`` (V the calibrated airspeed,
  the paper's quadratic position error) and the basic system ``pst`` with a small error;
  ``pdyn = ptot - pst_nb`` of the probe system; air data computer Mach, true airspeed,
  static temperature and pressure altitude.
* Radio altimeter (antenna offset) and GPS antenna position and velocity (lever arm, noise,
  lower rate: each fix held until the next, its time in the ``gps_time`` column).

Each effect has its size in :class:`SensorEffects`; zero switches it off. Noise comes from
one random stream per channel (``streams(name)``), so switching one effect leaves the noise
of every other channel unchanged.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, fields, replace

import numpy as np
from numpy.typing import NDArray
from scipy.signal import lfilter

from flowangles.simulation.aircraft import dcm_body_from_ned
from flyby.physics.airdata import (
    cas_from_impact_pressure,
    impact_pressure_from_mach,
    mach_from_impact_pressure,
    tas_from_mach,
)
from flyby.physics.atmosphere import G0, GAMMA, R_AIR, pressure_altitude

__all__ = ["SensorEffects", "TrueSample", "k_of_mach", "position_error", "probe_flow",
           "record", "VANE_MODES"]

VANE_MODES = ("none", "add", "replace")
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class SensorEffects:
    """Every sensor effect of the simulation with its size (SI units, radians).

    Defaults are the paper's findings (K, biases, delays) and the noise of a flight-test
    instrumentation. ``*_error`` positions are declared minus true (a lever-arm error).
    """

    noise: bool = True                  # master switch of all noise
    quantization: bool = True           # master switch of all quantization
    # five-hole probe (Eq. 4/5)
    k_alpha_per_deg: tuple[float, ...] = (0.0819, 0.0819, 0.0781)
    k_alpha_mach: tuple[float, ...] = (0.0, 0.5, 0.6)
    k_beta_per_deg: tuple[float, ...] = (0.0819,)
    k_beta_mach: tuple[float, ...] = (0.0,)
    bias_pda: float = 131.0             # [Pa]
    bias_pdb: float = 200.0             # [Pa]
    tau_alpha: float = 0.13             # [s]
    tau_beta: float = 0.13
    tau_q: float = 0.05
    tau_pdyn: float = 0.0
    lag_alpha: float = 0.0              # first-order lag time constants [s]
    lag_beta: float = 0.0
    noise_pda: float = 3.0              # [Pa]
    noise_pdb: float = 3.0
    noise_pdyn: float = 2.0
    noise_ptot: float = 4.0
    noise_pst_nb: float = 4.0
    lsb_difference: float = 0.25        # quantization of pda, pdb, pdyn [Pa]
    lsb_pressure: float = 1.0           # quantization of ptot, pst, pst_nb [Pa]
    misalignment_alpha: float = 0.0     # [rad]
    misalignment_beta: float = 0.0
    upwash: float = 0.0                 # alpha_local = (1 + upwash) alpha + misalignment
    sidewash: float = 0.0
    probe_position: Vec3 = (8.6, 0.0, 0.5)          # true, from the c.g. [m]
    probe_position_error: Vec3 = (0.0, 0.0, 0.0)    # declared - true [m]
    # static sources, air data computer
    dp_noseboom: Vec3 = (-10.0, 0.25, 0.0085)       # c0 [Pa], c1 [Pa s/m], c2 [Pa s^2/m^2]
    dp_basic: Vec3 = (1.0, 0.0, 2.0e-4)
    static_port_position: Vec3 = (3.0, 0.0, 0.6)    # basic static ports from the c.g. [m]
    noise_pst: float = 3.0              # [Pa]
    noise_qc_adc: float = 3.0           # [Pa]
    noise_oat: float = 0.1              # [K]
    bias_oat: float = 0.0               # [K]
    # inertial sensors and attitude
    imu_position: Vec3 = (0.3, 0.0, 0.1)
    imu_position_error: Vec3 = (0.0, 0.0, 0.0)
    bias_accel: Vec3 = (0.03, -0.02, 0.04)          # [m/s^2]
    bias_gyro: Vec3 = (0.0, 0.0, 0.0)               # [rad/s]
    scale_accel: Vec3 = (0.0, 0.0, 0.0)             # measured = (1 + s) * true + bias
    scale_gyro: Vec3 = (0.0, 0.0, 0.0)
    noise_accel: float = 0.015          # [m/s^2]
    noise_gyro: float = 5.0e-4          # [rad/s]
    noise_attitude: float = 5.0e-4      # [rad]
    bias_attitude: Vec3 = (0.0, 0.0, 0.0)
    tau_attitude: Vec3 = (0.0, 0.0, 0.0)            # delays of phi, theta, psi [s]
    # radio altimeter, GPS
    radalt_position: Vec3 = (2.0, 0.0, 1.4)
    noise_radalt: float = 0.3           # [m]
    gps_antenna: Vec3 = (1.5, 0.0, -2.0)
    gps_antenna_error: Vec3 = (0.0, 0.0, 0.0)
    gps_rate: float = 5.0               # [Hz]
    noise_gps_position: float = 0.5     # [m]
    noise_gps_velocity: float = 0.05    # [m/s]
    tau_gps: float = 0.0                # [s]
    # vanes (alpha, beta channels): none | add | replace (replace drops pda, pdb)
    vanes: str = "none"
    vane_f_alpha: float = 1.0
    vane_f_beta: float = 1.0
    vane_bias_alpha: float = 0.0        # [rad]
    vane_bias_beta: float = 0.0
    noise_vane: float = 5.0e-4          # [rad]
    tau_vane: float = 0.0               # [s], both vanes
    tau_vane_alpha: float = 0.0         # [s], added to tau_vane for the alpha vane (< 0: leads)
    tau_vane_beta: float = 0.0          # [s], added to tau_vane for the beta vane
    # installation of vanes on the side of the fuselage (at probe_position): the cross flow
    # turns them, alpha_m = f_alpha alpha + c_alpha_beta beta + bias (local angles), and each
    # vane follows the flow with its own first-order lag (time constant [s])
    vane_c_alpha_beta: float = 0.0
    vane_c_beta_alpha: float = 0.0
    lag_vane_alpha: float = 0.0
    lag_vane_beta: float = 0.0
    vane_position: Vec3 | None = None   # true, from the c.g. [m]; None: at probe_position

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("noise", "quantization"):
                if not isinstance(v, bool):
                    raise ValueError(f"SensorEffects.{f.name} must be True or False, got {v!r}")
                continue
            if f.name == "vanes":
                if v not in VANE_MODES:
                    raise ValueError(f"SensorEffects.vanes must be one of {VANE_MODES}, got {v!r}")
                continue
            if f.name == "vane_position":
                if v is not None and (np.shape(v) != (3,) or not np.all(np.isfinite(v))):
                    raise ValueError(f"SensorEffects.vane_position must be None or 3 finite "
                                     f"values, got {v!r}")
                continue
            arr = np.atleast_1d(np.asarray(v, dtype=float))
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"SensorEffects.{f.name} must be finite, got {v!r}")
            if isinstance(f.default, tuple) and f.name.startswith(
                    ("probe", "dp_", "imu", "bias_", "scale", "radalt", "gps_ant", "tau_att")):
                if len(arr) != 3:
                    raise ValueError(f"SensorEffects.{f.name} needs 3 values, got {v!r}")
            # a recording clock may run early: these delays may be negative (the signal leads)
            leads = f.name in ("tau_vane_alpha", "tau_vane_beta", "tau_attitude")
            if (f.name.startswith(("noise_", "tau_", "lag_", "lsb_")) and not leads
                    and np.any(arr < 0)):
                raise ValueError(f"SensorEffects.{f.name} must be >= 0, got {v!r}")
        for k, m in (("alpha", self.k_alpha_mach), ("beta", self.k_beta_mach)):
            vals = getattr(self, f"k_{k}_per_deg")
            if len(vals) != len(m) or not vals:
                raise ValueError(f"SensorEffects: k_{k}_per_deg and k_{k}_mach need the same "
                                 f"non-zero length, got {len(vals)} and {len(m)}")
            if np.any(np.diff(m) <= 0) or min(vals) <= 0:
                raise ValueError(f"SensorEffects: k_{k}_mach must increase and k_{k}_per_deg be "
                                 f"positive, got {m} and {vals}")
        if self.gps_rate <= 0:
            raise ValueError(f"SensorEffects.gps_rate must be positive, got {self.gps_rate!r}")

    @classmethod
    def ideal(cls, **changes) -> SensorEffects:
        """Perfect sensors: no noise, quantization, bias, delay, lag, scale factor, position
        error or misalignment (the K law and the sensor positions stay); `changes` on top."""
        zero = {f.name: (0.0,) * 3 if isinstance(f.default, tuple) and len(f.default) == 3
                else 0.0 for f in fields(cls)
                if f.name.startswith(("bias_", "tau_", "lag_", "misalign", "scale_", "dp_"))
                or f.name in ("upwash", "sidewash") or f.name.endswith("_error")}
        zero.pop("dp_noseboom")
        zero.pop("dp_basic")
        base = replace(cls(), noise=False, quantization=False, dp_noseboom=(0.0, 0.0, 0.0),
                       dp_basic=(0.0, 0.0, 0.0), **zero)
        return replace(base, **changes)

    def declared(self, name: str) -> NDArray:
        """Declared position (what campaign.toml states) of ``probe``, ``imu``, ``gps`` or
        ``vane`` (the vanes': the probe's where they sit at it)."""
        vane = self.probe_position if self.vane_position is None else self.vane_position
        true, err = {"probe": (self.probe_position, self.probe_position_error),
                     "vane": (vane, (0.0, 0.0, 0.0)),
                     "imu": (self.imu_position, self.imu_position_error),
                     "gps": (self.gps_antenna, self.gps_antenna_error)}[name]
        return np.asarray(true, dtype=float) + np.asarray(err, dtype=float)


def k_of_mach(k_per_deg, mach_knots, mach) -> NDArray:
    """Sensitivity K [1/deg] at Mach `mach`: piecewise linear in the knots, held outside."""
    if len(k_per_deg) == 1:
        return np.full(np.shape(mach), float(k_per_deg[0]))
    return np.interp(mach, mach_knots, k_per_deg)


def position_error(coeffs, vcas) -> NDArray:
    """Static-pressure position error ``c0 + c1 V + c2 V^2`` [Pa] at calibrated airspeed [m/s]."""
    c0, c1, c2 = coeffs
    return c0 + c1 * vcas + c2 * vcas * vcas


@dataclass(frozen=True)
class TrueSample:
    """The true flight condition at a set of times (arrays of leading size n)."""

    t: NDArray            # local time [s]
    x: NDArray            # (n, 12) states (see flowangles.simulation.aircraft)
    v_air: NDArray        # (n, 3) air-relative velocity at the c.g., body axes [m/s]
    specific_force: NDArray   # (n, 3) at the c.g. [m/s^2]
    omega_dot: NDArray    # (n, 3) [rad/s^2]
    pressure: NDArray     # static pressure [Pa]
    temperature: NDArray  # [K]
    mach: NDArray
    vtas: NDArray | None = None       # true airspeed at the c.g. [m/s]
    alpha: NDArray | None = None      # flow angles at the c.g. [rad]
    beta: NDArray | None = None
    controls: NDArray | None = None   # (n, 4) elevator, aileron, rudder [rad], thrust [N]


def probe_flow(s: TrueSample, r_probe, eff: SensorEffects) -> dict[str, NDArray]:
    """Local flow at the probe: angles [rad] (with upwash, misalignment), impact pressure [Pa]."""
    v = s.v_air + np.cross(s.x[:, 3:6], np.asarray(r_probe, dtype=float))
    speed = np.linalg.norm(v, axis=1)
    alpha = np.arctan2(v[:, 2], v[:, 0])
    beta = np.arcsin(v[:, 1] / speed)
    mach_p = speed / np.sqrt(GAMMA * R_AIR * s.temperature)
    return {"alpha": (1.0 + eff.upwash) * alpha + eff.misalignment_alpha,
            "beta": (1.0 + eff.sidewash) * beta + eff.misalignment_beta,
            "qc": impact_pressure_from_mach(mach_p, s.pressure)}


def _lag(y: NDArray, tc: float, dt: float) -> NDArray:
    """First-order lag of time constant `tc` [s], started in steady state."""
    if tc <= 0:
        return y
    a = np.exp(-dt / tc)
    out, _ = lfilter([1 - a], [1, -a], y, zi=[a * y[0]])
    return out


def _hydrostatic(s: TrueSample, r_body) -> NDArray:
    """Static pressure at body point `r_body` minus that at the c.g. [Pa]: ``rho g`` times
    how far below the c.g. the point is (the down component of the body vector)."""
    r = np.asarray(r_body, dtype=float)
    phi, theta = s.x[:, 6], s.x[:, 7]
    down = (-np.sin(theta) * r[0] + np.sin(phi) * np.cos(theta) * r[1]
            + np.cos(phi) * np.cos(theta) * r[2])
    return s.pressure / (R_AIR * s.temperature) * G0 * down


def record(truth_at: Callable[[NDArray], TrueSample], t: NDArray, eff: SensorEffects,
           streams: Callable[[str], np.random.Generator], *, gps: bool, radalt: bool,
           ground_elevation: float = 0.0, gps_origin=(0.0, 0.0)) -> dict[str, NDArray]:
    """The recorded channels (contract names, SI) of one maneuver at local times `t` [s].

    `truth_at(tq)` gives the true condition at any local times (those before ``t[0]`` are the
    trimmed flight before the maneuver). `streams(name)` gives the noise generator of a
    channel. Time is returned local; the caller shifts it to the flight-data clock.
    """
    n = t.size
    dt = float(t[1] - t[0])

    def noise(name: str, sigma: float, shape=(n,)) -> NDArray:
        if not eff.noise or sigma == 0:
            return np.zeros(shape)
        return streams(name).normal(0.0, sigma, shape)

    def quant(y, lsb):
        return np.round(y / lsb) * lsb if eff.quantization and lsb > 0 else y

    def at(tau: float) -> TrueSample:
        # before t[0] the aircraft flew trimmed: the first sample's condition holds
        return s0 if tau == 0 else truth_at(np.maximum(t - tau, t[0]))

    s0 = truth_at(t)
    x = s0.x
    out: dict[str, NDArray] = {"t": t.copy()}
    # IMU (true position) with scale factor, bias, noise
    r = np.asarray(eff.imu_position, dtype=float)
    om = x[:, 3:6]
    acc = s0.specific_force + np.cross(s0.omega_dot, r) + np.cross(om, np.cross(om, r))
    for i, ch in enumerate(("ax", "ay", "az")):
        out[ch] = ((1 + eff.scale_accel[i]) * acc[:, i] + eff.bias_accel[i]
                   + noise(ch, eff.noise_accel))
    for i, ch in enumerate(("p", "q", "r")):
        out[ch] = (1 + eff.scale_gyro[i]) * om[:, i] + eff.bias_gyro[i] + noise(ch, eff.noise_gyro)
    for i, ch in enumerate(("phi", "theta", "psi")):
        xa = x if eff.tau_attitude[i] == 0 else at(eff.tau_attitude[i]).x
        out[ch] = xa[:, 6 + i] + eff.bias_attitude[i] + noise(ch, eff.noise_attitude)
    # basic static system and air data computer; each source senses the free-stream static
    # pressure at its own height (hydrostatic offset from the c.g. through the attitude)
    qc_cg = impact_pressure_from_mach(s0.mach, s0.pressure)
    vcas = cas_from_impact_pressure(qc_cg)
    p_port = s0.pressure + _hydrostatic(s0, eff.static_port_position)
    pst = quant(p_port + position_error(eff.dp_basic, vcas) + noise("pst", eff.noise_pst),
                eff.lsb_pressure)
    qc_adc = np.maximum(qc_cg + noise("qc_adc", eff.noise_qc_adc), 1.0)
    out["oat"] = s0.temperature + eff.bias_oat + noise("oat", eff.noise_oat)
    out["mach"] = mach_from_impact_pressure(qc_adc, pst)
    out["vtas"] = tas_from_mach(out["mach"], out["oat"])
    out["pst"] = pst
    out["h"] = pressure_altitude(pst)
    # five-hole probe (true position)
    rp = np.asarray(eff.probe_position, dtype=float)
    flow0 = probe_flow(s0, rp, eff)
    dp_nb = position_error(eff.dp_noseboom, vcas)
    p_probe = s0.pressure + _hydrostatic(s0, rp)
    out["ptot"] = quant(p_probe + flow0["qc"] + noise("ptot", eff.noise_ptot),
                        eff.lsb_pressure)
    out["pst_nb"] = quant(p_probe + dp_nb + noise("pst_nb", eff.noise_pst_nb),
                          eff.lsb_pressure)
    if eff.tau_pdyn:
        sd = at(eff.tau_pdyn)
        vcas_d = cas_from_impact_pressure(impact_pressure_from_mach(sd.mach, sd.pressure))
        pdyn_true = probe_flow(sd, rp, eff)["qc"] - position_error(eff.dp_noseboom, vcas_d)
    else:
        pdyn_true = flow0["qc"] - dp_nb
    out["pdyn"] = quant(pdyn_true + noise("pdyn", eff.noise_pdyn), eff.lsb_difference)
    sq = at(eff.tau_q)
    flow_q = flow0 if sq is s0 else probe_flow(sq, rp, eff)
    for ang, tau, lag, bias, sig in (("alpha", eff.tau_alpha, eff.lag_alpha, eff.bias_pda,
                                      eff.noise_pda),
                                     ("beta", eff.tau_beta, eff.lag_beta, eff.bias_pdb,
                                      eff.noise_pdb)):
        sa = at(tau)
        flow_a = flow0 if sa is s0 else probe_flow(sa, rp, eff)
        k = k_of_mach(getattr(eff, f"k_{ang}_per_deg"), getattr(eff, f"k_{ang}_mach"), sq.mach)
        pd = _lag(k * flow_q["qc"] * np.degrees(flow_a[ang]), lag, dt)  # Eq. 5
        name = "pda" if ang == "alpha" else "pdb"
        out[name] = quant(pd + bias + noise(name, sig), eff.lsb_difference)
    if eff.vanes != "none":
        rv = rp if eff.vane_position is None else np.asarray(eff.vane_position, dtype=float)
        for ang, extra in (("alpha", eff.tau_vane_alpha), ("beta", eff.tau_vane_beta)):
            tau_v, lag_v = eff.tau_vane + extra, getattr(eff, f"lag_vane_{ang}")
            if lag_v > 0:
                vane = _lagged_vane(truth_at, t, tau_v, lag_v, ang, rv, eff)
            else:
                sv = at(tau_v)
                same = sv is s0 and rv is rp
                vane = _vane_reading(flow0 if same else probe_flow(sv, rv, eff), ang, eff)
            out[ang] = vane + noise(f"vane_{ang}", eff.noise_vane)
        if eff.vanes == "replace":
            del out["pda"], out["pdb"]
    if radalt:
        ra = np.asarray(eff.radalt_position, dtype=float)
        dcm = _dcm(x)
        down = np.einsum("nji,j->ni", dcm, ra)[:, 2]
        out["h_rad"] = x[:, 11] - ground_elevation - down + noise("h_rad", eff.noise_radalt)
    if gps:
        out.update(_gps(at(eff.tau_gps), t, eff, noise, gps_origin))
    return out


def _vane_reading(flow: dict, ang: str, eff: SensorEffects) -> NDArray:
    """What a vane on the side of the fuselage points to: its scale factor times the local
    angle, plus the cross-coupling with the other local angle, plus its bias [rad]."""
    other = "beta" if ang == "alpha" else "alpha"
    c = eff.vane_c_alpha_beta if ang == "alpha" else eff.vane_c_beta_alpha
    return (getattr(eff, f"vane_f_{ang}") * flow[ang] + c * flow[other]
            + getattr(eff, f"vane_bias_{ang}"))


def _lagged_vane(truth_at, t: NDArray, tau: float, tc: float, ang: str, rp,
                 eff: SensorEffects, substeps: int = 10) -> NDArray:
    """The vane reading through its first-order lag ``tc dy/dt = u - y``: RK4 on the true
    flight at ``substeps`` steps a sample (the input at every step and midpoint from the
    flight itself, delayed by `tau`; trimmed before the first sample, in steady state)."""
    h = float(t[1] - t[0]) / substeps
    n_steps = (t.size - 1) * substeps
    grid = t[0] + 0.5 * h * np.arange(2 * n_steps + 1)
    u = _vane_reading(probe_flow(truth_at(np.maximum(grid - tau, t[0])), rp, eff), ang, eff)
    y = np.empty(n_steps + 1)
    y[0] = u[0]
    for k in range(n_steps):
        u0, um, u1, yk = u[2 * k], u[2 * k + 1], u[2 * k + 2], y[k]
        k1 = (u0 - yk) / tc
        k2 = (um - yk - 0.5 * h * k1) / tc
        k3 = (um - yk - 0.5 * h * k2) / tc
        k4 = (u1 - yk - h * k3) / tc
        y[k + 1] = yk + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y[::substeps]


def _dcm(x: NDArray) -> NDArray:
    return dcm_body_from_ned(x[:, 6], x[:, 7], x[:, 8])


def _gps(s: TrueSample, t: NDArray, eff: SensorEffects, noise, origin) -> dict[str, NDArray]:
    """GPS antenna position/velocity (NED), fixes at `gps_rate` held until the next."""
    x = s.x
    dcm_t = np.transpose(_dcm(x), (0, 2, 1))
    ra = np.asarray(eff.gps_antenna, dtype=float)
    pos = np.stack([x[:, 9] - origin[0], x[:, 10] - origin[1], -x[:, 11]], axis=1)
    pos = pos + np.einsum("nij,j->ni", dcm_t, ra)
    vel = np.einsum("nij,nj->ni", dcm_t, x[:, 0:3] + np.cross(x[:, 3:6], ra))
    n = t.size
    period = 1.0 / eff.gps_rate
    fix = np.floor((t - t[0]) / period + 1e-9)
    idx = np.searchsorted(t - t[0], fix * period - 1e-9)  # first sample of each fix period
    idx = np.minimum(idx, n - 1)
    out = {}
    for i, ax in enumerate("ned"):
        out[f"gps_{ax}"] = (pos[:, i] + noise(f"gps_{ax}", eff.noise_gps_position))[idx]
        out[f"gps_v{ax}"] = (vel[:, i] + noise(f"gps_v{ax}", eff.noise_gps_velocity))[idx]
    out["gps_time"] = t[idx]
    return out

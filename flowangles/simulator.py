"""The flight-test simulator: a synthetic ATTAS campaign with every true value known.

:func:`build_campaign` trims the aircraft of :mod:`flowangles.aircraft` at each maneuver's
condition, flies the pilot programs of :mod:`flowangles.pilot_inputs` (all maneuvers of a
batch integrated together, fixed-step RK4 on arrays of shape (n_maneuvers, 12); batches of
a few long maneuvers run the same model on floats, row by row, which is faster), and records
them through the sensors of :mod:`flowangles.sensors`. Between integration steps the states
come from cubic Hermite interpolation with the exact state derivatives, so delayed signals
``y(t - tau)`` are evaluated from the flight itself, not from interpolated records.

The default campaign follows the paper: 32 dynamic maneuvers (elevator 3-2-1-1, rudder and
aileron doublets) at FL90/160/240 over Mach 0.25-0.6, flaps 14 and clean; six steady-heading
sideslips up to +/-10 deg; two level acceleration/deceleration runs; two wind boxes of about
700 s at 8000 and 16000 ft with GPS; the 16 tower flybys of Table 1 at 150 ft.
Randomness (input amplitudes, flyby deviations, noise, turbulence) comes from one stream per
effect and maneuver of ``numpy.random.default_rng(SeedSequence([seed, key, index]))``.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flowangles import pilot_inputs as pi
from flowangles.aircraft import (
    SCALAR_MATH,
    AircraftParams,
    Atmosphere,
    dcm_body_from_ned,
    evaluate,
    rigid_body,
    trim,
)
from flowangles.sensors import SensorEffects, TrueSample, record
from flowangles.turbulence import dryden_gusts, turbulence_sigma
from flyby.airdata import impact_pressure_from_cas, mach_from_impact_pressure, tas_from_mach
from flyby.atmosphere import G0, R_AIR, isa_pressure

__all__ = [
    "KINDS", "FT", "KT", "ManeuverSpec", "SimulationConfig", "SimulatedManeuver", "PhotoTruth",
    "Campaign", "default_campaign", "simulate_maneuvers", "build_campaign", "photo_truth",
    "flight_condition", "runway_from_ned", "rng_stream", "DYNAMIC_TABLE", "SIDESLIP_TABLE",
    "ACCEL_TABLE", "WINDBOX_TABLE", "FLYBY_TABLE", "NOSE_TIP", "REFERENCE_STATION",
    "SCALAR_BATCH",
]

KINDS = ("dynamic", "sideslip", "accel", "windbox", "flyby")
FT = 0.3048
KT = 1852.0 / 3600.0
NOSE_TIP = np.array([6.6, 0.0, 0.5])   # nose tip from the c.g., body axes [m]
REFERENCE_STATION = 6.0                # reported point, aft of the nose tip on the axis [m]

# Dynamic maneuvers (flight level, KIAS, flaps): Mach 0.25 to 0.6 (paper Fig. 10 and 12).
DYNAMIC_TABLE = (
    [(90, k, 14) for k in (140, 155, 170)] + [(90, k, -6) for k in (180, 200, 220, 240, 260)]
    + [(160, k, 14) for k in (140, 160, 175)]
    + [(160, k, -6) for k in (180, 195, 210, 225, 240, 250, 260)]
    + [(240, k, 14) for k in (150, 165)]
    + [(240, k, -6) for k in (170, 185, 200, 205, 210, 220, 230, 235, 240, 245, 250, 255)])
SIDESLIP_TABLE = [(90, 160, 14, 5.0), (90, 200, -6, 10.0), (160, 180, -6, 8.0),
                  (160, 220, -6, 6.0), (240, 200, -6, 7.0), (240, 240, -6, 5.0)]
ACCEL_TABLE = [(90, 170, -6, 240), (160, 180, -6, 250)]        # FL, KIAS from, flaps, KIAS to
WINDBOX_TABLE = [(8000.0, 200.0), (16000.0, 200.0)]            # ft, KIAS
FLYBY_TABLE = ([(14, k) for k in (120, 140, 160, 190)] + [(5, k) for k in (130, 150, 180, 210)]
               + [(1, k) for k in (140, 170, 200, 240)] + [(-6, k) for k in (145, 170, 200, 240)])


@dataclass(frozen=True)
class ManeuverSpec:
    """One maneuver to fly: `kind` (:data:`KINDS`), condition, duration [s], heading [deg],
    constant wind (speed [m/s], from [deg]), start on the flight-data clock [s], and program
    parameters (`params`, see :func:`_program`)."""

    name: str
    kind: str
    pressure_altitude_ft: float
    kias: float
    flaps_deg: float = -6.0
    duration: float = 55.0
    heading_deg: float = 0.0
    wind_speed: float = 0.0
    wind_from_deg: float = 0.0
    start_time: float = 0.0
    height_agl_ft: float = 150.0
    params: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"ManeuverSpec {self.name!r}: kind must be one of {KINDS}, "
                             f"got {self.kind!r}")
        if not 5.0 <= self.duration <= 3600.0:
            raise ValueError(f"ManeuverSpec {self.name!r}: duration must be 5-3600 s, got "
                             f"{self.duration!r}")
        if not 90.0 <= self.kias <= 320.0:
            raise ValueError(f"ManeuverSpec {self.name!r}: kias must be 90-320 kt, got "
                             f"{self.kias!r}")

    @property
    def wind_ned(self) -> NDArray:
        """Air-mass velocity over ground, NED [m/s] (wind *from* `wind_from_deg`)."""
        a = np.radians(self.wind_from_deg)
        return -self.wind_speed * np.array([np.cos(a), np.sin(a), 0.0])


@dataclass(frozen=True)
class SimulationConfig:
    """Everything the simulation depends on; see ``flowangles simulate --help``."""

    seed: int = 2003
    effects: SensorEffects = field(default_factory=SensorEffects)
    aircraft: AircraftParams = field(default_factory=AircraftParams)
    qnh_hpa: float = 1012.0
    t0_degc: float = 18.0
    turbulence: str | float = "none"
    rate_hz: float = 50.0
    windbox_rate_hz: float = 20.0
    dt_integration: float = 0.04
    windbox_dt_integration: float = 0.1
    maneuver_wind: tuple[float, float] = (0.0, 0.0)     # speed [m/s], from [deg]
    windbox_wind: tuple[float, float] = (8.0, 240.0)
    flyby_wind: tuple[float, float] = (3.0, 250.0)
    gps_all: bool = False
    runway_elevation: float = 83.0
    runway_heading_deg: float = 260.0
    tower_barometer_bias_hpa: float = 0.0
    n_dynamic: int | None = None       # number of dynamic maneuvers (None: 32, or 2 if small)
    small: bool = False
    clock_start: float = 36000.0

    def __post_init__(self) -> None:
        if not isinstance(self.seed, int) or isinstance(self.seed, bool) or self.seed < 0:
            raise ValueError(f"SimulationConfig.seed must be an integer >= 0, got {self.seed!r}")
        turbulence_sigma(self.turbulence)
        for name in ("rate_hz", "windbox_rate_hz"):
            if not 1.0 <= getattr(self, name) <= 1000.0:
                raise ValueError(f"SimulationConfig.{name} must be 1-1000 Hz, got "
                                 f"{getattr(self, name)!r}")
        for name in ("dt_integration", "windbox_dt_integration"):
            if not 1e-3 <= getattr(self, name) <= 0.2:
                raise ValueError(f"SimulationConfig.{name} must be 0.001-0.2 s, got "
                                 f"{getattr(self, name)!r}")
        if self.n_dynamic is not None and (not isinstance(self.n_dynamic, int)
                                           or not 0 <= self.n_dynamic <= 200):
            raise ValueError(f"SimulationConfig.n_dynamic must be an integer 0-200, got "
                             f"{self.n_dynamic!r}")
        Atmosphere(self.qnh_hpa * 100.0, self.t0_degc + 273.15)

    @property
    def atmosphere(self) -> Atmosphere:
        return Atmosphere(self.qnh_hpa * 100.0, self.t0_degc + 273.15)


def rng_stream(seed: int, key: str, index: int = 0) -> np.random.Generator:
    """The random stream of effect `key` for maneuver `index` (independent of all others)."""
    return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(key.encode()), index]))


def flight_condition(spec: ManeuverSpec, atm: Atmosphere, elevation: float
                     ) -> tuple[float, float, float]:
    """Altitude [m], true airspeed [m/s] and Mach of `spec` (KIAS taken as CAS)."""
    if spec.kind == "flyby":
        h = elevation + spec.height_agl_ft * FT
        p = float(atm.pressure(h))
    else:
        p = float(isa_pressure(spec.pressure_altitude_ft * FT))
        h = float(atm.height(p))
    mach = float(mach_from_impact_pressure(impact_pressure_from_cas(spec.kias * KT), p))
    return h, float(tas_from_mach(mach, float(atm.temperature(h)))), mach


def runway_from_ned(heading: float) -> NDArray:
    """Rotation (3, 3) from NED to the runway frame (x along `heading` [rad], y left, z up)."""
    c, s = np.cos(heading), np.sin(heading)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def _dynamic_amplitudes(spec: ManeuverSpec, config: SimulationConfig,
                        rng: np.random.Generator) -> dict[str, float]:
    """Input amplitudes [deg] for about +/-4 deg of alpha and sideslip, the alpha excursion
    cut to +/-0.7 g of load factor at high dynamic pressure."""
    atm, params = config.atmosphere, config.aircraft
    h, vt, mach = flight_condition(spec, atm, config.runway_elevation)
    qbar = 0.5 * float(atm.pressure(h)) / (R_AIR * float(atm.temperature(h))) * vt * vt
    cl_alpha = params.lift_alpha / np.sqrt(1.0 - mach * mach)
    d_alpha = min(4.0, np.degrees(0.7 * params.mass * G0 / (qbar * params.wing_area)
                                  / cl_alpha))
    sign = rng.choice([-1.0, 1.0], size=3)
    scale = rng.uniform(0.85, 1.15, size=3)
    return {"de_deg": float(sign[0] * scale[0] * d_alpha / 1.2),
            "dr_deg": float(sign[1] * scale[1] * 2.7), "da_deg": float(sign[2] * scale[2] * 2.5)}


def default_campaign(config: SimulationConfig) -> list[ManeuverSpec]:
    """The maneuver list of the campaign (``config.small``: 2 dynamic, 1 sideslip, 1 accel,
    1 short wind box, 2 flybys, all short). ``config.n_dynamic`` dynamic maneuvers are spread
    over :data:`DYNAMIC_TABLE` (more than 32 repeat its conditions with new inputs)."""
    rng = rng_stream(config.seed, "design")
    specs: list[ManeuverSpec] = []
    clock = config.clock_start
    small = config.small
    mw, bw, fw = config.maneuver_wind, config.windbox_wind, config.flyby_wind
    n_dyn = config.n_dynamic if config.n_dynamic is not None else 2 if small else 32
    idx = np.linspace(0, len(DYNAMIC_TABLE) - 1, n_dyn).round().astype(int) if n_dyn <= len(
        DYNAMIC_TABLE) else np.arange(n_dyn) % len(DYNAMIC_TABLE)
    if small and config.n_dynamic is None:
        idx = np.array([4, 27])    # FL90 200 KIAS and FL240 235 KIAS
    for k, j in enumerate(idx):
        fl, kias, flaps = DYNAMIC_TABLE[j]
        dur = 30.0 if small else 55.0
        spec = ManeuverSpec(f"dyn_{k + 1:02d}", "dynamic", fl * 100.0, kias, flaps, dur,
                            float(rng.uniform(-180, 180)), *mw, clock)
        params = {**_dynamic_amplitudes(spec, config, rng),
                  "t_rudder": 14.0 if small else 24.0, "t_aileron": 22.0 if small else 40.0}
        specs.append(replace(spec, params=params))
        clock += dur + 90.0
    for k, (fl, kias, flaps, beta) in enumerate(SIDESLIP_TABLE[:1] if small else SIDESLIP_TABLE):
        params = {"beta_deg": beta, "build": 8.0 if small else 12.0, "hold": 6.0 if small else 12.0}
        dur = 5 + 4 * params["build"] + 2 * params["hold"] + 12
        specs.append(ManeuverSpec(f"ssl_{k + 1:02d}", "sideslip", fl * 100.0, kias, flaps, dur,
                                  float(rng.uniform(-180, 180)), *mw, clock, params=params))
        clock += dur + 120.0
    for k, (fl, kias, flaps, kias_to) in enumerate(ACCEL_TABLE[:1] if small else ACCEL_TABLE):
        params = {"kias_to": float(kias_to), "t_up": 25.0 if small else 40.0,
                  "t_down": 25.0 if small else 45.0}
        dur = 5 + params["t_up"] + 15 + params["t_down"] + 15
        specs.append(ManeuverSpec(f"acc_{k + 1:02d}", "accel", fl * 100.0, kias, flaps, dur,
                                  float(rng.uniform(-180, 180)), *mw, clock, params=params))
        clock += dur + 120.0
    for k, (alt, kias) in enumerate(WINDBOX_TABLE[:1] if small else WINDBOX_TABLE):
        params = {"turn_rate": 2.5 if small else 2.0, "dv": 15.0, "beta_deg": 6.0,
                  "leg_s": 40.0 if small else 105.0}
        _, dur = pi.windbox_program(100.0, 0.0, turn_rate_deg=params["turn_rate"],
                                    leg_s=params["leg_s"])
        specs.append(ManeuverSpec(f"wbx_{k + 1:02d}", "windbox", alt, kias, -6.0, dur, -135.0,
                                  *bw, clock, params=params))
        clock += dur + 300.0
    for k, (flaps, kias) in enumerate(FLYBY_TABLE[::8] if small else FLYBY_TABLE):
        params = {"y_offset": float(rng.normal(0.0, 3.0)), "dh": float(rng.normal(0.0, 1.0)),
                  "y_wander": float(rng.uniform(0.5, 2.0)),
                  "h_wander": float(rng.uniform(0.3, 1.0)),
                  "phase": float(rng.uniform(0, 2 * np.pi)),
                  "dh0_ft": float(rng.normal(0.0, 6.0)), "shot_east": float(rng.uniform(-.25, .25)),
                  "shot_west": float(rng.uniform(-0.25, 0.25))}
        specs.append(ManeuverSpec(f"pass{k + 1:02d}", "flyby", 0.0, kias, flaps, 40.0,
                                  config.runway_heading_deg, *fw, clock,
                                  150.0 + params["dh0_ft"], params=params))
        clock += 40.0 + 240.0
    return specs


def _wrap_deg(a: float) -> float:
    return (a + 180.0) % 360.0 - 180.0


@dataclass
class _Batch:
    """Maneuvers integrated together: constants (n, ...) and the state grid."""

    specs: list[ManeuverSpec]
    programs: list[pi.Program]
    x0: NDArray
    base: NDArray
    gains: NDArray
    flaps: NDArray
    wind: NDArray
    trim_refs: NDArray
    dt: float
    n_steps: int
    gusts: NDArray | None = None      # (2 N + 1, n, 3) on the half-step grid
    X: NDArray | None = None          # (N + 1, n, 12)
    XD: NDArray | None = None


def _program(spec: ManeuverSpec, vtas: float, h: float, psi: float, atm: Atmosphere,
             elevation: float) -> pi.Program:
    p = spec.params
    if spec.kind == "dynamic":
        keys = ("de_deg", "dr_deg", "da_deg", "dt_unit", "t_elevator", "t_rudder", "t_aileron")
        return pi.dynamic_program(**{k: p[k] for k in keys if k in p})
    if spec.kind == "sideslip":
        return pi.sideslip_program(p.get("beta_deg", 5.0), build=p.get("build", 12.0),
                                   hold=p.get("hold", 12.0))
    if spec.kind == "accel":
        to = replace(spec, kias=p.get("kias_to", spec.kias + 60.0))
        dv = flight_condition(to, atm, elevation)[1] - vtas
        return pi.accel_program(vtas, dv, t_up=p.get("t_up", 40.0), t_down=p.get("t_down", 45.0))
    if spec.kind == "windbox":
        return pi.windbox_program(vtas, psi, p.get("dv", 15.0), p.get("beta_deg", 6.0),
                                  p.get("turn_rate", 2.0), leg_s=p.get("leg_s", 105.0))[0]
    return pi.flyby_program(h, psi, p.get("y_offset", 0.0), p.get("dh", 0.0), spec.duration,
                            p.get("y_wander", 0.0), p.get("h_wander", 0.0), p.get("phase", 0.0))


def _prepare(specs: list[ManeuverSpec], config: SimulationConfig, dt: float) -> _Batch:
    atm, params = config.atmosphere, config.aircraft
    cond = np.array([flight_condition(s, atm, config.runway_elevation) for s in specs])
    track = np.radians([_wrap_deg(s.heading_deg) for s in specs])
    wind = np.array([s.wind_ned for s in specs])
    # flybys crab into the wind to hold the runway track; the others hold their heading
    w_right = -wind[:, 0] * np.sin(track) + wind[:, 1] * np.cos(track)
    crab = np.array([s.kind == "flyby" for s in specs]) * np.arcsin(w_right / cond[:, 1])
    psi = track - crab
    flaps = np.array([s.flaps_deg for s in specs], dtype=float)
    tr = trim(cond[:, 1], cond[:, 0], flaps, psi=psi, wind_ned=wind, atm=atm, params=params)
    if not tr.success:
        bad = [s.name for s, ok in zip(specs, tr.ok, strict=True) if not ok]
        raise ValueError(f"cannot trim maneuver(s) {bad}: {tr.message}")
    x0 = tr.state.copy()
    for i, s in enumerate(specs):
        if s.kind == "flyby":  # start 20 s before abeam the tower, at the lateral offset
            xr, yr = -20.0 * cond[i, 1], s.params.get("y_offset", 0.0)
            x0[i, 9:11] = runway_from_ned(track[i])[:2, :2].T @ np.array([xr, yr])
    rho = atm.pressure(cond[:, 0]) / (R_AIR * atm.temperature(cond[:, 0]))
    cl = params.mass * G0 / (0.5 * rho * cond[:, 1] ** 2 * params.wing_area)
    db = 0.05  # steady-sideslip feedforward from a second trim at beta = db
    trb = trim(cond[:, 1], cond[:, 0], flaps, beta=db, psi=psi, wind_ned=wind, atm=atm,
               params=params)
    ff = (trb.controls[:, 1:3] - tr.controls[:, 1:3]) / db
    base = np.column_stack([tr.controls[:, :3], tr.controls[:, 3], x0[:, 7],
                            cl / params.lift_alpha, ff, trb.state[:, 6] / db, track])
    programs = [_program(s, cond[i, 1], cond[i, 0], psi[i], atm, config.runway_elevation)
                for i, s in enumerate(specs)]
    gains = np.array([prog.gain_vector() for prog in programs])
    trim_refs = np.column_stack([cond[:, 1], cond[:, 0], psi, np.zeros(len(specs))])
    n_steps = int(np.ceil(max(s.duration for s in specs) / dt - 1e-9))
    batch = _Batch(specs, programs, x0, base, gains, flaps, wind, trim_refs, dt, n_steps)
    sigma = turbulence_sigma(config.turbulence)
    if sigma > 0:
        batch.gusts = np.stack([dryden_gusts(rng_stream(config.seed, "turbulence",
                                                        zlib.crc32(s.name.encode())),
                                             2 * n_steps + 1, dt / 2, cond[i, 1],
                                             cond[i, 0] - config.runway_elevation, sigma)
                                for i, s in enumerate(specs)], axis=1)
    return batch


def _controller(sched, gains, base, thrust_max):
    """The pilot model as a controller for :func:`flowangles.aircraft.rigid_body`."""
    def controller(m, x, vtas, beta, hdot):
        return pi.pilot_controls(m, x, vtas, beta, hdot, sched, gains, base, thrust_max)
    return controller


def _rk4_numpy(batch: _Batch, sched, wind, config) -> NDArray:
    """RK4 of the whole batch on arrays (one model evaluation per stage for all rows)."""
    atm, P = config.atmosphere, config.aircraft
    dt, n_steps, n = batch.dt, batch.n_steps, len(batch.specs)
    gusts = batch.gusts
    g_cols, b_cols = tuple(batch.gains.T), tuple(batch.base.T)
    wind_cols = None if wind is None else tuple(wind.T)
    flaps = batch.flaps

    def f(x, j):
        ctrl = _controller(tuple(sched[j].T), g_cols, b_cols, P.thrust_max)
        gust = None if gusts is None else tuple(gusts[j].T)
        return np.stack(rigid_body(np, tuple(x.T), ctrl, flaps, wind_cols, gust, atm, P)[0], 1)

    X = np.empty((n_steps + 1, n, 12))
    X[0] = x = batch.x0
    h2 = dt / 2
    for k in range(n_steps):
        j = 2 * k
        k1 = f(x, j)
        k2 = f(x + h2 * k1, j + 1)
        k3 = f(x + h2 * k2, j + 1)
        k4 = f(x + dt * k3, j + 2)
        x = x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
        X[k + 1] = x
    return X


def _rk4_scalar(batch: _Batch, i: int, sched, wind, config) -> NDArray:
    """RK4 of row `i` on Python floats: the same model, much faster for one maneuver."""
    atm, P = config.atmosphere, config.aircraft
    dt, n_steps = batch.dt, batch.n_steps
    sched_i = sched[:, i, :].tolist()
    gust_i = None if batch.gusts is None else batch.gusts[:, i, :].tolist()
    g, b = batch.gains[i].tolist(), batch.base[i].tolist()
    w = None if wind is None else tuple(wind[i].tolist())
    flaps, tmax, sm = float(batch.flaps[i]), P.thrust_max, SCALAR_MATH

    def f(x, j):
        ctrl = _controller(sched_i[j], g, b, tmax)
        return rigid_body(sm, x, ctrl, flaps, w, None if gust_i is None else gust_i[j], atm,
                          P)[0]

    x = batch.x0[i].tolist()
    out = [x]
    h2, h6 = dt / 2, dt / 6
    for k in range(n_steps):
        j = 2 * k
        k1 = f(x, j)
        k2 = f([a + h2 * d for a, d in zip(x, k1, strict=True)], j + 1)
        k3 = f([a + h2 * d for a, d in zip(x, k2, strict=True)], j + 1)
        k4 = f([a + dt * d for a, d in zip(x, k3, strict=True)], j + 2)
        x = [a + h6 * (d1 + 2.0 * (d2 + d3) + d4)
             for a, d1, d2, d3, d4 in zip(x, k1, k2, k3, k4, strict=True)]
        out.append(x)
    return np.array(out)


SCALAR_BATCH = 12
"""Batches of at most this many maneuvers are integrated row by row on floats."""


def _integrate(batch: _Batch, config: SimulationConfig) -> None:
    """Fixed-step RK4 of the maneuvers of `batch` (schedules at half steps), then the exact
    state derivatives at every step for the Hermite interpolation."""
    atm, P = config.atmosphere, config.aircraft
    n_steps, n = batch.n_steps, len(batch.specs)
    t_half = np.arange(2 * n_steps + 1) * (batch.dt / 2)
    sched = np.ascontiguousarray(
        pi.schedule_array(batch.programs, t_half, batch.trim_refs).transpose(1, 0, 2))
    wind = batch.wind if np.any(batch.wind) else None
    if n <= SCALAR_BATCH:
        X = np.stack([_rk4_scalar(batch, i, sched, wind, config) for i in range(n)], axis=1)
    else:
        X = _rk4_numpy(batch, sched, wind, config)
    m = n_steps + 1
    gusts = None if batch.gusts is None else batch.gusts[::2].reshape(-1, 3)
    flat = sched[::2].reshape(-1, len(pi.SCHEDULE))
    ctrl = _controller(tuple(flat.T), tuple(np.tile(batch.gains, (m, 1)).T),
                       tuple(np.tile(batch.base, (m, 1)).T), P.thrust_max)
    xd, _ = evaluate(X.reshape(-1, 12), ctrl, np.tile(batch.flaps, m),
                     None if wind is None else np.tile(wind, (m, 1)), gusts, atm, P, False)
    batch.X, batch.XD = X, xd.reshape(m, n, 12)


def _truth_function(batch: _Batch, i: int, config: SimulationConfig):
    """``truth_at(tq)`` of maneuver `i`: the flight at any local times (cubic Hermite states
    with exact derivatives, then the full model evaluated there)."""
    atm, P = config.atmosphere, config.aircraft
    dt, n_steps = batch.dt, batch.n_steps
    Xi, XDi = batch.X[:, i], batch.XD[:, i]
    prog, refs = batch.programs[i], batch.trim_refs[i:i + 1]
    t_half = np.arange(2 * n_steps + 1) * (dt / 2)

    def truth_at(tq):
        tq = np.asarray(tq, dtype=float)
        s = np.clip(tq / dt, 0.0, n_steps)
        k = np.minimum(np.floor(s).astype(int), n_steps - 1)
        u = (s - k)[:, None]
        u2, u3 = u * u, u * u * u
        x = ((2 * u3 - 3 * u2 + 1) * Xi[k] + (u3 - 2 * u2 + u) * dt * XDi[k]
             + (-2 * u3 + 3 * u2) * Xi[k + 1] + (u3 - u2) * dt * XDi[k + 1])
        sched = pi.schedule_array([prog], tq, refs)[0]
        gust = None
        if batch.gusts is not None:
            gust = np.stack([np.interp(tq, t_half, batch.gusts[:, i, c]) for c in range(3)], 1)
        m = tq.size
        ctrl = _controller(tuple(sched.T), tuple(batch.gains[i]), tuple(batch.base[i]),
                           P.thrust_max)
        wind = np.tile(batch.wind[i], (m, 1)) if np.any(batch.wind[i]) else None
        _, aux = evaluate(x, ctrl, np.full(m, batch.flaps[i]), wind, gust, atm, P)
        return TrueSample(tq, x, aux.v_air, aux.specific_force, aux.omega_dot, aux.pressure,
                          aux.temperature, aux.mach, aux.vtas, aux.alpha, aux.beta,
                          aux.controls)

    return truth_at


@dataclass(frozen=True)
class SimulatedManeuver:
    """A flown maneuver: its spec, the recorded channels (flight-data clock, SI) and truth."""

    spec: ManeuverSpec
    channels: dict[str, NDArray]
    truth: dict[str, Any]

    @property
    def file(self) -> str:
        return f"{self.spec.name}.csv"


@dataclass(frozen=True)
class PhotoTruth:
    """The truth of one photograph (runway frame: x along the centreline, y left, z up)."""

    file: str
    camera: str
    time: float                      # flight-data clock [s]
    cg_position_m: NDArray           # (3,) c.g. [m]
    reference_position_m: NDArray    # (3,) reference station [m]
    reference_height_m: float        # height of the reference station above the runway [m]
    nose_position_m: NDArray         # (3,) nose tip [m]
    rotation: NDArray                # (3, 3) body axes to runway frame
    euler_ned: NDArray               # (3,) phi, theta, psi [rad] (NED)
    heading_runway: float            # psi minus runway heading [rad]


@dataclass(frozen=True)
class Campaign:
    """The simulated campaign in memory (written by :mod:`flowangles.simulation_io`)."""

    config: SimulationConfig
    maneuvers: tuple[SimulatedManeuver, ...]
    flyby_log: dict[str, NDArray]
    site: dict[str, Any]
    cameras_truth: tuple[dict[str, Any], ...]
    photos: tuple[PhotoTruth, ...]


def _recorded(truth_at, spec: ManeuverSpec, config: SimulationConfig) -> dict[str, NDArray]:
    rate = config.windbox_rate_hz if spec.kind == "windbox" else config.rate_hz
    t = np.arange(int(np.floor(spec.duration * rate + 1e-9)) + 1) / rate
    idx = zlib.crc32(spec.name.encode())
    eff = config.effects
    gps = spec.kind == "windbox" or config.gps_all
    ch = record(truth_at, t, eff, lambda name: rng_stream(config.seed, "noise:" + name, idx),
                gps=gps, radalt=spec.kind == "flyby", ground_elevation=config.runway_elevation)
    # the heading is recorded continuous; only one that would leave +/-2 pi (beyond what the
    # flight-data reader accepts) is wrapped to (-pi, pi]
    if np.max(np.abs(ch["psi"])) > 2 * np.pi:
        ch["psi"] = np.mod(ch["psi"] + np.pi, 2 * np.pi) - np.pi
    s = truth_at(t)
    ch["de"], ch["da"], ch["dr"] = (s.controls[:, j] for j in range(3))
    ch["flaps"] = np.full(t.size, spec.flaps_deg)
    ch["t"] = ch["t"] + spec.start_time
    if "gps_time" in ch:
        ch["gps_time"] = ch["gps_time"] + spec.start_time
    return ch


def simulate_maneuvers(specs: list[ManeuverSpec], config: SimulationConfig
                       ) -> list[tuple[SimulatedManeuver, Any]]:
    """Fly and record `specs`; returns each maneuver with its ``truth_at(t_local)`` function.

    Maneuvers with the same integration step and similar durations (by the minute) form one
    batch integrated together.
    """
    if not specs:
        return []
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise ValueError(f"maneuver names must be unique, got {names}")
    groups: dict[tuple[float, int], list[int]] = {}
    for i, s in enumerate(specs):
        dt = config.windbox_dt_integration if s.kind == "windbox" else config.dt_integration
        groups.setdefault((dt, int(np.ceil(s.duration / 60.0))), []).append(i)
    out: list[Any] = [None] * len(specs)
    for (dt, _), members in groups.items():
        batch = _prepare([specs[i] for i in members], config, dt)
        _integrate(batch, config)
        for j, i in enumerate(members):
            truth_at = _truth_function(batch, j, config)
            spec = specs[i]
            ch = _recorded(truth_at, spec, config)
            s0 = truth_at(np.zeros(1))
            out[i] = (SimulatedManeuver(spec, ch, _maneuver_truth(spec, batch, j, s0, ch)),
                      truth_at)
    return out


def _maneuver_truth(spec, batch, j, s0, ch) -> dict[str, Any]:
    x0 = s0.x[0]
    return {"name": spec.name, "kind": spec.kind, "file": f"{spec.name}.csv",
            "start_time": spec.start_time, "duration": spec.duration,
            "t_first": float(ch["t"][0]), "t_last": float(ch["t"][-1]), "samples": ch["t"].size,
            "kias": spec.kias, "pressure_altitude_ft": spec.pressure_altitude_ft,
            "flaps_deg": spec.flaps_deg, "h_m": float(batch.trim_refs[j, 1]),
            "vtas": float(batch.trim_refs[j, 0]), "mach": float(s0.mach[0]),
            "mach_range_recorded": [float(ch["mach"].min()), float(ch["mach"].max())],
            "alpha_trim": float(s0.alpha[0]), "wind_ned": spec.wind_ned,
            "wind_speed": spec.wind_speed, "wind_from_deg": spec.wind_from_deg,
            "trim_controls": batch.base[j, :4], "x0": x0, "v_air0": s0.v_air[0],
            "x0_fpr": np.r_[s0.v_air[0], x0[6:9], x0[11]], "program": dict(spec.params)}


def _cameras(config: SimulationConfig) -> tuple[dict[str, Any], ...]:
    """The two tower cameras (true orientations; the site file gets a rounded first guess)."""
    common = {"image_size_px": [5472, 3648]}
    return (
        {"name": "east", "position_m": [-1.5, -152.0, 31.0], "focal_px": 5400.0,
         "principal_px": [2740.2, 1821.5], "distortion": [-0.05, 0.03, 0.0, 0.0, 0.0],
         "orientation_deg": [89.2, -3.6, 0.4], **common},
        {"name": "west", "position_m": [1.5, -152.0, 31.5], "focal_px": 5600.0,
         "principal_px": [2731.8, 1826.9], "distortion": [-0.04, 0.02, 0.0, 0.0, 0.0],
         "orientation_deg": [91.1, -4.3, -0.3], **common})


def _site(config: SimulationConfig, cams) -> dict[str, Any]:
    """The ``site.toml`` document: runway, atmosphere, aircraft, cameras and lights."""
    atm = config.atmosphere
    tower_elev = config.runway_elevation + 2.0
    p_tower = float(atm.pressure(tower_elev)) / 100.0 + config.tower_barometer_bias_hpa
    lights = []
    for side, y in (("N", -22.5), ("S", 22.5)):
        for k, x in enumerate(np.arange(-90.0, 90.1, 15.0)):
            lights.append({"name": f"{side}{k + 1:02d}", "position_m": [float(x), y, 0.3]})
    cameras = [{**c, "orientation_deg": [90.0, -4.0, 0.0]} for c in cams]
    return {"runway": {"elevation_m": config.runway_elevation},
            "atmosphere": {"qnh_hpa": config.qnh_hpa, "t0_degc": config.t0_degc,
                           "tower_pressure_hpa": round(p_tower, 2),
                           "tower_elevation_m": tower_elev},
            "aircraft": {"fuselage_length_m": 20.6, "fuselage_diameter_m": 2.8,
                         "reference_station_m": REFERENCE_STATION},
            "camera": cameras, "light": lights}


def _photo(name, cam, t_local, spec, truth_at, config) -> PhotoTruth:
    s = truth_at(np.array([t_local]))
    x = s.x[0]
    psi_r = np.radians(_wrap_deg(config.runway_heading_deg))
    rw = runway_from_ned(psi_r)
    dcm_t = dcm_body_from_ned(x[6], x[7], x[8]).T
    cg_ned = np.array([x[9], x[10], -(x[11] - config.runway_elevation)])
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    cg, ref, nose = (rw @ (cg_ned + dcm_t @ r) for r in (np.zeros(3), ref_body, NOSE_TIP))
    return PhotoTruth(f"{spec.name}_{cam}.png", cam, spec.start_time + t_local, cg, ref,
                      float(ref[2]), nose, rw @ dcm_t, x[6:9].copy(), float(x[8] - psi_r))


def _photos(spec, truth_at, config) -> list[PhotoTruth]:
    """The photos of a pass: each camera shoots near the moment the reference station is
    abeam the tower (x = 0), off by the pass's random shutter offsets [s]."""
    t = np.arange(0.0, spec.duration, 0.1)
    s = truth_at(t)
    psi_r = np.radians(_wrap_deg(config.runway_heading_deg))
    rw = runway_from_ned(psi_r)
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    dcm = dcm_body_from_ned(s.x[:, 6], s.x[:, 7], s.x[:, 8])
    x_ref = (rw[0, 0] * s.x[:, 9] + rw[0, 1] * s.x[:, 10]
             + np.einsum("j,nkj,k->n", rw[0], dcm, ref_body))
    if not (x_ref[0] < 0 < x_ref[-1]):
        raise ValueError(f"flyby {spec.name}: the aircraft does not pass the tower")
    t_abeam = float(np.interp(0.0, x_ref, t))
    return [_photo(spec.name, cam, t_abeam + spec.params.get(f"shot_{cam}", 0.0), spec,
                   truth_at, config) for cam in ("east", "west")]


def build_campaign(config: SimulationConfig | None = None,
                   specs: list[ManeuverSpec] | None = None) -> Campaign:
    """Simulate the whole campaign in memory (maneuvers, flyby log, site, photos, truth)."""
    config = config or SimulationConfig()
    specs = default_campaign(config) if specs is None else list(specs)
    flown = simulate_maneuvers(specs, config)
    photos: list[PhotoTruth] = []
    passes = []
    for m, truth_at in flown:
        if m.spec.kind == "flyby":
            shots = _photos(m.spec, truth_at, config)
            photos += shots
            m.truth["photos"] = [p.file for p in shots]
            passes.append(m)
    log: dict[str, NDArray] = {}
    if passes:
        keys = passes[0].channels.keys()
        log = {k: np.concatenate([p.channels[k] for p in passes]) for k in keys}
    cams = _cameras(config)
    return Campaign(config, tuple(m for m, _ in flown), log, _site(config, cams), cams,
                    tuple(photos))


def photo_truth(campaign: Campaign) -> list[PhotoTruth]:
    """For each photograph: the true aircraft position and attitude (runway frame) at the
    photo time and the true height of the reference station above the runway."""
    return list(campaign.photos)

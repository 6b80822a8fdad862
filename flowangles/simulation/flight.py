"""Flying a batch of maneuvers: trim, pilot programs, fixed-step RK4 and the true flight at
any time.

:func:`prepare_batch` trims the aircraft of :mod:`flowangles.simulation.aircraft` at each maneuver's
condition (flybys crab into the wind and start 20 s before abeam the tower), builds the pilot
programs of :mod:`flowangles.simulation.pilot_inputs` and, with turbulence, the Dryden gusts.
:func:`integrate_batch` integrates all maneuvers of the batch together by fixed-step RK4 on
arrays of shape (n_maneuvers, 12), or, for batches of at most :data:`SCALAR_BATCH` maneuvers,
the same model on Python floats row by row (faster for a few long maneuvers).
:func:`truth_function` gives the flight at any local times: cubic Hermite interpolation of the
states with their exact derivatives, then the full model evaluated there, so delayed signals
``y(t - tau)`` come from the flight itself, not from interpolated records.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

import flowangles.simulation.pilot_inputs as pi
from flowangles.simulation.aircraft import (
    SCALAR_MATH,
    AirMass,
    Atmosphere,
    SteadyFlight,
    evaluate,
    rigid_body,
    trim,
)
from flowangles.simulation.config import (
    ManeuverSpec,
    SimulationConfig,
    flight_condition,
    rng_stream,
    wrap_deg,
)
from flowangles.simulation.flyby_passes import runway_from_ned
from flowangles.simulation.sensors import TrueSample
from flowangles.simulation.turbulence import dryden_gusts, turbulence_sigma
from flyby.physics.atmosphere import G0, R_AIR

__all__ = ["SCALAR_BATCH", "ManeuverBatch", "maneuver_program", "prepare_batch",
           "integrate_batch", "truth_function"]

SCALAR_BATCH = 12
"""Batches of at most this many maneuvers are integrated row by row on floats."""


@dataclass
class ManeuverBatch:
    """Maneuvers integrated together: per-maneuver constants (n, ...) and the state grid.

    `base` holds the :data:`~flowangles.simulation.pilot_inputs.BASE` columns (trim controls,
    trim pitch
    angle, turn compensation, steady-sideslip feedforward, track heading), `gains` the
    :data:`~flowangles.simulation.pilot_inputs.GAINS`, `trim_refs` the trim ``v [m/s], h [m],
    psi [rad],
    0``, `wind` the constant wind NED [m/s]; :func:`integrate_batch` fills `X` (states) and
    `XD` (their derivatives) on the grid of `n_steps` steps of `dt` [s].
    """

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


def maneuver_program(spec: ManeuverSpec, vtas: float, h: float, psi: float, atm: Atmosphere,
                     elevation: float) -> pi.Program:
    """The pilot program of `spec` trimmed at airspeed `vtas` [m/s], altitude `h` [m] and
    heading `psi` [rad], from ``spec.params``:

    * dynamic: ``de_deg``, ``dr_deg``, ``da_deg``, ``dt_unit``, ``t_elevator``, ``t_rudder``,
      ``t_aileron`` (:func:`flowangles.simulation.pilot_inputs.dynamic_program`);
    * sideslip: ``beta_deg``, ``build``, ``hold``; accel: ``kias_to``, ``t_up``, ``t_down``;
    * windbox: ``dv``, ``beta_deg``, ``turn_rate``, ``leg_s``;
    * flyby: ``y_offset``, ``dh``, ``y_wander``, ``h_wander``, ``phase`` (`elevation` [m] is
      the runway's, for the target speed of an acceleration run).
    """
    p = spec.params
    if spec.kind == "dynamic":
        e, r, a = pi.ELEVATOR_3211, pi.RUDDER_DOUBLET, pi.AILERON_DOUBLET
        return pi.dynamic_program(
            pi.InputPulse(p.get("de_deg", e.amplitude_deg), p.get("t_elevator", e.start_s),
                          p.get("dt_unit", e.step_s)),
            pi.InputPulse(p.get("dr_deg", r.amplitude_deg), p.get("t_rudder", r.start_s),
                          r.step_s),
            pi.InputPulse(p.get("da_deg", a.amplitude_deg), p.get("t_aileron", a.start_s),
                          a.step_s))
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


def prepare_batch(specs: list[ManeuverSpec], config: SimulationConfig, dt: float
                  ) -> ManeuverBatch:
    """Trim every maneuver of `specs`, build its program and gusts, for RK4 steps of `dt` [s].

    Raises ValueError naming the maneuvers that cannot be trimmed.
    """
    atm, params = config.atmosphere, config.aircraft
    cond = np.array([flight_condition(s, atm, config.runway_elevation) for s in specs])
    track = np.radians([wrap_deg(s.heading_deg) for s in specs])
    wind = np.array([s.wind_ned for s in specs])
    # flybys crab into the wind to hold the runway track; the others hold their heading
    w_right = -wind[:, 0] * np.sin(track) + wind[:, 1] * np.cos(track)
    crab = np.array([s.kind == "flyby" for s in specs]) * np.arcsin(w_right / cond[:, 1])
    psi = track - crab
    flaps = np.array([s.flaps_deg for s in specs], dtype=float)
    tr = trim(SteadyFlight(cond[:, 1], cond[:, 0], flaps, psi=psi), wind_ned=wind, atm=atm,
              params=params)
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
    trb = trim(SteadyFlight(cond[:, 1], cond[:, 0], flaps, beta=db, psi=psi), wind_ned=wind,
               atm=atm, params=params)
    ff = (trb.controls[:, 1:3] - tr.controls[:, 1:3]) / db
    base = np.column_stack([tr.controls[:, :3], tr.controls[:, 3], x0[:, 7],
                            cl / params.lift_alpha, ff, trb.state[:, 6] / db, track])
    programs = [maneuver_program(s, cond[i, 1], cond[i, 0], psi[i], atm,
                                 config.runway_elevation) for i, s in enumerate(specs)]
    gains = np.array([prog.gain_vector() for prog in programs])
    trim_refs = np.column_stack([cond[:, 1], cond[:, 0], psi, np.zeros(len(specs))])
    n_steps = int(np.ceil(max(s.duration for s in specs) / dt - 1e-9))
    batch = ManeuverBatch(specs, programs, x0, base, gains, flaps, wind, trim_refs, dt, n_steps)
    sigma = turbulence_sigma(config.turbulence)
    if sigma > 0:
        batch.gusts = np.stack([dryden_gusts(rng_stream(config.seed, "turbulence",
                                                        zlib.crc32(s.name.encode())),
                                             2 * n_steps + 1, dt / 2, cond[i, 1],
                                             cond[i, 0] - config.runway_elevation, sigma)
                                for i, s in enumerate(specs)], axis=1)
    return batch


def _rk4_numpy(batch: ManeuverBatch, sched, wind, config) -> NDArray:
    """RK4 of the whole batch on arrays (one model evaluation per stage for all rows)."""
    atm, P = config.atmosphere, config.aircraft
    dt, n_steps, n = batch.dt, batch.n_steps, len(batch.specs)
    gusts = batch.gusts
    g_cols, b_cols = tuple(batch.gains.T), tuple(batch.base.T)
    wind_cols = None if wind is None else tuple(wind.T)
    flaps = batch.flaps

    def f(x, j):
        ctrl = pi.PilotLaw(tuple(sched[j].T), g_cols, b_cols, P.thrust_max)
        gust = None if gusts is None else tuple(gusts[j].T)
        return np.stack(rigid_body(np, tuple(x.T), ctrl, flaps, AirMass(atm, wind_cols, gust),
                                   P)[0], 1)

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


def _rk4_scalar(batch: ManeuverBatch, i: int, sched, wind, config) -> NDArray:
    """RK4 of row `i` on Python floats: the same model, much faster for one maneuver."""
    atm, P = config.atmosphere, config.aircraft
    dt, n_steps = batch.dt, batch.n_steps
    sched_i = sched[:, i, :].tolist()
    gust_i = None if batch.gusts is None else batch.gusts[:, i, :].tolist()
    g, b = batch.gains[i].tolist(), batch.base[i].tolist()
    w = None if wind is None else tuple(wind[i].tolist())
    flaps, tmax, sm = float(batch.flaps[i]), P.thrust_max, SCALAR_MATH

    def f(x, j):
        ctrl = pi.PilotLaw(sched_i[j], g, b, tmax)
        air = AirMass(atm, w, None if gust_i is None else gust_i[j])
        return rigid_body(sm, x, ctrl, flaps, air, P)[0]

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


def integrate_batch(batch: ManeuverBatch, config: SimulationConfig) -> None:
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
    ctrl = pi.PilotLaw(tuple(flat.T), tuple(np.tile(batch.gains, (m, 1)).T),
                       tuple(np.tile(batch.base, (m, 1)).T), P.thrust_max)
    xd, _ = evaluate(X.reshape(-1, 12), ctrl, np.tile(batch.flaps, m),
                     None if wind is None else np.tile(wind, (m, 1)), gusts, atm, P, False)
    batch.X, batch.XD = X, xd.reshape(m, n, 12)


def truth_function(batch: ManeuverBatch, i: int, config: SimulationConfig
                   ) -> Callable[[NDArray], TrueSample]:
    """``truth_at(tq)`` of maneuver `i` of an integrated `batch`: the flight at any local
    times `tq` [s] (cubic Hermite states with exact derivatives, then the full model
    evaluated there); times outside the maneuver are clipped to it."""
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
        ctrl = pi.PilotLaw(tuple(sched.T), tuple(batch.gains[i]), tuple(batch.base[i]),
                           P.thrust_max)
        wind = np.tile(batch.wind[i], (m, 1)) if np.any(batch.wind[i]) else None
        _, aux = evaluate(x, ctrl, np.full(m, batch.flaps[i]), wind, gust, atm, P)
        return TrueSample(tq, x, aux.v_air, aux.specific_force, aux.omega_dot, aux.pressure,
                          aux.temperature, aux.mach, aux.vtas, aux.alpha, aux.beta,
                          aux.controls)

    return truth_at


"""Pilot inputs and the pilot model that flies the flight-test program.

A maneuver is flown by a :class:`Program`: piecewise-linear time histories ("knots") of
control-surface and thrust increments over trim (the open-loop inputs: 3-2-1-1 multistep,
doublets) and of references (speed, altitude, heading, sideslip, lateral offset, bank angle)
that a linear pilot model tracks with per-maneuver gains. All gains zero is a hands-off
maneuver (the dynamic maneuvers); steady sideslips, accelerations, wind boxes and flybys close
the loops they need. Steps have short linear ramps (``ramp`` [s]), as a pilot's hand does.

The schedule channels (:data:`SCHEDULE`) and gains (:data:`GAINS`) are columns of arrays so
that the pilot model (:class:`PilotLaw`) runs vectorized over all maneuvers of a batch.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from flyby.physics.atmosphere import G0

__all__ = [
    "SCHEDULE", "GAINS", "BASE", "Knots", "Program", "step_sequence", "multistep_3211",
    "doublet", "hold_ramps", "InputPulse", "ELEVATOR_3211", "RUDDER_DOUBLET", "AILERON_DOUBLET",
    "dynamic_program", "sideslip_program", "accel_program",
    "windbox_program", "flyby_program", "PilotLaw", "schedule_array",
]

SCHEDULE = ("de", "da", "dr", "thrust", "v_ref", "h_ref", "psi_ref", "beta_ref", "y_ref",
            "phi_ref")
GAINS = ("k_theta", "k_q", "k_h", "k_hdot", "k_v", "k_phi", "k_p", "k_psi", "k_y", "k_beta",
         "k_r")
BASE = ("de0", "da0", "dr0", "thrust0", "theta0", "alpha_turn", "da_beta", "dr_beta",
        "phi_beta", "psi_track")
_S = {name: i for i, name in enumerate(SCHEDULE)}
_G = {name: i for i, name in enumerate(GAINS)}
PHI_MAX = float(np.radians(30.0))     # bank-angle limit of the pilot model [rad]
SURFACE_MAX = float(np.radians(25.0))  # control-surface travel [rad]

Knots = tuple[tuple[float, ...], tuple[float, ...]]


def step_sequence(t_start: float, durations: Sequence[float], levels: Sequence[float],
                  ramp: float = 0.15) -> Knots:
    """Knots of consecutive steps: level ``levels[i]`` held for ``durations[i]`` [s] from
    `t_start`, then back to zero; each change is a linear ramp of `ramp` [s]."""
    if len(durations) != len(levels) or not durations:
        raise ValueError(f"durations and levels must be non-empty and of equal length, got "
                         f"{len(durations)} and {len(levels)}")
    if ramp <= 0 or min(durations) <= ramp:
        raise ValueError(f"ramp must be positive and shorter than every duration, got ramp={ramp}"
                         f" and durations {list(durations)}")
    ts, vs = [t_start], [0.0]
    t = t_start
    for d, lev in zip(durations, levels, strict=True):
        ts.append(t + ramp)
        vs.append(lev)
        t += d
        ts.append(t)
        vs.append(lev)
    ts.append(t + ramp)
    vs.append(0.0)
    return tuple(ts), tuple(vs)


def multistep_3211(t_start: float, dt_unit: float, amplitude: float,
                   ramp: float = 0.15) -> Knots:
    """3-2-1-1 multistep: +A for 3 dt, -A for 2 dt, +A for dt, -A for dt [s]."""
    a = float(amplitude)
    return step_sequence(t_start, [3 * dt_unit, 2 * dt_unit, dt_unit, dt_unit], [a, -a, a, -a],
                         ramp)


def doublet(t_start: float, half_period: float, amplitude: float, ramp: float = 0.15) -> Knots:
    """Doublet: +A for `half_period`, then -A for `half_period` [s]."""
    return step_sequence(t_start, [half_period, half_period], [amplitude, -amplitude], ramp)


def hold_ramps(points: Sequence[tuple[float, float]]) -> Knots:
    """Knots through the given ``(time, value)`` points (linear in between, held outside)."""
    if len(points) < 1:
        raise ValueError("points must hold at least one (time, value) pair")
    ts = tuple(float(p[0]) for p in points)
    if any(b <= a for a, b in zip(ts, ts[1:], strict=False)):
        raise ValueError(f"point times must be strictly increasing, got {ts}")
    return ts, tuple(float(p[1]) for p in points)


def _add(*knots: Knots) -> Knots:
    """Sum of piecewise-linear functions, as knots on the union of their times."""
    ts = np.unique(np.concatenate([np.asarray(k[0], dtype=float) for k in knots]))
    vs = sum(np.interp(ts, k[0], k[1]) for k in knots)
    return tuple(ts.tolist()), tuple(np.asarray(vs).tolist())


@dataclass(frozen=True)
class Program:
    """A maneuver's pilot program.

    `knots` maps schedule channels (:data:`SCHEDULE`) to piecewise-linear knots; a missing
    surface or thrust channel is zero increment, a missing reference is the trim value
    (filled in by :func:`schedule_array` from `trim_refs`). `gains` maps :data:`GAINS` to
    values (missing: 0).
    """

    knots: Mapping[str, Knots] = field(default_factory=dict)
    gains: Mapping[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for k in self.knots:
            if k not in _S:
                raise ValueError(f"Program: unknown schedule channel {k!r}; known: {SCHEDULE}")
        for k in self.gains:
            if k not in _G:
                raise ValueError(f"Program: unknown gain {k!r}; known: {GAINS}")

    def gain_vector(self) -> NDArray:
        """Gains as an array in the order of :data:`GAINS`."""
        return np.array([float(self.gains.get(k, 0.0)) for k in GAINS])


def schedule_array(programs: Sequence[Program], t: ArrayLike,
                   trim_refs: NDArray) -> NDArray:
    """Schedules of `programs` at local times `t` (n_t,) or (n_man, n_t): shape
    (n_man, n_t, len(SCHEDULE)).

    `trim_refs` (n_man, 4) holds each maneuver's trim ``v, h, psi, 0`` used where a program
    gives no ``v_ref``, ``h_ref``, ``psi_ref``; other missing channels are zero.
    """
    t = np.asarray(t, dtype=float)
    n = len(programs)
    tt = np.broadcast_to(t, (n, t.shape[-1]))
    out = np.zeros((n, tt.shape[1], len(SCHEDULE)))
    defaults = {"v_ref": 0, "h_ref": 1, "psi_ref": 2}
    for i, prog in enumerate(programs):
        for name, col in _S.items():
            if name in prog.knots:
                ts, vs = prog.knots[name]
                out[i, :, col] = np.interp(tt[i], ts, vs)
            elif name in defaults:
                out[i, :, col] = trim_refs[i, defaults[name]]
    return out


@dataclass(frozen=True, slots=True)
class PilotLaw:
    """The pilot model at one schedule instant: a controller for
    :func:`flowangles.simulation.aircraft.rigid_body`, ``law(m, x, vtas, beta, hdot) ->
    (de, da, dr, thrust)``: trim + open-loop increments + loop corrections, on columns
    (arrays with ``m = numpy``, vectorized over the maneuvers of a batch, or floats with
    :data:`~flowangles.simulation.aircraft.SCALAR_MATH`).

    Attributes
    ----------
    schedule, gains, base : sequences of columns
        The schedule (:data:`SCHEDULE`), gain (:data:`GAINS`) and base (:data:`BASE`)
        columns: trim controls, trim pitch angle [rad], the turn pitch compensation [rad],
        the steady-sideslip feedforward of aileron, rudder and bank per rad of ``beta_ref``,
        and the heading of the track ``y_ref`` is measured from.
    thrust_max : float
        Thrust limit [N].
    """

    schedule: Sequence
    gains: Sequence
    base: Sequence
    thrust_max: float

    def __call__(self, m, x, vtas, beta, hdot):
        """Controls ``(de, da, dr, thrust)`` [rad, N] of states `x` (12 columns), airspeed
        `vtas` [m/s], sideslip `beta` [rad] and climb rate `hdot` [m/s]."""
        s, g, b = self.schedule, self.gains, self.base
        phi, theta, psi = x[6], x[7], x[8]
        theta_cmd = b[4] + g[2] * (s[5] - x[11]) - g[3] * hdot + b[5] * (1.0 / m.cos(phi) - 1.0)
        de = b[0] + s[0] + g[0] * (theta - theta_cmd) + g[1] * x[4]
        thrust = m.minimum(m.maximum(b[3] + s[3] + g[4] * (s[4] - vtas), 0.0), self.thrust_max)
        y_left = x[9] * m.sin(b[9]) - x[10] * m.cos(b[9])  # left of the track through the origin
        phi_cmd = s[9] + b[8] * s[7] + g[7] * (s[6] - psi) + g[8] * (y_left - s[8])
        phi_cmd = m.minimum(m.maximum(phi_cmd, -PHI_MAX), PHI_MAX)
        da = b[1] + s[1] + b[6] * s[7] + g[5] * (phi_cmd - phi) - g[6] * x[3]
        dr = (b[2] + s[2] + b[7] * s[7] + g[9] * (s[7] - beta)
              + g[10] * (x[5] - G0 * m.sin(phi) / vtas))
        lim = SURFACE_MAX
        return (m.minimum(m.maximum(de, -lim), lim), m.minimum(m.maximum(da, -lim), lim),
                m.minimum(m.maximum(dr, -lim), lim), thrust)


# Loop gains of the pilot model (tuned on the linear model of aircraft.py).
# Loose loops, as a pilot flies: they also keep the closed-loop modes slow enough for the
# integration steps of the simulator (faster loops would need shorter steps).
_PITCH = {"k_theta": 1.0, "k_q": 0.6, "k_h": 0.002, "k_hdot": 0.02}
_SPEED = {"k_v": 4000.0}
_ROLL = {"k_phi": 1.0, "k_p": 0.4}
_HEADING = {"k_psi": 1.2}
_YAW = {"k_beta": 1.5, "k_r": 0.5}


@dataclass(frozen=True)
class InputPulse:
    """One control input of a hands-off dynamic maneuver.

    Attributes
    ----------
    amplitude_deg : float
        Surface deflection [deg]; 0: the input is not flown.
    start_s : float
        Its start [s] from the beginning of the maneuver.
    step_s : float
        Its time unit [s]: a 3-2-1-1's unit step, a doublet's half period.
    """

    amplitude_deg: float
    start_s: float
    step_s: float


ELEVATOR_3211 = InputPulse(3.0, 4.0, 0.8)
"""The elevator 3-2-1-1 of a dynamic maneuver."""
RUDDER_DOUBLET = InputPulse(6.0, 26.0, 1.8)
"""The rudder doublet of a dynamic maneuver."""
AILERON_DOUBLET = InputPulse(4.0, 40.0, 1.5)
"""The aileron doublet of a dynamic maneuver."""


def dynamic_program(elevator: InputPulse = ELEVATOR_3211, rudder: InputPulse = RUDDER_DOUBLET,
                    aileron: InputPulse = AILERON_DOUBLET) -> Program:
    """Hands-off dynamic maneuver: elevator 3-2-1-1, rudder doublet, aileron doublet."""
    knots: dict[str, Knots] = {}
    if elevator.amplitude_deg:
        knots["de"] = multistep_3211(elevator.start_s, elevator.step_s,
                                     np.radians(elevator.amplitude_deg))
    if rudder.amplitude_deg:
        knots["dr"] = doublet(rudder.start_s, rudder.step_s, np.radians(rudder.amplitude_deg))
    if aileron.amplitude_deg:
        knots["da"] = doublet(aileron.start_s, aileron.step_s, np.radians(aileron.amplitude_deg))
    return Program(knots, {})


def sideslip_program(beta_max_deg: float, t0: float = 5.0, build: float = 12.0,
                     hold: float = 12.0) -> Program:
    """Steady-heading sideslips: 0 -> +beta_max (held) -> 0 -> -beta_max (held) -> 0."""
    b = np.radians(beta_max_deg)
    pts = [(t0, 0.0), (t0 + build, b), (t0 + build + hold, b), (t0 + 2 * build + hold, 0.0),
           (t0 + 2 * build + hold + 4, 0.0), (t0 + 3 * build + hold + 4, -b),
           (t0 + 3 * build + 2 * hold + 4, -b), (t0 + 4 * build + 2 * hold + 4, 0.0)]
    return Program({"beta_ref": hold_ramps(pts)}, {**_PITCH, **_SPEED, **_ROLL, **_HEADING,
                                                   **_YAW})


def accel_program(v0: float, dv: float, t0: float = 5.0, t_up: float = 40.0,
                  t_hold: float = 15.0, t_down: float = 45.0) -> Program:
    """Level acceleration from `v0` by `dv` [m/s] and deceleration back, altitude held."""
    pts = [(t0, v0), (t0 + t_up, v0 + dv), (t0 + t_up + t_hold, v0 + dv),
           (t0 + t_up + t_hold + t_down, v0)]
    return Program({"v_ref": hold_ramps(pts)}, {**_PITCH, **_SPEED, **_ROLL, **_HEADING,
                                                **_YAW})


def windbox_program(v0: float, psi0: float, dv: float = 15.0, beta_deg: float = 6.0,
                    turn_rate_deg: float = 2.0, turn_sign: float = 1.0,
                    leg_s: float = 105.0) -> tuple[Program, float]:
    """Wind-box program: four legs of `leg_s` [s] joined by 90-deg turns at `turn_rate_deg`
    [deg/s]; legs 1 and 3 accelerate by `dv` [m/s] and decelerate, legs 2 and 4 hold
    sideslips of +/-`beta_deg`; a final straight leg. The default lasts about 700 s.
    Returns the program and its duration [s]."""
    if leg_s < 30.0 or turn_rate_deg <= 0:
        raise ValueError(f"windbox_program: leg_s must be >= 30 s and turn_rate_deg > 0, got "
                         f"{leg_s} and {turn_rate_deg}")
    turn = 90.0 / turn_rate_deg
    b = np.radians(beta_deg)
    f = leg_s / 115.0  # phase times below are for a 115 s leg
    v_pts, psi_pts, beta_pts = [(0.0, v0)], [(0.0, psi0)], [(0.0, 0.0)]
    t, heading = 10.0, psi0
    for leg in range(4):
        if leg % 2 == 0:  # acceleration and deceleration
            v_pts += [(t + f * a, v0 + dv * c) for a, c in ((0, 0), (40, 1), (55, 1), (100, 0))]
        else:  # sideslips both ways
            beta_pts += [(t + f * a, b * c) for a, c in
                         ((0, 0), (15, 1), (35, 1), (50, 0), (65, -1), (85, -1), (100, 0))]
        t += leg_s
        psi_pts += [(t, heading), (t + turn, heading + turn_sign * np.pi / 2)]
        heading += turn_sign * np.pi / 2
        t += turn + 15.0
    duration = t + 40.0
    knots = {"v_ref": hold_ramps(v_pts), "psi_ref": hold_ramps(psi_pts),
             "beta_ref": hold_ramps(beta_pts)}
    return Program(knots, {**_PITCH, **_SPEED, **_ROLL, **_HEADING, **_YAW}), duration


def flyby_program(h_ref: float, psi_heading: float, y_offset: float = 0.0,
                  dh: float = 0.0, duration: float = 40.0, y_wander: float = 0.0,
                  h_wander: float = 0.0, phase: float = 0.0) -> Program:
    """Tower flyby: altitude `h_ref` [m] drifting by `dh` [m] over the pass, heading
    `psi_heading` [rad] (the runway heading corrected for the crab angle), lateral offset
    `y_offset` [m] to the left of the centreline (the track is the base ``psi_track``), and a
    slow wander of amplitudes `y_wander`, `h_wander` [m] (periods 25 s and 30 s)."""
    t = np.arange(0.0, duration + 2.0, 2.0)
    y = y_offset + y_wander * np.sin(2 * np.pi * t / 25.0 + phase)
    h = h_ref + dh * t / duration + h_wander * np.sin(2 * np.pi * t / 30.0 + 2 * phase)
    knots = {"h_ref": (tuple(t.tolist()), tuple(h.tolist())),
             "psi_ref": hold_ramps([(0.0, psi_heading)]),
             "y_ref": (tuple(t.tolist()), tuple(y.tolist()))}
    gains = {**_PITCH, **_SPEED, **_ROLL, **_HEADING, **_YAW, "k_y": 0.0015}
    return Program(knots, gains)

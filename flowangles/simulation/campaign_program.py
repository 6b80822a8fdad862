"""The flight-test program of the default simulated campaign (the paper's): which maneuvers
are flown, where, in which order on the flight-data clock, with which pilot inputs.

* 32 dynamic maneuvers (elevator 3-2-1-1, rudder and aileron doublets) at FL90/160/240 over
  Mach 0.25-0.6, flaps 14 and clean (paper Fig. 10 and 12), inputs sized for about +/-4 deg
  of angle of attack and sideslip;
* six steady-heading sideslips up to +/-10 deg and two level acceleration/deceleration runs;
* two wind boxes of about 700 s at 8000 and 16000 ft;
* the 16 tower flybys of the paper's Table 1 (flaps, KIAS) at about 150 ft, with small random
  lateral and height deviations.

:func:`default_campaign` returns the list of :class:`~flowangles.simulation.config.ManeuverSpec`;
``SimulationConfig(small=True)`` gives a tiny quick version of it.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import flowangles.simulation.pilot_inputs as pi
from flowangles.simulation.config import (
    ManeuverSpec,
    SimulationConfig,
    flight_condition,
    rng_stream,
)
from flyby.physics.atmosphere import G0, R_AIR

__all__ = ["DYNAMIC_TABLE", "SIDESLIP_TABLE", "ACCEL_TABLE", "WINDBOX_TABLE", "FLYBY_TABLE",
           "default_campaign"]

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
    1 short wind box, 6 flybys -- enough for the quadratic position error --, all short).
    ``config.n_dynamic`` dynamic maneuvers are spread over :data:`DYNAMIC_TABLE` (more than
    32 repeat its conditions with new inputs)."""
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
    for k, (flaps, kias) in enumerate(FLYBY_TABLE[::3] if small else FLYBY_TABLE):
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


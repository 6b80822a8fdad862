"""What a simulated flight test depends on: one maneuver to fly (:class:`ManeuverSpec`) and the
settings of the whole simulation (:class:`SimulationConfig`), with the flight condition of a
maneuver on the test day and the seeded random streams.

Randomness (input amplitudes, flyby deviations, noise, turbulence) comes from one stream per
effect and maneuver, ``numpy.random.default_rng(SeedSequence([seed, crc32(key), index]))``, so
switching one effect on or off leaves every other stream unchanged.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from flowangles.simulation.aircraft import AircraftParams, Atmosphere
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.turbulence import turbulence_sigma
from flyby.physics.airdata import impact_pressure_from_cas, mach_from_impact_pressure, tas_from_mach
from flyby.physics.atmosphere import isa_pressure

__all__ = ["KINDS", "FT", "KT", "ManeuverSpec", "SimulationConfig", "rng_stream",
           "flight_condition", "wrap_deg"]

KINDS = ("dynamic", "sideslip", "accel", "windbox", "flyby")
FT = 0.3048                 # [m/ft]
KT = 1852.0 / 3600.0        # [(m/s)/kt]


@dataclass(frozen=True)
class ManeuverSpec:
    """One maneuver to fly: `kind` (:data:`KINDS`), condition, duration [s], heading [deg],
    constant wind (speed [m/s], from [deg]), start on the flight-data clock [s], and program
    parameters (`params`, see :func:`flowangles.simulation.flight.maneuver_program`)."""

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
    """Everything the simulation depends on; see ``flowangles simulate --help``.

    Attributes
    ----------
    seed : int
        Seed of every random stream (:func:`rng_stream`).
    effects : SensorEffects
        The sensor effects and their sizes.
    aircraft : AircraftParams
        Mass, geometry and aerodynamic derivatives.
    qnh_hpa, t0_degc : float
        Sea-level pressure [hPa] and temperature [degC] of the test day.
    turbulence : str or float
        Dryden turbulence level or sigma_w [m/s]
        (:func:`~flowangles.simulation.turbulence.turbulence_sigma`).
    rate_hz, windbox_rate_hz : float
        Recording rates of the maneuvers and of the wind boxes [Hz].
    dt_integration, windbox_dt_integration : float
        Fixed RK4 steps [s].
    maneuver_wind, windbox_wind, flyby_wind : tuple of float
        Constant wind (speed [m/s], from [deg]) of the dynamic, sideslip and accel maneuvers,
        of the wind boxes and of the tower flybys.
    gps_all : bool
        Record GPS in every maneuver (otherwise in the wind boxes only).
    runway_elevation, runway_heading_deg : float
        Runway elevation [m] and heading [deg] of the flyby site.
    tower_barometer_bias_hpa : float
        Bias of the tower barometer stated in ``site.toml`` [hPa].
    n_dynamic : int or None
        Number of dynamic maneuvers (None: 32, or 2 if `small`).
    small : bool
        A tiny quick campaign (see :func:`flowangles.simulation.campaign_program.default_campaign`).
    clock_start : float
        Flight-data clock at the start of the first maneuver [s].
    """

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
    n_dynamic: int | None = None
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
        """The test-day atmosphere (QNH and sea-level temperature, standard lapse rate)."""
        return Atmosphere(self.qnh_hpa * 100.0, self.t0_degc + 273.15)


def rng_stream(seed: int, key: str, index: int = 0) -> np.random.Generator:
    """The random stream of effect `key` for maneuver `index` (independent of all others)."""
    return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(key.encode()), index]))


def flight_condition(spec: ManeuverSpec, atm: Atmosphere, elevation: float
                     ) -> tuple[float, float, float]:
    """Altitude [m], true airspeed [m/s] and Mach of `spec` (KIAS taken as CAS); a flyby
    flies at its height above the runway of `elevation` [m], the others at their pressure
    altitude."""
    if spec.kind == "flyby":
        h = elevation + spec.height_agl_ft * FT
        p = float(atm.pressure(h))
    else:
        p = float(isa_pressure(spec.pressure_altitude_ft * FT))
        h = float(atm.height(p))
    mach = float(mach_from_impact_pressure(impact_pressure_from_cas(spec.kias * KT), p))
    return h, float(tas_from_mach(mach, float(atm.temperature(h)))), mach


def wrap_deg(a: float) -> float:
    """Angle `a` [deg] wrapped to [-180, 180)."""
    return (a + 180.0) % 360.0 - 180.0

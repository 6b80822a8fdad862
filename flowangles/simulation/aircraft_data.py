"""The aircraft and the air it flies in: the data of the 6-DOF equations of
:mod:`flowangles.simulation.aircraft`.

:class:`AircraftParams` (mass, geometry, inertia, thrust and the linear aerodynamic
derivatives of an ATTAS-like twin jet), :class:`Atmosphere` (the test day's sea-level pressure
and temperature, the paper's Eq. 1) and :class:`AirMass` (that atmosphere with the wind and the
gusts). Re-exported by :mod:`flowangles.simulation.aircraft`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

import flyby.physics.atmosphere as isa

__all__ = ["AircraftParams", "AirMass", "Atmosphere"]


@dataclass(frozen=True)
class AircraftParams:
    """Mass, geometry, inertia and aerodynamic derivatives (per rad; rates non-dimensional).

    Coefficient names: ``lift_*`` CL, ``drag_*`` CD, ``pitch_*`` Cm, ``side_*`` CY,
    ``roll_*`` Cl, ``yaw_*`` Cn. Rate derivatives use ``p b/(2V)``, ``q c/(2V)``, ``r b/(2V)``.
    Flap increments are per degree of flap beyond the clean setting (-6 deg).
    """

    mass: float = 18000.0           # [kg]
    wing_area: float = 64.0         # [m^2]
    span: float = 21.5              # [m]
    chord: float = 3.2              # mean aerodynamic chord [m]
    ixx: float = 2.2e5              # [kg m^2]
    iyy: float = 2.9e5
    izz: float = 4.5e5
    ixz: float = 6.0e3
    thrust_max: float = 66000.0     # both engines [N]
    thrust_z: float = -0.8          # thrust line below (+) / above (-) the c.g. [m]
    flap_clean_deg: float = -6.0
    lift_0: float = 0.25
    lift_flap: float = 0.025        # per deg of flap
    lift_alpha: float = 4.8
    lift_q: float = 7.0
    lift_de: float = 0.35
    drag_0: float = 0.022
    drag_flap: float = 0.0012       # per deg of flap
    drag_k: float = 0.045           # induced drag factor
    drag_beta2: float = 0.3         # sideslip drag per rad^2
    pitch_0: float = 0.04
    pitch_flap: float = -0.004      # per deg of flap
    pitch_alpha: float = -1.15
    pitch_q: float = -30.0
    pitch_de: float = -1.25
    side_beta: float = -0.8
    side_p: float = 0.0
    side_r: float = 0.35
    side_dr: float = 0.2
    roll_beta: float = -0.08
    roll_p: float = -0.40
    roll_r: float = 0.12
    roll_da: float = 0.12
    roll_dr: float = 0.015
    yaw_beta: float = 0.14
    yaw_p: float = -0.03
    yaw_r: float = -0.28
    yaw_da: float = -0.008
    yaw_dr: float = -0.09
    mach_correction: bool = True    # Prandtl-Glauert factor on lift_alpha and pitch_alpha

    def __post_init__(self) -> None:
        for name in ("mass", "wing_area", "span", "chord", "ixx", "iyy", "izz", "thrust_max"):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"AircraftParams.{name} must be positive, got {value!r}")
        if self.ixx * self.izz - self.ixz ** 2 <= 0:
            raise ValueError(f"AircraftParams: ixx*izz - ixz^2 must be positive, got "
                             f"ixz={self.ixz}")


@dataclass(frozen=True)
class Atmosphere:
    """Test-day atmosphere: sea-level pressure `qnh` [Pa] and temperature `t0` [K], standard
    lapse rate (the paper's Eq. 1). ``Atmosphere()`` is the ICAO standard day."""

    qnh: float = isa.P0
    t0: float = isa.T0

    def __post_init__(self) -> None:
        if not (80000.0 <= self.qnh <= 110000.0):
            raise ValueError(f"Atmosphere.qnh must be within 80000-110000 Pa, got {self.qnh!r}")
        if not (200.0 <= self.t0 <= 330.0):
            raise ValueError(f"Atmosphere.t0 must be within 200-330 K, got {self.t0!r}")

    def temperature(self, h: ArrayLike) -> NDArray:
        """Static temperature [K] at altitude `h` [m]."""
        return self.t0 + isa.LAPSE * np.asarray(h, dtype=float)

    def pressure(self, h: ArrayLike) -> NDArray:
        """Static pressure [Pa] at altitude `h` [m] (Eq. 1)."""
        return isa.height_to_pressure(h, self.qnh, self.t0)

    def height(self, p: ArrayLike) -> NDArray:
        """Altitude [m] of static pressure `p` [Pa] (Eq. 1 inverted)."""
        return isa.pressure_to_height(p, self.qnh, self.t0)

    def height_of_pressure_altitude(self, hp: ArrayLike) -> NDArray:
        """Altitude [m] on this day of the isobar at pressure altitude `hp` [m]."""
        return self.height(isa.isa_pressure(hp))

    @property
    def isa_deviation(self) -> float:
        """Temperature offset from the standard atmosphere [K]."""
        return self.t0 - isa.T0



@dataclass(frozen=True, slots=True)
class AirMass:
    """The air the aircraft flies through, for :func:`rigid_body`.

    Attributes
    ----------
    atm : Atmosphere
        Static pressure and temperature with altitude (Eq. 1).
    wind : 3 columns, or None
        Air-mass velocity over ground, NED [m/s] (None: still air).
    gust : 3 columns, or None
        Gust velocity, body axes [m/s] (None: no turbulence).
    """

    atm: Atmosphere
    wind: tuple | None = None
    gust: tuple | None = None

"""Reference static pressure at the aircraft during a tower flyby (paper Eq. 1-2).

The photographs give the height of the aircraft reference point above the runway; with the
runway elevation it is an altitude above mean sea level, and with the test day's QNH and
sea-level temperature Eq. 1 turns it into the free-stream static pressure at the aircraft.
Where a barometer at the tower records the pressure, the hypsometric equation over the
height difference to the barometer replaces the QNH (it removes the QNH's rounding and the
reference barometer's bias from the result). Radio altimeter heights are moved from the
antenna to the reference point through the attitude.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flyby.physics.atmosphere import G0, LAPSE, R_AIR, height_to_pressure

__all__ = [
    "RunwayAtmosphere", "pressure_from_height_above_runway", "pressure_from_tower_barometer",
    "reference_point_height_from_radio", "height_of_body_point",
    "pressure_difference_per_metre",
]


def pressure_from_height_above_runway(height, runway_elevation, qnh, t0):
    """Static pressure [Pa] at `height` [m] above a runway at `runway_elevation` [m] (Eq. 1).

    Parameters
    ----------
    height : array_like
        Height of the reference point above the runway surface [m].
    runway_elevation : float
        Runway surface above mean sea level [m].
    qnh : float
        Sea-level pressure reported for the time of the flyby [Pa].
    t0 : float
        Sea-level temperature of the test day [K].
    """
    height = np.asarray(height, dtype=float)
    if not np.isfinite(runway_elevation):
        raise ValueError(f"runway_elevation must be finite, got {runway_elevation}")
    return height_to_pressure(runway_elevation + height, qnh, t0)  # Eq. 1


@dataclass(frozen=True)
class RunwayAtmosphere:
    """The test day's atmosphere over the runway, Eq. 1's constants.

    Attributes
    ----------
    runway_elevation : float
        Runway surface above mean sea level [m].
    qnh : float
        Sea-level pressure reported for the time of the flybys [Pa].
    t0 : float
        Sea-level temperature of the test day [K].
    """

    runway_elevation: float
    qnh: float
    t0: float

    def pressure(self, height):
        """Static pressure [Pa] at `height` [m] above the runway (Eq. 1)."""
        return pressure_from_height_above_runway(height, self.runway_elevation, self.qnh,
                                                 self.t0)


def pressure_from_tower_barometer(height, barometer_pressure, barometer_height,
                                  temperature):
    """Static pressure [Pa] at `height` [m] above the runway from a barometer at the tower.

    Hypsometric equation with the standard lapse rate from the barometer's temperature:
    ``p = p_b * (T(h) / T_b) ** (-g0 / (R * L))``, with ``T(h) = T_b + L (h - h_b)``.

    Parameters
    ----------
    height : array_like
        Height of the reference point above the runway [m].
    barometer_pressure : array_like
        Pressure read by the tower barometer at the time of each flyby [Pa].
    barometer_height : float
        Height of the barometer above the runway [m].
    temperature : array_like
        Air temperature at the barometer [K].
    """
    height = np.asarray(height, dtype=float)
    pb = np.asarray(barometer_pressure, dtype=float)
    tb = np.asarray(temperature, dtype=float)
    if np.any(pb <= 0) or not np.all(np.isfinite(pb)):
        raise ValueError(f"barometer_pressure must be positive [Pa], got {pb}")
    if np.any(tb <= 0) or not np.all(np.isfinite(tb)):
        raise ValueError(f"temperature must be positive [K], got {tb}")
    t_h = tb + LAPSE * (height - barometer_height)
    return pb * (t_h / tb) ** (-G0 / (R_AIR * LAPSE))


def height_of_body_point(height, phi, theta, known_m, point_m):
    """Height [m] of body point `point_m` given the height `height` [m] of body point `known_m`.

    The two points are ``point_m - known_m`` apart in body axes (x forward, y right, z down);
    the vertical component of that vector depends on roll `phi` and pitch `theta` [rad].
    Used to move a radio altimeter reading from its antenna to the reference point, and the
    reference point's height to a static source's.
    """
    known = np.asarray(known_m, dtype=float)
    point = np.asarray(point_m, dtype=float)
    if known.shape != (3,) or point.shape != (3,):
        raise ValueError("body points must be 3-vectors, got shapes "
                         f"{known.shape} and {point.shape}")
    d = point - known
    phi = np.asarray(phi, dtype=float)
    theta = np.asarray(theta, dtype=float)
    # Down component in NED of a body vector d (third row of the body-to-NED matrix).
    down = (-np.sin(theta) * d[0] + np.sin(phi) * np.cos(theta) * d[1]
            + np.cos(phi) * np.cos(theta) * d[2])
    return np.asarray(height, dtype=float) - down


def reference_point_height_from_radio(h_rad, phi, theta, antenna_m, reference_m):
    """Height [m] of the reference point above the runway from a radio altimeter.

    The altimeter measures the height of its antenna over flat ground; the reference point
    sits ``reference_m - antenna_m`` away in body axes, whose vertical component depends on
    roll `phi` and pitch `theta` [rad].

    Parameters
    ----------
    h_rad : array_like
        Radio altimeter reading [m] (antenna above ground).
    phi, theta : array_like
        Roll and pitch [rad].
    antenna_m, reference_m : array_like, shape (3,)
        Antenna and reference point in body axes (x forward, y right, z down) [m].
    """
    try:
        return height_of_body_point(h_rad, phi, theta, antenna_m, reference_m)
    except ValueError:
        raise ValueError("antenna_m and reference_m must be 3-vectors, got shapes "
                         f"{np.shape(antenna_m)} and {np.shape(reference_m)}") from None


def pressure_difference_per_metre(pressure, temperature):
    """Vertical pressure gradient magnitude [Pa/m], ``rho * g0``: converts height errors to Pa."""
    return np.asarray(pressure, dtype=float) / (R_AIR * np.asarray(temperature, dtype=float)) * G0

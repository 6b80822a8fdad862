"""The physics of the tower flyby: arrays in, arrays out.

* :mod:`~flyby.physics.atmosphere` (ICAO standard atmosphere, the test day of Eq. 1-2),
  :mod:`~flyby.physics.airdata` (impact pressure, CAS, EAS, TAS, Mach),
  :mod:`~flyby.physics.reference_pressure` (the static pressure at the aircraft, Eq. 1-2);
* :mod:`~flyby.physics.camera` (pinhole camera with OpenCV distortion, runway frame),
  :mod:`~flyby.physics.aircraft_mesh` (the shapes the renderer draws),
  :mod:`~flyby.physics.height` (the reference point's height above the runway, with its std);
* :mod:`~flyby.physics.unit_factors` (feet, knots, psi, inHg in SI: plain numbers).

Importable from here (each loaded on first use)::

    from flyby.physics import CameraModel, RunwayAtmosphere, height_from_length
"""

from flyby._lazy import lazy_api

_API = {
    "isa_temperature": "flyby.physics.atmosphere",
    "isa_pressure": "flyby.physics.atmosphere",
    "isa_density": "flyby.physics.atmosphere",
    "speed_of_sound": "flyby.physics.atmosphere",
    "pressure_altitude": "flyby.physics.atmosphere",
    "height_to_pressure": "flyby.physics.atmosphere",
    "pressure_to_height": "flyby.physics.atmosphere",
    "impact_pressure_from_mach": "flyby.physics.airdata",
    "mach_from_impact_pressure": "flyby.physics.airdata",
    "impact_pressure_from_cas": "flyby.physics.airdata",
    "cas_from_impact_pressure": "flyby.physics.airdata",
    "tas_from_mach": "flyby.physics.airdata",
    "mach_from_tas": "flyby.physics.airdata",
    "eas_from_tas": "flyby.physics.airdata",
    "tas_from_eas": "flyby.physics.airdata",
    "dynamic_pressure": "flyby.physics.airdata",
    "RunwayAtmosphere": "flyby.physics.reference_pressure",
    "pressure_from_height_above_runway": "flyby.physics.reference_pressure",
    "pressure_from_tower_barometer": "flyby.physics.reference_pressure",
    "reference_point_height_from_radio": "flyby.physics.reference_pressure",
    "CameraModel": "flyby.physics.camera",
    "AircraftMesh": "flyby.physics.aircraft_mesh",
    "aircraft_mesh": "flyby.physics.aircraft_mesh",
    "AIRCRAFT_SHAPES": "flyby.physics.aircraft_mesh",
    "HeightResult": "flyby.physics.height",
    "Fuselage": "flyby.physics.height",
    "height_from_length": "flyby.physics.height",
    "height_from_plane": "flyby.physics.height",
    "triangulate": "flyby.physics.height",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.physics", _API, globals())

"""The physics of the tower flyby: arrays in, arrays out.

* :mod:`~flyby.physics.atmosphere` (ICAO standard atmosphere, the test day of Eq. 1-2),
  :mod:`~flyby.physics.airdata` (impact pressure, CAS, EAS, TAS, Mach),
  :mod:`~flyby.physics.reference_pressure` (the static pressure at the aircraft, Eq. 1-2);
* :mod:`~flyby.physics.camera` (pinhole camera with OpenCV distortion, runway frame),
  :mod:`~flyby.physics.aircraft_mesh` (the shapes the renderer draws),
  :mod:`~flyby.physics.height` (the reference point's height above the runway, with its std);
* :mod:`~flyby.physics.unit_factors` (feet, knots, psi, inHg in SI: plain numbers).
"""

"""Synthetic tower photographs with exact truth, and synthetic passes.

* :mod:`~flyby.simulation.scene` (runway layout, lights, haze, nuisances),
  :mod:`~flyby.simulation.raster` (the layers onto an RGB image),
  :mod:`~flyby.simulation.render` (a photograph and its truth);
* :mod:`~flyby.simulation.synthetic_flybys` (cluttered sets, two cameras, flight log, truth),
  :mod:`~flyby.simulation.synthetic_passes` (passes with a hidden position error),
  :mod:`~flyby.simulation.checkerboard` (photographs of a board of known truth).
"""

"""Synthetic tower photographs with exact truth, and synthetic passes.

* :mod:`~flyby.simulation.scene` (runway layout, lights, haze, nuisances),
  :mod:`~flyby.simulation.raster` (the layers onto an RGB image),
  :mod:`~flyby.simulation.render` (a photograph and its truth);
* :mod:`~flyby.simulation.synthetic_flybys` (cluttered sets, two cameras, flight log, truth),
  :mod:`~flyby.simulation.synthetic_passes` (passes with a hidden position error),
  :mod:`~flyby.simulation.checkerboard` (photographs of a board of known truth).

Importable from here (each loaded on first use)::

    from flyby.simulation import render_photo, FlybySetConfig, synthetic_flyby_passes
"""

from flyby._lazy import lazy_api

_API = {
    "render_photo": "flyby.simulation.render",
    "render_all": "flyby.simulation.render",
    "RenderResult": "flyby.simulation.render",
    "RunwayLayout": "flyby.simulation.scene",
    "Nuisances": "flyby.simulation.scene",
    "FlybySetConfig": "flyby.simulation.synthetic_flybys",
    "FlybySet": "flyby.simulation.synthetic_flybys",
    "write_flyby_set": "flyby.simulation.synthetic_flybys",
    "synthetic_flyby_passes": "flyby.simulation.synthetic_passes",
    "PhotoBursts": "flyby.simulation.synthetic_passes",
    "TEST_DAY": "flyby.simulation.synthetic_passes",
    "render_checkerboard": "flyby.simulation.checkerboard",
    "random_board_poses": "flyby.simulation.checkerboard",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.simulation", _API, globals())

"""Tower photographs to heights: lights, camera pose, the aircraft, the cross-checks.

* :mod:`~flyby.photogrammetry.lights` (marker lights, sub-pixel centroids, matching),
  :mod:`~flyby.photogrammetry.pose` (camera orientation from the lights),
  :mod:`~flyby.photogrammetry.aircraft_detect` (silhouette, fuselage axis, nose, tail,
  reference point), :mod:`~flyby.photogrammetry.photo_measure` (one photograph to a height,
  with manual picks: :mod:`~flyby.photogrammetry.pick_points`),
  :mod:`~flyby.photogrammetry.crosschecks` (two cameras, the radio
  altimeter, credible detections);
* :mod:`~flyby.photogrammetry.intrinsics` (intrinsics from checkerboard corners) and
  :mod:`~flyby.photogrammetry.intrinsics_io` (a folder of board photographs to ``site.toml``);
* :mod:`~flyby.photogrammetry.process` (``flyby process``: a folder to ``flybys.csv``) and
  :mod:`~flyby.photogrammetry.overlay` (the annotated copies of the photographs).

Importable from here (each loaded on first use)::

    from flyby.photogrammetry import process_folder, ProcessResult
"""

from flyby._lazy import lazy_api

_API = {
    "process_folder": "flyby.photogrammetry.process",
    "ProcessResult": "flyby.photogrammetry.process",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.photogrammetry", _API, globals())

"""Static pressure position error from the flyby passes (paper Fig. 5-6).

* :mod:`~flyby.static.flyby_passes` (photo heights and the flight log to one comparison per
  pass), :mod:`~flyby.static.position_error` (fits of dp against speed, bands, verdicts),
  :mod:`~flyby.static.static_calibration` (both sources, the robust fit);
* :mod:`~flyby.static.static_io` (``flyby static``: files in, ``position_error.json`` out),
  :mod:`~flyby.static.position_error_file` (``position_error.json`` read back);
* :mod:`~flyby.static.plots` (the figures, Fig. 4-6).

Importable from here (each loaded on first use)::

    from flyby.static import calibrate_static, StaticCalibration, fit_polynomial
"""

from flyby._lazy import lazy_api

_API = {
    "calibrate_static": "flyby.static.static_calibration",
    "StaticCalibration": "flyby.static.static_calibration",
    "fit_polynomial": "flyby.static.position_error",
    "read_position_error_file": "flyby.static.position_error_file",
    "PositionErrorFile": "flyby.static.position_error_file",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.static", _API, globals())

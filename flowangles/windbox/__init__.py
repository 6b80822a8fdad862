"""The wind-box calibration (paper Eq. 11-12) and the airspeed-and-wind fit of a pitot-static
aircraft: GPS against air-data navigation.

* the five-hole probe's wind boxes: :mod:`~flowangles.windbox.airdata_navigation` (the
  navigation from air data, its GPS fixes), :mod:`~flowangles.windbox.error_state` (the
  18-state error model), :mod:`~flowangles.windbox.kalman` (filter and Rauch-Tung-Striebel
  smoother), :mod:`~flowangles.windbox.noise` (the noise from the data),
  :mod:`~flowangles.windbox.delays` (the delay profile and its test),
  :mod:`~flowangles.windbox.calibration` (:func:`calibrate_windbox`),
  :mod:`~flowangles.windbox.results` (its result types), :mod:`~flowangles.windbox.io`
  (campaign in, ``windbox.json`` out), :mod:`~flowangles.windbox.results_file`
  (``windbox.json`` read back), :mod:`~flowangles.windbox.plots`;
* a pitot-static aircraft without flow angles: :mod:`~flowangles.windbox.pitot_wind` (the
  fit), :mod:`~flowangles.windbox.pitot_wind_data`, :mod:`~flowangles.windbox.pitot_wind_model`,
  :mod:`~flowangles.windbox.pitot_wind_io`, :mod:`~flowangles.windbox.pitot_wind_plots`.

Importable from here (each loaded on first use)::

    from flowangles.windbox import calibrate_windbox, WindboxConfig, WindboxManeuver
    from flowangles.windbox import read_windbox, WindboxFile
"""

from flyby._lazy import lazy_api

_API = {
    "calibrate_windbox": "flowangles.windbox.calibration",
    "WindboxConfig": "flowangles.windbox.calibration",
    "WindboxManeuver": "flowangles.windbox.calibration",
    "STD_FACTORS": "flowangles.windbox.calibration",
    "read_windbox": "flowangles.windbox.results_file",
    "WindboxFile": "flowangles.windbox.results_file",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.windbox", _API, globals())

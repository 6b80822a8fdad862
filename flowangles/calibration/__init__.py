"""The flow-angle calibration of a campaign (paper Eq. 4-10): output error or two-step.

* :mod:`~flowangles.calibration.fit_result` (:class:`ManeuverFit`: what both methods give),
  :mod:`~flowangles.calibration.calibrator` (:func:`calibrate`: many maneuvers at once by
  the output error method), :mod:`~flowangles.calibration.two_step` with
  :mod:`~flowangles.calibration.two_step_filter` (step 1: Kalman filter and smoother) and
  :mod:`~flowangles.calibration.two_step_fit` (step 2: Eq. 5 on the smoothed flow angles);
* the checks: :mod:`~flowangles.calibration.checks` (the parameters to estimate; the
  channels: :mod:`flowangles.model.maneuver_channels`),
  :mod:`~flowangles.calibration.data_compatibility` (the data before the estimation; its
  rooms :mod:`~flowangles.calibration.compatibility_result`,
  :mod:`~flowangles.calibration.increment_fits`, :mod:`~flowangles.calibration.attitude_units`,
  :mod:`~flowangles.calibration.air_data_units`, :mod:`~flowangles.calibration.record_faults`),
  :mod:`~flowangles.calibration.fit_plausibility` (the fit before success);
* the files: :mod:`~flowangles.calibration.io` (campaign in, results out),
  :mod:`~flowangles.calibration.estimates_json` (the ``estimates.json`` document of a result),
  :mod:`~flowangles.calibration.estimates_file` (``estimates.json`` read back),
  :mod:`~flowangles.calibration.fit_histories` (the time histories of a result, measured and
  model);
  :mod:`~flowangles.calibration.plots`.

Importable from here (each loaded on first use)::

    from flowangles.calibration import calibrate, CalibrationConfig, CalibrationResult
    from flowangles.calibration import two_step_calibrate, read_estimates, EstimatesFile
"""

from flyby._lazy import lazy_api

_API = {
    "calibrate": "flowangles.calibration.calibrator",
    "CalibrationConfig": "flowangles.calibration.calibrator",
    "CalibrationResult": "flowangles.calibration.calibrator",
    "two_step_calibrate": "flowangles.calibration.two_step",
    "read_estimates": "flowangles.calibration.estimates_file",
    "EstimatesFile": "flowangles.calibration.estimates_file",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.calibration", _API, globals())

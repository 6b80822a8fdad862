"""flowangles: five-hole probe flow-angle calibration.

Flight-path reconstruction and the output error method (paper Eq. 4-10), the Kalman filter
and smoother on wind-box maneuvers (Eq. 11-12), the flight-test simulator that provides data
with known truth, and the diagnosis of model discrepancies.

The public Python API, importable from here (each loaded on first use, so that the command
line starts fast)::

    from flowangles import calibrate, CalibrationConfig          # Eq. 4-10 on arrays
    from flowangles import calibrate_windbox, WindboxConfig      # Eq. 11-12 on arrays
    from flowangles import diagnose, DiagnosisConfig             # what the model left out
    from flowangles import read_campaign, load_maneuvers, calibration_config   # from files
    from flowangles import channels_from_table                   # a DataFrame's columns
    from flowangles import run_parallel                          # many items on Dask
    from flowangles import read_estimates, read_windbox, read_diagnosis   # result files,
                                                   # read back into frozen objects
"""

from flyby._lazy import lazy_api
from flyby._version import VERSION as __version__  # written once, in flyby/_version.py

_API = {
    "calibrate": "flowangles.calibration.calibrator",
    "CalibrationConfig": "flowangles.calibration.calibrator",
    "CalibrationResult": "flowangles.calibration.calibrator",
    "calibrate_windbox": "flowangles.windbox.calibration",
    "WindboxConfig": "flowangles.windbox.calibration",
    "diagnose": "flowangles.diagnosis.search", "DiagnosisConfig": "flowangles.diagnosis.search",
    "read_campaign": "flowangles.campaign",
    "load_maneuvers": "flowangles.calibration.io",
    "calibration_config": "flowangles.calibration.io",
    "channels_from_table": "flowangles.frames",
    "run_parallel": "flowangles.batch",
    "read_estimates": "flowangles.calibration.estimates_file",
    "EstimatesFile": "flowangles.calibration.estimates_file",
    "ParameterEstimate": "flowangles.calibration.estimates_file",
    "read_windbox": "flowangles.windbox.results_file",
    "WindboxFile": "flowangles.windbox.results_file",
    "read_diagnosis": "flowangles.diagnosis.results_file",
    "DiagnosisFile": "flowangles.diagnosis.results_file",
}

__all__ = ["__version__", *_API]

__getattr__, __dir__ = lazy_api("flowangles", _API, globals())

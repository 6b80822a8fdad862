"""flyby: static pressure calibration from tower flybys.

From photographs taken at a tower to the height of the aircraft above the runway, to the
reference static pressure (paper Eq. 1-2), to the position error of the static sources.
This package is upstream of :mod:`flowangles` and never imports it.

The public Python API, importable from here (each loaded on first use)::

    from flyby import read_site, read_photos, process_folder      # photographs to heights
    from flyby import read_flight_log, static_from_files           # heights to dp(V)
    from flyby import calibrate_static, fit_polynomial             # the fits on arrays
    from flyby import read_position_error_file, read_flybys_csv    # result files, read back
"""

from flyby._lazy import lazy_api
from flyby._version import VERSION as __version__  # written once, in flyby/_version.py

_API = {
    "read_site": "flyby.io.site", "read_photos": "flyby.io.site",
    "process_folder": "flyby.photogrammetry.process",
    "read_flight_log": "flyby.static.static_io", "static_from_files": "flyby.static.static_io",
    "calibrate_static": "flyby.static.static_calibration",
    "fit_polynomial": "flyby.static.position_error",
    "read_flybys_csv": "flyby.io.flybys_file",
    "Finding": "flyby.findings",
    "read_position_error_file": "flyby.static.position_error_file",
    "PositionErrorFile": "flyby.static.position_error_file",
}

__all__ = ["__version__", *_API]

__getattr__, __dir__ = lazy_api("flyby", _API, globals())

"""flowangles: five-hole probe flow-angle calibration.

Flight-path reconstruction and the output error method (paper Eq. 4-10), the Kalman filter
and smoother on wind-box maneuvers (Eq. 11-12), the flight-test simulator that provides data
with known truth, and the diagnosis of model discrepancies.
"""

from importlib import metadata as _metadata

try:                       # the version is written once, in pyproject.toml
    __version__ = _metadata.version("airdata-calibration")
except _metadata.PackageNotFoundError:      # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]

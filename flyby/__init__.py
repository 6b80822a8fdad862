"""flyby: static pressure calibration from tower flybys.

From photographs taken at a tower to the height of the aircraft above the runway, to the
reference static pressure (paper Eq. 1-2), to the position error of the static sources.
This package is upstream of :mod:`flowangles` and never imports it.
"""

from importlib import metadata as _metadata

try:                       # the version is written once, in pyproject.toml
    __version__ = _metadata.version("airdata-calibration")
except _metadata.PackageNotFoundError:      # a source tree that was never installed
    __version__ = "0+unknown"

__all__ = ["__version__"]

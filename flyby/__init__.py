"""flyby: static pressure calibration from tower flybys.

From photographs taken at a tower to the height of the aircraft above the runway, to the
reference static pressure (paper Eq. 1-2), to the position error of the static sources.
This package is upstream of :mod:`flowangles` and never imports it.
"""

__version__ = "0.1.0"

__all__ = ["__version__"]

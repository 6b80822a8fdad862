"""The interactive point picker of ``flyby pick`` (matplotlib; headless OpenCV has no GUI).

* :mod:`~flyby.gui.picker` (the picker), :mod:`~flyby.gui.picker_points` (the automatic
  detections it shows beside the picks).

Importable from here (each loaded on first use)::

    from flyby.gui import PointPicker, automatic_points
"""

from flyby._lazy import lazy_api

_API = {
    "PointPicker": "flyby.gui.picker",
    "AutoPoints": "flyby.gui.picker_points",
    "automatic_points": "flyby.gui.picker_points",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.gui", _API, globals())

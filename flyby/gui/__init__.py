"""The interactive point picker of ``flyby pick`` (matplotlib; headless OpenCV has no GUI).

* :mod:`~flyby.gui.picker` (the picker), :mod:`~flyby.gui.picker_points` (the automatic
  detections it shows beside the picks).
"""

"""The files of the tower flyby: what users bring and what the commands write.

* inputs: :mod:`~flyby.io.site` (``site.toml``, ``photos.csv``), :mod:`~flyby.io.tomlfile`,
  :mod:`~flyby.io.flightdata` (one file per maneuver in SI channels) with
  :mod:`~flyby.io.flightformats` (text, MATLAB), :mod:`~flyby.io.columnar_formats` (MATLAB
  v7.3, Parquet), :mod:`~flyby.io.ulog` (PX4), :mod:`~flyby.io.dataflash` (ArduPilot),
  :mod:`~flyby.io.channelmap`, :mod:`~flyby.io.units`, :mod:`~flyby.io.picks`;
* the checks before anything is computed: :mod:`~flyby.io.photo_checks`,
  :mod:`~flyby.io.flyby_checks`, :mod:`~flyby.io.image_header`, :mod:`~flyby.io.input_limits`;
* the results: :mod:`~flyby.io.flybys_file` (``flybys.csv``), :mod:`~flyby.io.atomic`
  (atomic writes), :mod:`~flyby.io.result_set` (results written as one unit) with
  :mod:`~flyby.io.output_folder` (the folder checked first) and :mod:`~flyby.io.file_names`
  (file names from data, paths kept inside their folder).

Importable from here (each loaded on first use)::

    from flyby.io import read_site, read_photos, read_flybys_csv
"""

from flyby._lazy import lazy_api

_API = {
    "read_site": "flyby.io.site",
    "read_photos": "flyby.io.site",
    "read_flybys_csv": "flyby.io.flybys_file",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flyby.io", _API, globals())

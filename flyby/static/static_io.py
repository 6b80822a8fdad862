"""Files of ``flyby static``: from the photo folder and the flight log to the position error.

Reads ``site.toml``, ``flybys.csv`` and the flight log; writes ``position_error.json`` (the
figures of the paper's Fig. 4-6 are :func:`flyby.static.plots.write_figures`, called by the
command beside it). The numerics are in :mod:`flyby.static.flyby_passes` and
:mod:`flyby.static.static_calibration`.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from flyby.io.atomic import write_json
from flyby.io.flightdata import FlightData, read_flight_data
from flyby.io.flyby_checks import check_flyby_rows
from flyby.io.flybys_file import read_flybys_csv
from flyby.io.site import Site
from flyby.physics.reference_pressure import RunwayAtmosphere, reference_point_height_from_radio
from flyby.static.flyby_passes import (
    PassWindow,
    PhotoHeight,
    StaticSources,
    build_pass_points,
    reduce_log,
)
from flyby.static.static_calibration import StaticCalibration, calibrate_static

__all__ = ["STATIC_ANALYSIS", "STATIC_CHANNELS", "read_flight_log", "static_from_files",
           "write_static_outputs", "radio_height_function"]

STATIC_ANALYSIS = "static position error (flyby static)"
STATIC_CHANNELS = ("t", "pst", "pst_nb", "ptot", "oat")


def read_flight_log(path: str | os.PathLike, channel_map=None) -> FlightData:
    """The flight log of the flybys, with the channels the static analysis needs.

    Gaps between passes are allowed (recorders often run only during the passes); a gap
    within a pass's window flags that pass.
    """
    fd = read_flight_data(path, channel_map, max_gap_factor=None)
    fd.require(STATIC_CHANNELS, STATIC_ANALYSIS)
    return fd


def _require_attitude(fd: FlightData, site: Site) -> None:
    if site.static_port_m is not None or site.noseboom_static_m is not None:
        fd.require(["theta"], STATIC_ANALYSIS + " with the static source positions of "
                   f"{site.path or 'site.toml'}")


def _log_dict(fd: FlightData) -> dict[str, np.ndarray]:
    log = {k: fd[k] for k in STATIC_CHANNELS}
    for k in ("phi", "theta"):
        if k in fd:
            log[k] = fd[k]
    if "flaps" in fd.extra:
        log["flaps"] = np.asarray(fd.extra["flaps"], dtype=float)
    return log


def radio_height_function(fd: FlightData, site: Site):
    """``radio(t0, t1)``: the radio altimeter's height of the reference point [m] averaged
    over ``[t0, t1]`` (NaN outside the log), the antenna lever arm of `site` moved through
    the log's attitude; None when the log has no ``h_rad``."""
    if "h_rad" not in fd:
        return None
    antenna = getattr(site, "radio_antenna_m", None)
    h = fd["h_rad"]
    if antenna is not None and "theta" in fd:
        phi = fd["phi"] if "phi" in fd else np.zeros_like(h)
        h = reference_point_height_from_radio(h, phi, fd["theta"], antenna, np.zeros(3))

    def radio_height(t0: float, t1: float) -> float:
        return reduce_log(fd.t, h, t0, t1)

    return radio_height


def static_from_files(site: Site, flybys_csv: str | os.PathLike, flight: FlightData, *,
                      window: float = 4.0, method: str = "mean", degree: int = 2,
                      level: float = 0.95) -> StaticCalibration:
    """Build the passes from `flybys_csv` and `flight`, and fit both static sources.

    Photo times outside the flight log give passes flagged with the reason (never a fit on
    rows without flight data); photos of cameras not in `site` are an error; heights outside
    3-300 m and photos of a pass that disagree are flagged, a file whose heights are mostly
    outside refused (:func:`flyby.io.flyby_checks.check_flyby_rows`).
    """
    rows = read_flybys_csv(flybys_csv)
    cams = set(site.camera_names)
    for r in rows:
        if r.camera not in cams:
            raise ValueError(f"{flybys_csv}: photo {r.file!r} names camera {r.camera!r}, "
                             f"not in {site.path or 'site.toml'} ({', '.join(sorted(cams))})")
    rows = check_flyby_rows(rows, site, flybys_csv)   # heights credible, passes agree
    _require_attitude(flight, site)
    photos: list[PhotoHeight] = [r.photo_height() for r in rows]
    points = build_pass_points(
        photos, _log_dict(flight),
        RunwayAtmosphere(site.runway_elevation_m, site.qnh_pa, site.t0_k),
        window=PassWindow(window, method), radio_height=radio_height_function(flight, site),
        sources=StaticSources(site.static_port_m, site.noseboom_static_m))
    return calibrate_static(points, degree=degree, level=level)


def write_static_outputs(cal: StaticCalibration, out_dir: str | os.PathLike,
                         extra: dict | None = None) -> dict[str, Path]:
    """Write ``position_error.json`` (with `extra` as its ``provenance``) into `out_dir`.

    Returns ``{"json": path}``; the figures are :func:`flyby.static.plots.write_figures`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = cal.to_json()
    if extra:
        doc["provenance"] = extra
    return {"json": write_json(out / "position_error.json", doc)}

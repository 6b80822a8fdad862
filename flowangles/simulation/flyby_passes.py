"""Tower flybys of the simulated campaign: the site (runway, cameras, surveyed lights) and the
truth of each photograph.

The runway frame has x along the centreline in the runway heading, y to the left, z up, its
origin on the centreline abeam the tower, at runway elevation. Each pass is photographed by
the two tower cameras near the moment the aircraft's reference station (on the fuselage axis,
:data:`REFERENCE_STATION` aft of the nose tip) is abeam the tower, each off by the pass's
random shutter offset. :class:`PhotoTruth` holds the true position and attitude at the photo
time, from which the photogrammetry's height is judged.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flowangles.simulation.aircraft import dcm_body_from_ned
from flowangles.simulation.config import ManeuverSpec, SimulationConfig, wrap_deg
from flowangles.simulation.sensors import TrueSample

__all__ = ["NOSE_TIP", "REFERENCE_STATION", "PhotoTruth", "runway_from_ned", "tower_cameras",
           "site_document", "pass_photos", "flyby_log_channels"]

NOSE_TIP = np.array([6.6, 0.0, 0.5])   # nose tip from the c.g., body axes [m]
REFERENCE_STATION = 6.0                # reported point, aft of the nose tip on the axis [m]
TruthFunction = Callable[[NDArray], TrueSample]


@dataclass(frozen=True)
class PhotoTruth:
    """The truth of one photograph (runway frame: x along the centreline, y left, z up)."""

    file: str
    camera: str
    time: float                      # flight-data clock [s]
    cg_position_m: NDArray           # (3,) c.g. [m]
    reference_position_m: NDArray    # (3,) reference station [m]
    reference_height_m: float        # height of the reference station above the runway [m]
    nose_position_m: NDArray         # (3,) nose tip [m]
    rotation: NDArray                # (3, 3) body axes to runway frame
    euler_ned: NDArray               # (3,) phi, theta, psi [rad] (NED)
    heading_runway: float            # psi minus runway heading [rad]


def runway_from_ned(heading: float) -> NDArray:
    """Rotation (3, 3) from NED to the runway frame (x along `heading` [rad], y left, z up)."""
    c, s = np.cos(heading), np.sin(heading)
    return np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])


def tower_cameras(config: SimulationConfig) -> tuple[dict[str, Any], ...]:
    """The two tower cameras ``east`` and ``west``, true values: position in the runway frame
    [m], focal length and principal point [px], distortion, orientation [deg] (the site file
    gets a rounded first guess of the orientation). The same for every `config`."""
    common = {"image_size_px": [5472, 3648]}
    return (
        {"name": "east", "position_m": [-1.5, -152.0, 31.0], "focal_px": 5400.0,
         "principal_px": [2740.2, 1821.5], "distortion": [-0.05, 0.03, 0.0, 0.0, 0.0],
         "orientation_deg": [89.2, -3.6, 0.4], **common},
        {"name": "west", "position_m": [1.5, -152.0, 31.5], "focal_px": 5600.0,
         "principal_px": [2731.8, 1826.9], "distortion": [-0.04, 0.02, 0.0, 0.0, 0.0],
         "orientation_deg": [91.1, -4.3, -0.3], **common})


def site_document(config: SimulationConfig, cams: Sequence[Mapping[str, Any]]
                  ) -> dict[str, Any]:
    """The ``site.toml`` document of the flyby folder: runway, atmosphere (with the tower
    barometer reading [hPa], biased by ``config.tower_barometer_bias_hpa``), aircraft, the
    cameras `cams` of :func:`tower_cameras` with rounded orientations, and two rows of
    surveyed runway lights [m]."""
    atm = config.atmosphere
    tower_elev = config.runway_elevation + 2.0
    p_tower = float(atm.pressure(tower_elev)) / 100.0 + config.tower_barometer_bias_hpa
    lights = []
    for side, y in (("N", -22.5), ("S", 22.5)):
        for k, x in enumerate(np.arange(-90.0, 90.1, 15.0)):
            lights.append({"name": f"{side}{k + 1:02d}", "position_m": [float(x), y, 0.3]})
    cameras = [{**c, "orientation_deg": [90.0, -4.0, 0.0]} for c in cams]
    return {"runway": {"elevation_m": config.runway_elevation},
            "atmosphere": {"qnh_hpa": config.qnh_hpa, "t0_degc": config.t0_degc,
                           "tower_pressure_hpa": round(p_tower, 2),
                           "tower_elevation_m": tower_elev},
            "aircraft": {"fuselage_length_m": 20.6, "fuselage_diameter_m": 2.8,
                         "reference_station_m": REFERENCE_STATION,
                         **_declared_positions(config)},
            "camera": cameras, "light": lights}


def _declared_positions(config: SimulationConfig) -> dict[str, list[float]]:
    """Radio altimeter antenna and static sources from the reference point, body axes [m],
    as the site file declares them (the noseboom's static orifices at the probe)."""
    ref = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    eff = config.effects
    declared_probe = np.asarray(eff.probe_position) + np.asarray(eff.probe_position_error)
    return {name: [round(float(v), 4) for v in np.asarray(pos, dtype=float) - ref]
            for name, pos in (("radio_antenna_m", eff.radalt_position),
                              ("static_port_m", eff.static_port_position),
                              ("noseboom_static_m", declared_probe))}


def _photo(cam: str, t_local: float, spec: ManeuverSpec, truth_at: TruthFunction,
           config: SimulationConfig) -> PhotoTruth:
    """The truth of camera `cam`'s photo of pass `spec` at local time `t_local` [s]."""
    s = truth_at(np.array([t_local]))
    x = s.x[0]
    psi_r = np.radians(wrap_deg(config.runway_heading_deg))
    rw = runway_from_ned(psi_r)
    dcm_t = dcm_body_from_ned(x[6], x[7], x[8]).T
    cg_ned = np.array([x[9], x[10], -(x[11] - config.runway_elevation)])
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    cg, ref, nose = (rw @ (cg_ned + dcm_t @ r) for r in (np.zeros(3), ref_body, NOSE_TIP))
    return PhotoTruth(f"{spec.name}_{cam}.jpg", cam, spec.start_time + t_local, cg, ref,
                      float(ref[2]), nose, rw @ dcm_t, x[6:9].copy(), float(x[8] - psi_r))


def pass_photos(spec: ManeuverSpec, truth_at: TruthFunction, config: SimulationConfig
                ) -> list[PhotoTruth]:
    """The photos of pass `spec` flown as `truth_at` (local time [s] to the true flight):
    each camera shoots near the moment the reference station is abeam the tower (x = 0),
    off by the pass's random shutter offsets ``params["shot_<camera>"]`` [s].

    Raises ValueError if the aircraft does not pass the tower during the pass.
    """
    t = np.arange(0.0, spec.duration, 0.1)
    s = truth_at(t)
    psi_r = np.radians(wrap_deg(config.runway_heading_deg))
    rw = runway_from_ned(psi_r)
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    dcm = dcm_body_from_ned(s.x[:, 6], s.x[:, 7], s.x[:, 8])
    x_ref = (rw[0, 0] * s.x[:, 9] + rw[0, 1] * s.x[:, 10]
             + np.einsum("j,nkj,k->n", rw[0], dcm, ref_body))
    if not (x_ref[0] < 0 < x_ref[-1]):
        raise ValueError(f"flyby {spec.name}: the aircraft does not pass the tower")
    t_abeam = float(np.interp(0.0, x_ref, t))
    return [_photo(cam, t_abeam + spec.params.get(f"shot_{cam}", 0.0), spec,
                   truth_at, config) for cam in ("east", "west")]


def flyby_log_channels(passes: Sequence[Mapping[str, NDArray]]) -> dict[str, NDArray]:
    """The flight log of the tower passes: the recorded channels of each pass (in the order
    of the flight-data clock) one after the other. The recorder runs during the passes only,
    so the time has gaps between them. Empty if there is no pass."""
    if not passes:
        return {}
    return {k: np.concatenate([p[k] for p in passes]) for k in passes[0]}

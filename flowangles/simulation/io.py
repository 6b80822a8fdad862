"""Files of ``flowangles simulate``: the campaign folder, the flyby folder and ``truth.json``.

::

    DIR/campaign/campaign.toml      one [[maneuver]] per CSV; only what a real campaign file
                                    states (declared sensor positions, manufacturer's K, QNH)
    DIR/campaign/<maneuver>.csv     recorded channels (contract names, SI, radians), plus
                                    control surfaces de, da, dr [rad] and flaps [deg]
    DIR/campaign/flyby_log.csv      the flight log of all tower passes (kind "flyby"; the
                                    recorder ran during the passes only, so t has gaps)
    DIR/flyby/site.toml             runway, atmosphere, aircraft, cameras, surveyed lights
    DIR/flyby/photos.csv            one row per photograph (time on the flight-data clock);
                                    the images are rendered separately
    DIR/truth.json                  every true value and effect

GPS channels (wind boxes) hold each fix until the next; the ``gps_time`` column gives the
time of the fix a row holds.
"""

from __future__ import annotations

import os
from dataclasses import asdict, fields
from pathlib import Path
from typing import Any

import numpy as np

from flowangles.simulation.simulator import (
    NOSE_TIP,
    REFERENCE_STATION,
    Campaign,
    SimulationConfig,
    flight_condition,
)
from flyby.io.atomic import write_json

__all__ = ["MANUFACTURER_K", "FLYBY_LOG", "write_simulation", "truth_document",
           "campaign_tables", "condition_summary"]

MANUFACTURER_K = 0.079      # the manufacturer's sensitivity [1/deg] stated in campaign.toml
FLYBY_LOG = "flyby_log.csv"


def campaign_tables(campaign: Campaign) -> dict[str, Any]:
    """The tables of ``campaign.toml``: what the flight-test engineer knows, no truth."""
    cfg = campaign.config
    eff = cfg.effects
    aircraft = {"probe_position_m": eff.declared("probe").tolist(),
                "imu_position_m": eff.declared("imu").tolist(),
                "gps_antenna_m": eff.declared("gps").tolist(),
                "static_port_position_m": list(map(float, eff.static_port_position))}
    probe = (None if eff.vanes == "replace" else
             {"k_alpha_per_deg": MANUFACTURER_K, "k_beta_per_deg": MANUFACTURER_K})
    maneuvers = [{"file": m.file, "kind": m.spec.kind, "name": m.spec.name}
                 for m in campaign.maneuvers if m.spec.kind != "flyby"]
    if campaign.flyby_log:
        maneuvers.append({"file": FLYBY_LOG, "kind": "flyby", "name": "flyby_log"})
    return {"name": f"Five-hole probe calibration, simulated campaign (seed {cfg.seed})",
            "aircraft": aircraft, "probe": probe, "maneuvers": maneuvers,
            "atmosphere": {"qnh_hpa": cfg.qnh_hpa, "t0_degc": cfg.t0_degc}}


def _config_dict(cfg: SimulationConfig) -> dict[str, Any]:
    out = {f.name: getattr(cfg, f.name) for f in fields(cfg)}
    out["effects"] = asdict(cfg.effects)
    out["aircraft"] = asdict(cfg.aircraft)
    return out


def truth_document(campaign: Campaign) -> dict[str, Any]:
    """Every true value of the simulation, for ``truth.json``.

    ``parameters`` uses the names and units of ``estimates.json`` (K at Mach <= 0.5). Each
    maneuver has ``x0`` (the 12 states of :mod:`flowangles.simulation.aircraft` at its first sample,
    velocity over ground), ``v_air0`` and ``x0_fpr`` = [u, v, w, phi, theta, psi, h] with the
    air-relative body velocity, the initial state of the flight-path reconstruction.
    """
    cfg = campaign.config
    eff = cfg.effects
    k_a = eff.k_alpha_per_deg[0]
    params = {"K_alpha": k_a, "K_beta": eff.k_beta_per_deg[0], "bias_pda": eff.bias_pda,
              "bias_pdb": eff.bias_pdb, "tau_alpha": eff.tau_alpha, "tau_beta": eff.tau_beta,
              "tau_q": eff.tau_q, "tau_pdyn": eff.tau_pdyn}
    for i, ax in enumerate("xyz"):
        params[f"bias_a{ax}"] = eff.bias_accel[i]
    for i, ax in enumerate("pqr"):
        params[f"bias_{ax}"] = eff.bias_gyro[i]
    if eff.vanes != "none":
        params.update({"f_alpha": eff.vane_f_alpha, "f_beta": eff.vane_f_beta,
                       "bias_alpha": eff.vane_bias_alpha, "bias_beta": eff.vane_bias_beta})
    ref_body = NOSE_TIP - np.array([REFERENCE_STATION, 0.0, 0.0])
    passes = [m.truth for m in campaign.maneuvers if m.spec.kind == "flyby"]
    photos = [{"file": p.file, "camera": p.camera, "time": p.time,
               "reference_height_m": p.reference_height_m,
               "reference_position_m": p.reference_position_m, "cg_position_m": p.cg_position_m,
               "nose_position_m": p.nose_position_m, "rotation_body_to_runway": p.rotation,
               "euler_ned_rad": p.euler_ned, "heading_runway_rad": p.heading_runway}
              for p in campaign.photos]
    return {
        "about": "truth of a flowangles simulation; body axes x fwd, y right, z down; "
                 "runway frame x along the centreline, y left, z up",
        "seed": cfg.seed,
        "parameters": params,
        "k_law": {"K_alpha": {"mach": eff.k_alpha_mach, "per_deg": eff.k_alpha_per_deg},
                  "K_beta": {"mach": eff.k_beta_mach, "per_deg": eff.k_beta_per_deg}},
        "position_error": {
            "noseboom": {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa",
                         "coefficients": eff.dp_noseboom},
            "basic": {"speed": "vcas", "speed_unit": "m/s", "unit": "Pa",
                      "coefficients": eff.dp_basic}},
        "positions_m": {"probe_true": eff.probe_position, "probe_declared": eff.declared("probe"),
                        "imu_true": eff.imu_position, "imu_declared": eff.declared("imu"),
                        "gps_antenna_true": eff.gps_antenna,
                        "gps_antenna_declared": eff.declared("gps"),
                        "radio_altimeter_antenna": eff.radalt_position,
                        "nose_tip": NOSE_TIP, "reference_station": ref_body},
        "atmosphere": {"qnh_hpa": cfg.qnh_hpa, "t0_degc": cfg.t0_degc,
                       "isa_deviation_k": cfg.atmosphere.isa_deviation,
                       "lapse_rate_k_per_m": -0.0065},
        "gps": {"origin": "north and east of the c.g. at the start of each maneuver (flybys: "
                          "of the runway-frame origin), down from mean sea level",
                "rate_hz": eff.gps_rate,
                "held_between_fixes": True},
        "effects": asdict(eff),
        "config": _config_dict(cfg),
        "maneuvers": [m.truth for m in campaign.maneuvers],
        "flyby": {"runway_elevation_m": cfg.runway_elevation,
                  "runway_heading_deg": cfg.runway_heading_deg, "passes": passes,
                  "photos": photos, "cameras": list(campaign.cameras_truth),
                  "tower_barometer_bias_hpa": cfg.tower_barometer_bias_hpa},
    }


def _write_csv(path: Path, channels: dict[str, np.ndarray]) -> None:
    from flyby.io.flightdata import write_flight_csv
    write_flight_csv(path, channels)


def _write_site(folder: Path, campaign: Campaign) -> None:
    from flowangles.simulation.photos import site_from_document
    from flyby.io.site import PhotoRecord, write_photos, write_site

    write_site(folder / "site.toml", site_from_document(campaign.site))
    write_photos(folder / "photos.csv",
                 [PhotoRecord(p.file, p.camera, p.time) for p in campaign.photos])


def write_simulation(out: str | os.PathLike, campaign: Campaign, *, photos: bool = True,
                     photo_scale: float = 0.5, progress=None) -> dict[str, Path]:
    """Write the campaign folder, the flyby folder and ``truth.json`` under `out`.

    With `photos`, the tower photographs are rendered at `photo_scale` of the cameras' full
    size (JPEG; ``site.toml`` written with intrinsics to match); `progress(done, total)` is
    called as they are written.

    Returns the paths written: ``campaign`` (folder), ``campaign_toml``, ``flyby`` (folder),
    ``truth``.
    """
    from flowangles.campaign import write_campaign_toml
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out} exists and is not a folder")
    folder = out / "campaign"
    folder.mkdir(parents=True, exist_ok=True)
    for m in campaign.maneuvers:
        if m.spec.kind != "flyby":
            _write_csv(folder / m.file, m.channels)
    if campaign.flyby_log:
        _write_csv(folder / FLYBY_LOG, campaign.flyby_log)
    tables = campaign_tables(campaign)
    toml = write_campaign_toml(folder, tables["name"], tables["aircraft"], tables["probe"],
                               tables["maneuvers"], atmosphere=tables["atmosphere"])
    flyby = out / "flyby"
    if campaign.photos:
        flyby.mkdir(parents=True, exist_ok=True)
        _write_site(flyby, campaign)
        if photos:
            from flowangles.simulation.photos import render_campaign_photos

            render_campaign_photos(campaign, flyby, scale=photo_scale, progress=progress)
    truth = write_json(out / "truth.json", truth_document(campaign))
    return {"campaign": folder, "campaign_toml": toml, "flyby": flyby, "truth": truth}


def condition_summary(campaign: Campaign) -> list[str]:
    """One line per maneuver (name, kind, FL or height, KIAS, Mach, flaps, duration)."""
    cfg = campaign.config
    lines = []
    for m in campaign.maneuvers:
        s = m.spec
        h, vt, mach = flight_condition(s, cfg.atmosphere, cfg.runway_elevation)
        where = (f"{s.height_agl_ft:5.0f} ft AGL" if s.kind == "flyby"
                 else f"FL{s.pressure_altitude_ft / 100:03.0f}     ")
        lines.append(f"{s.name:8s} {s.kind:8s} {where} {s.kias:5.0f} KIAS  M {mach:.3f}  "
                     f"flaps {s.flaps_deg:3.0f}  {s.duration:5.0f} s")
    return lines

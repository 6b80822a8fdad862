"""Files of the airspeed-and-wind calibration (``flowangles windbox`` on a pitot-static
aircraft): campaign in, ``windbox.json`` and ``pitot_wind_timehistories.npz`` out.

:func:`run_pitot_wind` is the chain behind ``flowangles windbox --airspeed-only`` (and
behind ``flowangles windbox`` when no wind-box maneuver records ``pda`` and ``pdb``,
:func:`airspeed_only`): the wind-box maneuvers of the campaign (circles, loiters or boxes,
``kind = "windbox"``; cut from a long log by ``t_start``/``t_end``) at their GPS fixes
(:func:`load_pitot_wind`), :func:`~flowangles.windbox.pitot_wind.calibrate_pitot_wind`, then the
document (:func:`pitot_wind_document`).

``windbox.json`` in this mode keeps the contract's layout: ``parameters`` holds the combined
estimate (``C_p0``, ``C_p1`` of Eq. 11 [Pa, -] where ``pdyn``, ``pst`` and ``oat`` are
recorded, else ``V_0`` [m/s]; ``K_V`` [-] always; ``wind_n``, ``wind_e`` [m/s];
``sideslip_offset_deg`` with a sideslip assumption); a term not estimated is absent (and in
``held``), the flow-angle coefficients C_A*, C_B* and ``wind_d`` are absent: the mode cannot
determine them. Beside them: ``mode`` = ``"airspeed_only"``, ``airspeed`` (the form and its
equation), ``sideslip`` (the assumption), ``status`` (``"ok"``, ``"not enough turning"``,
``"not converged"``), ``scale_committed``, ``success``, ``message``, ``observability``
(heading coverage and change, speed spread, condition, correlation of scale and wind, per
term std and whether determined), ``noise``, ``correlation`` (names and matrix), and
``maneuvers``: each maneuver fitted alone with the same keys.

``pitot_wind_timehistories.npz`` holds per maneuver ``m``: ``m/t`` [s] (GPS fixes),
``m/wind_n``, ``m/wind_e`` [m/s] and ``m/residual_airspeed`` [m/s] (and
``m/residual_sideslip`` [rad]) of the combined fit. Figures: ``windbox_airspeed_<m>.png``.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from flowangles.campaign import Campaign, read_campaign
from flowangles.windbox.pitot_wind import (
    PitotWindConfig,
    PitotWindData,
    PitotWindFit,
    PitotWindResult,
    calibrate_pitot_wind,
    pitot_wind_data,
)
from flyby.io.atomic import atomic_write_bytes, write_json

__all__ = ["airspeed_only", "fit_document", "load_pitot_wind", "pitot_wind_config",
           "pitot_wind_document", "run_pitot_wind", "write_pitot_wind"]

_OPTIONAL = ("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd", "gps_time", "pdyn", "pst",
             "oat", "vtas", "beta")
EQUATIONS = {"pdyn": "qc = C_p0 + (1 + C_p1) * pdyn_m (Eq. 11); V = a(oat) M(qc, pst)",
             "vtas": "V = K_V * vtas_m + V_0"}
SIDESLIP_TEXT = {
    "none": "not used: the airspeed magnitude |v_gps - wind| does not depend on the sideslip",
    "zero": "beta = 0 + sideslip_offset (coordinated flight) as a pseudo-measurement",
    "measured": "beta = the recorded beta + sideslip_offset as a pseudo-measurement"}


def _windboxes(campaign: Campaign):
    boxes = campaign.maneuvers_of("windbox")
    if not boxes:
        kinds = sorted({m.kind for m in campaign.maneuvers})
        raise ValueError(f"{campaign.path}: no maneuver of kind 'windbox' (kinds present: "
                         f"{', '.join(kinds)}); the airspeed-and-wind calibration needs at "
                         "least one circle, loiter or wind box declared kind = \"windbox\"")
    return boxes


def _header_has_probe(path: Path) -> bool:
    """Whether the first row of names of a text flight-data file holds ``pda`` and ``pdb``
    (a cheap look before reading the file; False when in doubt)."""
    try:
        with open(path, encoding="utf-8-sig", errors="replace") as f:
            for line in f:
                if line.strip() and not line.lstrip().startswith("#"):
                    names = {c.strip().strip('"').strip("'")
                             for c in line.replace(";", ",").replace("\t", ",").split(",")}
                    names |= set(line.split())
                    return {"pda", "pdb"} <= names
    except OSError:
        return False
    return False


def airspeed_only(campaign: Campaign) -> bool:
    """True when no wind-box maneuver of `campaign` records both ``pda`` and ``pdb``: the
    Kalman filter of Eq. 11-12 has nothing to calibrate, the airspeed-and-wind mode applies.
    A maneuver whose channel map names both, or a text file whose header does, records them
    (the file is not read); a PX4 or ArduPilot log without them in the map does not (their
    default topics carry no pda, pdb); otherwise the file is read to be sure."""
    for m in _windboxes(campaign):
        cmap = campaign.channel_map(m)
        if "pda" in cmap.entries and "pdb" in cmap.entries:
            return False
        suffix = Path(m.file).suffix.lower()
        if suffix in (".ulg", ".bin"):     # autopilot logs: pda, pdb only where mapped
            continue
        text = suffix not in (".mat", ".parquet", ".pq")
        if text and _header_has_probe(Path(m.file)):
            return False
        if campaign.load(m, allow_nan=_OPTIONAL).has("pda", "pdb"):
            return False
    return True


def load_pitot_wind(campaign: Campaign, form: str | None = None) -> list[PitotWindData]:
    """The wind-box maneuvers of `campaign` at their GPS fixes, the airspeed inputs of one
    form for all (``pdyn`` when every maneuver records ``pdyn``, ``pst``, ``oat``).

    Raises
    ------
    ValueError
        Naming the file and channel a maneuver lacks.
    """
    fds = [(m, campaign.load(m, allow_nan=_OPTIONAL)) for m in _windboxes(campaign)]
    if form is None:
        form = "pdyn" if all(fd.has("pdyn", "pst", "oat") for _, fd in fds) else "vtas"
    out = []
    for m, fd in fds:
        ch = dict(fd.channels)
        gt = ch.pop("gps_time", None)
        try:
            out.append(pitot_wind_data(ch, m.name, gt, form))
        except ValueError as exc:
            raise ValueError(f"{m.file}: {exc}") from None
    return out


def pitot_wind_config(campaign: Campaign, base: PitotWindConfig | None = None
                      ) -> tuple[PitotWindConfig, list[str]]:
    """`base` with the campaign's GPS antenna and pitot (probe) positions, and notes."""
    from dataclasses import replace

    cfg = base or PitotWindConfig()
    notes = []
    ant = campaign.aircraft.gps_antenna_m
    if ant is None:
        notes.append("[aircraft] gps_antenna_m not given: the GPS antenna taken at the c.g.")
        ant = (0.0, 0.0, 0.0)
    cfg = replace(cfg, gps_antenna_m=tuple(float(x) for x in ant),
                  pitot_position_m=tuple(float(x) for x in campaign.aircraft.probe_position_m))
    notes.append(f"sideslip: {SIDESLIP_TEXT[cfg.sideslip]}; vertical wind held at 0 m/s")
    if cfg.wind_drift is None:
        notes.append("wind constant over each maneuver")
    else:
        notes.append(f"wind a random walk of {cfg.wind_drift:g} m/s/sqrt(s), knots every "
                     f"{cfg.wind_knot_s:g} s")
    return cfg, notes


def fit_document(f: PitotWindFit) -> dict:
    """One fit as JSON: parameters, held terms, status, observability, noise, correlation."""
    return {"parameters": {k: e.to_dict() for k, e in f.parameters.items()},
            "held": dict(f.held), "airspeed": {"form": f.form, "equation": EQUATIONS[f.form]},
            "sideslip": {"mode": f.sideslip, "assumption": SIDESLIP_TEXT[f.sideslip]},
            "status": f.status, "scale_committed": f.scale_committed, "success": f.success,
            "message": f.message, "iterations": f.iterations,
            "observability": f.observability, "noise": dict(f.noise),
            "heading_change_deg": f.observability["heading_change_deg"],
            "correlation": {"names": list(f.names), "matrix": f.correlation.tolist()},
            "fixes": int(f.t.size)}


def pitot_wind_document(result: PitotWindResult, notes: Sequence[str] = (),
                        inputs: Mapping | None = None) -> dict:
    """``windbox.json`` of the airspeed-only mode (module docstring)."""
    doc = {"mode": "airspeed_only", **fit_document(result.combined)}
    doc["success"] = bool(result.success)
    doc["maneuvers"] = [dict(fit_document(m), name=m.maneuvers[0]) for m in result.maneuvers]
    doc["findings"] = []
    doc["notes"] = list(notes)
    doc["inputs"] = dict(inputs or {})
    return doc


def write_pitot_wind(out_dir: str | os.PathLike, document: Mapping, result: PitotWindResult
                     ) -> dict[str, Path]:
    """``windbox.json`` and ``pitot_wind_timehistories.npz`` into `out_dir`, atomically."""
    out = Path(out_dir)
    c = result.combined
    arrays: dict[str, np.ndarray] = {}
    start = 0
    for m in result.maneuvers:
        n = m.t.size
        sl = slice(start, start + n)
        arrays.update({f"{m.maneuvers[0]}/t": c.t[sl], f"{m.maneuvers[0]}/wind_n": c.wind[sl, 0],
                       f"{m.maneuvers[0]}/wind_e": c.wind[sl, 1],
                       f"{m.maneuvers[0]}/residual_airspeed": c.residual_airspeed[sl]})
        if c.residual_sideslip is not None:
            arrays[f"{m.maneuvers[0]}/residual_sideslip"] = c.residual_sideslip[sl]
        start += n
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return {"windbox": write_json(out / "windbox.json", document),
            "timehistories": atomic_write_bytes(out / "pitot_wind_timehistories.npz",
                                                buf.getvalue())}


def run_pitot_wind(campaign_dir: str | os.PathLike, out_dir: str | os.PathLike,
                   base: PitotWindConfig | None = None, form: str | None = None,
                   result_set=None, notes: Sequence[str] = ()):
    """Campaign -> circles/loiters/boxes -> airspeed correction and wind -> files.

    Returns ``(result, document, files, notes)``; `result_set` as for
    :func:`flowangles.windbox.io.run_windbox` (the figures:
    :func:`flowangles.windbox.pitot_wind_plots.write_figures`).
    """
    camp = read_campaign(campaign_dir)
    cfg, more = pitot_wind_config(camp, base)
    notes = [*notes, *more]
    data = load_pitot_wind(camp, form)
    result = calibrate_pitot_wind(data, cfg)
    inputs = {"campaign": str(camp.path), "maneuvers": [d.name for d in data],
              "form": data[0].form, "sideslip": cfg.sideslip, "offset": cfg.offset,
              "wind_drift": cfg.wind_drift, "wind_knot_s": cfg.wind_knot_s,
              "min_heading_coverage_deg": cfg.min_heading_coverage_deg,
              "max_scale_std": cfg.max_scale_std}
    doc = pitot_wind_document(result, notes, inputs)
    if result_set is not None:
        result_set.add_inputs({"campaign": camp.path, **{
            f"maneuver:{d.name}": camp.maneuver(d.name).file for d in data}})
    target = Path(result_set.staging) if result_set is not None else Path(out_dir)
    files = write_pitot_wind(target, doc, result)
    return result, doc, files, tuple(notes)

"""Files of the wind-box calibration: campaign in, ``windbox.json`` and time histories out.

:func:`run_windbox` is the chain behind ``flowangles windbox``: the wind-box maneuvers of a
campaign (:func:`load_windboxes`, GPS held between fixes reduced to the fixes by its
``gps_time`` column), the filter's configuration from ``campaign.toml`` and, when there is one,
the output error result ``estimates.json`` (:func:`windbox_config`: its ``bias_pda``,
``bias_pdb`` held in Eq. 12, its ``tau_alpha``, ``tau_beta`` for ``delays="fixed"``),
:func:`~flowangles.windbox.calibrate_windbox`, then ``windbox.json`` (the contract's document
plus the inputs used and the cross-check 1/C_A1 against K_alpha, :func:`windbox_document`),
``windbox_timehistories.npz`` (:func:`timehistory_arrays`), each written atomically; the
figures beside them are drawn and written by :func:`flowangles.windbox.plots.write_figures`.

``windbox_timehistories.npz`` holds, per maneuver ``m``: ``m/t`` [s] (data rate), ``m/gps_n``,
``m/gps_e``, ``m/gps_d`` measured antenna position (NaN between fixes), ``m/nav_n``,
``m/nav_e``, ``m/nav_d`` reconstructed, ``m/alpha_deg``, ``m/beta_deg`` (Eq. 12), ``m/vtas``
[m/s] (Eq. 11), and at the fixes ``m/innov_t``, ``m/innov_n``, ``m/innov_e``, ``m/innov_d`` [m]
with their predicted standard deviations ``m/innov_std_n`` ...; plus the layout the report
reads (:data:`flowangles.timehistories.TIMEHISTORY_KEYS`): ``t``, ``maneuver``,
``measured_gps_n`` ... against ``estimated_gps_n`` ..., and ``measured_vtas`` (recorded)
against ``estimated_vtas`` (Eq. 11).
"""

from __future__ import annotations

import io
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from flowangles.calibration.estimates_file import EstimatesFile, read_estimates
from flowangles.calibration.fit_histories import FitHistories
from flowangles.campaign import Campaign, read_campaign
from flowangles.windbox.airdata_navigation import gps_fixes
from flowangles.windbox.calibration import (
    STD_FACTORS,
    WindboxConfig,
    WindboxManeuver,
    calibrate_windbox,
)
from flowangles.windbox.results import ManeuverResult, WindboxResult
from flyby.findings import Finding
from flyby.io.atomic import atomic_write_bytes, write_json

__all__ = [
    "innovation_findings",
    "DEFAULT_DELAY_GRID",
    "DELAY_MODES",
    "WindboxInputs",
    "WindboxMethod",
    "WindboxRun",
    "load_windboxes",
    "read_estimates",
    "run_windbox",
    "timehistory_arrays",
    "windbox_config",
    "windbox_document",
    "write_windbox",
]

DELAY_MODES = ("auto", "profile", "none", "fixed")
DEFAULT_DELAY_GRID = (-0.1, -0.05, 0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3)
"""Delays [s] of the likelihood profile of ``delays="profile"`` (negative: a recorded signal
may lead, e.g. a clock offset between recorders)."""
_GPS = ("gps_n", "gps_e", "gps_d")
_GPSV = ("gps_vn", "gps_ve", "gps_vd")
_NEEDED = ("t", "phi", "theta", "psi", "vtas", "pda", "pdb", "pdyn") + _GPS


def load_windboxes(campaign: Campaign) -> list[WindboxManeuver]:
    """The wind-box maneuvers of `campaign`, read and validated, GPS reduced to its fixes.

    Raises
    ------
    ValueError
        Without wind-box maneuvers, or naming the file and channel a maneuver lacks.
    """
    boxes = campaign.maneuvers_of("windbox")
    if not boxes:
        kinds = sorted({m.kind for m in campaign.maneuvers})
        raise ValueError(f"{campaign.path}: no maneuver of kind 'windbox' (kinds present: "
                         f"{', '.join(kinds)}); the wind-box analysis needs at least one")
    out = []
    for m in boxes:
        fd = campaign.load(m, allow_nan=_GPS + _GPSV)
        fd.require(_NEEDED, "windbox")
        ch = dict(fd.channels)
        gt = fd["gps_time"] if "gps_time" in fd else None
        out.append(WindboxManeuver(m.name, gps_fixes(ch, gt, m.name)))
    return out


def _value(est: EstimatesFile | None, name: str) -> float | None:
    return None if est is None else est.value(name)


def windbox_config(campaign: Campaign, estimates: EstimatesFile | None = None,
                   delays: str = "auto", paper_form: bool = False,
                   delay_grid: Sequence[float] = DEFAULT_DELAY_GRID,
                   base: WindboxConfig | None = None,
                   basic_position_error: Sequence[float] | None = None
                   ) -> tuple[WindboxConfig, list[str]]:
    """The filter's configuration for `campaign`, and notes saying where each input came from.

    Parameters
    ----------
    campaign : Campaign
        Gives the GPS antenna and probe positions and the manufacturer's K.
    estimates : EstimatesFile, optional
        The output error result (:func:`read_estimates`): its ``bias_pda``, ``bias_pdb``
        [Pa] are held in Eq. 12
        (unless `paper_form`), its ``tau_alpha``, ``tau_beta`` [s] are the delays of
        ``delays="fixed"``.
    delays : {"auto", "profile", "none", "fixed"}
        Delays of ``pda``/``pdb``: from the likelihood profile over `delay_grid`, zero, or the
        output error's; ``auto`` (the default): the output error's where `estimates` hold
        them (determined far better by the dynamic maneuvers than by a wind box), else the
        profile.
    paper_form : bool
        The paper's Eq. 12 without difference-pressure biases (held at zero).
    delay_grid : sequence of float
        [s], for ``delays="profile"``.
    base : WindboxConfig, optional
        Noise model and other options (default :class:`WindboxConfig`'s).
    basic_position_error : 3 floats, optional
        The basic static system's ``c0, c1, c2`` (``position_error.json``'s ``basic`` fit,
        :func:`~flowangles.calibration.io.read_basic_position_error`). With it and the
        campaign's ``[aircraft] static_port_position_m`` the recorded ``pst`` (and ``h``,
        ``vtas``) are corrected to the c.g.'s free stream before Eq. 11, as calibrate's are.
    """
    if delays not in DELAY_MODES:
        raise ValueError(f"delays must be one of {DELAY_MODES}, got {delays!r}")
    where = campaign.path or campaign.name
    if campaign.aircraft.gps_antenna_m is None:
        raise ValueError(f"{where}: [aircraft] gps_antenna_m is needed for the wind-box "
                         "analysis (GPS antenna position from the c.g., body axes [m])")
    cfg = base or WindboxConfig()
    notes = []
    ka, kb = campaign.probe.k_alpha_per_deg, campaign.probe.k_beta_per_deg
    if ka is None or kb is None:
        notes.append(f"[probe] k_alpha_per_deg/k_beta_per_deg not given: start values "
                     f"C_A1 = 1/{cfg.k_alpha_per_deg}, C_B1 = 1/{cfg.k_beta_per_deg}")
    start = dict(cfg.start)
    if paper_form:
        start.update(bias_pda=0.0, bias_pdb=0.0)
        notes.append("paper's Eq. 12: no difference-pressure biases (held at 0 Pa)")
    elif estimates is not None and _value(estimates, "bias_pda") is not None:
        for b in ("bias_pda", "bias_pdb"):
            v = _value(estimates, b)
            if v is not None:
                start[b] = v
                notes.append(f"{b} held at {v:.1f} Pa from estimates.json (output error)")
    else:
        notes.append("no output error biases (estimates.json): bias_pda, bias_pdb held at "
                     "0 Pa as in the paper's Eq. 12; C_A1 then absorbs about "
                     "bias_pda / (K pdyn alpha)")
    kw: dict[str, Any] = {"tau_alpha": 0.0, "tau_beta": 0.0, "delay_grid": None}
    if delays == "auto":
        have = all(_value(estimates, n) is not None for n in ("tau_alpha", "tau_beta"))
        delays = "fixed" if have else "profile"
    if delays == "fixed":
        taus = {n: _value(estimates, n) for n in ("tau_alpha", "tau_beta")}
        missing = [n for n, v in taus.items() if v is None]
        if missing:
            why = ("no estimates.json was found" if estimates is None else
                   "estimates.json has no " + ", ".join(missing))
            raise ValueError(f"--delays fixed takes the delays of the output error method, but "
                             f"{why}; use --delays profile or none")
        kw.update(taus)
        notes.append(f"delays held at the output error's: tau_alpha {taus['tau_alpha']:.3f} s, "
                     f"tau_beta {taus['tau_beta']:.3f} s")
    elif delays == "profile":
        kw["delay_grid"] = tuple(float(x) for x in delay_grid)
        notes.append("delays of pda and pdb from the filter's likelihood profile over "
                     f"{kw['delay_grid'][0]:g}..{kw['delay_grid'][-1]:g} s")
    else:
        notes.append("no time delays (as in the paper)")
    cfg = replace(cfg, k_alpha_per_deg=ka or cfg.k_alpha_per_deg,
                  k_beta_per_deg=kb or cfg.k_beta_per_deg,
                  gps_antenna_m=tuple(float(x) for x in campaign.aircraft.gps_antenna_m),
                  probe_position_m=tuple(float(x) for x in campaign.aircraft.probe_position_m),
                  start=start, estimate_pressure_biases=False, **kw)
    port = campaign.aircraft.static_port_position_m
    if basic_position_error is not None:
        cfg = replace(cfg, pst_position_error=tuple(float(c) for c in basic_position_error))
        notes.append("pst corrected by the basic static system's position error "
                     "(position_error.json)")
    if port is not None:
        cfg = replace(cfg, static_port_position_m=tuple(float(x) for x in port))
        notes.append("pst corrected from the static ports to the c.g. ([aircraft] "
                     "static_port_position_m)")
    return cfg, notes


def _ratio(value: float, std: float) -> tuple[float, float]:
    return 1.0 / value, std / value**2


def windbox_document(result: WindboxResult, estimates: EstimatesFile | None = None,
                     notes: Sequence[str] = (), inputs: Mapping | None = None) -> dict:
    """``windbox.json``: the contract's document, the inputs used and the cross-check.

    ``cross_check`` holds for ``K_alpha`` (``K_beta``): ``windbox`` = 1/C_A1 (1/C_B1) with
    ``std(C) / C^2`` [1/deg], and when `estimates` has it ``output_error`` (value, std),
    ``difference`` (wind box minus output error), its ``difference_std`` (both std combined:
    independent maneuvers) and ``z`` = difference / difference_std.
    """
    doc = result.to_windbox_json()
    cross = {}
    for k, c in (("K_alpha", "C_A1"), ("K_beta", "C_B1")):
        e = result.parameters[c]
        v, s = _ratio(e.value, e.std)
        entry: dict[str, Any] = {"windbox": {"value": v, "std": s, "unit": "1/deg",
                                             "from": f"1/{c}"}}
        oe = None if estimates is None else estimates.parameters.get(k)
        if oe is not None:
            so = math.nan if oe.std is None else oe.std
            d, sd = v - oe.value, math.hypot(s, so)
            entry.update(output_error={"value": oe.value, "std": so, "unit": "1/deg"},
                         difference=d, difference_std=sd,
                         z=d / sd if sd > 0 and math.isfinite(sd) else math.nan)
        cross[k] = entry
    doc["cross_check"] = cross
    doc["std_factors"] = {
        **{k: dict(v) for k, v in STD_FACTORS.items()},
        "explanation": "each box's std of these parameters is the smoother's times the factor "
                       "of its GPS (slower than the data, or at every sample; the box's "
                       "noise.std_factors says which it got), measured as the RMS of "
                       "(estimate - truth)/std over simulated boxes at other settings "
                       "(benchmarks/windbox_settings.py); 1 for the parameters not named"}
    doc["inputs"] = dict(inputs or {})
    doc["notes"] = list(notes)
    doc["findings"] = innovation_findings(doc.get("maneuvers", []))
    return doc


def innovation_findings(maneuvers: Sequence[Mapping]) -> list[dict]:
    """Findings of the filter's own discipline: innovations that are not white, or whose
    normalized squared value (NIS) is outside its chi-square bounds, name what the filter
    left out (as ``diagnosis.json`` names effects): a time delay or turbulence, each a
    :class:`~flyby.findings.Finding` in its JSON form."""
    out = []
    for m in maneuvers:
        inn = m.get("innovations", {})
        w, nis = inn.get("whiteness", {}), inn.get("nis", {})
        delays = {k: v for k, v in (m.get("time_delays") or {}).items() if v}
        if w and not w.get("white", True):
            effect = "turbulence" if delays else "time_delay"
            out.append(Finding(
                effect, None, w.get("fraction_outside"), None, "-",
                (f"{m.get('name')}: the innovations are not white "
                 f"({100 * w.get('fraction_outside', 0):.0f} % of the "
                 f"autocorrelations beyond +-{w.get('bound', 0):.3f}): "
                 + ("turbulence or an unmodelled dynamic remains; the filter "
                    "error method or more process noise would account for it"
                    if delays else "time delays of pda/pdb are probably left "
                    "out: try --delays profile or --delays fixed")),
                m.get("name")).to_dict())
        if nis and not nis.get("consistent", True) and nis.get("mean", 0) > nis.get("upper", 0):
            out.append(Finding(
                "turbulence", None, nis.get("mean"), None, "-",
                (f"{m.get('name')}: mean NIS {nis.get('mean'):.3f} above its "
                 f"bound {nis.get('upper'):.3f}: the data vary more than the "
                 "filter's noise model allows (turbulence, or a term left out)"),
                m.get("name")).to_dict())
    return out


def _maneuver_arrays(m: ManeuverResult) -> dict[str, np.ndarray]:
    n = m.t_data.size
    gps = np.full((n, 3), np.nan)
    gps[m.fix_index] = m.gps
    a = {"t": m.t_data, "alpha_deg": np.degrees(m.alpha), "beta_deg": np.degrees(m.beta),
         "vtas": m.vtas, "innov_t": m.t}
    for j, x in enumerate("ned"):
        a[f"gps_{x}"] = gps[:, j]
        a[f"nav_{x}"] = m.nav_antenna[:, j]
        a[f"innov_{x}"] = m.innovations[:, j]
        a[f"innov_std_{x}"] = m.innovation_std[:, j]
    if m.innovations.shape[1] == 6:
        for j, x in enumerate("ned"):
            a[f"innov_v{x}"] = m.innovations[:, 3 + j]
            a[f"innov_std_v{x}"] = m.innovation_std[:, 3 + j]
    return a


def timehistory_arrays(result: WindboxResult,
                       recorded_vtas: Mapping[str, np.ndarray] | None = None
                       ) -> dict[str, np.ndarray]:
    """Arrays of ``windbox_timehistories.npz`` (module docstring), plain numpy, no objects.

    Parameters
    ----------
    result : WindboxResult
    recorded_vtas : mapping of maneuver name to ndarray, optional
        The recorded true airspeed [m/s] for ``measured_vtas`` (else that channel is left out).
    """
    out: dict[str, np.ndarray] = {}
    report: dict[str, list] = {"t": [], "maneuver": []}
    for m in result.maneuvers:
        a = _maneuver_arrays(m)
        out.update({f"{m.name}/{k}": np.asarray(v, dtype=float) for k, v in a.items()})
        report["t"].append(m.t_data)
        report["maneuver"].append(np.full(m.t_data.size, m.name))
        for x in "ned":
            report.setdefault(f"measured_gps_{x}", []).append(a[f"gps_{x}"])
            report.setdefault(f"estimated_gps_{x}", []).append(a[f"nav_{x}"])
        if recorded_vtas is not None and m.name in recorded_vtas:
            report.setdefault("measured_vtas", []).append(np.asarray(recorded_vtas[m.name],
                                                                     dtype=float))
            report.setdefault("estimated_vtas", []).append(m.vtas)
    if len(report.get("measured_vtas", [])) != len(result.maneuvers):
        report.pop("measured_vtas", None)
        report.pop("estimated_vtas", None)
    # the report's part in the one layout of the time-history files (FitHistories)
    out.update(FitHistories.from_arrays({k: np.concatenate(v) for k, v in report.items()},
                                        "windbox time histories").arrays())
    return out


def write_windbox(out_dir: str | os.PathLike, document: Mapping,
                  arrays: Mapping[str, np.ndarray]) -> dict[str, Path]:
    """Write ``windbox.json`` and ``windbox_timehistories.npz`` into `out_dir`, atomically."""
    out = Path(out_dir)
    buf = io.BytesIO()
    np.savez_compressed(buf, **{k: np.asarray(v) for k, v in arrays.items()})
    npz = atomic_write_bytes(out / "windbox_timehistories.npz", buf.getvalue())
    return {"windbox": write_json(out / "windbox.json", document), "timehistories": npz}


@dataclass(frozen=True)
class WindboxRun:
    """What :func:`run_windbox` did: the result, the document written, the files, the notes
    and the estimates.json used (None if none)."""

    result: WindboxResult
    document: dict
    files: dict[str, Path]
    notes: tuple[str, ...]
    estimates_path: Path | None


@dataclass(frozen=True)
class WindboxInputs:
    """The other steps' result files a wind-box run takes: the output error result
    (``estimates.json``: pressure biases and delays; None: the one in the output folder, if
    any) and ``flyby static``'s ``position_error.json`` (its ``basic`` fit corrects ``pst``,
    :func:`windbox_config`'s `basic_position_error`; None: not corrected)."""

    estimates: str | os.PathLike | None = None
    position_error: str | os.PathLike | None = None


@dataclass(frozen=True)
class WindboxMethod:
    """How the wind boxes are fitted, as for :func:`windbox_config`: the delay handling
    (``auto``, ``fixed``, ``profile``) with its grid [s], the paper's form of Eq. 11-12 and
    a base configuration."""

    delays: str = "auto"
    paper_form: bool = False
    delay_grid: Sequence[float] = DEFAULT_DELAY_GRID
    base: WindboxConfig | None = None


def run_windbox(campaign_dir: str | os.PathLike, out_dir: str | os.PathLike,
                inputs: WindboxInputs = WindboxInputs(),
                method: WindboxMethod = WindboxMethod(), result_set=None) -> WindboxRun:
    """Campaign -> wind boxes -> filter and smoother -> ``windbox.json`` and time histories.

    Parameters
    ----------
    campaign_dir : path-like
        Folder with ``campaign.toml`` (or the file).
    out_dir : path-like
        Output folder; an ``estimates.json`` there is used when ``inputs.estimates`` is not
        given.
    inputs : WindboxInputs
        The output error result and the position error file, if any.
    method : WindboxMethod
        The delay handling, the paper's form and a base configuration.
    result_set : flyby.io.result_set.ResultSet, optional
        A result set on `out_dir`: the files are written into its staging folder (else into
        `out_dir`), and it receives the input files (campaign, wind boxes, estimates.json)
        for its manifest.
    """
    from flowangles.calibration.io import read_basic_position_error
    from flyby.io.result_set import check_result_file

    estimates, position_error = inputs.estimates, inputs.position_error
    delays, paper_form = method.delays, method.paper_form
    camp = read_campaign(campaign_dir)
    out = Path(out_dir)
    est_path = Path(estimates) if estimates is not None else (
        out / "estimates.json" if (out / "estimates.json").is_file() else None)
    if est_path is not None and not est_path.is_file():
        raise FileNotFoundError(f"--estimates: no such file {est_path}")
    if est_path is not None:
        check_result_file(est_path, "calibrate", campaign=camp.path)
    est = read_estimates(est_path) if est_path is not None else None
    pb = None
    if position_error is not None:
        check_result_file(position_error, "static")
        pb = read_basic_position_error(position_error)
    cfg, notes = windbox_config(camp, est, delays, paper_form, method.delay_grid, method.base, pb)
    if position_error is not None and pb is None:
        notes.append(f"{position_error} has no basic fit: pst not corrected for the basic "
                     "system's position error")
    if est_path is not None:
        notes.insert(0, f"output error result: {est_path}")
    mans = load_windboxes(camp)
    result = calibrate_windbox(mans, cfg)
    used = {"campaign": str(camp.path), "estimates": None if est_path is None else
              str(est_path), "delays": delays if delays != "auto" else (
                  "profile" if cfg.delay_grid is not None else "fixed"),
              "paper_form": paper_form,
              "held": {k: cfg.start.get(k, 0.0) for k in ("bias_pda", "bias_pdb")},
              "position_error": None if position_error is None else {
                  "file": str(position_error),
                  "basic_coefficients": None if pb is None else list(pb)},
              "static_port_position_m": None if cfg.static_port_position_m is None
              else list(cfg.static_port_position_m),
              "maneuvers": [m.name for m in mans]}
    doc = windbox_document(result, est, notes, used)
    arrays = timehistory_arrays(result, {m.name: m.channels["vtas"] for m in mans})
    if result_set is not None:
        result_set.add_inputs({"campaign": camp.path, "estimates": est_path,
                               "position_error": position_error,
                               **{f"maneuver:{m.name}": camp.maneuver(m.name).file
                                  for m in mans}})
    target = Path(result_set.staging) if result_set is not None else out
    files = write_windbox(target, doc, arrays)
    return WindboxRun(result, doc, files, tuple(notes), est_path)

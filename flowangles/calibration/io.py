"""Files of ``flowangles calibrate``: campaign in, ``estimates.json`` and time histories out.

:func:`load_maneuvers` reads the maneuvers of the chosen kinds of a campaign (validated, each
file checked for the channels the flow-angle calibration needs), :func:`calibration_config`
makes the :class:`~flowangles.calibration.calibrator.CalibrationConfig` from the campaign and the
options (default model, then ``[model] estimate`` of campaign.toml, then the command line),
:func:`read_position_error` takes the noseboom correction from ``position_error.json``
(:func:`read_basic_position_error` that of the basic static system), and
:func:`write_calibration` writes, atomically,

* ``estimates.json`` -- the contract's layout plus ``provenance`` (campaign, maneuvers,
  options);
* ``fit_timehistories.npz`` -- the arrays of
  :class:`~flowangles.calibration.fit_histories.FitHistories` (signals as float32).

The figures beside them are drawn and written by :func:`flowangles.calibration.plots.write_figures`
(data files here, figures there).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

from flowangles.calibration.calibrator import (
    CalibrationConfig,
    CalibrationResult,
    calibrate,
    default_model,
)
from flowangles.calibration.fit_histories import FitHistories
from flowangles.model.fpr_layout import INPUTS, uses_vanes
from flowangles.model.maneuver_channels import select_outputs
from flowangles.timehistories import write_timehistories
from flyby.io.atomic import read_json, write_json
from flyby.io.input_limits import brief
from flyby.physics.atmosphere import G0

__all__ = ["ANALYSIS", "calibration_config", "fit_without_delays", "load_maneuvers",
           "model_names", "read_basic_position_error", "read_position_error",
           "write_calibration"]

ANALYSIS = "flow-angle calibration"


def load_maneuvers(campaign, kinds: Sequence[str], notes: list | None = None
                   ) -> tuple[dict, dict]:
    """The channels of the campaign's maneuvers of `kinds`, checked for the calibration.

    Each file passes the data-compatibility checks of
    :func:`flowangles.calibration.data_compatibility.check_compatibility` (channels in another unit
    than declared, jumps of records glued together, stuck channels) before it is used.

    Parameters
    ----------
    campaign : flowangles.campaign.Campaign
    kinds : sequence of str
        Maneuver kinds to use (``dynamic``, ``sideslip``, ``accel``, ...).
    notes : list, optional
        Receives one sentence per channel left out (stuck, e.g. a radio altimeter out of
        range), naming the maneuver, the file and the channel.

    Returns
    -------
    maneuvers : dict of str to dict of ndarray
        Per maneuver name, its channels (writable float copies) [SI], stuck ones left out.
    kinds_of : dict of str to str
        The kind of each maneuver.

    Raises
    ------
    ValueError
        No maneuver of those kinds; a file lacking a channel the calibration needs (named
        with the file and the analysis); a file failing the compatibility checks (a unit
        mistake or a jump, named with the file, the channel and the fix), or whose channel
        needed by the calibration is stuck.
    """
    chosen = [m for k in kinds for m in campaign.maneuvers_of(k)]
    chosen.sort(key=lambda m: campaign.maneuvers.index(m))
    if not chosen:
        have = sorted({m.kind for m in campaign.maneuvers})
        raise ValueError(f"{campaign.path}: no maneuver of kind {', '.join(kinds)} to calibrate "
                         f"from (kinds in the campaign: {', '.join(have)})")
    probe = campaign.probe.k_alpha_per_deg is not None or campaign.probe.k_beta_per_deg is not None
    out, kind_of = {}, {}
    for m in chosen:
        fd = campaign.load(m)
        vane = uses_vanes(fd.channels)          # what is recorded decides
        if vane and probe and notes is not None:
            notes.append(f"{m.name} ({m.file}): records the vane angles "
                         f"{', '.join(c for c in ('alpha', 'beta') if fd.has(c))} and no "
                         "pda/pdb: the vanes are calibrated; the [probe] K of campaign.toml "
                         "is not used")
        # any subset of the flow-angle sensors: an angle-of-attack vane alone will do
        angles = ("alpha", "beta") if vane else ("pda", "pdb")
        have = [c for c in angles if fd.has(c)]
        needed = list(INPUTS) + (have or list(angles)) + ([] if vane else ["pdyn"])
        fd.require(needed, ANALYSIS)
        if not fd.has("gps_vn", "gps_ve", "gps_vd"):
            fd.require(["vtas"], ANALYSIS)
            needed.append("vtas")
        left_out = _compatibility(campaign, m, fd, needed, notes)
        out[m.name] = {c: np.array(v, dtype=float) for c, v in fd.channels.items()
                       if c not in left_out}
        kind_of[m.name] = m.kind
    return out, kind_of


def _compatibility(campaign, maneuver, fd, needed: Sequence[str], notes: list | None
                   ) -> set[str]:
    """Run the data-compatibility checks on a maneuver's file: raise on errors and on stuck
    needed channels; the stuck channels to leave out (with a note each)."""
    from flowangles.calibration.data_compatibility import check_compatibility

    conventions = getattr(campaign, "conventions", None)
    result = check_compatibility(
        fd.channels, source=fd.label, imu_position_m=campaign.aircraft.imu_position_m,
        g=getattr(conventions, "gravity_m_s2", G0), rows=fd.lines)
    if result.errors:
        raise ValueError(result.message)
    stuck = [f for f in result.findings if f.kind == "stuck"]
    for f in stuck:
        if f.channels[0] in needed:
            raise ValueError(f"{f.message.split('; it is left out')[0]}; the analysis "
                             f"{ANALYSIS!r} needs it: map a working channel to "
                             f"{f.channels[0]}, or leave maneuver {maneuver.name!r} out")
    if notes is not None:
        notes.extend(f"maneuver {maneuver.name!r}: {f.message}" for f in stuck)
    return set(result.stuck)


def read_position_error(path: str | os.PathLike) -> tuple[float, float, float]:
    """Noseboom coefficients ``c0, c1, c2`` of ``position_error.json`` (dp [Pa] vs CAS [m/s])."""
    fit = _position_error_fit(path, "noseboom", required=True)
    assert fit is not None
    return fit


def read_basic_position_error(path: str | os.PathLike) -> tuple[float, float, float] | None:
    """Basic static system's coefficients ``c0, c1, c2`` of ``position_error.json`` (dp [Pa] of
    ``pst`` vs CAS [m/s]), None when the file has no ``basic`` fit."""
    return _position_error_fit(path, "basic", required=False)


def _position_error_fit(path, system: str, required: bool) -> tuple[float, float, float] | None:
    """The ``system`` fit (``noseboom``, ``basic``) of position_error.json, checked."""
    path = Path(path)
    try:
        doc = read_json(path, "position_error.json")
    except FileNotFoundError:
        raise FileNotFoundError(f"--position-error: no such file {path}") from None
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: not a readable JSON file ({exc})") from None
    nb = doc.get(system) if isinstance(doc, dict) else None
    if nb is None and not required:
        return None
    if not isinstance(nb, dict) or "coefficients" not in nb:
        raise ValueError(f"{path}: needs a {system!r} object with 'coefficients' [c0, c1, c2] "
                         "(the position_error.json of 'flyby static')")
    for key, want in (("speed", "vcas"), ("speed_unit", "m/s"), ("unit", "Pa")):
        if key in nb and nb[key] != want:
            raise ValueError(f"{path}: {system}.{key} must be {want!r}, got {brief(nb[key])}")
    c = nb["coefficients"]
    if not isinstance(c, list) or len(c) > 3 or not c or not all(
            isinstance(x, (int, float)) and np.isfinite(x) for x in c):
        raise ValueError(f"{path}: {system}.coefficients must be up to 3 finite numbers "
                         f"[c0, c1, c2], got {brief(c)}")
    c = list(map(float, c)) + [0.0] * (3 - len(c))
    speeds = np.linspace(30.0, 300.0, 28)
    worst = float(np.max(np.abs(c[0] + c[1] * speeds + c[2] * speeds ** 2)))
    if worst > 3000.0:
        raise ValueError(f"{path}: {system}.coefficients {c} give a position error of "
                         f"{worst:.3g} Pa within 30-300 m/s; static position errors are "
                         "below 30 hPa: the file is not a position error fit (or in hPa)")
    return c[0], c[1], c[2]


def _names(values: Sequence[str] | None) -> list[str]:
    """Names from repeated and/or comma-separated arguments."""
    return [n.strip() for v in values or () for n in v.split(",") if n.strip()]


def model_names(campaign, maneuvers: Mapping, estimate: Sequence[str] | None = None,
                add: Sequence[str] = (), fix: Sequence[str] = ()
                ) -> tuple[tuple[str, ...], dict[str, float]]:
    """The parameters to estimate, and those held at a value, of a campaign and the options.

    The contract's default (paper Eq. 5; scale factors and biases of the angles for vane
    campaigns), replaced by ``[model] estimate`` of campaign.toml, replaced by `estimate`;
    then `add` appended and `fix` removed. A `fix` entry ``NAME=VALUE`` holds the parameter
    at VALUE [SI] instead of its start value. Each entry may hold several comma-separated
    names.

    Raises
    ------
    ValueError
        An unknown parameter name (naming ``--estimate`` or ``--fix``), a `fix` of a
        parameter not estimated, or a VALUE that is not a number.
    """
    from flowangles.campaign import check_parameter_name

    recorded = set().union(*(set(m) for m in maneuvers.values()))
    vane, outputs = select_outputs(recorded, None, campaign.aircraft.gps_antenna_m is not None)
    names = list(default_model(vane, outputs))
    if campaign.estimate is not None:
        names = list(campaign.estimate)
    if estimate:
        names = _names(estimate)
    for n in _names(add):
        if n not in names:
            names.append(n)
    held = {}
    for item in _names(fix):
        name, _, value = item.partition("=")
        name = name.strip()
        check_parameter_name(name, "--fix")
        if name not in names:
            raise ValueError(f"--fix: {name!r} is not estimated (estimated: {', '.join(names)})")
        names.remove(name)
        if value:
            try:
                held[name] = float(value)
            except ValueError:
                raise ValueError(f"--fix {name}: expected a number after '=', got "
                                 f"{value!r}") from None
    for n in names:
        check_parameter_name(n, "--estimate")
    return tuple(names), held


_SET_HERE = ("probe_position_m", "imu_position_m", "gps_antenna_m", "vane_position_m",
             "k_alpha_per_deg", "k_beta_per_deg", "estimate", "start", "conventions",
             "hold_initial", "pst_nb_position_error", "pst_position_error",
             "static_port_position_m")
"""Fields of CalibrationConfig that :func:`calibration_config` takes from the campaign and
from its own arguments (not from ``**options``)."""


def calibration_config(campaign, maneuvers: Mapping, *, estimate: Sequence[str] | None = None,
                       add: Sequence[str] = (), fix: Sequence[str] = (),
                       position_error: Sequence[float] | None = None,
                       basic_position_error: Sequence[float] | None = None,
                       **options) -> CalibrationConfig:
    """The CalibrationConfig of a campaign and the command-line options.

    Parameters
    ----------
    campaign : flowangles.campaign.Campaign
        Its aircraft geometry, probe sensitivities, ``[model]``, conventions, held initial
        conditions and delay margin.
    maneuvers : mapping of str to mapping of str to ndarray
        The channels to calibrate from (:func:`load_maneuvers`): what they record decides
        the default model.
    estimate, add, fix : sequence of str
        The parameters, as for :func:`model_names`.
    position_error : sequence of 3 float, optional
        The noseboom's static position error ``c0, c1, c2`` (:func:`read_position_error`).
    basic_position_error : sequence of 3 float, optional
        The basic static system's (:func:`read_basic_position_error`): ``h`` and ``vtas``
        are recomputed from the corrected ``pst``.

    With ``[aircraft] static_port_position_m`` in campaign.toml, ``h`` and ``vtas`` are made
    those of the c.g.: the ports' hydrostatic offset and, when every maneuver records ``oat``,
    pressure against geometric height (``geometric_height``, unless given in `options`).
    **options
        Any other field of :class:`~flowangles.calibration.calibrator.CalibrationConfig`:
        ``still_air``, ``mach_bands``, ``biases_per_maneuver``, ``colored``, ``max_iter`` ...
        (their defaults there; ``delay_margin_s`` given here overrides the campaign's).

    Raises
    ------
    ValueError
        A bad parameter name (:func:`model_names`), or an option that is not a field of
        CalibrationConfig set here (named).
    """
    known = {f.name for f in fields(CalibrationConfig)} - set(_SET_HERE)
    bad = sorted(set(options) - known)
    if bad:
        raise ValueError(f"options: {', '.join(bad)} not among the CalibrationConfig fields "
                         f"{', '.join(sorted(known))}")
    if options.get("mach_bands") is not None:
        options["mach_bands"] = tuple(options["mach_bands"])
    names, held = model_names(campaign, maneuvers, estimate, add, fix)
    a = campaign.aircraft
    port = getattr(a, "static_port_position_m", None)
    if port is not None and "geometric_height" not in options:
        options["geometric_height"] = all("oat" in m for m in maneuvers.values())
    return CalibrationConfig(
        probe_position_m=tuple(a.probe_position_m), imu_position_m=tuple(a.imu_position_m),
        gps_antenna_m=None if a.gps_antenna_m is None else tuple(a.gps_antenna_m),
        vane_position_m=None if a.vane_position_m is None else tuple(a.vane_position_m),
        k_alpha_per_deg=campaign.probe.k_alpha_per_deg or 0.079,
        k_beta_per_deg=campaign.probe.k_beta_per_deg or 0.079, estimate=names, start=held,
        pst_nb_position_error=None if position_error is None else tuple(position_error),
        pst_position_error=None if basic_position_error is None else tuple(
            basic_position_error),
        static_port_position_m=None if port is None else tuple(map(float, port)),
        conventions=campaign.conventions,
        hold_initial={m.name: m.hold_initial for m in campaign.maneuvers
                      if m.hold_initial and m.name in maneuvers},
        **{**({} if campaign.delay_margin_s is None else
              {"delay_margin_s": campaign.delay_margin_s}), **options})


def fit_without_delays(maneuvers: Mapping, kinds_of: Mapping, config: CalibrationConfig,
                       ) -> CalibrationResult | None:
    """The paper's Fig. 8 fit: up to two dynamic maneuvers with Eq. 4 (no time delays).

    None when no delay is estimated or there is no dynamic maneuver.
    """
    taus = [p for p in config.estimate or () if p.startswith("tau_")]
    names = [n for n in maneuvers if kinds_of.get(n) == "dynamic"][:2]
    if not taus or not names:
        return None
    cfg = replace(config, estimate=tuple(p for p in config.estimate if p not in taus),
                  start={k: v for k, v in config.start.items() if k not in taus},
                  mach_bands=None)
    return calibrate({n: maneuvers[n] for n in names}, cfg)


def write_calibration(out_dir: str | os.PathLike, result: CalibrationResult,
                      histories: FitHistories, provenance: Mapping) -> dict[str, Path]:
    """Write ``estimates.json`` and ``fit_timehistories.npz`` into `out_dir`.

    Parameters
    ----------
    out_dir : path-like
        Output folder (created if missing).
    result : CalibrationResult
    histories : FitHistories
        Its time histories (:func:`~flowangles.calibration.fit_histories.fit_histories`).
    provenance : mapping
        Stored under ``provenance`` (campaign, maneuvers, options).

    Returns
    -------
    dict of str to Path
        ``estimates``, ``timehistories``: the paths written. The figures beside them are
        drawn and written by :func:`flowangles.calibration.plots.write_figures`.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    doc = result.to_estimates_json()
    doc["provenance"] = dict(provenance)
    written = {"estimates": write_json(out / "estimates.json", doc)}
    # The file holds the signals as float32 (7 digits are plenty for plots): a full
    # campaign is then a few MB.
    written["timehistories"] = write_timehistories(out / "fit_timehistories.npz", histories,
                                                   float32=True)
    return written

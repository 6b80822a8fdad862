"""A calibration campaign: the folder with ``campaign.toml`` and one flight-data file per
maneuver.

::

    [campaign]
    name = "Five-hole probe calibration, flight 2"
    [aircraft]
    probe_position_m = [8.6, 0.0, 0.5]    # probe tip from the c.g., body axes [m]
    imu_position_m = [0.0, 0.0, 0.0]      # optional, default the c.g.
    gps_antenna_m = [1.5, 0.0, -2.0]      # optional
    vane_position_m = [6.0, -1.2, 0.2]    # optional: vanes beside the probe, elsewhere
    static_port_position_m = [3.0, 0.0, 0.6]  # optional: basic static ports (h, vtas to the c.g.)
    [probe]                               # optional (absent for vane campaigns)
    k_alpha_per_deg = 0.079
    k_beta_per_deg = 0.079
    [atmosphere]                          # optional
    qnh_hpa = 1012.0
    t0_degc = 18.0
    [channels]                            # optional, for every file (see flyby.io.channelmap)
    pda = { column = "PDA_ALPHA", unit = "hPa" }
    [model]                               # optional
    estimate = ["K_alpha", "K_beta", "bias_pda", "bias_pdb"]
    gravity_m_s2 = 9.80                   # optional, default 9.80665
    sideslip = "atan2"                    # optional: "asin" (default) or "atan2"
    delay_margin_s = 0.1                  # optional, default 0.5: delays bounded by it
    [[maneuver]]
    file = "dyn_01.csv"                   # relative to the folder
    kind = "dynamic"                      # dynamic | sideslip | accel | windbox | flyby
    name = "dyn_01"                       # optional, default the file's stem; unique
    channels = { theta = { column = "THETA2", unit = "deg" } }   # optional, this file only
    t_start = 12.0                        # optional window on the flight-data clock [s]
    t_end = 60.0
    hold_initial = {u0 = 129.4, phi0 = "first"}   # optional: initial conditions held, not
                                          # estimated, at a value or the first sample
    rate_hz = 10.0                        # optional: no clock column, t = row number / rate

Parameter names of ``[model] estimate`` are those of :data:`PARAMETER_NAMES` and of
:data:`OPTIONAL_PARAMETER_UNITS` (the input scale factors ``scale_ax`` ... ``scale_r``), plus
``tau_<channel>`` for a delay of any canonical channel, plus *extensions*: a known name
followed by ``_`` and a suffix of letters and digits (``K_alpha_mach1``, ``bias_pda_flap2``)
for models that split a parameter by condition.
"""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flowangles.model.kinematic_equations import (
    DEFAULT_CONVENTIONS,
    SIDESLIP_DEFINITIONS,
    Conventions,
)
from flyby.io.atomic import atomic_write_text
from flyby.io.channelmap import CANONICAL_CHANNELS, ChannelMap
from flyby.io.flightdata import MAX_GAP_FACTOR, FlightData, read_flight_data
from flyby.io.result_set import inside_folder
from flyby.io.tomlfile import (
    MISSING,
    MissingFileError,
    NumberRange,
    check_keys,
    did_you_mean,
    dumps_toml,
    get_float,
    get_list,
    get_str,
    get_table,
    get_tables,
    get_vec3,
    load_toml,
)

__all__ = [
    "CAMPAIGN_FILE",
    "MANEUVER_KINDS",
    "OPTIONAL_PARAMETER_UNITS",
    "PARAMETER_NAMES",
    "PARAMETER_UNITS",
    "Aircraft",
    "Atmosphere",
    "Campaign",
    "Maneuver",
    "Probe",
    "campaign_to_dict",
    "check_parameter_name",
    "parameter_unit",
    "read_campaign",
    "write_campaign",
    "write_campaign_toml",
]

CAMPAIGN_FILE = "campaign.toml"
#: A point of the aircraft (probe, IMU, GPS antenna) lies within this of the c.g. [m].
MAX_LEVER_ARM_M = 100.0
MANEUVER_KINDS = ("dynamic", "sideslip", "accel", "windbox", "flyby")

PARAMETER_UNITS: dict[str, str] = {
    "K_alpha": "1/deg", "K_beta": "1/deg", "bias_pda": "Pa", "bias_pdb": "Pa",
    "tau_alpha": "s", "tau_beta": "s", "tau_q": "s",
    "bias_ax": "m/s^2", "bias_ay": "m/s^2", "bias_az": "m/s^2",
    "bias_p": "rad/s", "bias_q": "rad/s", "bias_r": "rad/s",
    "f_alpha": "-", "f_beta": "-", "bias_alpha": "rad", "bias_beta": "rad",
}
"""The contract's calibration parameters and their units (as in ``estimates.json``)."""

PARAMETER_NAMES: tuple[str, ...] = tuple(PARAMETER_UNITS)

OPTIONAL_PARAMETER_UNITS: dict[str, str] = {
    **{f"scale_{c}": "-" for c in ("ax", "ay", "az", "p", "q", "r")},
    "c_alpha_beta": "-", "c_beta_alpha": "-", "lag_alpha": "s", "lag_beta": "s"}
"""Parameters beyond the contract's and their units: the scale factors of the accelerometers
and gyros (``ax_measured = (1 + scale_ax) ax + bias_ax``), the vanes' cross-coupling
(``alpha_m = f_alpha alpha + c_alpha_beta beta + bias_alpha``) and first-order lags [s]."""

_KNOWN_UNITS = {**PARAMETER_UNITS, **OPTIONAL_PARAMETER_UNITS}

_EXTENSION = re.compile(r"^(?P<base>.+?)_(?P<suffix>[A-Za-z0-9]+)$")


def _base_name(name: str) -> str | None:
    """The known name `name` is, or extends; None if neither."""
    if name in _KNOWN_UNITS:
        return name
    if name.startswith("tau_") and name[4:] in CANONICAL_CHANNELS:
        return name
    m = _EXTENSION.match(name)
    while m is not None:
        base = m.group("base")
        if base in _KNOWN_UNITS or (base.startswith("tau_") and base[4:] in CANONICAL_CHANNELS):
            return base
        m = _EXTENSION.match(base)
    return None


def check_parameter_name(name: str, where: str = "parameter") -> str:
    """Return `name` if it is a parameter name (see the module docstring), else raise.

    Examples
    --------
    >>> check_parameter_name("tau_psi"), check_parameter_name("K_alpha_mach1")
    ('tau_psi', 'K_alpha_mach1')
    """
    if not isinstance(name, str) or _base_name(name) is None:
        hint = did_you_mean(name, tuple(_KNOWN_UNITS)) if isinstance(name, str) else ""
        raise ValueError(f"{where}: unknown parameter {name!r}{hint} (known: "
                         f"{', '.join(_KNOWN_UNITS)}, tau_<channel>, and extensions "
                         f"<name>_<suffix> such as K_alpha_mach1)")
    return name


def parameter_unit(name: str) -> str:
    """Unit of parameter `name` as written in ``estimates.json`` (``"s"`` for any tau)."""
    base = _base_name(check_parameter_name(name))
    assert base is not None
    return "s" if base.startswith("tau_") else _KNOWN_UNITS[base]


@dataclass(frozen=True, eq=False)
class Aircraft:
    """Positions relative to the c.g. in body axes [m]: the five-hole probe tip, the
    accelerometers (IMU), the GPS antenna (None if not given), and the vanes where they are
    recorded beside the probe at a place of their own (None: at the probe's), the basic
    static system's ports (None: not given; ``h`` and ``vtas`` are then used as recorded)."""

    probe_position_m: NDArray[np.float64]
    imu_position_m: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    gps_antenna_m: NDArray[np.float64] | None = None
    vane_position_m: NDArray[np.float64] | None = None
    static_port_position_m: NDArray[np.float64] | None = None


@dataclass(frozen=True)
class Probe:
    """Manufacturer's sensitivities of the five-hole probe [1/deg] (Eq. 4), or None."""

    k_alpha_per_deg: float | None = None
    k_beta_per_deg: float | None = None


@dataclass(frozen=True)
class Atmosphere:
    """Sea-level pressure [hPa] and temperature [degC] of the day."""

    qnh_hpa: float
    t0_degc: float


@dataclass(frozen=True)
class Maneuver:
    """One maneuver: its flight-data `file` (absolute), `kind`, unique `name`, a channel
    map for this file only (merged over the campaign's), an optional time window [s] and
    the initial conditions to hold (state name to value, None for the first sample)."""

    file: Path
    kind: str
    name: str
    channels: ChannelMap | None = None
    t_start: float | None = None
    t_end: float | None = None
    hold_initial: dict | None = None


@dataclass(frozen=True, eq=False)
class Campaign:
    """The validated content of ``campaign.toml``.

    Attributes
    ----------
    name : str
    folder : Path
        The campaign folder (relative maneuver files are taken from here).
    path : Path or None
        The ``campaign.toml`` read.
    aircraft : Aircraft
    probe : Probe
    atmosphere : Atmosphere or None
    channels : ChannelMap
        The campaign-wide channel map.
    maneuvers : tuple of Maneuver
    estimate : tuple of str or None
        ``[model] estimate``, or None for the default model of ``flowangles calibrate``.
    conventions : Conventions
        ``[model] gravity_m_s2`` and ``sideslip`` (``asin`` or ``atan2``) of the
        reconstruction; the defaults are standard gravity and ``asin``.
    delay_margin_s : float or None
        ``[model] delay_margin_s``: delayed channels are not fitted this close to a
        maneuver's ends [s], and the delays are bounded by it (None: the estimator's 0.5 s).
    """

    name: str
    folder: Path
    path: Path | None
    aircraft: Aircraft
    probe: Probe
    atmosphere: Atmosphere | None
    channels: ChannelMap
    maneuvers: tuple[Maneuver, ...]
    estimate: tuple[str, ...] | None = None
    conventions: Conventions = DEFAULT_CONVENTIONS
    delay_margin_s: float | None = None

    def maneuver(self, name: str) -> Maneuver:
        """The maneuver called `name`."""
        for m in self.maneuvers:
            if m.name == name:
                return m
        raise ValueError(f"{self.path or self.name}: no maneuver {name!r}"
                         f"{did_you_mean(name, [m.name for m in self.maneuvers])} (maneuvers: "
                         f"{', '.join(m.name for m in self.maneuvers)})")

    def maneuvers_of(self, kind: str) -> tuple[Maneuver, ...]:
        """The maneuvers of `kind` (one of :data:`MANEUVER_KINDS`), in file order."""
        if kind not in MANEUVER_KINDS:
            raise ValueError(f"unknown maneuver kind {kind!r}; kinds: {', '.join(MANEUVER_KINDS)}")
        return tuple(m for m in self.maneuvers if m.kind == kind)

    def channel_map(self, maneuver: Maneuver | str) -> ChannelMap:
        """The campaign's channel map merged with `maneuver`'s own."""
        m = self.maneuver(maneuver) if isinstance(maneuver, str) else maneuver
        return self.channels.merged(m.channels)

    def load(self, maneuver: Maneuver | str, allow_nan: Iterable[str] = ()) -> FlightData:
        """Read and validate the flight data of `maneuver` (a Maneuver or its name), cut to
        its time window if it has one; `allow_nan` as for
        :func:`~flyby.io.flightdata.read_flight_data`. A flyby log may have gaps between the
        passes (recorders often run only during them); other kinds may not."""
        m = self.maneuver(maneuver) if isinstance(maneuver, str) else maneuver
        gaps = None if m.kind == "flyby" else MAX_GAP_FACTOR
        window = None if m.t_start is None and m.t_end is None else (m.t_start, m.t_end)
        return read_flight_data(m.file, self.channel_map(m), allow_nan=allow_nan,
                                max_gap_factor=gaps, window=window)


def _resolve(path_or_dir: str | os.PathLike) -> Path:
    p = Path(path_or_dir)
    return p / CAMPAIGN_FILE if p.is_dir() or p.suffix.lower() != ".toml" else p


def _maneuver(m: dict[str, Any], i: int, folder: Path, path: Path) -> Maneuver:
    label = f"[[maneuver]] {i}" + (f" ({m['file']!r})" if isinstance(m.get("file"), str) else "")
    check_keys(m, ("file", "kind", "name", "channels", "t_start", "t_end", "hold_initial",
                   "rate_hz"), label, path)
    file = get_str(m, "file", label, path)
    kind = get_str(m, "kind", label, path, choices=MANEUVER_KINDS)
    name = get_str(m, "name", label, path, Path(file).stem)
    cmap = None
    if "channels" in m:
        cmap = ChannelMap.from_dict(get_table(m, "channels", label, path),
                                    source=f"{path}: {label} channels")
    if "rate_hz" in m:   # no clock column: the row number is the time
        clock = ChannelMap.from_dict({"t": {"rate_hz": m["rate_hz"]}},
                                     source=f"{path}: {label}")
        cmap = clock if cmap is None else cmap.merged(clock)
    t0 = get_float(m, "t_start", label, path, None)
    t1 = get_float(m, "t_end", label, path, None)
    if t0 is not None and t1 is not None and not t0 < t1:
        raise ValueError(f"{path}: {label}: t_start must be before t_end, got {t0} and {t1}")
    hold = _hold_initial(get_table(m, "hold_initial", label, path, {}), label, path)
    return Maneuver(inside_folder(folder, file, f"{path}: {_line_of(path, file)}{label}: "
                                  "file").resolve(), kind, name, cmap, t0, t1, hold)


def _line_of(path: Path, file: str) -> str:
    """``"line N: "`` of the ``file = ...`` entry naming `file` in `path` (or "")."""
    try:
        lines = Path(path).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        return ""
    for n, line in enumerate(lines, start=1):
        key, _, value = line.partition("=")
        if key.strip() == "file" and file in value:
            return f"line {n}: "
    return ""


_INITIAL = ("u0", "v0", "w0", "phi0", "theta0", "psi0", "h0")


def _hold_initial(table: Mapping[str, Any], label: str, path: Path) -> dict | None:
    """``hold_initial = {u0 = 129.4, phi0 = "first"}``: values [m/s, rad, m], or "first"."""
    where = f"{label} hold_initial"
    check_keys(table, _INITIAL, where, path)
    out: dict[str, float | None] = {}
    for key, value in table.items():
        if value == "first":
            out[key] = None
        else:
            out[key] = get_float(table, key, where, path, within=NumberRange(
                expected='a number (SI units, rad) or "first"'))
    return out or None


def _parse(doc: Mapping[str, Any], path: Path, check_files: bool) -> Campaign:
    folder = path.parent
    check_keys(doc, ("campaign", "aircraft", "probe", "atmosphere", "channels", "model",
                     "maneuver"), "top level", path)
    head = get_table(doc, "campaign", "", path, {})
    check_keys(head, ("name", "description"), "[campaign]", path)
    name = get_str(head, "name", "[campaign]", path, folder.resolve().name)
    if "aircraft" not in doc:
        raise ValueError(f"{path}: the [aircraft] table is required (probe_position_m)")
    ac = get_table(doc, "aircraft", "", path)
    check_keys(ac, ("probe_position_m", "imu_position_m", "gps_antenna_m", "vane_position_m",
                    "static_port_position_m"), "[aircraft]", path)
    arms = {k: get_vec3(ac, k, "[aircraft]", path, d) for k, d in (
        ("probe_position_m", MISSING), ("imu_position_m", np.zeros(3)), ("gps_antenna_m", None),
        ("vane_position_m", None), ("static_port_position_m", None))}
    for k, v in arms.items():
        if v is not None and np.any(np.abs(v) > MAX_LEVER_ARM_M):
            raise ValueError(f"{path}: [aircraft]: {k} {v.tolist()} is beyond "
                             f"{MAX_LEVER_ARM_M:g} m from the centre of gravity: not a point "
                             "of the aircraft (in mm or ft?)")
    aircraft = Aircraft(*arms.values())
    pr = get_table(doc, "probe", "", path, {})
    check_keys(pr, ("k_alpha_per_deg", "k_beta_per_deg"), "[probe]", path)
    k_range = NumberRange(0.005, 0.5, positive=True, expected="a sensitivity in 1/deg in "
                          "[0.005, 0.5] (five-hole probes: about 0.08)")
    probe = Probe(*(get_float(pr, k, "[probe]", path, None, within=k_range)
                    for k in ("k_alpha_per_deg", "k_beta_per_deg")))
    atmosphere = None
    if "atmosphere" in doc:
        at = get_table(doc, "atmosphere", "", path)
        check_keys(at, ("qnh_hpa", "t0_degc"), "[atmosphere]", path)
        atmosphere = Atmosphere(
            get_float(at, "qnh_hpa", "[atmosphere]", path, within=NumberRange(
                850.0, 1100.0, expected="a pressure in hPa in [850, 1100] (not Pa, not inHg)")),
            get_float(at, "t0_degc", "[atmosphere]", path, within=NumberRange(
                -60.0, 60.0, expected="a temperature in degC in [-60, 60]")))
    channels = ChannelMap.from_dict(get_table(doc, "channels", "", path, {}),
                                    source=f"{path}: [channels]")
    estimate, delay_margin = None, None
    conventions = DEFAULT_CONVENTIONS
    if "model" in doc:
        model = get_table(doc, "model", "", path)
        check_keys(model, ("estimate", "gravity_m_s2", "sideslip", "delay_margin_s"),
                   "[model]", path)
        delay_margin = get_float(model, "delay_margin_s", "[model]", path, None,
                                 within=NumberRange(0.02, 5.0,
                                                    expected="a time in s in [0.02, 5]"))
        conventions = Conventions(
            get_float(model, "gravity_m_s2", "[model]", path, DEFAULT_CONVENTIONS.gravity_m_s2,
                      within=NumberRange(9.7, 9.9, expected="a gravity in m/s^2 in [9.7, 9.9]")),
            get_str(model, "sideslip", "[model]", path, DEFAULT_CONVENTIONS.sideslip,
                    choices=SIDESLIP_DEFINITIONS))
        if "estimate" in model:
            est = get_list(model, "estimate", "[model]", path, of=str, nonempty=True)
            for p in est:
                check_parameter_name(p, f"{path}: [model] estimate")
            dup = sorted({p for p in est if est.count(p) > 1})
            if dup:
                raise ValueError(f"{path}: [model] estimate names {', '.join(dup)} twice")
            estimate = tuple(est)
    maneuvers = tuple(_maneuver(m, i + 1, folder, path)
                      for i, m in enumerate(get_tables(doc, "maneuver", path)))
    if not maneuvers:
        raise ValueError(f"{path}: no [[maneuver]] listed; a campaign needs at least one")
    seen: dict[str, int] = {}
    for i, m in enumerate(maneuvers):
        if m.name in seen:
            raise ValueError(f"{path}: [[maneuver]] {seen[m.name] + 1} and {i + 1} are both "
                             f"named {m.name!r}; give them distinct name = ...")
        seen[m.name] = i
    for m in maneuvers:
        channels.merged(m.channels)   # a conflict between the two maps is an error now
    if check_files:
        missing = [str(m.file) for m in maneuvers if not m.file.is_file()]
        if missing:
            raise MissingFileError(f"{path}: maneuver file(s) not found: {', '.join(missing)}")
    return Campaign(name, folder, path, aircraft, probe, atmosphere, channels, maneuvers,
                    estimate, conventions, delay_margin)


def read_campaign(dir_or_toml: str | os.PathLike, check_files: bool = True) -> Campaign:
    """Read and validate a campaign (its folder, or its ``campaign.toml``).

    Parameters
    ----------
    dir_or_toml : path-like
    check_files : bool
        Whether every maneuver's file must exist (MissingFileError listing all that do not).

    Raises
    ------
    MissingFileError
        If ``campaign.toml`` or (with `check_files`) a maneuver file is missing.
    ValueError
        Naming the file, table and key of every wrong value.
    """
    path = _resolve(dir_or_toml)
    return _parse(load_toml(path), path, check_files)


def campaign_to_dict(campaign: Campaign, folder: str | os.PathLike | None = None
                     ) -> dict[str, Any]:
    """The ``campaign.toml`` document of `campaign`, maneuver files relative to `folder`
    (default: the campaign's folder) where they lie inside it."""
    base = Path(folder if folder is not None else campaign.folder).resolve()

    def rel(p: Path) -> str:
        try:
            return p.resolve().relative_to(base).as_posix()
        except ValueError:
            return str(p)

    man = [{"file": rel(m.file), "kind": m.kind, "name": m.name,
            "channels": m.channels.to_dict() if m.channels else None,
            "t_start": m.t_start, "t_end": m.t_end,
            "hold_initial": None if m.hold_initial is None else {
                k: "first" if v is None else v for k, v in m.hold_initial.items()}}
           for m in campaign.maneuvers]
    a = campaign.aircraft
    atm = campaign.atmosphere
    return {"campaign": {"name": campaign.name},
            "aircraft": {"probe_position_m": a.probe_position_m,
                         "imu_position_m": a.imu_position_m, "gps_antenna_m": a.gps_antenna_m,
                         "vane_position_m": a.vane_position_m,
                         "static_port_position_m": a.static_port_position_m},
            "probe": {"k_alpha_per_deg": campaign.probe.k_alpha_per_deg,
                      "k_beta_per_deg": campaign.probe.k_beta_per_deg},
            "atmosphere": None if atm is None else {"qnh_hpa": atm.qnh_hpa,
                                                    "t0_degc": atm.t0_degc},
            "channels": campaign.channels.to_dict() or None,
            "model": _model_table(campaign),
            "maneuver": man}


def _model_table(campaign: Campaign) -> dict | None:
    """The ``[model]`` table of `campaign` (None when everything is default)."""
    model: dict[str, Any] = {}
    if campaign.estimate is not None:
        model["estimate"] = list(campaign.estimate)
    conv = campaign.conventions
    if conv.gravity_m_s2 != DEFAULT_CONVENTIONS.gravity_m_s2:
        model["gravity_m_s2"] = conv.gravity_m_s2
    if conv.sideslip != DEFAULT_CONVENTIONS.sideslip:
        model["sideslip"] = conv.sideslip
    if campaign.delay_margin_s is not None:
        model["delay_margin_s"] = campaign.delay_margin_s
    return model or None


def write_campaign(path: str | os.PathLike, campaign: Campaign | Mapping[str, Any]) -> Path:
    """Write ``campaign.toml`` (to `path`, or into it if it is a folder), atomically.

    `campaign` is a Campaign or a document dict in the layout of the file; either is
    validated (without requiring the maneuver files to exist yet) before writing.
    """
    target = _resolve(path)
    doc = (campaign_to_dict(campaign, target.parent) if isinstance(campaign, Campaign)
           else dict(campaign))
    text = dumps_toml(doc)
    _parse(tomllib.loads(text), target, check_files=False)
    return atomic_write_text(target, text)


def write_campaign_toml(folder: str | os.PathLike, name: str, aircraft: Mapping[str, Any],
                        probe: Mapping[str, Any] | None, maneuvers: Sequence[Mapping[str, Any]],
                        atmosphere: Mapping[str, Any] | None = None,
                        channels: ChannelMap | Mapping[str, Any] | None = None,
                        model: Mapping[str, Any] | Iterable[str] | None = None) -> Path:
    """Write ``folder/campaign.toml`` from its tables (for the simulator).

    Parameters
    ----------
    folder : path-like
        The campaign folder (created if needed).
    name : str
    aircraft, probe, atmosphere : dict
        The tables, e.g. ``{"probe_position_m": [8.6, 0, 0.5]}`` (arrays allowed).
    maneuvers : list of dict
        ``{"file": "dyn_01.csv", "kind": "dynamic"}`` and optional keys.
    channels : ChannelMap or dict, optional
    model : dict or list of str, optional
        ``{"estimate": [...]}`` or the list of names itself.

    Returns
    -------
    Path
        The ``campaign.toml`` written.

    Examples
    --------
    >>> import tempfile
    >>> p = write_campaign_toml(tempfile.mkdtemp(), "demo", {"probe_position_m": [8.6, 0, 0.5]},
    ...                         {"k_alpha_per_deg": 0.079}, [{"file": "a.csv", "kind": "dynamic"}])
    >>> p.name
    'campaign.toml'
    """
    if isinstance(channels, ChannelMap):
        channels = channels.to_dict()
    if model is not None and not isinstance(model, Mapping):
        model = {"estimate": list(model)}
    doc = {"campaign": {"name": name}, "aircraft": dict(aircraft),
           "probe": dict(probe) if probe else None,
           "atmosphere": dict(atmosphere) if atmosphere else None,
           "channels": channels or None, "model": dict(model) if model else None,
           "maneuver": [dict(m) for m in maneuvers]}
    return write_campaign(Path(folder) / CAMPAIGN_FILE, doc)

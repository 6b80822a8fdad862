"""``windbox.json`` as an object: :class:`WindboxFile`, read and checked once.

:mod:`flowangles.windbox.io` writes it (the contract's ``parameters`` of Eq. 11-12 and the
wind, each wind box's own estimates and innovation statistics, the cross-check of 1/C_A1
against K_alpha, the filter's ``findings``); the report and the Python API read it here into
frozen objects, its findings into the one :class:`~flyby.findings.Finding` type. Keys this
module does not know are kept (``details``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flowangles.calibration.estimates_file import ParameterEstimate, parameter_table
from flyby.findings import Finding, read_findings
from flyby.io.atomic import read_json
from flyby.io.input_limits import brief
from flyby.result_fields import frozen, number_or_none

__all__ = ["CrossCheck", "WindBox", "WindboxFile", "read_windbox"]


def _mapping(where, x, what: str) -> Mapping:
    if x is None:
        return {}
    if not isinstance(x, Mapping):
        raise ValueError(f"{where}: {what} must be an object, got {brief(x)}")
    return x


@dataclass(frozen=True)
class WindBox:
    """One wind box: its own ``parameters``, ``heading_change_deg`` (the turning that
    separates wind from the coefficients), whether its ``nis`` is consistent and its
    innovations ``white`` (None: not tested), ``success``, ``message``; ``details`` the rest
    (states, noise, delays, innovation statistics)."""

    name: str
    parameters: Mapping[str, ParameterEstimate]
    heading_change_deg: float | None = None
    nis_consistent: bool | None = None
    white: bool | None = None
    success: bool = True
    message: str = ""
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "parameters", frozen(self.parameters))
        object.__setattr__(self, "details", frozen(self.details))

    @classmethod
    def from_dict(cls, where, i: int, m: Any) -> WindBox:
        if not isinstance(m, Mapping) or not isinstance(m.get("name"), str):
            raise ValueError(f"{where}: maneuvers[{i}] must be an object with a 'name', got "
                             f"{brief(m)}")
        inn = _mapping(where, m.get("innovations"), f"maneuvers[{i}].innovations")
        nis = _mapping(where, inn.get("nis"), f"maneuvers[{i}].innovations.nis")
        wh = _mapping(where, inn.get("whiteness"), f"maneuvers[{i}].innovations.whiteness")
        params = parameter_table(f"{where}: maneuvers[{i}]", m) if "parameters" in m else {}
        return cls(m["name"], params, number_or_none(m.get("heading_change_deg")),
                   nis.get("consistent") if isinstance(nis.get("consistent"), bool) else None,
                   wh.get("white") if isinstance(wh.get("white"), bool) else None,
                   m.get("success") is not False, str(m.get("message") or ""),
                   {k: v for k, v in m.items() if k not in ("name", "parameters",
                                                            "heading_change_deg", "success",
                                                            "message")})


@dataclass(frozen=True)
class CrossCheck:
    """``1/C_A1`` of the wind box against ``K_alpha`` of the output error (or ``1/C_B1``
    against ``K_beta``) [1/deg]: both estimates, their difference and its std (independent
    maneuvers) and ``z`` = difference / std; the output error's None when it was not at
    hand."""

    name: str
    windbox: ParameterEstimate
    output_error: ParameterEstimate | None = None
    difference: float | None = None
    difference_std: float | None = None
    z: float | None = None


def _cross_checks(where, doc: Any) -> Mapping[str, CrossCheck]:
    out = {}
    for k, e in _mapping(where, doc, "cross_check").items():
        e = _mapping(where, e, f"cross_check.{k}")
        sides = {}
        for side in ("windbox", "output_error"):
            s = e.get(side)
            if s is not None:
                s = _mapping(where, s, f"cross_check.{k}.{side}")
                v, sd = number_or_none(s.get("value")), number_or_none(s.get("std"))
                if v is None:
                    raise ValueError(f"{where}: cross_check.{k}.{side}.value must be a "
                                     f"number, got {brief(s.get('value'))}")
                sides[side] = ParameterEstimate(str(k), v, None if sd is None or
                                                not math.isfinite(sd) else sd,
                                                str(s.get("unit") or ""))
        if "windbox" in sides:
            out[str(k)] = CrossCheck(str(k), sides["windbox"], sides.get("output_error"),
                                     number_or_none(e.get("difference")),
                                     number_or_none(e.get("difference_std")),
                                     number_or_none(e.get("z")))
    return frozen(out)


@dataclass(frozen=True)
class WindboxFile:
    """``windbox.json``, read.

    Attributes
    ----------
    path : Path or None
    parameters : mapping of str to ParameterEstimate
        The combined estimate of the boxes (``C_A0`` ... ``wind_d``).
    success : bool
    message : str
    boxes : tuple of WindBox
    cross_check : mapping of str to CrossCheck
    findings : tuple of Finding
        What the filter's innovations say it left out (a time delay, turbulence).
    notes : tuple of str
        What the run held or assumed.
    consistency : mapping
        The chi-square of the boxes against each other (coefficients, wind).
    mode : str
        ``"kalman"`` (Eq. 11-12 on a five-hole probe's wind boxes) or ``"airspeed_only"``
        (a pitot-static aircraft: the airspeed's scale and offset and the wind from GPS).
    status : str
        The airspeed-only fit's verdict (``"ok"``, ``"not enough turning"`` ...); ``"ok"`` in
        the Kalman mode, whose verdict is `success` and the findings.
    scale_committed : bool or None
        Whether the airspeed scale is to be used (airspeed-only mode; None otherwise).
    observability : mapping
        The airspeed-only fit's heading coverage, condition and per-term determination.
    details : mapping
        Every other key (innovations, std_factors, inputs).
    """

    path: Path | None
    parameters: Mapping[str, ParameterEstimate]
    success: bool = True
    message: str = ""
    boxes: tuple[WindBox, ...] = ()
    cross_check: Mapping[str, CrossCheck] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    notes: tuple[str, ...] = ()
    consistency: Mapping[str, Any] = field(default_factory=dict)
    mode: str = "kalman"
    status: str = "ok"
    scale_committed: bool | None = None
    observability: Mapping[str, Any] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)

    @property
    def airspeed_only(self) -> bool:
        """The pitot-static mode (no flow angles; the airspeed and the wind)."""
        return self.mode == "airspeed_only"

    def __post_init__(self):
        for name in ("parameters", "cross_check", "consistency", "observability", "details"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    @classmethod
    def from_document(cls, doc: Any, path: str | os.PathLike | None = None) -> WindboxFile:
        """Check and read a parsed ``windbox.json``.

        Raises
        ------
        ValueError
            Naming the file and the key that is not in the contract's layout.
        """
        where = path if path is not None else "windbox.json"
        params = parameter_table(where, doc)
        boxes = doc.get("maneuvers") or []
        if not isinstance(boxes, list):
            raise ValueError(f"{where}: 'maneuvers' must be a list, got {brief(boxes)}")
        notes = doc.get("notes") or []
        if not isinstance(notes, list):
            raise ValueError(f"{where}: 'notes' must be a list, got {brief(notes)}")
        mode = doc.get("mode", "kalman")
        if mode not in ("kalman", "airspeed_only"):
            raise ValueError(f"{where}: 'mode' must be 'kalman' or 'airspeed_only', got "
                             f"{brief(mode)}")
        status = doc.get("status", "ok")
        committed = doc.get("scale_committed")
        if not isinstance(status, str) or (committed is not None
                                           and not isinstance(committed, bool)):
            raise ValueError(f"{where}: 'status' must be a string and 'scale_committed' true "
                             f"or false, got {brief(status)} and {brief(committed)}")
        known = ("parameters", "success", "message", "maneuvers", "cross_check", "findings",
                 "notes", "consistency", "mode", "status", "scale_committed", "observability")
        return cls(None if path is None else Path(path), params,
                   doc.get("success") is not False, str(doc.get("message") or ""),
                   tuple(WindBox.from_dict(where, i, m) for i, m in enumerate(boxes)),
                   _cross_checks(where, doc.get("cross_check")),
                   read_findings(doc.get("findings"), f"{where}: findings"),
                   tuple(str(n) for n in notes),
                   _mapping(where, doc.get("consistency"), "consistency"), mode, status,
                   committed, _mapping(where, doc.get("observability"), "observability"),
                   {k: v for k, v in doc.items() if k not in known})


def read_windbox(path: str | os.PathLike) -> WindboxFile:
    """Read a wind-box result ``windbox.json``, checked.

    Raises
    ------
    ValueError
        Naming the file and the key that is not in the contract's layout.

    Examples
    --------
    The document ``flowangles windbox`` writes, of the small simulated campaign's wind box,
    read back:

    >>> import json, pathlib, tempfile
    >>> from flowangles.windbox import WindboxConfig, calibrate_windbox
    >>> from flowangles.windbox.io import windbox_document
    >>> from flowangles.simulation.config import SimulationConfig
    >>> from flowangles.simulation.simulator import default_campaign, simulate_maneuvers
    >>> sim = SimulationConfig(seed=7, small=True)
    >>> [spec] = [s for s in default_campaign(sim) if s.kind == "windbox"]
    >>> [(box, _)] = simulate_maneuvers([spec], sim)
    >>> fx = sim.effects
    >>> config = WindboxConfig(gps_antenna_m=tuple(fx.declared("gps")),
    ...                        probe_position_m=tuple(fx.declared("probe")))
    >>> result = calibrate_windbox([box.channels], config)
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "windbox.json"
    >>> _ = path.write_text(json.dumps(windbox_document(result)))
    >>> wb = read_windbox(path)
    >>> wb.success, wb.mode, len(wb.boxes), sorted(wb.cross_check)
    (True, 'kalman', 1, ['K_alpha', 'K_beta'])
    >>> c = wb.parameters["C_B1"]
    >>> c.value == result.parameters["C_B1"].value, f"{c.value:.2f} +- {c.std:.2f} {c.unit}"
    (True, '12.22 +- 0.01 deg')
    >>> [(f.effect, f.maneuver) for f in wb.findings]
    [('time_delay', 'windbox_1')]
    """
    path = Path(path)
    return WindboxFile.from_document(read_json(path, "windbox.json"), path)

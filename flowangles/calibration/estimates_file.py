"""``estimates.json`` as an object: :class:`EstimatesFile`, read and checked once.

``{"parameters": {name: {"value": number, "std": number or null, "unit": ...}}, "fit": {...},
"maneuvers": [...], "observability": [...], "provenance": {...}}`` as the contract gives it
(:mod:`flowangles.calibration.estimates_json` writes it). Every reader (the wind box, the report,
the Python API) gets the same frozen objects; a bool is not a number here (JSON's ``true`` would
pass Python's ``isinstance(v, int)``), and a message shows a bad value briefly, never the whole of
it. Keys this module does not know are kept (``details``) and written back unchanged.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flowangles.calibration.fit_plausibility import FitProblem
from flowangles.estimation.observability import ObservabilityNote
from flyby.io.atomic import read_json
from flyby.io.input_limits import brief
from flyby.result_fields import frozen, is_number

__all__ = ["EstimatesFile", "FitSummary", "ManeuverEstimates", "ParameterEstimate",
           "check_parameter_table", "parameter_table", "read_estimates"]

_PARAMETER_KEYS = ("value", "std", "unit", "std_cr", "at_bound", "per_maneuver")


def check_parameter_table(path: str | os.PathLike, doc, key: str = "parameters",
                          required: bool = True) -> None:
    """Each entry of ``doc[key]`` must be ``{"value": number, "std": number|null, ...}``.

    Raises
    ------
    ValueError
        Naming the file, the key and the parameter, the bad value shown briefly.
    """
    if not isinstance(doc, Mapping):
        raise ValueError(f"{path}: expected a JSON object at the top, got "
                         f"{type(doc).__name__}")
    if key not in doc:
        if required:
            raise ValueError(f"{path}: key {key!r} missing (the contract's layout: "
                             f"{{\"{key}\": {{name: {{\"value\", \"std\", \"unit\"}}}}}})")
        return
    params = doc[key]
    if not isinstance(params, Mapping):
        raise ValueError(f"{path}: {key!r} must be an object, got {type(params).__name__}")
    for name, e in params.items():
        where = f"{path}: {key}.{str(name)[:80]}"
        if not isinstance(e, Mapping):
            raise ValueError(f"{where} must be an object with value/std/unit, got {brief(e)}")
        if not is_number(e.get("value")):
            raise ValueError(f"{where}: 'value' must be a number, got {brief(e.get('value'))}")
        s = e.get("std")
        if s is not None and not is_number(s):
            raise ValueError(f"{where}: 'std' must be a number or null, got {brief(s)}")


@dataclass(frozen=True)
class ParameterEstimate:
    """One entry of a parameter table: the estimate, the std the tool stands behind, unit.

    ``std_cr`` is the plain Cramer-Rao bound where it stands beside ``std``; ``at_bound``
    marks a parameter held on its bound; ``per_maneuver`` a mean of per-maneuver values;
    ``details`` every other key (``std_residual``, ``mach``, ``band`` ...), read-only.
    """

    name: str
    value: float
    std: float | None = None
    unit: str = ""
    std_cr: float | None = None
    at_bound: bool = False
    per_maneuver: bool = False
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "details", frozen(self.details))

    @classmethod
    def from_dict(cls, name: str, e: Mapping) -> ParameterEstimate:
        """From a checked entry (:func:`check_parameter_table`)."""
        std, cr = e.get("std"), e.get("std_cr")
        return cls(name, float(e["value"]), None if std is None else float(std),
                   str(e.get("unit") or ""), float(cr) if is_number(cr) else None,
                   e.get("at_bound") is True, e.get("per_maneuver") is True,
                   {k: v for k, v in e.items() if k not in _PARAMETER_KEYS})

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"value": self.value, "std": self.std}
        if self.std_cr is not None:
            out["std_cr"] = self.std_cr
        out["unit"] = self.unit
        out.update(self.details)
        if self.at_bound:
            out["at_bound"] = True
        if self.per_maneuver:
            out["per_maneuver"] = True
        return out


def parameter_table(path, doc: Mapping, key: str = "parameters"
                    ) -> Mapping[str, ParameterEstimate]:
    """``doc[key]`` checked and read into :class:`ParameterEstimate` objects."""
    check_parameter_table(path, doc, key)
    return frozen({str(n): ParameterEstimate.from_dict(str(n), e)
                    for n, e in doc[key].items()})


def _problems(path, fit: Mapping, key: str) -> tuple[FitProblem, ...]:
    items = fit.get(key) or []
    if not isinstance(items, list):
        raise ValueError(f"{path}: fit.{key} must be a list, got {brief(items)}")
    out = []
    for i, p in enumerate(items):
        if isinstance(p, str):                    # a bare message
            out.append(FitProblem("note", "", float("nan"), p))
            continue
        if not isinstance(p, Mapping) or not isinstance(p.get("message"), str):
            raise ValueError(f"{path}: fit.{key}[{i}] must be an object with a 'message', "
                             f"got {brief(p)}")
        v = p.get("value")
        out.append(FitProblem(str(p.get("kind") or ""), str(p.get("name") or ""),
                              float(v) if is_number(v) else float("nan"), p["message"]))
    return tuple(out)


@dataclass(frozen=True)
class FitSummary:
    """``fit``: how the estimation ended (``success`` false: not a calibration, with the
    reasons in ``problems``), what it says anyway (``warnings``), the method (``output
    error`` or ``two-step``), the residual RMS per channel; ``details`` the rest (cost
    history, correlations, Theil's U ...)."""

    success: bool
    message: str = ""
    method: str = "output-error"
    problems: tuple[FitProblem, ...] = ()
    warnings: tuple[FitProblem, ...] = ()
    residual_rms: Mapping[str, float] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "residual_rms", frozen(self.residual_rms))
        object.__setattr__(self, "details", frozen(self.details))

    @classmethod
    def from_dict(cls, path, fit: Any) -> FitSummary:
        if fit is None:
            return cls(True)
        if not isinstance(fit, Mapping):
            raise ValueError(f"{path}: 'fit' must be an object, got {brief(fit)}")
        rms = fit.get("residual_rms") or {}
        if not isinstance(rms, Mapping) or not all(is_number(v) for v in rms.values()):
            raise ValueError(f"{path}: fit.residual_rms must map channels to numbers, got "
                             f"{brief(rms)}")
        known = ("success", "message", "method", "problems", "warnings", "residual_rms")
        return cls(fit.get("success") is not False, str(fit.get("message") or ""),
                   str(fit.get("method") or "output-error"), _problems(path, fit, "problems"),
                   _problems(path, fit, "warnings"), {str(k): float(v) for k, v in rms.items()},
                   {k: v for k, v in fit.items() if k not in known})


@dataclass(frozen=True)
class ManeuverEstimates:
    """One maneuver's own estimates (initial conditions, biases per maneuver): ``name``,
    ``samples``, mean ``mach`` (None without one), ``parameters`` by name, ``details`` the
    rest."""

    name: str
    parameters: Mapping[str, ParameterEstimate]
    samples: int | None = None
    mach: float | None = None
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "parameters", frozen(self.parameters))
        object.__setattr__(self, "details", frozen(self.details))

    @classmethod
    def from_dict(cls, where, i: int, m: Any) -> ManeuverEstimates:
        if not isinstance(m, Mapping) or not isinstance(m.get("name"), str):
            raise ValueError(f"{where}: maneuvers[{i}] must be an object with a 'name', got "
                             f"{brief(m)}")
        params = parameter_table(f"{where}: maneuvers[{i}]", m) if "parameters" in m else {}
        n, mach = m.get("samples"), m.get("mach")
        return cls(m["name"], params, int(n) if is_number(n) else None,
                   float(mach) if is_number(mach) else None,
                   {k: v for k, v in m.items() if k not in ("name", "parameters", "samples",
                                                            "mach")})


@dataclass(frozen=True)
class EstimatesFile:
    """``estimates.json``, read.

    Attributes
    ----------
    path : Path or None
        The file it was read from.
    parameters : mapping of str to ParameterEstimate
        The estimated parameters (not estimated: absent), by name.
    fit : FitSummary
    observability : tuple of ObservabilityNote
        What the recorded channels left undetermined.
    maneuvers : tuple of ManeuverEstimates
        Each maneuver's own estimates (initial conditions, local biases).
    provenance : mapping
        The campaign, maneuvers, options and notes of the run (``notes``: what it held or
        left out).
    details : mapping
        Every other top-level key (``manufacturer`` ...).
    """

    path: Path | None
    parameters: Mapping[str, ParameterEstimate]
    fit: FitSummary
    observability: tuple[ObservabilityNote, ...] = ()
    maneuvers: tuple[ManeuverEstimates, ...] = ()
    provenance: Mapping[str, Any] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("parameters", "provenance", "details"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    def value(self, name: str) -> float | None:
        """The estimate of `name`, or None when it was not estimated."""
        e = self.parameters.get(name)
        return None if e is None else e.value

    @property
    def at_bound(self) -> tuple[str, ...]:
        """Names of the parameters held on a bound."""
        return tuple(n for n, e in self.parameters.items() if e.at_bound)

    @property
    def notes(self) -> tuple[str, ...]:
        """The run's notes (``provenance.notes``)."""
        return tuple(str(n) for n in self.provenance.get("notes") or () if isinstance(n, str))

    @classmethod
    def from_document(cls, doc: Any, path: str | os.PathLike | None = None) -> EstimatesFile:
        """Check and read a parsed ``estimates.json``.

        Raises
        ------
        ValueError
            Naming the file and the key that is not in the contract's layout.
        """
        where = path if path is not None else "estimates.json"
        params = parameter_table(where, doc)
        obs = doc.get("observability") or []
        if not isinstance(obs, list) or not all(isinstance(o, Mapping) and "term" in o
                                                for o in obs):
            raise ValueError(f"{where}: 'observability' must be a list of {{term, status, "
                             f"through, std}} objects, got {brief(obs)}")
        notes = tuple(ObservabilityNote(str(o["term"]), str(o.get("status") or ""),
                                        str(o.get("through") or ""),
                                        float(o["std"]) if is_number(o.get("std")) else None)
                      for o in obs)
        man = doc.get("maneuvers") or []
        if not isinstance(man, list):
            raise ValueError(f"{where}: 'maneuvers' must be a list of objects, got "
                             f"{brief(man)}")
        prov = doc.get("provenance") or {}
        if not isinstance(prov, Mapping):
            raise ValueError(f"{where}: 'provenance' must be an object, got {brief(prov)}")
        known = ("parameters", "fit", "observability", "maneuvers", "provenance")
        return cls(None if path is None else Path(path), params,
                   FitSummary.from_dict(where, doc.get("fit")), notes,
                   tuple(ManeuverEstimates.from_dict(where, i, m) for i, m in enumerate(man)),
                   prov,
                   {k: v for k, v in doc.items() if k not in known})


def read_estimates(path: str | os.PathLike) -> EstimatesFile:
    """Read an output error (or two-step) result ``estimates.json``, checked.

    Raises
    ------
    ValueError
        Naming the file and the key that is not in the contract's layout.

    Examples
    --------
    A calibration of one synthetic maneuver (truth K_alpha = 0.0819 1/deg) written as
    ``flowangles calibrate`` writes it, and read back:

    >>> import json, pathlib, tempfile
    >>> import numpy as np
    >>> from flowangles.calibration import CalibrationConfig, calibrate
    >>> from flowangles.simulation.synthetic_fpr import synthetic_campaign
    >>> maneuvers, _ = synthetic_campaign(np.random.default_rng(1), n_maneuvers=1,
    ...                                   duration_s=20.0)
    >>> result = calibrate(maneuvers, CalibrationConfig(probe_position_m=(8.6, 0.0, 0.5),
    ...                                                 imu_position_m=(0.0, 0.0, 0.0)))
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "estimates.json"
    >>> _ = path.write_text(json.dumps(result.to_estimates_json()))
    >>> est = read_estimates(path)
    >>> k = est.parameters["K_alpha"]
    >>> f"{k.value:.4f} {k.unit}", k.value == result.value("K_alpha"), k.at_bound
    ('0.0819 1/deg', True, False)
    >>> est.fit.success, est.at_bound
    (True, ())
    >>> _ = path.write_text(json.dumps({"parameters": {"K_alpha": {"value": "0.08"}}}))
    >>> read_estimates(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ...estimates.json: parameters.K_alpha: 'value' must be a number, got '0.08'
    """
    path = Path(path)
    return EstimatesFile.from_document(read_json(path, "estimates.json"), path)

"""``position_error.json`` as an object: :class:`PositionErrorFile`, read and checked once.

``flyby static`` writes it (:meth:`flyby.static.static_calibration.StaticCalibration.to_json`): the
fit of ``dp = c0 + c1 V + c2 V^2`` for each static source (``noseboom``, ``basic``) with its
covariance and verdict, the same against Mach (``noseboom_mach``, ``basic_mach``), per flap
setting (``by_flaps``), the ``findings`` of the fit (the one :class:`~flyby.findings.Finding`
type) and every flyby pass (``points``, read back into the
:class:`~flyby.static.flyby_passes.PassPoint` each was written from). The report and the
Python API read it here. Keys this module does not know are kept (``details``).
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from flyby.findings import Finding, read_findings
from flyby.io.atomic import read_json
from flyby.io.input_limits import brief
from flyby.result_fields import frozen, is_number
from flyby.static.flyby_passes import SOURCES, PassPoint

__all__ = ["FlybyPoint", "PassPoint", "PositionErrorFile", "SourceFit",
           "read_position_error_file"]


def _num(x) -> float:
    return float(x) if is_number(x) else math.nan


@dataclass(frozen=True)
class SourceFit:
    """A polynomial fit of ``position_error.json`` (one source, against speed or Mach).

    ``coefficients`` c0, c1, ... [unit, unit/x, ...] and their ``covariance``; ``x`` the
    abscissa (``vcas`` [m/s] or ``mach``); ``sigma`` the residual std, ``dof`` its degrees of
    freedom, ``level`` the bands' confidence level; ``outliers`` the passes set aside;
    ``verdict`` with ``within_tolerance`` and ``needs_correction`` (None on the Mach form);
    ``details`` the rest.
    """

    name: str
    coefficients: tuple[float, ...]
    covariance: np.ndarray
    x: str = "vcas"
    unit: str = "Pa"
    sigma: float = math.nan
    dof: int = 0
    level: float = 0.95
    outliers: tuple[str, ...] = ()
    verdict: str | None = None
    within_tolerance: bool | None = None
    needs_correction: bool | None = None
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        cov = np.array(self.covariance, dtype=float)
        cov.setflags(write=False)
        object.__setattr__(self, "covariance", cov)
        object.__setattr__(self, "details", frozen(self.details))

    @property
    def std(self) -> np.ndarray:
        """Standard deviations of the coefficients (the covariance's diagonal)."""
        return np.sqrt(np.diag(self.covariance))

    def __call__(self, x) -> np.ndarray:
        """The fitted error at `x` [m/s or Mach]."""
        return np.vander(np.asarray(x, float), len(self.coefficients),
                         increasing=True) @ np.asarray(self.coefficients)

    @classmethod
    def from_dict(cls, name: str, fit: Any, where: str) -> SourceFit:
        w = f"{where}: {name}"
        if not isinstance(fit, Mapping):
            raise ValueError(f"{w} must be an object with coefficients and covariance, got "
                             f"{brief(fit)}")
        c = fit.get("coefficients")
        if not isinstance(c, list) or not c or not all(is_number(v) for v in c):
            raise ValueError(f"{w}.coefficients must be a list of numbers, got {brief(c)}")
        try:
            cov = np.asarray(fit.get("covariance", []), dtype=float)
        except (TypeError, ValueError):
            cov = np.zeros(0)
        if cov.shape != (len(c), len(c)):
            raise ValueError(f"{w}.covariance must be {len(c)}x{len(c)} numbers, got shape "
                             f"{cov.shape}")
        out = fit.get("outliers") or []
        if not isinstance(out, list):
            raise ValueError(f"{w}.outliers must be a list, got {brief(out)}")
        flag = {k: fit.get(k) if isinstance(fit.get(k), bool) else None
                for k in ("within_tolerance", "needs_correction")}
        known = ("coefficients", "covariance", "speed", "x", "unit", "sigma", "dof", "level",
                 "outliers", "verdict", "within_tolerance", "needs_correction")
        return cls(name, tuple(float(v) for v in c), cov,
                   str(fit.get("speed") or fit.get("x") or "vcas"), str(fit.get("unit") or ""),
                   _num(fit.get("sigma")), int(fit["dof"]) if is_number(fit.get("dof")) else 0,
                   float(fit["level"]) if is_number(fit.get("level")) else 0.95,
                   tuple(str(o) for o in out),
                   str(fit["verdict"]) if isinstance(fit.get("verdict"), str) else None,
                   flag["within_tolerance"], flag["needs_correction"],
                   {k: v for k, v in fit.items() if k not in known})


FlybyPoint = PassPoint
"""A flyby pass of ``points``: the :class:`~flyby.static.flyby_passes.PassPoint` it was
written from (the name the Python API has given it)."""


@dataclass(frozen=True)
class PositionErrorFile:
    """``position_error.json``, read.

    Attributes
    ----------
    path : Path or None
    fits : mapping of str to SourceFit
        ``noseboom`` and ``basic`` against calibrated airspeed (where fitted), and
        ``noseboom_mach``, ``basic_mach`` against Mach.
    by_flaps : mapping of str to mapping of str to SourceFit
        The speed fits per flap setting (its value as written, e.g. ``"5"``).
    findings : tuple of Finding
    points : tuple of PassPoint
        Every pass, as :func:`~flyby.static.flyby_passes.build_pass_points` built it, with
        ``outlier_in`` the fits that left it out.
    provenance : mapping
    details : mapping
        Every other key (``flagged`` ...).
    """

    path: Path | None
    fits: Mapping[str, SourceFit]
    points: tuple[PassPoint, ...]
    by_flaps: Mapping[str, Mapping[str, SourceFit]] = field(default_factory=dict)
    findings: tuple[Finding, ...] = ()
    provenance: Mapping[str, Any] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("fits", "by_flaps", "provenance", "details"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    @property
    def sources(self) -> tuple[str, ...]:
        """The static sources fitted against speed, in the contract's order."""
        return tuple(s for s in SOURCES if s in self.fits)

    @property
    def used_points(self) -> tuple[PassPoint, ...]:
        return tuple(p for p in self.points if p.ok)

    @classmethod
    def from_document(cls, doc: Any, path: str | os.PathLike | None = None
                      ) -> PositionErrorFile:
        """Check and read a parsed ``position_error.json``.

        Raises
        ------
        ValueError
            Naming the file and the key that is not in the contract's layout.
        """
        where = str(path if path is not None else "position_error.json")
        if not isinstance(doc, Mapping):
            raise ValueError(f"{where}: expected a JSON object at the top, got "
                             f"{type(doc).__name__}")
        pts = doc.get("points")
        if not isinstance(pts, list):
            raise ValueError(f"{where}: 'points' must be a list of flyby passes, got "
                             f"{brief(pts)}")
        keys = [k for k in doc if k in SOURCES or k in (f"{s}_mach" for s in SOURCES)]
        fits = {k: SourceFit.from_dict(k, doc[k], where) for k in keys}
        flaps = doc.get("by_flaps") or {}
        if not isinstance(flaps, Mapping):
            raise ValueError(f"{where}: 'by_flaps' must be an object, got {brief(flaps)}")
        by_flaps = {str(f): frozen({s: SourceFit.from_dict(s, v, f"{where}: by_flaps.{f}")
                                     for s, v in (g.items() if isinstance(g, Mapping)
                                                  else ())})
                    for f, g in flaps.items()}
        prov = doc.get("provenance") or {}
        if not isinstance(prov, Mapping):
            raise ValueError(f"{where}: 'provenance' must be an object, got {brief(prov)}")
        known = {*keys, "points", "by_flaps", "findings", "provenance"}
        return cls(None if path is None else Path(path), fits,
                   tuple(PassPoint.from_dict(p, f"{where}: points[{i}]")
                         for i, p in enumerate(pts)), by_flaps,
                   read_findings(doc.get("findings"), f"{where}: findings"), prov,
                   {k: v for k, v in doc.items() if k not in known})


def read_position_error_file(path: str | os.PathLike) -> PositionErrorFile:
    """Read a static calibration result ``position_error.json``, checked.

    Raises
    ------
    ValueError
        Naming the file and the key that is not in the contract's layout.

    Examples
    --------
    The file ``flyby static`` writes, of the synthetic Table 1 passes, read back:

    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from flyby.simulation.synthetic_passes import synthetic_flyby_passes
    >>> from flyby.static.flyby_passes import RunwayAtmosphere, build_pass_points
    >>> from flyby.static.static_calibration import calibrate_static
    >>> from flyby.static.static_io import write_static_outputs
    >>> photos, log = synthetic_flyby_passes(np.random.default_rng(3))
    >>> points = build_pass_points(photos, log, RunwayAtmosphere(83.0, 101_200.0, 291.15))
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> pe = read_position_error_file(write_static_outputs(calibrate_static(points), out)["json"])
    >>> sorted(pe.fits), len(pe.points)
    (['basic', 'basic_mach', 'noseboom', 'noseboom_mach'], 16)
    >>> nb = pe.fits["noseboom"]
    >>> [round(c, 3) for c in nb.coefficients], nb.needs_correction    # truth 15, -0.6, 0.011
    ([20.538, -0.723, 0.012], True)
    """
    path = Path(path)
    return PositionErrorFile.from_document(read_json(path, "position_error.json"), path)

"""``diagnosis.json`` as an object: :class:`DiagnosisFile`, read and checked once.

:meth:`flowangles.diagnosis.result.DiagnosisResult.to_diagnosis_json` writes it: the costs of
the starting model and of the final one, the ``findings`` (read into the one
:class:`~flyby.findings.Finding` type), what could not be told apart (``ambiguous``), what
nothing in the catalog explains (``unexplained``), the ``symptoms`` of effects outside their
physical range, the observability notes, and the search's steps. The report and the Python
API read it here. Keys this module does not know are kept (``details``).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from flowangles.estimation.observability import ObservabilityNote
from flyby.findings import Finding, read_findings
from flyby.io.atomic import read_json
from flyby.io.input_limits import brief
from flyby.result_fields import frozen, number_or_none

__all__ = ["DiagnosisFile", "DiagnosisNote", "read_diagnosis"]

NOTE_KINDS = ("ambiguous", "unexplained", "symptoms")
"""The lists of ``diagnosis.json`` that say what the diagnosis could not settle."""


@dataclass(frozen=True)
class DiagnosisNote:
    """An entry of ``ambiguous``, ``unexplained`` or ``symptoms``: its ``kind`` (the list),
    its one-sentence ``explanation`` and the rest of its keys (``details``: the candidates
    and the maneuver that would separate them, the channel, window and band left over)."""

    kind: str
    explanation: str
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "details", frozen(self.details))

    @classmethod
    def from_item(cls, kind: str, item: Any, where: str) -> DiagnosisNote:
        if isinstance(item, str):
            return cls(kind, item)
        if not isinstance(item, Mapping):
            raise ValueError(f"{where} must be an object with an 'explanation', got "
                             f"{brief(item)}")
        text = item.get("explanation", item.get("message"))
        if not isinstance(text, str):
            raise ValueError(f"{where} must have an 'explanation' sentence, got {brief(text)}")
        return cls(kind, text, {k: v for k, v in item.items()
                                if k not in ("explanation", "message")})


@dataclass(frozen=True)
class DiagnosisFile:
    """``diagnosis.json``, read.

    Attributes
    ----------
    path : Path or None
    findings : tuple of Finding
        The effects accepted, in order (``details``: cost before and after, the tests, the
        parameters, the residual RMS before and after, the candidates it was preferred
        over).
    initial_cost, final_cost : float or None
        Cost (Eq. 10) of the starting model and with every finding.
    starting_model : tuple of str
        The parameters estimated from the start.
    ambiguous, unexplained, symptoms : tuple of DiagnosisNote
    observability : tuple of ObservabilityNote
    provenance : mapping
    details : mapping
        Every other key (localisation, steps, settings, absorbed, summary).
    """

    path: Path | None
    findings: tuple[Finding, ...]
    initial_cost: float | None = None
    final_cost: float | None = None
    starting_model: tuple[str, ...] = ()
    ambiguous: tuple[DiagnosisNote, ...] = ()
    unexplained: tuple[DiagnosisNote, ...] = ()
    symptoms: tuple[DiagnosisNote, ...] = ()
    observability: tuple[ObservabilityNote, ...] = ()
    provenance: Mapping[str, Any] = field(default_factory=dict)
    details: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self):
        for name in ("provenance", "details"):
            object.__setattr__(self, name, frozen(getattr(self, name)))

    def notes(self, kind: str) -> tuple[DiagnosisNote, ...]:
        """The entries of one of :data:`NOTE_KINDS`."""
        if kind not in NOTE_KINDS:
            raise ValueError(f"kind must be one of {', '.join(NOTE_KINDS)}, got {kind!r}")
        return getattr(self, kind)

    @classmethod
    def from_document(cls, doc: Any, path: str | os.PathLike | None = None) -> DiagnosisFile:
        """Check and read a parsed ``diagnosis.json``.

        Raises
        ------
        ValueError
            Naming the file and the key that is not in the layout.
        """
        where = path if path is not None else "diagnosis.json"
        if not isinstance(doc, Mapping):
            raise ValueError(f"{where}: expected a JSON object at the top, got "
                             f"{type(doc).__name__}")
        if not isinstance(doc.get("findings"), list):
            raise ValueError(f"{where}: 'findings' must be a list, got "
                             f"{brief(doc.get('findings'))}")
        notes = {}
        for kind in NOTE_KINDS:
            items = doc.get(kind) or []
            if not isinstance(items, list):
                raise ValueError(f"{where}: {kind!r} must be a list, got {brief(items)}")
            notes[kind] = tuple(DiagnosisNote.from_item(kind, u, f"{where}: {kind}[{i}]")
                                for i, u in enumerate(items))
        start = doc.get("starting_model") or []
        if not isinstance(start, list) or not all(isinstance(n, str) for n in start):
            raise ValueError(f"{where}: 'starting_model' must be a list of parameter names, "
                             f"got {brief(start)}")
        obs = doc.get("observability") or []
        if not isinstance(obs, list) or not all(isinstance(o, Mapping) and "term" in o
                                                for o in obs):
            raise ValueError(f"{where}: 'observability' must be a list of {{term, status, "
                             f"through, std}} objects, got {brief(obs)}")
        prov = doc.get("provenance") or {}
        if not isinstance(prov, Mapping):
            raise ValueError(f"{where}: 'provenance' must be an object, got {brief(prov)}")
        known = ("findings", "initial_cost", "final_cost", "starting_model", *NOTE_KINDS,
                 "observability", "provenance")
        return cls(None if path is None else Path(path),
                   read_findings(doc["findings"], f"{where}: findings"),
                   number_or_none(doc.get("initial_cost")),
                   number_or_none(doc.get("final_cost")), tuple(start),
                   notes["ambiguous"], notes["unexplained"], notes["symptoms"],
                   tuple(ObservabilityNote(str(o["term"]), str(o.get("status") or ""),
                                           str(o.get("through") or ""),
                                           number_or_none(o.get("std")))
                         for o in obs), prov,
                   {k: v for k, v in doc.items() if k not in known})


def read_diagnosis(path: str | os.PathLike) -> DiagnosisFile:
    """Read a diagnosis result ``diagnosis.json``, checked.

    Raises
    ------
    ValueError
        Naming the file and the key that is not in the layout.

    Examples
    --------
    Two synthetic maneuvers whose ``az`` carries a 2 % scale factor the starting model leaves
    out, diagnosed, written as ``flowangles diagnose`` writes them, and read back:

    >>> import pathlib, tempfile
    >>> import numpy as np
    >>> from flowangles.diagnosis import DiagnosisConfig, diagnose
    >>> from flowangles.diagnosis.io import write_diagnosis
    >>> from flowangles.simulation.synthetic_fpr import synthetic_campaign
    >>> truth = {"scale_az": 0.02, "tau_alpha": 0.0, "tau_beta": 0.0}
    >>> maneuvers, _ = synthetic_campaign(np.random.default_rng(2), n_maneuvers=2,
    ...                                   duration_s=30.0, truth=truth)
    >>> result = diagnose(maneuvers, DiagnosisConfig(probe_position_m=(8.6, 0.0, 0.5),
    ...                                              noise_draws=0))
    >>> out = pathlib.Path(tempfile.mkdtemp())
    >>> doc = read_diagnosis(write_diagnosis(out, result)["diagnosis"])
    >>> [(f.effect, f.channel, f"{f.value:.4f}", f.unit) for f in doc.findings]
    [('scale_factor', 'az', '0.0197', '-')]
    >>> doc.findings[0].value == result.findings[0].value, doc.ambiguous, doc.unexplained
    (True, (), ())
    >>> _ = (out / "diagnosis.json").write_text('{"findings": [{"effect": 3}]}')
    >>> read_diagnosis(out / "diagnosis.json")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ...diagnosis.json: findings[0] must have an 'effect' name, got 3
    """
    path = Path(path)
    return DiagnosisFile.from_document(read_json(path, "diagnosis.json"), path)

"""The model discrepancy diagnosis: what the model left out, found, sized and shown.

* the catalog and its models: :mod:`~flowangles.diagnosis.effects` (every candidate effect,
  its parameters, signature, bounds, confusable partners and physics),
  :mod:`~flowangles.diagnosis.effect_models` (the flight-path reconstruction with an effect
  added), :mod:`~flowangles.diagnosis.effect_terms` (their sensitivities),
  :mod:`~flowangles.diagnosis.physical_bounds` (what the data bound elsewhere: 1 g, the
  take-off roll);
* the search: :mod:`~flowangles.diagnosis.steps` (score tests orthogonalized against the
  model, refits), :mod:`~flowangles.diagnosis.pool` (the refits in worker processes),
  :mod:`~flowangles.diagnosis.search` (:func:`diagnose`: add the best, re-estimate, stop when
  nothing is significant), :mod:`~flowangles.diagnosis.result` (findings, ambiguities, the
  unexplained rest);
* files and figures: :mod:`~flowangles.diagnosis.io` (``diagnosis.json`` written),
  :mod:`~flowangles.diagnosis.results_file` (read back), :mod:`~flowangles.diagnosis.plots`.

Importable from here (each loaded on first use)::

    from flowangles.diagnosis import diagnose, DiagnosisConfig, DiagnosisResult
    from flowangles.diagnosis import read_diagnosis, DiagnosisFile
"""

from flyby._lazy import lazy_api

_API = {
    "diagnose": "flowangles.diagnosis.search",
    "DiagnosisConfig": "flowangles.diagnosis.search",
    "DiagnosisResult": "flowangles.diagnosis.result",
    "read_diagnosis": "flowangles.diagnosis.results_file",
    "DiagnosisFile": "flowangles.diagnosis.results_file",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_api("flowangles.diagnosis", _API, globals())

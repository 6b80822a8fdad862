"""The file of ``flowangles diagnose``: ``diagnosis.json``, written atomically.

::

    DIR/diagnosis.json               the contract's form (initial_cost, final_cost, findings)
                                     plus ambiguous, unexplained, absorbed, localisation,
                                     the score tests of every step, settings, summary and
                                     provenance

The figures beside it are drawn and written by
:func:`flowangles.diagnosis.plots.write_figures` (data files here, figures there).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from flyby.io.atomic import write_json

__all__ = ["DIAGNOSIS_FILE", "write_diagnosis"]

DIAGNOSIS_FILE = "diagnosis.json"


def write_diagnosis(out_dir: str | os.PathLike, result, provenance: Mapping | None = None
                    ) -> dict[str, Path]:
    """Write ``diagnosis.json`` of `result` into `out_dir`.

    Parameters
    ----------
    out_dir : path
        Output folder (created if missing).
    result : flowangles.diagnosis.DiagnosisResult
    provenance : mapping, optional
        Stored under ``provenance`` (command line, campaign, software).

    Returns
    -------
    dict of str to Path
        ``diagnosis``: the path written.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a folder, got the file {out}")
    out.mkdir(parents=True, exist_ok=True)
    doc = result.to_diagnosis_json()
    if provenance is not None:
        doc["provenance"] = dict(provenance)
    return {"diagnosis": write_json(out / DIAGNOSIS_FILE, doc)}

"""Files of ``flowangles diagnose``: ``diagnosis.json`` and the figures, written atomically.

::

    DIR/diagnosis.json               the contract's form (initial_cost, final_cost, findings)
                                     plus ambiguous, unexplained, absorbed, localisation,
                                     the score tests of every step, settings, summary and
                                     provenance
    DIR/diagnosis_cost.png           cost of the starting model and after each finding
    DIR/diagnosis_localisation.png   residual RMS over the noise floor per channel and
                                     maneuver, starting and final model
    DIR/diagnosis_finding_<k>_<effect>_<channel>.png
                                     residuals before/after and the evidence of finding k
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path

from flyby.atomic import atomic_write_bytes, write_json
from flyby.result_set import safe_name

__all__ = ["DIAGNOSIS_FILE", "write_diagnosis"]

DIAGNOSIS_FILE = "diagnosis.json"


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    return buf.getvalue()


def write_diagnosis(out_dir: str | os.PathLike, result, provenance: Mapping | None = None,
                    figures: bool = True) -> dict[str, Path]:
    """Write ``diagnosis.json`` (and the figures) of `result` into `out_dir`.

    Parameters
    ----------
    out_dir : path
        Output folder (created if missing).
    result : flowangles.diagnosis.DiagnosisResult
    provenance : mapping, optional
        Stored under ``provenance`` (command line, campaign, software).
    figures : bool
        Also draw the PNG figures.

    Returns
    -------
    dict of str to Path
        ``diagnosis`` and one entry per figure.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out must be a folder, got the file {out}")
    out.mkdir(parents=True, exist_ok=True)
    doc = result.to_diagnosis_json()
    if provenance is not None:
        doc["provenance"] = dict(provenance)
    written = {"diagnosis": write_json(out / DIAGNOSIS_FILE, doc)}
    if figures:
        written.update(_figures(out, result))
    return written


def _figures(out: Path, result) -> dict[str, Path]:
    from matplotlib.figure import Figure  # no pyplot: the caller's backend stays as it is

    from flowangles.diagnosis.plots import (
        plot_cost_steps,
        plot_finding,
        plot_localisation,
    )

    paths = {}
    fig = Figure(figsize=(6, 3.5))
    plot_cost_steps(result, fig.subplots())
    paths["cost"] = atomic_write_bytes(out / "diagnosis_cost.png", _png(fig))
    fig = Figure(figsize=(11, 4))
    axes = fig.subplots(1, 2)
    plot_localisation(result, axes[0])
    plot_localisation(result, axes[1], after=True)
    paths["localisation"] = atomic_write_bytes(out / "diagnosis_localisation.png", _png(fig))
    for k, f in enumerate(result.findings):
        fig = Figure(figsize=(11, 3.5))
        axes = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 1]})
        plot_finding(result, k, axes)
        name = safe_name(f"diagnosis_finding_{k + 1}_{f.effect}_{f.channel or 'none'}") + ".png"
        paths[f"finding_{k + 1}"] = atomic_write_bytes(out / name, _png(fig))
    return paths

"""The full calibration report: the result files of a campaign gathered into one document.

The report reads **only files** (design.md): the results of the contract, found in the
results folder (and, for the tower flyby, in the flyby folder),

=========================  =========================  ===============
file                       written by                 section
=========================  =========================  ===============
``flybys.csv``             ``flyby process``          tower flyby
``position_error.json``    ``flyby static``           tower flyby
``estimates.json``         ``flowangles calibrate``   flow angles
``windbox.json``           ``flowangles windbox``     wind box
``diagnosis.json``         ``flowangles diagnose``    diagnosis
=========================  =========================  ===============

plus the campaign (``campaign.toml`` and its flight data) and the site (``site.toml``).
Optional inputs, used when present:

* ``fit_timehistories.npz`` beside ``estimates.json`` and ``windbox_timehistories.npz``
  beside ``windbox.json``: measured and model time histories (see :data:`TIMEHISTORY_KEYS`
  and :func:`write_timehistories`), for the figures of measured against estimated signals;
* a photograph with its detections drawn in: the first (sorted) ``*overlay*.png`` or
  ``*detections*.png`` in the flyby results folder or its ``overlays/`` subfolder.

A section whose result file is absent is listed as *not run*, with the command that makes
it; nothing is invented. :func:`collect_report` builds the renderer-neutral model
(:class:`Report`, in
:mod:`flowangles.report_document`), :func:`build_report` writes ``report.html`` and ``report.pdf``.
"""

from __future__ import annotations

import os
import shlex
from datetime import UTC, datetime
from pathlib import Path

from flowangles import report_flowangles as rf
from flowangles import report_sections as rs
from flowangles import report_summary as rsum
from flowangles.report_answers import answers
from flowangles.report_document import FigureSpec, InputFile, Report, Section, Table
from flowangles.report_html import render_html
from flowangles.report_inputs import (
    OPTIONAL_CHANNELS,
    OPTIONAL_FILES,
    RESULT_FILES,
    ReportInputs,
    read_photo,
    read_report_inputs,
    sha256_of,
)
from flowangles.report_pdf import render_pdf
from flowangles.timehistories import (
    TIMEHISTORY_KEYS,
    TimeHistories,
    read_timehistories,
    write_timehistories,
)
from flyby.atomic import atomic_write_bytes, atomic_write_text

__all__ = [
    "OPTIONAL_CHANNELS",
    "OPTIONAL_FILES",
    "RESULT_FILES",
    "TIMEHISTORY_KEYS",
    "FigureSpec",
    "InputFile",
    "Report",
    "ReportInputs",
    "Section",
    "Table",
    "TimeHistories",
    "build_report",
    "collect_report",
    "read_photo",
    "read_report_inputs",
    "read_timehistories",
    "sha256_of",
    "write_timehistories",
]


def _input_files(inp: ReportInputs) -> tuple[InputFile, ...]:
    return tuple(InputFile(role, Path(p), Path(p).stat().st_size, sha256_of(p))
                 for role, p in inp.files.items())


def collect_report(campaign_dir: str | os.PathLike, results_dir: str | os.PathLike,
                   flyby_dir: str | os.PathLike | None = None, command_line: str = "",
                   created: str | None = None) -> Report:
    """The report model of a campaign and its results (no file written).

    `created` is the date shown (ISO 8601; default now, UTC). See
    :func:`read_report_inputs` for the other arguments.
    """
    inp = read_report_inputs(campaign_dir, results_dir, flyby_dir, command_line)
    when = created or datetime.now(UTC).replace(microsecond=0).isoformat()
    inputs = _input_files(inp)
    ctx = rs.Context.from_inputs(inp)
    sections = [rs.test_program(ctx), rs.tower_flyby(ctx), rf.flow_angles(ctx),
                rf.wind_box(ctx), rf.diagnosis(ctx), rs.estimate_tables(ctx)]
    sections.append(rsum.conclusions(ctx, sections))
    sections.insert(0, answers(ctx, sections))
    sections.append(rsum.reproducibility(ctx, inputs, when))
    return Report("Air data system calibration report", inp.campaign.name, when,
                  tuple(sections), inputs)


def _default_command(campaign_dir, results_dir, out_dir, flyby_dir) -> str:
    argv = ["flowangles", "report", os.fspath(campaign_dir), "--out", os.fspath(out_dir)]
    if Path(results_dir) != Path(out_dir):
        argv += ["--results", os.fspath(results_dir)]
    if flyby_dir is not None:
        argv += ["--flyby", os.fspath(flyby_dir)]
    return shlex.join(argv)


def build_report(campaign_dir: str | os.PathLike, results_dir: str | os.PathLike,
                 out_dir: str | os.PathLike, flyby_dir: str | os.PathLike | None = None,
                 command_line: str | None = None, created: str | None = None,
                 inputs: dict | None = None) -> dict[str, Path]:
    """Write ``report.html`` (self-contained) and ``report.pdf`` into `out_dir`.

    Takes whatever result files exist in `results_dir` (see :func:`collect_report`).
    `inputs`, a dict, receives the files read by role (for a manifest).

    Returns
    -------
    dict
        ``{"html": Path, "pdf": Path}``.
    """
    cmd = command_line or _default_command(campaign_dir, results_dir, out_dir, flyby_dir)
    report = collect_report(campaign_dir, results_dir, flyby_dir, cmd, created)
    if inputs is not None:
        inputs.update({f.role: f.path for f in report.inputs})
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir: {out} is a file, not a folder")
    out.mkdir(parents=True, exist_ok=True)
    html = atomic_write_text(out / "report.html", render_html(report))
    pdf = atomic_write_bytes(out / "report.pdf", render_pdf(report))
    return {"html": html, "pdf": pdf}

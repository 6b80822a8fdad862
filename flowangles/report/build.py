"""The report built: :func:`collect_report` gathers the result files of a campaign into the
renderer-neutral model (:class:`~flowangles.report.document.Report`), :func:`build_report`
writes it as ``report.html`` and ``report.pdf`` (:mod:`flowangles.report` says what is read).
"""

from __future__ import annotations

import os
import shlex
from datetime import UTC, datetime
from pathlib import Path

import flowangles.report.flow_sections as rf
import flowangles.report.sections as rs
import flowangles.report.summary as rsum
from flowangles.report.answers import answers
from flowangles.report.document import InputFile, Report
from flowangles.report.inputs import (
    ReportInputs,
    read_report_inputs,
    sha256_of,
)
from flowangles.report.render_html import render_html
from flowangles.report.render_pdf import render_pdf
from flyby.io.atomic import atomic_write_bytes, atomic_write_text

__all__ = ["build_report", "collect_report"]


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

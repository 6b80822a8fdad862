"""The report's document model: sections, tables, figures and the files read.

Renderer-neutral (design.md): :mod:`flowangles.report.render_html` and
:mod:`flowangles.report.render_pdf` write these objects out; the section builders
(:mod:`flowangles.report.sections`, :mod:`flowangles.report.flow_sections`,
:mod:`flowangles.report.summary`) make them from the result files. Nothing here reads or
writes a file.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["FigureSpec", "InputFile", "Report", "Section", "Table"]


@dataclass(frozen=True)
class Table:
    """A table of text cells: `title`, column headings, rows of equal length, a note."""

    title: str
    columns: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    note: str = ""
    key: str = ""


@dataclass(frozen=True)
class FigureSpec:
    """A figure to draw: ``draw(fig)`` fills a matplotlib Figure (or SubFigure).

    `size` is the figure size in inches for the HTML (the PDF scales it to its page).
    """

    key: str
    caption: str
    draw: Callable[[Any], Any]
    size: tuple[float, float] = (7.0, 4.2)


@dataclass(frozen=True)
class Section:
    """One section of the report.

    `status` is ``"complete"``, ``"partial"`` (some inputs missing), ``"not run"`` (its
    result file is absent) or ``"not applicable"``; `commands` are the command lines that
    produce the missing inputs.
    """

    key: str
    title: str
    status: str
    text: tuple[str, ...] = ()
    tables: tuple[Table, ...] = ()
    figures: tuple[FigureSpec, ...] = ()
    commands: tuple[str, ...] = ()


@dataclass(frozen=True)
class InputFile:
    """A file the report read: its role, path, size [bytes] and SHA-256."""

    role: str
    path: Path
    size: int
    sha256: str


@dataclass(frozen=True)
class Report:
    """The report model: title block and sections, independent of HTML or PDF.

    Examples
    --------
    >>> t = Table("Estimates", ("parameter", "value"), (("K_alpha", "0.0819 +- 0.0001 /deg"),))
    >>> rep = Report("Air data system calibration report", "demo", "2026-12-22",
    ...              (Section("answers", "The answers", "complete", tables=(t,)),
    ...               Section("windbox", "Wind box", "not run",
    ...                       commands=("flowangles windbox campaign --out results",))))
    >>> rep.section("windbox").status, rep.section("windbox").commands
    ('not run', ('flowangles windbox campaign --out results',))
    >>> [row[0] for table in rep.tables for row in table.rows]
    ['K_alpha']
    >>> rep.section("flyby")
    Traceback (most recent call last):
    ...
    ValueError: key: no section 'flyby'; sections: answers, windbox
    """

    title: str
    campaign: str
    created: str
    sections: tuple[Section, ...]
    inputs: tuple[InputFile, ...] = ()

    @property
    def figures(self) -> tuple[FigureSpec, ...]:
        return tuple(f for s in self.sections for f in s.figures)

    @property
    def tables(self) -> tuple[Table, ...]:
        return tuple(t for s in self.sections for t in s.tables)

    def section(self, key: str) -> Section:
        """The section called `key` (``"flyby"``, ``"flow_angles"`` ...)."""
        for s in self.sections:
            if s.key == key:
                return s
        raise ValueError(f"key: no section {key!r}; sections: "
                         f"{', '.join(s.key for s in self.sections)}")

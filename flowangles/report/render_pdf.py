"""The report as PDF with matplotlib's PdfPages (no other dependency): a title page, then
per section its text and tables (drawn as text on A4 pages, broken across pages with the
header row repeated) and its figures (vector, up to two per page, with captions)."""

from __future__ import annotations

import io
import textwrap

from flowangles.report.document import FigureSpec, Report, Section, Table

__all__ = ["A4", "render_pdf"]

A4 = (8.27, 11.69)
LEFT, RIGHT, TOP, BOTTOM = 0.07, 0.93, 0.95, 0.05
USABLE_IN = (RIGHT - LEFT) * A4[0]
CAPTION_IN = 0.55      # height kept under each figure for its caption [in]
BLUE = "#1f3b73"


class _Pager:
    """Flows headings, paragraphs and tables down A4 pages of a PdfPages."""

    def __init__(self, pdf, report: Report):
        self.pdf, self.report = pdf, report
        self.fig = None
        self.y = TOP
        self.page = 1          # the title page is page 1

    def _line(self, size: float) -> float:
        return size * 1.45 / 72.0 / A4[1]

    def new_page(self) -> None:
        from matplotlib.figure import Figure

        self.finish()
        self.page += 1
        self.fig = Figure(figsize=A4)
        self.fig.text(LEFT, 0.975, f"{self.report.title} · {self.report.campaign}",
                      fontsize=7, color="0.4")
        self.fig.text(RIGHT, 0.025, f"page {self.page}", fontsize=7, color="0.4", ha="right")
        self.y = TOP

    def finish(self) -> None:
        if self.fig is not None:
            self.pdf.savefig(self.fig)
            self.fig = None

    def room(self, height: float) -> None:
        if self.fig is None or self.y - height < BOTTOM:
            self.new_page()

    def text(self, s: str, size: float = 9.0, weight: str = "normal", color: str = "k",
             family: str = "sans-serif", indent: float = 0.0) -> None:
        width = int(USABLE_IN * 72 / (0.52 * size)) - int(indent * 100)
        for line in textwrap.wrap(s, width) or [""]:
            self.room(self._line(size))
            self.fig.text(LEFT + indent, self.y, line, fontsize=size, weight=weight,
                          color=color, family=family, va="top")
            self.y -= self._line(size)

    def space(self, size: float = 6.0) -> None:
        self.y -= self._line(size)

    def table(self, t: Table, size: float = 6.5) -> None:
        from matplotlib.lines import Line2D
        from matplotlib.patches import Rectangle

        self.room(self._line(9) * 2 + self._line(size) * 3)
        self.text(t.title, 9, "bold", BLUE)
        total = int(USABLE_IN * 72 / (0.6 * size))      # digits are 0.64 em wide
        want = [max([len(c)] + [len(r[i]) for r in t.rows]) + 2
                for i, c in enumerate(t.columns)]
        widths = _fit_widths(want, total)
        xs = [LEFT]
        for w in widths:
            xs.append(xs[-1] + (RIGHT - LEFT) * w / sum(widths))

        def draw_row(cells, bold: bool) -> None:
            wrapped = [textwrap.wrap(c, max(w - 1, 4)) or [""] for c, w in
                       zip(cells, widths, strict=True)]
            h = max(len(w) for w in wrapped) * self._line(size) + 0.004
            if self.y - h < BOTTOM:
                self.new_page()
                if not bold:
                    draw_row(t.columns, True)
            if bold:
                self.fig.add_artist(Rectangle((LEFT, self.y - h), RIGHT - LEFT, h,
                                              transform=self.fig.transFigure,
                                              color="#eef1f7", zorder=0))
            for x, lines in zip(xs, wrapped, strict=False):
                self.fig.text(x + 0.003, self.y - 0.002, "\n".join(lines), fontsize=size,
                              va="top", weight="bold" if bold else "normal",
                              linespacing=1.25)
            self.y -= h
            self.fig.add_artist(Line2D([LEFT, RIGHT], [self.y, self.y], lw=0.4, color="0.7",
                                       transform=self.fig.transFigure))

        draw_row(t.columns, True)
        for r in t.rows:
            draw_row(r, False)
        if not t.rows:
            self.text("(no rows)", size, color="0.4")
        if t.note:
            self.text(t.note, size, color="0.35")
        self.space()


def _fit_widths(want: list[int], total: int) -> list[int]:
    """Column widths in characters: as wanted if they fit, else the widest ones shrunk."""
    w = list(want)
    while sum(w) > total:
        i = max(range(len(w)), key=lambda k: w[k])
        w[i] = max(6, int(w[i] * 0.9))
        if all(x <= 6 for x in w):
            break
    return w


def _title_page(pdf, report: Report) -> None:
    from matplotlib.figure import Figure
    from matplotlib.patches import Rectangle

    fig = Figure(figsize=A4)
    fig.add_artist(Rectangle((0, 0.8), 1, 0.2, transform=fig.transFigure, color=BLUE))
    fig.text(0.5, 0.9, report.title, ha="center", va="center", fontsize=20, color="w",
             weight="bold")
    fig.text(0.5, 0.74, report.campaign, ha="center", fontsize=14, wrap=True)
    fig.text(0.5, 0.70, report.created, ha="center", fontsize=10, color="0.35")
    y = 0.62
    fig.text(0.15, y, "Sections", fontsize=12, weight="bold", color=BLUE)
    for i, s in enumerate(report.sections, 1):
        y -= 0.028
        fig.text(0.17, y, f"{i}. {s.title}", fontsize=10)
        fig.text(0.80, y, s.status, fontsize=10, ha="right",
                 color={"complete": "#1b5e20", "partial": "#7a5a00",
                        "not run": "#8b1a1a"}.get(s.status, "0.3"))
    fig.text(0.5, 0.06, f"{len(report.figures)} figures · {len(report.tables)} tables · "
             f"{len(report.inputs)} input files (SHA-256 in the reproducibility section)",
             ha="center", fontsize=8, color="0.4")
    pdf.savefig(fig)


def _figure_pages(pdf, pager: _Pager, figs: tuple[FigureSpec, ...], first: int) -> int:
    """Figures of a section, packed up to two per page; returns the next figure number."""
    from matplotlib.figure import Figure

    budget = A4[1] * (TOP - BOTTOM) - 0.3
    groups: list[list[FigureSpec]] = []
    for f in figs:
        h = _height(f)
        if groups and len(groups[-1]) < 2 and sum(_height(g) + CAPTION_IN for g in groups[-1]) \
                + h + CAPTION_IN <= budget:
            groups[-1].append(f)
        else:
            groups.append([f])
    n = first
    for g in groups:
        pager.finish()
        pager.page += 1
        page = Figure(figsize=A4, layout="constrained")
        ratios = [r for f in g for r in (_height(f), CAPTION_IN)]
        rest = max(budget - sum(ratios), 0.01)
        subs = page.subfigures(len(ratios) + 1, 1, height_ratios=ratios + [rest])
        for k, f in enumerate(g):
            try:
                f.draw(subs[2 * k])
                cap = f"Figure {n}. {f.caption}"
            except Exception as exc:  # shown, not hidden (as in the HTML)
                cap = f"Figure {n} ({f.key}) could not be drawn: {type(exc).__name__}: {exc}"
            subs[2 * k + 1].text(0.5, 0.9, "\n".join(textwrap.wrap(cap, 110)), ha="center",
                                 va="top", fontsize=8)
            n += 1
        page.text(0.5, 0.01, f"page {pager.page}", fontsize=7, color="0.4", ha="center")
        pdf.savefig(page)
    return n


def _height(f: FigureSpec) -> float:
    """Height on the page [in] of a figure scaled to the usable width."""
    return min(f.size[1] * USABLE_IN / f.size[0], A4[1] * (TOP - BOTTOM) - 1.5)


def _section(pdf, pager: _Pager, s: Section, number: int, fig_no: int) -> int:
    pager.new_page()
    pager.text(f"{number}. {s.title}", 14, "bold", BLUE)
    pager.text(f"status: {s.status}", 8, color="0.35")
    pager.space()
    for p in s.text:
        pager.text(p, 9)
        pager.space(3)
    if s.commands:
        pager.text("To produce the missing results:", 9, "bold")
        for c in s.commands:
            pager.text(c, 8, family="monospace", indent=0.02)
        pager.space()
    for t in s.tables:
        pager.table(t)
    pager.finish()
    return _figure_pages(pdf, pager, s.figures, fig_no)


def render_pdf(report: Report) -> bytes:
    """The PDF bytes of `report`."""
    from matplotlib.backends.backend_pdf import PdfPages

    buf = io.BytesIO()
    with PdfPages(buf, metadata={"Title": report.title, "Subject": report.campaign,
                                 "Creator": "flowangles report"}) as pdf:
        _title_page(pdf, report)
        pager = _Pager(pdf, report)
        n = 1
        for i, s in enumerate(report.sections, 1):
            n = _section(pdf, pager, s, i, n)
        pager.finish()
    return buf.getvalue()

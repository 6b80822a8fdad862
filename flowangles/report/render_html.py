"""The report as one self-contained HTML page: CSS inline, figures embedded as base64 PNG,
no external URL. Every text is escaped with :func:`html.escape`.

The page checks itself when loaded: a small inline script verifies that every figure
decoded (``naturalWidth > 0``) and that every table is there, and writes the outcome into
``<body data-check="ok">`` (or ``"fail: ..."``), which a headless browser's ``--dump-dom``
shows.
"""

from __future__ import annotations

import base64
import html
import io
from string import Template

from flowangles.report.document import FigureSpec, Report, Section, Table

__all__ = ["CSS", "figure_png", "render_html"]

CSS = """
body{font-family:"DejaVu Sans",Helvetica,Arial,sans-serif;max-width:60rem;margin:2rem auto;
padding:0 1rem;color:#1a1a1a;line-height:1.45;font-size:15px}
header{border-bottom:3px solid #1f3b73;margin-bottom:1.5rem}
h1{color:#1f3b73;margin-bottom:.2rem}h2{color:#1f3b73;border-bottom:1px solid #ccd;
padding-bottom:.2rem;margin-top:2.2rem}h3{font-size:1rem;margin:1.2rem 0 .4rem}
.meta{color:#555;margin:.2rem 0 1rem}
.status{display:inline-block;font-size:.8rem;padding:.1rem .5rem;border-radius:.6rem;
margin-left:.5rem;vertical-align:middle;font-weight:normal}
.status-complete{background:#dcefdc;color:#1b5e20}.status-partial{background:#fff1c9;
color:#7a5a00}.status-not-run{background:#f9d6d5;color:#8b1a1a}
.status-not-applicable{background:#e6e6e6;color:#444}
table{border-collapse:collapse;margin:.4rem 0 1rem;font-size:.85rem;width:100%}
th,td{border:1px solid #c8ccd6;padding:.25rem .45rem;text-align:left;vertical-align:top}
th{background:#eef1f7}tr:nth-child(even) td{background:#fafbfd}
td.hash{font-family:monospace;font-size:.72rem;word-break:break-all}
.note{color:#555;font-size:.8rem;margin-top:-.6rem}
figure{margin:1rem 0;text-align:center}figure img{max-width:100%;height:auto;
border:1px solid #e2e4ea}figcaption{font-size:.85rem;color:#333;margin-top:.3rem}
pre{background:#f4f5f8;padding:.6rem;border-radius:.3rem;overflow-x:auto;font-size:.85rem}
nav ol{columns:2;font-size:.9rem}.figure-error{color:#8b1a1a}
"""

_SCRIPT = """
(function () {
  var errors = [];
  window.addEventListener('error', function (e) { errors.push(String(e.message)); });
  window.addEventListener('load', function () {
    var body = document.body;
    var imgs = Array.prototype.slice.call(document.images);
    var bad = imgs.filter(function (i) { return !i.complete || i.naturalWidth === 0; });
    var nt = document.querySelectorAll('table.report-table').length;
    var wantF = parseInt(body.getAttribute('data-expected-figures'), 10);
    var wantT = parseInt(body.getAttribute('data-expected-tables'), 10);
    var problems = [];
    if (bad.length) { problems.push(bad.length + ' figure(s) not rendered'); }
    if (imgs.length !== wantF) { problems.push(imgs.length + ' of ' + wantF + ' figures'); }
    if (nt !== wantT) { problems.push(nt + ' of ' + wantT + ' tables'); }
    problems = problems.concat(errors);
    body.setAttribute('data-images', String(imgs.length));
    body.setAttribute('data-tables', String(nt));
    body.setAttribute('data-check', problems.length ? 'fail: ' + problems.join('; ') : 'ok');
  });
})();
"""

_PAGE = Template("""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>$title</title>
<style>$css</style>
</head>
<body data-check="pending" data-expected-figures="$n_figures" data-expected-tables="$n_tables">
<header>
<h1>$title</h1>
<p class="meta">$campaign &middot; $created</p>
</header>
<nav><h2>Contents</h2><ol>$toc</ol></nav>
$sections
<script>$script</script>
</body>
</html>
""")


def e(text) -> str:
    """Escaped text."""
    return html.escape(str(text), quote=True)


def figure_png(spec: FigureSpec, dpi: int = 100) -> bytes:
    """Draw `spec` on a new matplotlib Figure (no pyplot state) and return the PNG bytes."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=spec.size, layout="constrained")
    spec.draw(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _status_class(status: str) -> str:
    return "status status-" + status.replace(" ", "-")


def _table(t: Table) -> str:
    head = "".join(f"<th>{e(c)}</th>" for c in t.columns)
    hashcol = [i for i, c in enumerate(t.columns) if c.startswith("SHA-256")]
    body = "".join("<tr>" + "".join(
        f'<td class="hash">{e(c)}</td>' if i in hashcol else f"<td>{e(c)}</td>"
        for i, c in enumerate(r)) + "</tr>" for r in t.rows)
    note = f'<p class="note">{e(t.note)}</p>' if t.note else ""
    return (f"<h3>{e(t.title)}</h3>\n<table class=\"report-table\" data-table=\"{e(t.key)}\">"
            f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>{note}")


def _figure(spec: FigureSpec, number: int) -> str:
    try:
        data = base64.b64encode(figure_png(spec)).decode("ascii")
    except Exception as exc:  # a figure that cannot be drawn is shown as such, not hidden
        return (f'<p class="figure-error">Figure {number} ({e(spec.key)}) could not be drawn: '
                f"{e(type(exc).__name__)}: {e(exc)}</p>")
    return (f'<figure id="fig-{e(spec.key)}"><img src="data:image/png;base64,{data}" '
            f'alt="{e(spec.caption)}" data-figure="{e(spec.key)}">'
            f"<figcaption>Figure {number}. {e(spec.caption)}</figcaption></figure>")


def _section(s: Section, number: int, fig_no: list[int]) -> str:
    parts = [f'<section id="sec-{e(s.key)}" data-status="{e(s.status)}">',
             f'<h2>{number}. {e(s.title)}<span class="{_status_class(s.status)}">'
             f"{e(s.status)}</span></h2>"]
    parts += [f"<p>{e(p)}</p>" for p in s.text]
    if s.commands:
        parts.append("<p>To produce the missing results:</p><pre><code>"
                     + "\n".join(e(c) for c in s.commands) + "</code></pre>")
    parts += [_table(t) for t in s.tables]
    for f in s.figures:
        fig_no[0] += 1
        parts.append(_figure(f, fig_no[0]))
    parts.append("</section>")
    return "\n".join(parts)


def render_html(report: Report) -> str:
    """The self-contained HTML text of `report`."""
    fig_no = [0]
    sections = "\n".join(_section(s, i, fig_no) for i, s in enumerate(report.sections, 1))
    toc = "".join(f'<li><a href="#sec-{e(s.key)}">{e(s.title)}</a> '
                  f'<span class="{_status_class(s.status)}">{e(s.status)}</span></li>'
                  for s in report.sections)
    return _PAGE.substitute(title=e(report.title), campaign=e(report.campaign),
                            created=e(report.created), toc=toc, sections=sections, css=CSS,
                            script=_SCRIPT, n_figures=len(report.figures),
                            n_tables=len(report.tables))

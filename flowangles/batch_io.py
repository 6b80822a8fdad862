"""The summary of a batch: one table, ``batch_summary.csv`` and ``batch_summary.json``.

One row per campaign in the order given: its name, the step, the exit status and what it
means, the wall time, the headline numbers of its result files (value and std) and the
diagnosis' findings, and the last message it wrote when it failed.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

from flowangles.batch import CampaignJob, CampaignOutcome, ItemOutcome
from flyby.io.atomic import atomic_write_text

__all__ = ["STATUS_TEXT", "summary_rows", "format_table", "write_summary"]

STATUS_TEXT = {0: "ok", 1: "failed", 2: "bad input", 3: "environment"}
"""The exit statuses of the commands (README, Commands)."""


def _fmt(value: float, std: float | None) -> str:
    if std is None or not math.isfinite(std):
        return f"{value:.6g}"
    return f"{value:.6g} ± {std:.2g}"


def summary_rows(jobs: Sequence[CampaignJob], outcomes: Sequence[ItemOutcome]
                 ) -> tuple[list[str], list[dict]]:
    """Column names and one row (a dict of text cells) per campaign."""
    keys: list[str] = []
    for o in outcomes:
        if o.ok and isinstance(o.value, CampaignOutcome):
            keys += [k for k in o.value.results if k not in keys]
    columns = ["campaign", "step", "status", "seconds", *keys, "findings", "message"]
    rows = []
    for job, o in zip(jobs, outcomes, strict=True):
        row = {"campaign": job.name, "step": job.step, "seconds": f"{o.seconds:.1f}"}
        if not o.ok:
            row.update(status="error", message=o.error or "")
        else:
            c: CampaignOutcome = o.value
            row.update(status=STATUS_TEXT.get(c.status, f"exit {c.status}"),
                       message="" if c.ok else c.message,
                       findings="; ".join(c.findings))
            row.update({k: _fmt(*v) for k, v in c.results.items()})
        rows.append({k: row.get(k, "") for k in columns})
    return columns, rows


def format_table(columns: Sequence[str], rows: Sequence[dict], max_cell: int = 60) -> str:
    """The summary as a plain-text table for the console."""
    cells = [[str(r[c])[:max_cell] for c in columns] for r in rows]
    width = [max([len(c)] + [len(r[i]) for r in cells]) for i, c in enumerate(columns)]
    line = "  ".join(c.ljust(w) for c, w in zip(columns, width, strict=True))
    out = [line, "  ".join("-" * w for w in width)]
    out += ["  ".join(v.ljust(w) for v, w in zip(r, width, strict=True)) for r in cells]
    return "\n".join(out)


def write_summary(out: str | Path, columns: Sequence[str], rows: Sequence[dict]
                  ) -> dict[str, Path]:
    """``batch_summary.csv`` and ``batch_summary.json`` in `out`, each written atomically."""
    import json

    out = Path(out)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(columns), lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    return {"csv": atomic_write_text(out / "batch_summary.csv", buf.getvalue()),
            "json": atomic_write_text(out / "batch_summary.json",
                                      json.dumps({"columns": list(columns), "rows": list(rows)},
                                                 indent=1, ensure_ascii=False) + "\n")}

"""``flybys.csv``: one row per photograph with the height of the aircraft reference point.

Columns (the contract): ``file,camera,time,height_m,height_std_m,x_m,y_m,method,
lights_used,reprojection_px,status``. A photo without a height has empty numeric cells and
a ``status`` saying why.
"""

from __future__ import annotations

import csv
import io
import math
import os
from dataclasses import dataclass
from pathlib import Path

from flyby.atomic import atomic_write_text
from flyby.flyby_passes import PhotoHeight

__all__ = ["FLYBYS_COLUMNS", "FlybyRow", "write_flybys_csv", "read_flybys_csv"]

FLYBYS_COLUMNS = ("file", "camera", "time", "height_m", "height_std_m", "x_m", "y_m",
                  "method", "lights_used", "reprojection_px", "status")
_FLOATS = ("time", "height_m", "height_std_m", "x_m", "y_m", "reprojection_px")


@dataclass(frozen=True)
class FlybyRow:
    """One row of ``flybys.csv``; NaN where there is no value."""

    file: str
    camera: str
    time: float
    height_m: float = math.nan
    height_std_m: float = math.nan
    x_m: float = math.nan
    y_m: float = math.nan
    method: str = "auto"
    lights_used: int = 0
    reprojection_px: float = math.nan
    status: str = "ok"

    def photo_height(self) -> PhotoHeight:
        return PhotoHeight(self.file, self.camera, self.time, self.height_m,
                           self.height_std_m, self.status)


def _fmt(v) -> str:
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.6f}".rstrip("0").rstrip(".")
    return str(v)


def write_flybys_csv(path: str | os.PathLike, rows: list[FlybyRow]) -> Path:
    """Write `rows` atomically as ``flybys.csv``."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(FLYBYS_COLUMNS)
    for r in rows:
        w.writerow([_fmt(getattr(r, c)) for c in FLYBYS_COLUMNS])
    return atomic_write_text(path, buf.getvalue())


def read_flybys_csv(path: str | os.PathLike) -> list[FlybyRow]:
    """Read ``flybys.csv``; a missing column or a malformed number names the file and line."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such flybys file (run `flyby process` first)")
    with open(path, newline="", encoding="utf-8") as fh:
        reader = csv.DictReader(fh)
        fields = [f.strip() for f in (reader.fieldnames or [])]
        missing = [c for c in ("file", "camera", "time", "height_m", "height_std_m", "status")
                   if c not in fields]
        if missing:
            raise ValueError(f"{path}: missing column(s) {', '.join(missing)} "
                             f"(expected {','.join(FLYBYS_COLUMNS)})")
        rows = []
        for line, raw in enumerate(reader, start=2):
            rec = {k.strip(): (v or "").strip() for k, v in raw.items() if k is not None}
            vals = {}
            for c in FLYBYS_COLUMNS:
                s = rec.get(c, "")
                if c in _FLOATS:
                    try:
                        vals[c] = float(s) if s else math.nan
                    except ValueError:
                        raise ValueError(f"{path}, line {line}: {c} must be a number, "
                                         f"got {s!r}") from None
                elif c == "lights_used":
                    vals[c] = int(float(s)) if s else 0
                else:
                    vals[c] = s
            if not math.isfinite(vals["time"]):
                raise ValueError(f"{path}, line {line}: time is empty")
            vals["status"] = vals["status"] or "ok"
            vals["method"] = vals["method"] or "auto"
            rows.append(FlybyRow(**vals))
    return rows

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
from dataclasses import dataclass, field
from pathlib import Path

from flyby.io.atomic import atomic_write_text
from flyby.io.input_limits import brief, csv_rows, read_text_file
from flyby.static.flyby_passes import PhotoHeight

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
    #: Line of the row in the file it was read from (0: not read from a file).
    line: int = field(default=0, compare=False)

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


# Bounds of a row at read: what no photograph of a flyby gives (a height known to a
# micrometre, inf lights); the plausibility against the site is flyby.io.flyby_checks'.
_RANGES = {"time": (-1e12, 1e12), "height_m": (-1e5, 1e5), "height_std_m": (1e-6, 1e4),
           "x_m": (-1e6, 1e6), "y_m": (-1e6, 1e6), "reprojection_px": (0.0, 1e6)}
MAX_LIGHTS = 10000


def _number(s: str, c: str, where: str) -> float:
    if not s:
        return math.nan
    try:
        if "_" in s:
            raise ValueError
        v = float(s)
    except ValueError:
        raise ValueError(f"{where}: {c} must be a number, got {brief(s)}") from None
    lo, hi = _RANGES[c]
    if not lo <= v <= hi:
        raise ValueError(f"{where}, column {c!r}: {s} is outside {lo:g} to {hi:g}"
                         + (" (a height is not known to better than a micrometre)"
                            if c == "height_std_m" and v < lo else ""))
    return v


def _count(s: str, c: str, where: str) -> int:
    if not s:
        return 0
    try:
        v = float(s) if "_" not in s else math.nan
    except ValueError:
        v = math.nan
    if not (math.isfinite(v) and v == int(v) and 0 <= v <= MAX_LIGHTS):
        raise ValueError(f"{where}, column {c!r}: must be a whole number of lights from 0 to "
                         f"{MAX_LIGHTS}, got {brief(s)}")
    return int(v)


def read_flybys_csv(path: str | os.PathLike) -> list[FlybyRow]:
    """Read ``flybys.csv``; every defect names the file, the line and the column.

    UTF-8 with or without a byte-order mark; the limits of :mod:`flyby.io.input_limits` on
    size, cells, columns and rows; numbers within what a photograph can give (``time``
    finite, ``height_std_m`` from 1e-6 to 1e4 m, ``lights_used`` a whole number from 0
    to 10000, ...); a row of status ``ok`` has a height and its standard deviation.

    Examples
    --------
    >>> import math, pathlib, tempfile
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "flybys.csv"
    >>> _ = write_flybys_csv(path, [FlybyRow("p1.jpg", "east", 10.0, 30.2, 0.3),
    ...                             FlybyRow("p2.jpg", "west", 10.2, status="no aircraft")])
    >>> ok, lost = read_flybys_csv(path)
    >>> ok.camera, ok.height_m, ok.height_std_m, ok.line
    ('east', 30.2, 0.3, 2)
    >>> lost.status, math.isnan(lost.height_m)
    ('no aircraft', True)
    >>> _ = path.write_text("file,camera,time,height_m,height_std_m,status\\n"
    ...                     "p3.jpg,east,x,1,1,ok\\n")
    >>> read_flybys_csv(path)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: ...flybys.csv...line 2...time...
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such flybys file (run `flyby process` first)")
    text = read_text_file(path, "flybys file")
    rows_in = [(ln, r) for ln, r in csv_rows(text, path) if any(r)]
    fields = rows_in[0][1] if rows_in else []
    missing = [c for c in ("file", "camera", "time", "height_m", "height_std_m", "status")
               if c not in fields]
    if missing:
        raise ValueError(f"{path}: missing column(s) {', '.join(missing)} "
                         f"(expected {','.join(FLYBYS_COLUMNS)})")
    col = {c: fields.index(c) for c in FLYBYS_COLUMNS if c in fields}
    rows = []
    for line, r in rows_in[1:]:
        where = f"{path}, line {line}"
        if len(r) > len(fields):
            raise ValueError(f"{where}: {len(r)} cells, the header has {len(fields)}")
        vals: dict = {}
        for c in FLYBYS_COLUMNS:
            s = r[col[c]] if c in col and col[c] < len(r) else ""
            if c in _FLOATS:
                vals[c] = _number(s, c, where)
            elif c == "lights_used":
                vals[c] = _count(s, c, where)
            else:
                vals[c] = s
        if not math.isfinite(vals["time"]):
            raise ValueError(f"{where}: time is empty")
        vals["status"] = vals["status"] or "ok"
        vals["method"] = vals["method"] or "auto"
        if vals["status"] == "ok" and not (math.isfinite(vals["height_m"])
                                           and math.isfinite(vals["height_std_m"])):
            raise ValueError(f"{where}: status ok without a height_m and its height_std_m")
        rows.append(FlybyRow(**vals, line=line))
    return rows

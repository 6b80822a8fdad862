"""Parsing of flight-data files into columns: text (CSV, headerless ASCII) and MATLAB
(v5; v7.3 and Parquet in :mod:`flyby.io.columnar_formats`).

The layer under :func:`flyby.io.flightdata.read_flight_data`: :func:`read_text` and
:func:`read_mat` give the file's columns as ``(name or None, values)`` pairs, and
:func:`assemble` applies a :class:`~flyby.io.channelmap.ChannelMap` to them (assignment of
columns to channels, numeric parsing, unit conversion). Validation of the values is
:func:`flyby.io.flightdata.validate_flight_data`'s.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from flyby.io.channelmap import CANONICAL_CHANNELS, ChannelMap
from flyby.io.input_limits import (
    MAX_CELL_CHARS,
    MAX_COLUMNS,
    MAX_MAT_ELEMENTS,
    MAX_ROWS,
    check_size,
    csv_rows,
)
from flyby.io.tomlfile import did_you_mean
from flyby.io.units import check_quantity, quantity_of, si_unit, to_si

__all__ = ["assemble", "columns_from_arrays", "is_mat73", "read_mat", "read_text"]


def _is_number(s: str) -> bool:
    try:
        float(s)
    except ValueError:
        return False
    return True


def read_text(path: Path) -> tuple[list[str] | None, list[tuple[str, ...]], list[int]]:
    """Column names (None if headerless), columns of cell strings, and data line numbers."""
    check_size(path, "flight-data file")
    raw = path.read_bytes()
    if not raw.strip():
        raise ValueError(f"file {path}: is empty")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError:
        text = raw.decode("latin-1")   # recorders' exports: a degree sign in a header
    content = [(i + 1, s) for i, s in enumerate(text.splitlines())
               if s.strip() and not s.lstrip().startswith("#")]
    if not content:
        raise ValueError(f"file {path}: holds only blank or comment lines, no data")
    first = content[0][1]
    delim = "," if "," in first else ";" if ";" in first else None

    if len(content) > MAX_ROWS + 1:
        raise ValueError(f"file {path}: {len(content) - 1} rows, more than the {MAX_ROWS} "
                         "accepted")
    numbers = [i for i, _ in content]
    if delim is None:
        rows = [s.split() for _, s in content]
        for (ln, _), r in zip(content, rows, strict=True):
            if len(r) > MAX_COLUMNS or max(map(len, r)) > MAX_CELL_CHARS:
                raise ValueError(f"file {path}: line {ln}: {len(r)} fields, the longest of "
                                 f"{max(map(len, r))} characters (at most {MAX_COLUMNS} "
                                 f"fields of {MAX_CELL_CHARS} characters are read)")
    else:
        # one CSV row per line (a quoted line break is not a recorder's); line numbers kept
        got = list(csv_rows("\n".join(s for _, s in content), f"file {path}", delim,
                            lines=numbers))
        if len(got) != len(content):
            raise ValueError(f"file {path}: line {numbers[got[-1][0] - 1] if got else 1}: a "
                             "quoted cell spans lines; not a table of numbers")
        rows = [r for _, r in got]
    names: list[str] | None = None
    if not all(_is_number(c) for c in rows[0]):
        names, rows, numbers = rows[0], rows[1:], numbers[1:]
        trailing = bool(names) and names[-1] == "" and len(names) > 1
        if trailing:
            names = names[:-1]
        for j, nm in enumerate(names):
            if not nm:
                raise ValueError(f"file {path}: line {content[0][0]}: column {j + 1} of the "
                                 f"header has no name")
            if nm in names[:j]:
                raise ValueError(f"file {path}: line {content[0][0]}: duplicate column name "
                                 f"{nm!r} (columns {names.index(nm) + 1} and {j + 1})")
        if trailing:
            rows = [r[:-1] if len(r) == len(names) + 1 and r[-1] == "" else r for r in rows]
    if not rows:
        raise ValueError(f"file {path}: has a header row but no data rows")
    ncol = len(names) if names is not None else len(rows[0])
    for r, ln in zip(rows, numbers, strict=True):
        if len(r) != ncol:
            raise ValueError(f"file {path}: line {ln}: has {len(r)} fields, expected {ncol} "
                             f"(like the {'header' if names is not None else 'first row'})")
    return names, list(zip(*rows, strict=True)), numbers


def _numbers(cells: Any, path: Path, label: str, lines: list[int] | None,
             strict: bool, empty_ok: bool = False) -> np.ndarray:
    """Cells as float64; a bad cell raises (strict) or the column stays text. Empty cells
    are NaN if not `strict` or if `empty_ok`."""
    if isinstance(cells, np.ndarray) and cells.dtype.kind in "fiub":
        return cells.astype(np.float64)
    # Python reads "1_230" as 1230: a cell with a digit separator is not a number of ours
    sep = [i for i, c in enumerate(cells) if isinstance(c, str) and "_" in c]
    if not sep:
        try:
            return np.asarray(cells, dtype=np.float64)
        except (ValueError, TypeError):
            pass
    elif strict:
        i = sep[0]
        where = f"line {lines[i]}" if lines is not None else f"sample {i + 1}"
        raise ValueError(f"file {path}: {where}, {label}: cannot read {cells[i]!r} as a number "
                         "(digit separators are not read)")
    else:
        return np.asarray(cells, dtype=str)
    vals = []
    for i, c in enumerate(cells):
        if (empty_ok or not strict) and c == "":
            vals.append(math.nan)
            continue
        try:
            vals.append(float(c))
        except (ValueError, TypeError):
            if not strict:
                return np.asarray(cells, dtype=str)
            where = f"line {lines[i]}" if lines is not None else f"sample {i + 1}"
            what = "empty cell" if c == "" else f"cannot read {c!r} as a number"
            raise ValueError(f"file {path}: {where}, {label}: {what}") from None
    return np.asarray(vals, dtype=np.float64)


def is_mat73(path: Path) -> bool:
    """Whether `path` is a MATLAB v7.3 file (HDF5 behind a 512-byte MATLAB header)."""
    with open(path, "rb") as fh:
        return b"MATLAB 7.3" in fh.read(128)


def read_mat(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns (name or None, values) of a .mat file and how many are addressed by number."""
    import scipy.io

    if is_mat73(path):
        raise ValueError(f"file {path}: is a MATLAB v7.3 (HDF5) file: read it with "
                         "flyby.io.columnar_formats.read_mat73")
    check_size(path, "MATLAB file")
    try:      # the variables' sizes from their headers, before the data are read
        n = sum(math.prod(shape) for _, shape, _ in scipy.io.whosmat(path))
        if n > MAX_MAT_ELEMENTS:
            raise ValueError(f"its variables hold {n} numbers, more than the "
                             f"{MAX_MAT_ELEMENTS} accepted")
        mat = scipy.io.loadmat(path)
    except Exception as exc:  # scipy raises several types for a corrupt file
        raise ValueError(f"file {path}: cannot be read as a MATLAB file ({exc})") from None
    arrays = {k: v for k, v in mat.items() if not k.startswith("__")
              and isinstance(v, np.ndarray) and v.dtype.kind in "fiub" and v.size > 1}
    return columns_from_arrays(path, arrays, cmap)


def columns_from_arrays(path: Path, arrays: dict[str, np.ndarray], cmap: ChannelMap
                        ) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns of a file that holds named numeric arrays (a MATLAB file, v5 or v7.3): one
    2-D matrix addressed by column number, or named vectors of one length."""
    matrices = {k: v for k, v in arrays.items() if v.ndim == 2 and min(v.shape) > 1}
    vectors = {k: v.ravel() for k, v in arrays.items() if k not in matrices
               and sum(d > 1 for d in v.shape) == 1}
    by_number = [k for k, s in cmap.entries.items() if isinstance(s.column, int)]
    if by_number:
        if len(matrices) != 1:
            raise ValueError(f"file {path}: the channel map gives column numbers ("
                             f"{', '.join(by_number)}), which need exactly one 2-D matrix in "
                             f"the MAT file; it holds {len(matrices)}: {', '.join(matrices)}")
        (mname, m), = matrices.items()
        columns: list[tuple[str | None, Any]] = [(None, m[:, j]) for j in range(m.shape[1])]
        n = m.shape[0]
    elif vectors:
        t_name = cmap["t"].column if "t" in cmap else "t"
        lengths = [v.size for v in vectors.values()]
        n = vectors[t_name].size if t_name in vectors else max(set(lengths), key=lengths.count)
        columns = []
    elif matrices:
        desc = ", ".join(f"{k!r} ({v.shape[0]} x {v.shape[1]})" for k, v in matrices.items())
        raise ValueError(f"file {path}: holds the matrix {desc} and no named vectors; map its "
                         f"columns by number in [channels], e.g. t = {{ column = 1 }}")
    else:
        raise ValueError(f"file {path}: holds no numeric arrays")
    n_indexed = len(columns)
    for k, v in vectors.items():
        if v.size == n:
            columns.append((k, v))
        elif k in cmap or k in CANONICAL_CHANNELS or any(
                s.column == k for s in cmap.entries.values()):
            raise ValueError(f"file {path}: variable {k!r} has {v.size} samples, the others "
                             f"{n}")
    return columns, n_indexed


def assemble(path: Path, columns: list[tuple[str | None, Any]], n_indexed: int,
             lines: list[int] | None, cmap: ChannelMap,
             allow_nan: Iterable[str] = ()) -> dict[str, Any]:
    """Channels (converted to SI), units, extras, line numbers and sources of `columns`,
    the keyword arguments of :class:`~flyby.io.flightdata.FlightData`."""
    names = [nm for nm, _ in columns]
    named = [nm for nm in names if nm is not None]
    assign: dict[str, int] = {}
    for ch, spec in cmap.entries.items():
        col = spec.column
        if spec.rate_hz is not None:
            continue                     # the time is made from the row number below
        if isinstance(col, int):
            if col > n_indexed:
                raise ValueError(f"file {path}: {cmap.source}: {ch} = column {col}, but the "
                                 f"file has {n_indexed} numbered columns")
            assign[ch] = col - 1
        elif col in named:
            assign[ch] = names.index(col)
        elif not named:
            raise ValueError(f"file {path}: has no header row; map channel {ch!r} by column "
                             f"number (column = 1 is the first)")
        else:
            raise ValueError(f"file {path}: {cmap.source}: {ch} reads column {col!r}, which "
                             f"the file does not have{did_you_mean(col, named)} (columns: "
                             f"{', '.join(named)})")
    used = set(assign.values())
    for j, nm in enumerate(names):
        if nm in CANONICAL_CHANNELS and nm not in assign and j not in used:
            assign[nm] = j
            used.add(j)
    for j, nm in enumerate(names):
        if j not in used and nm in assign:
            raise ValueError(f"file {path}: column {nm!r} and {cmap.source}'s {nm} = column "
                             f"{cmap[nm].column!r} would both be channel {nm!r}; rename one")

    def lab(j: int) -> str:
        return f"column {names[j]!r}" if names[j] is not None else f"column {j + 1}"

    channels, units, source = {}, {}, {}
    for ch, j in assign.items():
        x = _numbers(columns[j][1], path, lab(j), lines, strict=True, empty_ok=ch in allow_nan)
        unit = cmap[ch].unit if ch in cmap else None
        if ch in cmap and (cmap[ch].scale != 1.0 or cmap[ch].offset != 0.0):
            x = cmap[ch].scale * x + cmap[ch].offset       # recorder convention, in `unit`
        if ch in CANONICAL_CHANNELS:
            q, si, _ = CANONICAL_CHANNELS[ch]
            unit = unit or si
            x, units[ch] = to_si(x, check_quantity(unit, q, ch, f"file {path}")), si
        elif unit is not None:
            x, units[ch] = to_si(x, unit), si_unit(quantity_of(unit))
        else:
            units[ch] = ""
        x.setflags(write=False)
        channels[ch] = x
        source[ch] = lab(j) + (f" [{unit}]" if unit else "")
    clock = cmap.entries.get("t")
    if clock is not None and clock.rate_hz is not None:
        n_rows = len(columns[0][1]) if columns else 0
        t = np.arange(n_rows, dtype=float) / clock.rate_hz
        t.setflags(write=False)
        channels["t"], units["t"] = t, "s"
        source["t"] = f"row number / {clock.rate_hz:g} Hz"
    extra = {}
    for j, (nm, cells) in enumerate(columns):
        if j not in used:
            x = _numbers(cells, path, lab(j), lines, strict=False)
            x.setflags(write=False)
            extra[nm if nm is not None else f"column_{j + 1}"] = x
    ln = None if lines is None else np.asarray(lines, dtype=np.int64)
    return {"path": path, "channels": channels, "units": units, "extra": extra, "lines": ln,
            "source": source}

"""Bounds on what a reader accepts, and bounded messages about what it refused.

Every input file of the suite (flight data, ``campaign.toml``, ``site.toml``, ``photos.csv``,
``flybys.csv``, picks, result JSON) is read through these limits, so that a hostile or broken
file costs bounded memory and time and gives one short message naming the file:

* :data:`MAX_TEXT_BYTES` -- a text file (CSV, TOML) larger than this is refused before it is
  read; :data:`MAX_CELL_CHARS`, :data:`MAX_COLUMNS`, :data:`MAX_ROWS` -- one cell, the columns
  and the rows of a table; :data:`MAX_ARRAY_LEN` -- one array of a TOML or JSON file;
  :data:`MAX_MAT_ELEMENTS` -- the numbers of a MATLAB file (from its headers);
* :data:`MAX_MESSAGE_CHARS` -- an error message is cut to this length (:func:`clip`), and a
  value shown in a message is :func:`brief` (a 1e6-element array is shown as its first few
  elements and its length, never as 5 MB of text); these three are :mod:`flyby.messages`'
  (no files there: the result types use them too), imported here for the readers;
* :func:`decode_text` -- UTF-8 with or without a byte-order mark, the same for every text
  reader; a byte that is not UTF-8 (latin-1 ``0xe9``) names the file and its line;
* :func:`csv_rows` -- :mod:`csv` rows with the limits, errors naming the file and the line.
"""

from __future__ import annotations

import csv
import io
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from flyby.messages import MAX_MESSAGE_CHARS, brief, clip

__all__ = ["MAX_ARRAY_LEN", "MAX_CELL_CHARS", "MAX_COLUMNS", "MAX_MAT_ELEMENTS",
           "MAX_MESSAGE_CHARS", "MAX_ROWS", "MAX_TEXT_BYTES", "brief", "check_arrays",
           "check_size", "clip", "csv_rows", "decode_text", "read_text_file"]

MAX_TEXT_BYTES = 512 * 2**20
"""A text input file (CSV, ASCII, TOML) larger than this is refused unread [bytes]."""
MAX_CELL_CHARS = 4096
"""Characters of one CSV cell (a number, a channel or file name, a status)."""
MAX_COLUMNS = 4096
"""Columns of one table (a flight recorder with thousands of parameters still fits)."""
MAX_ROWS = 20_000_000
"""Data rows of one table (55 h at 100 Hz)."""
MAX_MAT_ELEMENTS = 100_000_000
"""Numbers of all the variables of one MATLAB file (800 MB as float64), from their headers."""
MAX_ARRAY_LEN = 1_000_000
"""Elements of one array of a TOML or JSON input (the largest of ours: time histories)."""
def check_size(path: Path, what: str, limit: int | None = None) -> int:
    """The size of `path` [bytes]; ValueError naming the file if it is over `limit`
    (default :data:`MAX_TEXT_BYTES`)."""
    limit = MAX_TEXT_BYTES if limit is None else limit
    size = os.stat(path).st_size
    if size > limit:
        raise ValueError(f"{path}: {what} of {size / 2**20:.0f} MiB is larger than the "
                         f"{limit / 2**20:.0f} MiB accepted")
    return size


def decode_text(raw: bytes, path: str | os.PathLike, what: str = "file") -> str:
    """`raw` as UTF-8 text (a byte-order mark dropped); ValueError naming the file, the line
    and the byte when it is not UTF-8."""
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        col = exc.start - (raw.rfind(b"\n", 0, exc.start) + 1) + 1
        raise ValueError(f"{path}: line {line}: not UTF-8 text (byte 0x{raw[exc.start]:02x} at "
                         f"column {col}: {exc.reason}); save the {what} as UTF-8") from None


def read_text_file(path: str | os.PathLike, what: str = "file") -> str:
    """The UTF-8 text of `path`, size-checked (:func:`check_size`) and decoded
    (:func:`decode_text`)."""
    p = Path(path)
    check_size(p, what)
    return decode_text(p.read_bytes(), p, what)


def csv_rows(text: str, path: str | os.PathLike, delimiter: str = ",",
             lines: list[int] | None = None) -> Iterator[tuple[int, list[str]]]:
    """``(line number, cells)`` of each CSV row of `text`, cells stripped, within the limits.

    `lines`, if given, are the file's line numbers of the lines of `text` (for a text of
    the file's non-blank lines): messages name those. The line number yielded is always
    the (1-based) line of `text` where the row starts.

    Raises
    ------
    ValueError
        Naming the file and the line: a cell over :data:`MAX_CELL_CHARS`, a row of more than
        :data:`MAX_COLUMNS` cells, more than :data:`MAX_ROWS` rows, or CSV the :mod:`csv`
        module cannot split (a quote left open, a NUL byte).
    """
    reader = csv.reader(io.StringIO(text, newline=""), delimiter=delimiter)
    # no line longer than a cell may be (the usual case): no cell to measure
    cells = len(text) > MAX_CELL_CHARS and max(map(len, text.splitlines())) > MAX_CELL_CHARS
    n = 0
    while True:
        start = reader.line_num + 1
        ln = lines[start - 1] if lines is not None and start <= len(lines) else start
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as exc:
            why = str(exc)
            if "field larger than field limit" in why:
                why = f"a cell of more than {csv.field_size_limit()} characters"
            raise ValueError(f"{path}: line {ln}: cannot be read as CSV ({why})") from None
        n += 1
        if n > MAX_ROWS + 1:
            raise ValueError(f"{path}: more than {MAX_ROWS} rows, the most accepted")
        if len(row) > MAX_COLUMNS:
            raise ValueError(f"{path}: line {ln}: {len(row)} cells, more than the "
                             f"{MAX_COLUMNS} columns accepted")
        if cells and row and max(map(len, row)) > MAX_CELL_CHARS:
            j, c = next((j, c) for j, c in enumerate(row) if len(c) > MAX_CELL_CHARS)
            raise ValueError(f"{path}: line {ln}, column {j + 1}: a cell of {len(c)} "
                                 f"characters, more than the {MAX_CELL_CHARS} accepted")
        yield start, [c.strip() for c in row]


def check_arrays(doc: Any, path: str | os.PathLike, limit: int | None = None) -> Any:
    """`doc` (parsed JSON or TOML) if none of its arrays or tables is longer than `limit`
    (default :data:`MAX_ARRAY_LEN`); else ValueError naming the file and the key.

    Iterative (no recursion), so it also works on documents nested as deeply as the parser
    allowed.
    """
    limit = MAX_ARRAY_LEN if limit is None else limit
    stack: list[tuple[Any, str]] = [(doc, "")]
    while stack:
        node, where = stack.pop()
        if isinstance(node, dict):
            items = node.items()
        elif isinstance(node, list):
            items = ((f"[{i}]", v) for i, v in enumerate(node))
        else:
            continue
        if len(node) > limit:
            kind = "an array" if isinstance(node, list) else "a table"
            raise ValueError(f"{path}: {where or 'the document'} is {kind} of {len(node)} "
                             f"elements, more than the {limit} accepted")
        for k, v in items:
            if isinstance(v, (dict, list)):
                key = k if isinstance(node, list) else (f".{k}" if where else str(k))
                stack.append((v, f"{where}{key}"))
    return doc

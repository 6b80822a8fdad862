"""Atomic writing of result files: write to a temporary file beside the target, then rename.

A result a user made (picks, estimates) is therefore either the old file or the new one,
never half of each, even if the process is killed mid-write.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from flyby.io.input_limits import check_arrays

__all__ = ["MAX_JSON_BYTES", "atomic_write_bytes", "atomic_write_text", "read_json", "to_jsonable",
           "write_json"]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write `data` to `path` atomically (temporary file in the same folder, then rename).

    The file gets the usual permissions of a new file (0666 less the umask), not the
    private 0600 of a temporary file.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write `text` (UTF-8) to `path` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays, paths and tuples to plain JSON types; NaN/inf to None."""
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, os.PathLike):
        return os.fspath(obj)
    return obj


def write_json(path: str | os.PathLike, obj: Any) -> Path:
    """Write `obj` as indented JSON, atomically. Non-finite numbers become ``null``."""
    text = json.dumps(to_jsonable(obj), indent=2, allow_nan=False) + "\n"
    return atomic_write_text(path, text)


MAX_JSON_BYTES = 512 * 2**20
"""Result and picks files larger than this are refused before they are parsed [bytes]."""


def read_json(path: str | os.PathLike, what: str = "JSON file") -> Any:
    """Parse a JSON file; every way it can be unreadable is a ValueError naming the file
    (not UTF-8 with the byte's line, malformed with line and column, nested too deeply,
    too large, an array longer than :data:`flyby.io.input_limits.MAX_ARRAY_LEN`) or an
    OSError of the file system (missing, a folder, unreadable)."""
    p = Path(path)
    size = p.stat().st_size
    if size > MAX_JSON_BYTES:
        raise ValueError(f"{p}: {what} of {size / 2**20:.0f} MiB is larger than the "
                         f"{MAX_JSON_BYTES / 2**20:.0f} MiB accepted")
    raw = p.read_bytes()
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ValueError(f"{p}: line {line}: not UTF-8 text ({exc.reason} at byte "
                         f"{exc.start})") from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{p}: malformed JSON at line {exc.lineno}, column {exc.colno}: "
                         f"{exc.msg}") from None
    except RecursionError:
        raise ValueError(f"{p}: {what} nested too deeply to be a result of ours") from None
    return check_arrays(doc, p)

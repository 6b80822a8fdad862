"""Reading and writing the suite's TOML files (``site.toml``, ``campaign.toml``).

Reading is :mod:`tomllib`'s, with messages that name the file and the line; the typed getters
(:func:`get_float`, :func:`get_vec3`, ...) turn a wrong value into one sentence that says where
it is, what was expected and what was found::

    site.toml: [[camera]] 2 ('east'): focal_px must be a positive number or [fx, fy], got -5

Writing is a small emitter, :func:`dumps_toml`, for the subset the suite writes: tables,
arrays of tables, inline tables, strings, integers, floats, booleans and (nested) lists.

:class:`MissingFileError` is the error of every reader for a file that is not there; it is
both a :class:`FileNotFoundError` and a :class:`ValueError`.
"""

from __future__ import annotations

import difflib
import math
import os
import re
import tomllib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flyby.io.input_limits import check_arrays, read_text_file

__all__ = [
    "MISSING",
    "MissingFileError",
    "NumberRange",
    "POSITIVE",
    "check_file",
    "check_keys",
    "did_you_mean",
    "dumps_toml",
    "get_bool",
    "get_float",
    "get_int",
    "get_list",
    "get_str",
    "get_table",
    "get_tables",
    "get_vec",
    "get_vec3",
    "load_toml",
    "require_keys",
]


class MissingFileError(FileNotFoundError, ValueError):
    """A file the input names is not there (a FileNotFoundError and a ValueError)."""


class _Missing:
    def __repr__(self) -> str:
        return "MISSING"


MISSING: Any = _Missing()
"""Sentinel default of the getters: the key is required."""


def check_file(path: str | os.PathLike, what: str = "file") -> Path:
    """Return `path` as a Path if it is an existing regular file, else raise.

    Raises
    ------
    MissingFileError
        If nothing is there; IsADirectoryError if it is a folder.
    """
    p = Path(path)
    if not p.exists():
        raise MissingFileError(f"{what} {p} does not exist")
    if p.is_dir():
        raise IsADirectoryError(f"{what} {p} is a folder, not a file")
    return p


def load_toml(path: str | os.PathLike) -> dict[str, Any]:
    """Read a TOML file.

    Raises
    ------
    MissingFileError
        If the file does not exist.
    ValueError
        If it is not UTF-8 or not valid TOML (duplicate keys included); the message names
        the file, the line and column, and shows the line.
    """
    p = check_file(path, "TOML file")
    text = read_text_file(p, "TOML file")
    try:
        return check_arrays(tomllib.loads(text), p)
    except RecursionError:
        raise ValueError(f"{p}: tables or arrays nested too deeply to be a file of ours") from None
    except tomllib.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"\(at line (\d+), column (\d+)\)", msg)
        if m is None:
            raise ValueError(f"{p}: malformed TOML: {msg}") from None
        line, col = int(m.group(1)), int(m.group(2))
        reason = msg[: m.start()].strip()
        lines = text.splitlines()
        shown = lines[line - 1] if 0 < line <= len(lines) else ""
        shown = re.sub(r"[\x00-\x08\x0b-\x1f\x7f]", "\N{REPLACEMENT CHARACTER}",
                       shown if len(shown) <= 200 else shown[:200] + "...")
        raise ValueError(f"{p}: malformed TOML at line {line}, column {col}: {reason}\n"
                         f"    {shown}") from None


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest of `choices`, or ``""``."""
    close = difflib.get_close_matches(word, list(choices), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def _head(where: str, path: str | os.PathLike | None) -> str:
    parts = [str(path)] if path is not None else []
    if where:
        parts.append(where)
    return ": ".join(parts)


def check_keys(table: Mapping[str, Any], allowed: Iterable[str], where: str,
               path: str | os.PathLike | None = None) -> None:
    """Raise ValueError if `table` has a key not in `allowed`.

    Examples
    --------
    >>> check_keys({"focal": 1.0}, ["focal_px", "name"], "[[camera]] 1", "site.toml")
    Traceback (most recent call last):
    ...
    ValueError: site.toml: [[camera]] 1: unknown key 'focal'; did you mean 'focal_px'? \
(allowed: focal_px, name)
    """
    allowed = list(allowed)
    for key in table:
        if key not in allowed:
            raise ValueError(f"{_head(where, path)}: unknown key {key!r}"
                             f"{did_you_mean(key, allowed)} (allowed: {', '.join(allowed)})")


def require_keys(table: Mapping[str, Any], required: Iterable[str], where: str,
                 path: str | os.PathLike | None = None) -> None:
    """Raise ValueError naming the first key of `required` missing from `table`."""
    for key in required:
        if key not in table:
            raise ValueError(f"{_head(where, path)}: {key} is required")


def _fail(table_where: str, path: Any, key: str, expected: str, value: Any) -> ValueError:
    return ValueError(f"{_head(table_where, path)}: {key} must be {expected}, got {value!r}")


def _fetch(table: Mapping[str, Any], key: str, where: str, path: Any, default: Any) -> Any:
    if key in table:
        return table[key]
    if default is MISSING:
        raise ValueError(f"{_head(where, path)}: {key} is required")
    return default


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


@dataclass(frozen=True)
class NumberRange:
    """The numbers a key accepts, and how the message names them.

    Attributes
    ----------
    lo, hi : float, optional
        Inclusive bounds.
    positive : bool
        Require > 0.
    expected : str, optional
        Replaces the generated description in the message.
    """

    lo: float | None = None
    hi: float | None = None
    positive: bool = False
    expected: str | None = None

    def description(self) -> str:
        """What the message says the value must be."""
        lo, hi = self.lo, self.hi
        return self.expected or ("a positive number" if self.positive else "a number") + (
            f" in [{lo:g}, {hi:g}]" if lo is not None and hi is not None else
            f" >= {lo:g}" if lo is not None else f" <= {hi:g}" if hi is not None else "")

    def __contains__(self, v: float) -> bool:
        return not ((self.positive and v <= 0) or (self.lo is not None and v < self.lo)
                    or (self.hi is not None and v > self.hi))


POSITIVE = NumberRange(positive=True)
"""Any number > 0."""


def get_float(table: Mapping[str, Any], key: str, where: str, path: Any = None,
              default: Any = MISSING, *, within: NumberRange = NumberRange()) -> Any:
    """A finite number (int or float) from `table`, as float.

    Parameters
    ----------
    table, key : the TOML table and the key to read.
    where : str
        Where the table is, for the message (``"[aircraft]"``, ``"[[camera]] 2 ('east')"``).
    path : path-like, optional
        The file, for the message.
    default : optional
        Value returned (as is) when the key is absent; without it the key is required.
    within : NumberRange
        The numbers accepted (bounds, > 0) and their description in the message.

    Examples
    --------
    >>> get_float({"qnh_hpa": 1013}, "qnh_hpa", "[atmosphere]", within=NumberRange(850, 1100))
    1013.0
    >>> get_float({"qnh_hpa": 29.92}, "qnh_hpa", "[atmosphere]", "site.toml",
    ...           within=NumberRange(850, 1100))
    Traceback (most recent call last):
    ValueError: site.toml: [atmosphere]: qnh_hpa must be a number in [850, 1100], got 29.92
    """
    v = _fetch(table, key, where, path, default)
    if key not in table:
        return v
    if not _is_number(v) or not math.isfinite(v) or v not in within:
        raise _fail(where, path, key, within.description(), v)
    return float(v)


def get_int(table: Mapping[str, Any], key: str, where: str, path: Any = None,
            default: Any = MISSING, *, lo: int | None = None) -> Any:
    """An integer from `table` (bools rejected), optionally >= `lo`."""
    v = _fetch(table, key, where, path, default)
    if key not in table:
        return v
    if not isinstance(v, int) or isinstance(v, bool) or (lo is not None and v < lo):
        raise _fail(where, path, key, "an integer" + (f" >= {lo}" if lo is not None else ""), v)
    return v


def get_str(table: Mapping[str, Any], key: str, where: str, path: Any = None,
            default: Any = MISSING, *, choices: Iterable[str] | None = None,
            nonempty: bool = True) -> Any:
    """A string from `table`; with `choices`, one of them (the message lists them)."""
    v = _fetch(table, key, where, path, default)
    if key not in table:
        return v
    if not isinstance(v, str) or (nonempty and not v.strip()):
        raise _fail(where, path, key, "a non-empty string" if nonempty else "a string", v)
    if choices is not None:
        choices = list(choices)
        if v not in choices:
            raise ValueError(f"{_head(where, path)}: {key} = {v!r} is not one of "
                             f"{', '.join(choices)}{did_you_mean(v, choices)}")
    return v


def get_bool(table: Mapping[str, Any], key: str, where: str, path: Any = None,
             default: Any = MISSING) -> Any:
    """A boolean (``true``/``false``) from `table`."""
    v = _fetch(table, key, where, path, default)
    if key in table and not isinstance(v, bool):
        raise _fail(where, path, key, "true or false", v)
    return v


def get_list(table: Mapping[str, Any], key: str, where: str, path: Any = None,
             default: Any = MISSING, *, of: type | tuple[type, ...] | None = None,
             length: int | None = None, nonempty: bool = False) -> Any:
    """A list from `table`, optionally of items of type `of` and of a given length."""
    v = _fetch(table, key, where, path, default)
    if key not in table:
        return v
    what = "a list" + (f" of {length}" if length is not None else "")
    if of is not None:
        names = of.__name__ if isinstance(of, type) else " or ".join(t.__name__ for t in of)
        what += f" of {names} items"
    if not isinstance(v, list) or (length is not None and len(v) != length) or (
            nonempty and not v):
        raise _fail(where, path, key, what + (" (not empty)" if nonempty else ""), v)
    if of is not None:
        kinds = of if isinstance(of, tuple) else (of,)
        if not all(isinstance(x, kinds) and (bool in kinds or not isinstance(x, bool))
                   for x in v):
            raise _fail(where, path, key, what, v)
    return v


def get_vec(table: Mapping[str, Any], key: str, where: str, path: Any = None,
            default: Any = MISSING, *, length: int | tuple[int, ...] = 3,
            expected: str | None = None) -> Any:
    """A list of finite numbers of the given length(s), as a float64 array."""
    v = _fetch(table, key, where, path, default)
    if key not in table:
        return v
    lengths = (length,) if isinstance(length, int) else tuple(length)
    desc = expected or (" or ".join(str(n) for n in lengths) + " numbers")
    if (not isinstance(v, list) or len(v) not in lengths
            or not all(_is_number(x) and math.isfinite(x) for x in v)):
        raise _fail(where, path, key, desc, v)
    return np.asarray(v, dtype=np.float64)


def get_vec3(table: Mapping[str, Any], key: str, where: str, path: Any = None,
             default: Any = MISSING) -> NDArray[np.float64] | Any:
    """A vector ``[x, y, z]`` of finite numbers as a float64 array of shape (3,)."""
    return get_vec(table, key, where, path, default, length=3, expected="[x, y, z] (3 numbers)")


def get_table(table: Mapping[str, Any], key: str, where: str, path: Any = None,
              default: Any = MISSING) -> Any:
    """A sub-table (``[name]`` or inline ``{...}``) of `table`."""
    v = _fetch(table, key, where, path, default)
    if key in table and not isinstance(v, dict):
        raise _fail(where, path, key, "a table", v)
    return v


def get_tables(table: Mapping[str, Any], key: str, path: Any = None) -> list[dict[str, Any]]:
    """An array of tables (``[[key]]``); absent means empty."""
    v = table.get(key, [])
    if not isinstance(v, list) or not all(isinstance(x, dict) for x in v):
        raise ValueError(f"{_head('', path)}: {key} must be an array of tables written "
                         f"[[{key}]], got {v!r}")
    return v


# ------------------------------------------------------------------------------ writer

_BARE = re.compile(r"[A-Za-z0-9_-]+")   # fullmatch: "$" would let a final newline in
_ESC = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
        "\r": "\\r"}


def _key(k: Any) -> str:
    if not isinstance(k, str):
        raise ValueError(f"TOML keys must be strings, got {k!r}")
    return k if _BARE.fullmatch(k) else _string(k)


def _string(s: str) -> str:
    out = []
    for ch in s:
        if ch in _ESC:
            out.append(_ESC[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _plain(v: Any) -> Any:
    """numpy scalars and arrays, tuples and paths to plain Python values."""
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, tuple):
        return list(v)
    if isinstance(v, os.PathLike):
        return os.fspath(v)
    return v


def _value(v: Any) -> str:
    v = _plain(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _string(v)
    if isinstance(v, list):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        items = [(k, x) for k, x in v.items() if _plain(x) is not None]
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in items) + " }" \
            if items else "{}"
    if v is None:
        raise ValueError("TOML has no null; leave the key out instead of None")
    raise ValueError(f"cannot write {type(v).__name__} {v!r} to TOML")


def _is_table_array(v: Any) -> bool:
    v = _plain(v)
    return isinstance(v, list) and len(v) > 0 and all(isinstance(x, Mapping) for x in v)


def _needs_header(v: Any, depth: int) -> bool:
    """Whether a dict value is written as a ``[table]`` (not inline)."""
    return isinstance(v, Mapping) and (depth == 0 or any(
        isinstance(_plain(x), Mapping) or _is_table_array(x) for x in v.values()))


def _emit(table: Mapping[str, Any], prefix: list[str], out: list[str], depth: int) -> None:
    items = [(k, _plain(v)) for k, v in table.items() if _plain(v) is not None]
    later = []
    for k, v in items:
        if _is_table_array(v) or _needs_header(v, depth):
            later.append((k, v))
        else:
            out.append(f"{_key(k)} = {_value(v)}")
    for k, v in later:
        name = [*prefix, _key(k)]
        for sub in (v if _is_table_array(v) else [v]):
            out.append("")
            out.append(f"[[{'.'.join(name)}]]" if _is_table_array(v) else f"[{'.'.join(name)}]")
            _emit(sub, name, out, depth + 1)


def dumps_toml(doc: Mapping[str, Any]) -> str:
    """TOML text of `doc`.

    Top-level dicts become ``[tables]``, lists of dicts ``[[arrays of tables]]``; a dict
    inside a table becomes an inline table ``{ k = v }`` unless it holds tables itself.
    ``None`` values are left out (TOML has no null); numpy values and tuples are accepted.

    Examples
    --------
    >>> print(dumps_toml({"campaign": {"name": "f2"}, "maneuver": [{"file": "a.csv"}]}))
    [campaign]
    name = "f2"
    <BLANKLINE>
    [[maneuver]]
    file = "a.csv"
    <BLANKLINE>
    """
    if not isinstance(doc, Mapping):
        raise ValueError(f"dumps_toml needs a mapping, got {type(doc).__name__}")
    out: list[str] = []
    _emit(doc, [], out, 0)
    while out and out[0] == "":
        out.pop(0)
    return "\n".join(out) + "\n"

"""Bounded message text: a value or a message of any size shown in a few hundred characters.

Every error message of the suite that shows a value from a file goes through :func:`brief` (a
1e6-element array is shown as its first few elements and its length, never as 5 MB of
text), and a whole message can be cut with :func:`clip` to :data:`MAX_MESSAGE_CHARS`. The
bounded readers (:mod:`flyby.io.input_limits`) and the result types (:mod:`flyby.findings`)
share them; no files here.

Examples
--------
>>> brief(list(range(10)))
'[0, 1, 2, 3, 4, 5, ...] (10 elements)'
>>> clip("x" * 12, limit=5)
'xxxxx... [7 more characters not shown]'
"""

from __future__ import annotations

import reprlib
from typing import Any

__all__ = ["MAX_MESSAGE_CHARS", "brief", "clip"]

MAX_MESSAGE_CHARS = 2000
"""An error message is cut to this many characters."""

_REPR = reprlib.Repr()
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6
_REPR.maxstring = _REPR.maxother = _REPR.maxlong = 60
_REPR.maxlevel = 3


def brief(value: Any) -> str:
    """A short ``repr`` of `value` for a message (at most ~200 characters); a sequence
    longer than 6 elements is shown with ``...`` and its length."""
    text = _REPR.repr(value)
    if isinstance(value, (list, tuple, dict, set)) and len(value) > 6:
        text += f" ({len(value)} elements)"
    return text if len(text) <= 240 else text[:200] + "..."


def clip(message: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """`message` cut to `limit` characters, saying how much was cut."""
    if len(message) <= limit:
        return message
    return f"{message[:limit]}... [{len(message) - limit} more characters not shown]"

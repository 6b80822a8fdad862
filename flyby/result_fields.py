"""The fields of the result files read back: numbers that are numbers, mappings frozen.

Shared by every reader of a result file (``estimates.json``, ``windbox.json``,
``diagnosis.json``, ``position_error.json``): JSON's ``true`` is no number here (it would pass
Python's ``isinstance(v, int)``), and what a reader returns cannot be changed behind its back.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

__all__ = ["frozen", "is_number", "number_or_none"]


def is_number(x: Any) -> bool:
    """Whether `x` is an int or a float (not a bool)."""
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def number_or_none(x: Any) -> float | None:
    """`x` as a float when it is a number (:func:`is_number`), else None."""
    return float(x) if is_number(x) else None


def frozen(d: Mapping) -> Mapping:
    """A read-only copy of the mapping `d`."""
    return MappingProxyType(dict(d))

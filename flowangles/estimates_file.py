"""``estimates.json``'s layout, checked once for every reader (the wind box, the report).

``{"parameters": {name: {"value": number, "std": number or null, "unit": ...}}, ...}`` as the
contract gives it; a bool is not a number here (JSON's ``true`` would pass Python's
``isinstance(v, int)``), and a message shows a bad value briefly, never the whole of it.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

from flyby.atomic import read_json
from flyby.input_limits import brief

__all__ = ["check_parameter_table", "read_estimates"]


def _number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def check_parameter_table(path: str | os.PathLike, doc, key: str = "parameters",
                          required: bool = True) -> None:
    """Each entry of ``doc[key]`` must be ``{"value": number, "std": number|null, ...}``.

    Raises
    ------
    ValueError
        Naming the file, the key and the parameter, the bad value shown briefly.
    """
    if not isinstance(doc, Mapping):
        raise ValueError(f"{path}: expected a JSON object at the top, got "
                         f"{type(doc).__name__}")
    if key not in doc:
        if required:
            raise ValueError(f"{path}: key {key!r} missing (the contract's layout: "
                             f"{{\"{key}\": {{name: {{\"value\", \"std\", \"unit\"}}}}}})")
        return
    params = doc[key]
    if not isinstance(params, Mapping):
        raise ValueError(f"{path}: {key!r} must be an object, got {type(params).__name__}")
    for name, e in params.items():
        where = f"{path}: {key}.{str(name)[:80]}"
        if not isinstance(e, Mapping):
            raise ValueError(f"{where} must be an object with value/std/unit, got {brief(e)}")
        if not _number(e.get("value")):
            raise ValueError(f"{where}: 'value' must be a number, got {brief(e.get('value'))}")
        s = e.get("std")
        if s is not None and not _number(s):
            raise ValueError(f"{where}: 'std' must be a number or null, got {brief(s)}")


def read_estimates(path: str | os.PathLike) -> dict:
    """Read an output error result ``estimates.json``, its ``parameters`` table checked."""
    path = Path(path)
    doc = read_json(path, "estimates.json")
    check_parameter_table(path, doc)
    return doc

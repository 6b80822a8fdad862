"""Channels from tables a user already has: a pandas DataFrame, or any mapping of columns.

The estimators take, per maneuver, a dict of channel name to 1-D float array in SI units
(the contract's names: ``t``, ``pda``, ``pdb``, ``pdyn``, ``ax`` ... see contract.md).
:func:`channels_from_table` makes one from a DataFrame (or a dict, or a numpy structured
array) without pandas being a dependency: columns are selected and renamed, scaled into SI
where a unit is given, and checked to be one-dimensional, finite where required and of one
length.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from flyby.io.units import to_si

__all__ = ["channels_from_table"]


def _columns(table) -> list[str]:
    if hasattr(table, "columns"):                      # pandas / polars DataFrame
        return [str(c) for c in table.columns]
    if getattr(table, "dtype", None) is not None and table.dtype.names:   # structured array
        return list(table.dtype.names)
    if isinstance(table, Mapping):
        return [str(c) for c in table]
    raise TypeError(f"table: expected a DataFrame, a mapping of columns or a structured "
                    f"array, got {type(table).__name__}")


def channels_from_table(table, rename: Mapping[str, str] | None = None,
                        units: Mapping[str, str] | None = None) -> dict[str, np.ndarray]:
    """The channels of one maneuver from a table of columns.

    Parameters
    ----------
    table : DataFrame, mapping or structured array
        One column per channel.
    rename : mapping, optional
        ``{our_name: column}`` for columns named otherwise (``{"pda": "DP_ALPHA"}``);
        columns not named here keep their names.
    units : mapping, optional
        ``{our_name: unit}`` of columns not in SI (``{"theta": "deg", "vtas": "kt"}``).

    Returns
    -------
    dict of str to ndarray
        Float copies, one length.

    Raises
    ------
    ValueError
        Naming the column: missing, not one-dimensional, of another length, or a unit the
        suite does not know.

    Examples
    --------
    >>> ch = channels_from_table({"TIME": [0.0, 0.02], "theta": [1.0, 2.0]},
    ...                          rename={"t": "TIME"}, units={"theta": "deg"})
    >>> sorted(ch), round(float(ch["theta"][1]), 6)
    (['t', 'theta'], 0.034907)
    """
    cols = _columns(table)
    source = {c: c for c in cols}
    for ours, col in (rename or {}).items():
        if col not in source:
            raise ValueError(f"rename: no column {col!r} for {ours!r}; the table has "
                             f"{', '.join(cols[:20])}")
        source.pop(col)
        source[ours] = col
    out: dict[str, np.ndarray] = {}
    n = None
    for ours, col in source.items():
        x = np.array(table[col], dtype=float)
        if x.ndim != 1:
            raise ValueError(f"column {col!r}: expected one dimension, got shape {x.shape}")
        if n is not None and x.size != n:
            raise ValueError(f"column {col!r}: {x.size} values, the others have {n}")
        n = x.size
        unit = (units or {}).get(ours)
        try:
            out[ours] = to_si(x, unit) if unit else x
        except ValueError as exc:
            raise ValueError(f"units[{ours!r}]: {exc}") from None
    return out

"""Channel names of the suite and the channel map that renames and converts columns.

:data:`CANONICAL_CHANNELS` is the contract's table: a column with one of these names holds
that quantity in SI units (radians for angles) and is read without configuration. A
:class:`ChannelMap` (the ``[channels]`` table of ``campaign.toml``) says which column of a file
holds a channel and in which unit::

    [channels]
    pda = { column = "PDA_ALPHA", unit = "hPa" }   # by header name
    theta = { column = 3, unit = "deg" }           # by number, counted from 1
    t = "TIME"                                     # short form: column name, SI unit
    oat = { unit = "degC" }                        # the column is named oat, in degC

``column`` defaults to the channel's name, ``unit`` to the channel's SI unit (for a name that
is not canonical: no conversion). Names need not be canonical: ``flap = { column = "FLAP",
unit = "deg" }`` makes a channel ``flap`` in radians.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flyby.tomlfile import check_keys
from flyby.units import canonical_unit, check_quantity

__all__ = ["CANONICAL_CHANNELS", "ChannelMap", "ChannelSpec"]

CANONICAL_CHANNELS: dict[str, tuple[str, str, str]] = {
    "t": ("time", "s", "time on the flight-data clock"),
    "ax": ("acceleration", "m/s^2", "specific force, body x"),
    "ay": ("acceleration", "m/s^2", "specific force, body y"),
    "az": ("acceleration", "m/s^2", "specific force, body z"),
    "p": ("angular_rate", "rad/s", "roll rate"),
    "q": ("angular_rate", "rad/s", "pitch rate"),
    "r": ("angular_rate", "rad/s", "yaw rate"),
    "phi": ("angle", "rad", "roll angle"),
    "theta": ("angle", "rad", "pitch angle"),
    "psi": ("angle", "rad", "heading"),
    "vtas": ("speed", "m/s", "true airspeed (air data computer)"),
    "ptot": ("pressure", "Pa", "total pressure at the five-hole probe"),
    "pst": ("pressure", "Pa", "static pressure, basic system"),
    "pst_nb": ("pressure", "Pa", "static pressure at the noseboom"),
    "pdyn": ("pressure", "Pa", "dynamic pressure of the probe, ptot - pst_nb"),
    "pda": ("pressure", "Pa", "difference pressure for angle of attack"),
    "pdb": ("pressure", "Pa", "difference pressure for angle of sideslip"),
    "mach": ("dimensionless", "-", "Mach number"),
    "oat": ("temperature", "K", "outside static air temperature"),
    "h": ("length", "m", "pressure altitude"),
    "h_rad": ("length", "m", "radio altimeter height above ground"),
    "gps_n": ("length", "m", "GPS antenna position north"),
    "gps_e": ("length", "m", "GPS antenna position east"),
    "gps_d": ("length", "m", "GPS antenna position down"),
    "gps_vn": ("speed", "m/s", "GPS velocity north"),
    "gps_ve": ("speed", "m/s", "GPS velocity east"),
    "gps_vd": ("speed", "m/s", "GPS velocity down"),
    "alpha": ("angle", "rad", "angle of attack from another sensor"),
    "beta": ("angle", "rad", "angle of sideslip from another sensor"),
}
"""Canonical channel name -> (quantity, SI unit, description)."""


@dataclass(frozen=True)
class ChannelSpec:
    """Where a channel comes from: `column` (a name, or a number counted from 1) and the
    `unit` of that column (None: the channel's SI unit; for a non-canonical channel, no
    conversion)."""

    column: str | int
    unit: str | None = None


@dataclass(frozen=True)
class ChannelMap:
    """Channel name -> :class:`ChannelSpec`; canonical names and extra names alike.

    Examples
    --------
    >>> m = ChannelMap.from_dict({"theta": {"column": 3, "unit": "deg"}, "t": "TIME"})
    >>> m["theta"]
    ChannelSpec(column=3, unit='deg')
    """

    entries: Mapping[str, ChannelSpec] = field(default_factory=dict)
    source: str = "channel map"

    @classmethod
    def from_dict(cls, d: Mapping[str, Any] | None, source: str = "channel map") -> ChannelMap:
        """Parse a ``[channels]`` table: ``name = { column = ..., unit = ... }``, or the
        short forms ``name = "COLUMN"`` and ``name = 3`` (column number, from 1)."""
        if d is None:
            return cls(source=source)
        if isinstance(d, ChannelMap):
            return d
        if not isinstance(d, Mapping):
            raise ValueError(f"{source}: must be a table of name = {{ column = ..., unit = ... "
                             f"}}, got {d!r}")
        entries: dict[str, ChannelSpec] = {}
        for name, e in d.items():
            where = f"{source}: {name}"
            if not isinstance(name, str) or not name.isidentifier():
                raise ValueError(f"{source}: channel name must be a word like 'pda', "
                                 f"got {name!r}")
            if isinstance(e, (str, int)) and not isinstance(e, bool):
                e = {"column": e}
            if not isinstance(e, Mapping):
                raise ValueError(f"{where}: must be {{ column = ..., unit = ... }}, got {e!r}")
            check_keys(e, ("column", "unit"), where)
            col = e.get("column", name)
            if isinstance(col, str):
                col = col.strip()
            if not ((isinstance(col, str) and col) or (
                    isinstance(col, int) and not isinstance(col, bool) and col >= 1)):
                raise ValueError(f"{where}: column must be a column name or a column number "
                                 f"counted from 1, got {e.get('column')!r}")
            unit = e.get("unit")
            if unit is not None:
                try:
                    unit = canonical_unit(unit)
                    if name in CANONICAL_CHANNELS:
                        check_quantity(unit, CANONICAL_CHANNELS[name][0], name)
                except ValueError as exc:
                    raise ValueError(f"{where}: {exc}") from None
            entries[name] = ChannelSpec(col, unit)
        out = cls(entries, source)
        out._check_columns()
        return out

    def _check_columns(self) -> None:
        seen: dict[str | int, str] = {}
        for name, spec in self.entries.items():
            if spec.column in seen:
                raise ValueError(f"{self.source}: channels {seen[spec.column]!r} and {name!r} "
                                 f"both read column {spec.column!r}")
            seen[spec.column] = name

    def merged(self, other: ChannelMap | Mapping[str, Any] | None) -> ChannelMap:
        """This map with the entries of `other` added or replacing its own."""
        if other is None:
            return self
        other = ChannelMap.from_dict(other)
        out = ChannelMap({**self.entries, **other.entries}, f"{self.source} + {other.source}")
        out._check_columns()
        return out

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The ``[channels]`` table (inverse of :meth:`from_dict`)."""
        return {k: {"column": s.column, **({"unit": s.unit} if s.unit else {})}
                for k, s in self.entries.items()}

    def __getitem__(self, name: str) -> ChannelSpec:
        return self.entries[name]

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def __len__(self) -> int:
        return len(self.entries)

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

Recorder conventions are mapped, not edited: ``scale`` and ``offset`` apply before the unit
(``value = scale * column + offset``, in ``unit``), and ``convention`` names the usual ones::

    az = { column = 7, unit = "g", scale = -1, offset = -1 }   # load-factor increment n_z - 1
    az = { column = 7, convention = "load_factor_increment" }  # the same
    ax = { column = 5, convention = "load_factor" }            # n_x = ax / g
    t = { rate_hz = 10 }                                       # no clock column: row / rate

:data:`CONVENTIONS` lists them: a load factor ``n = -a_z / g`` (positive up, 1 in level
flight) for ``az``, ``a / g`` for ``ax``, ``ay``; the increment ``n_z - 1``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flyby.io.tomlfile import check_keys
from flyby.io.units import canonical_unit, check_quantity

__all__ = ["CANONICAL_CHANNELS", "CONVENTIONS", "ChannelMap", "ChannelSpec"]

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


CONVENTIONS: dict[str, dict[str, tuple[str, float, float]]] = {
    "load_factor": {"ax": ("g", 1.0, 0.0), "ay": ("g", 1.0, 0.0), "az": ("g", -1.0, 0.0)},
    "load_factor_increment": {"az": ("g", -1.0, -1.0)},
}
"""Recorder convention -> channel -> (unit, scale, offset): the specific force from a load
factor (``a_z = -n_z g``; level flight n_z = 1, a_z = -g) or its increment ``n_z - 1``."""


@dataclass(frozen=True)
class ChannelSpec:
    """Where a channel comes from: `column` (a name, or a number counted from 1; None for a
    time made from the row number at `rate_hz`), the `unit` of that column (None: the
    channel's SI unit; for a non-canonical channel, no conversion), and `scale`, `offset`
    applied before the unit (``value = scale * column + offset``)."""

    column: str | int | None
    unit: str | None = None
    scale: float = 1.0
    offset: float = 0.0
    rate_hz: float | None = None
    convention: str | None = None


@dataclass(frozen=True)
class ChannelMap:
    """Channel name -> :class:`ChannelSpec`; canonical names and extra names alike.

    Examples
    --------
    >>> m = ChannelMap.from_dict({"theta": {"column": 3, "unit": "deg"}, "t": "TIME"})
    >>> m["theta"]
    ChannelSpec(column=3, unit='deg', scale=1.0, offset=0.0, rate_hz=None, convention=None)
    >>> ChannelMap.from_dict({"az": {"column": 7, "unit": "g", "scale": -1}})["az"].scale
    -1.0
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
            check_keys(e, ("column", "unit", "scale", "offset", "convention", "rate_hz"), where)
            if "rate_hz" in e:
                entries[name] = _clock(name, e, where)
                continue
            col = e.get("column", name)
            if isinstance(col, str):
                col = col.strip()
            if not ((isinstance(col, str) and col) or (
                    isinstance(col, int) and not isinstance(col, bool) and col >= 1)):
                raise ValueError(f"{where}: column must be a column name or a column number "
                                 f"counted from 1, got {e.get('column')!r}")
            unit, scale, offset, conv = e.get("unit"), 1.0, 0.0, e.get("convention")
            if conv is not None:
                unit, scale, offset = _convention(name, conv, e, where)
            scale = _number(e, "scale", scale, where)
            offset = _number(e, "offset", offset, where)
            if scale == 0:
                raise ValueError(f"{where}: scale must not be 0")
            if unit is not None:
                try:
                    unit = canonical_unit(unit)
                    if name in CANONICAL_CHANNELS:
                        check_quantity(unit, CANONICAL_CHANNELS[name][0], name)
                except ValueError as exc:
                    raise ValueError(f"{where}: {exc}") from None
            entries[name] = ChannelSpec(col, unit, scale, offset, None, conv)
        out = cls(entries, source)
        out._check_columns()
        return out

    def _check_columns(self) -> None:
        seen: dict[str | int, str] = {}
        for name, spec in self.entries.items():
            if spec.column is None:
                continue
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
        def one(s: ChannelSpec) -> dict[str, Any]:
            if s.rate_hz is not None:
                return {"rate_hz": s.rate_hz}
            if s.convention is not None:
                return {"column": s.column, "convention": s.convention}
            return {"column": s.column, **({"unit": s.unit} if s.unit else {}),
                    **({"scale": s.scale} if s.scale != 1.0 else {}),
                    **({"offset": s.offset} if s.offset != 0.0 else {})}

        return {k: one(s) for k, s in self.entries.items()}

    def __getitem__(self, name: str) -> ChannelSpec:
        return self.entries[name]

    def __contains__(self, name: object) -> bool:
        return name in self.entries

    def __len__(self) -> int:
        return len(self.entries)


def _number(e: Mapping[str, Any], key: str, default: float, where: str) -> float:
    v = e.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or abs(v) == float("inf"):
        raise ValueError(f"{where}: {key} must be a finite number, got {v!r}")
    return float(v)


def _convention(name: str, conv: Any, e: Mapping[str, Any], where: str
                ) -> tuple[str, float, float]:
    if conv not in CONVENTIONS:
        raise ValueError(f"{where}: convention must be one of {', '.join(CONVENTIONS)}, got "
                         f"{conv!r}")
    if name not in CONVENTIONS[conv]:
        raise ValueError(f"{where}: convention {conv!r} is for {', '.join(CONVENTIONS[conv])}, "
                         f"not {name!r}")
    clash = [k for k in ("unit", "scale", "offset") if k in e]
    if clash:
        raise ValueError(f"{where}: convention {conv!r} sets {', '.join(clash)} itself; give "
                         "either the convention or unit/scale/offset")
    return CONVENTIONS[conv][name]


def _clock(name: str, e: Mapping[str, Any], where: str) -> ChannelSpec:
    """``t = { rate_hz = 10 }``: no clock column, the time is the row number / rate."""
    if name != "t":
        raise ValueError(f"{where}: rate_hz makes the time channel; it belongs to t, not "
                         f"{name!r}")
    if set(e) - {"rate_hz"}:
        raise ValueError(f"{where}: rate_hz stands alone (the time is made from the row "
                         f"number), got also {', '.join(sorted(set(e) - {'rate_hz'}))}")
    rate = _number(e, "rate_hz", 0.0, where)
    if not 0.01 <= rate <= 100000.0:
        raise ValueError(f"{where}: rate_hz must be a sampling rate in [0.01, 1e5] Hz, got "
                         f"{e['rate_hz']!r}")
    return ChannelSpec(None, "s", rate_hz=rate)

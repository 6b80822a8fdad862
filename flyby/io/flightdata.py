"""Flight data: one file per maneuver, read into SI channels and validated.

Formats read by :func:`read_flight_data`:

* CSV with one header row of column names (comma separated; ``;`` or whitespace also work,
  spaces around names and cells are ignored, lines starting with ``#`` and blank lines are
  skipped). Canonical channel names (:data:`CANONICAL_CHANNELS`) are read as SI values.
* headerless ASCII (whitespace or comma separated), recognised by a first row of numbers.
  Its columns have no names: a :class:`ChannelMap` assigns them by number, **counted from 1**
  (``theta = { column = 3, unit = "deg" }`` is the third column), as recorder manuals count.
* MATLAB ``.mat`` (v4-v7.2, :func:`scipy.io.loadmat`): either named vectors (variables whose
  names are canonical or mapped by name), or one 2-D matrix, samples in rows, whose columns
  the channel map assigns by number (from 1). Named vectors beside the matrix are kept too.
* MATLAB v7.3 ``.mat`` (HDF5, h5py) the same way, and Parquet tables (``.parquet``,
  ``.pq``, pyarrow) by column name: :mod:`flyby.io.columnar_formats` (the ``formats`` extra).
* PX4 ULog (``.ulg``, pyulog): the topics of IMU, attitude, airspeed, barometer and GPS on the
  IMU's time base, the GPS held between fixes with ``gps_time``; other fields mapped as
  ``"topic.field"``: :mod:`flyby.io.ulog` (the ``ulog`` extra).
* ArduPilot DataFlash logs (``.bin``, pymavlink) the same way, fields mapped as
  ``"MESSAGE.Field"``: :mod:`flyby.io.dataflash` (the ``dataflash`` extra).

A :class:`ChannelMap` renames and converts columns (``pda = { column = "PDA_ALPHA",
unit = "hPa" }``); ``column`` defaults to the channel's own name, ``unit`` to its SI unit.
Columns neither canonical nor mapped are kept in :attr:`FlightData.extra`, unconverted
(numbers as float64 with empty cells as NaN, text columns as arrays of str).

Validation (:func:`validate_flight_data`, run by the reader) rejects, with the file, line
and channel in the message: a missing time channel ``t``; fewer than 2 samples; ``t`` not
strictly increasing; a gap in ``t`` longer than ``max_gap_factor`` (5) median steps; any NaN
or infinite value in a named channel (canonical or mapped; extra columns, and the
channels the caller lists in ``allow_nan``, may hold NaN);
non-positive absolute pressures (``ptot``, ``pst``, ``pst_nb``) or temperature (``oat``),
and values no aircraft meets (static pressure outside 5-120 kPa, total 5-300 kPa, ``oat``
outside 150-350 K), which are columns in another unit than declared;
angles beyond pi in magnitude (``phi``, ``theta``, ``alpha``, ``beta``; 2 pi for ``psi``)
and rates beyond 4 pi rad/s (``p``, ``q``, ``r``), which are degrees read as radians.

Examples
--------
>>> import tempfile, pathlib
>>> f = pathlib.Path(tempfile.mkdtemp()) / "m.csv"
>>> _ = f.write_text("TIME,PDA\\n0.0,1.5\\n0.1,1.7\\n")
>>> cmap = ChannelMap.from_dict({"t": {"column": "TIME"}, "pda": {"column": "PDA",
...                                                               "unit": "hPa"}})
>>> fd = read_flight_data(f, cmap)
>>> fd["pda"]
array([150., 170.])
"""

from __future__ import annotations

import difflib
import math
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flyby.io.atomic import atomic_write_text
from flyby.io.channelmap import CANONICAL_CHANNELS, ChannelMap, ChannelSpec
from flyby.io.columnar_formats import PARQUET_SUFFIXES, read_mat73, read_parquet
from flyby.io.dataflash import DATAFLASH_SUFFIXES, read_dataflash
from flyby.io.flightformats import assemble, is_mat73, read_mat, read_text
from flyby.io.tomlfile import check_file
from flyby.io.ulog import ULOG_SUFFIXES, read_ulog

__all__ = [
    "CANONICAL_CHANNELS",
    "MAX_GAP_FACTOR",
    "ChannelMap",
    "ChannelSpec",
    "FlightData",
    "read_flight_data",
    "validate_flight_data",
    "write_flight_csv",
]

MAX_GAP_FACTOR = 5.0
"""A step in ``t`` longer than this many median steps is a gap (an error)."""

_PA = "an absolute pressure [Pa]"
_ABSOLUTE = {   # channel: (plausible range, what it is, the unit to suggest)
    "ptot": (5e3, 3e5, _PA, 'unit = "hPa" (or kPa, psi, inHg)'),
    "pst": (5e3, 1.2e5, _PA, 'unit = "hPa" (or kPa, psi, inHg)'),
    "pst_nb": (5e3, 1.2e5, _PA, 'unit = "hPa" (or kPa, psi, inHg)'),
    "oat": (150.0, 350.0, "an absolute temperature [K]", 'unit = "degC"'),
}
MAX_MACH = 3.0
#: Largest magnitude of a difference or dynamic pressure of the probe [Pa] (the ``ptot``
#: bound: Mach 3 at sea level), and of any other channel in SI units (a clock in seconds,
#: a GPS position in metres): beyond, the cell is a recorder's fill value or garbage.
MAX_PROBE_PRESSURE_PA = 3e5
MAX_ANY_SI = 1e12
_PROBE_PRESSURES = ("pdyn", "pda", "pdb")
"""Mach numbers above this are not recorded by the aircraft of a flight-test campaign."""
_LIMITS = {"phi": (math.pi, "pi", "deg"), "theta": (math.pi, "pi", "deg"),
           "alpha": (math.pi, "pi", "deg"), "beta": (math.pi, "pi", "deg"),
           "psi": (2 * math.pi, "2 pi", "deg"), "p": (4 * math.pi, "4 pi rad/s", "deg/s"),
           "q": (4 * math.pi, "4 pi rad/s", "deg/s"), "r": (4 * math.pi, "4 pi rad/s", "deg/s")}


# ------------------------------------------------------------------------- flight data

@dataclass(frozen=True, eq=False)
class FlightData:
    """The channels of one flight-data file, in SI units and radians.

    Attributes
    ----------
    path : Path or None
        The file read (None for data made in memory).
    channels : dict of str to ndarray
        Canonical and mapped channels, float64 [SI], read-only arrays of equal length.
    units : dict of str to str
        SI unit of each channel ("" for a mapped channel given without unit).
    extra : dict of str to ndarray
        Other columns, unconverted (float64 with NaN for empty cells, or str).
    lines : ndarray of int or None
        Line of the file (from 1) of each sample, for messages; None for .mat files.
    source : dict of str to str
        Where each channel came from, e.g. ``"column 'PDA_ALPHA' [hPa]"``.
    """

    path: Path | None
    channels: dict[str, NDArray[np.float64]]
    units: dict[str, str]
    extra: dict[str, np.ndarray] = field(default_factory=dict)
    lines: NDArray[np.int64] | None = None
    source: dict[str, str] = field(default_factory=dict)

    @classmethod
    def from_channels(cls, channels: Mapping[str, Any], path: str | os.PathLike | None = None,
                      validate: bool = True, max_gap_factor: float | None = MAX_GAP_FACTOR,
                      ) -> FlightData:
        """Flight data from SI arrays: canonical names become channels, others extras."""
        chans, extra = {}, {}
        for k, v in channels.items():
            a = np.array(v, dtype=np.float64)
            a.setflags(write=False)
            (chans if k in CANONICAL_CHANNELS else extra)[k] = a
        units = {k: CANONICAL_CHANNELS[k][1] for k in chans}
        fd = cls(None if path is None else Path(path), chans, units, extra)
        return validate_flight_data(fd, max_gap_factor) if validate else fd

    @property
    def label(self) -> str:
        """``"file <path>"`` or ``"flight data"``, the head of messages."""
        return f"file {self.path}" if self.path is not None else "flight data"

    @property
    def t(self) -> NDArray[np.float64]:
        """Time [s]."""
        return self.channels["t"]

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self.t.size)

    @property
    def duration(self) -> float:
        """Last minus first time [s]."""
        return float(self.t[-1] - self.t[0])

    @property
    def rate(self) -> float:
        """Median sample rate [Hz]."""
        return float(1.0 / np.median(np.diff(self.t)))

    @property
    def names(self) -> tuple[str, ...]:
        """Channel names (not the extras)."""
        return tuple(self.channels)

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.channels:
            return self.channels[name]
        if name in self.extra:
            return self.extra[name]
        raise KeyError(f"{self.label}: no channel or column {name!r}")

    def __contains__(self, name: object) -> bool:
        return name in self.channels or name in self.extra

    def has(self, *names: str) -> bool:
        """Whether every one of `names` is a channel."""
        return all(n in self.channels for n in names)

    def require(self, names: str | Iterable[str], analysis: str) -> None:
        """Raise ValueError naming the channels of `names` that are missing, the file and
        the `analysis` that needs them."""
        names = [names] if isinstance(names, str) else list(names)
        missing = [n for n in names if n not in self.channels]
        if not missing:
            return
        what = (f"channel {missing[0]!r} is" if len(missing) == 1 else
                "channels " + ", ".join(repr(m) for m in missing) + " are")
        others = [*self.extra, *(c for c in self.channels if c not in CANONICAL_CHANNELS)]
        folded = {c.casefold(): c for c in others}
        hints = []
        for m in missing:
            close = difflib.get_close_matches(m.casefold(), list(folded), n=1, cutoff=0.75)
            if close:
                hints.append(f"{m}: did you mean column {folded[close[0]]!r}?")
        raise ValueError(
            f"{self.label}: {what} missing; the analysis {analysis!r} needs "
            f"{'it' if len(missing) == 1 else 'them'} (present: {', '.join(self.channels)}"
            + (f"; other columns: {', '.join(self.extra)}" if self.extra else "") + ")"
            + (f" [{'; '.join(hints)}]" if hints else "")
            + "; map a column to each in [channels] of campaign.toml")

    def select(self, t0: float, t1: float) -> FlightData:
        """The samples with ``t0 <= t <= t1`` [s]."""
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise ValueError(f"{self.label}: time window needs t0 < t1, got [{t0}, {t1}]")
        keep = (self.t >= t0) & (self.t <= t1)
        if keep.sum() < 2:
            raise ValueError(f"{self.label}: the window t = [{t0:g}, {t1:g}] s holds "
                             f"{int(keep.sum())} samples; the data span t = "
                             f"[{self.t[0]:g}, {self.t[-1]:g}] s")

        def cut(d: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
            out = {}
            for k, v in d.items():
                out[k] = v[keep]
                out[k].setflags(write=False)
            return out

        lines = None if self.lines is None else self.lines[keep]
        return FlightData(self.path, cut(self.channels), dict(self.units), cut(self.extra),
                          lines, dict(self.source))

    def at(self, i: int) -> str:
        """``"line 57 (t = 1.12 s)"``: where sample `i` is, for messages."""
        t = self.channels.get("t")
        pos = f"line {int(self.lines[i])}" if self.lines is not None else f"sample {i + 1}"
        return pos + (f" (t = {t[i]:.6g} s)" if t is not None and np.isfinite(t[i]) else "")


def validate_flight_data(fd: FlightData, max_gap_factor: float | None = MAX_GAP_FACTOR,
                         allow_nan: Iterable[str] = ()) -> FlightData:
    """Check `fd` (see the module's docstring); return it, or raise ValueError.

    Parameters
    ----------
    fd : FlightData
    max_gap_factor : float or None
        A step of ``t`` above this many median steps is an error; None disables the check.
    allow_nan : iterable of str
        Channels exempt from the NaN check (never ``t``); the range checks skip their NaNs.
    """
    allow_nan = frozenset(allow_nan) - {"t"}
    head = fd.label
    if "t" not in fd.channels:
        cols = ", ".join([*fd.channels, *fd.extra]) or "none"
        raise ValueError(f"{head}: has no time channel 't' (columns: {cols}); name the time "
                         f"column t, or map it: t = {{ column = \"TIME\", unit = \"s\" }}")
    t = fd.t
    n = t.size
    for k, v in [*fd.channels.items(), *fd.extra.items()]:
        if v.ndim != 1 or v.size != n:
            raise ValueError(f"{head}: channel {k!r} has shape {v.shape}, t has {n} samples")
    if n < 2:
        raise ValueError(f"{head}: has {n} sample(s); at least 2 are needed")
    for k, v in fd.channels.items():
        bad = np.isinf(v) if k in allow_nan else ~np.isfinite(v)
        if bad.any():
            idx = np.flatnonzero(bad)
            span = (f"; between t = {t[idx[0]]:.6g} and {t[idx[-1]]:.6g} s"
                    if k != "t" and np.isfinite(t[idx]).all() else "")
            raise ValueError(f"{head}: channel {k!r} has {idx.size} missing or non-finite "
                             f"value(s) (NaN/inf), the first at {fd.at(idx[0])}{span}")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        raise ValueError(f"{head}: t is not strictly increasing at {fd.at(i)}: "
                         f"t = {t[i]:.9g} s follows t = {t[i - 1]:.9g} s")
    if max_gap_factor is not None and n > 2:
        step = float(np.median(dt))
        gaps = np.flatnonzero(dt > max_gap_factor * step)
        if gaps.size:
            i = int(gaps[0])
            raise ValueError(f"{head}: gap in t of {dt[i]:.6g} s after {fd.at(i)}, "
                             f"{dt[i] / step:.3g} times the median step {step:.6g} s "
                             f"({gaps.size} gap(s) in all); split the file into maneuvers "
                             f"without gaps")
    for k, (lo, hi, what, unit) in _ABSOLUTE.items():
        if k not in fd.channels:
            continue
        x = fd[k]
        if (x <= 0).any():
            i = int(np.flatnonzero(x <= 0)[0])
            hint = ("is the column a gauge or difference pressure?" if k != "oat" else
                    f"the column may be in degrees Celsius: map it with {unit}")
            raise ValueError(f"{head}: channel {k!r} must be positive ({what}) but is "
                             f"{x[i]:.6g} at {fd.at(i)}; {hint}")
        off = (x < lo) | (x > hi)
        if off.any():
            i = int(np.flatnonzero(off)[0])
            raise ValueError(f"{head}: channel {k!r} = {x[i]:.6g} {fd.units[k]} at {fd.at(i)} "
                             f"is implausible for {what} (expected {lo:g} to {hi:g}); the "
                             f"column may be in another unit: map it with {unit}")
    for k, v in fd.channels.items():
        lim = MAX_PROBE_PRESSURE_PA if k in _PROBE_PRESSURES else MAX_ANY_SI
        big = np.abs(v) > lim
        if big.any():
            i = int(np.flatnonzero(big)[0])
            what = "a pressure of the five-hole probe" if k in _PROBE_PRESSURES else "a value"
            raise ValueError(f"{head}: channel {k!r} = {v[i]:.6g} {fd.units[k]} at {fd.at(i)} "
                             f"is beyond {lim:g} in magnitude, not {what} of a flight; a "
                             f"recorder's fill value or a corrupted cell?")
    if "mach" in fd.channels:
        m = fd["mach"]
        off = (m < 0) | (m > MAX_MACH)
        if off.any():
            i = int(np.flatnonzero(off)[0])
            raise ValueError(f"{head}: channel 'mach' = {m[i]:.6g} at {fd.at(i)} is not the "
                             f"Mach number of an aircraft (0 to {MAX_MACH:g}); the column may "
                             f"be in percent or another quantity")
    for k, (lim, lim_s, unit) in _LIMITS.items():
        if k in fd.channels and (np.abs(fd[k]) > lim).any():
            i = int(np.flatnonzero(np.abs(fd[k]) > lim)[0])
            raise ValueError(f"{head}: channel {k!r} = {fd[k][i]:.6g} {fd.units[k]} at "
                             f"{fd.at(i)} exceeds {lim_s} in magnitude; the column may be in "
                             f"{'degrees' if unit == 'deg' else unit}: map it with "
                             f"unit = \"{unit}\"")
    return fd


# ------------------------------------------------------------------------- reading

def read_flight_data(path: str | os.PathLike, channel_map: ChannelMap | Mapping | None = None,
                     max_gap_factor: float | None = MAX_GAP_FACTOR,
                     allow_nan: Iterable[str] = (),
                     window: tuple[float | None, float | None] | None = None) -> FlightData:
    """Read and validate one flight-data file (CSV, headerless ASCII, .mat, Parquet, ULog,
    DataFlash).

    Parameters
    ----------
    path : path-like
        The file; ``.mat`` is read as MATLAB (v5 or v7.3), ``.parquet`` and ``.pq`` as
        Parquet, ``.ulg`` as PX4 ULog, ``.bin`` as an ArduPilot DataFlash log, anything
        else as text.
    channel_map : ChannelMap or dict, optional
        Renames and unit conversions (a ``[channels]`` table); without it, only canonical
        column names become channels.
    max_gap_factor : float or None
        See :func:`validate_flight_data`.
    allow_nan : iterable of str
        Channels that may hold empty cells or NaN (a GPS recorded at a lower rate than the
        rest, with empty cells between fixes); see :func:`validate_flight_data`.
    window : (float or None, float or None), optional
        Keep only ``t0 <= t <= t1`` [s] (None: the file's first or last sample); only that
        span is validated, so a gap, a NaN or a restarted clock elsewhere in the file does
        not refuse the maneuver cut from it.

    Returns
    -------
    FlightData
        Channels in SI units and radians.

    Raises
    ------
    MissingFileError
        If the file does not exist.
    ValueError
        For every defect of the file, naming the file, the line or the channel.
    """
    p = check_file(path, "flight-data file")
    cmap = ChannelMap.from_dict(channel_map)
    lines: list[int] | None
    suffix = p.suffix.lower()
    if suffix == ".mat":
        columns, n_indexed = read_mat73(p, cmap) if is_mat73(p) else read_mat(p, cmap)
        lines = None
    elif suffix in PARQUET_SUFFIXES:
        columns, n_indexed = read_parquet(p, cmap)
        lines = None
    elif suffix in ULOG_SUFFIXES:
        columns, n_indexed = read_ulog(p, cmap)
        lines = None
    elif suffix in DATAFLASH_SUFFIXES:
        columns, n_indexed = read_dataflash(p, cmap)
        lines = None
    else:
        names, cells, lines = read_text(p)
        columns = list(zip(names or [None] * len(cells), cells, strict=True))
        n_indexed = len(columns)
    allow_nan = frozenset(allow_nan)
    fd = FlightData(**assemble(p, columns, n_indexed, lines, cmap, allow_nan))
    if window is not None and "t" in fd.channels:
        t = fd.t
        t0 = np.nanmin(t) if window[0] is None else float(window[0])
        t1 = np.nanmax(t) if window[1] is None else float(window[1])
        inside = np.flatnonzero((t >= t0) & (t <= t1))
        breaks = np.flatnonzero(np.diff(inside) > 1)
        if breaks.size:
            i = int(inside[breaks[0] + 1])
            raise ValueError(f"{fd.label}: the window t = [{t0:g}, {t1:g}] s falls into the "
                             f"file twice (its clock leaves the window and comes back at "
                             f"{fd.at(i)}); cut the file, or choose a window the clock "
                             f"crosses once")
        fd = fd.select(t0, t1)
    return validate_flight_data(fd, max_gap_factor, allow_nan)


# ------------------------------------------------------------------------- writing

def write_flight_csv(path: str | os.PathLike, channels: Mapping[str, Any] | FlightData,
                     precision: int = 10) -> Path:
    """Write flight data as CSV (header row, ``t`` first, canonical names next), atomically.

    Parameters
    ----------
    path : path-like
        Target file.
    channels : dict of str to array_like, or FlightData
        1-D arrays of equal length in SI units; must hold ``t``. A FlightData writes its
        channels and its numeric extra columns.
    precision : int
        Significant digits of each value (``%.{precision}g``); 17 round-trips float64.

    Returns
    -------
    Path
        The file written.
    """
    if isinstance(channels, FlightData):
        channels = {**channels.channels, **{k: v for k, v in channels.extra.items()
                                             if v.dtype.kind == "f"}}
    if not isinstance(precision, int) or isinstance(precision, bool) or not 1 <= precision <= 17:
        raise ValueError(f"precision must be an integer in 1..17, got {precision!r}")
    if "t" not in channels:
        raise ValueError(f"write_flight_csv: channels need 't', got {', '.join(channels)}")
    order = [k for k in CANONICAL_CHANNELS if k in channels]
    order += [k for k in channels if k not in CANONICAL_CHANNELS]
    cols = []
    for k in order:
        if not isinstance(k, str) or not k or k != k.strip() or any(c in k for c in ',"\n\r#'):
            raise ValueError(f"write_flight_csv: bad column name {k!r}")
        a = np.asarray(channels[k], dtype=np.float64)
        if a.ndim != 1 or a.size != np.size(channels["t"]):
            raise ValueError(f"write_flight_csv: channel {k!r} has shape {a.shape}, t has "
                             f"{np.size(channels['t'])} samples")
        cols.append(a)
    fmt = f"%.{precision}g"
    body = "\n".join(",".join(fmt % v for v in row) for row in np.column_stack(cols).tolist())
    return atomic_write_text(path, ",".join(order) + "\n" + body + "\n")


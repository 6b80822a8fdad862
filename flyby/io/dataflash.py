"""Flight data from ArduPilot DataFlash logs (``.bin``), read with pymavlink's DFReader (the
``dataflash`` extra).

As for PX4 ULog (:mod:`flyby.io.ulog`), the messages become our channels in SI units on **one
time base: the IMU's** (``IMU`` instance 0, ``t`` = its ``TimeUS`` in seconds since the
autopilot booted). Slower messages are interpolated linearly from their own ``TimeUS`` onto
it; the GPS is held from fix to fix with the column ``gps_time`` (the log time of the fix each
sample holds), samples without a 3-D fix (``Status`` < 3) left out. Only the span where every
message used has data is kept. pymavlink applies the logged multipliers (centidegrees,
1e-7 degrees, centimetres), so the fields arrive in the units of ArduPilot's documentation.

Default channels (instance ``I = 0`` of each message; a channel whose message is absent is
left out, and an analysis that needs it says so):

========================  ======================================================================
channel                   message.field
========================  ======================================================================
``ax``, ``ay``, ``az``    ``IMU.AccX``, ``AccY``, ``AccZ`` [m/s^2]: FRD body axes as ours, a
                          level aircraft at rest reads ``az = -9.81``
``p``, ``q``, ``r``       ``IMU.GyrX``, ``GyrY``, ``GyrZ`` [rad/s]
``phi``, ``theta``,       ``ATT.Roll``, ``ATT.Pitch``, ``ATT.Yaw`` [deg], the heading unwrapped
``psi``
``pdyn``                  ``ARSP.DiffPress`` [Pa], the pitot's differential pressure
``pst``                   ``BARO.Press`` [Pa]
``oat``                   ``BARO.Temp`` [degC]: a barometer's is the board's temperature; map
                          a true outside-air sensor (``ARSP.Temp`` for a sensor in the
                          airflow) where one is fitted
``gps_n``, ``gps_e``,     ``GPS.Lat``, ``Lng`` [deg], ``Alt`` [m]: north and east in the plane
``gps_d``                 tangent to the WGS-84 ellipsoid at the first fix, down as the altitude
                          below the first fix's (:func:`flyby.io.ulog.local_ned`)
``gps_vn``, ``gps_ve``,   ``GPS.Spd`` along ``GPS.GCrs`` [deg], and ``GPS.VZ`` (down)
``gps_vd``
========================  ======================================================================

Extra columns: ``gps_time`` [s, log clock], ``gps_lat_deg``, ``gps_lon_deg``, ``gps_alt`` [m]
and ``gps_utc`` (from ``GWk`` and ``GMS``: seconds since 1970-01-01 UTC, GPS time less the
18 leap seconds of 2017 onwards; ``gps_utc - gps_time`` is the log clock's offset to UTC) of
the fix held, and ``vias`` (``ARSP.Airspeed``, ArduPilot's equivalent airspeed [m/s]; no
true airspeed is logged, so ``vtas`` is not a default).

A ``[channels]`` map selects other fields as ``"MESSAGE.Field"`` or ``"MESSAGE[i].Field"``
for instance ``i`` (the value of the message's ``I`` field), in the units as logged::

    [channels]
    oat = { column = "ARSP.Temp", unit = "degC" }
    alpha = { column = "AOA.AOA", unit = "deg" }
    pst = "BARO[1].Press"

A mapped float field of a message other than GPS is interpolated; an integer field, and every
field of GPS, is held from its last sample. A mapped message, instance or field that the log
lacks is a ValueError naming the file, the message and the field.
"""

from __future__ import annotations

import contextlib
import difflib
import io
import math
import os
import re
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flyby.io.channelmap import ChannelMap
from flyby.io.input_limits import check_size
from flyby.io.ulog import (
    common_span,
    continuous_heading,
    hold_onto,
    interpolate_onto,
    local_ned,
    parse_field,
)

__all__ = ["DATAFLASH_SUFFIXES", "DEFAULT_MESSAGES", "read_dataflash"]

DATAFLASH_SUFFIXES = (".bin",)
EXTRA = "pip install 'airdata-calibration[dataflash]'"
MAX_DATAFLASH_BYTES = 4 * 2**30
_HEAD = b"\xa3\x95\x80"
_DEG = math.pi / 180.0
_NUMPY = {"b": "<i1", "B": "<u1", "h": "<i2", "H": "<u2", "i": "<i4", "I": "<u4", "q": "<i8",
          "Q": "<u8", "f": "<f4", "d": "<f8", "e": "<f2"}

#: channel -> (message, field, scale, offset): value = scale * field + offset in SI units.
DEFAULT_MESSAGES: dict[str, tuple[str, str, float, float]] = {
    "ax": ("IMU", "AccX", 1.0, 0.0), "ay": ("IMU", "AccY", 1.0, 0.0),
    "az": ("IMU", "AccZ", 1.0, 0.0), "p": ("IMU", "GyrX", 1.0, 0.0),
    "q": ("IMU", "GyrY", 1.0, 0.0), "r": ("IMU", "GyrZ", 1.0, 0.0),
    "phi": ("ATT", "Roll", _DEG, 0.0), "theta": ("ATT", "Pitch", _DEG, 0.0),
    "psi": ("ATT", "Yaw", _DEG, 0.0),
    "pdyn": ("ARSP", "DiffPress", 1.0, 0.0), "vias": ("ARSP", "Airspeed", 1.0, 0.0),
    "pst": ("BARO", "Press", 1.0, 0.0), "oat": ("BARO", "Temp", 1.0, 273.15),
}
_GPS_CHANNELS = ("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd", "gps_time",
                 "gps_lat_deg", "gps_lon_deg", "gps_alt", "gps_utc")
GPS_EPOCH_UNIX = 315964800.0
"""The GPS epoch, 1980-01-06 00:00 UTC, in seconds since 1970-01-01 UTC."""
GPS_LEAP_SECONDS = 18.0
"""GPS time minus UTC [s] since 2017-01-01 (no leap second announced since)."""


class _Messages:
    """The messages of one log by (name, instance): columns of numbers, and their formats."""

    def __init__(self, path: Path, wanted: set[str]) -> None:
        self.path = path
        try:
            from pymavlink import DFReader
        except ImportError:
            raise ValueError(f"file {path}: reading a DataFlash log needs pymavlink "
                             f"({EXTRA})") from None
        check_size(path, "DataFlash log", MAX_DATAFLASH_BYTES)
        with open(path, "rb") as fh:
            if fh.read(3) != _HEAD:
                raise ValueError(f"file {path}: is not an ArduPilot DataFlash log (it does not "
                                 f"start with a FMT message, bytes A3 95 80)")
        self.fields: dict[str, list[str]] = {}
        self.kinds: dict[str, str] = {}
        self.data: dict[tuple[str, int], dict[str, NDArray]] = {}
        chatter = io.StringIO()
        try:
            with contextlib.redirect_stdout(chatter), contextlib.redirect_stderr(chatter), \
                    contextlib.ExitStack() as stack:
                log = DFReader.DFReader_binary.__new__(DFReader.DFReader_binary)
                stack.callback(_close, log)          # also when its __init__ fails half-way
                with _quiet_fds():       # its C indexer prints each bad byte of a corrupt log
                    log.__init__(str(path))
                for fmt in log.formats.values():
                    self.fields[fmt.name] = list(fmt.columns)
                    self.kinds[fmt.name] = fmt.format
                raw = np.frombuffer(log.data_map, dtype=np.uint8)
                for tid, fmt in log.formats.items():
                    if fmt.name in wanted and fmt.name != "FMT" and log.counts[tid]:
                        self._unpack(fmt, np.asarray(log.offsets[tid], dtype=np.int64), raw)
                del raw
        except ValueError:
            raise
        except Exception as exc:             # struct.error, KeyError ... for a bad file
            raise ValueError(f"file {path}: cannot be read as a DataFlash log "
                             f"({type(exc).__name__}: {exc})") from None

    def _unpack(self, fmt: Any, offsets: NDArray, raw: NDArray) -> None:
        """The messages of one format at `offsets` (DFReader's index), unpacked at once with
        the multipliers DFReader applies (centi-, 1e-7 units)."""
        codes = re.findall(r"(\d*)([a-zA-Z?])", fmt.msg_struct.lstrip("<"))
        dtype = np.dtype([(f"f{j}", f"S{n}") if c == "s" else
                          (f"f{j}", _NUMPY[c], (int(n),)) if n else (f"f{j}", _NUMPY[c])
                          for j, (n, c) in enumerate(codes)])
        size = dtype.itemsize
        offsets = offsets[offsets + 3 + size <= raw.size]   # a message cut off at the end
        if size == 0 or offsets.size == 0:
            return
        rows = raw[(offsets + 3)[:, None] + np.arange(size)].reshape(-1).view(dtype)
        cols = list(fmt.columns)
        arrays: dict[str, NDArray] = {}
        for j, (col, mult) in enumerate(zip(cols, fmt.msg_mults, strict=False)):
            if dtype[j].kind == "S" or dtype[j].shape:     # text, and int16[32] arrays
                continue
            x = rows[f"f{j}"].astype(np.float64)
            arrays[col] = x / (1.0 / mult) if mult is not None and 0.0 < mult < 1.0 else (
                x if mult is None else x * mult)
        inst = arrays.get("I")
        for i in np.unique(inst) if inst is not None else [0]:
            sel = slice(None) if inst is None else inst == i
            self.data[(fmt.name, int(i))] = {k: v[sel] for k, v in arrays.items()}

    def names(self) -> list[str]:
        return sorted({k[0] for k in self.data})

    def has(self, msg: str, field: str, instance: int = 0) -> bool:
        d = self.data.get((msg, instance))
        return d is not None and field in d and "TimeUS" in d

    def field(self, msg: str, field: str, instance: int = 0, why: str = "") -> NDArray:
        d = self.data.get((msg, instance))
        if d is None:
            have = sorted(k[1] for k in self.data if k[0] == msg)
            if have:
                raise ValueError(f"file {self.path}: message {msg!r} has no instance "
                                 f"{instance}{why} (instances: {', '.join(map(str, have))})")
            known = msg in self.fields
            close = difflib.get_close_matches(msg, list(self.fields), n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close and not known else ""
            raise ValueError(f"file {self.path}: message {msg!r} is "
                             f"{'defined but never logged' if known else 'not in the log'}"
                             f"{why}{hint} (messages logged: {', '.join(self.names()) or 'none'})")
        if "TimeUS" not in d:
            raise ValueError(f"file {self.path}: message {msg!r} has no field 'TimeUS'{why}; "
                             f"only logs with microsecond stamps (ArduPilot 3.3 and later) are "
                             f"read")
        if field not in d:
            fields = self.fields.get(msg, list(d))
            close = difflib.get_close_matches(field, fields, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"file {self.path}: message {msg!r} has no field {field!r}{why}"
                             f"{hint} (fields: {', '.join(fields)})")
        return d[field]

    def times(self, msg: str, instance: int = 0) -> NDArray:
        return self.field(msg, "TimeUS", instance) * 1e-6

    def is_float(self, msg: str, field: str) -> bool:
        j = self.fields[msg].index(field)
        return self.kinds[msg][j] in "fdgcCeEL"


def _close(log: Any) -> None:
    """Close what a DFReader_binary opened, however far its construction got."""
    for name in ("data_map", "filehandle"):
        obj = getattr(log, name, None)
        if obj is not None:
            with contextlib.suppress(Exception):
                obj.close()


@contextlib.contextmanager
def _quiet_fds() -> Iterator[None]:
    """Standard output and error of C code (file descriptors 1, 2) to nowhere meanwhile."""
    saved = []
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        with open(os.devnull, "wb") as null:
            for fd in (1, 2):
                saved.append((fd, os.dup(fd)))
                os.dup2(null.fileno(), fd)
    except (OSError, ValueError, AttributeError):     # no such descriptors: nothing to quiet
        pass
    try:
        yield
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)


def read_dataflash(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns of a DataFlash log on the IMU's time base (see the module's docstring); none
    are addressed by number. Values a damaged file makes non-finite are left for the reader's
    checks to name."""
    with np.errstate(all="ignore"):
        return _read_dataflash(path, cmap)


def _read_dataflash(path: Path, cmap: ChannelMap
                    ) -> tuple[list[tuple[str | None, Any]], int]:
    mapped: dict[str, tuple[str, int, str]] = {}
    for ch, spec in cmap.entries.items():
        where = f"file {path}: {cmap.source}: {ch}"
        if ch == "t":
            raise ValueError(f"{where}: the time of a DataFlash log is the IMU's (IMU.TimeUS, "
                             f"microseconds); t cannot be mapped")
        if isinstance(spec.column, int):
            raise ValueError(f"{where}: a DataFlash log has named fields; map it by "
                             f"\"MESSAGE.Field\", not by column number {spec.column}")
        try:
            mapped[ch] = parse_field(spec.column, where)
        except ValueError:
            raise ValueError(f"{where}: in a DataFlash log a column is \"MESSAGE.Field\" (or "
                             f"\"MESSAGE[1].Field\" for instance 1), e.g. \"ARSP.Temp\"; got "
                             f"{spec.column!r}") from None
    wanted = {"IMU", "GPS", *(m[0] for m in DEFAULT_MESSAGES.values()),
              *(m[0] for m in mapped.values())}
    log = _Messages(path, wanted)
    t = log.field("IMU", "TimeUS", why=" (the IMU: its samples are the time base)") * 1e-6
    spans: list[tuple[float, float, str]] = []
    raw: dict[str, NDArray] = {}
    for ch, (msg, fld, scale, offset) in DEFAULT_MESSAGES.items():
        if ch in cmap or not log.has(msg, fld):
            continue
        ts = log.times(msg)
        x = log.field(msg, fld)
        if ch == "psi":
            x = continuous_heading(x * _DEG) / _DEG
        raw[ch] = scale * (x if msg == "IMU" else interpolate_onto(t, ts, x)) + offset
        if msg != "IMU":
            spans.append((ts.min(), ts.max(), msg))
    if log.has("GPS", "Lat") and any(c not in cmap for c in _GPS_CHANNELS):
        raw.update({k: v for k, v in _gps(log, t, spans).items() if k not in cmap})
    for ch, (msg, inst, fld) in mapped.items():
        why = f" ({cmap.source}: {ch} = \"{cmap[ch].column}\")"
        x = log.field(msg, fld, inst, why)
        ts = log.times(msg, inst)
        held = msg == "GPS" or not log.is_float(msg, fld)
        raw[str(cmap[ch].column)] = (hold_onto if held else interpolate_onto)(t, ts, x)
        spans.append((ts.min(), np.inf if held else ts.max(), msg))
    return common_span(path, t, raw, spans, "messages used share no time with the IMU's (IMU")


def _gps(log: _Messages, t: NDArray, spans: list[tuple[float, float, str]]
         ) -> dict[str, NDArray]:
    """GPS channels held from each 3-D fix (``Status`` >= 3)."""
    d = log.data[("GPS", 0)]
    ts = log.times("GPS")
    lat, lon = log.field("GPS", "Lat"), log.field("GPS", "Lng")
    alt = log.field("GPS", "Alt")
    ok = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt)
    if "Status" in d:
        ok &= d["Status"] >= 3
    if not ok.any():             # a log on the bench: no GPS channels, as without GPS
        return {}
    ts, lat, lon, alt = ts[ok], lat[ok], lon[ok], alt[ok]
    n, e, down = local_ned(lat, lon, alt, lat[0], lon[0], alt[0])
    src = {"gps_n": n, "gps_e": e, "gps_d": down, "gps_time": ts, "gps_lat_deg": lat,
           "gps_lon_deg": lon, "gps_alt": alt}
    if "Spd" in d and "GCrs" in d:
        spd, crs = d["Spd"][ok], d["GCrs"][ok] * _DEG
        src["gps_vn"], src["gps_ve"] = spd * np.cos(crs), spd * np.sin(crs)
    if "VZ" in d:
        src["gps_vd"] = d["VZ"][ok]
    if "GWk" in d and "GMS" in d and np.all(d["GWk"][ok] > 0):
        src["gps_utc"] = (GPS_EPOCH_UNIX + 604800.0 * d["GWk"][ok] + 1e-3 * d["GMS"][ok]
                          - GPS_LEAP_SECONDS)
    spans.append((ts[0], np.inf, "GPS"))
    return {k: hold_onto(t, ts, v) for k, v in src.items()}

"""Flight data from PX4 ULog files (``.ulg``), read with pyulog (the ``ulog`` extra).

The topics a PX4 autopilot logs become our channels, in SI units, on **one time base: the
IMU's** (``sensor_combined``, ``t`` = its ``timestamp`` in seconds since the autopilot booted;
ULog stamps are microseconds). The other topics are put on it so that the original sample
times are not lost:

* continuous signals of the slower topics (attitude, airspeed, barometer) are interpolated
  linearly in time onto the IMU's samples (the attitude as Euler angles, the heading
  unwrapped), each from its own sample time (``timestamp_sample`` where the topic has it);
* the GPS is **not** smeared: each fix is held until the next, and the column ``gps_time``
  gives the log time of the fix each sample holds, as our CSV files do (see
  :func:`flowangles.windbox.airdata_navigation.gps_fixes`). Samples without a 3-D fix (``fix_type``
  < 3) are left out; a log with none has no GPS channels.

Only the span where every topic used has data is kept (the IMU's samples from the first fix,
and within the first and last samples of the interpolated topics).

Default channels (the first alternative present in the log is used; a channel whose topics are
all absent is left out, and an analysis that needs it says so):

========================  ======================================================================
channel                   topic.field
========================  ======================================================================
``ax``, ``ay``, ``az``    ``sensor_combined.accelerometer_m_s2[0..2]`` (at ``timestamp +
                          accelerometer_timestamp_relative``, interpolated onto ``timestamp``
                          where they differ; samples PX4 marks invalid skipped); FRD body axes
                          as ours, a level aircraft at rest reads ``az = -9.81``
``p``, ``q``, ``r``       ``sensor_combined.gyro_rad[0..2]``
``phi``, ``theta``,       ``vehicle_attitude.q`` (Hamilton quaternion w, x, y, z, body FRD to NED),
``psi``                   as Z-Y-X Euler angles
``vtas``                  ``airspeed.true_airspeed_m_s``, ``airspeed_validated.true_airspeed_m_s``
``pdyn``                  the pitot's differential pressure ``differential_pressure.
                          differential_pressure_pa`` (or ``..._filtered_pa``, or
                          ``airspeed.differential_pressure_filtered_pa`` of older PX4)
``pst``                   ``vehicle_air_data.baro_pressure_pa``, ``sensor_baro.pressure``
``oat``                   ``vehicle_air_data.ambient_temperature`` (``baro_temp_celcius`` of
                          older PX4), ``sensor_baro.temperature`` [degC]: the temperature PX4
                          itself uses for the air density; none where PX4 says it is its
                          default 15 degC (``temperature_source`` 0 throughout); a barometer's
                          is that of the board, so map a true outside-air sensor where fitted
``gps_n``, ``gps_e``,     ``vehicle_gps_position``, else ``sensor_gps``: ``lat``, ``lon``, ``alt``
``gps_d``                 (1e-7 deg, mm) or ``latitude_deg``, ``longitude_deg``,
                          ``altitude_msl_m``: north and east in the plane tangent to the WGS-84
                          ellipsoid at the first fix, down as the altitude below the first fix's
``gps_vn``, ``gps_ve``,   ``vel_n_m_s``, ``vel_e_m_s``, ``vel_d_m_s`` of the same topic
``gps_vd``
========================  ======================================================================

Extra columns: ``gps_time`` [s, log clock], ``gps_lat_deg``, ``gps_lon_deg``, ``gps_alt``
[m above mean sea level] and ``gps_utc`` (the fix's ``time_utc_usec`` as seconds since
1970-01-01 UTC, where the receiver gives it: ``gps_utc - gps_time`` is the log clock's offset
to UTC) of the fix held, ``vias`` (indicated airspeed [m/s],
``airspeed.indicated_airspeed_m_s`` or ``airspeed_validated.indicated_airspeed_m_s``) and
``vcas`` (``airspeed_validated.calibrated_airspeed_m_s``).

A ``[channels]`` map in ``campaign.toml`` selects other fields by ``"topic.field"``, or
``"topic[i].field"`` for instance ``i`` of a topic logged several times (instance 0 by
default); the ``unit`` is that of the field as logged::

    [channels]
    vtas = { column = "airspeed_validated.true_airspeed_m_s" }
    oat = { column = "differential_pressure.temperature", unit = "degC" }
    pst = { column = "sensor_baro[1].pressure", unit = "Pa" }
    throttle = "actuator_controls_0.control[3]"

A mapped float field of a non-GPS topic is interpolated like the defaults; an integer or
boolean field, and every field of a GPS topic, is held from its last sample. A mapped topic,
instance or field that the log lacks is a ValueError naming the file, the topic and the field
(with the topics or fields the log has).
"""

from __future__ import annotations

import contextlib
import difflib
import io
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from flyby.io.channelmap import ChannelMap
from flyby.io.input_limits import check_size

__all__ = ["DEFAULT_TOPICS", "ULOG_SUFFIXES", "common_span", "continuous_heading", "hold_onto",
           "interpolate_onto", "local_ned", "parse_field", "read_ulog"]

ULOG_SUFFIXES = (".ulg",)
EXTRA = "pip install 'airdata-calibration[ulog]'"
MAX_ULOG_BYTES = 4 * 2**30
_MAGIC = b"ULog\x01\x12\x35"
IMU = "sensor_combined"
_RELATIVE_TIMESTAMP_INVALID = 2147483647   # sensor_combined: the accelerometer sample is invalid
ATTITUDE = "vehicle_attitude"
GPS_TOPICS = ("vehicle_gps_position", "sensor_gps")

#: channel -> alternatives (topic, field, scale, offset), the first present in the log used;
#: value = scale * field + offset in the channel's SI unit (extras: as named).
DEFAULT_TOPICS: dict[str, tuple[tuple[str, str, float, float], ...]] = {
    "vtas": (("airspeed", "true_airspeed_m_s", 1.0, 0.0),
             ("airspeed_validated", "true_airspeed_m_s", 1.0, 0.0)),
    "pdyn": (("differential_pressure", "differential_pressure_pa", 1.0, 0.0),
             ("differential_pressure", "differential_pressure_filtered_pa", 1.0, 0.0),
             ("airspeed", "differential_pressure_filtered_pa", 1.0, 0.0)),
    "pst": (("vehicle_air_data", "baro_pressure_pa", 1.0, 0.0),
            ("sensor_baro", "pressure", 1.0, 0.0)),
    "oat": (("vehicle_air_data", "ambient_temperature", 1.0, 273.15),
            ("vehicle_air_data", "baro_temp_celcius", 1.0, 273.15),
            ("sensor_baro", "temperature", 1.0, 273.15)),
    "vias": (("airspeed", "indicated_airspeed_m_s", 1.0, 0.0),
             ("airspeed_validated", "indicated_airspeed_m_s", 1.0, 0.0)),
    "vcas": (("airspeed_validated", "calibrated_airspeed_m_s", 1.0, 0.0),),
}
_IMU_FIELDS = {"ax": "accelerometer_m_s2[0]", "ay": "accelerometer_m_s2[1]",
               "az": "accelerometer_m_s2[2]", "p": "gyro_rad[0]", "q": "gyro_rad[1]",
               "r": "gyro_rad[2]"}
_EULER = ("phi", "theta", "psi")
_GPS_CHANNELS = ("gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd", "gps_time",
                 "gps_lat_deg", "gps_lon_deg", "gps_alt", "gps_utc")
_FIELD = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?\.(.+)$")

# WGS-84
_A = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)


def parse_field(column: Any, where: str) -> tuple[str, int, str]:
    """``"topic.field"`` or ``"topic[i].field"`` -> (topic, instance, field)."""
    m = _FIELD.match(column.strip()) if isinstance(column, str) else None
    if m is None:
        raise ValueError(f"{where}: in a ULog file a column is \"topic.field\" (or "
                         f"\"topic[1].field\" for instance 1), e.g. "
                         f"\"airspeed.true_airspeed_m_s\"; got {column!r}")
    return m.group(1), int(m.group(2) or 0), m.group(3)


def local_ned(lat_deg: NDArray, lon_deg: NDArray, alt: NDArray, lat0_deg: float,
              lon0_deg: float, alt0: float) -> tuple[NDArray, NDArray, NDArray]:
    """North, east [m] in the plane tangent to the WGS-84 ellipsoid at (lat0, lon0, alt0) of
    each point taken at the altitude alt0, and down [m] as ``alt0 - alt`` (the flat-earth
    NED of our kinematics: the height is the altitude, not the drop of the tangent plane).

    Examples
    --------
    >>> n, e, d = local_ned(np.array([45.01]), np.array([45.0]), np.array([90.0]), 45.0,
    ...                     45.0, 100.0)
    >>> round(float(n[0]), 1), abs(round(float(e[0]), 1)), float(d[0])  # 0.01 deg latitude
    (1111.3, 0.0, 10.0)
    """
    def ecef(lat, lon, h):
        la, lo = np.radians(lat), np.radians(lon)
        n = _A / np.sqrt(1.0 - _E2 * np.sin(la) ** 2)
        return np.stack([(n + h) * np.cos(la) * np.cos(lo), (n + h) * np.cos(la) * np.sin(lo),
                         (n * (1.0 - _E2) + h) * np.sin(la)])

    lat = np.asarray(lat_deg, dtype=float)
    lon = np.asarray(lon_deg, dtype=float)
    h = np.asarray(alt, dtype=float)
    dx = ecef(lat, lon, np.full_like(lat, alt0)) - ecef(np.float64(lat0_deg),
                                                        np.float64(lon0_deg),
                                                        np.float64(alt0))[:, None]
    la, lo = math.radians(lat0_deg), math.radians(lon0_deg)
    north = (-math.sin(la) * math.cos(lo) * dx[0] - math.sin(la) * math.sin(lo) * dx[1]
             + math.cos(la) * dx[2])
    east = -math.sin(lo) * dx[0] + math.cos(lo) * dx[1]
    return north, east, alt0 - h


def _euler(q: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """Z-Y-X Euler angles [rad] of Hamilton quaternions (w, x, y, z) body to NED."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    phi = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    theta = np.arcsin(np.clip(2.0 * (w * y - x * z), -1.0, 1.0))
    psi = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return phi, theta, continuous_heading(psi)


def continuous_heading(psi: NDArray) -> NDArray:
    """The heading [rad] unwrapped, as our recorders write it, about the first sample's value
    in (-pi, pi]; wrapped to (-pi, pi] only where it would leave +/-2 pi (beyond what the
    flight-data reader accepts)."""
    psi = np.asarray(psi, dtype=float)
    psi = np.unwrap(np.mod(psi + math.pi, 2.0 * math.pi) - math.pi)
    if psi.size and np.max(np.abs(psi)) > 2.0 * math.pi:
        psi = np.mod(psi + math.pi, 2.0 * math.pi) - math.pi
    return psi


class _Log:
    """The topics of one ULog file, with messages that name the file, topic and field."""

    def __init__(self, path: Path, data_list: Sequence[Any], corrupt: str = "") -> None:
        self.path = path
        self.topics: dict[tuple[str, int], Any] = {(d.name, d.multi_id): d for d in data_list}
        self.corrupt = corrupt

    def names(self) -> list[str]:
        return sorted({k[0] for k in self.topics})

    def has(self, topic: str, field: str | None = None, instance: int = 0) -> bool:
        d = self.topics.get((topic, instance))
        return d is not None and (field is None or field in d.data) and \
            "timestamp" in d.data and d.data["timestamp"].size > 0

    def topic(self, topic: str, instance: int = 0, why: str = "") -> Any:
        d = self.topics.get((topic, instance))
        if d is None and not self.topics:
            why_not = (f"pyulog found it corrupt: {self.corrupt}" if self.corrupt else
                       "it ends before any data message, or holds none of the topics read")
            raise ValueError(f"file {self.path}: holds no logged data ({why_not}); topic "
                             f"{topic!r} is needed{why}")
        if d is None:
            have = sorted(k[1] for k in self.topics if k[0] == topic)
            if have:
                raise ValueError(f"file {self.path}: topic {topic!r} has no instance "
                                 f"{instance}{why} (instances: "
                                 f"{', '.join(map(str, have))})")
            close = difflib.get_close_matches(topic, self.names(), n=1, cutoff=0.7)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"file {self.path}: topic {topic!r} is not in the log{why}"
                             f"{hint} (topics: {', '.join(self.names()) or 'none'})")
        if "timestamp" not in d.data:
            raise ValueError(f"file {self.path}: topic {topic!r} has no field 'timestamp'{why} "
                             f"(its format in the log is damaged, or not PX4's)")
        if d.data["timestamp"].size == 0:
            raise ValueError(f"file {self.path}: topic {topic!r} has no samples{why}")
        return d

    def field(self, topic: str, field: str, instance: int = 0, why: str = "") -> NDArray:
        d = self.topic(topic, instance, why)
        if field not in d.data:
            fields = [k for k in d.data if not k.startswith("_padding")]
            close = difflib.get_close_matches(field, fields, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise ValueError(f"file {self.path}: topic {topic!r} has no field {field!r}"
                             f"{why}{hint} (fields: {', '.join(fields)})")
        return d.data[field]

    def times(self, topic: str, instance: int = 0) -> NDArray:
        """Sample times [s]: ``timestamp_sample`` where the topic has it, else ``timestamp``."""
        d = self.topic(topic, instance)
        ts = d.data.get("timestamp_sample")
        if ts is None or not np.all(ts > 0):
            ts = d.data["timestamp"]
        return np.asarray(ts, dtype=np.float64) * 1e-6


def _increasing(t: NDArray, x: NDArray) -> tuple[NDArray, NDArray]:
    """Samples in time order, repeated stamps dropped (for interpolation)."""
    order = np.argsort(t, kind="stable")
    t, x = t[order], x[order]
    keep = np.concatenate([[True], np.diff(t) > 0])
    return t[keep], x[keep]


def common_span(path, t: NDArray, raw: dict[str, NDArray],
                spans: list[tuple[float, float, str]], what: str
                ) -> tuple[list[tuple[str | None, Any]], int]:
    """The columns (``t`` first) on the part of the IMU's time base that every topic or
    message used covers (``spans``: first and last time of each, ``inf`` for a held one);
    none in common is refused naming each span (`what` begins the message)."""
    keep = np.ones(t.size, dtype=bool)
    for lo, hi, _ in spans:
        keep &= (t >= lo) & (t <= hi)
    if not keep.any():
        desc = "; ".join(f"{name}: t = {lo:.6g} to {hi:.6g} s" for lo, hi, name in spans)
        raise ValueError(f"file {path}: the {what}: t = {t[0]:.6g} to {t[-1]:.6g} s; {desc})")
    columns: list[tuple[str | None, Any]] = [("t", t[keep])]
    columns += [(k, v[keep]) for k, v in raw.items()]
    return columns, 0


def interpolate_onto(t: NDArray, ts: NDArray, x: NDArray) -> NDArray:
    """Samples `x` taken at `ts` [s], linearly interpolated at the times `t` [s]."""
    ts, x = _increasing(ts, np.asarray(x, dtype=float))
    return np.interp(t, ts, x)


def hold_onto(t: NDArray, ts: NDArray, x: NDArray) -> NDArray:
    """Samples `x` taken at `ts` [s], each held until the next, at the times `t` [s] (NaN
    before the first)."""
    ts, x = _increasing(ts, np.asarray(x, dtype=float))
    i = np.searchsorted(ts, t, side="right") - 1
    out = x[np.clip(i, 0, None)]
    return np.where(i >= 0, out, np.nan)


def _load(path: Path, topics: Sequence[str]) -> tuple[list[Any], str]:
    try:
        import pyulog
    except ImportError:
        raise ValueError(f"file {path}: reading a ULog file needs pyulog ({EXTRA})") from None
    check_size(path, "ULog file", MAX_ULOG_BYTES)
    with open(path, "rb") as fh:
        head = fh.read(16)
    if head[:7] != _MAGIC or len(head) < 16:
        raise ValueError(f"file {path}: is not a ULog file (it does not start with the ULog "
                         f"header bytes 'ULog' 01 12 35)")
    chatter = io.StringIO()
    try:   # the file opened here, so that it is closed also when pyulog raises
        with open(path, "rb") as fh, contextlib.redirect_stdout(chatter):   # pyulog prints
            log = pyulog.ULog(fh, message_name_filter_list=list(topics),
                              disable_str_exceptions=True)
    except Exception as exc:                 # ULogException, struct.error ... for a bad file
        raise ValueError(f"file {path}: cannot be read as a ULog file "
                         f"({type(exc).__name__}: {exc})") from None
    said = [ln.strip() for ln in chatter.getvalue().splitlines() if ln.strip()]
    corrupt = (said[0] if said else "corruption detected") if log.file_corruption else ""
    return log.data_list, corrupt


def read_ulog(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    """Columns of a ULog file on the IMU's time base (see the module's docstring); none are
    addressed by number. Values a damaged file makes non-finite are left for the reader's
    checks to name."""
    with np.errstate(all="ignore"):
        return _read_ulog(path, cmap)


def _read_ulog(path: Path, cmap: ChannelMap) -> tuple[list[tuple[str | None, Any]], int]:
    mapped: dict[str, tuple[str, int, str]] = {}
    for ch, spec in cmap.entries.items():
        where = f"file {path}: {cmap.source}: {ch}"
        if ch == "t":
            raise ValueError(f"{where}: the time of a ULog file is the IMU's ({IMU}."
                             f"timestamp, microseconds); t cannot be mapped")
        if isinstance(spec.column, int):
            raise ValueError(f"{where}: a ULog file has named fields; map it by "
                             f"\"topic.field\", not by column number {spec.column}")
        mapped[ch] = parse_field(spec.column, where)
    wanted = {IMU, ATTITUDE, *GPS_TOPICS, *(a[0] for alts in DEFAULT_TOPICS.values()
                                           for a in alts), *(m[0] for m in mapped.values())}
    log = _Log(path, *_load(path, sorted(wanted)))

    imu = log.topic(IMU, why=" (the IMU: its samples are the time base)")
    t = np.asarray(imu.data["timestamp"], dtype=np.float64) * 1e-6
    spans: list[tuple[float, float, str]] = []   # (first, last) time of each topic used
    raw: dict[str, NDArray] = {}
    if any(c not in cmap for c in _IMU_FIELDS):
        rel = np.asarray(imu.data.get("accelerometer_timestamp_relative", np.zeros(t.size)),
                         dtype=np.float64)
        ok = np.isfinite(rel) & (rel != _RELATIVE_TIMESTAMP_INVALID)   # PX4: sample invalid
        rel = np.where(ok, rel, 0.0)
        if not ok.any():
            raise ValueError(f"file {path}: topic {IMU!r} field "
                             f"'accelerometer_timestamp_relative' marks every accelerometer "
                             f"sample invalid ({_RELATIVE_TIMESTAMP_INVALID})")
        acc_t = t + 1e-6 * rel
        moved = not ok.all() or np.any(rel[ok] != 0)
        for ch, fld in _IMU_FIELDS.items():
            if ch in cmap:
                continue
            x = log.field(IMU, fld, why=f" (channel {ch})")
            raw[ch] = (interpolate_onto(t, acc_t[ok], x[ok]) if moved and ch.startswith("a")
                       else np.asarray(x, dtype=float))

    if log.has(ATTITUDE, "q[0]") and any(c not in cmap for c in _EULER):
        ts = log.times(ATTITUDE)
        q = np.stack([log.field(ATTITUDE, f"q[{i}]") for i in range(4)], axis=1).astype(float)
        ts, q = _increasing(ts, q)
        for ch, x in zip(_EULER, _euler(q), strict=True):
            if ch not in cmap:
                raw[ch] = np.interp(t, ts, x)
        spans.append((ts[0], ts[-1], ATTITUDE))

    for ch, alts in DEFAULT_TOPICS.items():
        if ch in cmap:
            continue
        for topic, fld, scale, offset in alts:
            if ch == "oat" and log.has(topic, "temperature_source") and not np.any(
                    log.field(topic, "temperature_source")):
                break            # PX4's default 15 degC, not a measurement: no oat
            if log.has(topic, fld):
                ts = log.times(topic)
                raw[ch] = scale * interpolate_onto(t, ts, log.field(topic, fld)) + offset
                spans.append((ts.min(), ts.max(), topic))
                break

    gps = next((g for g in GPS_TOPICS if log.has(g)), None)
    if gps is not None and any(c not in cmap for c in _GPS_CHANNELS):
        raw.update({k: v for k, v in _gps(log, gps, t, spans).items() if k not in cmap})

    for ch, (topic, inst, fld) in mapped.items():
        why = f" ({cmap.source}: {ch} = \"{cmap[ch].column}\")"
        x = log.field(topic, fld, inst, why)
        ts = log.times(topic, inst)
        held = topic in GPS_TOPICS or x.dtype.kind != "f"
        raw[str(cmap[ch].column)] = (hold_onto if held else interpolate_onto)(t, ts, x)
        spans.append((ts.min(), np.inf if held else ts.max(), topic))

    return common_span(path, t, raw, spans, f"topics used share no time with the IMU's ({IMU}")


def _gps(log: _Log, topic: str, t: NDArray, spans: list[tuple[float, float, str]]
         ) -> dict[str, NDArray]:
    """GPS channels held from each 3-D fix, with ``gps_time`` and the geodetic position."""
    d = log.topic(topic).data
    if "latitude_deg" in d:
        lat = np.asarray(d["latitude_deg"], float)
        lon = np.asarray(log.field(topic, "longitude_deg"), float)
        alt = np.asarray(log.field(topic, "altitude_msl_m"), float)
    else:
        lat = np.asarray(log.field(topic, "lat", why=" (or latitude_deg)"), float) * 1e-7
        lon = np.asarray(log.field(topic, "lon", why=" (or longitude_deg)"), float) * 1e-7
        alt = np.asarray(log.field(topic, "alt", why=" (or altitude_msl_m)"), float) * 1e-3
    ts = log.times(topic)
    ok = np.isfinite(lat) & np.isfinite(lon) & np.isfinite(alt)
    if "fix_type" in d:
        ok &= np.asarray(d["fix_type"]) >= 3
    if not ok.any():             # a log on the bench: no GPS channels, as without the topic
        return {}
    ts, lat, lon, alt = ts[ok], lat[ok], lon[ok], alt[ok]
    n, e, down = local_ned(lat, lon, alt, lat[0], lon[0], alt[0])
    src = {"gps_n": n, "gps_e": e, "gps_d": down, "gps_time": ts, "gps_lat_deg": lat,
           "gps_lon_deg": lon, "gps_alt": alt}
    for ch, fld in (("gps_vn", "vel_n_m_s"), ("gps_ve", "vel_e_m_s"), ("gps_vd", "vel_d_m_s")):
        if fld in d:
            src[ch] = np.asarray(d[fld], float)[ok]
    utc = np.asarray(d.get("time_utc_usec", np.zeros(ok.size)), dtype=float)[ok]
    if np.all(utc > 0):
        src["gps_utc"] = utc * 1e-6
    spans.append((ts[0], np.inf, topic))
    return {k: hold_onto(t, ts, v) for k, v in src.items()}

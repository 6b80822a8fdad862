"""PX4 ULog flight data (flyby.io.ulog): logs written here from our simulator's channels, by a
small ULog writer that follows the documented format (header, flag bits 'B', formats 'F',
subscriptions 'A', data 'D'; https://docs.px4.io/main/en/dev_log/ulog_file_format.html), and
the sample log pyulog's repository carries (tests/data/ulog/sample_log_small.ulg)."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pyulog")

from autopilot_logs import ORIGIN, damaged_read_outcomes, geodetic  # noqa: E402

from flowangles.simulation.simulator import ManeuverSpec, SimulationConfig, simulate_maneuvers  # noqa: E402
from flyby.io.flightdata import read_flight_data  # noqa: E402
from flyby.io.ulog import local_ned  # noqa: E402

SAMPLE = Path(__file__).parent / "data" / "ulog" / "sample_log_small.ulg"
UTC_US = 1_766_400_000_000_000   # the log clock's offset to UTC [us]: 2025-12-22 10:40
BOOT_US = 123_456_000          # the simulator's t = 0 on the autopilot's clock [us]
_CODES = {"int8_t": "b", "uint8_t": "B", "int16_t": "h", "uint16_t": "H", "int32_t": "i",
          "uint32_t": "I", "int64_t": "q", "uint64_t": "Q", "float": "f", "double": "d",
          "bool": "?"}


class ULogWriter:
    """Topics (name, [(type, field, count)]) and their samples, as a ULog file's bytes."""

    def __init__(self) -> None:
        self.topics: dict[str, tuple[int, list[tuple[str, str, int]]]] = {}
        self.samples: list[tuple[int, int, bytes]] = []

    def topic(self, name: str, fields: list[tuple[str, str, int]]) -> None:
        self.topics[name] = (len(self.topics), fields)

    def add(self, name: str, timestamp: int, **values) -> None:
        msg_id, fields = self.topics[name]
        payload = struct.pack("<HQ", msg_id, timestamp)
        for typ, fld, count in fields[1:]:
            v = values.get(fld, [0] * count if count else 0)
            v = list(v) if count else [v]
            payload += struct.pack("<" + _CODES[typ] * len(v), *v)
        self.samples.append((timestamp, len(self.samples), payload))

    def write(self, path: Path) -> Path:
        def msg(kind: str, payload: bytes) -> bytes:
            return struct.pack("<HB", len(payload), ord(kind)) + payload

        out = b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", BOOT_US - 10_000)
        out += msg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
        for name, (_, fields) in self.topics.items():
            spec = "".join(f"{t}{f'[{c}]' if c else ''} {f};" for t, f, c in fields)
            out += msg("F", f"{name}:{spec}".encode())
        for name, (msg_id, _) in self.topics.items():
            out += msg("A", struct.pack("<BH", 0, msg_id) + name.encode())
        out += b"".join(msg("D", payload) for _, _, payload in sorted(self.samples))
        path.write_bytes(out)
        return path


def quaternion(phi, theta, psi):
    """Hamilton quaternion (w, x, y, z) of Z-Y-X Euler angles, body to NED."""
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cp, sp = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack([cf * ct * cp + sf * st * sp, sf * ct * cp - cf * st * sp,
                     cf * st * cp + sf * ct * sp, cf * ct * sp - sf * st * cp], axis=1)


def test_local_ned_against_the_published_lengths_of_a_degree():
    # at 45 deg a degree of latitude is 111132.95 m, of longitude 78846.8 m (WGS-84 tables)
    n, e, d = local_ned(np.array([45.01, 45.0]), np.array([45.0, 45.01]), np.array([0.0, 5.0]),
                        45.0, 45.0, 0.0)
    # the parallel curves away from the tangent plane: e^2 tan(lat) / (2 N), N = 6388838 m
    assert abs(n[0] - 1111.3295) < 0.02
    assert abs(n[1] - 788.468**2 / (2 * 6388838.3)) < 2e-4
    np.testing.assert_allclose(e, [0.0, 788.468], atol=0.02)
    np.testing.assert_allclose(d, [0.0, -5.0])


@pytest.fixture(scope="module")
def flight():
    spec = ManeuverSpec("dyn", "dynamic", 9000.0, 180.0, duration=20.0, heading_deg=350.0)
    (m, _), = simulate_maneuvers([spec], SimulationConfig(rate_hz=50.0, gps_all=True, seed=3))
    return m.channels


def us(t):
    return np.round(np.asarray(t) * 1e6).astype(np.int64) + BOOT_US


def write_log(path: Path, ch: dict, old_gps: bool = False, temperature_source: int = 2
              ) -> Path:
    """The simulated channels as PX4 topics at their rates: the IMU at 50 Hz, the attitude at
    25 Hz (odd samples, published 3 ms after the sample), the barometer at 25 Hz, airspeed
    and differential pressure at 10 Hz, the GPS at its 5 Hz fixes."""
    w = ULogWriter()
    w.topic("sensor_combined", [("uint64_t", "timestamp", 0), ("float", "gyro_rad", 3),
                                ("uint32_t", "gyro_integral_dt", 0),
                                ("int32_t", "accelerometer_timestamp_relative", 0),
                                ("float", "accelerometer_m_s2", 3),
                                ("uint32_t", "accelerometer_integral_dt", 0),
                                ("uint8_t", "accelerometer_clipping", 0)])
    w.topic("vehicle_attitude", [("uint64_t", "timestamp", 0),
                                 ("uint64_t", "timestamp_sample", 0), ("float", "q", 4),
                                 ("float", "delta_q_reset", 4),
                                 ("uint8_t", "quat_reset_counter", 0)])
    w.topic("airspeed", [("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                         ("float", "indicated_airspeed_m_s", 0),
                         ("float", "true_airspeed_m_s", 0),
                         ("float", "air_temperature_celsius", 0), ("float", "confidence", 0)])
    w.topic("differential_pressure", [("uint64_t", "timestamp", 0),
                                      ("uint64_t", "timestamp_sample", 0),
                                      ("uint32_t", "device_id", 0),
                                      ("float", "differential_pressure_pa", 0),
                                      ("float", "temperature", 0),
                                      ("uint32_t", "error_count", 0)])
    w.topic("vehicle_air_data", [("uint64_t", "timestamp", 0),
                                 ("uint64_t", "timestamp_sample", 0),
                                 ("uint32_t", "baro_device_id", 0),
                                 ("float", "baro_alt_meter", 0), ("float", "baro_pressure_pa", 0),
                                 ("float", "ambient_temperature", 0),
                                 ("uint8_t", "temperature_source", 0), ("float", "rho", 0),
                                 ("uint8_t", "calibration_count", 0)])
    gps = "vehicle_gps_position" if old_gps else "sensor_gps"
    pos = ([("int32_t", "lat", 0), ("int32_t", "lon", 0), ("int32_t", "alt", 0)] if old_gps
           else [("double", "latitude_deg", 0), ("double", "longitude_deg", 0),
                 ("double", "altitude_msl_m", 0)])
    w.topic(gps, [("uint64_t", "timestamp", 0), ("uint64_t", "timestamp_sample", 0),
                  ("uint32_t", "device_id", 0), *pos, ("float", "vel_n_m_s", 0),
                  ("float", "vel_e_m_s", 0), ("float", "vel_d_m_s", 0),
                  ("uint8_t", "fix_type", 0), ("bool", "vel_ned_valid", 0),
                  ("uint64_t", "time_utc_usec", 0)])
    t = ch["t"]
    ts = us(t)
    for i in range(t.size):
        w.add("sensor_combined", int(ts[i]), gyro_rad=[ch["p"][i], ch["q"][i], ch["r"][i]],
              accelerometer_m_s2=[ch["ax"][i], ch["ay"][i], ch["az"][i]],
              gyro_integral_dt=20000, accelerometer_integral_dt=20000)
    q = quaternion(ch["phi"], ch["theta"], ch["psi"])
    for i in range(1, t.size, 2):
        sign = -1.0 if i % 4 == 1 else 1.0        # q and -q are the same attitude
        w.add("vehicle_attitude", int(ts[i]) + 3000, timestamp_sample=int(ts[i]),
              q=sign * q[i])
    for i in range(0, t.size, 5):
        w.add("airspeed", int(ts[i]) + 1000, timestamp_sample=int(ts[i]),
              true_airspeed_m_s=ch["vtas"][i], indicated_airspeed_m_s=0.9 * ch["vtas"][i],
              air_temperature_celsius=ch["oat"][i] - 273.15 + 20.0, confidence=1.0)
        w.add("differential_pressure", int(ts[i]) + 1000, timestamp_sample=int(ts[i]),
              differential_pressure_pa=ch["pdyn"][i], temperature=35.0)
    for i in range(0, t.size, 2):
        w.add("vehicle_air_data", int(ts[i]) + 500, timestamp_sample=int(ts[i]),
              baro_pressure_pa=ch["pst"][i], ambient_temperature=ch["oat"][i] - 273.15,
              temperature_source=temperature_source,
              baro_alt_meter=ch["h"][i], calibration_count=i % 7)
    fixes = np.flatnonzero(np.r_[True, np.diff(ch["gps_time"]) > 0])
    n0, e0, d0 = (ch[k][0] for k in ("gps_n", "gps_e", "gps_d"))
    lat, lon, alt = geodetic(ch["gps_n"][fixes] - n0, ch["gps_e"][fixes] - e0,
                             ch["gps_d"][fixes] - d0, *ORIGIN)
    for j, i in enumerate(fixes):
        p = (dict(lat=int(round(lat[j] * 1e7)), lon=int(round(lon[j] * 1e7)),
                  alt=int(round(alt[j] * 1e3))) if old_gps else
             dict(latitude_deg=lat[j], longitude_deg=lon[j], altitude_msl_m=alt[j]))
        tg = int(us(ch["gps_time"][i]))
        w.add(gps, tg + 50_000, timestamp_sample=tg, fix_type=3, vel_ned_valid=True,
              time_utc_usec=UTC_US + tg,
              vel_n_m_s=ch["gps_vn"][i], vel_e_m_s=ch["gps_ve"][i], vel_d_m_s=ch["gps_vd"][i],
              **p)
    return w.write(path)


def f32(x):
    return np.asarray(x, dtype=np.float32).astype(float)


def test_simulated_log_reads_back_the_channels(tmp_path, flight):
    fd = read_flight_data(write_log(tmp_path / "sim.ulg", flight))
    t = flight["t"]
    # the attitude (odd samples) starts one IMU sample late and ends one early: the span
    # where every topic has data is kept
    idx = np.arange(1, t.size - 1)
    assert fd.n == idx.size
    np.testing.assert_allclose(fd.t, us(t[idx]) * 1e-6, rtol=0, atol=1e-9)
    for c in ("ax", "ay", "az", "p", "q", "r"):     # the time base: float32 of the values
        np.testing.assert_array_equal(fd[c], f32(flight[c][idx]), err_msg=c)
    assert fd.units["az"] == "m/s^2" and np.mean(fd["az"]) < -9.0   # FRD, level reads -g
    # at the attitude's own samples its float32 quaternion, between them interpolated
    own = idx % 2 == 1
    for c in ("phi", "theta", "psi"):
        np.testing.assert_allclose(fd[c][own], flight[c][idx[own]], atol=2e-6, err_msg=c)
        between = np.interp(t[idx], t[idx[own]], flight[c][idx[own]])
        np.testing.assert_allclose(fd[c], between, atol=2e-6, err_msg=c)
        np.testing.assert_allclose(fd[c], flight[c][idx], atol=5e-3, err_msg=c)  # noise
    assert np.all(fd["psi"] < -0.1)                        # heading near -10 deg, not wrapped
    for c, every in (("vtas", 5), ("pdyn", 5), ("pst", 2)):
        own = idx % every == 0
        at = np.arange(0, t.size, every)
        np.testing.assert_allclose(fd[c][own], f32(flight[c][idx[own]]), rtol=1e-12,
                                   err_msg=c)
        np.testing.assert_allclose(fd[c], np.interp(t[idx], t[at], f32(flight[c][at])),
                                   rtol=1e-9, err_msg=c)
    own = idx % 2 == 0
    np.testing.assert_allclose(fd["oat"][own], flight["oat"][idx[own]], atol=3e-5)
    own = idx % 5 == 0
    np.testing.assert_allclose(fd["vias"][own], f32(0.9 * flight["vtas"][idx[own]]),
                               rtol=1e-12)
    # the GPS held at its fixes, gps_time on the log clock, positions about the first fix
    np.testing.assert_allclose(fd["gps_time"], us(flight["gps_time"][idx]) * 1e-6, atol=1e-9)
    for c in ("gps_n", "gps_e", "gps_d"):
        np.testing.assert_allclose(fd[c], flight[c][idx] - flight[c][0], atol=1e-3, err_msg=c)
    for c in ("gps_vn", "gps_ve", "gps_vd"):
        np.testing.assert_array_equal(fd[c], f32(flight[c][idx]), err_msg=c)
    assert np.ptp(fd["gps_n"]) > 500.0        # 20 s at 100 m/s: the projection matters
    assert abs(fd["gps_lat_deg"][0] - ORIGIN[0]) < 1e-12
    np.testing.assert_allclose(fd["gps_utc"] - fd["gps_time"], UTC_US * 1e-6, atol=1e-6)


def test_older_gps_message_in_integer_degrees_and_millimetres(tmp_path, flight):
    fd = read_flight_data(write_log(tmp_path / "old.ulg", flight, old_gps=True))
    k = slice(1, fd.n + 1)
    for c in ("gps_n", "gps_e", "gps_d"):      # 1e-7 deg is 1.1 cm, 1 mm in altitude
        np.testing.assert_allclose(fd[c], flight[c][k] - flight[c][0], atol=0.02, err_msg=c)
    assert np.abs(fd["gps_n"] - (flight["gps_n"][k] - flight["gps_n"][0])).max() > 1e-4


def test_accelerometer_at_its_own_time_and_invalid_samples_skipped(tmp_path):
    """accelerometer_timestamp_relative moves the sample; 0x7fffffff marks it invalid."""
    w = ULogWriter()
    w.topic("sensor_combined", [("uint64_t", "timestamp", 0), ("float", "gyro_rad", 3),
                                ("int32_t", "accelerometer_timestamp_relative", 0),
                                ("float", "accelerometer_m_s2", 3)])
    t = np.arange(40) * 0.02
    for i, ti in enumerate(t):
        rel = 2147483647 if i == 7 else 5000             # the accel 5 ms after the gyro
        az = -9.81 + 10.0 * (ti + 0.005) if i != 7 else 1e6   # a ramp, garbage when invalid
        w.add("sensor_combined", int(BOOT_US + round(ti * 1e6)), gyro_rad=[0.1, 0, 0],
              accelerometer_timestamp_relative=rel, accelerometer_m_s2=[0, 0, az])
    fd = read_flight_data(w.write(tmp_path / "acc.ulg"))
    # the ramp at the gyro's times (extrapolation held at the first accel sample)
    np.testing.assert_allclose(fd["az"][1:], -9.81 + 10.0 * t[1:], atol=1e-5)
    np.testing.assert_array_equal(fd["p"], f32(0.1))


def test_default_temperature_of_px4_is_no_oat(tmp_path, flight):
    """temperature_source 0 is PX4's default 15 degC, not a measurement: no oat."""
    fd = read_flight_data(write_log(tmp_path / "t.ulg", flight, temperature_source=0))
    assert "oat" not in fd.channels and "pst" in fd.channels


def test_channel_map_selects_topic_fields(tmp_path, flight):
    path = write_log(tmp_path / "sim.ulg", flight)
    cmap = {"oat": {"column": "airspeed.air_temperature_celsius", "unit": "degC"},
            "vtas": "airspeed[0].indicated_airspeed_m_s",
            "baro_alt": {"column": "vehicle_air_data.baro_alt_meter", "unit": "ft"},
            "cal": "vehicle_air_data.calibration_count"}
    fd = read_flight_data(path, cmap)
    idx = np.arange(1, fd.n + 1)
    own = idx % 5 == 0
    np.testing.assert_allclose(fd["oat"][own], flight["oat"][idx[own]] + 20.0, atol=3e-5)
    np.testing.assert_allclose(fd["vtas"][own], f32(0.9 * flight["vtas"][idx[own]]),
                               rtol=1e-12)
    own = idx % 2 == 0
    np.testing.assert_allclose(fd["baro_alt"][own], f32(flight["h"][idx[own]]) * 0.3048,
                               rtol=1e-12)
    assert fd.units["baro_alt"] == "m"
    # an integer field is held from its last sample, not interpolated
    np.testing.assert_array_equal(fd["cal"], (idx // 2 * 2) % 7)
    assert "vias" in fd.extra


@pytest.mark.parametrize("cmap, match", [
    ({"vtas": "airspeed_valid.true_airspeed_m_s"},
     r"sim\.ulg: topic 'airspeed_valid' is not in the log \(channel map: vtas = "
     r"\"airspeed_valid\.true_airspeed_m_s\"\); did you mean 'airspeed'"),
    ({"vtas": "airspeed.true_airspeed"},
     r"sim\.ulg: topic 'airspeed' has no field 'true_airspeed' .*did you mean "
     r"'true_airspeed_m_s'"),
    ({"pst": "vehicle_air_data[1].baro_pressure_pa"},
     r"sim\.ulg: topic 'vehicle_air_data' has no instance 1 .*\(instances: 0\)"),
    ({"pst": "baro_pressure_pa"}, r"sim\.ulg: channel map: pst: in a ULog file a column is "
                                  r"\"topic\.field\""),
    ({"pst": 3}, r"sim\.ulg: channel map: pst: a ULog file has named fields"),
    ({"t": "vehicle_attitude.timestamp"}, r"sim\.ulg: channel map: t: the time of a ULog file"),
])
def test_missing_topics_and_fields_are_named(tmp_path, flight, cmap, match):
    path = write_log(tmp_path / "sim.ulg", flight)
    with pytest.raises(ValueError, match=match):
        read_flight_data(path, cmap)


def test_bad_files_are_named(tmp_path):
    w = ULogWriter()
    w.topic("vehicle_attitude", [("uint64_t", "timestamp", 0), ("float", "q", 4)])
    for i in range(5):
        w.add("vehicle_attitude", BOOT_US + 20_000 * i, q=[1.0, 0.0, 0.0, 0.0])
    path = w.write(tmp_path / "noimu.ulg")
    with pytest.raises(ValueError, match=r"noimu\.ulg: topic 'sensor_combined' is not in the "
                                         r"log \(the IMU: its samples are the time base\)"):
        read_flight_data(path)
    if SAMPLE.exists():
        whole = SAMPLE.read_bytes()
        cut = tmp_path / "cut.ulg"
        cut.write_bytes(whole[:3000])                  # in the definitions
        with pytest.raises(ValueError, match=r"cut\.ulg: holds no logged data \(pyulog found "
                                             r"it corrupt: .*\); topic 'sensor_combined' is "
                                             r"needed"):
            read_flight_data(cut)
        cut.write_bytes(whole[: len(whole) // 2])     # a log cut in flight: the rest is read
        assert 300 < read_flight_data(cut, max_gap_factor=None).n < 600
    bad = tmp_path / "bad.ulg"
    bad.write_bytes(b"not a log at all, just text\n" * 3)
    with pytest.raises(ValueError, match=r"bad\.ulg: is not a ULog file"):
        read_flight_data(bad)


def test_gps_without_a_3d_fix_gives_no_gps_channels(tmp_path):
    w = ULogWriter()
    w.topic("sensor_combined", [("uint64_t", "timestamp", 0), ("float", "gyro_rad", 3),
                                ("float", "accelerometer_m_s2", 3)])
    w.topic("sensor_gps", [("uint64_t", "timestamp", 0), ("double", "latitude_deg", 0),
                           ("double", "longitude_deg", 0), ("double", "altitude_msl_m", 0),
                           ("uint8_t", "fix_type", 0)])
    for i in range(50):
        w.add("sensor_combined", BOOT_US + 20_000 * i, accelerometer_m_s2=[0, 0, -9.81])
    for i in range(5):
        w.add("sensor_gps", BOOT_US + 200_000 * i, latitude_deg=52.0, longitude_deg=10.0,
              altitude_msl_m=80.0, fix_type=2)
    fd = read_flight_data(w.write(tmp_path / "nofix.ulg"))
    assert "az" in fd.channels and fd.n == 50
    assert not any(c.startswith("gps") for c in [*fd.channels, *fd.extra])
    with pytest.raises(ValueError, match=r"nofix\.ulg: channel 'gps_n' is missing; the analysis "
                                         r"'windbox' needs it"):
        fd.require("gps_n", "windbox")


@pytest.mark.skipif(not SAMPLE.exists(), reason="pyulog's sample log is not in tests/data")
def test_pyulog_sample_log():
    """A PX4 log of a vehicle on the ground (pyulog's test/sample_log_small.ulg): every
    default topic is there; the IMU, attitude and GPS read as pyulog reads them."""
    from pyulog import ULog

    fd = read_flight_data(SAMPLE, max_gap_factor=None)
    for c in ("ax", "ay", "az", "p", "q", "r", "phi", "theta", "psi", "vtas", "pdyn", "pst",
              "oat", "gps_n", "gps_e", "gps_d", "gps_vn", "gps_ve", "gps_vd"):
        assert c in fd.channels, c
    assert abs(np.mean(fd["az"]) + 9.81) < 0.3          # at rest, level: az = -g
    assert np.all(np.abs(fd["phi"]) < 0.05) and np.all(np.abs(fd["theta"]) < 0.05)
    assert 9e4 < np.mean(fd["pst"]) < 1.05e5
    log = ULog(str(SAMPLE), ["sensor_combined", "vehicle_gps_position"])
    imu = log.get_dataset("sensor_combined").data
    t = imu["timestamp"] * 1e-6
    keep = (t >= fd.t[0]) & (t <= fd.t[-1])
    np.testing.assert_array_equal(fd["az"], imu["accelerometer_m_s2[2]"][keep])
    gps = log.get_dataset("vehicle_gps_position").data
    fixes = set(np.round(gps["timestamp"] * 1e-6, 6))
    assert set(np.round(fd["gps_time"], 6)) <= fixes
    assert np.all(fd["gps_time"] <= fd.t)
    np.testing.assert_allclose(fd["gps_lat_deg"], np.interp(
        fd["gps_time"], gps["timestamp"] * 1e-6, gps["lat"] * 1e-7), atol=1e-9)


def test_campaign_cuts_maneuvers_from_one_log(tmp_path, flight):
    """Two maneuvers cut from one .ulg by t_start/t_end, its fields mapped in [channels]."""
    from flowangles.campaign import read_campaign

    write_log(tmp_path / "flight.ulg", flight)
    t0 = BOOT_US * 1e-6
    (tmp_path / "campaign.toml").write_text(f"""
[campaign]
name = "UAV log"

[aircraft]
probe_position_m = [0.5, 0.0, 0.0]

[channels]
h = {{ column = "vehicle_air_data.baro_alt_meter", unit = "m" }}

[[maneuver]]
file = "flight.ulg"
kind = "dynamic"
name = "first"
t_start = {t0 + 2.0}
t_end = {t0 + 8.0}

[[maneuver]]
file = "flight.ulg"
kind = "windbox"
name = "second"
t_start = {t0 + 10.0}
t_end = {t0 + 19.0}
""")
    camp = read_campaign(tmp_path)
    first, second = camp.load("first"), camp.load("second")
    assert (first.t[0], first.t[-1]) == pytest.approx((t0 + 2.0, t0 + 8.0), abs=1e-9)
    assert (second.t[0], second.t[-1]) == pytest.approx((t0 + 10.0, t0 + 19.0), abs=1e-9)
    i = np.flatnonzero(np.isclose(flight["t"], 12.0))[0]
    j = np.flatnonzero(np.isclose(second.t, t0 + 12.0))[0]
    assert second["h"][j] == pytest.approx(f32(flight["h"][i]), rel=1e-12)
    assert second["gps_time"][0] <= second.t[0] and "gps_n" in second.channels


def test_damaged_logs_are_refused_or_read_never_a_traceback(tmp_path, flight):
    """Bytes of a log overwritten at random (seeded): a FlightData or a ValueError naming the
    file, nothing else."""
    whole = write_log(tmp_path / "sim.ulg", flight).read_bytes()
    outcomes = damaged_read_outcomes(whole, tmp_path, ".ulg", keep=16)
    assert outcomes            # the loop ran; either outcome is a right one

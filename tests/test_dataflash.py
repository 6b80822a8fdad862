"""ArduPilot DataFlash logs (flyby.io.dataflash): logs written here from our simulator's
channels by a small DataFlash writer (FMT messages, then data messages: A3 95 type, the
fields packed little-endian, centidegrees, 1e-7 degrees and centimetres as ArduPilot logs
them), read back through pymavlink's DFReader."""

from __future__ import annotations

import math
import struct
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pymavlink")

from autopilot_logs import ORIGIN, damaged_read_outcomes, geodetic  # noqa: E402

from flowangles.simulation.simulator import ManeuverSpec, SimulationConfig, simulate_maneuvers  # noqa: E402
from flyby.io.flightdata import read_flight_data  # noqa: E402

BOOT_US = 60_000_000
TOW_MS = 123_000_000             # GPS time of week [ms] at the simulator's t = 0
_CODES = {"b": ("b", 1), "B": ("B", 1), "h": ("h", 1), "H": ("H", 1), "i": ("i", 1),
          "I": ("I", 1), "f": ("f", 1), "d": ("d", 1), "Q": ("Q", 1), "q": ("q", 1),
          "c": ("h", 100), "C": ("H", 100), "e": ("i", 100), "E": ("I", 100),
          "L": ("i", 10_000_000), "n": ("4s", None), "N": ("16s", None), "Z": ("64s", None),
          "a": ("64s", None)}

IMU = ("IMU", "QBffffffIIfBBHH", "TimeUS,I,GyrX,GyrY,GyrZ,AccX,AccY,AccZ,EG,EA,T,GH,AH,GHz,AHz")
ATT = ("ATT", "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF")
ARSP = ("ARSP", "QBffcffBBffB", "TimeUS,I,Airspeed,DiffPress,Temp,RawPress,Offset,U,H,Hp,TR,Pri")
BARO = ("BARO", "QBfffcfIffB", "TimeUS,I,Alt,AltAMSL,Press,Temp,CRt,SMS,Offset,GndTemp,H")
MSG = ("MSG", "QZ", "TimeUS,Message")
ISBD = ("ISBD", "QHHa", "TimeUS,N,seqno,x")   # an int16[32] array, as batch samples are
GPS = ("GPS", "QBBIHBcLLeffffB", "TimeUS,I,Status,GMS,GWk,NSats,HDop,Lat,Lng,Alt,Spd,GCrs,VZ,"
       "Yaw,U")


class DataFlashWriter:
    """Message formats (name, format characters, columns) and messages, as a log's bytes."""

    def __init__(self) -> None:
        self.formats: dict[str, tuple[int, str, list[str]]] = {}
        self.messages: list[tuple[int, int, bytes]] = []

    def define(self, name: str, fmt: str, columns: str) -> None:
        self.formats[name] = (0x81 + len(self.formats), fmt, columns.split(","))

    def add(self, name: str, **values) -> None:
        typ, fmt, cols = self.formats[name]
        body = b""
        for c, col in zip(fmt, cols, strict=True):
            code, mult = _CODES[c]
            v = values.get(col, 0)
            if mult is None:
                v = v if isinstance(v, bytes) else str(v).encode()
            elif mult != 1:
                v = int(round(v * mult))
            elif code in "bBhHiIqQ":
                v = int(v)
            body += struct.pack("<" + code, v)
        self.messages.append((int(values["TimeUS"]), len(self.messages),
                              b"\xa3\x95" + bytes([typ]) + body))

    def write(self, path: Path) -> Path:
        def fmt_msg(typ, name, fmt, cols):
            size = 3 + struct.calcsize("<" + "".join(_CODES[c][0] for c in fmt))
            return b"\xa3\x95\x80" + struct.pack("<BB4s16s64s", typ, size, name.encode(),
                                                 fmt.encode(), ",".join(cols).encode())

        out = fmt_msg(0x80, "FMT", "BBnNZ", ["Type", "Length", "Name", "Format", "Columns"])
        for name, (typ, fmt, cols) in self.formats.items():
            out += fmt_msg(typ, name, fmt, cols)
        out += b"".join(m for _, _, m in sorted(self.messages))
        path.write_bytes(out)
        return path


@pytest.fixture(scope="module")
def flight():
    spec = ManeuverSpec("dyn", "dynamic", 9000.0, 180.0, duration=20.0, heading_deg=350.0)
    (m, _), = simulate_maneuvers([spec], SimulationConfig(rate_hz=50.0, gps_all=True, seed=4))
    return m.channels


def us(t):
    return np.round(np.asarray(t) * 1e6).astype(np.int64) + BOOT_US


def write_log(path: Path, ch: dict) -> Path:
    """The simulated channels as ArduPilot messages: IMU at 50 Hz, ATT (centidegrees) and two
    barometers at 25 Hz (ATT on the odd samples), ARSP at 10 Hz, GPS at its 5 Hz fixes."""
    w = DataFlashWriter()
    for m in (IMU, ATT, ARSP, BARO, GPS, MSG, ISBD):
        w.define(*m)
    t = ch["t"]
    ts = us(t)
    w.add("MSG", TimeUS=ts[0], Message="ArduPlane V4.5.7 (simulated)")
    w.add("ISBD", TimeUS=ts[0], N=1, seqno=2, x=b"\x01\x00" * 32)
    deg = 180 / math.pi
    for i in range(t.size):
        w.add("IMU", TimeUS=ts[i], I=0, GyrX=ch["p"][i], GyrY=ch["q"][i], GyrZ=ch["r"][i],
              AccX=ch["ax"][i], AccY=ch["ay"][i], AccZ=ch["az"][i], T=40.0)
    for i in range(1, t.size, 2):
        w.add("ATT", TimeUS=ts[i], Roll=ch["phi"][i] * deg, Pitch=ch["theta"][i] * deg,
              Yaw=np.mod(ch["psi"][i] * deg, 360.0))
    for i in range(0, t.size, 5):
        w.add("ARSP", TimeUS=ts[i], I=0, Airspeed=0.9 * ch["vtas"][i],
              DiffPress=ch["pdyn"][i], Temp=ch["oat"][i] - 273.15 + 20.0, U=1, H=1)
    for i in range(0, t.size, 2):
        for k in (0, 1):
            w.add("BARO", TimeUS=ts[i], I=k, Alt=ch["h"][i], Press=ch["pst"][i] + 50.0 * k,
                  Temp=ch["oat"][i] - 273.15, H=1)
    fixes = np.flatnonzero(np.r_[True, np.diff(ch["gps_time"]) > 0])
    n0, e0, d0 = (ch[k][0] for k in ("gps_n", "gps_e", "gps_d"))
    lat, lon, alt = geodetic(ch["gps_n"][fixes] - n0, ch["gps_e"][fixes] - e0,
                             ch["gps_d"][fixes] - d0, *ORIGIN)
    for j, i in enumerate(fixes):
        vn, ve = ch["gps_vn"][i], ch["gps_ve"][i]
        tow_ms = TOW_MS + int(round(1000 * ch["gps_time"][i]))
        w.add("GPS", TimeUS=us(ch["gps_time"][i]), I=0, Status=3, GMS=tow_ms, GWk=2398,
              NSats=12, HDop=0.8, Lat=lat[j], Lng=lon[j], Alt=alt[j], Spd=math.hypot(vn, ve),
              GCrs=math.degrees(math.atan2(ve, vn)) % 360.0, VZ=ch["gps_vd"][i], U=1)
    return w.write(path)


def f32(x):
    return np.asarray(x, dtype=np.float32).astype(float)


def test_simulated_log_reads_back_the_channels(tmp_path, flight):
    fd = read_flight_data(write_log(tmp_path / "sim.bin", flight))
    t = flight["t"]
    idx = np.arange(1, t.size - 1)        # ATT (odd samples) sets the common span
    assert fd.n == idx.size
    np.testing.assert_allclose(fd.t, us(t[idx]) * 1e-6, rtol=0, atol=1e-9)
    for c in ("ax", "ay", "az", "p", "q", "r"):
        np.testing.assert_array_equal(fd[c], f32(flight[c][idx]), err_msg=c)
    assert np.mean(fd["az"]) < -9.0                          # FRD, level reads -g
    own = idx % 2 == 1
    for c in ("phi", "theta", "psi"):        # centidegrees: 0.005 deg = 8.7e-5 rad rounding
        np.testing.assert_allclose(fd[c][own], flight[c][idx[own]], atol=9e-5, err_msg=c)
        between = np.interp(t[idx], t[idx[own]], flight[c][idx[own]])
        np.testing.assert_allclose(fd[c], between, atol=9e-5, err_msg=c)
    assert np.all(fd["psi"] < -0.1)        # Yaw 350 deg logged, heading -10 deg continuous
    for c, every in (("pdyn", 5), ("pst", 2)):
        own = idx % every == 0
        np.testing.assert_allclose(fd[c][own], f32(flight[c][idx[own]]), rtol=1e-12,
                                   err_msg=c)
    own = idx % 2 == 0
    np.testing.assert_allclose(fd["oat"][own], flight["oat"][idx[own]], atol=0.006)
    own = idx % 5 == 0
    np.testing.assert_allclose(fd["vias"][own], f32(0.9 * flight["vtas"][idx[own]]),
                               rtol=1e-12)
    assert "vtas" not in fd.channels
    np.testing.assert_allclose(fd["gps_time"], us(flight["gps_time"][idx]) * 1e-6, atol=1e-9)
    for c in ("gps_n", "gps_e"):                         # 1e-7 deg: 1.1 cm
        np.testing.assert_allclose(fd[c], flight[c][idx] - flight[c][0], atol=0.02, err_msg=c)
    np.testing.assert_allclose(fd["gps_d"], flight["gps_d"][idx] - flight["gps_d"][0],
                               atol=0.006)                # centimetres
    for c in ("gps_vn", "gps_ve", "gps_vd"):             # from Spd and GCrs (float32)
        np.testing.assert_allclose(fd[c], flight[c][idx], atol=1e-4, err_msg=c)
    assert np.ptp(fd["gps_n"]) > 500.0
    # week 2398 began 2025-12-21 (350 weeks after the rollover to week 2048 on 2019-04-07);
    # 123000 s later is 2025-12-22 10:10:00 GPS time, 10:09:42 UTC
    np.testing.assert_allclose(fd["gps_utc"] - fd["gps_time"] + BOOT_US * 1e-6,
                               1766398182.0, atol=1e-6)


def test_fields_as_pymavlink_reads_them(tmp_path, flight):
    """Our unpacking of DFReader's index gives the values of its own message objects."""
    from pymavlink import DFReader

    path = write_log(tmp_path / "sim.bin", flight)
    fd = read_flight_data(path, {"lat": "GPS.Lat", "roll_deg": "ATT.Roll", "hdop": "GPS.HDop"})
    log = DFReader.DFReader_binary(str(path))
    try:
        seen = {"IMU": [], "ATT": [], "GPS": []}
        while (m := log.recv_match(type=list(seen))) is not None:
            seen[m.get_type()].append(m)
        assert log.recv_match(type="MSG") is None and len(seen["ATT"]) == 500
    finally:
        log.close()
    t = fd.t
    imu = {m.TimeUS: m for m in seen["IMU"]}
    np.testing.assert_array_equal(fd["az"], [imu[round(x * 1e6)].AccZ for x in t])
    att = [m for m in seen["ATT"] if t[0] <= m.TimeUS * 1e-6 <= t[-1]]
    np.testing.assert_allclose(fd["roll_deg"][::2], [m.Roll for m in att], rtol=1e-12)
    gps = {m.TimeUS: m for m in seen["GPS"]}
    fixes = [gps[round(x * 1e6)] for x in fd["gps_time"]]
    np.testing.assert_array_equal(fd["lat"], [m.Lat for m in fixes])
    np.testing.assert_array_equal(fd["hdop"], [m.HDop for m in fixes])


def test_channel_map_selects_message_fields(tmp_path, flight):
    path = write_log(tmp_path / "sim.bin", flight)
    fd = read_flight_data(path, {"oat": {"column": "ARSP.Temp", "unit": "degC"},
                                 "pst": "BARO[1].Press", "sats": "GPS.NSats",
                                 "baro_alt": {"column": "BARO.Alt", "unit": "ft"}})
    idx = np.arange(1, fd.n + 1)
    own = idx % 5 == 0
    np.testing.assert_allclose(fd["oat"][own], flight["oat"][idx[own]] + 20.0, atol=0.006)
    own = idx % 2 == 0
    np.testing.assert_allclose(fd["pst"][own], f32(flight["pst"][idx[own]] + 50.0),
                               rtol=1e-12)
    np.testing.assert_allclose(fd["baro_alt"][own], f32(flight["h"][idx[own]]) * 0.3048,
                               rtol=1e-12)
    np.testing.assert_array_equal(fd["sats"], 12.0)


@pytest.mark.parametrize("cmap, match", [
    ({"pdyn": "ASPD.DiffPress"},
     r"sim\.bin: message 'ASPD' is not in the log \(channel map: pdyn = \"ASPD\.DiffPress\"\)"
     r"; did you mean 'ARSP'"),
    ({"pdyn": "ARSP.DiffPres"}, r"sim\.bin: message 'ARSP' has no field 'DiffPres' .*did you "
                                r"mean 'DiffPress'"),
    ({"pst": "BARO[2].Press"}, r"sim\.bin: message 'BARO' has no instance 2 .*\(instances: "
                               r"0, 1\)"),
    ({"pst": "Press"}, r"sim\.bin: channel map: pst: in a DataFlash log a column is "
                       r"\"MESSAGE\.Field\""),
    ({"pst": 2}, r"sim\.bin: channel map: pst: a DataFlash log has named fields"),
    ({"t": "ATT.TimeUS"}, r"sim\.bin: channel map: t: the time of a DataFlash log"),
])
def test_missing_messages_and_fields_are_named(tmp_path, flight, cmap, match):
    path = write_log(tmp_path / "sim.bin", flight)
    with pytest.raises(ValueError, match=match):
        read_flight_data(path, cmap)


def test_bad_logs_are_named(tmp_path, flight):
    w = DataFlashWriter()
    w.define(*ATT)
    for i in range(5):
        w.add("ATT", TimeUS=BOOT_US + 20_000 * i, Roll=1.0)
    with pytest.raises(ValueError, match=r"noimu\.bin: message 'IMU' is not in the log \(the "
                                         r"IMU: its samples are the time base\)"):
        read_flight_data(w.write(tmp_path / "noimu.bin"))
    whole = write_log(tmp_path / "whole.bin", flight).read_bytes()
    cut = tmp_path / "cut.bin"
    cut.write_bytes(whole[:700])                    # the formats, then the log ends
    with pytest.raises(ValueError, match=r"cut\.bin: message 'IMU' is defined but never logged "
                                         r".*\(messages logged: none\)"):
        read_flight_data(cut)
    cut.write_bytes(whole[: len(whole) // 2 + 5])   # cut in a message: the rest is read
    assert 400 < read_flight_data(cut).n < 600
    bad = tmp_path / "bad.bin"
    bad.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match=r"bad\.bin: is not an ArduPilot DataFlash log"):
        read_flight_data(bad)


def test_damaged_logs_are_refused_or_read_never_a_traceback(tmp_path, flight):
    """Bytes of a log overwritten at random (seeded): a FlightData or a ValueError naming the
    file, nothing else."""
    whole = write_log(tmp_path / "sim.bin", flight).read_bytes()
    outcomes = damaged_read_outcomes(whole, tmp_path, ".bin", keep=3)
    assert outcomes            # the loop ran; either outcome is a right one

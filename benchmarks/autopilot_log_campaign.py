"""A calibration campaign from autopilot logs (issue 18): the same estimates from one PX4 ULog
and one ArduPilot DataFlash log as from the CSV files they were made of.

The simulator's small campaign (``flowangles simulate --small``) is flown; its dynamic,
sideslip and acceleration maneuvers are written, on one clock, as one ``flight.ulg`` and one
``flight.bin`` by the tests' writers (tests/test_ulog.py, tests/test_dataflash.py): the IMU,
the attitude (every sample, or every second one with ``--attitude-every 2``), airspeed and
barometer in their standard topics / messages, the five-hole probe (pda, pdb, ptot, pst_nb,
pdyn, mach) and the controls in a topic ``probe`` / a message ``PRB`` of their own, mapped in
``[channels]``. Each campaign.toml cuts the maneuvers from its log by ``t_start``/``t_end``.
``flowangles calibrate`` runs on the three folders; the table gives each estimate and the
difference from the CSV campaign's in its standard deviations.

Run: .venv/bin/python benchmarks/autopilot_log_campaign.py [OUT_DIR] [--attitude-every N]
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_dataflash as df  # noqa: E402
import test_ulog as ul  # noqa: E402

from flyby.io.flightdata import read_flight_data  # noqa: E402

NAMES = ["dyn_01", "dyn_02", "ssl_01", "acc_01"]
PROBE = ["pda", "pdb", "ptot", "pst_nb", "pdyn", "mach", "de", "da", "dr", "flaps"]
BIN = str(Path(sys.executable).parent / "flowangles")


def cpu_s() -> float:
    """CPU seconds of this process and its waited-for children (os.times, user + system)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def write_ulog(path: Path, ch: dict, every: int) -> None:
    w = ul.ULogWriter()
    w.topic("sensor_combined", [("uint64_t", "timestamp", 0), ("float", "gyro_rad", 3),
                                ("float", "accelerometer_m_s2", 3)])
    w.topic("vehicle_attitude", [("uint64_t", "timestamp", 0), ("float", "q", 4)])
    w.topic("airspeed", [("uint64_t", "timestamp", 0), ("float", "true_airspeed_m_s", 0)])
    w.topic("vehicle_air_data", [("uint64_t", "timestamp", 0), ("float", "baro_alt_meter", 0),
                                 ("float", "baro_pressure_pa", 0),
                                 ("float", "ambient_temperature", 0),
                                 ("uint8_t", "temperature_source", 0)])
    w.topic("probe", [("uint64_t", "timestamp", 0), *(("float", k, 0) for k in PROBE)])
    ts = ul.us(ch["t"])
    q = ul.quaternion(ch["phi"], ch["theta"], ch["psi"])
    for i, T in enumerate(int(x) for x in ts):
        w.add("sensor_combined", T, gyro_rad=[ch["p"][i], ch["q"][i], ch["r"][i]],
              accelerometer_m_s2=[ch["ax"][i], ch["ay"][i], ch["az"][i]])
        if i % every == 0 or ch["t"][i] - ch["t"][i - 1] > 1.0 or i + 1 == ts.size or \
                ch["t"][i + 1] - ch["t"][i] > 1.0:
            w.add("vehicle_attitude", T, q=q[i])
        w.add("airspeed", T, true_airspeed_m_s=ch["vtas"][i])
        w.add("vehicle_air_data", T, baro_pressure_pa=ch["pst"][i], baro_alt_meter=ch["h"][i],
              ambient_temperature=ch["oat"][i] - 273.15, temperature_source=2)
        w.add("probe", T, **{k: ch[k][i] for k in PROBE})
    w.write(path)


def write_dataflash(path: Path, ch: dict, every: int) -> None:
    w = df.DataFlashWriter()
    for m in (df.IMU, df.ATT, df.ARSP, df.BARO):
        w.define(*m)
    w.define("PRB", "Q" + "f" * len(PROBE), "TimeUS," + ",".join(PROBE))
    w.define("ADC", "Qff", "TimeUS,TAS,H")
    ts = df.us(ch["t"]) - df.BOOT_US + ul.BOOT_US      # the same clock as the ULog's
    deg = 180 / math.pi
    for i, T in enumerate(int(x) for x in ts):
        w.add("IMU", TimeUS=T, GyrX=ch["p"][i], GyrY=ch["q"][i], GyrZ=ch["r"][i],
              AccX=ch["ax"][i], AccY=ch["ay"][i], AccZ=ch["az"][i])
        if i % every == 0 or ch["t"][i] - ch["t"][i - 1] > 1.0 or i + 1 == ts.size or \
                ch["t"][i + 1] - ch["t"][i] > 1.0:
            w.add("ATT", TimeUS=T, Roll=ch["phi"][i] * deg, Pitch=ch["theta"][i] * deg,
                  Yaw=np.mod(ch["psi"][i] * deg, 360.0))
        w.add("ARSP", TimeUS=T, DiffPress=ch["pdyn"][i], Airspeed=ch["vtas"][i])
        w.add("BARO", TimeUS=T, Press=ch["pst"][i], Temp=ch["oat"][i] - 273.15,
              Alt=ch["h"][i])
        w.add("PRB", TimeUS=T, **{k: ch[k][i] for k in PROBE})
        w.add("ADC", TimeUS=T, TAS=ch["vtas"][i], H=ch["h"][i])
    w.write(path)


def campaign(folder: Path, head: str, kinds: dict, fds: list, file: str, channels: dict) -> None:
    text = head + "[channels]\n" + "".join(f'{k} = "{v}"\n' for k, v in channels.items())
    for n, fd in zip(NAMES, fds, strict=True):
        t0, t1 = fd.t[0] + ul.BOOT_US * 1e-6, fd.t[-1] + ul.BOOT_US * 1e-6
        text += (f'\n[[maneuver]]\nfile = "{file}"\nkind = "{kinds[n]}"\nname = "{n}"\n'
                 f"t_start = {t0:.6f}\nt_end = {t1:.6f}\n")
    (folder / "campaign.toml").write_text(text)


def main() -> None:
    args = sys.argv[1:]
    every = 1
    if "--attitude-every" in args:
        k = args.index("--attitude-every")
        every = int(args[k + 1])
        del args[k:k + 2]
    out = Path(args[0]) if args else Path(tempfile.mkdtemp(prefix="autopilot_logs_"))
    subprocess.run([BIN, "simulate", "--out", str(out / "sim"), "--small", "--no-photos",
                    "--quiet"], check=True)
    src = out / "sim" / "campaign"
    toml = (src / "campaign.toml").read_text()
    head = toml.split("[[maneuver]]")[0]
    kinds = {n: re.search(rf'file = "{n}.csv"\nkind = "(\w+)"', toml).group(1) for n in NAMES}
    fds = [read_flight_data(src / f"{n}.csv") for n in NAMES]
    ch = {k: np.concatenate([fd[k] for fd in fds]) for k in
          ["t", "ax", "ay", "az", "p", "q", "r", "phi", "theta", "psi", "vtas", "pst", "oat",
           "h", *PROBE]}
    folders = {"csv": out / "csv", "ulg": out / "ulg", "bin": out / "bin"}
    for f in folders.values():
        f.mkdir(parents=True, exist_ok=True)
    for n in NAMES:
        shutil.copy(src / f"{n}.csv", folders["csv"])
    (folders["csv"] / "campaign.toml").write_text(head + "".join(
        "[[maneuver]]" + m for m in toml.split("[[maneuver]]")[1:]
        if any(f'"{n}.csv"' in m for n in NAMES)))
    write_ulog(folders["ulg"] / "flight.ulg", ch, every)
    campaign(folders["ulg"], head, kinds, fds, "flight.ulg",
             {"h": "vehicle_air_data.baro_alt_meter",
              **{k: f"probe.{k}" for k in PROBE}})
    write_dataflash(folders["bin"] / "flight.bin", ch, every)
    campaign(folders["bin"], head, kinds, fds, "flight.bin",
             {"h": "ADC.H", "vtas": "ADC.TAS", **{k: f"PRB.{k}" for k in PROBE}})
    for name in ("ulg", "bin"):
        log = folders[name] / f"flight.{name}"
        t0, c0 = time.perf_counter(), cpu_s()
        fd = read_flight_data(log, channels_of(folders[name]), max_gap_factor=None)
        print(f"{log.name}: {log.stat().st_size / 2**20:.1f} MiB, {fd.n} IMU samples, "
              f"read in {time.perf_counter() - t0:.2f} s wall, {cpu_s() - c0:.2f} s CPU")
    est = {}
    for name, folder in folders.items():
        t0, c0 = time.perf_counter(), cpu_s()
        subprocess.run([BIN, "calibrate", str(folder), "--out", str(folder / "out")],
                       check=True, capture_output=True)
        print(f"calibrate {name}: {time.perf_counter() - t0:.1f} s wall, "
              f"{cpu_s() - c0:.1f} s CPU")
        est[name] = json.loads((folder / "out" / "estimates.json").read_text())["parameters"]
    print(f"attitude logged at every {every}. IMU sample")
    print(f"{'parameter':12s} {'csv':>12s} {'std':>9s} {'ulg':>12s} {'d/std':>7s} "
          f"{'bin':>12s} {'d/std':>7s}")
    for k, v in est["csv"].items():
        u, b = est["ulg"][k]["value"], est["bin"][k]["value"]
        print(f"{k:12s} {v['value']:12.6g} {v['std']:9.2g} {u:12.6g} "
              f"{(u - v['value']) / v['std']:+7.3f} {b:12.6g} {(b - v['value']) / v['std']:+7.3f}")


def channels_of(folder: Path) -> dict:
    """The [channels] table of a campaign.toml."""
    import tomllib

    return tomllib.loads((folder / "campaign.toml").read_text())["channels"]


if __name__ == "__main__":
    main()

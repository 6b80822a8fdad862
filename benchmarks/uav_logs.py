"""From a PX4 ULog and an ArduPilot DataFlash log to the airspeed scale and the wind (issue 18),
the way a UAV user goes: ``flowangles spans`` on the log, the proposed wind box pasted into
``campaign.toml``, ``flowangles windbox`` (airspeed only: the logs hold no pda/pdb).

The 6-DOF simulator flies one 579-s log on one clock (a dynamic maneuver with an elevator
3-2-1-1 and rudder and aileron doublets, a level acceleration, a 414-s wind box of four
90-deg turns; 8000 ft, 200 KIAS, wind 8 m/s from 240 deg, 20 Hz, GPS 5 Hz), the static
sources exact and an Eq. 11 error on the pitot's differential pressure (C_p0 = 20 Pa, C_p1 =
0.08: 4 % on the airspeed). It is written as ``flight.ulg`` (sensor_combined,
vehicle_attitude, differential_pressure, airspeed, vehicle_air_data, sensor_gps) and
``flight.bin`` (IMU, ATT, ARSP, BARO, GPS) by the tests' writers (tests/test_ulog.py,
tests/test_dataflash.py), each into its own campaign folder; the commands run there as a user
types them, and the estimates are printed against the truth.

Run: .venv/bin/python benchmarks/uav_logs.py [OUT_DIR]   (default: a temporary folder)
"""

import json
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import test_dataflash  # noqa: E402
import test_ulog  # noqa: E402

BIN = Path(sys.executable).parent / "flowangles"
C_P0, C_P1 = 20.0, 0.08


def cpu_s() -> float:
    """CPU seconds of this process and its waited-for children (os.times, user + system)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def long_log() -> dict:
    import flowangles.simulation.simulator as sim
    from flowangles.simulation.config import ManeuverSpec
    from flowangles.simulation.sensors import SensorEffects

    eff = SensorEffects(dp_noseboom=(0.0, 0.0, 0.0), dp_basic=(0.0, 0.0, 0.0),
                        static_port_position=(0.0, 0.0, 0.0))
    cfg = sim.SimulationConfig(seed=7, effects=eff, rate_hz=20.0, windbox_rate_hz=20.0,
                               gps_all=True)
    wind = {"wind_speed": 8.0, "wind_from_deg": 240.0}
    specs = [ManeuverSpec("dyn", "dynamic", 8000.0, 200.0, duration=55.0, start_time=1000.0,
                          **wind),
             ManeuverSpec("acc", "accel", 8000.0, 200.0, duration=110.0, start_time=1055.05,
                          params={"dv": 15.0}, **wind),
             ManeuverSpec("wbx", "windbox", 8000.0, 200.0, duration=414.0, start_time=1165.1,
                          params={"turn_rate": 2.5, "dv": 15.0, "beta_deg": 6.0,
                                  "leg_s": 40.0}, **wind)]
    chs = [m.channels for m, _ in sim.simulate_maneuvers(specs, cfg)]
    keys = set.intersection(*(set(c) for c in chs))
    ch = {k: np.concatenate([c[k] for c in chs]) for k in keys}
    ch["pdyn"] = (ch["pdyn"] - C_P0) / (1.0 + C_P1)          # Eq. 11 inverted
    return ch


def sh(*argv) -> tuple[int, str, str]:
    """Exit status, output and the time taken ("wall, CPU" of the child) of a command."""
    t0, c0 = time.perf_counter(), cpu_s()
    p = subprocess.run([str(BIN), *map(str, argv)], capture_output=True, text=True)
    took = f"{time.perf_counter() - t0:.1f} s wall, {cpu_s() - c0:.1f} s CPU"
    return p.returncode, p.stdout + p.stderr, took


def main(out: Path) -> None:
    ch = long_log()
    w = -8.0 * np.array([np.cos(np.radians(240.0)), np.sin(np.radians(240.0))])
    print(f"truth: C_p0 {C_P0} Pa, C_p1 {C_P1}, wind_n {w[0]:.3f}, wind_e {w[1]:.3f} m/s\n")
    for fmt, mod in (("ulg", test_ulog), ("bin", test_dataflash)):
        camp = out / f"uav_{fmt}"
        camp.mkdir(parents=True, exist_ok=True)
        mod.write_log(camp / f"flight.{fmt}", ch)
        code, text, took = sh("spans", camp / f"flight.{fmt}", "--what", "windbox,loiter",
                              "--campaign", camp / "campaign.toml")
        print(f"$ flowangles spans {camp.name}/flight.{fmt} --what windbox,loiter  "
              f"[exit {code}, {took}]")
        print(text.strip() + "\n")
        entries = tomllib.loads(text)["maneuver"]
        (camp / "campaign.toml").write_text(
            '[campaign]\nname = "UAV airspeed and wind"\n\n[aircraft]\n'
            'probe_position_m = [8.6, 0.0, 0.5]   # the pitot, from the c.g.\n'
            'gps_antenna_m = [1.5, 0.0, -2.0]\n\n' + text)
        code, text, took = sh("windbox", camp, "--out", camp / "results")
        print(f"$ flowangles windbox {camp.name} --out {camp.name}/results  "
              f"[exit {code}, {took}]")
        print(text.strip() + "\n")
        doc = json.loads((camp / "results" / "windbox.json").read_text())
        p = doc["parameters"]
        truth = {"C_p0": C_P0, "C_p1": C_P1, "wind_n": w[0], "wind_e": w[1]}
        print(f"{fmt}: {len(entries)} span(s); status {doc['status']}, scale committed "
              f"{doc['scale_committed']}; " + ", ".join(
                  f"{k} z {(p[k]['value'] - v) / p[k]['std']:+.2f}" for k, v in truth.items()
                  if k in p) + "\n")


if __name__ == "__main__":
    if len(sys.argv) > 1:
        main(Path(sys.argv[1]))
    else:
        with tempfile.TemporaryDirectory() as d:
            main(Path(d))

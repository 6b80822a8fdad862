"""Speed of ``flowangles windbox`` on two 700 s wind boxes (issue 14), the default delay
handling beside the fixed delays.

The 6-DOF simulator's two wind boxes of the full campaign (710 s each at 8000 and 16000 ft)
are written as a campaign folder in two forms: as the simulator records them (20 Hz, GPS at
5 Hz held between fixes with its ``gps_time`` column) and as the issue's independent generator
did (25 Hz, GPS at every sample, no ``gps_time``). On each, the command runs with its default
delay handling (``--delays auto`` without an ``estimates.json``: the likelihood profile) and
with ``--delays fixed`` (the output error's delays from an ``estimates.json`` holding the
truth); the wall and CPU times of the whole command (reading, filter, figures and files) are
printed. Target: under 20 s for the default.

Run: ``.venv/bin/python benchmarks/windbox_speed.py [--no-figures]``
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np


def write_boxes(folder: Path, rate: float, gps: float, gps_time: bool):
    """The two wind boxes of the full simulated campaign as a campaign folder."""
    import flowangles.simulation.simulator as sim
    from flowangles.campaign import write_campaign_toml
    from flowangles.simulation.sensors import SensorEffects
    from flyby.io.flightdata import write_flight_csv

    eff = dataclasses.replace(SensorEffects(), gps_rate=gps)
    cfg = sim.SimulationConfig(effects=eff, windbox_rate_hz=rate)
    specs = [s for s in sim.default_campaign(cfg) if s.kind == "windbox"]
    folder.mkdir(parents=True, exist_ok=True)
    mans = []
    for m, _ in sim.simulate_maneuvers(specs, cfg):
        ch = {k: v for k, v in m.channels.items() if gps_time or k != "gps_time"}
        write_flight_csv(folder / f"{m.spec.name}.csv", ch)
        mans.append({"file": f"{m.spec.name}.csv", "kind": "windbox"})
    write_campaign_toml(folder, "wind boxes", {
        "probe_position_m": list(eff.declared("probe")),
        "gps_antenna_m": list(eff.declared("gps"))}, {"k_alpha_per_deg": 0.079,
                                                       "k_beta_per_deg": 0.079}, mans)
    est = {n: {"value": v, "std": 0.001, "unit": u} for n, v, u in (
        ("bias_pda", eff.bias_pda, "Pa"), ("bias_pdb", eff.bias_pdb, "Pa"),
        ("tau_alpha", eff.tau_alpha, "s"), ("tau_beta", eff.tau_beta, "s"),
        ("K_alpha", 0.0819, "1/deg"), ("K_beta", eff.k_beta_per_deg[0], "1/deg"))}
    path = folder / "estimates_oe.json"
    path.write_text(json.dumps({"parameters": est}))
    return path, sum(len(np.loadtxt(folder / m["file"], delimiter=",", skiprows=1,
                                    usecols=0)) for m in mans)


def timed(argv) -> tuple[float, float, int]:
    from flowangles.cli import main

    t0, c0 = time.perf_counter(), time.process_time()
    rc = main(argv)
    return time.perf_counter() - t0, time.process_time() - c0, rc


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    extra = ["--no-figures"] if args.no_figures else []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, rate, gps, gt in (("20 Hz, GPS 5 Hz held, gps_time", 20.0, 5.0, True),
                                     ("25 Hz, GPS at every sample, no gps_time", 25.0, 25.0,
                                      False)):
            folder = Path(tmp) / label.split(",")[0].replace(" ", "")
            est, n = write_boxes(folder, rate, gps, gt)
            for mode, more in (("default (auto: profile)", []),
                               ("--delays fixed", ["--delays", "fixed", "--estimates",
                                                   str(est)])):
                out = Path(tmp) / f"out{len(rows)}"
                wall, cpu, rc = timed(["windbox", str(folder), "--out", str(out), *more,
                                       *extra])
                doc = json.loads((out / "windbox.json").read_text())
                taus = [(m["time_delays"]["tau_alpha"], m["time_delays"]["tau_beta"])
                        for m in doc["maneuvers"]]
                rows.append((label, mode, wall, cpu, rc, n, taus))
    load = os.getloadavg()[0]
    print(f"\nflowangles windbox on two 710 s wind boxes (load average {load:.1f} on "
          f"{os.cpu_count()} cores" + (", no figures" if extra else ", with figures") + "):")
    for label, mode, wall, cpu, rc, n, taus in rows:
        print(f"  {label:40s} {mode:24s} {wall:5.1f} s wall, {cpu:5.1f} s CPU (exit {rc}, "
              f"{n} samples; delays " + ", ".join(f"{a:.3f}/{b:.3f}" for a, b in taus) + " s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

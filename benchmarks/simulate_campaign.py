"""Time the default simulated campaign (issue 3: under 30 s on the project machine).

Generates the full default campaign (32 dynamic maneuvers, 6 steady sideslips, 2 accel/decel
runs, 2 wind boxes of about 700 s, 16 tower flybys) in memory, writes it to a temporary
folder, and prints the times and sizes. With ``--consistency`` it also integrates the
noise-free recorded inputs of every maneuver of an ideal-sensor campaign through the
flight-path reconstruction kinematics and prints the largest state differences. With
``--figure PNG`` it also draws the README's figure: the elevator 3-2-1-1 of the small
campaign's first dynamic maneuver, as notebooks/01_flight_test_time_histories.ipynb shows it.

    python benchmarks/simulate_campaign.py [--consistency] [--seed N] [--figure PNG]

Times are printed as wall (time.perf_counter) and CPU (os.times, user + system, the photo
renderer's worker processes included). Exit status 1 if generation and writing together take
longer than 30 s of wall time.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

BUDGET_S = 30.0


def cpu_s() -> float:
    """CPU seconds of this process and its waited-for children (os.times, user + system)."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def consistency(seed: int) -> None:
    from flowangles.model.kinematics import reconstruct
    from flowangles.simulation.sensors import SensorEffects
    from flowangles.simulation.simulator import (
        SimulationConfig,
        default_campaign,
        simulate_maneuvers,
    )
    cfg = SimulationConfig(seed=seed, effects=SensorEffects.ideal(imu_position=(0.0, 0.0, 0.0)))
    specs = [s for s in default_campaign(cfg) if s.kind != "flyby"]
    worst: dict[str, np.ndarray] = {}
    for m, truth_at in simulate_maneuvers(specs, cfg):
        c = m.channels
        t = c["t"] - c["t"][0]
        s = truth_at(t)
        a = np.column_stack([c["ax"], c["ay"], c["az"]])
        om = np.column_stack([c["p"], c["q"], c["r"]])
        x0 = s.x[0]
        fp = reconstruct(t, a, om, x0[None, 0:3], x0[None, 6:9], np.array([x0[11]]))
        de = fp.euler - s.x[:, 6:9]
        de[:, 2] = (de[:, 2] + np.pi) % (2 * np.pi) - np.pi
        err = np.array([np.abs(fp.velocity - s.x[:, 0:3]).max(), np.abs(de).max(),
                        np.abs(fp.height - s.x[:, 11]).max()])
        worst[m.spec.kind] = np.maximum(worst.get(m.spec.kind, 0.0), err)
    print("FPR kinematics driven by the noise-free recorded inputs vs simulated states "
          "(largest difference per kind):")
    for kind, (dv, de_, dh) in worst.items():
        print(f"  {kind:9s} velocity {dv * 1000:7.2f} mm/s   Euler {np.degrees(de_) * 3600:7.2f}"
              f" arcsec   height {dh * 100:7.2f} cm")


def figure(path: Path, seed: int) -> None:
    """The 3-2-1-1 time histories of ``dyn_01`` of the small campaign, written to `path`."""
    import io

    from matplotlib.figure import Figure

    from flowangles.simulation.io import MANUFACTURER_K
    from flowangles.simulation.plots import plot_elevator_multistep
    from flowangles.simulation.simulator import SimulationConfig, build_campaign
    from flyby.io.atomic import atomic_write_bytes
    campaign = build_campaign(SimulationConfig(seed=seed, small=True))
    m = campaign.maneuvers[0]
    card = m.truth
    condition = (f"FL{card['pressure_altitude_ft'] / 100:03.0f}, {card['kias']:.0f} KIAS, "
                 f"Mach {card['mach']:.3f}, flaps {card['flaps_deg']:.0f}")
    fig = Figure(figsize=(7.5, 8), layout="constrained")
    plot_elevator_multistep(m.channels, MANUFACTURER_K,
                            window=(0.0, card["program"]["t_rudder"] - 1.0), fig=fig,
                            title=f"{m.spec.name}: elevator 3-2-1-1, {condition}")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    atomic_write_bytes(path, buf.getvalue())
    print(f"figure {path}: {len(buf.getvalue()) / 1024:.0f} KB")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=2003)
    ap.add_argument("--consistency", action="store_true")
    ap.add_argument("--figure", type=Path, metavar="PNG", help="also draw the README figure")
    args = ap.parse_args(argv)
    from flowangles.simulation.io import write_simulation
    from flowangles.simulation.simulator import SimulationConfig, build_campaign

    t0, c0 = time.perf_counter(), cpu_s()
    campaign = build_campaign(SimulationConfig(seed=args.seed))
    t1, c1 = time.perf_counter(), cpu_s()
    with tempfile.TemporaryDirectory() as tmp:
        write_simulation(Path(tmp) / "sim", campaign)
        t2, c2 = time.perf_counter(), cpu_s()
        size = sum(f.stat().st_size for f in (Path(tmp) / "sim").rglob("*") if f.is_file())
    kinds = [m.spec.kind for m in campaign.maneuvers]
    samples = sum(m.channels["t"].size for m in campaign.maneuvers)
    flight = sum(m.spec.duration for m in campaign.maneuvers)
    print("default campaign: " + ", ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds))
          + f", {len(campaign.photos)} photographs")
    print(f"  {flight / 60:.0f} min of flight, {samples} samples, {size / 1e6:.1f} MB written")
    print(f"  wall: generation {t1 - t0:.1f} s, writing {t2 - t1:.1f} s, total {t2 - t0:.1f} s "
          f"(budget {BUDGET_S:.0f} s)")
    print(f"  CPU: generation {c1 - c0:.1f} s, writing {c2 - c1:.1f} s, total {c2 - c0:.1f} s "
          f"(os.times, this process and its children)")
    if args.consistency:
        consistency(args.seed)
    if args.figure is not None:
        figure(args.figure, args.seed)
    return 0 if t2 - t0 <= BUDGET_S else 1


if __name__ == "__main__":
    sys.exit(main())
